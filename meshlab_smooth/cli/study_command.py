"""``meshlab-smooth study``: the thesis's comparison of smoothing methods, on any meshes, in numbers.

Runs :func:`meshlab_smooth.study.run_study` and prints where the report went.
Without MESH arguments it studies the bundled sample meshes (a ~300-point planar
Delaunay square, an open patch, a bumpy torus surface) and a small TetGen tet mesh.
"""

from __future__ import annotations

import argparse
import shlex
import sys

from ..study import run_study
from .main import subcommand

_HELP = ("Compare every smoothing method with and without flipping (tets: naive vs guarded flipping) on "
         "meshes by speed, quality, grading and sliver counts; write DIR/report.md (tables like the thesis's "
         "Tables 4.1-4.4), DIR/results.json and PNG figures.")


def _add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("meshes", nargs="*", metavar="MESH",
                   help="surface mesh (planar meshes are studied in 2D) or tet mesh file (.mesh, .vtu, .vtk, "
                   ".msh, .node/.ele ...); none: the bundled samples and a small TetGen mesh")
    p.add_argument("--methods", metavar="M[,M...]", action="append",
                   help="smoothing methods to compare, comma separated or repeated "
                   "(default: every method of each engine)")
    p.add_argument("--out", default="study_out", metavar="DIR", help="output folder (default: study_out)")
    p.add_argument("--seed", type=int, default=0, help="seed of the vertex visiting order (default 0)")
    p.add_argument("--iterations", type=int, metavar="N",
                   help="sweep budget of every run (default: 50 for triangle meshes, 10 for tet meshes)")
    p.add_argument("--tolerance", type=float, default=1e-3,
                   help="convergence: largest move of a sweep / mean edge length (default 1e-3)")
    p.add_argument("--tets", action="store_true",
                   help="study surface files as their TetGen tet mesh (thesis mode, no quality switches); "
                   "they must be closed")
    p.add_argument("--max-volume", type=float, metavar="V",
                   help="TetGen volume bound with --tets (default: regular tet of the mean surface edge)")
    p.add_argument("--volume-factor", type=float, default=1.0, metavar="F",
                   help="with --tets and no --max-volume: volume bound F times the regular tet of the mean "
                   "surface edge (default 1; larger: fewer tets)")
    p.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar; print nothing but errors")


@subcommand("study", _HELP)(_add_arguments)
def run(args: argparse.Namespace) -> int:
    # quote the command as typed when run from a shell; run_study rebuilds it otherwise
    command = None
    if sys.argv[1:2] == ["study"]:
        command = " ".join(["meshlab-smooth", "study"] + [shlex.quote(a) for a in sys.argv[2:]])
    methods = ",".join(args.methods) if args.methods else None
    result = run_study(args.meshes or None, methods=methods, out_dir=args.out, seed=args.seed,
                       iterations=args.iterations, tolerance=args.tolerance, tets=args.tets,
                       max_volume=args.max_volume, volume_factor=args.volume_factor,
                       figures=not args.no_figures, progress=not args.quiet, command=command)
    if not args.quiet:
        failed = sum(r["error"] is not None for r in result.runs)
        print(f"study: {len(result.runs)} runs on {len(result.data['inputs'])} meshes in {result.seconds:.1f} s"
              + (f" ({failed} failed, see the report)" if failed else ""))
        print(f"report: {result.report}")
        print(f"results: {result.results_json}")
    return 0
