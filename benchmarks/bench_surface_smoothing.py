"""Benchmark: surface smoothing with immediate Delaunay flipping against pymeshlab and trimesh.

Inputs
    ``square``  planar Delaunay triangulation of 300 random points in the unit square plus
                44 boundary points (the thesis's 2D case, sec. 4.1);
    ``torus``   a ~20k-face marching-cubes bumpy torus (``bumpy_torus_isosurface(0.05)``);
    every mesh of ``../shared/meshes/surface`` (skipped with a message if absent), after
    merging duplicate and nearly coincident vertices (``featuretype.stl`` is a triangle soup).

Runs per input (every tool's budget as stated; every run timed in memory around the one call)
    pymeshlab ``meshing_isotropic_explicit_remeshing`` with splitflag=False, collapseflag=False
    (swap + smooth + reproject only, 10 iterations: its default); pymeshlab
    ``apply_coord_laplacian_smoothing`` (3 steps, its default); trimesh ``filter_laplacian``
    (10 iterations, with the volume constraint on closed meshes); ours, every method of
    :data:`meshlab_smooth.smoothing.METHODS` with and without Delaunay flips at its defaults
    (``<method>+flips`` / ``<method>``: up to 50 sweeps, stopped by the tolerance or the stall rule,
    then the polish pass; the default ``max_distance``, 2e-3 of the diagonal, two-sided);
    ``equal_distance``: ``BEST_METHOD`` with flips and ``max_distance`` set to pymeshlab's
    two-sided distance on that mesh (the same shape budget as pymeshlab's remeshing; its
    sequential-schedule twin ``equal_distance_sequential`` without ``--quick``); ``unbounded``:
    the same without a distance bound (what the bound costs).

Columns
    min angle, p1 of the min angle, share of triangles under 30 degrees, max angle, max radius
    ratio; the distances from the result to the input (``to in``) and from the input to the
    result (``to res``), both on dense samples (vertices and a 6 x 6 barycentric grid on every face,
    exact point-surface distances: :mod:`meshlab_smooth.surface.distance`), as fractions of the
    input's bounding-box diagonal; from the input's feature edges (dihedral > 60 degrees, sampled
    every 1/10 of their length) to the result (``feat_h``: are features kept?); sweeps or
    iterations; seconds.

Speed case (``--meshes`` must include ``sphere1m``; on by default without ``--quick``)
    pymeshlab ``create_sphere(subdiv=8)`` (1.3M faces) with every vertex jittered tangentially by
    up to 0.3 edge lengths: pymeshlab's swap+smooth+reproject remeshing, 10 iterations; our full
    default run (``BEST_METHOD``, bounded, polish) on both cores and serially
    (``MESHLAB_SMOOTH_THREADS=1``), each in its own subprocess with its peak RSS.

Usage::

    python benchmarks/bench_surface_smoothing.py                  # everything (~30 min on 2 cores)
    python benchmarks/bench_surface_smoothing.py --quick          # square + torus, fewer runs
    python benchmarks/bench_surface_smoothing.py --meshes torus,wingnut.obj --methods odt,angle_based

Writes a table to stdout and JSON to benchmarks/results/surface_smoothing.json (or --out).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import resource
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
DEFAULT_OUT = HERE / "results" / "surface_smoothing.json"
SHARED = ROOT.parent / "shared" / "meshes" / "surface"

#: the method the README names as the best (with flips and the polish pass)
BEST_METHOD = "odt"


def _rss_mb() -> float:
    """Peak resident memory of this process in MB. On Linux from VmHWM: getrusage's
    ru_maxrss survives exec, so a child started by a big parent would report the
    parent's peak (all three speed runs showed the parent's 1018 MB)."""
    try:
        with open("/proc/self/status") as fh:
            for line in fh:
                if line.startswith("VmHWM:"):
                    return float(line.split()[1]) / 1024.0
    except OSError:
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


# ------------------------------------------------------------------ inputs
def load_input(name: str):
    """The SurfaceMesh called ``name`` (square, torus, sphere1m or a file of the shared folder)."""
    from meshlab_smooth.samples.generators import bumpy_torus_isosurface, square_delaunay

    if name == "square":
        return square_delaunay(n_interior=300, n_per_side=11, seed=0)
    if name == "torus":
        return bumpy_torus_isosurface(voxel_size=0.05)
    if name == "sphere1m":
        return jittered_sphere(8)
    import pymeshlab

    from meshlab_smooth.surface.convert import from_pymeshlab

    ms = pymeshlab.MeshSet()
    ms.load_new_mesh(str(SHARED / name))
    ms.meshing_remove_duplicate_vertices()
    ms.meshing_merge_close_vertices(threshold=pymeshlab.PercentageValue(0.001))
    ms.meshing_remove_duplicate_faces()
    ms.meshing_remove_null_faces()
    ms.meshing_remove_unreferenced_vertices()
    return from_pymeshlab(ms.current_mesh())


def jittered_sphere(subdiv: int, jitter: float = 0.3, seed: int = 0):
    """pymeshlab's icosphere, every vertex moved tangentially by up to ``jitter`` edge lengths."""
    import pymeshlab

    from meshlab_smooth.surface.mesh import SurfaceMesh

    ms = pymeshlab.MeshSet()
    ms.create_sphere(subdiv=subdiv)
    m = ms.current_mesh()
    V = np.array(m.vertex_matrix())
    F = np.array(m.face_matrix(), dtype=np.int64)
    h = float(np.linalg.norm(V[F[:, 1]] - V[F[:, 0]], axis=1).mean())
    rng = np.random.default_rng(seed)
    n = V / np.linalg.norm(V, axis=1, keepdims=True)
    d = rng.uniform(-1.0, 1.0, V.shape) * (jitter * h)
    d -= np.einsum("ij,ij->i", d, n)[:, None] * n
    W = V + d
    W /= np.linalg.norm(W, axis=1, keepdims=True)
    return SurfaceMesh(W, F)


