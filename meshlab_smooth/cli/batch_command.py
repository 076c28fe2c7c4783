"""``meshlab-smooth batch``: run one MeshLab script over many meshes.

Exit codes: 0 when every mesh is ok or skipped, 1 when some failed (their
count on stderr, details in DIR/summary.csv), 2 for a user mistake (bad
script, no inputs, output folder not creatable), 130 when interrupted.
"""

from __future__ import annotations

import argparse
import sys

from ..batch import run_batch
from .main import PROG, subcommand

_HELP = ("Run a MeshLab filter script (.mlx) on many meshes, in local worker processes or on a "
         "Dask cluster; write the outputs with the inputs' layout and DIR/summary.csv / summary.json.")


def _add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("inputs", nargs="+", metavar="INPUT",
                   help="mesh file, folder (recursive), glob (quote it; ** crosses folders), "
                   "or list file (@list.txt or a .txt, one input per line)")
    p.add_argument("-s", "--script", required=True, metavar="SCRIPT.mlx", help="MeshLab filter script to run")
    p.add_argument("--out", required=True, metavar="DIR", help="output folder (created)")
    engine = p.add_mutually_exclusive_group()
    engine.add_argument("--workers", type=int, metavar="N",
                        help="local worker processes (default: the number of CPUs; 0: in this process)")
    engine.add_argument("--scheduler", metavar="ADDRESS",
                        help="run on this Dask distributed scheduler (e.g. tcp://host:8786) instead")
    p.add_argument("--force", action="store_true",
                   help="also process meshes whose output is newer than the input and the script")
    p.add_argument("--pattern", metavar="GLOB",
                   help="file-name glob for files found in folders and globs (default: all mesh extensions)")
    p.add_argument("--format", metavar="EXT", help="output format extension (default: the input's)")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar; print nothing but errors")


@subcommand("batch", _HELP)(_add_arguments)
def run(args: argparse.Namespace) -> int:
    report = run_batch(args.inputs, args.script, args.out, workers=args.workers, scheduler=args.scheduler,
                       force=args.force, progress=not args.quiet, pattern=args.pattern, out_format=args.format)
    if not args.quiet:
        print(f"batch: {report.line()}")
        print(f"summary: {report.summary_csv}")
    failed = report.failed
    if failed:
        print(f"{PROG} batch: {len(failed)} of {len(report.results)} meshes failed "
              f"(details in {report.summary_csv})", file=sys.stderr)
        for r in failed[:10]:
            # our messages usually start with the file already
            print(f"  {r.error}" if r.input in r.error else f"  {r.input}: {r.error}", file=sys.stderr)
        if len(failed) > 10:
            print(f"  ... and {len(failed) - 10} more", file=sys.stderr)
    return report.exit_code
