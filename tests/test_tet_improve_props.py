"""Property-based invariants of the tet improvement operations (hypothesis):
no inverted or zero-volume tet (exact orient3d), boundary unchanged when frozen,
volume preserved, conforming mesh."""

from __future__ import annotations

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from meshlab_smooth.tet.improve.edge_removal import remove_edges
from meshlab_smooth.tet.improve.flips import flip_tet_mesh
from meshlab_smooth.tet.improve.smoothing import METHODS, smooth_tet_mesh
from meshlab_smooth.tet.mesh import tet_orientation

from _tet_improve_helpers import check_invariants, small_ball

_BALL = None


def ball():
    global _BALL
    if _BALL is None:
        _BALL = small_ball(subdivisions=1, volume=0.01)
    return _BALL


def perturbed(seed: int, scale: float):
    """The ball with interior vertices randomly moved (every tet still valid)."""
    m = ball()
    rng = np.random.default_rng(seed)
    inner = m.interior_vertices
    h = scale * 0.2
    p = m.points
    for _ in range(30):
        trial = m.points.copy()
        trial[inner] += rng.normal(scale=h, size=(len(inner), 3))
        if (tet_orientation(trial, m.tets) > 0).all():
            p = trial
            break
        h *= 0.6
    return m.with_points(p)


SETTINGS = settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@SETTINGS
@given(seed=st.integers(0, 10_000), scale=st.floats(0.05, 1.0),
       method=st.sampled_from(METHODS), flip=st.booleans(), mode=st.sampled_from(["guarded", "naive"]))
def test_smoothing_invariants(seed, scale, method, flip, mode):
    mesh = perturbed(seed, scale)
    out, _ = smooth_tet_mesh(mesh, method, iterations=2, flip=flip, flip_mode=mode)
    check_invariants(mesh, out)


@SETTINGS
@given(seed=st.integers(0, 10_000), scale=st.floats(0.05, 1.0),
       criterion=st.sampled_from(["delaunay", "quality"]), quality=st.sampled_from(["combined", "min_dihedral", "solid_angle"]))
def test_flip_invariants(seed, scale, criterion, quality):
    mesh = perturbed(seed, scale)
    out, _ = flip_tet_mesh(mesh, criterion, quality=quality)
    check_invariants(mesh, out)


@SETTINGS
@given(seed=st.integers(0, 10_000), scale=st.floats(0.05, 1.0), max_ring=st.integers(3, 20))
def test_edge_removal_invariants(seed, scale, max_ring):
    mesh = perturbed(seed, scale)
    out, _ = remove_edges(mesh, max_ring=max_ring)
    check_invariants(mesh, out)