# ------------------------------------------------------------------ measures
def distances(reference, result) -> tuple[float, float]:
    """(result to input, input to result) on dense samples, as fractions of the input's diagonal."""
    from meshlab_smooth.surface.distance import two_sided_distance

    diag = reference.bounding_box_diagonal
    to_input, to_result = two_sided_distance(result, reference)
    return to_input / diag, to_result / diag


def feature_hausdorff(reference, result, angle: float = 60.0) -> float | None:
    """Largest distance from points on the input's sharp edges to the result surface (/ diagonal)."""

    from meshlab_smooth.surface.features import edge_dihedral_angles
    from meshlab_smooth.surface.projection import InputSurface

    sharp = (edge_dihedral_angles(reference) > angle) & (reference.edge_face_count == 2)
    if not sharp.any():
        return None
    E = reference.edges[sharp]
    t = np.linspace(0.0, 1.0, 11)
    P = (reference.vertices[E[:, 0], None, :] * (1 - t)[None, :, None]
         + reference.vertices[E[:, 1], None, :] * t[None, :, None]).reshape(-1, 3)
    best = InputSurface(result.vertices, result.faces).distances(P)
    return float(best.max() / reference.bounding_box_diagonal)


def quality_row(reference, result) -> dict:
    from meshlab_smooth.quality.triangle import all_triangle_metrics

    m = all_triangle_metrics(result.vertices, result.faces)
    a = m["min_angle"]
    to_input, to_result = distances(reference, result)
    return {
        "min_angle": float(a.min()),
        "p1_min_angle": float(np.percentile(a, 1, method="lower")),
        "under_30": float((a < 30.0).mean()),
        "max_angle": float(m["max_angle"].max()),
        "max_radius_ratio": float(m["radius_ratio"].max()),
        "to_input": to_input,
        "to_result": to_result,
        "hausdorff": max(to_input, to_result),
        "feature_hausdorff": feature_hausdorff(reference, result),
        "euler_ok": bool(result.euler_characteristic == reference.euler_characteristic
                         and result.is_manifold and result.n_vertices == reference.n_vertices),
    }


