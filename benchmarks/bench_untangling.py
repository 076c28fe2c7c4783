"""Benchmark: folded (tangled) triangle meshes, ours against pymeshlab in the same run (issue 17).

Inputs
    ``sphere20k``  pymeshlab ``create_sphere(subdiv=5)``, every vertex moved in its tangent plane
                   by a normal random offset of 0.3 x the mean edge length and put back on the
                   sphere (``meshlab_smooth.samples.generators.tangled_sphere``): 649 folded;
    ``sphere1m``   the same at subdiv=8 (1.31M faces; not with ``--quick``);
    ``mc_torus``   a marching-cubes bumpy torus (~20k faces) with the same tangential noise, put
                   back on the surface (``tangled_surface``);
    ``scan_bunny`` the pymeshlab wheel's ``bunny.obj`` (56k faces) with tangential noise 0.3 and
                   normal (scanner) noise 0.1 edge lengths;
    ``heavy_torus`` a trimesh torus (16k faces) with tangential noise 0.5.

Runs per input
    ``ours``: ``smooth_surface`` defaults (ODT with flips, untangling first, polish);
    ``ours_no_untangle``: the same with ``untangle=False`` (what the smoother did before);
    ``pymeshlab``: ``meshing_isotropic_explicit_remeshing`` with splitflag=False,
    collapseflag=False, iterations=10 (swap + smooth + reproject only, its default iterations).
    Both tools are timed around the one in-memory call (no file I/O, numba compiled before).

Tet cases (``--tets``, on by default)
    TetGen meshes (thesis switches) of a trimesh icosphere (subdivision 3) and torus, interior points
    jittered by growing normal noise until 1% of the tets are inverted; ``improve_tet_mesh``
    defaults (which untangle first): inverted tets before / after, min dihedral angle of the
    original TetGen mesh and of the result, seconds of untangling and of the whole run. MMG is
    reported as not run where mmgpy is not installed.

Columns
    folded faces (against the local orientation, ``meshlab_smooth.surface.orientation``; on the
    spheres also against the true outward normal), min angle, p1 of the min angle, two-sided
    Hausdorff distance (pymeshlab ``get_hausdorff_distance`` both ways, as a fraction of the
    diagonal), seconds.

Usage::

    python benchmarks/bench_untangling.py            # everything (~10 min on 2 cores)
    python benchmarks/bench_untangling.py --quick    # without the 1.31M-face sphere

Writes a table to stdout and JSON to benchmarks/results/untangling.json (or --out).
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
DEFAULT_OUT = HERE / "results" / "untangling.json"
CASES = ("sphere20k", "mc_torus", "scan_bunny", "heavy_torus", "sphere1m")


def make_input(name: str):
    import trimesh

    from meshlab_smooth.samples.generators import (bumpy_torus_isosurface, pymeshlab_sample_path, tangled_sphere,
                                                   tangled_surface)
    from meshlab_smooth.surface.mesh import SurfaceMesh

    if name == "sphere20k":
        return tangled_sphere(5)
    if name == "sphere1m":
        return tangled_sphere(8)
    if name == "mc_torus":
        return tangled_surface(bumpy_torus_isosurface(voxel_size=0.05), noise=0.3)
    if name == "scan_bunny":
        import pymeshlab

        ms = pymeshlab.MeshSet()
        ms.load_new_mesh(str(pymeshlab_sample_path("bunny.obj")))
        m = ms.current_mesh()
        return tangled_surface(SurfaceMesh(m.vertex_matrix(), m.face_matrix()), noise=0.3, normal_noise=0.1)
    if name == "heavy_torus":
        t = trimesh.creation.torus(3, 1, major_sections=128, minor_sections=64)
        return tangled_surface(SurfaceMesh(np.asarray(t.vertices, float), np.asarray(t.faces)), noise=0.5)
    raise ValueError(f"unknown case {name!r}; choose from {', '.join(CASES)}")


def two_sided_hausdorff(a, b) -> float:
    """max of the one-sided Hausdorff distances a->b and b->a (pymeshlab sampling), / diagonal of ``a``."""
    import pymeshlab

    from meshlab_smooth.surface.convert import to_pymeshlab

    ms = pymeshlab.MeshSet()
    ms.add_mesh(to_pymeshlab(a))
    ms.add_mesh(to_pymeshlab(b))
    out = 0.0
    for src, dst, m in ((1, 0, b), (0, 1, a)):
        h = ms.get_hausdorff_distance(sampledmesh=src, targetmesh=dst, samplevert=True, sampleedge=True,
                                      sampleface=True, samplenum=min(10 * m.n_faces, 4_000_000))
        out = max(out, h["max"])
    return out / a.bounding_box_diagonal


def measure(name, reference, result) -> dict:
    from meshlab_smooth.quality.triangle import all_triangle_metrics
    from meshlab_smooth.surface.orientation import folded_faces

    V, F = result.vertices, result.faces
    a = all_triangle_metrics(V, F)["min_angle"]
    row = {"folded": int(folded_faces(V, F).sum()), "min_angle": float(a.min()),
           "p1_min_angle": float(np.percentile(a, 1, method="lower")),
           "hausdorff": two_sided_hausdorff(reference, result)}
    if name.startswith("sphere"):
        C = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
        row["folded_outward_truth"] = int((np.einsum("ij,ij->i", C, V[F].mean(axis=1)) < 0).sum())
    return row


def run_ours(surface, **kw):
    from meshlab_smooth.smoothing import smooth_surface

    t0 = time.perf_counter()
    out, stats = smooth_surface(surface, **kw)
    return out, {"seconds": time.perf_counter() - t0, "iterations": stats["iterations"],
                 "untangle": stats["untangle"]}


def run_pymeshlab(surface):
    import pymeshlab

    from meshlab_smooth.surface.convert import from_pymeshlab, to_pymeshlab

    ms = pymeshlab.MeshSet()
    ms.add_mesh(to_pymeshlab(surface))
    t0 = time.perf_counter()
    ms.meshing_isotropic_explicit_remeshing(splitflag=False, collapseflag=False, iterations=10)
    dt = time.perf_counter() - t0
    return from_pymeshlab(ms.current_mesh()), {"seconds": dt, "iterations": 10}


def bench_tets() -> list[dict]:
    import trimesh

    from meshlab_smooth.tet.generate import generate_tet_mesh
    from meshlab_smooth.tet.improve import improve_tet_mesh
    from meshlab_smooth.samples.generators import tangled_tet_mesh
    from meshlab_smooth.tet.quality import dihedral_angles

    rows = []
    for name, surf in (("icosphere3", trimesh.creation.icosphere(3)), ("torus", trimesh.creation.torus(3, 1))):
        tet = generate_tet_mesh(np.asarray(surf.vertices), np.asarray(surf.faces))
        tangled = tangled_tet_mesh(tet)
        t0 = time.perf_counter()
        out, stats = improve_tet_mesh(tangled)
        seconds = time.perf_counter() - t0
        d = dihedral_angles(out)
        bnd = tet.vertex_class == 1
        row = {"case": name, "tets": tet.n_tets, "inverted_before": int(tangled.inverted_tets.size),
               "inverted_after": int((out.orientation() < 0).sum()),
               "min_dihedral_tetgen": float(dihedral_angles(tet).min()), "min_dihedral_after": float(d.min()),
               "untangle_seconds": stats.get("untangle", {}).get("seconds"), "seconds": seconds,
               "boundary_unchanged": bool(np.array_equal(out.points[:tet.n_points][bnd], tet.points[bnd])),
               "mmg": "not run (mmgpy not installed)"}
        try:
            import mmgpy  # noqa: F401

            row["mmg"] = "installed, not compared here: bench_tet_improvement.py runs it"
        except ImportError:
            pass
        rows.append(row)
        print(f"tets {name:<10} {row['tets']:>7} tets, inverted {row['inverted_before']} -> {row['inverted_after']}, "
              f"min dihedral {row['min_dihedral_tetgen']:.2f} (TetGen) -> {row['min_dihedral_after']:.2f}, "
              f"untangle {row['untangle_seconds']:.2f} s, all {seconds:.1f} s, boundary unchanged "
              f"{row['boundary_unchanged']}, MMG {row['mmg']}", flush=True)
    return rows


def fmt(row) -> str:
    truth = row.get("folded_outward_truth")
    return (f"{row['case']:<12} {row['run']:<17} {row['faces']:>8} {row['folded_input']:>7} {row['folded']:>7} "
            f"{'-' if truth is None else truth:>6} {row['min_angle']:>7.2f} {row['p1_min_angle']:>7.2f} "
            f"{row['hausdorff']:>9.2e} {row['seconds']:>8.2f}")


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--quick", action="store_true", help="without the 1.31M-face sphere")
    p.add_argument("--cases", help=f"comma-separated subset of {','.join(CASES)}")
    p.add_argument("--out", default=str(DEFAULT_OUT), help="JSON output path")
    p.add_argument("--no-tets", action="store_true", help="skip the tangled tet meshes")
    args = p.parse_args(argv)
    cases = args.cases.split(",") if args.cases else [c for c in CASES if not (args.quick and c == "sphere1m")]
    import meshlab_smooth  # noqa: F401  first: both cores (see meshlab_smooth.jit)
    from meshlab_smooth.samples.generators import tangled_sphere
    from meshlab_smooth.smoothing import smooth_surface
    from meshlab_smooth.surface.orientation import folded_faces

    smooth_surface(tangled_sphere(2), iterations=2)  # compile (or load) the kernels outside the timing
    print(f"{'case':<12} {'run':<17} {'faces':>8} {'folds in':>7} {'folds':>7} {'truth':>6} {'min':>7} {'p1':>7} "
          f"{'H 2-sided':>9} {'s':>8}", flush=True)
    rows = []
    for name in cases:
        surface = make_input(name)
        folded_in = int(folded_faces(surface.vertices, surface.faces).sum())
        for run, call in (("pymeshlab", lambda: run_pymeshlab(surface)),
                          ("ours", lambda: run_ours(surface)),
                          ("ours_no_untangle", lambda: run_ours(surface, untangle=False))):
            if run == "ours_no_untangle" and name == "sphere1m":
                continue  # the slow path the issue measured; not needed for the comparison
            out, info = call()
            row = {"case": name, "run": run, "faces": surface.n_faces, "folded_input": folded_in,
                   **measure(name, surface, out), **info}
            rows.append(row)
            print(fmt(row), flush=True)
    comparison = {}
    for name in cases:
        r = {row["run"]: row for row in rows if row["case"] == name}
        if "ours" in r and "pymeshlab" in r:
            comparison[name] = {"time_ratio_ours_to_pymeshlab": r["ours"]["seconds"] / r["pymeshlab"]["seconds"],
                                "folded": [r["ours"]["folded"], r["pymeshlab"]["folded"]],
                                "min_angle": [r["ours"]["min_angle"], r["pymeshlab"]["min_angle"]],
                                "p1_min_angle": [r["ours"]["p1_min_angle"], r["pymeshlab"]["p1_min_angle"]]}
    for name, c in comparison.items():
        print(f"{name}: ours / pymeshlab time {c['time_ratio_ours_to_pymeshlab']:.2f}, folded {c['folded']}, "
              f"min {c['min_angle'][0]:.2f} vs {c['min_angle'][1]:.2f}, p1 {c['p1_min_angle'][0]:.2f} vs "
              f"{c['p1_min_angle'][1]:.2f}", flush=True)
    tets = [] if args.no_tets else bench_tets()
    from meshlab_smooth import jit

    result = {"machine": {"python": platform.python_version(), "platform": platform.platform(),
                          "threads": jit.threads()},
              "date": time.strftime("%Y-%m-%d"), "rows": rows, "comparison": comparison, "tets": tets,
              "command": " ".join([Path(sys.argv[0]).name] + (argv if argv is not None else sys.argv[1:]))}
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(result, indent=1))
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
