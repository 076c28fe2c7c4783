"""Folded triangles: found against the local orientation, repaired before smoothing (issue 17)."""

import numpy as np
import pytest
import trimesh

from meshlab_smooth.quality.triangle import all_triangle_metrics
from meshlab_smooth.samples.generators import (
    bumpy_torus_isosurface,
    plate_with_hole,
    square_delaunay,
    tangled_sphere,
    tangled_surface,
)
from meshlab_smooth.smoothing import smooth_surface
from meshlab_smooth.surface.distance import two_sided_distance
from meshlab_smooth.surface.mesh import SurfaceMesh
from meshlab_smooth.surface.orientation import folded_faces, local_orientation


def radial_folds(surface) -> np.ndarray:
    """Faces of a mesh around the origin whose normal points inwards (the ground truth on a sphere)."""
    V, F = surface.vertices, surface.faces
    C = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
    return np.einsum("ij,ij->i", C, V[F].mean(axis=1)) < 0


def test_folds_found_are_the_inward_faces_of_a_tangled_sphere():
    s = tangled_sphere(4)
    truth = radial_folds(s)
    assert truth.sum() > 100
    found = folded_faces(s.vertices, s.faces)
    # no false fold; a few tilted ones (less than 135 deg from the surface, no rim edge turning
    # back by 150 deg) are not counted, and the smoother mends them (next test)
    assert not (found & ~truth).any()
    assert found.sum() >= 0.95 * truth.sum()


def test_faces_beside_a_sharp_crease_are_no_folds():
    # a wedge with a 120 deg crease, one side finely and one coarsely tessellated: near the crease
    # the patch leans to the big side and the small faces point a little against it
    import trimesh

    m = trimesh.creation.box((2.0, 2.0, 0.2))
    s = SurfaceMesh(np.asarray(m.vertices, float), np.asarray(m.faces, np.int64))
    for _ in range(3):
        V, F = trimesh.remesh.subdivide(s.vertices, s.faces)
        s = SurfaceMesh(V, F)
    assert not folded_faces(s.vertices, s.faces).any()


@pytest.mark.parametrize("make", [
    lambda: tangled_sphere(4, noise=0.15),  # jittered but not folded
    lambda: bumpy_torus_isosurface(voxel_size=0.1),
    lambda: SurfaceMesh(*_tm(trimesh.creation.torus(3, 1))),
    lambda: SurfaceMesh(*_tm(trimesh.creation.cone(1, 3, sections=40))),
    lambda: SurfaceMesh(*_tm(trimesh.creation.box((100, 60, 0.1)))),
    # a CAD counterbore: the narrow floor ring between two walls sees the plate's bottom fan
    # (facing the other way, far larger) in its patch; the floor was called folded (140 faces)
    lambda: plate_with_hole(100.0, 12.7, 3.0, 32, counterbore=(5.0, 6.35)),
    lambda: plate_with_hole(200.0, 12.7, 2.0, 16, counterbore=(3.0, 6.35)),
], ids=["jittered-unfolded", "marching-cubes", "torus", "cone", "thin-box", "counterbore", "counterbore-coarse"])
def test_clean_meshes_have_no_folds(make):
    s = make()
    assert not folded_faces(s.vertices, s.faces).any()


def _tm(m):
    return np.asarray(m.vertices, dtype=float), np.asarray(m.faces, dtype=np.int64)


def test_a_closed_box_has_no_known_orientation():
    # every patch of 12 faces is the whole box: its area vectors sum to zero
    V, F = _tm(trimesh.creation.box((1, 2, 3)))
    _, known = local_orientation(V, F)
    assert not known.any()


def test_tangled_sphere_is_untangled_then_smoothed():
    s = tangled_sphere(4)
    before = int(folded_faces(s.vertices, s.faces).sum())
    # within the default distance bound (2e-3 of the diagonal) the deepest pleats of this coarse
    # sphere stay, counted; a bound of 1e-2 lets every one unfold
    _, stats = smooth_surface(s)
    assert 0 <= stats["folded_faces"][1] <= 0.02 * before
    assert len(stats["folded_remaining"]) == min(stats["folded_faces"][1], 20)
    out, stats = smooth_surface(s, max_distance=1e-2 * s.bounding_box_diagonal)
    assert stats["folded_faces"] == [before, 0]
    assert stats["folded_remaining"] == []
    assert not radial_folds(out).any()
    a = all_triangle_metrics(out.vertices, out.faces)["min_angle"]
    assert a.min() >= 30.0
    assert np.percentile(a, 1) >= 40.0
    # still on the input: no vertex leaves the sphere's chords
    r = np.linalg.norm(out.vertices, axis=1)
    assert np.all(r <= 1.0 + 1e-9) and np.all(r >= 0.99)


def test_without_untangling_folds_are_kept_and_counted():
    s = tangled_sphere(4)
    out, stats = smooth_surface(s, untangle=False)
    left = radial_folds(out)
    assert left.any()
    assert stats["folded_faces"][1] == int(left.sum())
    assert set(stats["folded_remaining"]) <= set(np.flatnonzero(left))


