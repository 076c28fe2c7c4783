"""Shared helpers of the tet improvement tests (meshes and invariant checks)."""

from __future__ import annotations


from meshlab_smooth.tet.mesh import TetMesh
from meshlab_smooth.tet.quality import quality_summary


def small_ball(subdivisions: int = 2, volume: float = 0.004) -> TetMesh:
    import trimesh

    from meshlab_smooth.tet.generate import generate_tet_mesh

    s = trimesh.creation.icosphere(subdivisions=subdivisions)
    return generate_tet_mesh(s.vertices, s.faces, switches=f"pYa{volume}O0Q")


def small_box(volume: float = 0.01) -> TetMesh:
    import trimesh

    from meshlab_smooth.tet.generate import generate_tet_mesh

    s = trimesh.creation.box(extents=(1.0, 1.0, 1.0))
    s = s.subdivide().subdivide()
    return generate_tet_mesh(s.vertices, s.faces, switches=f"pYa{volume}O0Q")


def boundary_set(tet: TetMesh):
    """Boundary triangles as a set of coordinate triples (order-free)."""
    p = tet.points[tet.boundary_faces]
    return {tuple(sorted(tuple(map(float, v)) for v in f)) for f in p}


def check_invariants(before: TetMesh, after: TetMesh, frozen: bool = True) -> None:
    """No inverted/flat tet (exact orient3d), conforming (TetMesh validates: every
    interior face in exactly two tets, no overlap), volume preserved, and the
    boundary triangles unchanged when frozen."""
    rebuilt = TetMesh(after.points, after.tets, orient="reject")  # re-validates topology
    assert (rebuilt.orientation() == 1).all()
    counts = rebuilt._face_data["face_counts"]
    assert counts.max() <= 2
    v0 = before.signed_volumes().sum()
    v1 = after.signed_volumes().sum()
    assert abs(v1 - v0) <= 1e-9 * abs(v0)
    if frozen:
        assert boundary_set(before) == boundary_set(after)


def summary(tet: TetMesh) -> dict:
    return quality_summary(tet)
