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


@pytest.mark.parametrize("shape", ["coarse_sphere", "patch", "torus"])
def test_max_distance_holds_with_the_sequential_schedule(shape):
    # the polish after it starts from per-face bounds that the sequential sweeps do not keep: with the
    # bounds of the input's faces left as they were, it passed the limit by 1.3-1.55x (hand_lowres,
    # plane_holes in the benchmark)
    surface = SHAPES[shape]()
    limit = 1e-3 * surface.bounding_box_diagonal
    out, _ = smooth_surface(surface, "odt", max_distance=limit, schedule="sequential")
    assert max(two_sided_distance(out, surface)) <= limit * (1 + 1e-9)
    assert np.abs(out.vertices - surface.vertices).max() > 0.0


@pytest.mark.parametrize("schedule", ["vectorized", "sequential"])
@pytest.mark.parametrize("name", ["hand_lowres.obj", "wingnut.obj"])
def test_max_distance_holds_both_ways_on_real_meshes(shared_meshes, name, schedule):
    """A coarse scan and a CAD part at 1e-3 of the diagonal: where input faces steep to a result
    triangle lie under it, dropping them from its check let the result pass the bound by 1.3x."""
    from meshlab_smooth.io.surface import load_surface

    surface = load_surface(shared_meshes / "surface" / name)
    limit = 1e-3 * surface.bounding_box_diagonal
    out, _ = smooth_surface(surface, max_distance=limit, schedule=schedule)
    to_input, to_result = two_sided_distance(out, surface)
    assert max(to_input, to_result) <= limit * (1 + 1e-9), (name, to_input / limit, to_result / limit)


def _one_vertex_setup(shape):
    """A shape with its input surface, moves, feet and a guarded flip state, for the one-vertex kernels."""
    from meshlab_smooth.flips.surface_flip import FlipState, robust_face_normals
    from meshlab_smooth.surface.features import SLIDE, vertex_constraints
    from meshlab_smooth.surface.projection import InputSurface

    surface = SHAPES[shape]()
    limit = 2e-3 * surface.bounding_box_diagonal
    cons = vertex_constraints(surface, boundary="slide", feature_angle=30.0)
    inp = InputSurface(surface.vertices, surface.faces, cons.curve_edges, curve_through=cons.kind == SLIDE)
    feet, segs = inp.initial_feet(), inp.initial_segments()
    V = surface.vertices.copy()
    state = FlipState(surface, reference_normals=robust_face_normals(V, surface.faces),
                      guard=inp.guard(feet, limit))
    return surface, limit, cons, inp, feet, segs, V, state


def _assert_bounds_bound_every_face(surface, inp, V, F, bounds, limit):
    # each face's own points are within its bound of the input (what the bound promises the next move)
    W = barycentric_grid()
    P = np.einsum("sw,fwc->fsc", W, V[F])
    d = inp.distances(P.reshape(-1, 3)).reshape(P.shape[:2]).max(axis=1)
    assert np.all(d <= bounds + 1e-4 * limit), np.max(d - bounds)  # the checks sample 7 points and the input
    assert bounds.max() <= limit * (1 + 1e-12)
    assert max(two_sided_distance(SurfaceMesh(V, F), surface)) <= limit * (1 + 1e-9)


@pytest.mark.parametrize("shape", ["torus", "coarse_sphere", "capsule", "patch"])
def test_polish_certificates_bound_every_face(shape):
    # the polish skips the distance check of a face whose last bound plus its corners' move stays under
    # the limit: the bounds it leaves must still bound every face's distance, and the result the limit
    from meshlab_smooth.smoothing.polish import polish_worst

    surface, limit, cons, inp, feet, segs, V, state = _one_vertex_setup(shape)
    bounds = np.zeros(surface.n_faces)  # the input's faces lie on the input
    stats = polish_worst(V, state, inp, cons.moves, feet, segs, project=True, max_distance=limit,
                         distance_bounds=bounds)
    assert stats["moved"] > 0
    _assert_bounds_bound_every_face(surface, inp, V, state.F, bounds, limit)


@pytest.mark.parametrize("shape, seed", [("capsule", 1), ("icosphere", 2), ("torus", 1), ("uv_sphere", 4)])
def test_flips_on_folded_input_keep_the_bound(shape, seed):
    """Delaunay flips with a distance guard on a folded, noisy input (scan-like): a corner of a new
    triangle over a folded input face is not over its own foot, and the input there was not
    counted (before: 1.62x and 4.16x the bound in the input-to-result direction); a folded input face
    that a flip removes can stick out over unchanged faces or bridge over the new pair, where no check
    of the new triangles measures it (a tangled torus, seed 1: 2.64x before the reverse check,
    :mod:`meshlab_smooth.surface.left_behind`)."""
    from meshlab_smooth.flips.surface_flip import flip_to_delaunay

    base = {"capsule": lambda: trimesh.creation.capsule(height=1.0, radius=0.5, count=[32, 32]),
            "icosphere": lambda: trimesh.creation.icosphere(3),
            "torus": lambda: trimesh.creation.torus(2, 0.7, major_sections=48, minor_sections=24),
            "uv_sphere": lambda: trimesh.creation.uv_sphere(radius=3.0, count=[24, 40])}[shape]()
    surface = tangled_surface(_trimesh(base), noise=0.3, normal_noise=0.2, seed=seed)
    limit = 2e-3 * surface.bounding_box_diagonal
    out, flips = flip_to_delaunay(surface, max_distance=limit)
    assert flips > 10
    a, b = two_sided_distance(surface, out, level=8)
    assert max(a, b) <= limit * (1 + 1e-9), (a / limit, b / limit)


@pytest.mark.parametrize("shape", ["torus", "capsule", "patch"])
def test_sweep_certificates_bound_every_face(shape):
    # the sequential sweep skips the distance check of a face whose certified bound plus its corners'
    # move stays under the limit, and certifies the faces of every move: the bounds it leaves must bound
    # every face's distance after several sweeps, and the result the limit
    from meshlab_smooth.smoothing.methods import CODES
    from meshlab_smooth.smoothing.sequential import sweep_nb
    from meshlab_smooth.smoothing.vertex_ops import DistanceCertificates
    from meshlab_smooth.surface.features import FIXED

    surface, limit, cons, inp, feet, segs, V, state = _one_vertex_setup(shape)
    cert = DistanceCertificates.from_bounds(np.zeros(surface.n_faces), V, state.F)
    order = np.flatnonzero(cons.kind != FIXED).astype(np.int64)
    allowed = np.ones(surface.n_vertices, dtype=bool)
    moved = 0
    for _ in range(4):
        m, _, _, _ = sweep_nb(order, CODES["odt"], True, True, V, state.mesh, state.rules(allowed), cons.moves, True,
                              inp.arrays, feet, segs, limit, 50 * surface.n_vertices, cert.d, cert.F, cert.X)
        moved += m
    assert moved > 0
    _assert_bounds_bound_every_face(surface, inp, V, state.F, cert.bounds(V, state.F, limit), limit)
