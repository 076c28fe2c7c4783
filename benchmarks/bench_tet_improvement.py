"""Benchmark: tetrahedral mesh improvement against MMG and gmsh's Netgen optimizer.

Inputs (boundary frozen; TetGen without quality switches, as the thesis made its
inputs, "A Comparative Study of Mesh Smoothing Methods with Flipping in 2D and 3D",
sec. 4.3):

* icosphere: trimesh ``icosphere(subdivisions=4)``, TetGen ``pYa2.5e-4O0`` (~33k tets);
* torus: trimesh ``torus(major_radius=1, minor_radius=0.4, major_sections=96,
  minor_sections=32)``, TetGen ``pYa1.5e-4O0`` (~40k tets);
* spot, bob, blub from ../shared/meshes/surface (TetGen ``pYa<V>O0``, V the regular tet
  of the mean surface edge; skipped when absent), and ../shared/meshes/tet/elbow.mesh;
* capsule (trimesh ``capsule(height=2, radius=0.5, count=[24, 24])``: its cylinder is one ring
  of long thin triangles, ~5.5k tets) and annulus (``annulus(0.6, 1.0, 0.4, sections=96)``
  subdivided twice, ~57k tets): the issue's two cases of a slow, unbounded run.

Rows per input: the input; MMG ``-optim -nosurf`` with and without ``-noinsert``, in memory
through mmgpy's ``MmgMesh3D.remesh`` and timed as ours is (arrays in, arrays out; the
``mmg3d_O3`` binary with file I/O only without mmgpy), run first; ours with the vertex set fixed
(smoothing + flips + edge removal, ``insert_nodes=False``); ours with node insertion
(the solid-angle paper's operators and Stellar-style cavity insertion) at its defaults, that is
within its own default time budget (``default_time_limit``: nothing taken from MMG's run), and
with ``--unlimited`` also without a time limit, with ``--target Q`` also at quality target Q
(``threshold``) without a time limit (Stellar's frozen-boundary figures); per input the targets:
the default run within 3x MMG's seconds (``TARGET_X_MMG``), a higher min dihedral and no more
slivers; on the icosphere and torus also the thesis's smoothing with naive vs guarded immediate Delaunay
flipping (its Table 4.4 effect); gmsh ``optimize('Netgen')`` on the mesh read from a
.msh file, in a child process, its output validated (exact orientation, conforming
faces, volume) and reported as a failure when invalid.
Columns: tets, min/max dihedral, p1 of the min dihedral, tets under 10 and 20 deg,
max radius ratio, slivers (radius ratio > 10), caps (tets with 4 boundary vertices and
>= 2 boundary faces: boundary-induced, reachable only by vertex insertion) and the
slivers among them, min normalized solid angle, share of
tets below the solid-angle paper's conjectured bound 0.175 pi / 3 sr, seconds, whether the boundary
triangles are unchanged. Per input also the frozen boundary's bound
(:func:`meshlab_smooth.tet.improve.bounds.boundary_bounds`: no mesh keeping these
boundary triangles has a better worst tet) and our share of it.

Usage::

    .venv/bin/python benchmarks/bench_tet_improvement.py [--quick] [--large] [--unlimited] [--target Q] [--extra]
        [--only NAME ...]

``--quick``: icosphere, torus, capsule and annulus only, no thesis rows. ``--extra``: also the
inputs of :func:`extra`. ``--large``: also a >= 1M-tet
icosphere: one improvement round of ours against MMG's run, each in its own process
with its peak memory, both timed around the in-memory call (MMG through mmgpy; the binary
with file I/O only without it). Not a timed test: results go to stdout (a table) and
benchmarks/results/tet_improvement.json, rewritten after every row.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import platform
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
from meshlab_smooth.tet.improve.budget import DEFAULT_THRESHOLD  # noqa: E402
from meshlab_smooth.tet.mesh import TetMesh  # noqa: E402
from meshlab_smooth.tet.quality import (  # noqa: E402
    REGULAR_SOLID_ANGLE,
    SOLID_ANGLE_BOUND,
    quality_summary,
)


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


def capsule() -> TetMesh:
    """A capsule whose cylinder is one ring of long thin triangles (aspect ~15): the frozen
    boundary pins its tets low, and MMG's run is slow per tet."""
    import trimesh

    s = trimesh.creation.capsule(height=2.0, radius=0.5, count=[24, 24])
    return generate_tet_mesh(s.vertices, s.faces, name="capsule")


