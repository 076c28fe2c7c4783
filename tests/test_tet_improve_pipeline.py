"""Node operators (the solid-angle paper's NI / NF / NE, edge contraction, 4-1) and the combined
improvement pipeline."""

from __future__ import annotations

import numpy as np
import pytest

from meshlab_smooth.errors import MeshInputError
from meshlab_smooth.tet.improve._core import MAX_STAR, WorkMesh
from meshlab_smooth.tet.improve.node_operators import contract_edge, split_edge, split_face, split_tet
from meshlab_smooth.tet.improve.pipeline import improve_tet_mesh
from meshlab_smooth.tet.mesh import TetMesh
from meshlab_smooth.tet.quality import quality_summary

from _tet_improve_helpers import check_invariants, small_ball, small_box


@pytest.fixture(scope="module")
def ball():
    return small_ball(subdivisions=2, volume=0.004)


def _tet_set(wm):
    """The alive tets as a canonical array (rows sorted, then sorted rows)."""
    rows = np.sort(wm.T[wm.alive()], axis=1)
    return rows[np.lexsort(rows.T[::-1])]


def _bufs():
    return np.empty(MAX_STAR, np.int64), np.empty(MAX_STAR), np.empty(MAX_STAR, np.int64)


def test_split_tet_is_undone_when_it_does_not_help():
    # NI on a lone tet: each of the four new tets keeps one old face and gets an apex at best
    # as high as the old one's, so the split never raises the star's minimum and is undone
    for height in (0.05, 0.8):  # a sliver and a well-shaped tet
        pts = np.array([[0, 0, 0], [1, 0, 0], [0.5, 0.87, 0], [0.5, 0.29, height]], float)
        mesh = TetMesh(pts, [[0, 1, 2, 3]])
        wm = WorkMesh(mesh)
        star, qbuf, slots = _bufs()
        npts = int(wm.cnt[0])
        assert split_tet(*wm.arrays, 0, wm.qm, 6, star, qbuf, slots) == 0
        assert int(wm.cnt[0]) == npts and wm.n_tets == 1
        out = wm.to_tetmesh()
        check_invariants(mesh, out, frozen=False)
        assert np.array_equal(np.sort(out.tets[0]), [0, 1, 2, 3])
        assert np.allclose(out.points, pts)


def test_split_edge_and_face(ball):
    wm = WorkMesh(ball)
    star, qbuf, slots = _bufs()
    # pick the worst tet having an interior edge and try NE on each edge, NF on each face
    order = np.argsort(wm.Q[: wm.high])
    ne = nf = 0
    for t in order[:200]:
        for i, j in ((0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)):
            if wm.T[t, 0] < 0:
                break
            before = wm.n_tets
            r = split_edge(*wm.arrays, wm.T[t, i], wm.T[t, j], t, wm.qm, 6, star, qbuf, slots)
            if r > 0:
                ne += 1
                assert wm.n_tets == before + r // 2  # n -> 2n
        for i in range(4):
            if wm.T[t, 0] < 0:
                break
            before = wm.n_tets
            snap = _tet_set(wm)
            r = split_face(*wm.arrays, t, i, wm.qm, 6, star, qbuf, slots)
            if r > 0:
                nf += 1
                assert r == 6 and wm.n_tets == before + 4  # 2 -> 6
            else:  # a rejected split is undone exactly
                assert np.array_equal(_tet_set(wm), snap)
    assert ne > 0
    out = wm.to_tetmesh()
    check_invariants(ball, out)
    assert quality_summary(out)["min_dihedral_min"] >= quality_summary(ball)["min_dihedral_min"]


def test_contraction_and_41():
    # a vertex of degree 4 inside a tet: contraction = 4-1 flip
    pts = np.array([[0, 0, 0], [1, 0, 0], [0.5, 0.87, 0], [0.5, 0.29, 0.8], [0.5, 0.29, 0.02]], float)
    tets = [[4, 1, 2, 3], [0, 4, 2, 3], [0, 1, 4, 3], [0, 1, 2, 4]]
    mesh = TetMesh(pts, tets, orient="fix")
    wm = WorkMesh(mesh)
    star, _, slots = _bufs()
    r = contract_edge(*wm.arrays, 4, 0, wm.qm, star, slots)
    assert r == 1
    out = wm.to_tetmesh()
    assert out.n_tets == 1 and out.n_points == 4
    check_invariants(mesh, out, frozen=False)