# ------------------------------------------------------------------ runners
def run_ours(surface, method, flips, **kw):
    from meshlab_smooth.smoothing import smooth_surface

    t0 = time.perf_counter()
    out, stats = smooth_surface(surface, method=method, delaunay_flips=flips, **kw)
    return out, {"iterations": stats["iterations"], "seconds": time.perf_counter() - t0,
                 "flips": stats["total_flips"]}


def run_pymeshlab(surface, filter_name, **kw):
    import pymeshlab

    from meshlab_smooth.surface.convert import from_pymeshlab, to_pymeshlab

    ms = pymeshlab.MeshSet()
    ms.add_mesh(to_pymeshlab(surface))
    t0 = time.perf_counter()
    getattr(ms, filter_name)(**kw)
    dt = time.perf_counter() - t0
    return from_pymeshlab(ms.current_mesh()), {"iterations": kw.get("iterations", kw.get("stepsmoothnum")),
                                               "seconds": dt}


def run_trimesh(surface):
    import trimesh.smoothing

    from meshlab_smooth.surface.convert import from_trimesh, to_trimesh

    tm = to_trimesh(surface)
    t0 = time.perf_counter()
    # the volume constraint needs a closed mesh (an open one has no volume)
    trimesh.smoothing.filter_laplacian(tm, volume_constraint=bool(tm.is_watertight))
    dt = time.perf_counter() - t0
    return from_trimesh(tm), {"iterations": 10, "seconds": dt}


def bench_mesh(name, methods, quick, log):
    surface = load_input(name)
    from meshlab_smooth.smoothing.framework import check_input

    try:
        check_input(surface, name=name)
    except Exception as exc:  # an input we cannot smooth: say so, keep going
        log(f"  {name}: skipped ({exc})")
        return []
    planar = surface.planar_frame() is not None
    rows = []
    diag = surface.bounding_box_diagonal

    def add(label, result, info, **extra):
        row = {"mesh": name, "run": label, **quality_row(surface, result), **info, **extra}
        rows.append(row)
        log(format_row(row))

    out, info = run_pymeshlab(surface, "meshing_isotropic_explicit_remeshing", splitflag=False,
                              collapseflag=False, iterations=10)
    add("pymeshlab_isotropic", out, info)
    iso_h = rows[-1]["hausdorff"]
    out, info = run_pymeshlab(surface, "apply_coord_laplacian_smoothing", stepsmoothnum=3)
    add("pymeshlab_laplacian", out, info)
    out, info = run_trimesh(surface)
    add("trimesh_laplacian", out, info)
    kw = {"iterations": 20} if quick else {}
    for method in methods:
        for flips in (True, False):
            out, info = run_ours(surface, method, flips, **kw)
            add(f"{method}{'+flips' if flips else ''}", out, info)
    if planar:
        return rows  # planar meshes stay in their plane: no distance to compare
    # the same shape budget as pymeshlab's remeshing: its two-sided distance
    limit = iso_h * diag if iso_h > 0 else None
    if limit is not None:
        out, info = run_ours(surface, BEST_METHOD, True, max_distance=limit, **kw)
        add("equal_distance", out, info, max_distance=iso_h)
        if not quick:
            out, info = run_ours(surface, BEST_METHOD, True, max_distance=limit, schedule="sequential")
            add("equal_distance_sequential", out, info, max_distance=iso_h)
    out, info = run_ours(surface, BEST_METHOD, True, max_distance=math.inf, **kw)
    add("unbounded", out, info)
    return rows


