"""Tangled tet meshes (issue 17): kept apart from tets listed the other way, then untangled."""

import numpy as np
import pytest
import trimesh

from meshlab_smooth.errors import MeshInputError
from meshlab_smooth.samples.generators import tangled_tet_mesh
from meshlab_smooth.tet.generate import generate_tet_mesh
from meshlab_smooth.tet.mesh import TetMesh, tet_orientation
from meshlab_smooth.tet.quality import dihedral_angles
from meshlab_smooth.tet.untangle import untangle_tet_mesh


@pytest.fixture(scope="module")
def ball():
    m = trimesh.creation.icosphere(2)
    return generate_tet_mesh(np.asarray(m.vertices), np.asarray(m.faces))


def jitter_until(tet, share, seed=0):
    return tangled_tet_mesh(tet, share, seed).points


def test_tangled_tets_are_kept_and_reversed_ones_reordered(ball):
    Q = jitter_until(ball, 0.01)
    T = ball.tets.copy()
    T[[3, 7]] = T[[3, 7]][:, [1, 0, 2, 3]]  # two tets listed the other way as well
    with pytest.warns(UserWarning, match=r"reordered 2 tets .* kept \d+ tets inverted by their positions"):
        from meshlab_smooth.tet.mesh import warn_fixed

        m = TetMesh(Q, T)
        warn_fixed(m)
    assert set(m.flipped_tets) == {3, 7}
    truth = np.flatnonzero(tet_orientation(Q, ball.tets) < 0)
    assert np.array_equal(m.inverted_tets, truth)
    # the reordered tets are the original ones again (same vertices, positive before the jitter)
    assert np.array_equal(np.sort(m.tets, axis=1), np.sort(ball.tets, axis=1))
    assert np.all(tet_orientation(ball.points, m.tets) > 0)


def test_untangling_moves_interior_points_only_and_leaves_no_inverted_tet(ball):
    tangled = TetMesh(jitter_until(ball, 0.01), ball.tets)
    assert tangled.inverted_tets.size > 0
    out, report = untangle_tet_mesh(tangled)
    assert report["inverted_before"] == tangled.inverted_tets.size
    assert report["inverted_after"] == 0 and report["remaining_tets"] == []
    assert np.all(out.orientation() > 0)
    bnd = ball.vertex_class == 1
    assert np.array_equal(out.points[bnd], ball.points[bnd])
    assert np.array_equal(out.tets, ball.tets)
    assert np.isclose(out.signed_volumes().sum(), ball.signed_volumes().sum())


def test_improvement_untangles_then_reaches_quality(ball):
    from meshlab_smooth.tet.improve import improve_tet_mesh, smooth_tet_mesh

    tangled = TetMesh(jitter_until(ball, 0.01), ball.tets)
    with pytest.raises(MeshInputError, match=r"tets are inverted by their positions"):
        smooth_tet_mesh(tangled)
    out, stats = improve_tet_mesh(tangled)
    assert stats["untangle"]["inverted_after"] == 0 and stats["inverted_tets"] == 0
    assert np.all(out.orientation() > 0)
    assert dihedral_angles(out).min() >= 20.0
    # the boundary surface is the input's
    assert np.array_equal(np.sort(np.sort(out.points[out.boundary_faces], axis=1).reshape(-1, 9), axis=0),
                          np.sort(np.sort(ball.points[ball.boundary_faces], axis=1).reshape(-1, 9), axis=0))


def test_an_interior_point_pushed_through_the_boundary_goes_back():
    P = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1], [0.2, 0.2, 0.2]], dtype=float)
    T = np.array([[4, 1, 2, 3], [0, 4, 2, 3], [0, 1, 4, 3], [0, 1, 2, 4]])
    Q = P.copy()
    Q[4] = [0.6, 0.6, 0.6]  # outside the face (1, 2, 3)
    m = TetMesh(Q, T)
    assert m.inverted_tets.size == 1
    out, report = untangle_tet_mesh(m)
    assert report["inverted_after"] == 0
    assert np.all(out.orientation() > 0)
    assert np.array_equal(out.points[:4], P[:4])


def test_a_tangle_of_boundary_points_stays_and_is_said():
    from meshlab_smooth.tet.improve import improve_tet_mesh

    # two tets on the two sides of a face; the apex of one pushed through it: every point is on
    # the boundary, nothing may move
    P = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0.2, 0.2, -0.5], [0.3, 0.3, -1.0]], dtype=float)
    m = TetMesh(P, [[0, 1, 2, 3], [0, 2, 1, 4]], manifold_boundary="allow")
    assert list(m.inverted_tets) == [0] and m.flipped_tets.size == 0
    with pytest.warns(UserWarning, match=r"1 tets stay inverted after untangling \(tet ids \[0\]\)"):
        out, stats = improve_tet_mesh(m)
    assert stats["inverted_tets"] == 1 and stats["untangle"]["remaining_tets"] == [0]
    assert np.array_equal(out.points, P)