def annulus() -> TetMesh:
    """A thick ring (annulus 0.6-1.0, height 0.4, 96 sections) whose long radial and vertical
    triangles are subdivided twice (12,288 faces, the thin ones stay thin; ~57k tets)."""
    import trimesh

    s = trimesh.creation.annulus(r_min=0.6, r_max=1.0, height=0.4, sections=96).subdivide().subdivide()
    return generate_tet_mesh(s.vertices, s.faces, name="annulus")


def extra(name: str) -> TetMesh:
    """The ``--extra`` inputs (TetGen ``pYa<V>O0``, V from the mean surface edge): a 48-section cone,
    a 2 x 1 x 0.3 box with its faces subdivided twice, a thin cylinder (radius 0.3, height 3, 40
    sections: boundary triangles of aspect ~60) and a bumpy sphere (icosphere(4), radius modulated
    by 15%)."""
    import trimesh

    if name == "cone":
        s = trimesh.creation.cone(radius=1.0, height=2.0, sections=48)
    elif name == "box":
        s = trimesh.creation.box([2, 1, 0.3]).subdivide().subdivide()
    elif name == "cylinder":
        s = trimesh.creation.cylinder(radius=0.3, height=3.0, sections=40)
    else:
        s = trimesh.creation.icosphere(4)
        s.vertices = s.vertices * (1 + 0.15 * np.sin(3 * s.vertices[:, :1]) * np.cos(2 * s.vertices[:, 1:2]))
    v, f = s.vertices, s.faces
    return generate_tet_mesh(v, f, max_volume=default_max_volume(v, f), name=name)


def shared_surface(name: str, suffix: str = ".obj") -> TetMesh | None:
    """TetGen's ``pYa<V>O0`` mesh of the shared surface ``name + suffix`` (None when the file is
    absent or TetGen refuses it, saying why)."""
    path = SHARED / "surface" / f"{name}{suffix}"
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


def caps(tet: TetMesh) -> tuple[int, int]:
    """Tets with 4 boundary vertices and >= 2 boundary faces (boundary-induced;
    only vertex insertion reaches them), and how many of them are slivers."""
    bnd = tet.boundary_vertex_mask
    nbf = np.bincount(tet.boundary_face_tets, minlength=tet.n_tets)
    cap = bnd[tet.tets].all(axis=1) & (nbf >= 2)
    from meshlab_smooth.tet.quality import tet_quality

    rr = tet_quality(tet, metrics=["radius_ratio"])["radius_ratio"]
    return int(cap.sum()), int((cap & (rr > 10.0)).sum())


def measure(tet: TetMesh, seconds: float, ref_boundary: set | None) -> dict:
    q = quality_summary(tet)
    ncap, ncap_sliv = caps(tet)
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
        "caps": ncap,
        "cap_slivers": ncap_sliv,
        "seconds": seconds,
    }
    if ref_boundary is not None:
        row["boundary_unchanged"] = boundary_key(tet) == ref_boundary
    return row


# ------------------------------------------------------------------ tools
#: Seconds after which a peer tool's run is stopped and reported as unfinished.
TOOL_TIMEOUT = 600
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
    """MMG's ``-optim -nosurf [-noinsert]``, timed the way ours is: in memory (mmgpy's
    ``MmgMesh3D.remesh``: arrays in, arrays out, no files); the ``mmg3d_O3`` binary with file I/O
    only when mmgpy is not installed. Returns ((mesh, seconds), None) or (None, why)."""
    if not _has_mmgpy():
        return _run_mmg_binary(tet, noinsert)
    try:
        P, T, sec = _mmg_in_memory(tet.points, tet.tets, noinsert)
    except Exception as exc:  # noqa: BLE001 - a peer's failure is reported, not raised
        return None, f"mmg failed: {exc}"
    return (TetMesh(P, T, orient="fix", name="mmg"), sec), None


def _has_mmgpy() -> bool:
    """mmgpy (MMG's in-memory API) is installed."""
    return importlib.util.find_spec("mmgpy") is not None