# ------------------------------------------------------------------ speed case
def speed_child(kind: str, path: str) -> None:
    """Run one speed case in this process (input read from ``path``) and print one JSON line."""
    from meshlab_smooth.surface.mesh import SurfaceMesh

    data = np.load(path)
    surface = SurfaceMesh(data["V"], data["F"])
    del data
    rss0 = _rss_mb()
    if kind == "pymeshlab":
        out, info = run_pymeshlab(surface, "meshing_isotropic_explicit_remeshing", splitflag=False,
                                  collapseflag=False, iterations=10)
        seconds = info["seconds"]
    else:
        from meshlab_smooth.smoothing import smooth_surface

        # warm up the numba kernels (or load them from the cache) outside the timing
        smooth_surface(jittered_sphere(2), method=BEST_METHOD, iterations=2)
        t0 = time.perf_counter()
        out, stats = smooth_surface(surface, method=BEST_METHOD)
        seconds = time.perf_counter() - t0
    print(json.dumps({"kind": kind, "faces": surface.n_faces, "seconds": seconds, "peak_rss_mb": _rss_mb(),
                      "rss_after_input_mb": rss0}))


def bench_speed(log, subdiv: int = 8) -> dict:
    """The 1M-face speed case: every run in its own subprocess, input from a .npz file."""
    import tempfile

    out = {"subdiv": subdiv}
    with tempfile.TemporaryDirectory() as tmp:
        path = str(Path(tmp) / f"sphere{subdiv}.npz")
        s = jittered_sphere(subdiv)
        np.savez(path, V=s.vertices, F=s.faces)
        del s
        for kind in ("pymeshlab", "ours", "ours_serial"):
            cmd = [sys.executable, str(Path(__file__).resolve()), "--speed-child", kind, "--speed-input", path]
            env = dict(os.environ, MESHLAB_SMOOTH_THREADS="1") if kind == "ours_serial" else None
            proc = subprocess.run(cmd, capture_output=True, text=True, env=env)
            if proc.returncode != 0:
                log(f"  speed case {kind} failed: {proc.stderr.strip().splitlines()[-1:]}")
                continue
            rec = json.loads(proc.stdout.strip().splitlines()[-1])
            out[kind] = rec
            what = "10 iterations" if kind == "pymeshlab" else "full default run"
            log(f"  {kind:>11}: {rec['faces']} faces, {what} {rec['seconds']:.2f} s, "
                f"peak RSS {rec['peak_rss_mb']:.0f} MB (after reading the input {rec['rss_after_input_mb']:.0f} MB)")
    if "pymeshlab" in out and "ours" in out:
        out["ratio_ours_to_pymeshlab"] = out["ours"]["seconds"] / out["pymeshlab"]["seconds"]
        log(f"  ours / pymeshlab time: {out['ratio_ours_to_pymeshlab']:.2f} (target <= 1)")
    return out


# ------------------------------------------------------------------ table
#: (key, header, width, format) of the table columns
COLUMNS = [("mesh", "mesh", 18, "{:<18}"), ("run", "run", 27, "{:<27}"), ("min_angle", "min", 6, "{:>6.2f}"),
           ("p1_min_angle", "p1", 6, "{:>6.2f}"), ("under_30", "<30deg", 7, "{:>7.2%}"),
           ("max_angle", "max", 6, "{:>6.1f}"), ("max_radius_ratio", "max RR", 8, "{:>8.3g}"),
           ("to_input", "to in", 8, "{:>8.2e}"), ("to_result", "to res", 8, "{:>8.2e}"),
           ("feature_hausdorff", "feat H", 8, "{:>8.2e}"), ("iterations", "it", 4, "{:>4}"),
           ("seconds", "s", 7, "{:>7.2f}")]


def format_row(row: dict) -> str:
    cells = []
    for key, _, width, fmt in COLUMNS:
        v = row.get(key)
        cells.append(f"{'-':>{width}}" if v is None else fmt.format(v))
    return " ".join(cells)


def header() -> str:
    return " ".join(f"{h:<{w}}" if i < 2 else f"{h:>{w}}" for i, (_, h, w, _) in enumerate(COLUMNS))


#: the organic (smooth, scanned or sculpted) benchmark meshes of the default-run targets
ORGANIC = ("torus", "blub.obj", "bob.obj", "hand_lowres.obj", "mountain.obj", "spot.obj")


