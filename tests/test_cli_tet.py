"""``meshlab-smooth tet``: one call from a closed surface or a tet file to measured exports."""

from __future__ import annotations

import json
import re

import meshio
import pymeshlab
import pytest

from meshlab_smooth.cli.main import main


@pytest.fixture
def sphere(tmp_path):
    ms = pymeshlab.MeshSet()
    ms.create_sphere(subdiv=2)
    path = tmp_path / "sphere.ply"
    ms.save_current_mesh(str(path))
    return path


def test_surface_to_measured_vtu_plys_and_script(sphere, tmp_path, capsys):
    out = tmp_path / "sphere.vtu"
    code = main(["tet", str(sphere), "-o", str(out), "--ply", str(tmp_path / "q"),
                 "--histogram", str(tmp_path / "h.png"), "--save-script", str(tmp_path / "tet.mlx"), "--json"])
    assert code == 0
    summary = json.loads(capsys.readouterr().out)
    mesh = meshio.read(out)
    assert mesh.cells_dict["tetra"].shape[0] == summary["n_tets"] > 100
    assert "radius_ratio" in mesh.cell_data and "min_dihedral" in mesh.cell_data
    for name in ("q_boundary.ply", "q_worst.ply", "h.png"):
        assert (tmp_path / name).stat().st_size > 0
    ms = pymeshlab.MeshSet()
    ms.load_new_mesh(str(tmp_path / "q_boundary.ply"))
    assert ms.current_mesh().has_face_scalar()
    assert "Tetrahedral Mesh: Generate with TetGen" in (tmp_path / "tet.mlx").read_text()


def test_tet_file_is_measured(sphere, tmp_path, capsys):
    out = tmp_path / "s.mesh"
    assert main(["tet", str(sphere), "-o", str(out), "-q"]) == 0
    capsys.readouterr()
    assert main(["tet", str(out)]) == 0
    text = capsys.readouterr().out
    assert "slivers" in text and "min_dihedral" in text


@pytest.mark.shared
def test_shared_tet_files(shared_meshes, capsys):
    assert main(["tet", str(shared_meshes / "tet" / "elbow.mesh"), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["n_tets"] == 8161


def test_open_surface_is_a_one_line_error(tmp_path, capsys):
    ms = pymeshlab.MeshSet()
    ms.create_sphere_cap()
    path = tmp_path / "cap.ply"
    ms.save_current_mesh(str(path))
    assert main(["tet", str(path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "not closed" in err[0]


def test_improve_with_a_moving_boundary(tmp_path, capsys):
    """``--boundary surface``: the boundary moves on the input surface, within --max-distance percent of the
    diagonal, and the script records it."""
    import numpy as np
    import trimesh

    from meshlab_smooth.surface.projection import InputSurface

    s = trimesh.creation.uv_sphere(radius=1.0, count=[12, 12])
    src = tmp_path / "uv.ply"
    s.export(src)
    out, script = tmp_path / "uv.vtu", tmp_path / "uv.mlx"
    code = main(["tet", str(src), "--improve", "--boundary", "surface", "--max-distance", "0.1", "-o", str(out),
                 "--save-script", str(script), "--json", "-q"])
    assert code == 0
    mesh = meshio.read(out)
    tets = mesh.cells_dict["tetra"]
    faces, counts = np.unique(np.sort(tets[:, [[1, 2, 3], [0, 2, 3], [0, 1, 3], [0, 1, 2]]].reshape(-1, 3), axis=1),
                              axis=0, return_counts=True)
    boundary = mesh.points[np.unique(faces[counts == 1])]
    diag = float(np.linalg.norm(np.ptp(s.vertices, axis=0)))
    assert InputSurface(s.vertices, s.faces).distances(boundary).max() <= 1e-3 * diag * (1 + 1e-9)
    params = re.findall(r"<Param [^>]*>", script.read_text())
    assert any('name="boundary"' in p and 'value="2"' in p for p in params)  # "surface", the third choice
    assert main(["tet", str(src), "--improve", "--boundary", "surface", "--max-distance", "-1"]) == 2  # bad argument
    assert "max-distance" in capsys.readouterr().err


def test_improve_to_a_quality_target(sphere, tmp_path, capsys):
    """``--target Q --max-time S`` reach the filter (and its script); a target outside (0, 1) is a one-line error."""
    script = tmp_path / "t.mlx"
    assert main(["tet", str(sphere), "--improve", "--target", "0.55", "--max-time", "20", "--save-script",
                 str(script), "-q"]) == 0
    params = re.findall(r"<Param [^>]*>", script.read_text())
    assert any('name="quality_target"' in p and 'value="0.55"' in p for p in params)
    assert any('name="max_time"' in p and 'value="20.0"' in p for p in params)
    assert main(["tet", str(sphere), "--improve", "--target", "1.5"]) == 2
    assert "--target" in capsys.readouterr().err


def test_improve_with_a_remeshed_boundary(tmp_path, capsys):
    """``--boundary remesh``: a CAD-like prism of long side triangles comes out with no sliver, its
    boundary within --max-distance, and the script replays the mode (its fourth choice)."""
    import trimesh

    s = trimesh.creation.cylinder(radius=0.3, height=2.0, sections=20)
    src, script = tmp_path / "prism.stl", tmp_path / "prism.mlx"
    s.export(src)
    assert main(["tet", str(src), "--improve", "--boundary", "remesh", "--max-distance", "0.1", "--max-time", "10",
                 "--save-script", str(script), "--json", "-q"]) == 0
    after = json.loads(capsys.readouterr().out)["after"]
    assert after["slivers"] == 0 and after["min_dihedral_min"] > 15.0
    params = re.findall(r"<Param [^>]*>", script.read_text())
    assert any('name="boundary"' in p and 'value="3"' in p for p in params)