def _mmg_in_memory(points, tets, noinsert: bool):
    """MMG's ``-optim -nosurf [-noinsert]`` through mmgpy on arrays: (points, tets, seconds), timed
    around the call (arrays in, arrays out)."""
    import mmgpy

    points = np.ascontiguousarray(points, dtype=np.float64)
    tets = np.ascontiguousarray(tets, dtype=np.int32)
    t0 = time.perf_counter()
    m = mmgpy.MmgMesh3D(points, tets)
    m.remesh(optim=1, nosurf=1, verbose=-1, **({"noinsert": 1} if noinsert else {}))
    P, T = m.get_vertices(), m.get_elements()
    return P, T, time.perf_counter() - t0


def _run_mmg_binary(tet: TetMesh, noinsert: bool):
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
        try:
            proc = subprocess.run(cmd, capture_output=True, text=True, timeout=TOOL_TIMEOUT)
        except subprocess.TimeoutExpired:
            return None, f"mmg did not finish in {TOOL_TIMEOUT} s"
        sec = time.perf_counter() - t0
        if proc.returncode != 0 or not dst.exists():
            return None, f"mmg failed: {proc.stderr[-300:]}"
        m = meshio.read(dst)
        tets = np.vstack([c.data for c in m.cells if c.type == "tetra"])
        return (TetMesh(m.points, tets, orient="fix", name="mmg"), sec), None


def _gmsh_worker(src: str, dst: str) -> None:
    """Child process of :func:`run_gmsh`: Netgen-optimize the .msh ``src``, write
    points, tets and seconds to the .npz ``dst`` (gmsh may crash on some inputs)."""
    import gmsh

    gmsh.initialize(["-noenv"], readConfigFiles=False)
    gmsh.option.setNumber("General.Terminal", 0)
    gmsh.open(src)
    t0 = time.perf_counter()
    # force: without it gmsh skips the optimizer on discrete (imported) entities
    gmsh.model.mesh.optimize("Netgen", force=True)
    sec = time.perf_counter() - t0
    tags, coords, _ = gmsh.model.mesh.getNodes()
    pts = np.zeros((int(tags.max()) + 1, 3))
    pts[tags.astype(np.int64)] = coords.reshape(-1, 3)
    _, node_tags = gmsh.model.mesh.getElementsByType(4)
    gmsh.finalize()
    np.savez(dst, points=pts, tets=node_tags.astype(np.int64).reshape(-1, 4), seconds=sec)


def run_gmsh(tet: TetMesh):
    """gmsh's Netgen optimizer on the mesh read from a .msh file (one discrete
    surface, one discrete volume), in a child process. The result is validated
    (exact orientation, conforming faces, same volume) before it is reported."""
    try:
        import gmsh  # noqa: F401
        import meshio
    except ImportError:
        return None, "gmsh not installed (pip install gmsh)"
    with tempfile.TemporaryDirectory() as tmp:
        src, dst = Path(tmp) / "in.msh", Path(tmp) / "out.npz"
        bf = tet.boundary_faces
        meshio.write(src, meshio.Mesh(tet.points, [("triangle", bf), ("tetra", tet.tets)], cell_data={
            "gmsh:physical": [np.full(len(bf), 1), np.full(tet.n_tets, 2)],
            "gmsh:geometrical": [np.full(len(bf), 1), np.full(tet.n_tets, 1)]}), file_format="gmsh22", binary=False)
        try:
            proc = subprocess.run([sys.executable, __file__, "--gmsh-worker", str(src), str(dst)],
                                  capture_output=True, text=True, timeout=TOOL_TIMEOUT)
        except subprocess.TimeoutExpired:
            return None, f"gmsh Netgen did not finish in {TOOL_TIMEOUT} s"
        if proc.returncode != 0 or not dst.exists():
            return None, f"gmsh Netgen crashed (exit code {proc.returncode}): {proc.stderr.strip()[-160:]}"
        with np.load(dst) as z:
            pts, tets, sec = z["points"], z["tets"], float(z["seconds"])
    try:
        out = TetMesh(pts, tets, orient="reject", name="gmsh")
    except Exception as exc:  # the result is not a valid tet mesh
        degenerate = int(sum(len(set(r)) < 4 for r in tets.tolist()))
        return None, (f"gmsh Netgen output is not a valid mesh ({len(tets)} tets, {degenerate} with a repeated "
                      f"vertex; {sec:.2f} s): {str(exc)[:160]}")
    if abs(out.signed_volumes().sum() - tet.signed_volumes().sum()) > 1e-9 * abs(tet.signed_volumes().sum()):
        return None, "gmsh Netgen output does not fill the input's volume"
    return (out, sec), None


