"""The smoothing filters and the flip filter (the shipped scripts: test_smoothing_scripts.py)."""

from __future__ import annotations

import numpy as np
import pymeshlab
import pytest

import meshlab_smooth as mls
from meshlab_smooth import FilterError, MeshInputError
from meshlab_smooth.filters.registry import get_filter, native_filter_names
from meshlab_smooth.surface.mesh import SurfaceMesh
from meshlab_smooth.quality.triangle import min_angle
from meshlab_smooth.samples.generators import jittered_patch, square_delaunay

SMOOTHING_FILTERS = [
    "apply_coord_odt_smoothing",
    "apply_coord_cvt_smoothing",
    "apply_coord_average_circumcenter_smoothing",
    "apply_coord_aspect_ratio_smoothing",
    "apply_coord_angle_based_smoothing",
    "apply_coord_smart_laplacian_smoothing",
    "apply_coord_tangential_laplacian_smoothing",
]


def _arrays(ms):
    m = ms.current_mesh()
    return np.array(m.vertex_matrix()), np.array(m.face_matrix())


def test_filters_are_registered_and_shadow_nothing_native():
    native = set(native_filter_names())
    for name in SMOOTHING_FILTERS + ["meshing_edge_flip_by_delaunay"]:
        assert get_filter(name) is not None, name
        assert name not in native
        assert name in mls.filter_list()
    assert "apply_coord_laplacian_smoothing" in native  # pymeshlab's own stays available


@pytest.mark.parametrize("name", SMOOTHING_FILTERS)
def test_each_smoother_keeps_vertices_and_attributes_and_improves_quality(name):
    s = jittered_patch(n=10)
    n = s.n_vertices
    s.set_vertex_attribute("color", np.c_[np.linspace(0, 1, n), np.zeros((n, 2)), np.ones(n)])
    s.set_vertex_attribute("scalar", np.arange(n, dtype=float))
    ms = mls.MeshSet()
    ms.add_surface(s, "patch")
    result = ms.apply_filter(name, iterations=10)
    V, F = _arrays(ms)
    assert V.shape == s.vertices.shape
    m = ms.current_mesh()
    np.testing.assert_array_equal(m.vertex_scalar_array(), np.arange(n))
    np.testing.assert_allclose(m.vertex_color_matrix()[:, 0], np.floor(np.linspace(0, 1, n) * 255) / 255,
                               atol=1.0 / 255)
    assert result["after_min_angle"] > result["before_min_angle"]
    assert min_angle(V, F).min() == pytest.approx(result["after_min_angle"])
    # boundary vertices are fixed by default
    bv = s.boundary_vertices
    np.testing.assert_array_equal(V[bv], s.vertices[bv])


def test_selected_vertices_only_and_empty_selection_is_an_error():
    ms = mls.MeshSet()
    ms.add_surface(square_delaunay(n_interior=100, n_per_side=6, seed=2), "square")
    V0, _ = _arrays(ms)
    with pytest.raises(FilterError, match="no vertex .* is selected"):
        ms.apply_coord_odt_smoothing(selected=True)
    ms.compute_selection_by_condition_per_vertex(condselect="x < 0.5")
    sel = np.array(ms.current_mesh().vertex_selection_array(), dtype=bool)
    assert 0 < sel.sum() < len(sel)
    ms.apply_coord_odt_smoothing(selected=True)
    V, _ = _arrays(ms)
    np.testing.assert_array_equal(V[~sel], V0[~sel])
    assert np.abs(V[sel] - V0[sel]).max() > 0


def test_parameters_are_validated():
    ms = mls.MeshSet()
    ms.add_surface(square_delaunay(n_interior=30, n_per_side=4), "square")
    with pytest.raises(FilterError, match="boundary"):
        ms.apply_coord_odt_smoothing(boundary="free")
    with pytest.raises(FilterError, match="iterations"):
        ms.apply_coord_odt_smoothing(iterations=-1)
    with pytest.raises(FilterError, match="has no parameter 'iteration'"):
        ms.apply_coord_odt_smoothing(iteration=3)


def test_max_distance_as_percentage():
    ms = mls.MeshSet()
    ms.add_surface(jittered_patch(n=12), "patch")
    ms.add_surface(jittered_patch(n=12), "copy")
    ms.apply_coord_angle_based_smoothing(max_distance=pymeshlab.PercentageValue(0.05))
    h = ms.get_hausdorff_distance(sampledmesh=1, targetmesh=0, samplevert=True, sampleedge=True,
                                  sampleface=True, samplenum=20000)
    diag = ms.current_mesh().bounding_box().diagonal()
    assert h["max"] <= 1.35 * 0.0005 * diag


def test_delaunay_flip_filter():
    ms = mls.MeshSet()
    ms.add_surface(jittered_patch(n=12, jitter=0.45), "patch")
    before = _arrays(ms)
    r = ms.meshing_edge_flip_by_delaunay()
    V, F = _arrays(ms)
    np.testing.assert_array_equal(V, before[0])
    assert r["flips"] > 0 and F.shape == before[1].shape
    assert r["after_min_angle"] >= r["before_min_angle"]
    assert ms.meshing_edge_flip_by_delaunay()["flips"] == 0  # already Delaunay


def test_bad_input_gives_clear_errors():
    ms = mls.MeshSet()
    V = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1], [0, -1, 0]], float)
    ms.add_surface(SurfaceMesh(V, [[0, 1, 2], [1, 0, 3], [0, 1, 4]]), "book")
    # a mesh that is all non-manifold is held as it is (MeshLab's smoothing accepts it too)
    r = ms.apply_coord_odt_smoothing()
    assert r["held_vertices"] == 5 and r["flips"] == 0
    np.testing.assert_array_equal(_arrays(ms)[0], V)
    s = square_delaunay(n_interior=20, n_per_side=4)
    Vz = s.vertices.copy()
    a, b, c = s.faces[3]
    Vz[c] = 0.5 * (Vz[a] + Vz[b])
    ms.add_surface(SurfaceMesh(Vz, s.faces), "flat")
    with pytest.raises(MeshInputError, match="flat.*zero-area faces.*first face ids: 3"):
        ms.apply_coord_cvt_smoothing()
    with pytest.raises(MeshInputError, match="zero-area"):
        ms.meshing_edge_flip_by_delaunay()
    # the MeshSet is unchanged after a failure
    np.testing.assert_array_equal(_arrays(ms)[0], Vz)
