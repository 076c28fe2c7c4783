"""The bad-input catalogue through the Python API: a clear error, or handled; inputs unchanged."""

from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np
import pymeshlab
import pytest

from meshlab_smooth import MeshInputError, MeshSet


def digest(path: Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


@pytest.mark.parametrize("name, text, message", [
    ("missing.ply", None, "file not found"),
    ("mesh.abcd", "x", "unknown mesh file extension '.abcd'"),
    ("noext", "x", "no extension"),
    ("corrupt.ply", "ply\nformat nonsense\n", "cannot read this mesh file"),
    ("corrupt.off", "OFF\n3 1 0\n0 0\n", "cannot read this mesh file"),
    ("empty.obj", "", "empty file"),
    ("nan.obj", "v 0 0 0\nv 1 nan 0\nv 0 1 0\nf 1 2 3\n", "line 2 has a non-finite number"),
    ("inf.off", "OFF\n3 1 0\n0 0 0\n1 0 inf\n0 1 0\n3 0 1 2\n", "line 4 has a non-finite number"),
])
def test_unreadable_files_are_clear_errors(tmp_path, name, text, message):
    path = tmp_path / name
    if text is not None:
        path.write_text(text)
    ms = MeshSet()
    with pytest.raises(MeshInputError, match=message) as info:
        ms.load_new_mesh(path)
    assert str(path) in str(info.value)
    assert ms.mesh_number() == 0
    if text is not None:
        assert path.read_text() == text


@pytest.mark.parametrize("fmt", ["binary.ply", "binary_be.ply", "stl"])
def test_binary_files_with_nan_vertices_are_clear_errors(tmp_path, fmt):
    # pymeshlab drops a binary file's NaN vertex with its faces: the mesh came in with a hole, silently
    import trimesh
    from plyfile import PlyData, PlyElement

    sphere = trimesh.creation.icosphere(2)
    V, F = np.array(sphere.vertices), np.array(sphere.faces)
    V[3] = np.nan
    path = tmp_path / f"sphere.{fmt.split('.')[-1]}"
    if fmt == "stl":
        trimesh.Trimesh(V, F, process=False).export(path)
        message = "5 triangles have NaN/inf corner coordinates"
    else:
        order = ">" if fmt == "binary_be.ply" else "<"
        vertex = np.array([tuple(p) for p in V], dtype=[("x", "f8"), ("y", "f8"), ("z", "f8")])
        face = np.array([(list(t),) for t in F], dtype=[("vertex_indices", "i4", (3,))])
        PlyData([PlyElement.describe(vertex, "vertex"), PlyElement.describe(face, "face")],
                byte_order=order).write(str(path))
        message = r"1 vertices have NaN/inf coordinates \(first ids \[3\]\)"
    before = digest(path)
    ms = MeshSet()
    with pytest.raises(MeshInputError, match=message) as info:
        ms.load_new_mesh(path)
    assert str(path) in str(info.value)
    assert ms.mesh_number() == 0
    assert digest(path) == before
    # a clean binary file still loads, whole
    V[3] = sphere.vertices[3]
    trimesh.Trimesh(V, F, process=False).export(tmp_path / "clean.ply")
    ms.load_new_mesh(tmp_path / "clean.ply")
    assert (ms.current_mesh().vertex_number(), ms.current_mesh().face_number()) == (len(V), len(F))


def test_big_endian_ply_doubles_load_as_the_file_says(tmp_path):
    # pymeshlab reads a big-endian PLY's double coordinates as garbage (1e+178), silently
    import trimesh
    from plyfile import PlyData, PlyElement

    sphere = trimesh.creation.icosphere(2)
    V, F = np.array(sphere.vertices), np.array(sphere.faces)
    vertex = np.array([tuple(p) for p in V], dtype=[("x", "f8"), ("y", "f8"), ("z", "f8")])
    face = np.array([(list(t),) for t in F], dtype=[("vertex_indices", "i4", (3,))])
    path = tmp_path / "big.ply"
    PlyData([PlyElement.describe(vertex, "vertex"), PlyElement.describe(face, "face")], byte_order=">").write(str(path))
    ms = MeshSet()
    with pytest.warns(UserWarning, match="misreads this big-endian PLY"):
        ms.load_new_mesh(path)
    m = ms.current_mesh()
    assert np.array_equal(m.vertex_matrix(), V)
    assert np.array_equal(np.sort(np.sort(m.face_matrix(), axis=1), axis=0), np.sort(np.sort(F, axis=1), axis=0))


def test_point_cloud_loads_but_surface_code_refuses_it(tmp_path):
    path = tmp_path / "points.obj"
    path.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\n")
    ms = MeshSet()
    ms.load_new_mesh(path)  # pymeshlab loads point clouds; so do we
    assert ms.current_mesh().face_number() == 0
    from meshlab_smooth.io.surface import load_mesh

    with pytest.raises(MeshInputError, match="no faces"):
        load_mesh(MeshSet(), path, require_faces=True)


def _meshset_with(vertices, faces) -> MeshSet:
    ms = MeshSet()
    ms.add_mesh(pymeshlab.Mesh(np.asarray(vertices, float), np.asarray(faces, np.int32)), "m")
    return ms


def test_zero_area_faces_are_counted_not_nan():
    ms = _meshset_with([[0, 0, 0], [1, 0, 0], [2, 0, 0], [0, 1, 0]], [[0, 1, 2], [0, 1, 3]])
    result = ms.compute_scalar_by_triangle_quality_per_face(metric="radius_ratio")
    q = ms.current_mesh().face_scalar_array()
    assert np.isinf(q[0]) and np.isfinite(q[1])
    assert result["infinite"] == 1
    summary = ms.get_triangle_quality_measures()
    assert summary["degenerate_faces"] == 1
    assert summary["metrics"]["min_angle"]["min"] == 0.0


_NONFINITE_LAYER = """
import sys, numpy as np, pymeshlab
from meshlab_smooth import MeshInputError, MeshSet
ms = pymeshlab.MeshSet(); ms.create_sphere(subdiv=1)
V = np.array(ms.current_mesh().vertex_matrix()); F = np.array(ms.current_mesh().face_matrix())
V[3] = float(sys.argv[1])
ms = MeshSet(); ms.add_mesh(pymeshlab.Mesh(V, F), "m")
out = ms.compute_scalar_by_triangle_quality_per_face(metric="min_angle")
q = ms.current_mesh().face_scalar_array()
touching = (F == 3).any(axis=1)
assert np.isnan(q[touching]).all() and np.isfinite(q[~touching]).all(), q
colors = ms.current_mesh().face_color_matrix()
assert np.allclose(colors[touching], colors[touching][0]) and np.isfinite(colors).all()
try:
    ms.apply_coord_odt_smoothing()
except MeshInputError as e:
    assert "vertices have NaN or infinite coordinates (first ids: 3)" in str(e), e
else:
    raise AssertionError("smoothing accepted a non-finite vertex")
assert np.array_equal(ms.current_mesh().vertex_matrix(), V, equal_nan=True)
print("ok")
"""


@pytest.mark.parametrize("value", ["nan", "inf"])
def test_a_layer_with_a_non_finite_vertex_is_measured_and_refused_clearly(value):
    # MeshLab's colour ramp indexes its table by the face quality: a NaN quality aborted the whole
    # process (pymeshlab's compute_color_from_scalar_per_face); so this runs in a child process
    import subprocess
    import sys

    run = subprocess.run([sys.executable, "-c", _NONFINITE_LAYER, value], capture_output=True, text=True,
                         timeout=600)
    assert run.returncode == 0 and run.stdout.strip().endswith("ok"), run.stdout + run.stderr
    assert "RuntimeWarning" not in run.stderr, run.stderr


def test_duplicate_vertices_and_soup_are_handled():
    # two triangles that share an edge only through duplicated vertices
    ms = _meshset_with([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]],
                       [[0, 1, 2], [3, 5, 4]])
    summary = ms.get_triangle_quality_measures()
    assert summary["faces"] == 2
    ms.meshing_remove_duplicate_vertices()  # the native repair step the cleanup script uses
    assert ms.current_mesh().vertex_number() == 4