# ------------------------------------------------------------------ ours
def warm_up():
    """Compile (or load from cache) every numba kernel outside the timings."""
    from meshlab_smooth.tet.improve.pipeline import improve_tet_mesh
    from meshlab_smooth.tet.improve.smoothing import smooth_tet_mesh

    small = icosphere(subdivisions=1, volume=0.01)
    improve_tet_mesh(small, max_rounds=2)
    improve_tet_mesh(small, max_rounds=1, insert_nodes=False)
    smooth_tet_mesh(small, "cvt", 1, flip=True, flip_mode="naive")


def run_ours(tet: TetMesh, insert: bool, rounds: int = 30, time_limit: float | None = None,
             threshold: float = DEFAULT_THRESHOLD):
    from meshlab_smooth.tet.improve.pipeline import improve_tet_mesh

    t0 = time.perf_counter()
    out, stats = improve_tet_mesh(tet, insert_nodes=insert, max_rounds=rounds, time_limit=time_limit,
                                  threshold=threshold)
    return out, time.perf_counter() - t0, stats


def run_thesis(tet: TetMesh, method: str, mode: str):
    from meshlab_smooth.tet.improve.smoothing import smooth_tet_mesh

    t0 = time.perf_counter()
    out, stats = smooth_tet_mesh(tet, method, iterations=5, flip=True, flip_mode=mode)
    return out, time.perf_counter() - t0


# ------------------------------------------------------------------ report
COLS = [("tets", "{:>7d}"), ("min_dihedral", "{:7.2f}"), ("max_dihedral", "{:7.2f}"),
        ("p1_min_dihedral", "{:7.2f}"), ("under_10", "{:6d}"), ("under_20", "{:6d}"),
        ("max_radius_ratio", "{:8.2f}"), ("slivers", "{:6d}"), ("caps", "{:5d}"), ("cap_slivers", "{:5d}"),
        ("min_solid_norm", "{:6.3f}"),
        ("share_below_bound", "{:7.4f}"), ("seconds", "{:7.2f}")]
HEAD = ("input", "method", "tets", "minDih", "maxDih", "p1Dih", "<10", "<20", "maxRR", "sliv", "caps",
        "capSl", "minSA", "<bound", "sec", "bnd")


def print_row(name, method, row):
    cells = [f"{name:<10}", f"{method:<22}"] + [fmt.format(row[k]) for k, fmt in COLS]
    cells.append({True: "same", False: "CHANGED"}.get(row.get("boundary_unchanged"), "-"))
    print(" ".join(cells), flush=True)


#: The issue's target for our default run: at most this many times MMG's seconds on the same input.
TARGET_X_MMG = 3.0


def bench_input(name, tet, thesis_rows, results, save, unlimited=False, target=None):
    from meshlab_smooth.tet.improve.bounds import boundary_bounds

    ref = boundary_key(tet)
    rows = {}
    results[name] = rows

    def add(method, mesh, sec, extra=None):
        row = measure(mesh, sec, ref)
        if extra:
            row.update(extra)
        rows[method] = row
        print_row(name, method, row)
        save()

    bb = boundary_bounds(tet)
    rows["frozen_boundary_bounds"] = bb
    print(f"{name:<10} frozen boundary: {bb['caps']} caps ({bb['cap_slivers']} slivers) = tets with 4 boundary "
          f"vertices and >= 2 boundary faces; best tet on the worst boundary triangles: combined "
          f"{bb['bound_combined']:.3f}, min solid {bb['bound_min_solid_norm']:.3f}; boundary triangle angles "
          f"{bb['boundary_min_angle']:.1f}-{bb['boundary_max_angle']:.1f} deg", flush=True)
    add("input", tet, 0.0)
    mmg_sec = None
    for noinsert in (True, False):
        res, err = run_mmg(tet, noinsert)
        key = "mmg_noinsert" if noinsert else "mmg"
        if res is None:
            rows[key] = {"error": err}
            print(f"{name:<10} {key:<22} {err}")
        else:
            add(key, *res)
            mmg_sec = res[1]
    out, sec, st = run_ours(tet, insert=False)
    add("ours_fixed_vertices", out, sec, {"stats": st})
    # the default run: its own time budget (improve_tet_mesh's default_time_limit), nothing from MMG
    out, sec, st = run_ours(tet, insert=True)
    add("ours_node_operators", out, sec, {"stats": st, "time_limit": st.get("time_limit")})
    if unlimited:
        out, sec, st = run_ours(tet, insert=True, time_limit=float("inf"))
        add("ours_node_operators_unlimited", out, sec, {"stats": st})
    if target is not None:
        # a higher quality target and no time limit: how far the pipeline goes (Stellar's figures)
        out, sec, st = run_ours(tet, insert=True, time_limit=float("inf"), threshold=target)
        add(f"ours_target_{target:g}", out, sec, {"stats": st, "threshold": target})
    if thesis_rows:
        for method in ("smart_laplacian", "cvt"):
            for mode in ("naive", "guarded"):
                o, s = run_thesis(tet, method, mode)
                add(f"thesis_{method}_{mode}", o, s)
    res, err = run_gmsh(tet)
    if res is None:
        rows["gmsh_netgen"] = {"error": err}
        print(f"{name:<10} {'gmsh_netgen':<22} {err}")
    else:
        add("gmsh_netgen", *res)
    save()


