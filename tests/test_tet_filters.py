"""Tet filters on meshlab_smooth.MeshSet: generate, quality, save, load, MeshLab PLYs, scripts."""

import meshio
import numpy as np
import pymeshlab
import pytest

from meshlab_smooth import FilterError, MeshInputError, MeshSet
from meshlab_smooth.io.volume import read_tet_mesh
from meshlab_smooth.tet.mesh import TetMesh
from meshlab_smooth.tet.quality import METRICS, tet_quality


@pytest.fixture
def ms(tet_sphere_meshset):
    return tet_sphere_meshset


def test_generate_adds_boundary_layer_and_attaches_tets():
    m = MeshSet()
    m.create_sphere(subdiv=2)
    sphere_faces = m.current_mesh().face_number()
    out = m.generate_tetrahedral_mesh(mode="thesis", max_volume=0.01)
    assert out["switches"] == "pYa0.01O0Q"
    assert m.mesh_number() == 2 and m.current_mesh_id() == out["layer_id"] == 1
    tet = m.current_tet_mesh()
    assert isinstance(tet, TetMesh) and m.tet_meshes[0] is tet
    assert out["n_tets"] == tet.n_tets and out["n_boundary_faces"] == sphere_faces
    v, f, _ = tet.boundary_surface()
    assert np.array_equal(m.current_mesh().face_matrix(), f)
    assert np.allclose(m.current_mesh().vertex_matrix(), v)
    q = m.apply_filter("generate_tetrahedral_mesh", mode="quality", quality_ratio=1.3, max_volume=0.01)
    assert q["switches"] == "pYq1.3a0.01Q" and m.mesh_number() == 3


def test_generate_default_volume_and_custom_switches():
    m = MeshSet()
    m.create_sphere(subdiv=1)
    auto = m.generate_tetrahedral_mesh()
    assert auto["switches"].startswith("pYa") and auto["switches"].endswith("O0Q")
    m.set_current_mesh(0)
    free = m.generate_tetrahedral_mesh(max_volume=-1)
    assert free["switches"] == "pYO0Q" and free["n_tets"] < auto["n_tets"]
    m.set_current_mesh(0)
    assert m.generate_tetrahedral_mesh(switches="pYQ")["n_tets"] == free["n_tets"]


def test_generate_on_open_surface_fails_cleanly():
    m = MeshSet()
    m.create_sphere(subdiv=1)
    sphere = m.current_mesh()
    m.add_mesh(pymeshlab.Mesh(sphere.vertex_matrix(), sphere.face_matrix()[2:]), "open")
    with pytest.raises(MeshInputError, match=r"open: the surface is not closed: 4 edges"):
        m.generate_tetrahedral_mesh()
    assert m.mesh_number() == 2 and m.tet_meshes == {}


def test_compute_quality_sets_face_quality_and_returns_summary(ms):
    tet = ms.current_tet_mesh()
    s = ms.compute_tet_quality(metric="min_dihedral")
    q = tet_quality(tet)
    assert s["n_tets"] == tet.n_tets and s["min_dihedral_min"] == pytest.approx(q["min_dihedral"].min())
    for key in ("slivers", "min_dihedral_below_10", "share_below_solid_angle_bound", "inverted"):
        assert key in s
    mesh = ms.current_mesh()
    assert mesh.has_face_scalar()
    assert np.allclose(mesh.face_scalar_array(), q["min_dihedral"][tet.boundary_face_tets])
    new = ms.current_tet_mesh()
    assert np.allclose(new.cell_data["min_dihedral"], q["min_dihedral"])
    assert ms.tet_meshes[0] is new and "min_dihedral" not in tet.cell_data  # copy, both layers
    ms.set_current_mesh(0)  # the source sphere: its faces are not the boundary rows, left alone
    ms.compute_tet_quality(metric="radius_ratio")
    assert not ms.current_mesh().has_face_scalar()


def test_no_tet_mesh_on_layer():
    m = MeshSet()
    m.create_sphere(subdiv=1)
    with pytest.raises(FilterError, match="no tetrahedral mesh"):
        m.compute_tet_quality()
    with pytest.raises(FilterError, match="no tetrahedral mesh"):
        m.save_tetrahedral_mesh(file_name="x.vtu")