def test_nonmanifold_edges_are_reported():
    # a "book": three triangles on one edge
    ms = _meshset_with([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1]],
                       [[0, 1, 2], [1, 0, 3], [0, 1, 4]])
    summary = ms.get_triangle_quality_measures()
    assert summary["nonmanifold_edges"] == 1


def test_inconsistent_winding_is_detected():
    from meshlab_smooth.surface.mesh import SurfaceMesh

    s = SurfaceMesh(np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]], float),
                    np.array([[0, 1, 2], [1, 2, 3]]))  # shared edge 1-2 used in the same direction twice
    assert not s.is_consistently_oriented
    assert SurfaceMesh(s.vertices, np.array([[0, 1, 2], [2, 1, 3]])).is_consistently_oriented


@pytest.mark.shared
def test_shared_bad_meshes(shared_meshes):
    bad = shared_meshes / "bad"
    before = {p.name: digest(p) for p in bad.iterdir()}
    ms = MeshSet()
    ms.load_new_mesh(bad / "cycloidal_nonmanifold.ply")
    s = ms.get_triangle_quality_measures()
    assert s["nonmanifold_edges"] == 242
    ms = MeshSet()
    ms.load_new_mesh(bad / "wallhole_degenerate.obj")
    assert ms.get_triangle_quality_measures()["degenerate_faces"] >= 8
    ms = MeshSet()
    ms.load_new_mesh(bad / "soup.stl")
    surface = ms.current_surface()
    assert surface.faces.shape == (100, 3)
    assert surface.n_components == 100
    assert {p.name: digest(p) for p in bad.iterdir()} == before


@pytest.mark.parametrize("filter_name", ["compute_scalar_by_triangle_quality_per_face",
                                         "compute_scalar_by_triangle_quality_per_vertex",
                                         "get_triangle_quality_measures"])
def test_quality_filters_on_a_point_cloud_say_so(filter_name):
    # the per-face filter failed with "ValueError: cannot reshape array of size 0"
    from meshlab_smooth import FilterError

    ms = MeshSet()
    V = np.random.default_rng(0).normal(size=(50, 3))
    ms.add_mesh(pymeshlab.Mesh(vertex_matrix=V), "points")
    with pytest.raises(FilterError, match=r"no faces \(50 vertices, 0 faces\)"):
        getattr(ms, filter_name)()
    np.testing.assert_array_equal(ms.current_mesh().vertex_matrix(), V)
