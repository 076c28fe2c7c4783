"""TetGen generation: presets, boundary preservation, clear errors on bad surfaces."""

import os

import numpy as np
import pytest
import trimesh

from meshlab_smooth.errors import MeshInputError
from meshlab_smooth.tet.generate import (
    check_closed_surface,
    default_max_volume,
    generate_tet_mesh,
    tetgen_switches,
)
from meshlab_smooth.tet.mesh import unique_rows
from meshlab_smooth.tet.quality import quality_summary


def sphere(level=2):
    s = trimesh.creation.icosphere(level)
    return np.asarray(s.vertices), np.asarray(s.faces)


def enclosed_volume(v, f):
    p = v[f]
    return np.einsum("ij,ij->i", p[:, 0], np.cross(p[:, 1], p[:, 2])).sum() / 6


def same_faces(a, b):
    ua, ub = unique_rows(np.sort(a, axis=1))[0], unique_rows(np.sort(b, axis=1))[0]
    return ua.shape == ub.shape and np.array_equal(ua, ub)


def test_switch_presets():
    assert tetgen_switches("thesis", 0.5) == "pYa0.5O0Q"
    assert tetgen_switches("thesis", None) == "pYO0Q"
    assert tetgen_switches("quality", 0.25) == "pYq1.414a0.25Q"
    assert tetgen_switches("quality", 1e-7, ratio=1.2) == "pYq1.2a0.0000001Q"  # no exponent
    assert tetgen_switches("thesis", float("inf")) == "pYO0Q"
    with pytest.raises(MeshInputError, match="mode must be"):
        tetgen_switches("fast")
    with pytest.raises(MeshInputError, match="ratio must be > 1"):
        tetgen_switches("quality", ratio=0.9)