def targets(results):
    """Per input: the issue's targets for the default run against MMG in the same run ("not run"
    when MMG did not run: no pasted figures stand in for it)."""
    out = {}
    for name, r in results.items():
        if "ours_node_operators" not in r:
            continue  # a partial run
        ins = r["ours_node_operators"]
        mmg = r.get("mmg", {})
        t = {"default_seconds": ins["seconds"], "default_time_limit": ins.get("time_limit")}
        if "seconds" not in mmg:
            t["mmg"] = "not run: " + mmg.get("error", "no MMG")
        else:
            t["time_ratio_to_mmg"] = ins["seconds"] / mmg["seconds"]
            t[f"time_le_{TARGET_X_MMG:g}x_mmg"] = bool(ins["seconds"] <= TARGET_X_MMG * mmg["seconds"])
            t["min_dihedral_above_mmg"] = bool(ins["min_dihedral"] > mmg["min_dihedral"])
            t["slivers_le_mmg"] = bool(ins["slivers"] <= mmg["slivers"])
        if name in ("icosphere", "torus"):
            t["min_dihedral_ge_30"] = bool(ins["min_dihedral"] >= 30.0)
            t["min_solid_ge_0.25"] = bool(ins["min_solid_norm"] >= 0.25)
            t["solid_angle_vs_conjecture"] = ins["min_solid_norm"] / (SOLID_ANGLE_BOUND / REGULAR_SOLID_ANGLE)
        out[name] = t
    return out


def bound_shares(results):
    """Per input: our worst combined quality as a share of the frozen boundary's bound."""
    from meshlab_smooth.tet.improve._kernels import REG_DIHEDRAL, SOLID_WEIGHT

    out = {}
    for name, r in results.items():
        ins, bb = r.get("ours_node_operators"), r.get("frozen_boundary_bounds")
        if not ins or not bb or "min_dihedral" not in ins:
            continue
        comb = min(np.radians(ins["min_dihedral"]) / REG_DIHEDRAL, SOLID_WEIGHT * ins["min_solid_norm"])
        out[name] = {"ours_combined": comb, "bound_combined": bb["bound_combined"],
                     "share_of_bound": comb / bb["bound_combined"]}
    return out


def _measured(cmd: list[str]) -> dict:
    """Run ``cmd`` through a fresh Python process that waits for it and reports
    its seconds and peak resident memory (getrusage RUSAGE_CHILDREN of that
    process holds just this one child)."""
    code = ("import json, resource, subprocess, sys, time; t = time.perf_counter(); "
            "p = subprocess.run(sys.argv[1:], capture_output=True, text=True); "
            "print(json.dumps({'seconds': time.perf_counter() - t, 'returncode': p.returncode, "
            "'maxrss_mb': resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024, "
            "'stdout': p.stdout[-2000:], 'stderr': p.stderr[-500:]}))")
    proc = subprocess.run([sys.executable, "-c", code, *cmd], capture_output=True, text=True)
    return json.loads(proc.stdout)


