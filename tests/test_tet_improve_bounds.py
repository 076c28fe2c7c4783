"""Frozen-boundary bounds: the best tet on a boundary triangle, caps."""

from __future__ import annotations

import numpy as np
import pytest

from meshlab_smooth.tet.improve._core import WorkMesh
from meshlab_smooth.tet.improve.bounds import best_apex_quality, boundary_bounds
from meshlab_smooth.tet.mesh import TetMesh

from _tet_improve_helpers import small_ball


def test_best_apex_of_equilateral_triangle_is_the_regular_tet():
    tri = np.array([[0, 0, 0], [1, 0, 0], [0.5, np.sqrt(3) / 2, 0]])
    for quality in ("combined", "min_dihedral", "solid_angle"):
        q, apex = best_apex_quality(tri, quality)
        assert q == pytest.approx(1.0, abs=2e-3)
    q, apex = best_apex_quality(tri, "min_dihedral")
    assert np.linalg.norm(apex - tri, axis=1) == pytest.approx(np.ones(3), abs=2e-3)


def test_needle_triangles_bound_lower():
    qs = [best_apex_quality(np.array([[0, 0, 0], [1, 0, 0], [0.5, h, 0]]), "combined")[0]
          for h in (0.8, 0.2, 0.05)]
    assert qs[0] > qs[1] > qs[2] > 0


def test_boundary_bounds_hold_on_a_mesh():
    ball = small_ball(subdivisions=1, volume=0.01)
    b = boundary_bounds(ball, worst=8)
    wm = WorkMesh(ball)
    # every tet owning a boundary face is at most as good as the bound of that face,
    # and the bound is a bound on the worst tet of the mesh
    assert wm.min_quality() <= b["bound_combined"] + 1e-9
    assert 0 < b["bound_combined"] <= 1.0 + 1e-6
    assert b["boundary_min_angle"] <= 60.0 <= b["boundary_max_angle"]
    assert b["caps"] == 0 and b["cap_slivers"] == 0


def test_caps_are_counted():
    # a flat cap: two boundary faces of one tet nearly coplanar, on a base tet
    pts = np.array([[0, 0, 0], [1, 0, 0], [0.5, 0.9, 0], [0.5, 0.3, -0.8], [0.5, -0.4, 0.02]])
    tet = TetMesh(pts, [[0, 1, 2, 3], [0, 1, 4, 3]], orient="fix")
    b = boundary_bounds(tet, worst=4)
    assert b["caps"] == 2  # both tets: 4 boundary vertices, 3 boundary faces each
    assert b["min_boundary_edge_angle"] > 0