@pytest.mark.parametrize("mode", ["thesis", "quality"])
def test_generate_keeps_the_boundary(mode, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    v, f = sphere(2)
    m = generate_tet_mesh(v, f, mode=mode, max_volume=0.01)
    assert np.all(m.orientation() == 1)
    assert np.array_equal(m.points[: len(v)], v)  # Y: surface points first, unchanged
    assert same_faces(m.boundary_faces, f)
    assert np.isclose(m.signed_volumes().sum(), enclosed_volume(v, f))
    # TetGen meets the bound wherever it may refine; with Y a few tets pinned to the
    # unsplittable boundary stay larger
    assert np.percentile(m.signed_volumes(), 90) <= 0.01
    assert len(m.interior_vertices) > 0
    assert list(tmp_path.iterdir()) == []  # TetGen leaves no files behind


def test_volume_bound_and_custom_switches():
    v, f = sphere(2)
    fine = generate_tet_mesh(v, f, max_volume=0.005)
    coarse = generate_tet_mesh(v, f, max_volume=float("inf"))
    custom = generate_tet_mesh(v, f, switches="pYQ")
    assert fine.n_tets > coarse.n_tets
    assert custom.n_tets == coarse.n_tets and np.array_equal(custom.tets, coarse.tets)
    auto = generate_tet_mesh(v, f)
    assert np.percentile(auto.signed_volumes(), 90) <= default_max_volume(v, f)
    assert auto.n_tets > fine.n_tets


def test_return_map_skips_unused_vertices():
    v, f = sphere(1)
    v2 = np.vstack([[[5.0, 5, 5]], v])
    m, vmap = generate_tet_mesh(v2, f + 1, max_volume=0.05, return_map=True)
    assert vmap[0] == -1
    assert np.array_equal(m.points[vmap[1:]], v)
    assert same_faces(m.boundary_faces, vmap[f + 1])


def test_open_surface_is_a_clear_error():
    v, f = sphere(1)
    with pytest.raises(MeshInputError, match=r"cap: the surface is not closed: 3 edges belong to one face only"):
        generate_tet_mesh(v, f[1:], name="cap")


def test_non_manifold_surface():
    v, f = sphere(1)
    w = v + [3.0, 0, 0]
    # glue a second sphere along one edge of the first: that edge gets 4 faces
    a, b = f[0, 0], f[0, 1]
    ff = f + len(v)
    ff[ff == f[0, 0] + len(v)] = a
    ff[ff == f[0, 1] + len(v)] = b
    with pytest.raises(MeshInputError, match=r"not manifold: 1 edges belong to more than two faces"):
        check_closed_surface(np.vstack([v, w]), np.vstack([f, ff]))


def test_self_intersecting_surface_reports_tetgen(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    v, f = sphere(1)
    v2 = np.vstack([v, v + 0.5])
    f2 = np.vstack([f, f + len(v)])
    with pytest.raises(MeshInputError, match=r"two balls: TetGen failed .*self-intersect"):
        generate_tet_mesh(v2, f2, name="two balls")
    assert list(tmp_path.iterdir()) == []


_CRASHING_TETGEN = """
import numpy as np, trimesh
from meshlab_smooth.errors import MeshInputError
from meshlab_smooth.tet.generate import generate_tet_mesh
a = trimesh.creation.icosphere(subdivisions=2)
b = trimesh.creation.icosphere(subdivisions=2)
b.apply_translation([0.5, 0, 0])
both = trimesh.util.concatenate([a, b])
try:
    generate_tet_mesh(both.vertices, both.faces, name="overlapping balls")
except MeshInputError as e:
    print(e)
"""


def test_a_surface_that_crashes_tetgen_is_an_error_not_a_crash(tmp_path):
    # on these two overlapping icospheres TetGen corrupts its heap and aborts (glibc: "malloc(): invalid
    # size"); it runs in a forked child, so the caller gets an error (a child process here, so that a
    # crash cannot take the test run with it)
    import subprocess
    import sys

    run = subprocess.run([sys.executable, "-c", _CRASHING_TETGEN], capture_output=True, text=True, timeout=300,
                         cwd=tmp_path)
    assert run.returncode == 0, run.stderr[-2000:]
    assert "overlapping balls: TetGen" in run.stdout and ("crashed" in run.stdout or "failed" in run.stdout)
    assert list(tmp_path.iterdir()) == []  # TetGen's scratch files stay out of the working folder


@pytest.mark.parametrize(
    "change, message",
    [
        (lambda v, f: (v, np.vstack([f, f[:1]])), "1 faces are duplicates|2 faces are duplicates"),
        (lambda v, f: (v, np.vstack([f[:-1], [[0, 0, 1]]])), "1 faces repeat a vertex"),
        (lambda v, f: (np.where(np.arange(len(v))[:, None] == 3, np.nan, v), f), "1 vertices are not finite"),
        (lambda v, f: (v, np.vstack([f, [[0, 1, 999]]])), r"outside \[0, 42\)"),
        (lambda v, f: (v[:, :2], f), r"shape \(n >= 4, 3\)"),
        (lambda v, f: (v, f.astype(float)), "must be integers"),
    ],
)
def test_bad_surfaces(change, message):
    v, f = sphere(1)
    v2, f2 = change(v.copy(), f.copy())
    with pytest.raises(MeshInputError, match=message):
        generate_tet_mesh(v2, f2)


def test_zero_area_face():
    v, f = sphere(1)
    v = v.copy()
    a, b, c = f[0]
    v[c] = v[a]  # two corners coincide: zero area
    with pytest.raises(MeshInputError, match="zero area"):
        check_closed_surface(v, f)


def test_real_surface_thesis_mode_has_slivers(shared_meshes):
    s = trimesh.load(shared_meshes / "surface" / "spot.obj", process=True)
    s.merge_vertices(merge_tex=True, merge_norm=True)
    v, f = np.asarray(s.vertices), np.asarray(s.faces)
    m = generate_tet_mesh(v, f, max_volume=8 * default_max_volume(v, f), name="spot.obj")
    assert same_faces(m.boundary_faces, f)
    assert np.isclose(m.signed_volumes().sum(), abs(enclosed_volume(v, f)))
    q = quality_summary(m)
    assert q["inverted"] == 0 and q["degenerate"] == 0
    assert q["slivers"] > 0  # without quality switches TetGen leaves slivers (thesis sec. 4.3)


def test_real_open_surface_named(shared_meshes):
    s = trimesh.load(shared_meshes / "surface" / "hand_lowres.obj", process=True)
    with pytest.raises(MeshInputError, match=r"hand_lowres.obj: the surface is not closed"):
        generate_tet_mesh(s.vertices, s.faces, name=os.fspath(shared_meshes / "surface" / "hand_lowres.obj"))
