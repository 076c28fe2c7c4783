"""Benchmark: tetrahedral mesh improvement against MMG and gmsh's Netgen optimizer.

Inputs (boundary frozen; TetGen without quality switches, as the thesis made its
inputs, "A Comparative Study of Mesh Smoothing Methods with Flipping in 2D and 3D",
sec. 4.3):

* icosphere: trimesh ``icosphere(subdivisions=4)``, TetGen ``pYa2.5e-4O0`` (~33k tets);
* torus: trimesh ``torus(major_radius=1, minor_radius=0.4, major_sections=96,
  minor_sections=32)``, TetGen ``pYa1.5e-4O0`` (~40k tets);
* spot, bob, blub from ../shared/meshes/surface (TetGen ``pYa<V>O0``, V the regular tet
  of the mean surface edge; skipped when absent), and ../shared/meshes/tet/elbow.mesh.

Rows per input: the input; ours with the vertex set fixed (smoothing + flips + edge
removal, ``insert_nodes=False``); ours with seed 0's node operators; on the icosphere
and torus also the thesis's smoothing with naive vs guarded immediate Delaunay
flipping (its Table 4.4 effect); ``mmg3d_O3 -optim -nosurf`` with and without
``-noinsert`` (the binary of the ``mmgpy`` package); gmsh ``optimize('Netgen')``.
Columns: tets, min/max dihedral, p1 of the min dihedral, tets under 10 and 20 deg,
max radius ratio, slivers (radius ratio > 10), min normalized solid angle, share of
tets below seed 0's conjectured bound 0.175 pi / 3 sr, seconds, whether the boundary
triangles are unchanged.

Usage::

    .venv/bin/python benchmarks/bench_tet_improvement.py [--quick] [--large]

``--quick``: icosphere and torus only, no thesis rows. ``--large``: also a >= 1M-tet
icosphere: one improvement round of ours against MMG's run, with memory. Not a
timed test: results go to stdout (a table) and benchmarks/results/tet_improvement.json.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
SHARED = ROOT.parent / "shared" / "meshes"
RESULTS = ROOT / "benchmarks" / "results" / "tet_improvement.json"

sys.path.insert(0, str(ROOT))

from meshlab_smooth.tet.generate import default_max_volume, generate_tet_mesh  # noqa: E402
from meshlab_smooth.tet.mesh import TetMesh  # noqa: E402
from meshlab_smooth.tet.quality import REGULAR_SOLID_ANGLE, SOLID_ANGLE_BOUND, quality_summary  # noqa: E402

#: Numbers measured before on the icosphere / torus inputs (the issue): min dihedral
#: (deg) / min normalized solid angle / seconds.
REFERENCE = {
    "icosphere": {"mmg_noinsert": (19.1, 0.18, 1.2), "mmg": (21.2, 0.21, 1.2), "gmsh_netgen": (25.7, 0.19, 1.9),
                  "stellar": (38.6, 0.03, 128)},
    "torus": {"mmg_noinsert": (14.2, 0.15, 1.4), "mmg": (16.0, 0.18, 1.3), "gmsh_netgen": (19.5, 0.19, 1.6),
              "stellar": (34.0, 0.03, 323)},
}


# ------------------------------------------------------------------ inputs
def icosphere(subdivisions=4, volume=2.5e-4) -> TetMesh:
    import trimesh

    s = trimesh.creation.icosphere(subdivisions=subdivisions)
    return generate_tet_mesh(s.vertices, s.faces, switches=f"pYa{volume:.10f}".rstrip("0") + "O0Q",
                             name="icosphere")


def torus() -> TetMesh:
    import trimesh

    s = trimesh.creation.torus(major_radius=1, minor_radius=0.4, major_sections=96, minor_sections=32)
    return generate_tet_mesh(s.vertices, s.faces, switches="pYa0.00015O0Q", name="torus")


def shared_surface(name: str) -> TetMesh | None:
    path = SHARED / "surface" / f"{name}.obj"
    if not path.exists():
        return None
    import trimesh

    from meshlab_smooth.errors import MeshInputError

    s = trimesh.load(path, force="mesh", process=True)
    s.merge_vertices(merge_tex=True, merge_norm=True)  # UV seams split the surface
    try:
        return generate_tet_mesh(s.vertices, s.faces, max_volume=default_max_volume(s.vertices, s.faces),
                                 mode="thesis", name=name)
    except MeshInputError as exc:
        print(f"{name:<10} skipped: {str(exc)[:150]}")
        return None


def elbow() -> TetMesh | None:
    path = SHARED / "tet" / "elbow.mesh"
    if not path.exists():
        return None
    from meshlab_smooth.io.volume import read_tet_mesh

    return read_tet_mesh(path)


# ------------------------------------------------------------------ measures
def boundary_key(tet: TetMesh) -> set:
    p = np.round(tet.points[tet.boundary_faces], 12)
    return {tuple(sorted(map(tuple, f))) for f in p}


def measure(tet: TetMesh, seconds: float, ref_boundary: set | None) -> dict:
    q = quality_summary(tet)
    row = {
        "tets": q["n_tets"],
        "min_dihedral": q["min_dihedral_min"],
        "max_dihedral": q["max_dihedral_max"],
        "p1_min_dihedral": q["min_dihedral_p1"],
        "under_10": q["min_dihedral_below_10"],
        "under_20": q["min_dihedral_below_20"],
        "max_radius_ratio": q["radius_ratio_max"],
        "slivers": q["slivers"],
        "min_solid_norm": q["min_solid_angle_normalized_min"],
        "share_below_bound": q["share_below_solid_angle_bound"],
        "inverted": q["inverted"] + q["degenerate"],
        "seconds": seconds,
    }
    if ref_boundary is not None:
        row["boundary_unchanged"] = boundary_key(tet) == ref_boundary
    return row


# ------------------------------------------------------------------ tools
def mmg_binary() -> str | None:
    try:
        import mmgpy
    except ImportError:
        return shutil.which("mmg3d_O3")
    base = Path(mmgpy.__file__).parent
    for cand in (base / "bin" / "mmg3d_O3", base.parent / "bin" / "mmg3d_O3"):
        if cand.exists():
            return str(cand)
    return shutil.which("mmg3d_O3")


def run_mmg(tet: TetMesh, noinsert: bool):
    import meshio

    exe = mmg_binary()
    if exe is None:
        return None, "mmg3d_O3 not found (pip install mmgpy)"
    with tempfile.TemporaryDirectory() as tmp:
        src, dst = Path(tmp) / "in.mesh", Path(tmp) / "out.mesh"
        meshio.write(src, meshio.Mesh(tet.points, [("tetra", tet.tets)]), file_format="medit")
        cmd = [exe, "-in", str(src), "-out", str(dst), "-optim", "-nosurf", "-v", "-1"]
        if noinsert:
            cmd.append("-noinsert")
        t0 = time.perf_counter()
        proc = subprocess.run(cmd, capture_output=True, text=True)
        sec = time.perf_counter() - t0
        if proc.returncode != 0 or not dst.exists():
            return None, f"mmg failed: {proc.stderr[-300:]}"
        m = meshio.read(dst)
        tets = np.vstack([c.data for c in m.cells if c.type == "tetra"])
        return (TetMesh(m.points, tets, orient="fix", name="mmg"), sec), None


def run_gmsh(tet: TetMesh):
    try:
        import gmsh
    except ImportError:
        return None, "gmsh not installed (pip install gmsh)"
    gmsh.initialize(["-noenv"], readConfigFiles=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.model.add("m")
        gmsh.model.addDiscreteEntity(2, 1)
        gmsh.model.addDiscreteEntity(3, 1, [1])
        n = tet.n_points
        bnd = np.unique(tet.boundary_faces)
        inner = np.setdiff1d(np.arange(n), bnd)
        gmsh.model.mesh.addNodes(2, 1, (bnd + 1).tolist(), tet.points[bnd].ravel().tolist())
        gmsh.model.mesh.addNodes(3, 1, (inner + 1).tolist(), tet.points[inner].ravel().tolist())
        bf = tet.boundary_faces
        gmsh.model.mesh.addElementsByType(1, 2, [], (bf + 1).ravel().tolist())
        gmsh.model.mesh.addElementsByType(1, 4, [], (tet.tets + 1).ravel().tolist())
        t0 = time.perf_counter()
        # force: without it gmsh skips the optimizer on discrete (imported) entities
        gmsh.model.mesh.optimize("Netgen", force=True)
        sec = time.perf_counter() - t0
        tags, coords, _ = gmsh.model.mesh.getNodes()
        pts = np.zeros((int(tags.max()) + 1, 3))
        pts[tags.astype(np.int64)] = coords.reshape(-1, 3)
        _, node_tags = gmsh.model.mesh.getElementsByType(4)
        tets = node_tags.astype(np.int64).reshape(-1, 4)
        try:
            out = TetMesh(pts, tets, orient="fix", name="gmsh")
        except Exception as exc:  # the result is not a valid tet mesh
            return None, f"gmsh Netgen output on this discrete model is not a valid mesh: {str(exc)[:120]}"
        return (out, sec), None
    except Exception as exc:  # gmsh raises plain Exceptions
        return None, f"gmsh failed: {exc}"
    finally:
        gmsh.finalize()


# ------------------------------------------------------------------ ours
def warm_up():
    """Compile (or load from cache) every numba kernel outside the timings."""
    from meshlab_smooth.tet.improve.pipeline import improve_tet_mesh
    from meshlab_smooth.tet.improve.smoothing import smooth_tet_mesh

    small = icosphere(subdivisions=1, volume=0.01)
    improve_tet_mesh(small, max_rounds=2)
    improve_tet_mesh(small, max_rounds=1, insert_nodes=False)
    smooth_tet_mesh(small, "cvt", 1, flip=True, flip_mode="naive")


def run_ours(tet: TetMesh, insert: bool, rounds: int = 30):
    from meshlab_smooth.tet.improve.pipeline import improve_tet_mesh

    t0 = time.perf_counter()
    out, stats = improve_tet_mesh(tet, insert_nodes=insert, max_rounds=rounds)
    return out, time.perf_counter() - t0, stats


def run_thesis(tet: TetMesh, method: str, mode: str):
    from meshlab_smooth.tet.improve.smoothing import smooth_tet_mesh

    t0 = time.perf_counter()
    out, stats = smooth_tet_mesh(tet, method, iterations=5, flip=True, flip_mode=mode)
    return out, time.perf_counter() - t0


# ------------------------------------------------------------------ report
COLS = [("tets", "{:>7d}"), ("min_dihedral", "{:7.2f}"), ("max_dihedral", "{:7.2f}"),
        ("p1_min_dihedral", "{:7.2f}"), ("under_10", "{:6d}"), ("under_20", "{:6d}"),
        ("max_radius_ratio", "{:8.2f}"), ("slivers", "{:6d}"), ("min_solid_norm", "{:6.3f}"),
        ("share_below_bound", "{:7.4f}"), ("seconds", "{:7.2f}")]
HEAD = ("input", "method", "tets", "minDih", "maxDih", "p1Dih", "<10", "<20", "maxRR", "sliv",
        "minSA", "<bound", "sec", "bnd")


def print_row(name, method, row):
    cells = [f"{name:<10}", f"{method:<22}"] + [fmt.format(row[k]) for k, fmt in COLS]
    cells.append({True: "same", False: "CHANGED"}.get(row.get("boundary_unchanged"), "-"))
    print(" ".join(cells), flush=True)


def bench_input(name, tet, thesis_rows, results):
    ref = boundary_key(tet)
    rows = {}

    def add(method, mesh, sec, extra=None):
        row = measure(mesh, sec, ref)
        if extra:
            row.update(extra)
        rows[method] = row
        print_row(name, method, row)

    add("input", tet, 0.0)
    out, sec, st = run_ours(tet, insert=False)
    add("ours_fixed_vertices", out, sec, {"stats": st})
    out, sec, st = run_ours(tet, insert=True)
    add("ours_node_operators", out, sec, {"stats": st})
    if thesis_rows:
        for method in ("smart_laplacian", "cvt"):
            for mode in ("naive", "guarded"):
                o, s = run_thesis(tet, method, mode)
                add(f"thesis_{method}_{mode}", o, s)
    for noinsert in (True, False):
        res, err = run_mmg(tet, noinsert)
        key = "mmg_noinsert" if noinsert else "mmg"
        if res is None:
            rows[key] = {"error": err}
            print(f"{name:<10} {key:<22} {err}")
        else:
            add(key, *res)
    res, err = run_gmsh(tet)
    if res is None:
        rows["gmsh_netgen"] = {"error": err}
        print(f"{name:<10} {'gmsh_netgen':<22} {err}")
    else:
        add("gmsh_netgen", *res)
    results[name] = rows


def targets(results):
    out = {}
    for name in ("icosphere", "torus"):
        if name not in results:
            continue
        r = results[name]
        fixed, ins = r["ours_fixed_vertices"], r["ours_node_operators"]
        mmg_ni = r.get("mmg_noinsert", {})
        mmg = r.get("mmg", {})
        ref_ni = mmg_ni.get("min_dihedral", REFERENCE[name]["mmg_noinsert"][0])
        mmg_sec = mmg.get("seconds", REFERENCE[name]["mmg"][2])
        out[name] = {
            "target1_fixed_min_dihedral_ge_mmg_noinsert": bool(fixed["min_dihedral"] >= ref_ni and fixed["slivers"] == 0),
            "target2_min_dihedral_ge_30": bool(ins["min_dihedral"] >= 30.0),
            "target2_min_solid_ge_0.25": bool(ins["min_solid_norm"] >= 0.25),
            "target2_no_slivers": bool(ins["slivers"] == 0),
            "target2_time_le_10x_mmg": bool(ins["seconds"] <= 10 * mmg_sec),
            "time_ratio_to_mmg": ins["seconds"] / mmg_sec,
            "target3_solid_angle_vs_conjecture": ins["min_solid_norm"] / (SOLID_ANGLE_BOUND / REGULAR_SOLID_ANGLE),
        }
    return out


def bench_large(results):
    """One improvement round of ours on a >= 1M-tet icosphere vs MMG, with memory."""
    from meshlab_smooth.tet.improve._core import WorkMesh
    from meshlab_smooth.tet.improve.pipeline import improve_work_mesh

    t0 = time.perf_counter()
    tet = icosphere(subdivisions=5, volume=7.5e-6)
    gen = time.perf_counter() - t0
    rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    t0 = time.perf_counter()
    wm = WorkMesh(tet, spare=0.5)
    st = improve_work_mesh(wm, insert_nodes=True, max_rounds=1)
    out = wm.to_tetmesh()
    sec = time.perf_counter() - t0
    work_bytes = sum(a.nbytes for a in wm.arrays)
    rss1 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    row = {"input_tets": tet.n_tets, "tetgen_seconds": gen, "ours_one_round": measure(out, sec, None),
           "ours_work_arrays_mb": work_bytes / 2**20, "ours_peak_rss_mb": rss1 / 1024,
           "ours_rss_growth_mb": (rss1 - rss0) / 1024, "stats": st,
           "input": measure(tet, 0.0, None)}
    res, err = run_mmg(tet, False)
    if res is not None:
        row["mmg"] = measure(res[0], res[1], None)
        row["mmg_peak_rss_mb"] = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
    else:
        row["mmg"] = {"error": err}
    results["large_icosphere"] = row
    print(f"large icosphere: {tet.n_tets} tets; ours one round {sec:.1f} s "
          f"(min dihedral {row['ours_one_round']['min_dihedral']:.2f}), work arrays {row['ours_work_arrays_mb']:.0f} MB, "
          f"peak RSS {row['ours_peak_rss_mb']:.0f} MB; mmg "
          + (f"{row['mmg']['seconds']:.1f} s (min dihedral {row['mmg']['min_dihedral']:.2f}), "
             f"peak RSS {row.get('mmg_peak_rss_mb', 0):.0f} MB" if "seconds" in row["mmg"] else str(err)))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="icosphere and torus only, no thesis rows")
    ap.add_argument("--large", action="store_true", help="also the >= 1M-tet icosphere sweep vs MMG")
    ap.add_argument("--output", default=str(RESULTS), help="JSON file (default benchmarks/results/tet_improvement.json)")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    warm_up()
    print(f"(numba kernels ready in {time.perf_counter() - t0:.1f} s)")
    print(" ".join(f"{h:<10}" if i == 0 else (f"{h:<22}" if i == 1 else h) for i, h in enumerate(HEAD)))
    inputs = [("icosphere", icosphere), ("torus", torus)]
    if not args.quick:
        inputs += [(n, lambda n=n: shared_surface(n)) for n in ("spot", "bob", "blub")] + [("elbow", elbow)]
    results: dict = {}
    for name, make in inputs:
        tet = make()
        if tet is None:
            print(f"{name:<10} skipped (absent from {SHARED} or not usable)")
            continue
        bench_input(name, tet, thesis_rows=not args.quick and name in ("icosphere", "torus"), results=results)
    tg = targets(results)
    for name, t in tg.items():
        print(f"{name}: " + ", ".join(f"{k}={v if not isinstance(v, float) else round(v, 3)}" for k, v in t.items()))
    if args.large:
        bench_large(results)
    doc = {"command": "benchmarks/bench_tet_improvement.py " + " ".join(argv or sys.argv[1:]),
           "machine": {"python": platform.python_version(), "cpus": os.cpu_count(), "platform": platform.platform()},
           "reference_measured_before": REFERENCE, "results": results, "targets": tg}
    Path(args.output).parent.mkdir(parents=True, exist_ok=True)
    Path(args.output).write_text(json.dumps(doc, indent=1, default=float))
    print(f"wrote {args.output}")


if __name__ == "__main__":
    main()