def _large_worker(src: str, dst: str) -> None:
    """Child process of :func:`bench_large`: one improvement round on the mesh in
    the .npz ``src``; writes the output mesh to the .npz ``dst`` and prints stats."""
    from meshlab_smooth.tet.improve._core import WorkMesh
    from meshlab_smooth.tet.improve.pipeline import improve_work_mesh

    warm_up()  # numba kernels loaded outside the timing
    with np.load(src) as z:
        tet = TetMesh(z["points"], z["tets"], orient="reject")
    t0 = time.perf_counter()
    wm = WorkMesh(tet, spare=0.5)
    st = improve_work_mesh(wm, insert_nodes=True, max_rounds=1)
    work_mb = sum(a.nbytes for a in wm.arrays) / 2**20
    out = wm.to_tetmesh(release=True)
    sec = time.perf_counter() - t0
    np.savez(dst, points=out.points, tets=out.tets)
    print(json.dumps({"seconds": sec, "work_arrays_mb": work_mb, "stats": st},
                     default=float))


def _large_mmg_worker(src: str, dst: str) -> None:
    """Child process of :func:`bench_large`: MMG's ``-optim -nosurf`` in memory through mmgpy on the
    arrays of the .npz ``src`` (timed around the call, as ours is); writes the output to ``dst``."""
    with np.load(src) as z:
        P, T, sec = _mmg_in_memory(z["points"], z["tets"], noinsert=False)
    np.savez(dst, points=P, tets=T)
    print(json.dumps({"seconds": sec}))


