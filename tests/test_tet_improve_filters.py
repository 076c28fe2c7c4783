"""Tet improvement filters in the registry, their scripts, and failure atomicity."""

from __future__ import annotations

import numpy as np
import pytest

from meshlab_smooth import FilterError, MeshSet

from _tet_improve_helpers import check_invariants

NAMES = ["apply_tet_laplacian_smoothing", "apply_tet_smart_laplacian_smoothing", "apply_tet_odt_smoothing",
         "apply_tet_cvt_smoothing", "apply_tet_aspect_ratio_smoothing", "apply_tet_optimize_smoothing",
         "meshing_tet_flip_by_delaunay", "meshing_tet_flip_by_quality", "meshing_tet_edge_removal",
         "apply_tet_mesh_improvement"]


@pytest.fixture
def ms(tet_sphere_meshset):
    return tet_sphere_meshset


@pytest.mark.parametrize("name", NAMES)
def test_filters_run_and_keep_invariants(ms, name):
    before = ms.current_tet_mesh()
    kwargs = {"max_iterations": 3} if name == "apply_tet_mesh_improvement" else {}
    if name.endswith("_smoothing"):
        kwargs = {"iterations": 2}
    out = ms.apply_filter(name, **kwargs)
    after = ms.current_tet_mesh()
    assert after is not before and ms.tet_meshes[0] is after  # both layers get the new mesh
    check_invariants(before, after)
    assert out["after_slivers"] <= out["before_slivers"] or name == "apply_tet_laplacian_smoothing"
    if name in ("apply_tet_mesh_improvement", "meshing_tet_edge_removal", "meshing_tet_flip_by_quality",
                "apply_tet_optimize_smoothing"):
        assert out["after_min_dihedral_min"] >= out["before_min_dihedral_min"]


def test_improvement_script_replays(ms, tmp_path):
    ms.apply_tet_cvt_smoothing(iterations=1, flip=True)
    ms.apply_tet_mesh_improvement(max_iterations=2, insert_nodes=False)
    script = tmp_path / "improve.mlx"
    ms.save_filter_script(str(script))
    text = script.read_text()
    assert "Tetrahedral Mesh: CVT Smoothing" in text and "Tetrahedral Mesh: Improve" in text
    replay = MeshSet()
    replay.create_sphere(subdiv=2)
    replay.load_filter_script(str(script))
    replay.apply_filter_script()
    a, b = ms.current_tet_mesh(), replay.current_tet_mesh()
    assert np.array_equal(a.tets, b.tets) and np.allclose(a.points, b.points, atol=1e-12)


def test_failing_filter_leaves_meshset_as_it_was(ms):
    tet = ms.current_tet_mesh()
    points = tet.points.copy()
    with pytest.raises(FilterError):
        ms.apply_tet_cvt_smoothing(iterations=-3)
    with pytest.raises(FilterError):
        ms.meshing_tet_edge_removal(max_ring=99)
    with pytest.raises(FilterError):
        ms.apply_tet_mesh_improvement(boundary="melt")
    assert ms.current_tet_mesh() is tet and np.array_equal(tet.points, points)
    bare = MeshSet()
    bare.create_sphere(subdiv=1)
    with pytest.raises(FilterError):
        bare.apply_tet_mesh_improvement()
    assert bare.tet_meshes == {}
