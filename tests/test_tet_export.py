"""Export for inspection: VTU/VTK with metrics, MeshLab PLYs with face quality."""

import meshio
import numpy as np
import pymeshlab
import pytest
import trimesh

from meshlab_smooth.errors import MeshInputError
from meshlab_smooth.io.volume import read_tet_mesh
from meshlab_smooth.io.inspection import (
    INF_VALUE,
    worst_tets,
    write_boundary_quality_ply,
    write_quality_volume,
    write_worst_tets_ply,
)
from meshlab_smooth.tet.generate import generate_tet_mesh
from meshlab_smooth.tet.mesh import TetMesh
from meshlab_smooth.tet.quality import METRICS, tet_quality


@pytest.fixture(scope="module")
def ball():
    s = trimesh.creation.icosphere(2)
    return generate_tet_mesh(s.vertices, s.faces, max_volume=0.01)


def load_ply(path):
    ms = pymeshlab.MeshSet()
    ms.load_new_mesh(str(path))
    return ms  # the MeshSet owns the mesh: keep it alive


@pytest.mark.parametrize("name", ["q.vtu", "q.vtk"])
def test_volume_file_has_every_metric(ball, tmp_path, name):
    q = tet_quality(ball)
    path = write_quality_volume(tmp_path / name, ball, q)
    raw = meshio.read(path)
    assert raw.cells[0].type == "tetra" and len(raw.cells[0].data) == ball.n_tets
    for k in METRICS:
        assert np.allclose(raw.cell_data[k][0], q[k]), k
    back = read_tet_mesh(path)
    assert np.array_equal(back.tets, ball.tets)


def test_infinite_values_capped(tmp_path):
    p = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1], [0.5, 0, 0.5]])
    flat = TetMesh(p, [[0, 1, 2, 3], [0, 1, 3, 4]], allow_degenerate=True, manifold_boundary="allow")
    path = write_quality_volume(tmp_path / "f.vtu", flat, inf_value=123.0)
    raw = meshio.read(path)
    assert raw.cell_data["radius_ratio"][0][1] == 123.0
    assert np.all(np.isfinite(raw.cell_data["aspect_gamma"][0]))


def test_boundary_ply_carries_adjacent_tet_quality(ball, tmp_path):
    q = tet_quality(ball)
    path = write_boundary_quality_ply(tmp_path / "b.ply", ball, "min_dihedral", q)
    ms = load_ply(path)
    m = ms.current_mesh()
    v, f, _ = ball.boundary_surface()
    assert m.face_number() == len(f) and m.vertex_number() == len(v)
    assert m.has_face_scalar() and m.has_face_color()
    assert np.allclose(m.face_scalar_array(), q["min_dihedral"][ball.boundary_face_tets])
    assert np.allclose(m.vertex_matrix(), v)
    assert np.array_equal(m.face_matrix(), f)
    # colours: MeshLab's quality ramp over the metric's fixed span (min dihedral 0..70.5 deg), so the
    # worst face is the reddest and the best the bluest, and a 0-degree face would be pure red
    from meshlab_smooth.quality.colors import quality_colors

    qual, col = m.face_scalar_array(), m.face_color_matrix()
    np.testing.assert_allclose(col, quality_colors(qual, "min_dihedral"), atol=1 / 255 + 1e-9)
    assert col[np.argmin(qual), 0] >= col[np.argmax(qual), 0] and col[np.argmax(qual), 2] >= col[np.argmin(qual), 2]
    np.testing.assert_allclose(quality_colors(np.array([0.0, 70.5]), "min_dihedral")[:, :3], [[1, 0, 0], [0, 0, 1]])