def bench_large(results, save):
    """One improvement round of ours on a >= 1M-tet icosphere vs MMG's run on it;
    each tool runs in its own process so that its peak memory is its own."""
    import meshio

    t0 = time.perf_counter()
    tet = icosphere(subdivisions=5, volume=2.5e-4 / 36)  # 1/30 gave 0.89M tets
    gen = time.perf_counter() - t0
    row = {"input_tets": tet.n_tets, "tetgen_seconds": gen, "input": measure(tet, 0.0, None)}
    results["large_icosphere"] = row
    print(f"large icosphere: {tet.n_tets} tets (TetGen {gen:.1f} s)", flush=True)
    with tempfile.TemporaryDirectory() as tmp:
        src, dst = Path(tmp) / "in.npz", Path(tmp) / "out.npz"
        np.savez(src, points=tet.points, tets=tet.tets)
        r = _measured([sys.executable, __file__, "--large-worker", str(src), str(dst)])
        if r["returncode"] == 0 and dst.exists():
            info = json.loads(r["stdout"].strip().splitlines()[-1])
            with np.load(dst) as z:
                out = TetMesh(z["points"], z["tets"], orient="reject")
            row["ours_one_round"] = measure(out, info["seconds"], None)
            row["ours_one_round"].update({"stats": info["stats"], "work_arrays_mb": info["work_arrays_mb"],
                                          "process_peak_rss_mb": r["maxrss_mb"],
                                          "process_seconds_incl_startup": r["seconds"]})
        else:
            row["ours_one_round"] = {"error": r["stderr"]}
        save()
        exe = mmg_binary()
        if _has_mmgpy():  # in memory, in its own process: timed and measured as ours is
            mdst = Path(tmp) / "mmg_out.npz"
            r = _measured([sys.executable, __file__, "--large-mmg-worker", str(src), str(mdst)])
            if r["returncode"] == 0 and mdst.exists():
                with np.load(mdst) as z:
                    out = TetMesh(z["points"], z["tets"], orient="fix")
                row["mmg"] = measure(out, json.loads(r["stdout"].strip().splitlines()[-1])["seconds"], None)
                row["mmg"].update({"process_peak_rss_mb": r["maxrss_mb"], "how": "mmgpy in memory",
                                   "process_seconds_incl_startup": r["seconds"]})
            else:
                row["mmg"] = {"error": r["stderr"]}
        elif exe is None:
            row["mmg"] = {"error": "mmg3d_O3 not found"}
        else:
            msrc, mdst = Path(tmp) / "in.mesh", Path(tmp) / "out.mesh"
            meshio.write(msrc, meshio.Mesh(tet.points, [("tetra", tet.tets)]), file_format="medit")
            r = _measured([exe, "-in", str(msrc), "-out", str(mdst), "-optim", "-nosurf", "-v", "-1"])
            if r["returncode"] == 0 and mdst.exists():
                m = meshio.read(mdst)
                tets = np.vstack([c.data for c in m.cells if c.type == "tetra"])
                row["mmg"] = measure(TetMesh(m.points, tets, orient="fix"), r["seconds"], None)
                row["mmg"].update({"process_peak_rss_mb": r["maxrss_mb"], "how": "binary, file I/O"})
            else:
                row["mmg"] = {"error": r["stderr"]}
        save()
    o, m = row["ours_one_round"], row["mmg"]
    print("large icosphere: ours one round " + (
        f"{o['seconds']:.1f} s, min dihedral {o['min_dihedral']:.2f}, min solid {o['min_solid_norm']:.3f}, "
        f"peak RSS {o['process_peak_rss_mb']:.0f} MB" if "seconds" in o else str(o.get("error"))[:200]) +
        "; mmg " + (f"{m['seconds']:.1f} s, min dihedral {m['min_dihedral']:.2f}, min solid {m['min_solid_norm']:.3f}, "
                    f"peak RSS {m['process_peak_rss_mb']:.0f} MB" if "seconds" in m else str(m.get("error"))[:200]),
        flush=True)


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    if argv[:1] == ["--gmsh-worker"]:
        return _gmsh_worker(argv[1], argv[2])
    if argv[:1] == ["--large-worker"]:
        return _large_worker(argv[1], argv[2])
    if argv[:1] == ["--large-mmg-worker"]:
        return _large_mmg_worker(argv[1], argv[2])
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="the generated inputs only, no thesis rows")
    ap.add_argument("--large", action="store_true", help="also the >= 1M-tet icosphere sweep vs MMG")
    ap.add_argument("--only", nargs="*", help="run only these inputs (icosphere torus capsule annulus spot bob blub "
                    "elbow)")
    ap.add_argument("--unlimited", action="store_true", help="also our node-operator run without a time limit")
    ap.add_argument("--target", type=float, metavar="Q", help="also our node-operator run at quality target Q "
                    f"(improve_tet_mesh's threshold, default {DEFAULT_THRESHOLD:g}) without a time limit")
    ap.add_argument("--extra", action="store_true", help="also a cone, a box, a thin cylinder and a bumpy sphere")
    ap.add_argument("--output", default=str(RESULTS), help="JSON file (default benchmarks/results/tet_improvement.json)")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    warm_up()
    print(f"(numba kernels ready in {time.perf_counter() - t0:.1f} s)")
    print(" ".join(f"{h:<10}" if i == 0 else (f"{h:<22}" if i == 1 else h) for i, h in enumerate(HEAD)))
    inputs = [("icosphere", icosphere), ("torus", torus), ("capsule", capsule), ("annulus", annulus)]
    if not args.quick:
        inputs += [(n, lambda n=n: shared_surface(n)) for n in ("spot", "bob", "blub")] + [("elbow", elbow)]
    if args.extra:
        inputs += [(n, lambda n=n: extra(n)) for n in ("cone", "box", "cylinder", "bumpy")]
    if args.only:
        inputs = [(n, f) for n, f in inputs if n in args.only]
    results: dict = {}
    doc = {"command": "benchmarks/bench_tet_improvement.py " + " ".join(argv),
           "machine": {"python": platform.python_version(), "cpus": os.cpu_count(), "platform": platform.platform()},
           "target_x_mmg": TARGET_X_MMG, "results": results,
           "complete": False}
    out_path = Path(args.output)
    out_path.parent.mkdir(parents=True, exist_ok=True)

    def save():  # after every row, so that a partial run still leaves its data
        doc["targets"] = targets(results)
        doc["share_of_frozen_boundary_bound"] = bound_shares(results)
        out_path.write_text(json.dumps(doc, indent=1, default=float))

    for name, make in inputs:
        tet = make()
        if tet is None:
            print(f"{name:<10} skipped (absent from {SHARED} or not usable)")
            continue
        bench_input(name, tet, thesis_rows=not args.quick and name in ("icosphere", "torus"), results=results,
                    save=save, unlimited=args.unlimited, target=args.target)
    for name, t in targets(results).items():
        print(f"{name}: " + ", ".join(f"{k}={v if not isinstance(v, float) else round(v, 3)}" for k, v in t.items()))
    for name, t in bound_shares(results).items():
        print(f"{name}: ours combined {t['ours_combined']:.3f} = {100 * t['share_of_bound']:.1f}% of the frozen "
              f"boundary's bound {t['bound_combined']:.3f}")
    if args.large:
        bench_large(results, save)
    doc["complete"] = True
    save()
    print(f"wrote {args.output}")


if __name__ == "__main__":
    main()
