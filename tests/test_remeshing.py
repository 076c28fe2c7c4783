"""Quality remeshing: CAD-like slivers removed, features and boundaries exact, topology and distance kept."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from meshlab_smooth import MeshSet
from meshlab_smooth.errors import FilterError, MeshInputError
from meshlab_smooth.quality.triangle import triangle_quality
from meshlab_smooth.remeshing import remesh_surface
from meshlab_smooth.samples import square_delaunay
from meshlab_smooth.surface import SurfaceMesh
from meshlab_smooth.surface.features import vertex_constraints
from meshlab_smooth.surface.projection import InputSurface
from meshlab_smooth.surface.topology import Topology


def _cylinder(sections=48):
    """A CAD-style cylinder: fan caps and one quad per side strip (needles of about 1.9 deg)."""
    c = trimesh.creation.cylinder(0.5, 2.0, sections=sections)
    return SurfaceMesh(np.asarray(c.vertices, float), np.asarray(c.faces, np.int64))


def _euler(s):
    return s.n_vertices - s.edges.shape[0] + s.n_faces


@pytest.fixture(scope="module")
def cylinder():
    s = _cylinder()
    out, stats = remesh_surface(s)
    return s, out, stats


def test_cylinder_slivers_are_gone(cylinder):
    s, out, stats = cylinder
    q0 = triangle_quality(s.vertices, s.faces, "min_angle")
    q = triangle_quality(out.vertices, out.faces, "min_angle")
    assert q0.min() < 3.0
    assert q.min() >= 20.0 and np.percentile(q, 1) >= 25.0
    # as many faces as the sizes ask for (the curvature of r = 0.5 at 2e-4 of the diagonal), not more
    assert stats["faces"] == out.n_faces and out.n_faces <= 1.5 * stats["expected_faces"]


def test_cylinder_topology_orientation_and_distance(cylinder):
    s, out, _ = cylinder
    Topology(out.faces, out.n_vertices).check()  # manifold and consistently oriented
    assert _euler(out) == _euler(s) == 2 and len(out.boundary_loops) == 0
    # outward normals still point outward: the signed volume keeps its sign
    vol = lambda m: np.einsum("ij,ij->i", m.vertices[m.faces[:, 0]],  # noqa: E731
                              np.cross(m.vertices[m.faces[:, 1]], m.vertices[m.faces[:, 2]])).sum() / 6
    assert vol(out) > 0 and vol(s) > 0
    D = s.bounding_box_diagonal
    assert InputSurface(s.vertices, s.faces).distances(out.vertices).max() <= 1e-12 * D
    assert InputSurface(out.vertices, out.faces).distances(s.vertices).max() <= 1e-3 * D


def test_cylinder_rims_stay_exactly_on_the_input_rims(cylinder):
    s, out, _ = cylinder
    rims_in = vertex_constraints(s, feature_angle=60.0).curve_edges
    rims_out = vertex_constraints(out, feature_angle=60.0).curve_edges
    assert len(rims_out) >= len(rims_in) // 2
    pts = out.vertices[np.unique(rims_out)]
    curve = InputSurface(s.vertices, s.faces, rims_in)
    _, _, d = curve.project_curve(pts, _nearest_segments(s.vertices, rims_in, pts))
    assert d.max() <= 1e-12 * s.bounding_box_diagonal  # on the input's polyline, not just near it
    # and every input rim vertex turned corner is still there: a 48-gon turns 7.5 deg per vertex,
    # under the 30 deg corner angle, so none is a corner and rim vertices may go; the rims keep
    # their height and radius
    assert np.allclose(np.abs(pts[:, 2]), 1.0)


def _nearest_segments(V, S, P):
    mid = 0.5 * (V[S[:, 0]] + V[S[:, 1]])
    return np.argmin(np.linalg.norm(P[:, None, :] - mid[None, :, :], axis=2), axis=1)


def test_a_cone_tip_stays_where_it_is():
    c = trimesh.creation.cone(radius=1.0, height=2.0, sections=40)
    s = SurfaceMesh(np.asarray(c.vertices, float), np.asarray(c.faces, np.int64))
    tip = s.vertices[np.argmax(s.vertices[:, 2])]
    out, _ = remesh_surface(s)
    # the tip was a free vertex and moved by 6e-4 of the diagonal; as a corner it stays exactly
    assert np.linalg.norm(out.vertices - tip, axis=1).min() == 0.0


@pytest.mark.parametrize("plate", [
    dict(),  # 3 thick, a hole of radius 2 with 128 rim segments: its rim vertices slide
    dict(thickness=12.7, radius=3.0, segments=32, counterbore=(5.0, 6.35)),  # fixed rims
], ids=["fine-hole", "counterbore"])
def test_thin_cad_plate_with_a_small_hole(plate):
    # sizes follow the gap between the rims (the plate's thickness) and the spacing the curve
    # tolerance keeps on a finely tessellated rim (coarser faces beside it left spikes: p1 24 deg)
    from meshlab_smooth.samples.generators import plate_with_hole
    from meshlab_smooth.surface.features import edge_dihedral_angles

    s = plate_with_hole(**plate)
    out, stats = remesh_surface(s)
    q = triangle_quality(out.vertices, out.faces, "min_angle")
    assert q.min() >= 25.0 and np.percentile(q, 1) >= 30.0
    assert stats["folded_faces"] == [0, 0]  # the counterbore's floor is not a fold
    diag = s.bounding_box_diagonal
    assert _euler(out) == _euler(s) == 0  # genus 1
    tm = trimesh.Trimesh(out.vertices, out.faces, process=False)
    vol = trimesh.Trimesh(s.vertices, s.faces, process=False).volume
    assert tm.is_winding_consistent and abs(tm.volume - vol) <= 1e-3 * vol
    # every point of the input's sharp edges stays on the result (within 1e-4 of the diagonal)
    sharp = edge_dihedral_angles(s) > 60.0
    E = s.edges[sharp]
    t = np.linspace(0.0, 1.0, 11)[None, :, None]
    P = (s.vertices[E[:, 0], None, :] * (1 - t) + s.vertices[E[:, 1], None, :] * t).reshape(-1, 3)
    assert InputSurface(out.vertices, out.faces).distances(P).max() <= 1e-4 * diag
    # the faces the sizes ask for, not millions
    assert out.n_faces <= 3 * stats["expected_faces"]


def test_planar_square_stays_planar_with_its_boundary():
    s = square_delaunay(n_interior=60, n_per_side=6)
    out, _ = remesh_surface(s)
    assert np.all(out.vertices[:, 2] == 0.0)
    q = triangle_quality(out.vertices, out.faces, "min_angle")
    assert q.min() >= 30.0
    # boundary vertices on the unit square's sides, its four corners kept
    b = out.vertices[out.boundary_vertices]
    on_side = np.isclose(b[:, 0], 0) | np.isclose(b[:, 0], 1) | np.isclose(b[:, 1], 0) | np.isclose(b[:, 1], 1)
    assert on_side.all()
    for corner in ([0, 0], [1, 0], [1, 1], [0, 1]):
        assert np.any(np.all(np.isclose(out.vertices[:, :2], corner), axis=1))
    assert len(out.boundary_loops) == 1 and _euler(out) == 1


@pytest.mark.parametrize("n_interior, length", [(2000, 0.1), (5000, 0.08)])
def test_a_fine_mesh_coarsens_to_its_target_length(n_interior, length):
    # random points of a unit square, remeshed at 5-8x their spacing: nearly every vertex goes by
    # collapses of two free ends; where neither end may stay (an edge too long at the far side)
    # they meet halfway. With kept ends only: 1.25x and 1.27x the faces the length asks for, and
    # 31.7 / 28.2 deg; meeting halfway: 1.06x and 1.01x, 41.3 / 40.2 deg
    s = square_delaunay(n_interior=n_interior, n_per_side=40, seed=1)
    out, stats = remesh_surface(s, target_length=length)
    assert out.n_faces <= 1.15 * stats["expected_faces"]
    assert triangle_quality(out.vertices, out.faces, "min_angle").min() >= 35.0
    assert np.all(out.vertices[:, 2] == 0.0) and len(out.boundary_loops) == 1


def test_attributes_follow_the_input():
    s = _cylinder(24)
    color = np.tile([0.2, 0.4, 0.6, 1.0], (s.n_faces, 1))
    color[s.face_normals[:, 2] > 0.9] = [1.0, 0.0, 0.0, 1.0]  # the top cap red
    s.set_face_attribute("color", color)
    out, stats = remesh_surface(s, iterations=3)
    red = np.all(out.face_attributes["color"] == [1.0, 0.0, 0.0, 1.0], axis=1)
    n = out.face_normals
    assert np.all(n[red, 2] > 0.99) and np.all(n[~red, 2] < 0.99)
    assert stats["face_origin"].shape == (out.n_faces,)


def test_bad_input_and_parameters():
    V = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1], [0, -1, 0.0]])
    F = np.array([[0, 1, 2], [0, 1, 3], [0, 1, 4]])  # edge 0-1 in three faces
    with pytest.raises((FilterError, MeshInputError), match="manifold"):
        remesh_surface(SurfaceMesh(V, F))
    s = _cylinder(12)
    with pytest.raises(FilterError, match="target_length"):
        remesh_surface(s, target_length=-1.0)
    with pytest.raises(FilterError, match="min_length"):
        remesh_surface(s, min_length=1.0, max_length=0.1)
    # a length in the wrong unit: refused at once, not a run that fills the memory
    with pytest.raises(FilterError, match="asks for about .* faces, more than max_faces"):
        remesh_surface(s, target_length=1e-9)
    with pytest.raises(FilterError, match="min_length .* asks for about"):
        remesh_surface(s, min_length=1e-9, max_length=1e-9)
    # a tiny min_length alone only lowers the floor of the adaptive sizes: it runs, within memory
    out, stats = remesh_surface(s, min_length=1e-12, iterations=1)
    assert stats["faces"] < 100 * s.n_faces
    zero = SurfaceMesh(np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0.0]]), np.array([[0, 1, 2]]))
    with pytest.raises(MeshInputError, match="zero-area"):
        remesh_surface(zero)
    # a third of a sphere's faces listed the other way round: an IndexError from deep inside before
    sphere = trimesh.creation.icosphere(3)
    F = np.array(sphere.faces)
    F[::3] = F[::3, ::-1]
    with pytest.raises(FilterError, match="consistently oriented"):
        remesh_surface(SurfaceMesh(np.array(sphere.vertices), F))


def test_filter_rebuilds_only_the_current_layer_and_replays(tmp_path):
    ms = MeshSet()
    ms.create_sphere(subdiv=2)  # layer 0 stays as it is
    before = ms.current_mesh().vertex_matrix().copy()
    ms.add_surface(_cylinder(), "cylinder")
    ms.clear_filter_script()
    r = ms.meshing_quality_remeshing()
    assert r["before_min_angle"] < 3.0 and r["after_min_angle"] >= 20.0
    assert ms.current_mesh().face_number() == r["faces"]
    np.testing.assert_array_equal(ms.mesh(0).vertex_matrix(), before)
    script = tmp_path / "remesh.mlx"
    ms.save_filter_script(script)
    assert "Quality Remeshing" in script.read_text()
    replay = MeshSet()
    replay.add_surface(_cylinder(), "cylinder")
    replay.load_filter_script(script)
    replay.apply_filter_script()
    np.testing.assert_allclose(replay.current_mesh().vertex_matrix(), ms.current_mesh().vertex_matrix())


def test_failing_filter_leaves_the_layer_as_it_was():
    ms = MeshSet()
    V = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1], [0, -1, 0.0]])
    F = np.array([[0, 1, 2], [0, 1, 3], [0, 1, 4]])
    ms.add_surface(SurfaceMesh(V, F), "bad")
    with pytest.raises(Exception, match="manifold"):
        ms.meshing_quality_remeshing()
    np.testing.assert_array_equal(ms.current_mesh().face_matrix(), F)


def test_shipped_cad_cleanup_script_on_a_cad_export(tmp_path):
    # a plate-like box written as binary STL (every vertex repeated per face, as CAD exporters
    # do): the script's repair merges them, the remeshing removes the 100-long slivers
    from pathlib import Path

    box = trimesh.creation.box([100.0, 60.0, 8.0])
    path = tmp_path / "plate.stl"
    box.export(path)
    ms = MeshSet()
    ms.load_new_mesh(str(path))
    ms.load_filter_script(str(Path(__file__).resolve().parents[1] / "filters" / "cad_cleanup.mlx"))
    ms.apply_filter_script()
    m = ms.current_mesh()
    V, F = m.vertex_matrix(), m.face_matrix()
    assert triangle_quality(V, F, "min_angle").min() >= 30.0
    assert np.linalg.norm(V[None] - box.vertices[:, None], axis=2).min(axis=1).max() == 0.0  # corners kept
    assert path.read_bytes() == box.export(file_type="stl")  # the input file is not touched


def test_dropped_texture_coordinates_are_said():
    # the pymeshlab wheel's textured bunny: remeshing cannot carry per-wedge coordinates onto new
    # faces; the filter warns (the CLI prints it) and the result names what went
    from pathlib import Path

    import pymeshlab

    bunny = Path(pymeshlab.__file__).parent / "tests" / "sample_meshes" / "bunny10k_textured.obj"
    ms = MeshSet()
    ms.load_new_mesh(str(bunny))
    assert ms.current_mesh().has_wedge_tex_coord()
    with pytest.warns(UserWarning, match="wedge_texcoord dropped"):
        r = ms.meshing_quality_remeshing(iterations=2)
    assert r["dropped"] == "wedge_texcoord" and r["after_min_angle"] > r["before_min_angle"]


def test_folded_input_is_untangled_before_remeshing():
    from meshlab_smooth.samples.generators import tangled_sphere
    from meshlab_smooth.surface.orientation import folded_faces

    s = tangled_sphere(4)
    # the pleats are deeper than the default distance bound (5e-4 of the diagonal): allow 1e-2
    out, stats = remesh_surface(s, max_distance=1e-2 * s.bounding_box_diagonal)
    assert stats["folded_faces"][0] == folded_faces(s.vertices, s.faces).sum() > 150 and stats["folded_faces"][1] == 0
    assert not folded_faces(out.vertices, out.faces).any()
    V, F = out.vertices, out.faces
    C = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
    assert (np.einsum("ij,ij->i", C, V[F].mean(axis=1)) > 0).all()  # every normal points out
    assert triangle_quality(V, F, "min_angle").min() >= 25.0
