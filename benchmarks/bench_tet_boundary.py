"""Benchmark: tet improvement with a boundary that moves, against MMG's surface optimisation.

Per input, at one boundary budget h (``--hausd``, default 1e-3 of the bounding-box diagonal):

* MMG ``-optim -hausd h -ar 30`` in memory through mmgpy (``MmgMesh3D.remesh(optim=1, hausd=h,
  ar=30)``: its surface and volume operators, ridges at 30 deg as ours), timed arrays in, arrays
  out; MMG's hausd is a target, not a bound, so when its boundary ends farther than h it runs again
  with hausd scaled down (``mmg_within``, up to :data:`MMG_RETRIES` times): the margin is taken at
  equal boundary distance, against that run;
* ours, ``improve_tet_mesh(boundary="surface", max_distance=h)`` at its defaults (feature angle
  30 deg, its own default time budget: nothing taken from MMG's run), timed the same way;
* ours with ``boundary="remesh"`` (the boundary remeshed within h / 2, the inside tetrahedralized
  again, then the surface mode with the rest), at its defaults, timed the same way;
* ours with the boundary frozen (the default mode), for what the moving boundary adds.

Every output is measured by one function: min dihedral, its 1st percentile, slivers (radius
ratio > 10), tets, seconds, and the two-sided distance between its boundary and the input's
(:func:`meshlab_smooth.surface.distance.two_sided_distance`: every vertex and a 28-point grid on
every face of each surface, exact distances to the other), as a fraction of the diagonal, and the
relative volume change. A run whose boundary ends farther than h
is marked; a missing peer is reported as "not run". Target (issue #16): at least 5 deg more min
dihedral than MMG at equal boundary distance (<= 1e-3 of the diagonal).

Inputs: capsule (a ring of long thin triangles on its cylinder) and the bench_tet_improvement
inputs spot, bob and blub (TetGen ``pYa<V>O0`` of ../shared/meshes/surface, skipped when absent),
plus two built here that the tet benchmark has not seen: a thin cylinder (40 long triangles around
its side) and a coarse torus (8 x 24 sections). With ``--only``, also CAD-like inputs (:data:`CAD`):
a hexagonal bar and a thin ring built here, and the shared CAD exports plate_holes, featuretype and
tray_bottom (TetGen ``pYa<V>O0`` as the others).

Usage::

    .venv/bin/python benchmarks/bench_tet_boundary.py [--only NAME ...] [--hausd 1e-3]

Not a timed test: results go to stdout (a table) and benchmarks/results/tet_boundary.json.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
import meshlab_smooth  # noqa: E402,F401  (before pymeshlab / mmgpy: numba's threading layer)
from bench_tet_improvement import capsule, measure, shared_surface  # noqa: E402

from meshlab_smooth.surface.distance import two_sided_distance  # noqa: E402
from meshlab_smooth.surface.mesh import SurfaceMesh  # noqa: E402
from meshlab_smooth.tet.mesh import TetMesh  # noqa: E402

RESULTS = Path(__file__).parent / "results" / "tet_boundary.json"
#: feature (ridge) angle of both tools, degrees
FEATURE_ANGLE = 30.0
#: the issue's margin over MMG, degrees of min dihedral
TARGET_MARGIN = 5.0
#: our moving-boundary modes, each compared with MMG
MOVING = ("surface", "remesh")
#: MMG runs with a smaller hausd when its output ends farther than the budget, at most this many
#: times (the hausd scaled by the budget over the distance reached, but at most halved per run)
MMG_RETRIES = 4
#: seconds after which an MMG run is stopped and reported as unfinished
MMG_TIMEOUT = 120


#: inputs run by default; ``--only`` also takes :data:`CAD` (the shared CAD exports and two CAD-like
#: solids built here: a hexagonal bar, a thin ring)
DEFAULT_INPUTS = ("capsule", "spot", "bob", "blub", "thin_cylinder", "torus")
CAD = ("hex_bar", "annulus_ring", "plate_holes", "featuretype", "tray_bottom")


def built(name: str) -> TetMesh | None:
    import trimesh

    from meshlab_smooth.tet.generate import default_max_volume, generate_tet_mesh

    if name == "thin_cylinder":
        s = trimesh.creation.cylinder(radius=0.25, height=3.0, sections=40)
    elif name == "torus":  # coarse
        s = trimesh.creation.torus(major_radius=1.0, minor_radius=0.3, major_sections=24, minor_sections=8)
    elif name == "hex_bar":
        s = trimesh.creation.cylinder(radius=0.5, height=6.0, sections=6)
    elif name == "annulus_ring":
        s = trimesh.creation.annulus(r_min=0.8, r_max=1.0, height=0.3, sections=48)
    else:  # a shared CAD export
        return shared_surface(name, suffix=".stl")
    v, f = s.vertices, s.faces
    return generate_tet_mesh(v, f, max_volume=default_max_volume(v, f), mode="thesis", name=name)


def boundary_distance(a: TetMesh, b: TetMesh) -> float:
    """Two-sided distance between the boundaries of ``a`` and ``b`` (absolute;
    :func:`meshlab_smooth.surface.distance.two_sided_distance` on their boundary surfaces)."""
    return max(two_sided_distance(SurfaceMesh(*a.boundary_surface()[:2]), SurfaceMesh(*b.boundary_surface()[:2])))


def _mmg_child(points, tets, hausd, conn) -> None:
    import mmgpy

    try:
        t0 = time.perf_counter()
        m = mmgpy.MmgMesh3D(points, tets)
        m.remesh(optim=1, hausd=hausd, ar=FEATURE_ANGLE, verbose=-1)
        P, T = m.get_vertices(), m.get_elements()
        conn.send((P, T, time.perf_counter() - t0, None))
    except Exception as exc:  # noqa: BLE001 - a peer's failure is reported, not raised
        conn.send((None, None, 0.0, f"mmg failed: {exc}"))


def run_mmg(tet: TetMesh, hausd: float):
    """MMG in memory (arrays in, arrays out, timed inside), in a child process that is stopped after
    :data:`MMG_TIMEOUT` seconds (a small hausd on a thin part can make it refine for minutes)."""
    import multiprocessing as mp

    try:
        import mmgpy  # noqa: F401
    except ImportError:
        return None, "not run: mmgpy is not installed (pip install -e '.[bench]')"
    ctx = mp.get_context("fork")
    parent, child = ctx.Pipe(duplex=False)
    proc = ctx.Process(target=_mmg_child, args=(np.ascontiguousarray(tet.points, dtype=np.float64),
                                                np.ascontiguousarray(tet.tets, dtype=np.int32), hausd, child))
    proc.start()
    if not parent.poll(MMG_TIMEOUT):
        proc.kill()
        proc.join()
        return None, f"mmg did not finish in {MMG_TIMEOUT} s (hausd {hausd:.3g})"
    P, T, sec, err = parent.recv()
    proc.join()
    if err:
        return None, err
    return (TetMesh(P, T, orient="fix", name="mmg"), sec), None


def run_ours(tet: TetMesh, boundary: str, hausd: float):
    from meshlab_smooth.tet.improve.pipeline import improve_tet_mesh

    t0 = time.perf_counter()
    out, stats = improve_tet_mesh(tet, boundary=boundary, max_distance=None if boundary == "frozen" else hausd,
                                  feature_angle=FEATURE_ANGLE)
    return out, time.perf_counter() - t0, stats


def row_of(tet: TetMesh, out: TetMesh, sec: float, diag: float, hausd: float) -> dict:
    r = measure(out, sec, None)
    d = boundary_distance(tet, out)
    r["boundary_distance"] = d / diag
    r["within_budget"] = bool(d <= hausd * (1 + 1e-9))
    v0 = tet.signed_volumes().sum()
    r["volume_change"] = float((out.signed_volumes().sum() - v0) / v0)
    return r


def targets_of(rows: dict) -> dict:
    """The issue's target on one input, for each moving-boundary mode of ours: its min dihedral
    against MMG's at equal boundary distance (its run within the budget), or, where no MMG run
    ended within it, against its run at the nominal hausd (which it overshot: MMG then had the
    looser boundary)."""
    t = {}
    mmg = rows["mmg_within"]
    if "error" in mmg or not mmg["within_budget"]:
        t["mmg_never_within_budget"] = True
        mmg = rows["mmg_hausd"]
    if "error" in mmg:
        t["mmg"] = mmg["error"]
        return t
    t["mmg_compared"] = "mmg_within" if mmg is rows["mmg_within"] else "mmg_hausd"
    t["mmg_boundary_distance"] = mmg["boundary_distance"]
    for mode in MOVING:
        ours = rows[f"ours_{mode}"]
        t[f"{mode}_within_budget"] = ours["within_budget"]
        t[f"{mode}_margin_over_mmg"] = ours["min_dihedral"] - mmg["min_dihedral"]
        t[f"{mode}_margin_ge_{TARGET_MARGIN:g}"] = bool(ours["within_budget"]
                                                        and t[f"{mode}_margin_over_mmg"] >= TARGET_MARGIN)
        t[f"{mode}_time_ratio_to_mmg"] = ours["seconds"] / mmg["seconds"]
    return t


def print_row(name: str, method: str, r: dict) -> None:
    if "error" in r:
        print(f"{name:<14} {method:<16} {r['error']}", flush=True)
        return
    print(f"{name:<14} {method:<16} {r['tets']:>8d} {r['min_dihedral']:7.2f} {r['p1_min_dihedral']:7.2f} "
          f"{r['slivers']:5d} {r['boundary_distance']:10.2e}{'' if r['within_budget'] else '!'} "
          f"{r['volume_change']:+9.1e} {r['seconds']:7.2f}", flush=True)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--only", nargs="*", help=f"inputs: {' '.join(DEFAULT_INPUTS)} (the default), {' '.join(CAD)}")
    ap.add_argument("--hausd", type=float, default=1e-3, help="boundary budget, fraction of the diagonal")
    ap.add_argument("--output", default=str(RESULTS))
    args = ap.parse_args(argv)
    from meshlab_smooth.tet.improve.pipeline import _load_kernels

    t0 = time.perf_counter()
    _load_kernels()
    print(f"(numba kernels ready in {time.perf_counter() - t0:.1f} s)")
    names = list(DEFAULT_INPUTS)
    if args.only:
        names = [n for n in (*DEFAULT_INPUTS, *CAD) if n in args.only]
    results: dict = {}
    doc = {"command": "benchmarks/bench_tet_boundary.py " + " ".join(argv if argv is not None else sys.argv[1:]),
           "machine": {"python": platform.python_version(), "cpus": os.cpu_count(), "platform": platform.platform()},
           "hausd": args.hausd, "feature_angle": FEATURE_ANGLE, "results": results, "targets": {}}
    out_path = Path(args.output)
    out_path.parent.mkdir(parents=True, exist_ok=True)
    print(f"{'input':<14} {'method':<16} {'tets':>8} {'minDih':>7} {'p1Dih':>7} {'sliv':>5} {'bnd dist':>10} "
          f"{'volume':>9} {'sec':>7}")
    for name in names:
        if name == "capsule":
            tet = capsule()
        elif name in ("spot", "bob", "blub"):
            tet = shared_surface(name)
        else:
            tet = built(name)
        if tet is None:
            print(f"{name:<14} skipped: absent from ../shared/meshes")
            continue
        diag = float(np.linalg.norm(np.ptp(tet.points, axis=0)))
        h = args.hausd * diag
        rows = results[name] = {}
        rows["input"] = row_of(tet, tet, 0.0, diag, h)
        print_row(name, "input", rows["input"])
        res, err = run_mmg(tet, h)
        rows["mmg_hausd"] = {"error": err} if res is None else row_of(tet, res[0], res[1], diag, h)
        print_row(name, "mmg_hausd", rows["mmg_hausd"])
        # MMG's hausd is a target, not a bound: at equal distance means its run that ends within h
        hm = h
        mmg = rows["mmg_hausd"]
        for _ in range(MMG_RETRIES):
            if "error" in mmg or mmg["within_budget"]:
                break
            hm *= max(0.5, 0.9 * h / (mmg["boundary_distance"] * diag))
            res, err = run_mmg(tet, hm)
            mmg = {"error": err} if res is None else row_of(tet, res[0], res[1], diag, h)
            mmg["hausd"] = hm / diag
        rows["mmg_within"] = mmg
        print_row(name, "mmg_within", mmg)
        for boundary in ("frozen", *MOVING):
            out, sec, st = run_ours(tet, boundary, h)
            rows[f"ours_{boundary}"] = row_of(tet, out, sec, diag, h)
            rows[f"ours_{boundary}"]["stats"] = st
            print_row(name, f"ours_{boundary}", rows[f"ours_{boundary}"])
        t = targets_of(rows)
        doc["targets"][name] = t
        out_path.write_text(json.dumps(doc, indent=1, default=float))
    for name, t in doc["targets"].items():
        print(f"{name}: " + ", ".join(f"{k}={round(v, 2) if isinstance(v, float) else v}" for k, v in t.items()))
    doc["complete"] = True
    out_path.write_text(json.dumps(doc, indent=1, default=float))
    print(f"wrote {args.output}")


if __name__ == "__main__":
    main()
