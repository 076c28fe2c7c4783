"""Tet improvement with a boundary that moves on the input surface (``boundary="surface"``)."""

from __future__ import annotations

import numpy as np
import pytest

from _tet_improve_helpers import check_invariants
from meshlab_smooth.errors import MeshInputError
from meshlab_smooth.surface.distance import two_sided_distance
from meshlab_smooth.surface.mesh import SurfaceMesh
from meshlab_smooth.tet.improve import improve_tet_mesh, smooth_tet_mesh
from meshlab_smooth.tet.mesh import TetMesh


def _tets(surface, volume_factor: float = 1.0) -> TetMesh:
    from meshlab_smooth.tet.generate import default_max_volume, generate_tet_mesh

    v, f = surface.vertices, surface.faces
    return generate_tet_mesh(v, f, max_volume=volume_factor * default_max_volume(v, f), mode="thesis")


def _boundary_is_closed_manifold(tet: TetMesh) -> None:
    F = tet.boundary_faces
    e = np.sort(F[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1)
    _, counts = np.unique(e, axis=0, return_counts=True)
    assert (counts == 2).all(), "a boundary edge is not on exactly two boundary triangles"
    assert len(tet.nonmanifold_boundary_vertices) == 0


def _euler(tet: TetMesh) -> int:
    F = tet.boundary_faces
    e = np.unique(np.sort(F[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1), axis=0)
    return len(np.unique(F)) - len(e) + len(F)


def _hausdorff(a: TetMesh, b: TetMesh) -> float:
    """Two-sided distance between the boundaries (dense samples and every vertex, exact distances)."""
    return max(two_sided_distance(SurfaceMesh(*a.boundary_surface()[:2]), SurfaceMesh(*b.boundary_surface()[:2]),
                                  level=10))


@pytest.fixture(scope="module")
def sphere():
    """A UV sphere: thin triangles at its poles pin the worst tets of a frozen boundary."""
    import trimesh

    return _tets(trimesh.creation.uv_sphere(radius=1.0, count=[16, 16]))


@pytest.fixture(scope="module")
def sphere_runs(sphere):
    diag = float(np.linalg.norm(np.ptp(sphere.points, axis=0)))
    frozen = improve_tet_mesh(sphere, time_limit=5)
    surface = improve_tet_mesh(sphere, boundary="surface", max_distance=1e-3 * diag, time_limit=20)
    return diag, frozen, surface


def test_a_moving_boundary_lifts_what_the_frozen_one_pins(sphere_runs):
    _, (frozen, fs), (moved, ms) = sphere_runs
    assert ms["final_min_quality"] > 1.5 * fs["final_min_quality"]
    assert ms["boundary_moved"] > 0 and ms["boundary_flips"] > 0
    assert ms["boundary_splits"] > 0 and ms["boundary_collapses"] > 0


def test_the_moved_boundary_stays_within_max_distance_both_ways(sphere, sphere_runs):
    diag, _, (moved, ms) = sphere_runs
    assert ms["max_distance"] == pytest.approx(1e-3 * diag)
    h = _hausdorff(sphere, moved)
    assert 0 < h <= ms["max_distance"] * (1 + 1e-9)


def test_the_moved_mesh_is_valid_and_keeps_its_topology_and_volume(sphere, sphere_runs):
    _, _, (moved, _) = sphere_runs
    rebuilt = TetMesh(moved.points, moved.tets, orient="reject")
    assert (rebuilt.orientation() == 1).all()
    assert rebuilt._face_data["face_counts"].max() <= 2
    _boundary_is_closed_manifold(moved)
    assert _euler(moved) == _euler(sphere) == 2
    v0, v1 = sphere.signed_volumes().sum(), moved.signed_volumes().sum()
    assert abs(v1 - v0) <= 5e-3 * v0


def test_a_torus_keeps_its_genus():
    import trimesh

    s = trimesh.creation.torus(major_radius=1.0, minor_radius=0.3, major_sections=24, minor_sections=8)
    tet = _tets(s)
    diag = float(np.linalg.norm(np.ptp(tet.points, axis=0)))
    out, st = improve_tet_mesh(tet, boundary="surface", max_distance=2e-3 * diag, time_limit=20)
    _boundary_is_closed_manifold(out)
    assert _euler(out) == _euler(tet) == 0
    assert _hausdorff(tet, out) <= st["max_distance"] * (1 + 1e-9)
    assert st["final_min_quality"] >= st["initial_min_quality"]


def test_a_box_keeps_its_corners_edges_and_volume():
    """Planar faces and straight edges: every move, flip, split and merge keeps the shape exactly."""
    import trimesh

    s = trimesh.creation.box(extents=(2.0, 1.0, 0.5)).subdivide().subdivide()
    tet = _tets(s, volume_factor=2.0)
    out, st = improve_tet_mesh(tet, boundary="surface", time_limit=20)
    check_invariants(tet, out, frozen=False)  # volume to 1e-9
    corners = {tuple(p) for p in np.array(np.meshgrid([-1, 1], [-0.5, 0.5], [-0.25, 0.25])).reshape(3, -1).T}
    kept = {tuple(p) for p in out.points} & corners
    assert kept == corners
    # every boundary vertex on the box's surface, every feature vertex on its edges
    b = out.points[np.unique(out.boundary_faces)]
    half = np.array([1.0, 0.5, 0.25])
    on_face = np.isclose(np.abs(b), half, rtol=0, atol=1e-12)
    assert on_face.any(axis=1).all()
    fe = out.feature_edges(30.0)
    f = out.points[np.unique(fe)]
    assert (np.isclose(np.abs(f), half, rtol=0, atol=1e-12).sum(axis=1) >= 2).all()
    assert st["final_min_quality"] >= st["initial_min_quality"]


def test_bad_surface_mode_arguments_are_named(sphere):
    with pytest.raises(MeshInputError, match="max_distance"):
        improve_tet_mesh(sphere, boundary="surface", max_distance=0.0)
    with pytest.raises(MeshInputError, match="boundary"):
        improve_tet_mesh(sphere, boundary="moving")
    with pytest.raises(MeshInputError, match="surface"):
        smooth_tet_mesh(sphere, boundary="surface")


def test_long_thin_boundary_triangles_are_reshaped_first():
    """A capsule whose cylinder is one ring of 2-unit-long triangles (aspect ~15): no single change
    that must lift the worst tet can shorten them, so the shape pass splits and flips them first."""
    import trimesh

    from meshlab_smooth.tet.generate import generate_tet_mesh

    s = trimesh.creation.capsule(height=2.0, radius=0.5, count=[24, 24])
    tet = generate_tet_mesh(s.vertices, s.faces)
    h = 1e-3 * float(np.linalg.norm(np.ptp(tet.points, axis=0)))
    _, fs = improve_tet_mesh(tet, time_limit=20)
    out, st = improve_tet_mesh(tet, boundary="surface", max_distance=h, time_limit=20)
    assert st["refine_splits"] > 0 and st["refine_flips"] > 0 and not st["refine_undone"]
    assert st["final_min_quality"] > 1.5 * fs["final_min_quality"]
    assert _hausdorff(tet, out) <= h * (1 + 1e-9)
    rebuilt = TetMesh(out.points, out.tets, orient="reject")
    assert (rebuilt.orientation() == 1).all()
    _boundary_is_closed_manifold(out)
    assert _euler(out) == _euler(tet) == 2
    v0, v1 = tet.signed_volumes().sum(), out.signed_volumes().sum()
    assert abs(v1 - v0) <= 5e-3 * v0


def test_a_shape_pass_that_does_not_pay_is_undone():
    """A thin cylinder whose 120 tets all span it (no interior vertex): the reshaped boundary leaves
    tets that the vertex-fixed rounds cannot lift above the input's worst, so the pass is undone
    and the run goes on from the input (never worse than it)."""
    import trimesh

    tet = _tets(trimesh.creation.cylinder(radius=0.25, height=3.0, sections=40))
    out, st = improve_tet_mesh(tet, boundary="surface", time_limit=5)
    assert st["refine_splits"] > 0 and st["refine_undone"]
    assert st["final_min_quality"] >= st["initial_min_quality"]
    rebuilt = TetMesh(out.points, out.tets, orient="reject")
    assert (rebuilt.orientation() == 1).all()
    assert _hausdorff(tet, out) <= st["max_distance"] * (1 + 1e-9)


def test_a_crease_that_fades_out_has_moving_ends_in_the_surface_mode():
    # a spindle-shaped ridge on a sphere: its feature curve (at 30 deg) ends on the smooth surface.
    # Held fixed, such ends pinned the worst tets of blub (shared mesh): they move on the surface now,
    # within the bound, and only in the surface mode (the slide mode keeps them as corners)
    import trimesh

    from meshlab_smooth.tet.improve._core import B_CORNER, B_CURVE, B_SURFACE, V_FIXED, WorkMesh

    s = trimesh.creation.icosphere(subdivisions=2)
    x, y, z = s.vertices.T
    ridge = np.exp(-(y / 0.25) ** 2) * np.clip(x, 0, None) * np.clip(1 - np.abs(z) / 0.8, 0, None)
    tet = _tets(SurfaceMesh(s.vertices * (1 + 0.35 * ridge)[:, None], s.faces))
    fe = tet.feature_edges(30.0)
    deg = np.bincount(fe.ravel(), minlength=len(tet.points))
    ends, inner = np.flatnonzero(deg == 1), np.flatnonzero(deg == 2)
    assert len(ends) == 2 and len(inner) >= 2
    surface = WorkMesh(tet, boundary="surface", feature_angle=30.0)
    assert (surface.BK[ends] == B_SURFACE).all() and (surface.BK[inner] == B_CURVE).all()
    assert not (surface.BK[: len(tet.points)] == B_CORNER).any()
    assert (WorkMesh(tet, boundary="slide", feature_angle=30.0).VF[ends] == V_FIXED).all()
    diag = float(np.linalg.norm(np.ptp(tet.points, axis=0)))
    out, _ = improve_tet_mesh(tet, boundary="surface", max_distance=1e-3 * diag, time_limit=20)
    assert (TetMesh(out.points, out.tets, orient="reject").orientation() == 1).all()
    _boundary_is_closed_manifold(out)
    assert _hausdorff(tet, out) <= 1e-3 * diag * (1 + 1e-9)


def _prism(sections: int = 24) -> TetMesh:
    """A CAD export's cylinder: its side is ``sections`` pairs of triangles as long as the body
    (aspect about 48), no interior vertex after TetGen's thesis mode."""
    import trimesh

    return _tets(trimesh.creation.cylinder(radius=0.2, height=2.5, sections=sections))


def test_the_remesh_mode_repairs_long_thin_boundary_triangles():
    from meshlab_smooth.tet.quality import quality_summary

    tet = _prism()
    h = 1e-3 * float(np.linalg.norm(np.ptp(tet.points, axis=0)))
    _, surf = improve_tet_mesh(tet, boundary="surface", max_distance=h, time_limit=10)
    out, st = improve_tet_mesh(tet, boundary="remesh", max_distance=h)
    assert st["rebuild"]["boundary_faces"][1] > 4 * st["rebuild"]["boundary_faces"][0]
    q_in, q_out = quality_summary(tet)["min_dihedral_min"], quality_summary(out)["min_dihedral_min"]
    assert q_in < 5.0 and q_out > 20.0  # the surface mode cannot lift it (undone: 2-3 deg)
    assert st["final_min_quality"] > 3 * surf["final_min_quality"]
    assert _hausdorff(tet, out) <= h * (1 + 1e-9)
    assert (TetMesh(out.points, out.tets, orient="reject").orientation() == 1).all()
    _boundary_is_closed_manifold(out)
    assert _euler(out) == 2
    v0, v1 = tet.signed_volumes().sum(), out.signed_volumes().sum()
    assert abs(v1 - v0) <= 1e-2 * v0
    # the rims are feature curves, kept: every boundary vertex off the side is on a flat cap
    b = out.points[np.unique(out.boundary_faces)]
    off_side = np.hypot(b[:, 0], b[:, 1]) < 0.2 * np.cos(np.pi / 24) - h
    assert np.isclose(np.abs(b[off_side, 2]), 1.25, rtol=0, atol=1e-12).all()


def test_the_remesh_mode_carries_a_ref_and_refuses_a_cavity():
    import trimesh

    from meshlab_smooth.tet.generate import generate_tet_mesh

    tet = _prism(16)
    tet = TetMesh(tet.points, tet.tets, cell_data={"medit:ref": np.full(tet.n_tets, 3)})
    out, _ = improve_tet_mesh(tet, boundary="remesh", time_limit=5)
    assert (out.cell_data["medit:ref"] == 3).all() and len(out.cell_data["medit:ref"]) == out.n_tets
    # a hollow ball (the tets between two spheres): TetGen would fill the cavity
    outer, inner = trimesh.creation.icosphere(2, radius=1.0), trimesh.creation.icosphere(1, radius=0.5)
    v = np.vstack([outer.vertices, inner.vertices])
    f = np.vstack([outer.faces, inner.faces[:, ::-1] + len(outer.vertices)])
    full = generate_tet_mesh(v, f, switches="pYQ")
    keep = np.linalg.norm(full.points[full.tets].mean(axis=1), axis=1) > 0.5
    hollow = TetMesh(full.points, full.tets[keep], name="hollow ball")
    assert len(hollow.boundary_faces) == len(f)
    with pytest.raises(MeshInputError, match="hollow ball: boundary='remesh' cannot rebuild a body with a cavity"):
        improve_tet_mesh(hollow, boundary="remesh", time_limit=5)