def targets(rows, speed) -> dict:
    """Which benchmark targets are met (see the issues), per mesh."""
    by = {}
    for r in rows:
        by.setdefault(r["mesh"], {})[r["run"]] = r
    default = f"{BEST_METHOD}+flips"
    t = {}
    if default in by.get("square", {}):
        t["square_min_angle_ge_30"] = bool(by["square"][default]["min_angle"] >= 30)
    organic = {m: bool(runs[default]["hausdorff"] <= 2e-3 and runs[default]["min_angle"] >= 30)
               for m, runs in by.items() if m in ORGANIC and default in runs}
    if organic:
        t["organic_default_hausdorff_le_2e-3_and_min_angle_ge_30"] = organic
    equal, speed_ok = {}, {}
    for mesh, runs in by.items():
        p = runs.get("pymeshlab_isotropic")
        if p is None:
            continue
        if "equal_distance" in runs:
            b = runs["equal_distance"]
            equal[mesh] = bool(b["min_angle"] > p["min_angle"] and b["hausdorff"] <= p["hausdorff"] * (1 + 1e-9))
        if default in runs:
            speed_ok[mesh] = bool(runs[default]["seconds"] <= 1.5 * p["seconds"])
    if equal:
        t["higher_min_angle_at_pymeshlab_distance"] = equal
    if speed_ok:
        t["default_within_1.5x_pymeshlab_time"] = speed_ok
    if speed.get("ratio_ours_to_pymeshlab") is not None:
        t["sphere1m_default_run_no_slower_than_pymeshlab_10_iterations"] = bool(speed["ratio_ours_to_pymeshlab"] <= 1.0)
    return t


def main(argv=None) -> int:
    from meshlab_smooth.smoothing import METHODS

    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--quick", action="store_true", help="square and torus only, 20 iterations, no speed case")
    p.add_argument("--meshes", help="comma-separated: square, torus, sphere1m, shared file names, or 'shared'")
    p.add_argument("--methods", help=f"comma-separated subset of {','.join(METHODS)}")
    p.add_argument("--out", default=str(DEFAULT_OUT), help="JSON output path")
    p.add_argument("--speed-child", help=argparse.SUPPRESS)
    p.add_argument("--speed-input", help=argparse.SUPPRESS)
    p.add_argument("--subdiv", type=int, default=8, help="sphere subdivision level of the speed case (8: 1.3M faces)")
    args = p.parse_args(argv)
    if args.speed_child:
        speed_child(args.speed_child, args.speed_input)
        return 0
    methods = list(METHODS) if not args.methods else [m.strip() for m in args.methods.split(",")]
    shared = sorted(x.name for x in SHARED.iterdir()) if SHARED.is_dir() else []
    if args.meshes:
        meshes = []
        for m in args.meshes.split(","):
            meshes += shared if m == "shared" else [m]
    else:
        meshes = ["square", "torus"] + ([] if args.quick else shared + ["sphere1m"])
    if not SHARED.is_dir() and not args.quick:
        print(f"shared meshes not found at {SHARED}: skipping them")

    def log(line):
        print(line, flush=True)

    log(header())
    rows = []
    speed = {}
    for name in meshes:
        if name == "sphere1m":
            log(f"speed case (create_sphere(subdiv={args.subdiv}), jittered):")
            speed = bench_speed(log, args.subdiv)
            continue
        if name not in ("square", "torus") and not (SHARED / name).exists():
            log(f"  {name}: not found in {SHARED}, skipped")
            continue
        rows += bench_mesh(name, methods, args.quick, log)
    result = {
        "machine": {"python": platform.python_version(), "platform": platform.platform()},
        "best_method": BEST_METHOD,
        "rows": rows,
        "speed": speed,
        "targets": targets(rows, speed),
        "command": " ".join([Path(sys.argv[0]).name] + (argv if argv is not None else sys.argv[1:])),
    }
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(result, indent=1, default=lambda o: None if isinstance(o, float) and
                              not math.isfinite(o) else o))
    log(f"targets: {json.dumps(result['targets'])}")
    log(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
