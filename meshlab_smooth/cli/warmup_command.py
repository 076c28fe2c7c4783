"""``meshlab-smooth warmup``: compile the numba kernels now, on every core, instead of on first use.

Runs :func:`meshlab_smooth.warmup.warmup` and prints the seconds of every group.
"""

from __future__ import annotations

import argparse

from ..warmup import GROUPS, warmup
from .main import subcommand

_HELP = ("Compile the package's numba kernels now (they are cached on disk, so this is needed once per "
         "install): every group on its own process, as many at once as there are cores.")


def _add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("groups", nargs="*", metavar="GROUP", help=f"groups to compile (default: all of {', '.join(GROUPS)})")
    p.add_argument("--jobs", type=int, metavar="N", help="processes at once (default: the number of cores)")
    p.add_argument("-q", "--quiet", action="store_true", help="print nothing but errors")


@subcommand("warmup", _HELP)(_add_arguments)
def run(args: argparse.Namespace) -> int:
    import time

    t0 = time.perf_counter()
    seconds = warmup(args.groups or None, jobs=args.jobs)
    if not args.quiet:
        for name, s in seconds.items():
            print(f"{name:16s} {s:6.1f} s")
        print(f"{'total (wall)':16s} {time.perf_counter() - t0:6.1f} s")
    return 0
