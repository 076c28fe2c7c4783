"""Remeshing sizes: curvature read right on CAD tessellations, the size field, fixed curve bends."""

from __future__ import annotations

import numpy as np
import trimesh

from meshlab_smooth.quality.triangle import triangle_quality
from meshlab_smooth.remeshing import remesh_surface
from meshlab_smooth.remeshing.sizing import (
    GAP_RATIO,
    GRADATION,
    SizeField,
    adaptive_lengths,
    curvature,
    curve_bend_spacing,
    curve_gaps,
    edge_sources,
    fixed_curve_spacing,
)
from meshlab_smooth.samples.generators import plate_with_hole
from meshlab_smooth.surface import SurfaceMesh
from meshlab_smooth.surface.features import vertex_constraints
from meshlab_smooth.surface.projection import InputSurface
from meshlab_smooth.surface.topology import Topology


def _surface(tm):
    return SurfaceMesh(np.asarray(tm.vertices, float), np.asarray(tm.faces, np.int64))


def _wall_faces(s):
    n = s.vertices[s.faces].mean(axis=1)
    return np.abs(n[:, 2]) < 0.99 * np.abs(s.vertices[:, 2]).max()


def test_cylinder_strips_read_the_cylinder_radius():
    # one quad per side strip, each cut into two needles of about 1 degree: their normals are
    # exact (two coplanar triangles per facet), their centroids a third of the height apart
    r = 15.0
    s = _surface(trimesh.creation.cylinder(r, 80.0, sections=72))
    t = Topology(s.faces, s.n_vertices).check()
    cons = vertex_constraints(s, feature_angle=60.0, topology=t)
    c = curvature(s.vertices, t.F, t.N, cons.feature)
    wall = _wall_faces(s)
    assert triangle_quality(s.vertices, s.faces, "min_angle")[wall].max() < 1.0
    # the facets' dihedral over the facet width: 1/r up to the polygon's chord (sin x / x)
    assert np.allclose(c.face[wall], 1.0 / r, rtol=0.02)
    rim = np.linalg.norm(s.vertices[:, :2], axis=1) > 0.9 * r
    assert np.allclose(c.vertex[rim], 1.0 / r, rtol=0.02) and np.all(c.vertex[~rim] == 0.0)
    assert np.all(c.face[~wall] <= 1.0 / r * 1.02)  # the cap fans bend only at the rim (a feature)


def test_size_field_holds_a_strip_curvature_all_along_it():
    s = _surface(trimesh.creation.cylinder(15.0, 80.0, sections=72))
    t = Topology(s.faces, s.n_vertices).check()
    cons = vertex_constraints(s, feature_angle=60.0, topology=t)
    eps, lo, hi = 0.02, 0.2, 10.0
    h, h_face = adaptive_lengths(s.vertices, t.F, t.N, cons.feature, eps, lo, hi)
    expect = np.sqrt(6 * eps * 15.0 - 3 * eps**2)
    rim = np.linalg.norm(s.vertices[:, :2], axis=1) > 14.0
    assert np.allclose(h[rim], expect, rtol=0.03)
    field = SizeField(s.vertices, h, h_face)
    wall = np.flatnonzero(_wall_faces(s))
    mid = s.vertices[s.faces[wall]].mean(axis=1)
    mid[:, 2] = 0.0  # half way up the 80-long strips, 40 from every input vertex
    inp = InputSurface(s.vertices, s.faces)
    foot = inp.project(mid, np.zeros(len(mid), np.int64))[1]
    assert np.allclose(field(mid, foot), expect, rtol=0.03)
    # without the input face under it, a point 40 away from the vertices reads the graded cone
    assert np.all(field(mid, np.full(len(mid), -1)) > 10 * expect)


def test_fixed_chain_spacing_and_bends():
    # a 48-gon rim bends 7.5 degrees at every vertex: cutting a bend would move the rim by
    # r (1 - cos 7.5 deg) = 0.0043 r, far above the default curve tolerance: every rim vertex stays
    s = _surface(trimesh.creation.cylinder(0.5, 2.0, sections=48))
    out, stats = remesh_surface(s)
    rim_in = s.vertices[np.abs(s.vertices[:, 2]) == 1.0]
    rim_in = rim_in[np.linalg.norm(rim_in[:, :2], axis=1) > 0.4]
    d = np.linalg.norm(out.vertices[None, :, :] - rim_in[:, None, :], axis=2).min(axis=1)
    assert d.max() == 0.0 and stats["fixed_vertices"] >= len(rim_in)
    spacing = fixed_curve_spacing(s.vertices, vertex_constraints(s, feature_angle=60.0).curve_edges,
                                  np.ones(s.n_vertices, dtype=bool))
    assert np.allclose(spacing[np.isfinite(spacing)], 2 * 0.5 * np.sin(np.pi / 48))


