"""``run_study``: every smoother with and without flips on every input, measured, reported.

Re-runs the experiments of "A Comparative Study of Mesh Smoothing Methods with
Flipping in 2D and 3D" (ch. 4: Tables 4.1-4.4, Figures 4.1-4.4) on any meshes:
speed (seconds, sweeps to converge, moves, flips), quality (smallest angle / dihedral
and radius-ratio distributions, slivers, the solid-angle paper's solid angles), grading
(:mod:`meshlab_smooth.study.grading`) and Good / Medium / Poor labels
(:mod:`meshlab_smooth.study.labels`). Writes ``report.md``, ``results.json`` and
PNG figures into the output folder (:mod:`meshlab_smooth.study.report`).

Same seed, same inputs -> the same numbers, except seconds and the Speed labels
derived from them.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from meshlab_smooth.errors import FilterError, MeshInputError, MeshLabSmoothError
from meshlab_smooth.smoothing.framework import check_input
from meshlab_smooth.study import runners
from meshlab_smooth.study.figures import save_comparison_figure
from meshlab_smooth.study.findings import check_findings
from meshlab_smooth.study.grading import grading_metrics
from meshlab_smooth.study.inputs import StudyInput, default_inputs, load_input
from meshlab_smooth.study.labels import relative_labels
from meshlab_smooth.study.measures import element_values, quality_numbers
from meshlab_smooth.study.report import FLIP_TITLES, build_tables, write_report


@dataclass
class StudyResult:
    """What :func:`run_study` did.

    Attributes
    ----------
    out_dir : Path
        The output folder.
    report : Path
        ``out_dir/report.md``.
    results_json : Path
        ``out_dir/results.json``.
    figures : list of Path
        The PNG figures.
    data : dict
        The content of results.json (inputs, runs, tables, findings, settings).
    seconds : float
        Wall time of the whole study.
    """

    out_dir: Path
    report: Path
    results_json: Path
    figures: list = field(default_factory=list)
    data: dict = field(default_factory=dict)
    seconds: float = 0.0

    @property
    def runs(self) -> list[dict]:
        return self.data.get("runs", [])

    def run(self, input_name: str, method: str, flip_mode: str) -> dict:
        """The run record of one input, method and flip mode."""
        for r in self.runs:
            if (r["input"], r["method"], r["flip_mode"]) == (input_name, method, flip_mode):
                return r
        raise KeyError((input_name, method, flip_mode))


def normalize_methods(methods) -> list[str] | None:
    """Method names as the engines spell them; None for all. Raises FilterError for unknown names."""
    if methods is None:
        return None
    if isinstance(methods, str):
        methods = [m for m in methods.replace(",", " ").split() if m]
    known = list(dict.fromkeys(runners.surface_methods() + runners.tet_methods()))
    out = []
    for m in methods:
        key = str(m).strip().lower().replace("-", "_").replace(" ", "_")
        if key not in known:
            raise FilterError(f"unknown smoothing method {m!r}; known methods: {', '.join(known)}")
        if key not in out:
            out.append(key)
    if not out:
        raise FilterError("no smoothing method given")
    return out


def _unique_names(inputs: list[StudyInput]) -> None:
    seen: dict[str, int] = {}
    for inp in inputs:
        base = "".join(c if c.isalnum() or c in "-_." else "_" for c in inp.name) or "mesh"
        k = seen.get(base, 0)
        seen[base] = k + 1
        inp.name = base if k == 0 else f"{base}_{k + 1}"


def _check_smoothable(inp: StudyInput) -> None:
    """Fail before the long runs on a triangle mesh the smoother would refuse."""
    if inp.kind == "tet":
        if len(inp.mesh.interior_vertices) == 0:
            raise MeshInputError(f"{inp.source or inp.name}: the tet mesh has no interior vertex to smooth")
        return

    check_input(inp.mesh, name=inp.source or inp.name)


def run_study(inputs=None, methods=None, out_dir="study_out", seed: int = 0, iterations: int | None = None,
              tolerance: float = runners.TOLERANCE, tets: bool = False, max_volume: float | None = None,
              volume_factor: float = 1.0,
              figures: bool = True, progress: bool = True, command: str | None = None) -> StudyResult:
    """Run the comparison study and write its report.

    Parameters
    ----------
    inputs : sequence or None, default None
        Paths (surface or volume files), SurfaceMesh / TetMesh objects or
        :class:`~meshlab_smooth.study.inputs.StudyInput`; None or empty: the default set
        (:func:`~meshlab_smooth.study.inputs.default_inputs`).
    methods : sequence of str, str or None, default None
        Smoothing methods (comma or space separated in a string); None: every method of
        each engine. A method only one engine has runs only on that engine's inputs.
    out_dir : str or Path, default "study_out"
        Output folder (created).
    seed : int, default 0
        Seed of the vertex visiting order of the triangle smoother.
    iterations : int or None, default None
        Sweep budget of every run; None: 50 for triangle meshes, 10 for tet meshes.
    tolerance : float, default 1e-3
        Convergence: largest move of a sweep below this times the mean edge length.
    tets : bool, default False
        Study surface files as the TetGen (thesis mode) tet mesh of their inside; they must be closed.
    max_volume : float or None, default None
        TetGen volume bound with ``tets`` (None: ``volume_factor`` times the regular tet of the
        mean surface edge).
    volume_factor : float, default 1.0
        See ``max_volume``.
    figures : bool, default True
        Write the PNG figures.
    progress : bool, default True
        Show a tqdm progress bar over the runs.
    command : str or None, default None
        The command line to quote in the report (default: the equivalent ``meshlab-smooth study`` call).

    Returns
    -------
    StudyResult

    Raises
    ------
    MeshInputError
        Missing / unreadable input, an open surface with ``tets``, a mesh the smoothers refuse,
        or an output folder that cannot be created.
    FilterError
        Unknown method, or a bad iteration count / tolerance.
    """
    t_start = time.perf_counter()
    if iterations is not None and int(iterations) < 1:
        raise FilterError(f"iterations must be >= 1, got {iterations}")
    if not (tolerance >= 0 and math.isfinite(tolerance)):
        raise FilterError(f"tolerance must be a finite number >= 0, got {tolerance}")
    wanted = normalize_methods(methods)
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise MeshInputError(f"{out}: exists and is not a folder")
    items = list(inputs) if inputs is not None else []
    used_default = not items
    study_inputs = default_inputs() if used_default else [
        load_input(item, tets=tets, max_volume=max_volume, volume_factor=volume_factor, index=i) for i, item in enumerate(items)]
    _unique_names(study_inputs)
    for inp in study_inputs:
        _check_smoothable(inp)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise MeshInputError(f"{out}: cannot create the output folder: {exc}") from None

    plan = []
    for inp in study_inputs:
        avail = runners.methods_for(inp.kind)
        ms = [m for m in (wanted or avail) if m in avail]
        for m in ms:
            for mode in runners.FLIP_MODES[inp.kind]:
                plan.append((inp, m, mode))
    if not plan:
        raise FilterError(f"none of the methods {wanted} exists for the inputs' kinds "
                          f"({', '.join(sorted({i.kind for i in study_inputs}))})")
    budgets = {k: int(iterations) if iterations is not None else v for k, v in runners.DEFAULT_ITERATIONS.items()}

    input_records, originals = [], {}
    for inp in study_inputs:
        values = element_values(inp.kind, inp.mesh)
        originals[inp.name] = values
        input_records.append({
            "name": inp.name, "kind": inp.kind, "source": inp.source,
            "vertices": inp.n_vertices, "elements": inp.n_elements,
            "movable_vertices": _movable(inp),
            "iterations_budget": budgets[inp.kind],
            "original": quality_numbers(inp.kind, inp.mesh),
        })

    # compile the numba kernels before the clock runs, so no method is charged with it
    t_warm = time.perf_counter()
    runners.warm_up(plan)
    warm_seconds = time.perf_counter() - t_warm

    from tqdm import tqdm

    runs, meshes = [], {}
    bar = tqdm(plan, desc="study", unit="run", disable=not progress, dynamic_ncols=True)
    for inp, method, mode in bar:
        bar.set_postfix_str(f"{inp.name} {method} {mode}", refresh=False)
        rec = {"id": len(runs), "input": inp.name, "kind": inp.kind, "method": method, "flip_mode": mode,
               "error": None}
        try:
            if inp.kind == "tet":
                mesh, speed = runners.run_tet(inp.mesh, method, mode, budgets["tet"], tolerance)
            else:
                mesh, speed = runners.run_surface(inp.mesh, method, mode, budgets[inp.kind], tolerance, seed,
                                                  inp.source or inp.name)
        except MeshLabSmoothError as exc:  # one failing smoother must not lose the others' results
            rec["error"] = " ".join(str(exc).split())
            runs.append(rec)
            continue
        after_points = mesh.points if inp.kind == "tet" else mesh.vertices
        after_elements = mesh.tets if inp.kind == "tet" else mesh.faces
        rec["speed"] = speed
        rec["quality"] = quality_numbers(inp.kind, mesh)
        rec["grading"] = grading_metrics(inp.points, inp.elements, after_points, after_elements)
        runs.append(rec)
        meshes[rec["id"]] = (mesh, element_values(inp.kind, mesh))
    bar.close()
    _label(runs)


    settings = {
        "seed": int(seed), "iterations": budgets, "tolerance": float(tolerance),
        "methods": wanted, "default_inputs": used_default, "tets": bool(tets), "max_volume": max_volume,
        "volume_factor": float(volume_factor),
        "triangle_smoother": "smooth_surface(schedule='sequential', polish=False, boundary='fixed')",
        "tet_smoother": "smooth_tet_mesh(boundary='frozen'), one sweep per call",
        "warm_up_seconds": warm_seconds,
        "command": command or _command(items, wanted, out, seed, iterations, tets, max_volume, volume_factor),
    }
    data = {"format": "meshlab_smooth study results 1", "settings": settings, "inputs": input_records,
            "runs": runs}
    data["tables"] = build_tables(data)
    data["findings"] = check_findings(data)
    fig_paths = []
    if figures:
        fig_paths = _figures(out, study_inputs, runs, meshes, originals)
    data["figures"] = [p.name for p in fig_paths]
    report, results_json = write_report(out, data)
    return StudyResult(out_dir=out, report=report, results_json=results_json, figures=fig_paths, data=data,
                       seconds=time.perf_counter() - t_start)


def _movable(inp: StudyInput) -> int:
    if inp.kind == "tet":
        return int(len(inp.mesh.interior_vertices))
    return int(inp.mesh.n_vertices - np.count_nonzero(inp.mesh.boundary_vertices))


def _label(runs: list[dict]) -> None:
    """Good / Medium / Poor per input over all its runs (every method and flip mode)."""
    by_input: dict[str, list[dict]] = {}
    for r in runs:
        if r["error"] is None:
            by_input.setdefault(r["input"], []).append(r)
    for rs in by_input.values():
        speed = relative_labels([r["speed"]["seconds"] for r in rs], higher_is_better=False, log=True)
        quality = relative_labels([r["quality"]["quality_score"] for r in rs])
        grading = relative_labels([r["grading"]["score"] for r in rs])
        for r, s, q, g in zip(rs, speed, quality, grading):
            r["labels"] = {"speed": s, "quality": q, "grading": g}


def _command(items, methods, out, seed, iterations, tets, max_volume, volume_factor) -> str:
    parts = ["meshlab-smooth", "study"] + [str(i) for i in items if isinstance(i, (str, Path))]
    if methods:
        parts += ["--methods", ",".join(methods)]
    parts += ["--out", str(out), "--seed", str(seed)]
    if iterations is not None:
        parts += ["--iterations", str(iterations)]
    if tets:
        parts.append("--tets")
    if max_volume is not None:
        parts += ["--max-volume", f"{max_volume:g}"]
    if volume_factor != 1.0:
        parts += ["--volume-factor", f"{volume_factor:g}"]
    return " ".join(parts)


def _figures(out: Path, inputs, runs, meshes, originals) -> list[Path]:

    paths = []
    for inp in inputs:
        for mode in runners.FLIP_MODES[inp.kind]:
            rows = [("original", inp.mesh, originals[inp.name])]
            for r in runs:
                if r["input"] == inp.name and r["flip_mode"] == mode and r["id"] in meshes:
                    mesh, values = meshes[r["id"]]
                    rows.append((r["method"], mesh, values))
            if len(rows) == 1:
                continue
            path = out / f"fig_{inp.name}_{mode}.png"
            save_comparison_figure(path, inp.kind, rows, title=f"{inp.name}: smoothing {FLIP_TITLES[mode]}")
            paths.append(path)
    return paths