@pytest.mark.parametrize("insert", [False, True])
def test_pipeline_frozen(ball, insert):
    out, st = improve_tet_mesh(ball, insert_nodes=insert, max_rounds=6)
    check_invariants(ball, out)
    q0, q1 = quality_summary(ball), quality_summary(out)
    assert q1["min_dihedral_min"] > q0["min_dihedral_min"]
    assert q1["slivers"] == 0
    assert st["final_min_quality"] >= st["initial_min_quality"]
    if not insert:
        assert out.n_points == ball.n_points
        assert np.array_equal(out.points, ball.points) is False  # interior moved
        assert np.array_equal(out.points[ball.boundary_vertices], ball.points[ball.boundary_vertices])


def test_pipeline_slide_box():
    box = small_box()
    out, st = improve_tet_mesh(box, insert_nodes=False, boundary="slide", max_rounds=4, threshold=0.8)
    check_invariants(box, out, frozen=False)
    # every boundary point is still on the cube's surface, corners fixed
    bp = out.points[out.boundary_vertices]
    on_face = np.isclose(np.abs(bp), 0.5, atol=1e-12).any(axis=1)
    assert on_face.all()
    corners = np.array([[x, y, z] for x in (-.5, .5) for y in (-.5, .5) for z in (-.5, .5)])
    for c in corners:
        assert np.isclose(out.points, c, atol=0).all(axis=1).any()
    moved = np.linalg.norm(out.points[: box.n_points] - box.points, axis=1)[box.boundary_vertices]
    assert moved.max() > 0  # boundary vertices did slide


def test_pipeline_quality_choices(ball):
    for quality in ("min_dihedral", "solid_angle"):
        out, st = improve_tet_mesh(ball, quality=quality, insert_nodes=False, max_rounds=2)
        check_invariants(ball, out)


def _thin_capsule() -> TetMesh:
    """A capsule whose cylinder is one ring of long thin triangles: node insertion keeps finding
    work on it (its 24-section twin grew 5.5k -> 18k tets, 3.3x, within 30 s before the growth cap
    was checked inside the insertion sweeps)."""
    import trimesh

    from meshlab_smooth.tet.generate import generate_tet_mesh

    s = trimesh.creation.capsule(height=2.0, radius=0.5, count=[12, 12])
    return generate_tet_mesh(s.vertices, s.faces)


def test_default_time_budget_scales_with_the_mesh(ball):
    from meshlab_smooth.tet.improve.budget import default_time_limit
    from meshlab_smooth.tet.improve.pipeline import STAGES

    _, st = improve_tet_mesh(ball, max_rounds=2)
    wm = WorkMesh(ball)
    slivers = int(np.count_nonzero(wm.Q[:wm.high] < STAGES[0]))
    assert slivers > 0
    assert st["time_limit"] == pytest.approx(default_time_limit(ball.n_tets, slivers))
    assert default_time_limit(10 * ball.n_tets, slivers) > default_time_limit(ball.n_tets, slivers)
    assert default_time_limit(ball.n_tets, 10 * slivers) > default_time_limit(ball.n_tets, slivers)
    _, st = improve_tet_mesh(ball, max_rounds=2, time_limit=float("inf"))
    assert st["time_limit"] == float("inf") and not st["timed_out"]
    for bad in (0.0, -1.0, float("nan")):
        with pytest.raises(MeshInputError, match="time_limit"):
            improve_tet_mesh(ball, time_limit=bad)


def test_time_limit_ends_the_run_with_a_valid_mesh():
    tet = _thin_capsule()
    out, st = improve_tet_mesh(tet, time_limit=0.3)
    assert st["timed_out"]
    # checked between rounds, sweeps and chunks of a sweep: one chunk may run past it
    assert st["seconds"] < 0.3 + 5.0
    check_invariants(tet, out)
    assert st["final_min_quality"] >= st["initial_min_quality"]


