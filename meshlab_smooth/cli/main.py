"""The ``meshlab-smooth`` command line.

``meshlab-smooth -i IN -o OUT -s SCRIPT.mlx`` runs a MeshLab filter script the way
MeshLab's former ``meshlabserver`` did (each ``-i`` a layer, the script over the
set, the current layer saved to ``-o``) and prints the before/after triangle
quality. Subcommands: ``quality``, ``filters`` and those registered in
:data:`SUBCOMMANDS` (``tet``, ``study``, ``batch`` as they land).

A user mistake is one line on stderr and exit code 2, never a traceback.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Callable, Sequence

from ..errors import MeshLabSmoothError
from ..filters.catalog import filter_parameter_list_text
from ..filters.meshset import MeshSet
from ..filters.registry import get_filter, native_filter_names, our_filters
from ..filters.script import read_filter_script
from ..io.project import PROJECT_EXTENSION, is_project, project_layers
from ..io.surface import check_writable, check_writable_file
from ..quality.histogram import save_quality_histograms
from ..quality.summary import compare_summaries, format_summary, to_json_safe, triangle_quality_summary

PROG = "meshlab-smooth"

#: name -> (help, add_arguments(parser), run(args) -> exit code); other modules add theirs
SUBCOMMANDS: dict[str, tuple[str, Callable[[argparse.ArgumentParser], None], Callable[[argparse.Namespace], int]]] = {}


def subcommand(name: str, help: str):
    """Register ``run`` (decorated) with ``add_arguments`` as subcommand ``name``."""

    def decorate(add_arguments):
        def with_run(run):
            SUBCOMMANDS[name] = (help, add_arguments, run)
            return run

        return with_run

    return decorate


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, exit 2 (argparse's code)
        self.exit(2, f"{self.prog}: error: {message}\n")


# -- meshlabserver mode --------------------------------------------------------
def _server_parser() -> argparse.ArgumentParser:
    p = _Parser(
        prog=PROG,
        description="Run a MeshLab filter script (.mlx) on meshes, like meshlabserver. "
        f"Subcommands: {', '.join(['quality', 'filters'] + sorted(SUBCOMMANDS))} "
        f"(see '{PROG} SUBCOMMAND --help').",
    )
    p.add_argument("-i", "--input", action="append", required=True, metavar="IN",
                   help="input mesh (repeat for several layers) or MeshLab project (.mlp: all its layers)")
    p.add_argument("-o", "--output", metavar="OUT",
                   help="where to save the current layer after the script; a .mlp saves every layer as a "
                   "MeshLab project (layer meshes written beside it)")
    p.add_argument("-s", "--script", metavar="SCRIPT.mlx", help="MeshLab filter script to run")
    p.add_argument("--save-script", metavar="OUT.mlx", help="also write the filters applied as a MeshLab script")
    p.add_argument("--json", action="store_true", help="print the before/after quality summaries as JSON")
    p.add_argument("-q", "--quiet", action="store_true", help="print nothing but errors")
    return p


def _run_server(argv: Sequence[str]) -> int:
    args = _server_parser().parse_args(argv)

    steps = read_filter_script(args.script) if args.script else []
    project_out = bool(args.output) and is_project(args.output)
    if args.output:
        # fail before the work, not after it
        check_writable_file(args.output, (PROJECT_EXTENSION,)) if project_out else check_writable(args.output)
    ms = MeshSet(verbose=not args.quiet, quiet=args.quiet)
    for path in args.input:
        ms.load_project(path) if is_project(path) else ms.load_new_mesh(path)
    before = triangle_quality_summary(ms.current_surface())
    ms.run_filter_steps(steps)
    after = triangle_quality_summary(ms.current_surface())
    notes = []
    if project_out:
        protect = {Path(p) for p in args.input}
        for path in args.input:
            if is_project(path):
                protect |= {e["file"] for e in project_layers(path)}
        notes = ms.save_project(args.output, protect=protect)
    elif args.output:
        ms.save_current_mesh(args.output)
    if args.save_script:
        ms.save_filter_script(args.save_script)
    if args.json:
        print(json.dumps({"before": to_json_safe(before), "after": to_json_safe(after)}, indent=2))
    elif not args.quiet:
        print(compare_summaries(before, after, metrics=("min_angle", "max_angle", "radius_ratio")))
        if args.output:
            print(f"saved {args.output}" + (f" ({ms.mesh_number()} layers)" if project_out else ""))
        for note in notes:
            print(f"note: {note}")
    return 0


# -- quality -------------------------------------------------------------------
def _quality(argv: Sequence[str]) -> int:
    p = _Parser(prog=f"{PROG} quality",
                description="Print the triangle quality summary of a mesh, or compare two meshes "
                "(e.g. before and after smoothing).")
    p.add_argument("mesh", help="surface mesh file")
    p.add_argument("after", nargs="?", help="a second mesh to compare with the first (before -> after)")
    p.add_argument("--json", action="store_true", help="print the summary (or both) as JSON")
    p.add_argument("--histogram", metavar="FILE.png",
                   help="save min-angle and radius-ratio histograms (side by side for two meshes)")
    args = p.parse_args(argv)

    if args.histogram:
        check_writable_file(args.histogram, (".png",))
    surfaces = []
    for path in [args.mesh] + ([args.after] if args.after else []):
        ms = MeshSet()
        ms.load_new_mesh(path)
        surfaces.append(ms.current_surface())
    summaries = [triangle_quality_summary(s) for s in surfaces]
    if args.histogram:
        save_quality_histograms(args.histogram, surfaces[0], surfaces[1] if args.after else None)
    if args.json:
        data = summaries[0] if not args.after else {"before": summaries[0], "after": summaries[1]}
        print(json.dumps(to_json_safe(data), indent=2))
    elif args.after:
        print(compare_summaries(*summaries))
    else:
        print(format_summary(summaries[0]))
    return 0


# -- filters -------------------------------------------------------------------
def _filters(argv: Sequence[str]) -> int:
    p = _Parser(prog=f"{PROG} filters",
                description="List meshlab_smooth's filters, or show one filter's parameters (ours or native).")
    p.add_argument("name", nargs="?", help="filter name")
    p.add_argument("--native", action="store_true", help="also list pymeshlab's native filters")
    args = p.parse_args(argv)

    if args.name:
        spec = get_filter(args.name)
        if spec is not None:
            print(f"{spec.name}  [{spec.display_name}]\n{spec.description}\n")
        print(filter_parameter_list_text(args.name))
        return 0
    for spec in our_filters():
        print(f"{spec.name:50s} {spec.display_name}")
    if args.native:
        for name in native_filter_names():
            print(f"{name:50s} (native pymeshlab)")
    return 0


def _load_subcommand_modules() -> None:
    """Import the modules that register further subcommands (skip ones not written yet)."""
    import importlib

    for module in ("meshlab_smooth.cli.tet_command", "meshlab_smooth.cli.study_command",
                   "meshlab_smooth.cli.batch_command", "meshlab_smooth.cli.warmup_command"):
        try:
            importlib.import_module(module)
        except ModuleNotFoundError as exc:
            if exc.name != module:
                raise


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    _load_subcommand_modules()
    builtin = {"quality": _quality, "filters": _filters}
    try:
        if argv and argv[0] in builtin:
            return builtin[argv[0]](argv[1:])
        if argv and argv[0] in SUBCOMMANDS:
            help_text, add_arguments, run = SUBCOMMANDS[argv[0]]
            p = _Parser(prog=f"{PROG} {argv[0]}", description=help_text)
            add_arguments(p)
            return run(p.parse_args(argv[1:]))
        return _run_server(argv)
    except MeshLabSmoothError as exc:
        print(f"{PROG}: error: {' '.join(str(exc).split())}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # output piped into head & co.
        sys.stderr.close()
        return 0


if __name__ == "__main__":  # pragma: no cover
    # run the imported module's main: subcommands register into that copy, not __main__
    from meshlab_smooth.cli.main import main as _main

    sys.exit(_main())
