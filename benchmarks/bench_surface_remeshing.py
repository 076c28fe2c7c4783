"""Benchmark: quality remeshing against pymeshlab's full isotropic remeshing, same run, same metrics.

Inputs:

* CAD-tessellated plates from :func:`meshlab_smooth.samples.generators.plate_with_hole` (a small
  hole of 128 rim segments through a 3 mm plate; a counterbored hole);
* CAD-like solids built here with manifold3d booleans (tessellated the way CAD exporters do: fan
  caps, one strip per facet, slivers where faces meet): a plate with two holes, a block with a
  cylindrical boss, a tube; skipped, saying so, without manifold3d (``pip install -e '.[bench]'``);
* the shared CAD meshes (plate_holes.stl, tray_bottom.stl, featuretype.stl, wingnut.obj) and the
  organic ones (spot.obj, hand_lowres.obj) from ../shared/meshes/surface, loaded as in
  bench_surface_smoothing.py (skipped when absent).

Runs per input: ``ours`` (:func:`meshlab_smooth.remeshing.remesh_surface`, defaults);
``pymeshlab`` (``meshing_isotropic_explicit_remeshing`` at its defaults: 10 iterations, target 1%
of the diagonal, features at 30 degrees); ``pymeshlab_matched`` (the same with the target length
of an equilateral mesh with our face count); and ``smoothing`` (our fixed-vertex smoother, ODT with
flips and the polish, ``max_distance`` 5e-4 of the diagonal, the remesher's default).

Columns, computed by the same code for every run: faces, min angle, p1 of the min angle, two-sided
Hausdorff distance (both ways on dense samples, :mod:`meshlab_smooth.surface.distance`, as a
fraction of the diagonal), the sharp-edge distance (points on the input's edges sharper than 60
degrees to the result, exact), and wall-clock seconds (ours after a one-iteration call on the same
input that compiles the kernels it reaches).

    .venv/bin/python benchmarks/bench_surface_remeshing.py [--only NAME ...]

Prints a table and writes benchmarks/results/surface_remeshing.json. Targets (issue): on every
CAD-like mesh min angle >= 20 and p1 >= 30 degrees, two-sided Hausdorff <= 1e-3 and sharp-edge
distance <= 1e-4 of the diagonal, at most half of pymeshlab's default face count, no slower than it;
on the organic meshes no lower min angle than the smoother.
"""

from __future__ import annotations

import argparse
import json
import platform
import time
from pathlib import Path

import numpy as np

from bench_surface_smoothing import SHARED, distances, feature_hausdorff, load_input

HERE = Path(__file__).resolve().parent
RESULTS = HERE / "results" / "surface_remeshing.json"
CAD_SHARED = ["plate_holes.stl", "tray_bottom.stl", "featuretype.stl", "wingnut.obj"]
ORGANIC_SHARED = ["spot.obj", "hand_lowres.obj"]


def built_solids() -> dict:
    """CAD-like solids from manifold3d booleans, as SurfaceMesh, by name (empty without manifold3d)."""
    try:
        import manifold3d as m3
    except ImportError:
        print("manifold3d not installed: the built CAD-like solids are skipped (pip install -e '.[bench]')")
        return {}
    from meshlab_smooth.surface.mesh import SurfaceMesh

    def surface(solid):
        mesh = solid.to_mesh()
        return SurfaceMesh(np.asarray(mesh.vert_properties[:, :3], float), np.asarray(mesh.tri_verts, np.int64))

    plate = m3.Manifold.cube([100.0, 60.0, 8.0])
    for x in (30.0, 70.0):
        plate = plate - m3.Manifold.cylinder(20.0, 9.0, 9.0, 48).translate([x, 30.0, -6.0])
    block = m3.Manifold.cube([40.0, 40.0, 20.0]) + m3.Manifold.cylinder(25.0, 10.0, 10.0, 64).translate(
        [20.0, 20.0, 15.0])
    tube = m3.Manifold.cylinder(80.0, 15.0, 15.0, 72) - m3.Manifold.cylinder(82.0, 11.0, 11.0, 72).translate(
        [0.0, 0.0, -1.0])
    return {"plate_2_holes": surface(plate), "block_boss": surface(block), "tube": surface(tube)}


def measure(reference, result, seconds: float) -> dict:
    from meshlab_smooth.quality.triangle import triangle_quality

    q = triangle_quality(result.vertices, result.faces, "min_angle")
    out_to_in, in_to_out = distances(reference, result)
    return {"faces": int(result.n_faces), "min_angle": float(q.min()), "p1": float(np.percentile(q, 1)),
            "hausdorff": float(max(out_to_in, in_to_out)), "sharp_edges": feature_hausdorff(reference, result),
            "seconds": float(seconds)}