def test_growth_cap_holds_within_a_round():
    from meshlab_smooth.tet.improve.pipeline import GROWTH_PER_OPERATION, improve_work_mesh

    tet = _thin_capsule()
    wm = WorkMesh(tet, spare=0.5)
    st = improve_work_mesh(wm, max_growth=1.2, growth_floor=0, time_limit=60.0)
    assert st["insertions"] + st["cavity_insertions"] > 0
    # the cap is checked before every chunk of an insertion sweep, and a chunk is small enough
    # that it cannot overshoot by more than one operation's tets
    assert wm.n_tets <= 1.2 * tet.n_tets + 2 * GROWTH_PER_OPERATION
    check_invariants(tet, wm.to_tetmesh())


def _flat_box():
    """A 2 x 1 x 0.3 box, faces subdivided twice, TetGen at the default volume (249 tets): its worst
    tets have two boundary faces at an edge of the box."""
    import trimesh

    from meshlab_smooth.tet.generate import default_max_volume, generate_tet_mesh

    s = trimesh.creation.box([2.0, 1.0, 0.3]).subdivide().subdivide()
    return generate_tet_mesh(s.vertices, s.faces, max_volume=default_max_volume(s.vertices, s.faces))


def test_growth_cap_has_a_floor_for_small_meshes():
    from meshlab_smooth.tet.improve.pipeline import GROWTH_FLOOR, growth_cap

    assert growth_cap(100_000, 2.0) == 200_000
    assert growth_cap(249, 2.0) == 249 + GROWTH_FLOOR
    assert growth_cap(249, 2.0, growth_floor=0) == 498


def test_a_small_box_grows_past_twice_its_tets_and_its_stuck_tets_get_a_local_round():
    from meshlab_smooth.tet.improve.pipeline import GROWTH_FLOOR, GROWTH_PER_OPERATION, improve_work_mesh

    tet = _flat_box()
    out, st = improve_tet_mesh(tet, time_limit=float("inf"))
    check_invariants(tet, out)
    # at the 2x cap this box ended at 0.109 (its frozen-boundary bound is 0.179)
    assert st["final_min_quality"] > 0.15
    assert st["local_rounds"] > 0
    assert 2 * tet.n_tets < out.n_tets <= tet.n_tets + GROWTH_FLOOR + 2 * GROWTH_PER_OPERATION
    wm = WorkMesh(tet, spare=0.5)
    st_capped = improve_work_mesh(wm, time_limit=float("inf"), growth_floor=0)
    assert wm.n_tets <= 2 * tet.n_tets + 2 * GROWTH_PER_OPERATION
    assert st_capped["final_min_quality"] < st["final_min_quality"]


def test_fixed_vertex_phase_runs_first_and_progress_names_the_stage(capsys):
    _, st = improve_tet_mesh(_thin_capsule(), max_rounds=2, verbose=True, time_limit=float("inf"))
    lines = capsys.readouterr().out.strip().splitlines()
    assert lines and all("bad tets left" in ln and " of " in ln for ln in lines)
    phases = [ln.split("(")[1].split(",")[0] for ln in lines]
    assert phases[0] == "vertices fixed" and phases[-1] == "node operators"
    assert phases == sorted(phases, key=lambda p: p != "vertices fixed")  # one switch, never back
    assert st["fixed_phase_min_quality"] >= st["initial_min_quality"]
    assert st["final_min_quality"] >= st["fixed_phase_min_quality"]


def test_a_higher_quality_target_goes_further(ball):
    """``threshold`` is the quality the run works up to: 0.5 stops about there, 0.6 goes on (with no
    time limit), multi-face removal taking part in both."""
    out5, st5 = improve_tet_mesh(ball, time_limit=float("inf"))
    out6, st6 = improve_tet_mesh(ball, threshold=0.6, time_limit=float("inf"))
    check_invariants(ball, out6)
    assert st5["final_min_quality"] >= 0.5 and not st5["timed_out"]
    assert st6["final_min_quality"] > st5["final_min_quality"] + 0.05
    assert st5["face_removals"] > 0 and st6["face_removals"] > 0
