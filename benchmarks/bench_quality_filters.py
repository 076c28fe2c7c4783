"""Quality filters at MeshLab's own speed: ours beside pymeshlab's native per-face quality, same run.

Mesh: pymeshlab ``create_sphere(subdiv=8)`` (1,310,720 faces; ``--subdiv`` for others), every
vertex moved at random in its tangent plane by up to 0.2 x the edge length so that the
triangles differ. Every timing is the best of ``--repeat`` warm calls (the kernels compiled
first), wall clock, through the MeshSet as a user calls it:

* pymeshlab's native ``compute_scalar_by_aspect_ratio_per_face`` (the reference);
* our ``compute_scalar_by_triangle_quality_per_face`` for every metric, and
  ``compute_scalar_by_triangle_quality_per_vertex``;
* ``get_triangle_quality_measures`` (every metric, percentiles, counts, degenerate and
  non-manifold counts);
* a smoothing filter's conversion overhead: the current layer read into our mesh and the
  result written back, in place (vertices moved, same faces) and by a rebuild (faces flipped),
  with a second layer in the session.

    .venv/bin/python benchmarks/bench_quality_filters.py [--subdiv 8] [--repeat 3]

Prints a table and writes benchmarks/results/quality_filters.json. Targets: each
per-face filter within 3x the native one; the measures under 0.5 s; the conversion under 0.3 s.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
from pathlib import Path

import numpy as np

RESULTS = Path(__file__).resolve().parent / "results" / "quality_filters.json"


def best_of(fn, repeat: int) -> float:
    fn()  # warm: compile, caches
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return float(best)


def jittered_sphere(subdiv: int):
    import meshlab_smooth as mls

    ms = mls.MeshSet()
    ms.create_sphere(subdiv=subdiv)
    s = ms.current_surface()
    rng = np.random.default_rng(0)
    N = s.vertex_normals
    D = rng.normal(size=s.vertices.shape)
    D -= np.einsum("ij,ij->i", D, N)[:, None] * N
    D *= 0.2 * s.mean_edge_length / np.maximum(np.linalg.norm(D, axis=1), 1e-300)[:, None]
    V = s.vertices + D
    V /= np.linalg.norm(V, axis=1)[:, None]
    return V, s.faces


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--subdiv", type=int, default=8)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--out", type=Path, default=RESULTS)
    args = ap.parse_args()
    import pymeshlab

    import meshlab_smooth as mls
    from meshlab_smooth.quality.triangle import METRICS

    V, F = jittered_sphere(args.subdiv)
    ms = mls.MeshSet()
    ms.add_mesh(pymeshlab.Mesh(V, F.astype(np.int32)), "sphere")
    rows = []

    def row(name, seconds, reference=None):
        rows.append({"filter": name, "seconds": seconds,
                     "x_native": None if reference is None else seconds / reference})

    native = best_of(lambda: ms.compute_scalar_by_aspect_ratio_per_face(), args.repeat)
    row("native compute_scalar_by_aspect_ratio_per_face", native)
    for metric in METRICS:
        row(f"ours per face: {metric}",
            best_of(lambda: ms.compute_scalar_by_triangle_quality_per_face(metric=metric), args.repeat), native)
    row("ours per vertex: min_angle",
        best_of(lambda: ms.compute_scalar_by_triangle_quality_per_vertex(metric="min_angle"), args.repeat), native)
    row("ours get_triangle_quality_measures", best_of(lambda: ms.get_triangle_quality_measures(), args.repeat))
    # a smoothing filter's conversion: read the layer, write the result back (no smoothing work)
    ms.add_mesh(pymeshlab.Mesh(V[:100], F[:50].astype(np.int32) % 100), "other layer", set_as_current=False)
    before = ms.current_surface()
    moved = before.with_vertices(before.vertices * (1.0 + 1e-6))
    flipped = before.copy()
    Fq = flipped.faces.copy()
    Fq[[0, 1]] = Fq[[1, 0]]  # a change of connectivity (two faces swap their slots)
    flipped.faces = Fq

    def write_back(out, repeat):
        """Best time of reading the layer and writing ``out`` over it (put back between tries)."""
        best = np.inf
        for _ in range(repeat + 1):
            t0 = time.perf_counter()
            surface = ms.current_surface()
            ms.commit_surface(out, surface)
            best = min(best, time.perf_counter() - t0)
            ms.commit_surface(before, ms.current_surface())
        return float(best)

    row("conversion: read the layer into our mesh", best_of(lambda: ms.current_surface(), args.repeat))
    row("conversion: read + write back in place (vertices moved)", write_back(moved, args.repeat))
    row("conversion: read + rebuild (faces changed)", write_back(flipped, args.repeat))
    width = max(len(r["filter"]) for r in rows)
    print(f"{'filter':{width}s}  seconds  x native    ({F.shape[0]} faces, single-threaded kernels)")
    for r in rows:
        x = "" if r["x_native"] is None else f"{r['x_native']:8.1f}"
        print(f"{r['filter']:{width}s}  {r['seconds']:7.3f}  {x}")
    per_face = [r for r in rows if r["filter"].startswith("ours per face")]
    targets = {
        "per_face_within_3x_native": all(r["x_native"] <= 3.0 for r in per_face),
        "measures_under_0.5_s": rows[len(METRICS) + 2]["seconds"] < 0.5,
        "conversion_under_0.3_s": all(r["seconds"] < 0.3 for r in rows if r["filter"].startswith("conversion: read +")),
    }
    print("targets:", json.dumps(targets))
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps({
        "meta": {"faces": int(F.shape[0]), "vertices": int(V.shape[0]),
                 "cpus": os.cpu_count(), "machine": platform.machine(), "pymeshlab": pymeshlab.__version__
                 if hasattr(pymeshlab, "__version__") else None, "repeat": args.repeat,
                 "date": time.strftime("%Y-%m-%d")},
        "rows": rows, "targets": targets}, indent=1))


if __name__ == "__main__":
    main()