def test_save_with_metrics_and_reload(ms, tmp_path):
    out = ms.save_tetrahedral_mesh(file_name=str(tmp_path / "t.vtu"))
    raw = meshio.read(out["file_name"])
    assert set(METRICS) <= set(raw.cell_data)
    ms.save_tetrahedral_mesh(file_name=str(tmp_path / "t.mesh"), save_quality=False)
    ms.save_tetrahedral_mesh(file_name=str(tmp_path / "t22.msh"), file_format="gmsh22")
    assert "2.2" in (tmp_path / "t22.msh").read_text(errors="ignore")
    m = MeshSet()
    info = m.load_tetrahedral_mesh(file_name=str(tmp_path / "t.mesh"))
    assert info["n_tets"] == ms.current_tet_mesh().n_tets and m.mesh_number() == 1
    assert np.array_equal(m.current_tet_mesh().tets, ms.current_tet_mesh().tets)
    with pytest.raises(MeshInputError, match="refusing to overwrite the input file"):
        m.save_tetrahedral_mesh(file_name=str(tmp_path / "t.mesh"))
    with pytest.warns(UserWarning, match="format 'medit' stores no named cell data; dropped min_dihedral"):
        m.save_tetrahedral_mesh(file_name=str(tmp_path / "t.mesh"), overwrite_input=True)


def test_load_real_and_missing(shared_meshes):
    m = MeshSet()
    info = m.load_tetrahedral_mesh(file_name=str(shared_meshes / "tet" / "elbow.mesh"))
    assert info["n_tets"] == 8161 and info["reoriented_tets"] == 0
    assert m.current_mesh().face_number() == info["n_boundary_faces"]
    assert m.current_mesh().label() == "elbow.mesh"
    with pytest.raises(MeshInputError, match="nope.vtu: file does not exist"):
        m.load_tetrahedral_mesh(file_name=str(shared_meshes / "tet" / "nope.vtu"))
    assert m.mesh_number() == 1
    m.load_tetrahedral_mesh(file_name=str(shared_meshes / "tet" / "octahedron.ele"), orient="reject")
    assert m.current_tet_mesh().n_tets == 1224


def test_save_quality_plys(ms, tmp_path):
    out = ms.save_tet_quality_ply(file_name=str(tmp_path / "q.ply"), worst_count=10, shrink=0.5)
    assert out["worst_file_name"] == str(tmp_path / "q_worst.ply") and out["worst_tets"] == 10
    check = pymeshlab.MeshSet()
    check.load_new_mesh(str(tmp_path / "q_worst.ply"))
    assert check.current_mesh().face_number() == 40 and check.current_mesh().has_face_scalar()
    check.load_new_mesh(str(tmp_path / "q.ply"))
    assert check.current_mesh().face_number() == len(ms.current_tet_mesh().boundary_faces)
    with pytest.raises(FilterError, match="must differ"):
        ms.save_tet_quality_ply(file_name=str(tmp_path / "q.ply"), worst_file_name=str(tmp_path / "q.ply"))


def test_script_replays_tet_filters(tmp_path):
    m = MeshSet()
    m.create_sphere(subdiv=1)
    m.generate_tetrahedral_mesh(max_volume=0.05)
    m.compute_tet_quality(metric="aspect_ratio")
    m.save_tetrahedral_mesh(file_name=str(tmp_path / "out.vtu"))
    script = tmp_path / "tets.mlx"
    m.save_filter_script(str(script))
    text = script.read_text()
    assert "Tetrahedral Mesh: Generate with TetGen" in text and "Tetrahedral Mesh: Save" in text
    (tmp_path / "out.vtu").unlink()
    replay = MeshSet()
    replay.load_filter_script(str(script))
    replay.apply_filter_script()
    assert replay.current_tet_mesh().n_tets == m.current_tet_mesh().n_tets
    assert np.allclose(read_tet_mesh(tmp_path / "out.vtu").cell_data["aspect_ratio"],
                       m.current_tet_mesh().cell_data["aspect_ratio"])
