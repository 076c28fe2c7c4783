"""A given ``max_distance`` holds both ways (result to input, input to result) on dense samples."""

from __future__ import annotations

import math

import numpy as np
import pytest
import trimesh

from meshlab_smooth.samples.generators import bumpy_torus_isosurface, jittered_patch, tangled_surface
from meshlab_smooth.smoothing import DEFAULT_MAX_DISTANCE, smooth_surface
from meshlab_smooth.surface.distance import barycentric_grid, dense_samples, two_sided_distance
from meshlab_smooth.surface.mesh import SurfaceMesh


def _trimesh(t) -> SurfaceMesh:
    return SurfaceMesh(np.asarray(t.vertices, float), np.asarray(t.faces, np.int64))


def _coarse_sphere():
    # few faces: chords of a coarse sphere are where a sampled check misses most
    return tangled_surface(_trimesh(trimesh.creation.icosphere(subdivisions=2)), noise=0.25, seed=1)


def _capsule():
    return _trimesh(trimesh.creation.capsule(height=2.0, radius=0.5, count=[16, 16]))


def _cylinder():
    # sharp rims (features) and long thin cap triangles, at millimetre scale
    t = trimesh.creation.cylinder(radius=20.0, height=7.0, sections=40)
    return _trimesh(t)


def _torus():
    return bumpy_torus_isosurface(0.1)


def _patch():
    return jittered_patch(n=16, jitter=0.35, height=0.4)


SHAPES = {"coarse_sphere": _coarse_sphere, "capsule": _capsule, "cylinder": _cylinder, "torus": _torus,
          "patch": _patch}


def test_barycentric_grid_covers_the_triangle():
    W = barycentric_grid(4)
    assert W.shape == (15, 3)
    assert np.allclose(W.sum(axis=1), 1.0) and (W >= 0).all()
    s = SurfaceMesh(np.eye(3), np.array([[0, 1, 2]]))
    assert dense_samples(s, 4).shape == (3 + 15, 3)


@pytest.mark.parametrize("shape", sorted(SHAPES))
@pytest.mark.parametrize("fraction", [5e-4, 3e-3])
def test_max_distance_holds_both_ways_on_dense_samples(shape, fraction):
    surface = SHAPES[shape]()
    limit = fraction * surface.bounding_box_diagonal
    out, stats = smooth_surface(surface, "odt", max_distance=limit)
    to_input, to_result = two_sided_distance(out, surface)
    assert to_input <= limit * (1 + 1e-9), (shape, to_input / limit)
    assert to_result <= limit * (1 + 1e-9), (shape, to_result / limit)
    # and the bound is not met by doing nothing: vertices moved
    assert np.abs(out.vertices - surface.vertices).max() > 0.0


def test_the_default_bound_is_on_and_holds():
    surface = _capsule()
    diag = surface.bounding_box_diagonal
    out, stats = smooth_surface(surface)
    assert stats["max_distance"] == pytest.approx(DEFAULT_MAX_DISTANCE * diag)
    assert max(two_sided_distance(out, surface)) <= DEFAULT_MAX_DISTANCE * diag * (1 + 1e-9)
    _, unbounded = smooth_surface(surface, max_distance=math.inf)
    assert unbounded["max_distance"] is None


def test_the_filter_default_is_the_same_bound():
    import meshlab_smooth as mls
    from meshlab_smooth.surface.convert import to_pymeshlab

    surface = _coarse_sphere()
    ms = mls.MeshSet()
    ms.add_mesh(to_pymeshlab(surface))
    ms.apply_coord_odt_smoothing()
    out = ms.current_surface()
    assert max(two_sided_distance(out, surface)) <= DEFAULT_MAX_DISTANCE * surface.bounding_box_diagonal * (1 + 1e-9)
    assert np.abs(out.vertices - surface.vertices).max() > 0.0


@pytest.mark.parametrize("name", ["hand_lowres.obj", "wingnut.obj"])
def test_max_distance_holds_both_ways_on_real_meshes(shared_meshes, name):
    """A coarse scan and a CAD part at 1e-3 of the diagonal: where input faces steep to a result
    triangle lie under it, dropping them from its check let the result pass the bound by 1.3x."""
    from meshlab_smooth.io.surface import load_surface

    surface = load_surface(shared_meshes / "surface" / name)
    limit = 1e-3 * surface.bounding_box_diagonal
    out, _ = smooth_surface(surface, max_distance=limit)
    to_input, to_result = two_sided_distance(out, surface)
    assert max(to_input, to_result) <= limit * (1 + 1e-9), (name, to_input / limit, to_result / limit)