def test_worst_tets_ply_shrunk_with_quality(ball, tmp_path):
    q = tet_quality(ball)
    ids = worst_tets(ball, "radius_ratio", q, count=15)
    assert np.all(np.diff(q["radius_ratio"][ids]) <= 0)
    assert q["radius_ratio"][ids[-1]] >= np.sort(q["radius_ratio"])[-15]
    n = write_worst_tets_ply(tmp_path / "w.ply", ball, "radius_ratio", q, count=15, shrink=0.5)
    assert n == 15
    ms = load_ply(tmp_path / "w.ply")
    m = ms.current_mesh()
    assert m.face_number() == 60
    fq = m.face_scalar_array().reshape(15, 4)
    assert np.allclose(fq, q["radius_ratio"][ids][:, None])
    verts = m.vertex_matrix()[m.face_matrix()].reshape(15, 12, 3)
    tet_pts = ball.points[ball.tets[ids]]
    centroid = tet_pts.mean(axis=1)
    assert np.allclose(verts.mean(axis=1), centroid)
    # each corner moved half way to the centroid
    corners = np.unique(np.round(verts[0], 12), axis=0)
    want = np.unique(np.round(centroid[0] + 0.5 * (tet_pts[0] - centroid[0]), 12), axis=0)
    assert np.allclose(corners, want)


def test_worst_tets_by_threshold_and_lower_is_worse(ball, tmp_path):
    q = tet_quality(ball)
    low = worst_tets(ball, "min_dihedral", q, threshold=20.0)
    assert set(low) == set(np.flatnonzero(q["min_dihedral"] < 20.0))
    assert np.all(np.diff(q["min_dihedral"][low]) >= 0)
    with pytest.warns(UserWarning, match="nothing written"):
        n = write_worst_tets_ply(tmp_path / "none.ply", ball, "radius_ratio", q, threshold=1e9)
    assert n == 0 and not (tmp_path / "none.ply").exists()


def test_export_errors(ball, tmp_path):
    with pytest.raises(MeshInputError, match="unknown tet metric"):
        write_boundary_quality_ply(tmp_path / "b.ply", ball, "beauty")
    with pytest.raises(MeshInputError, match="written as .ply"):
        write_boundary_quality_ply(tmp_path / "b.obj", ball)
    with pytest.raises(MeshInputError, match="shrink must be"):
        write_worst_tets_ply(tmp_path / "w.ply", ball, shrink=0.0)
    with pytest.raises(MeshInputError, match="does not exist"):
        write_worst_tets_ply(tmp_path / "no" / "w.ply", ball)
    assert INF_VALUE == 1e6


def test_real_mesh_exports(shared_meshes, tmp_path):
    elbow = read_tet_mesh(shared_meshes / "tet" / "elbow.mesh")
    write_quality_volume(tmp_path / "elbow.vtu", elbow)
    write_boundary_quality_ply(tmp_path / "elbow_boundary.ply", elbow)
    assert write_worst_tets_ply(tmp_path / "elbow_worst.ply", elbow, count=50) == 50
    raw = meshio.read(tmp_path / "elbow.vtu")
    assert "medit:ref" in raw.cell_data and "min_solid_angle_normalized" in raw.cell_data


def test_vtk_readers_open_the_files(ball, tmp_path):
    vtk = pytest.importorskip("vtk")
    from vtkmodules.util.numpy_support import vtk_to_numpy

    q = tet_quality(ball)
    write_quality_volume(tmp_path / "p.vtu", ball, q)
    write_quality_volume(tmp_path / "p.vtk", ball, q)
    for reader, name in ((vtk.vtkXMLUnstructuredGridReader(), "p.vtu"), (vtk.vtkUnstructuredGridReader(), "p.vtk")):
        reader.SetFileName(str(tmp_path / name))
        if hasattr(reader, "ReadAllScalarsOn"):
            reader.ReadAllScalarsOn()
        reader.Update()
        grid = reader.GetOutput()
        assert grid.GetNumberOfCells() == ball.n_tets and grid.GetCellType(0) == vtk.VTK_TETRA
        arr = grid.GetCellData().GetArray("radius_ratio")
        assert arr is not None, name
        assert np.allclose(vtk_to_numpy(arr), q["radius_ratio"])
