"""``meshlab-smooth tet``: surface -> TetGen -> (improve) -> measure -> export, in one call.

The input is a closed surface (tetrahedralized by TetGen) or a volume mesh file
(Medit, VTK, Gmsh, TetGen, ...). The work runs as filters on a MeshSet, so
``--save-script`` writes the same pipeline as a MeshLab script.
"""

from __future__ import annotations

import json
from pathlib import Path

from ..errors import FilterError
from ..filters.meshset import MeshSet
from ..filters.registry import get_filter
from ..io.surface import check_writable_file
from ..quality.summary import to_json_safe
from ..smoothing import DEFAULT_MAX_DISTANCE
from ..tet.improve.budget import DEFAULT_THRESHOLD
from ..tet.plots import plot_quality_histograms
from ..tet.quality import format_quality_summary, quality_summary
from .main import subcommand


def _add_arguments(p) -> None:
    p.add_argument("input", help="closed surface mesh (obj, ply, stl, off, ...) or tet mesh (.mesh, .vtu, .vtk, .msh, .node/.ele)")
    p.add_argument("-o", "--output", metavar="OUT", help="tet mesh to write (.vtu, .vtk, .mesh, .msh, .node, ...), metrics as cell data")
    p.add_argument("--mode", choices=["thesis", "quality"], default="thesis",
                   help="TetGen preset: 'thesis' (no quality switches, volume bound only: pYa<V>O0) "
                   "or 'quality' (pq1.414a<V>); default thesis")
    p.add_argument("--max-volume", type=float, default=0.0,
                   help="TetGen volume bound (0: regular tet of the mean surface edge length)")
    p.add_argument("--switches", default="", help="TetGen switches, replacing the preset")
    p.add_argument("--improve", action="store_true",
                   help="run apply_tet_mesh_improvement (smoothing, flips, node operators) before measuring")
    p.add_argument("--boundary", choices=["frozen", "slide", "surface", "remesh"], default="frozen",
                   help="with --improve: boundary triangles unchanged (default), sliding on planar parts, moving "
                   "on the input boundary surface within --max-distance (flips, splits, merges), or remeshed within "
                   "--max-distance and the inside tetrahedralized again (remesh: for long thin boundary triangles)")
    p.add_argument("--max-distance", type=float, default=0.0, metavar="PERCENT",
                   help="with --boundary surface or remesh: the boundary's largest distance from the input, both "
                   f"ways, in percent of the bounding-box diagonal (0: the default, {100 * DEFAULT_MAX_DISTANCE:g}%%)")
    p.add_argument("--target", type=float, default=DEFAULT_THRESHOLD, metavar="Q",
                   help="with --improve: work on the tets below quality Q (1: the regular tet; default "
                   f"{DEFAULT_THRESHOLD:g}, about 35 deg of dihedral; 0.6, about 42 deg, takes longer) until none is "
                   "left or the time limit")
    p.add_argument("--max-time", type=float, default=0.0, metavar="S",
                   help="with --improve: time limit in seconds (0: the default budget, which grows with the mesh)")
    p.add_argument("--ply", metavar="PREFIX",
                   help="write PREFIX_boundary.ply and PREFIX_worst.ply for MeshLab (tet quality as face quality "
                   "and face colour)")
    p.add_argument("--mlp", metavar="PREFIX",
                   help="write those two PLYs and PREFIX.mlp, a MeshLab project with both as layers")
    p.add_argument("--histogram", metavar="FILE.png", help="save min-dihedral and radius-ratio histograms")
    p.add_argument("--save-script", metavar="OUT.mlx", help="write the filters applied as a MeshLab script")
    p.add_argument("--json", action="store_true", help="print the quality summary as JSON")
    p.add_argument("-q", "--quiet", action="store_true", help="print nothing but errors")


VOLUME_SUFFIXES = {".mesh", ".meshb", ".vtu", ".vtk", ".msh", ".node", ".ele", ".inp", ".xdmf", ".vol", ".su2"}


@subcommand("tet", "Make (TetGen), improve, measure and export a tetrahedral mesh.")(_add_arguments)
def run_tet(args) -> int:

    for path, exts in ((args.histogram, (".png",)), (args.save_script, (".mlx",))):
        if path:
            check_writable_file(path, exts)
    if args.output:
        check_writable_file(args.output)
    if args.mlp:
        check_writable_file(f"{args.mlp}.mlp", (".mlp",))
    ms = MeshSet(verbose=not args.quiet, quiet=args.quiet)
    if Path(args.input).suffix.lower() in VOLUME_SUFFIXES:
        ms.load_tetrahedral_mesh(file_name=args.input)
    else:
        ms.load_new_mesh(args.input)
        ms.generate_tetrahedral_mesh(mode=args.mode, max_volume=args.max_volume, switches=args.switches)
    input_tet = ms.current_tet_mesh()
    before = quality_summary(input_tet)
    after = None
    if args.improve:
        if get_filter("apply_tet_mesh_improvement") is None:
            raise FilterError("--improve needs the filter apply_tet_mesh_improvement, which is not available")
        if args.max_distance < 0:
            raise FilterError(f"--max-distance must be a percentage >= 0, got {args.max_distance}")
        import pymeshlab

        if not 0.05 <= args.target <= 0.95:
            raise FilterError(f"--target must be a quality in [0.05, 0.95], got {args.target}")
        if args.max_time < 0:
            raise FilterError(f"--max-time must be >= 0 seconds, got {args.max_time}")
        ms.apply_tet_mesh_improvement(verbose=not args.quiet, boundary=args.boundary,
                                      max_distance=pymeshlab.PercentageValue(args.max_distance),
                                      quality_target=args.target, max_time=args.max_time)
        after = quality_summary(ms.current_tet_mesh())
    if args.output:
        ms.save_tetrahedral_mesh(file_name=args.output)
    plys = None
    prefix = args.ply or args.mlp
    if prefix:
        plys = ms.save_tet_quality_ply(file_name=f"{prefix}_boundary.ply", worst_file_name=f"{prefix}_worst.ply",
                                       project_file_name=f"{args.mlp}.mlp" if args.mlp else "")
    if args.histogram:
        if after is None:
            plot_quality_histograms(input_tet, args.histogram, labels=["input"])
        else:
            plot_quality_histograms([input_tet, ms.current_tet_mesh()], args.histogram, labels=["before", "after"])
    if args.save_script:
        ms.save_filter_script(args.save_script)
    if args.json:
        print(json.dumps(to_json_safe(before if after is None else {"before": before, "after": after}), indent=2))
    elif not args.quiet:
        print(format_quality_summary(before, after))
        for path in (args.output, plys and plys["file_name"], plys and plys["worst_tets"] and plys["worst_file_name"],
                     plys and plys.get("project_file_name"), args.histogram, args.save_script):
            if path:
                print(f"saved {path}")
        if plys:
            print(f"PLY {plys['colors']}")
    return 0