def test_folds_that_may_not_move_are_reported_where_they_are():
    s = tangled_sphere(4)
    folds = np.flatnonzero(radial_folds(s))
    # hold every vertex near the first fold: it cannot be repaired, the others can
    hold = np.zeros(s.n_vertices, dtype=bool)
    centre = s.vertices[s.faces[folds[0]]].mean(axis=0)
    hold[np.linalg.norm(s.vertices - centre, axis=1) < 0.15] = True
    stuck = folds[hold[s.faces[folds]].all(axis=1)]
    assert stuck.size
    out, stats = smooth_surface(s, hold=hold)
    assert stats["folded_faces"][1] >= stuck.size
    assert set(stuck) <= set(stats["folded_remaining"]) | set(np.flatnonzero(radial_folds(out)))
    assert np.array_equal(out.vertices[hold], s.vertices[hold])
    # never worse than the input
    assert radial_folds(out).sum() <= folds.size


def test_planar_fold_is_untangled_in_the_plane():
    s = square_delaunay(n_interior=200, n_per_side=10, seed=1)
    V = s.vertices.copy()
    F = s.faces
    # push an interior vertex across its star so that some of its triangles turn over
    inner = np.flatnonzero((V[:, 0] > 0.3) & (V[:, 0] < 0.7) & (V[:, 1] > 0.3) & (V[:, 1] < 0.7))
    v = inner[0]
    nb = np.unique(F[(F == v).any(axis=1)])
    far = nb[np.argmax(np.linalg.norm(V[nb] - V[v], axis=1))]
    V[v] = V[v] + 1.6 * (V[far] - V[v])
    tangled = SurfaceMesh(V, F)

    def signed(m):
        P = m.vertices
        G = m.faces
        return np.cross(P[G[:, 1]] - P[G[:, 0]], P[G[:, 2]] - P[G[:, 0]])[:, 2]

    assert (signed(tangled) < 0).any()
    assert folded_faces(tangled.vertices, tangled.faces).sum() == (signed(tangled) < 0).sum()
    out, stats = smooth_surface(tangled)
    assert stats["folded_faces"][0] >= 1 and stats["folded_faces"][1] == 0
    assert (signed(out) > 0).all()
    # the boundary of the square stays
    on_edge = (V[:, 0] <= 0) | (V[:, 0] >= 1) | (V[:, 1] <= 0) | (V[:, 1] >= 1)
    assert np.array_equal(out.vertices[on_edge], V[on_edge])


def test_untangling_keeps_the_distance_bound():
    s = tangled_sphere(4)
    limit = 5e-3
    out, stats = smooth_surface(s, max_distance=limit)
    # both ways on dense samples: the moves that left input behind are put back (keep_input_near)
    assert max(two_sided_distance(s, out)) <= limit * (1 + 1e-9)
    assert stats["folded_faces"][1] < stats["folded_faces"][0] // 4


def test_marching_cubes_tangled_by_noise_needs_and_gets_harmonic_regions():
    # tangential noise on a marching-cubes torus folds clusters of triangles that no single
    # vertex move repairs: the harmonic regions do
    s = tangled_surface(bumpy_torus_isosurface(voxel_size=0.05), noise=0.3, seed=0)
    before = folded_faces(s.vertices, s.faces).sum()
    assert before > 1000
    # noise pleats deeper than the default distance bound: give the untangling room
    out, stats = smooth_surface(s, max_distance=1e-2 * s.bounding_box_diagonal)
    assert stats["folded_faces"] == [before, 0]
    assert stats["untangle"]["regions"] >= 1
    assert not folded_faces(out.vertices, out.faces).any()
    a = all_triangle_metrics(out.vertices, out.faces)["min_angle"]
    assert a.min() >= 20.0 and np.percentile(a, 1) >= 35.0


def test_filter_reports_folds_and_can_keep_them():
    import pymeshlab

    import meshlab_smooth as mls

    for untangle, left in ((True, 0), (False, None)):
        ms = mls.MeshSet()
        ms.add_surface(tangled_sphere(3), "tangled")
        # 1% of the diagonal: this coarse sphere's pleats are deeper than the default bound
        result = ms.apply_coord_odt_smoothing(untangle=untangle, max_distance=pymeshlab.PercentageValue(1.0))
        s = tangled_sphere(3)
        assert result["before_folded_faces"] == folded_faces(s.vertices, s.faces).sum() > 20
        if left is None:
            assert result["after_folded_faces"] > 0
            assert len(result["folded_remaining"]) == min(20, result["after_folded_faces"])
        else:
            assert result["after_folded_faces"] == left and result["folded_remaining"] == []


@pytest.mark.parametrize("seed", range(4))
def test_tiny_closed_mesh_with_folds_everywhere_is_never_worse(seed):
    # 80 faces, every vertex within the widest region: no region has a fixed rim to solve from
    s = tangled_sphere(1, noise=0.5, seed=seed)
    before = int(folded_faces(s.vertices, s.faces).sum())
    out, stats = smooth_surface(s)
    assert stats["folded_faces"][0] == before
    assert stats["folded_faces"][1] <= before
    assert int(folded_faces(out.vertices, out.faces).sum()) == stats["folded_faces"][1]
