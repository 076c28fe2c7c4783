"""Benchmark: does a ``max_distance`` bound hold on folded, noisy input (scan-like)?

Tangled generated surfaces (``samples.generators.tangled_surface(noise=0.3, normal_noise=0.2)``:
vertices pushed in their tangent planes past their neighbours, then along their normals) of a
capsule, an icosphere and a torus, three seeds each. Each one is flipped to Delaunay with the
distance guard alone (``flip_to_delaunay(max_distance=h)``) and smoothed with the defaults
(``smooth_surface``, untangling included), h = 2e-3 of the diagonal; the two-sided distance
between result and input is measured on dense samples (``surface.distance.two_sided_distance``,
level 6) and reported as a multiple of h (1.0 or less: the bound held).

Usage::

    python benchmarks/bench_folded_distance.py [--out PATH]

Prints a table and writes JSON to benchmarks/results/folded_distance.json (or --out).
"""

from __future__ import annotations

import argparse
import json
import platform
import subprocess
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
DEFAULT_OUT = HERE / "results" / "folded_distance.json"
SEEDS = (1, 2, 3)


def shapes() -> dict:
    import trimesh

    return {"capsule": trimesh.creation.capsule(height=1.0, radius=0.5, count=[32, 32]),
            "icosphere": trimesh.creation.icosphere(3),
            "torus": trimesh.creation.torus(2, 0.7, major_sections=48, minor_sections=24)}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--out", default=str(DEFAULT_OUT), help="JSON output path")
    args = p.parse_args()

    from meshlab_smooth.flips.surface_flip import flip_to_delaunay
    from meshlab_smooth.samples.generators import tangled_surface
    from meshlab_smooth.smoothing import smooth_surface
    from meshlab_smooth.surface.distance import two_sided_distance
    from meshlab_smooth.surface.mesh import SurfaceMesh

    rows = []
    print(f"{'shape':10s} {'seed':>4s} {'run':8s} {'in->out':>8s} {'out->in':>8s} {'folds':>9s} {'s':>6s}")
    for name, mesh in shapes().items():
        base = SurfaceMesh(np.asarray(mesh.vertices, float), np.asarray(mesh.faces))
        for seed in SEEDS:
            surface = tangled_surface(base, noise=0.3, normal_noise=0.2, seed=seed)
            h = 2e-3 * surface.bounding_box_diagonal
            for run in ("flips", "smooth"):
                t0 = time.perf_counter()
                if run == "flips":
                    out, _ = flip_to_delaunay(surface, max_distance=h)
                    folded = None
                else:
                    out, st = smooth_surface(surface, max_distance=h)
                    folded = st["folded_faces"]
                sec = time.perf_counter() - t0
                a, b = two_sided_distance(surface, out)
                rows.append({"shape": name, "seed": seed, "run": run, "in_to_out": a / h, "out_to_in": b / h,
                             "folded": folded, "seconds": sec})
                f = "-" if folded is None else f"{folded[0]}->{folded[1]}"
                print(f"{name:10s} {seed:4d} {run:8s} {a / h:8.3f} {b / h:8.3f} {f:>9s} {sec:6.2f}", flush=True)
    held = sum(max(r["in_to_out"], r["out_to_in"]) <= 1.0 + 1e-9 for r in rows)
    print(f"bound held in {held} of {len(rows)} runs")
    try:
        rev = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                             cwd=HERE).stdout.strip()
    except OSError:
        rev = ""
    out_path = Path(args.out)
    out_path.parent.mkdir(parents=True, exist_ok=True)
    out_path.write_text(json.dumps({"machine": platform.platform(), "date": time.strftime("%Y-%m-%d"),
                                    "revision": rev, "rows": rows, "held": held}, indent=1))
    print(f"wrote {out_path}")


if __name__ == "__main__":
    main()