def test_long_box_faces_are_split_before_they_are_smoothed_flat():
    # a plate-like box: 12 triangles, feature edges 100 long. The split pass once stopped when its
    # spare rows ran out and left long curve edges whose neighbours the smoothing flattened onto
    # them (min angle 0.00)
    s = _surface(trimesh.creation.box([100.0, 60.0, 8.0]))
    out, stats = remesh_surface(s)
    q = triangle_quality(out.vertices, out.faces, "min_angle")
    assert q.min() >= 30.0
    assert out.n_faces <= 1.5 * stats["expected_faces"]
    # every box edge is still there, exactly
    corners = s.vertices
    assert np.linalg.norm(out.vertices[None] - corners[:, None], axis=2).min(axis=1).max() == 0.0
    assert InputSurface(s.vertices, s.faces).distances(out.vertices).max() <= 1e-9


def test_curve_gaps_read_a_thin_wall():
    # a 100 x 60 plate 3 thick: every sample on the long rims faces the other rim 3 away
    s = _surface(trimesh.creation.box((100.0, 60.0, 3.0)))
    cons = vertex_constraints(s, feature_angle=60.0)
    gaps = curve_gaps(s.vertices, cons.curve_edges, spacing=1.0, reach=10.0, min_length=0.5)
    flat = np.abs(np.abs(gaps.points[:, 2]) - 1.5) < 1e-9
    # away from the corners (where the short vertical edges lie across too) the gap is the thickness
    inner = flat & ((np.abs(gaps.points[:, 0]) < 48.0) | (np.abs(gaps.points[:, 1]) < 28.0))
    assert inner.sum() > 100 and np.allclose(gaps.sizes[inner], 3.0 * GAP_RATIO)
    # samples on the vertical edges find no parallel curve within reach: 60 and 100 away
    vertical = ~flat & (np.abs(gaps.points[:, 2]) < 1.4)
    assert vertical.any() and np.isinf(gaps.sizes[vertical]).all()
    # the size is never below min_length, and nothing is found beyond the reach
    assert gaps.sizes.min() >= 0.5
    assert np.isinf(curve_gaps(s.vertices, cons.curve_edges, 1.0, 2.5).sizes).all()


def test_curve_bend_spacing_follows_the_curve_tolerance():
    # a rim of 128 segments around a hole of radius 2: the chord a tolerance tau allows there
    s = plate_with_hole(radius=2.0, segments=128)
    cons = vertex_constraints(s, boundary="slide", feature_angle=60.0, corner_angle=30.0)
    rim = np.flatnonzero(np.isclose(np.linalg.norm(s.vertices[:, :2], axis=1), 2.0))
    tau = 0.01
    sliding = np.zeros(s.n_vertices, dtype=bool)
    sliding[rim] = True
    h = curve_bend_spacing(s.vertices, cons.curve_prev, cons.curve_next, sliding, tau, 30.0)
    assert np.allclose(h[rim], np.sqrt(8 * 2.0 * tau), rtol=0.01)
    assert np.isinf(np.delete(h, rim)).all()  # the plate's corners turn by 90 degrees: corners
    # a vertex that does not slide keeps its input spacing instead
    assert np.isinf(curve_bend_spacing(s.vertices, cons.curve_prev, cons.curve_next, ~sliding, tau, 30.0)[rim]).all()


def test_edge_sources_carry_a_strip_size_along_it():
    # the points half way up the 80-long strips, 40 from every input vertex, read the strips'
    # size through the samples along their edges even without an input face under them
    s = _surface(trimesh.creation.cylinder(15.0, 80.0, sections=72))
    t = Topology(s.faces, s.n_vertices).check()
    cons = vertex_constraints(s, feature_angle=60.0, topology=t)
    eps = 0.02
    h, h_face = adaptive_lengths(s.vertices, t.F, t.N, cons.feature, eps, 0.2, 10.0)
    expect = np.sqrt(6 * eps * 15.0 - 3 * eps**2)
    field = SizeField(s.vertices, h, h_face, sources=(edge_sources(s.vertices, t.F, t.N, h_face),))
    wall = np.flatnonzero(_wall_faces(s))
    mid = s.vertices[s.faces[wall]].mean(axis=1)
    mid[:, 2] = 0.0
    # (up to the gradation over the way to the nearest sample, half a sample spacing)
    got = field(mid, np.full(len(mid), -1))
    assert np.all((got >= expect * 0.999) & (got <= expect * (1 + GRADATION * 0.5)))
    # a point 5 beside the cylinder feels it through the gradation
    beside = mid * (20.0 / np.linalg.norm(mid[:, :2], axis=1))[:, None]
    assert np.all(field(beside, np.full(len(mid), -1)) <= expect + GRADATION * 5.0 * 1.01)
