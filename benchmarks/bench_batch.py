"""Batch throughput: 200 small meshes, 1 vs 2 local worker processes (plus the in-process run).

Meshes are generated into a temporary folder: jittered grid patches and small
bumpy-torus isosurfaces, each with its own seed / bump amplitude. The script
is the cleaning script of the tests (native duplicate / zero-area / unreferenced
removal plus our per-face Verdict quality). Each configuration writes to its
own output folder with ``force=True``; its time includes starting the worker
processes, because a user pays for that too.

    .venv/bin/python benchmarks/bench_batch.py [--meshes 200] [--workers 1 2]

Prints a table (workers, meshes, seconds, meshes/s, speed-up over 1 worker)
and writes benchmarks/results/batch.json.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import tempfile
import time
from pathlib import Path

import pymeshlab

from meshlab_smooth import MeshSet
from meshlab_smooth.batch import run_batch
from meshlab_smooth.surface.convert import to_pymeshlab
from meshlab_smooth.samples import bumpy_torus_isosurface, jittered_patch

RESULTS = Path(__file__).resolve().parent / "results" / "batch.json"


def make_meshes(folder: Path, count: int) -> int:
    """Write ``count`` small meshes into ``folder``; return their total face count."""
    faces = 0
    for i in range(count):
        if i % 2 == 0:
            surface = jittered_patch(n=16, seed=i)
            name = f"patch_{i:04d}.ply"
        else:
            surface = bumpy_torus_isosurface(voxel_size=0.15, bumps=0.02 + 0.0006 * i)
            name = f"torus_{i:04d}.ply"
        ms = pymeshlab.MeshSet()
        ms.add_mesh(to_pymeshlab(surface))
        ms.save_current_mesh(str(folder / name), binary=True, save_vertex_normal=False)
        faces += surface.n_faces
    return faces


def make_script(path: Path) -> None:
    ms = MeshSet()
    ms.create_sphere(subdiv=1)
    ms.clear_filter_script()
    ms.meshing_remove_duplicate_vertices()
    ms.meshing_remove_duplicate_faces()
    ms.meshing_remove_null_faces()
    ms.meshing_remove_unreferenced_vertices()
    ms.compute_scalar_by_triangle_quality_per_face(metric="radius_ratio")
    ms.save_filter_script(path)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--meshes", type=int, default=200, help="number of meshes (default 200)")
    p.add_argument("--workers", type=int, nargs="+", default=[1, 2], help="worker counts (default 1 2)")
    p.add_argument("--no-inline", action="store_true", help="skip the in-process reference run")
    args = p.parse_args(argv)

    rows = []
    with tempfile.TemporaryDirectory(prefix="bench_batch_") as tmp:
        tmp = Path(tmp)
        src = tmp / "in"
        src.mkdir()
        t = time.perf_counter()
        total_faces = make_meshes(src, args.meshes)
        generate_s = time.perf_counter() - t
        script = tmp / "clean.mlx"
        make_script(script)
        configs = ([] if args.no_inline else [0]) + list(args.workers)
        for workers in configs:
            t = time.perf_counter()
            report = run_batch(src, script, tmp / f"out_{workers}", workers=workers, force=True, progress=False)
            seconds = time.perf_counter() - t
            if report.counts["ok"] != args.meshes:
                print(f"workers={workers}: {report.line()}", file=sys.stderr)
                return 1
            rows.append({
                "workers": workers,
                "engine": report.engine,
                "meshes": args.meshes,
                "seconds": round(seconds, 3),
                "meshes_per_s": round(args.meshes / seconds, 2),
                "mean_mesh_seconds": round(sum(r.seconds for r in report.results) / args.meshes, 5),
            })
    base = next((r["seconds"] for r in rows if r["workers"] == 1), None)
    for r in rows:
        r["speedup_vs_1_worker"] = round(base / r["seconds"], 2) if base else None

    print(f"{args.meshes} meshes, {total_faces} faces in all (generated in {generate_s:.1f} s); "
          f"{os.cpu_count()} CPUs")
    print(f"{'workers':>16} {'meshes':>7} {'seconds':>8} {'meshes/s':>9} {'speed-up':>9}")
    for r in rows:
        label = "0 (in-process)" if r["workers"] == 0 else str(r["workers"])
        print(f"{label:>16} {r['meshes']:>7} {r['seconds']:>8.2f} {r['meshes_per_s']:>9.1f} "
              f"{r['speedup_vs_1_worker']:>8.2f}x")
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    RESULTS.write_text(json.dumps({
        "benchmark": "batch", "meshes": args.meshes, "total_faces": total_faces,
        "cpu_count": os.cpu_count(), "python": platform.python_version(),
        "start_method": __import__("multiprocessing").get_start_method(), "rows": rows,
    }, indent=1) + "\n")
    print(f"wrote {RESULTS}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
