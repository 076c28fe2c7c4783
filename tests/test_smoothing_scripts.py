"""The shipped MeshLab scripts in filters/: present, valid, and runnable on the bundled torus."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import meshlab_smooth as mls
from meshlab_smooth import MeshInputError
from meshlab_smooth.quality.triangle import min_angle

ROOT = Path(__file__).resolve().parents[1]
TORUS = ROOT / "sample_meshes" / "bumpy_torus.ply"
SCRIPTS = sorted((ROOT / "filters").glob("*.mlx"))
TET_SCRIPTS = [p for p in SCRIPTS if p.name.startswith("tet_")]
SURFACE_SCRIPTS = [p for p in SCRIPTS if p not in TET_SCRIPTS]
SMOOTHERS = ["odt", "cvt", "average_circumcenter", "aspect_ratio", "angle_based", "smart_laplacian",
             "tangential_laplacian"]


def _arrays(ms):
    m = ms.current_mesh()
    return np.array(m.vertex_matrix()), np.array(m.face_matrix())


def mls_load(path):
    ms = mls.MeshSet()
    ms.load_new_mesh(str(path))
    return ms


@pytest.mark.slow
def test_shared_bad_meshes(shared_meshes):
    ms = mls.MeshSet()
    ms.load_new_mesh(str(shared_meshes / "bad" / "cycloidal_nonmanifold.ply"))
    V0 = _arrays(ms)[0]
    # 242 non-manifold edges: their faces are held, the rest is smoothed
    r = ms.apply_coord_odt_smoothing(iterations=1)
    assert r["held_vertices"] > 0 and r["flips"] > 0
    from meshlab_smooth.surface.manifold import held_vertices
    from meshlab_smooth.surface.mesh import SurfaceMesh

    held = held_vertices(SurfaceMesh(V0, _arrays(mls_load(shared_meshes / "bad" / "cycloidal_nonmanifold.ply"))[1]))
    assert held.sum() == r["held_vertices"]
    np.testing.assert_array_equal(_arrays(ms)[0][held], V0[held])
    assert not np.array_equal(_arrays(ms)[0], V0)
    ms = mls.MeshSet()
    ms.load_new_mesh(str(shared_meshes / "bad" / "wallhole_degenerate.obj"))
    with pytest.raises(MeshInputError, match="zero-area faces"):
        ms.apply_coord_odt_smoothing(iterations=1)
    # the documented repair: the cleanup script removes them, then smooths
    ms.load_filter_script(str(ROOT / "filters" / "surface_cleanup.mlx"))
    ms.apply_filter_script()
    assert ms.current_mesh().face_number() > 0


def test_shipped_scripts_exist():
    names = {p.name for p in SCRIPTS}
    assert "surface_cleanup.mlx" in names and "delaunay_flips.mlx" in names
    assert "tet_improvement.mlx" in names and "cad_cleanup.mlx" in names
    for method in SMOOTHERS:
        assert f"{method}_smoothing.mlx" in names


@pytest.mark.parametrize("script", SURFACE_SCRIPTS, ids=lambda p: p.name)
def test_shipped_script_runs_on_the_bundled_torus(script):
    ms = mls.MeshSet()
    ms.load_new_mesh(str(TORUS))
    V0, F0 = _arrays(ms)
    ms.load_filter_script(str(script))
    ms.apply_filter_script()
    V, F = _arrays(ms)
    assert np.all(np.isfinite(V))
    q0, q = min_angle(V0, F0).min(), min_angle(V, F).min()
    assert q >= q0
    if script.name not in ("surface_cleanup.mlx", "cad_cleanup.mlx"):
        assert V.shape == V0.shape and F.shape == F0.shape
    if script.name != "delaunay_flips.mlx":
        assert q > 20.0


@pytest.mark.slow
def test_shipped_tet_script_improves_the_tets_of_the_bundled_torus():
    from meshlab_smooth.tet.quality import quality_summary

    ms = mls.MeshSet()
    ms.load_new_mesh(str(TORUS))
    ms.load_filter_script(str(ROOT / "filters" / "tet_improvement.mlx"))
    ms.apply_filter_script()
    tet = ms.current_tet_mesh()
    s = quality_summary(tet)
    assert s["slivers"] == 0
    assert s["min_dihedral_min"] > 30.0
    # the boundary surface of the tets is the current layer: the smoothed torus
    V, F = _arrays(ms)
    assert len(tet.boundary_faces) == len(F)
    assert min_angle(V, F).min() > 30.0