def run_pymeshlab(surface, **kw):
    import pymeshlab

    from meshlab_smooth.surface.convert import from_pymeshlab, to_pymeshlab

    ms = pymeshlab.MeshSet()
    ms.add_mesh(to_pymeshlab(surface))
    t0 = time.perf_counter()
    ms.meshing_isotropic_explicit_remeshing(**kw)
    seconds = time.perf_counter() - t0
    return from_pymeshlab(ms.current_mesh()), seconds


def run_input(name: str, surface, kind: str) -> list[dict]:
    import pymeshlab

    from meshlab_smooth.remeshing import remesh_surface
    from meshlab_smooth.smoothing import smooth_surface

    rows = []

    def add(run, result, seconds):
        row = {"mesh": name, "kind": kind, "run": run, **measure(surface, result, seconds)}
        rows.append(row)
        sharp = "-" if row["sharp_edges"] is None else f"{row['sharp_edges']:.1e}"
        print(f"{name:16s} {run:18s} {row['faces']:7d} {row['min_angle']:7.2f} {row['p1']:7.2f} "
              f"{row['hausdorff']:9.1e} {sharp:>9s} {row['seconds']:8.2f}", flush=True)

    add("input", surface, 0.0)
    # one short run first compiles the kernels this input reaches (a folded input's untangling, a
    # planar one's): compilation stays out of the timing, as pymeshlab's is compiled code
    remesh_surface(surface, iterations=1)
    t0 = time.perf_counter()
    ours, _ = remesh_surface(surface)
    add("ours", ours, time.perf_counter() - t0)
    out, seconds = run_pymeshlab(surface)
    add("pymeshlab", out, seconds)
    area = float(np.linalg.norm(np.cross(*(surface.vertices[surface.faces[:, k]] - surface.vertices[surface.faces[:, 0]]
                                         for k in (1, 2))), axis=1).sum() / 2.0)
    length = float(np.sqrt(4.0 * area / (np.sqrt(3.0) * max(ours.n_faces, 1))))
    out, seconds = run_pymeshlab(surface, targetlen=pymeshlab.PureValue(length))
    add("pymeshlab_matched", out, seconds)
    t0 = time.perf_counter()
    out, _ = smooth_surface(surface, max_distance=5e-4 * surface.bounding_box_diagonal)
    add("smoothing", out, time.perf_counter() - t0)
    return rows


def targets(rows: list[dict]) -> dict:
    by = {}
    for r in rows:
        by.setdefault(r["mesh"], {})[r["run"]] = r
    out = {}
    for mesh, runs in by.items():
        o, p, s = runs["ours"], runs["pymeshlab"], runs["smoothing"]
        if o["kind"] == "cad":
            out[mesh] = {"min_angle_ge_20": o["min_angle"] >= 20.0, "p1_ge_30": o["p1"] >= 30.0,
                         "hausdorff_le_1e-3": o["hausdorff"] <= 1e-3,
                         "sharp_edges_le_1e-4": o["sharp_edges"] is None or o["sharp_edges"] <= 1e-4,
                         "faces_le_half_pymeshlab": o["faces"] <= 0.5 * p["faces"],
                         "not_slower_than_pymeshlab": o["seconds"] <= p["seconds"]}
        else:
            out[mesh] = {"min_angle_ge_smoothing": o["min_angle"] >= s["min_angle"]}
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--only", nargs="*", help="run only these inputs")
    ap.add_argument("--out", type=Path, default=RESULTS)
    args = ap.parse_args()
    from meshlab_smooth.remeshing import remesh_surface

    from meshlab_smooth.samples.generators import plate_with_hole

    # CAD-tessellated plates our generator builds (no manifold3d needed): a small finely
    # tessellated hole through a 3 mm plate, and a counterbored hole
    inputs = [("plate_fine_hole", plate_with_hole(), "cad"),
              ("plate_counterbore", plate_with_hole(100.0, 12.7, 3.0, 32, counterbore=(5.0, 6.35)), "cad")]
    inputs += [(name, s, "cad") for name, s in built_solids().items()]
    if SHARED.is_dir():
        inputs += [(n, None, "cad") for n in CAD_SHARED] + [(n, None, "organic") for n in ORGANIC_SHARED]
    else:
        print(f"{SHARED} not found: the shared meshes are skipped")
    if args.only:
        inputs = [i for i in inputs if i[0] in args.only]
    print(f"{'mesh':16s} {'run':18s} {'faces':>7s} {'min':>7s} {'p1':>7s} {'hausdorff':>9s} {'sharp':>9s} "
          f"{'seconds':>8s}")
    rows = []
    for name, surface, kind in inputs:
        rows += run_input(name, surface if surface is not None else load_input(name), kind)
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps({"rows": rows, "targets": targets(rows),
                                        "machine": {"python": platform.python_version(),
                                                    "platform": platform.platform()},
                                        "command": "python benchmarks/bench_surface_remeshing.py"}, indent=1))
    print("targets:", json.dumps(targets(rows)))
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
