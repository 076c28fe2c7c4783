"""SurfaceMesh adjacency, geometry, validation, conversion and file I/O."""

import gc
import warnings

import numpy as np
import pymeshlab
import pytest
import trimesh
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from meshlab_smooth.errors import MeshInputError
from meshlab_smooth.io.surface import load_surface, save_surface
from meshlab_smooth.surface import (
    SurfaceMesh,
    from_pymeshlab,
    from_trimesh,
    merge_close_vertices,
    to_pymeshlab,
    to_trimesh,
)

# ---------------------------------------------------------------- small meshes
TET_V = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1.0]])
TET_F = np.array([[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]])  # outward normals
SQUARE_V = np.array([[0, 0], [1, 0], [1, 1], [0, 1.0]])
SQUARE_F = np.array([[0, 1, 2], [0, 2, 3]])
BOOK_V = np.array([[0, 0, 0], [1, 0, 0], [0.5, 1, 0], [0.5, -1, 0], [0.5, 0, 1.0]])
BOOK_F = np.array([[0, 1, 2], [1, 0, 3], [0, 1, 4]])
BOWTIE_V = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [-1, 0, 0], [-1, -1, 0.0]])
BOWTIE_F = np.array([[0, 1, 2], [0, 3, 4]])


def tet():
    return SurfaceMesh(TET_V, TET_F)


def edge_set(E):
    return {tuple(sorted(map(int, e))) for e in E}


def check_neighbors_symmetric(m: SurfaceMesh):
    """Every neighbour link is mirrored by the neighbour across the same edge."""
    for f in range(m.n_faces):
        for i in range(3):
            g = m.face_neighbors[f, i]
            if g < 0:
                continue
            e = m.face_edges[f, i]
            j = int(np.flatnonzero(m.face_edges[g] == e)[0])
            assert m.face_neighbors[g, j] == f


# ------------------------------------------------------------------- adjacency
def test_tetrahedron_adjacency():
    m = tet()
    assert m.edges.shape == (6, 2)
    assert np.all(m.edges[:, 0] < m.edges[:, 1])
    assert edge_set(m.edges) == {(a, b) for a in range(4) for b in range(a + 1, 4)}
    # face_edges[f, i] is the edge (f[i], f[i+1])
    for f in range(4):
        for i in range(3):
            a, b = TET_F[f, i], TET_F[f, (i + 1) % 3]
            assert tuple(m.edges[m.face_edges[f, i]]) == (min(a, b), max(a, b))
    assert np.all(m.edge_face_count == 2)
    assert np.all(m.face_neighbors >= 0)
    assert np.all(m.face_neighbors != np.arange(4)[:, None])
    check_neighbors_symmetric(m)
    for v in range(4):
        assert set(m.vertex_faces.row(v)) == {f for f in range(4) if v in TET_F[f]}
        assert set(m.vertex_neighbors.row(v)) == set(range(4)) - {v}
    assert np.all(m.vertex_valence == 3)
    assert not m.boundary_edges.any() and not m.boundary_vertices.any()
    assert m.boundary_loops == []
    assert m.is_manifold and m.is_consistently_oriented
    assert m.euler_characteristic == 2
    assert m.n_components == 1
    # edge_faces CSR agrees with face_edges
    indptr, ef = m.edge_faces
    for e in range(6):
        assert set(ef[indptr[e] : indptr[e + 1]]) == set(np.flatnonzero((m.face_edges == e).any(axis=1)))


def test_square_boundary_loop_and_2d_padding():
    m = SurfaceMesh(SQUARE_V, SQUARE_F)
    assert m.vertices.shape == (4, 3) and np.all(m.vertices[:, 2] == 0)
    assert len(m.edges) == 5
    assert m.boundary_edges.sum() == 4
    assert m.boundary_vertices.all()
    diag = m.edges.tolist().index([0, 2])
    assert not m.boundary_edges[diag]
    assert m.face_neighbors[0].tolist() == [-1, -1, 1]
    assert m.face_neighbors[1].tolist() == [0, -1, -1]
    (loop,) = m.boundary_loops
    # counter-clockwise faces: the loop follows 0 -> 1 -> 2 -> 3 (cyclically)
    k = int(np.flatnonzero(loop == 0)[0])
    assert np.roll(loop, -k).tolist() == [0, 1, 2, 3]
    assert m.euler_characteristic == 1
    assert m.vertex_valence.tolist() == [3, 2, 3, 2]


def test_book_nonmanifold_edge():
    m = SurfaceMesh(BOOK_V, BOOK_F)
    e01 = m.edges.tolist().index([0, 1])
    assert m.nonmanifold_edges.tolist() == [e01]
    assert m.edge_face_count[e01] == 3
    assert set(m.edge_faces.row(e01)) == {0, 1, 2}
    # no neighbour across a non-manifold edge
    for f in range(3):
        i = int(np.flatnonzero(m.face_edges[f] == e01)[0])
        assert m.face_neighbors[f, i] == -1
    assert m.nonmanifold_vertices.size == 0  # the book's faces form one fan around 0 and 1
    assert not m.is_manifold
    m.validate()  # fine unless manifoldness is required
    with pytest.raises(MeshInputError, match=r"non-manifold: 1 edges .*0-1"):
        m.validate(require_manifold=True, name="book")


def test_bowtie_nonmanifold_vertex():
    m = SurfaceMesh(BOWTIE_V, BOWTIE_F)
    assert m.nonmanifold_edges.size == 0
    assert m.nonmanifold_vertices.tolist() == [0]
    assert not m.is_manifold
    assert m.n_components == 2
    assert [c.tolist() for c in m.connected_components] == [[0], [1]]
    assert m.face_components.tolist() == [0, 1]
    loops = m.boundary_loops
    assert sorted(len(lp) for lp in loops) == [3, 3]
    with pytest.raises(MeshInputError, match=r"bowtie: non-manifold: 1 vertices .*first vertex ids: 0"):
        m.validate(require_manifold=True, name="bowtie")


def test_fan_around_vertex_is_manifold():
    # a closed fan of 6 triangles around vertex 0 plus a bowtie-free boundary
    ang = np.linspace(0, 2 * np.pi, 7)[:-1]
    V = np.vstack([[0, 0, 0], np.c_[np.cos(ang), np.sin(ang), np.zeros(6)]])
    F = np.array([[0, 1 + i, 1 + (i + 1) % 6] for i in range(6)])
    m = SurfaceMesh(V, F)
    assert m.is_manifold and m.is_consistently_oriented
    assert m.vertex_valence[0] == 6
    assert len(m.boundary_loops) == 1 and len(m.boundary_loops[0]) == 6
    assert not m.boundary_vertices[0]


def test_orientation_consistency():
    V = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, -1, 0.0]])
    good = SurfaceMesh(V, [[0, 1, 2], [1, 0, 3]])
    bad = SurfaceMesh(V, [[0, 1, 2], [0, 1, 3]])
    assert good.is_consistently_oriented
    assert not bad.is_consistently_oriented
    assert good.diagnose()["consistently_oriented"] is True
    assert bad.diagnose()["consistently_oriented"] is False
    t = tet()
    flipped = SurfaceMesh(TET_V, np.vstack([TET_F[:3], TET_F[3, ::-1]]))
    assert t.is_consistently_oriented and not flipped.is_consistently_oriented


def test_cache_invalidation_and_sharing():
    m = SurfaceMesh(SQUARE_V, SQUARE_F)
    e_before = m.edges
    assert m.edges is e_before  # cached
    with pytest.raises(ValueError):
        m.edges[0, 0] = 5  # cached arrays are read-only (they may be shared)
    # moving vertices keeps the cache but geometry follows
    area0 = m.face_areas.sum()
    m.vertices[:, 0] *= 2.0
    assert m.edges is e_before
    assert np.isclose(m.face_areas.sum(), 2 * area0)
    # with_vertices shares the cache, keeps attributes
    m.set_vertex_attribute("scalar", np.arange(4.0))
    nb = m.face_neighbors
    m2 = m.with_vertices(m.vertices + 1.0)
    assert m2.edges is m.edges and m2.face_neighbors is nb
    assert np.array_equal(m2.vertex_attributes["scalar"], np.arange(4.0))
    assert np.allclose(m2.vertices, m.vertices + 1.0)
    # flip the diagonal in place: 0-2 becomes 1-3
    m.faces[:] = [[0, 1, 3], [1, 2, 3]]
    m.topology_changed()
    assert edge_set(m.edges) == {(0, 1), (1, 2), (2, 3), (0, 3), (1, 3)}
    assert edge_set(m2.edges) == {(0, 1), (1, 2), (2, 3), (0, 3), (0, 2)}  # m2 unaffected
    # assigning faces invalidates automatically; a new face count drops face attributes
    m.set_face_attribute("scalar", np.array([1.0, 2.0]))
    m.faces = [[0, 1, 2]]
    assert len(m.edges) == 3 and m.face_attributes == {}
    c = m2.copy()
    c.vertices[0] = 99.0
    assert not np.any(m2.vertices == 99.0)
    with pytest.raises(MeshInputError):
        m2.with_vertices(np.zeros((3, 3)))
    with pytest.raises(MeshInputError):
        m2.vertices = np.zeros((5, 3))


def test_geometry():
    m = tet()
    assert np.allclose(m.face_areas, [0.5, 0.5, np.sqrt(3) / 2, 0.5])
    centroid = TET_V.mean(axis=0)
    fc = TET_V[TET_F].mean(axis=1)
    assert np.all(np.einsum("ij,ij->i", m.face_normals, fc - centroid) > 0)  # outward
    assert np.allclose(np.linalg.norm(m.face_normals, axis=1), 1)
    vn = m.vertex_normals
    assert np.allclose(vn[0], -np.ones(3) / np.sqrt(3))  # symmetric corner at the origin
    assert np.isclose(m.bounding_box_diagonal, np.sqrt(3))
    assert np.isclose(m.mean_edge_length, (3 + 3 * np.sqrt(2)) / 6)
    # zero-area face: zero normal, no warning
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        z = SurfaceMesh([[0, 0, 0], [1, 0, 0], [2, 0, 0]], [[0, 1, 2]])
        assert np.all(z.face_normals == 0) and np.all(z.vertex_normals == 0)
        assert z.diagnose()["degenerate_faces"] == 1


def test_planar_frame():
    m = SurfaceMesh(SQUARE_V, SQUARE_F)
    origin, normal, u, v = m.planar_frame()
    assert np.allclose(origin, 0) and np.allclose(normal, [0, 0, 1])
    assert np.allclose(u, [1, 0, 0]) and np.allclose(v, [0, 1, 0])
    cw = SurfaceMesh(SQUARE_V, SQUARE_F[:, ::-1])
    _, n2, u2, v2 = cw.planar_frame()
    assert np.allclose(n2, [0, 0, -1]) and np.allclose(np.cross(u2, v2), n2)
    # a tilted plane with rounding noise is planar; its 2D coordinates keep lengths
    rng = np.random.default_rng(0)
    R, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    P = m.vertices @ R.T + [3.0, -2.0, 5.0]
    tilted = SurfaceMesh(P, SQUARE_F)
    frame = tilted.planar_frame()
    assert frame is not None and tilted.is_planar
    o, n, uu, vv = frame
    assert np.isclose(abs(n @ R[:, 2]), 1)
    uv = (P - o) @ np.stack([uu, vv], axis=1)
    assert np.allclose(np.linalg.norm(uv[0] - uv[2]), np.sqrt(2))
    assert np.allclose((P - o) @ n, 0, atol=1e-12)
    assert tet().planar_frame() is None and not tet().is_planar
    bump = SurfaceMesh(np.c_[SQUARE_V, [0, 0, 1e-6, 0]], SQUARE_F)
    assert bump.planar_frame() is None
    assert bump.planar_frame(tol=1e-5) is not None


# ------------------------------------------------------------------ validation
@pytest.mark.parametrize(
    "V, F, pattern",
    [
        (np.zeros((0, 3)), np.zeros((0, 3), int), r"empty mesh \(0 vertices, 0 faces\)"),
        (TET_V, np.zeros((0, 3), int), r"empty mesh \(4 vertices, 0 faces\)"),
        (np.array([[0, 0, 0], [1, np.nan, 0], [0, 1, 0], [np.inf, 0, 0]]), TET_F, r"2 vertices .*NaN.*ids: 1, 3"),
        (TET_V, np.array([[0, 1, 2], [0, 1, 4], [-1, 0, 1]]), r"2 faces .*outside 0..3.*ids: 1, 2"),
        (TET_V, np.array([[0, 1, 2], [0, 0, 3]]), r"1 faces repeat a vertex index.*ids: 1"),
    ],
)
def test_validate_errors(V, F, pattern):
    with pytest.raises(MeshInputError, match=pattern):
        SurfaceMesh(V, F).validate(name="m")


def test_constructor_shape_errors():
    with pytest.raises(MeshInputError, match="vertices"):
        SurfaceMesh(np.zeros((3, 4)), [[0, 1, 2]])
    with pytest.raises(MeshInputError, match="faces"):
        SurfaceMesh(TET_V, [[0, 1, 2, 3]])
    with pytest.raises(MeshInputError, match="integer"):
        SurfaceMesh(TET_V, [[0, 1, 2.5]])
    with pytest.raises(MeshInputError, match="vertex attribute 'scalar'"):
        SurfaceMesh(TET_V, TET_F, vertex_attributes={"scalar": np.zeros(3)})
    with pytest.raises(MeshInputError, match="face attribute 'color'"):
        SurfaceMesh(TET_V, TET_F, face_attributes={"color": np.zeros((5, 4))})
    assert tet().validate(require_manifold=True) is not None


def test_diagnose_counts():
    V = np.vstack([TET_V, TET_V[:1], [[5, 5, 5]]])  # duplicate of vertex 0, unreferenced vertex 5
    F = np.vstack([TET_F, TET_F[:1, ::-1], [[0, 1, 0]]])
    d = SurfaceMesh(V, F).diagnose()
    assert d["vertices"] == 6 and d["faces"] == 6
    assert d["duplicate_vertices"] == 1
    assert d["unreferenced_vertices"] == 2  # the duplicate and the far vertex
    assert d["duplicate_faces"] == 1
    assert d["repeated_index_faces"] == 1 and d["degenerate_faces"] == 1
    assert d["nonmanifold_edges"] == 3  # the doubled face's edges have 3 faces
    oor = SurfaceMesh(TET_V, [[0, 1, 7]]).diagnose()
    assert oor["out_of_range_faces"] == 1 and oor["edges"] is None


# ------------------------------------------------------------ real meshes
def test_real_mesh_topology(shared_meshes):
    surf = shared_meshes / "surface"
    hand = load_surface(surf / "hand_lowres.obj")
    assert len(hand.boundary_loops) == 1
    (loop,) = hand.boundary_loops
    assert len(loop) == hand.boundary_edges.sum()
    pairs = edge_set(np.c_[loop, np.roll(loop, -1)])
    assert pairs == edge_set(hand.edges[hand.boundary_edges])
    assert hand.is_manifold and hand.euler_characteristic == 1
    # genus from Euler's formula: spot 0, bob 1, featuretype 9 (after merging its STL soup)
    assert load_surface(surf / "spot.obj").euler_characteristic == 2
    assert load_surface(surf / "bob.obj").euler_characteristic == 0
    ft = load_surface(surf / "featuretype.stl")
    assert (ft.n_vertices, ft.n_faces) == (1722, 3476)
    assert ft.euler_characteristic == 2 - 2 * 9 and ft.is_manifold and ft.is_consistently_oriented
    # many loops: count = components of the boundary-edge graph (independent)
    ph = load_surface(surf / "plane_holes.obj")
    be = ph.edges[ph.boundary_edges]
    g = coo_matrix((np.ones(len(be)), (be[:, 0], be[:, 1])), shape=(ph.n_vertices,) * 2)
    ncomp, lab = connected_components(g, directed=False)
    nloops = len(np.unique(lab[be[:, 0]]))
    assert len(ph.boundary_loops) == nloops > 10
    assert sum(len(lp) for lp in ph.boundary_loops) == len(be)


def test_adjacency_matches_trimesh(shared_meshes):
    s = load_surface(shared_meshes / "surface" / "spot.obj")
    tm = trimesh.Trimesh(s.vertices, s.faces, process=False)
    assert edge_set(s.edges) == edge_set(tm.edges_unique)
    adj = {tuple(sorted(p)) for p in tm.face_adjacency.tolist()}
    ours = {tuple(sorted((f, int(g)))) for f, row in enumerate(s.face_neighbors) for g in row if g >= 0}
    assert ours == adj
    for v in (0, 100, 2000):
        assert set(s.vertex_neighbors.row(v)) == set(tm.vertex_neighbors[v])
    assert np.allclose(s.face_areas, tm.area_faces)
    # area-weighted vertex normals, recomputed from trimesh's face normals and areas
    acc = np.zeros((s.n_vertices, 3))
    np.add.at(acc, tm.faces.ravel(), np.repeat(tm.face_normals * tm.area_faces[:, None], 3, axis=0))
    assert np.allclose(s.vertex_normals, acc / np.linalg.norm(acc, axis=1, keepdims=True))
    check_neighbors_symmetric(s)


def test_nonmanifold_real_mesh(shared_meshes):
    path = shared_meshes / "bad" / "cycloidal_nonmanifold.ply"
    s = load_surface(path)
    assert s.nonmanifold_edges.size == 242
    # pymeshlab's own selection of non-manifold vertices agrees
    ms = pymeshlab.MeshSet()
    ms.load_new_mesh(str(path))
    ms.compute_selection_by_non_manifold_per_vertex()
    assert s.nonmanifold_vertices.size == ms.current_mesh().selected_vertex_number()
    with pytest.raises(MeshInputError, match=r"cycloidal_nonmanifold.ply: non-manifold: 242 edges"):
        s.validate(require_manifold=True, name=path.name)
    d = s.diagnose()
    assert d["nonmanifold_edges"] == 242


def test_bad_real_meshes(shared_meshes):
    soup = load_surface(shared_meshes / "bad" / "soup.stl")
    assert soup.n_faces == 100 and soup.n_components == 100
    assert len(soup.boundary_loops) == 100
    wall = shared_meshes / "bad" / "wallhole_degenerate.obj"
    tm = trimesh.load(str(wall), process=False, force="mesh")
    s = from_trimesh(tm)
    assert s.diagnose()["degenerate_faces"] == int((tm.area_faces < 1e-12).sum()) > 0


# ------------------------------------------------------------------ conversion
def _attr_mesh():
    rng = np.random.default_rng(1)
    V = rng.random((5, 3))
    F = np.array([[0, 1, 2], [0, 2, 3], [0, 3, 4]])
    va = {
        "color": rng.integers(0, 256, (5, 4)) / 255.0,  # pymeshlab stores 8-bit colours
        "scalar": rng.random(5),
        "texcoord": rng.random((5, 2)),
    }
    fa = {"color": rng.integers(0, 256, (3, 4)) / 255.0, "scalar": rng.random(3), "wedge_texcoord": rng.random((3, 3, 2))}
    return SurfaceMesh(V, F, va, fa)


def test_pymeshlab_round_trip():
    s = _attr_mesh()
    ms = pymeshlab.MeshSet()
    ms.add_mesh(to_pymeshlab(s))
    back = from_pymeshlab(ms.current_mesh())
    del ms
    gc.collect()  # the MeshSet is gone: the copied arrays must survive
    assert np.array_equal(back.vertices, s.vertices)
    assert np.array_equal(back.faces, s.faces) and back.faces.dtype == np.int64
    for k in ("color", "scalar", "texcoord"):
        assert np.allclose(back.vertex_attributes[k], s.vertex_attributes[k], atol=1e-12), k
    for k in ("color", "scalar", "wedge_texcoord"):
        assert np.allclose(back.face_attributes[k], s.face_attributes[k], atol=1e-12), k
    # and again through pymeshlab
    again = to_pymeshlab(back)
    assert np.array_equal(again.vertex_matrix(), s.vertices)
    assert np.allclose(again.vertex_color_matrix(), s.vertex_attributes["color"])


def test_from_pymeshlab_real(shared_meshes):
    ms = pymeshlab.MeshSet()
    ms.load_new_mesh(str(shared_meshes / "surface" / "spot.obj"))
    ref = ms.current_mesh()
    V, F = ref.vertex_matrix().copy(), ref.face_matrix().copy()
    s = from_pymeshlab(ref)
    del ms, ref
    gc.collect()
    assert np.array_equal(s.vertices, V) and np.array_equal(s.faces, F)
    assert s.face_attributes["wedge_texcoord"].shape == (s.n_faces, 3, 2)


def test_trimesh_round_trip():
    s = _attr_mesh()
    back = from_trimesh(to_trimesh(s))
    assert np.array_equal(back.vertices, s.vertices) and np.array_equal(back.faces, s.faces)
    assert np.allclose(back.vertex_attributes["color"], s.vertex_attributes["color"])


# ---------------------------------------------------------------------- files
def test_load_errors(tmp_path):
    with pytest.raises(MeshInputError, match="file not found"):
        load_surface(tmp_path / "missing.obj")
    (tmp_path / "x.foo").write_text("v 0 0 0\n")
    with pytest.raises(MeshInputError, match=r"unknown mesh file extension '.foo'"):
        load_surface(tmp_path / "x.foo")
    with pytest.raises(MeshInputError, match="directory"):
        load_surface(tmp_path)
    (tmp_path / "corrupt.ply").write_bytes(b"\x00\x01garbage")
    with pytest.raises(MeshInputError, match=r"corrupt.ply: cannot read"):
        load_surface(tmp_path / "corrupt.ply")
    (tmp_path / "points.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\n")
    with pytest.raises(MeshInputError, match=r"points.obj: empty mesh \(3 vertices, 0 faces\)"):
        load_surface(tmp_path / "points.obj")
    (tmp_path / "empty.off").write_text("")
    with pytest.raises(MeshInputError, match="empty file"):
        load_surface(tmp_path / "empty.off")
    (tmp_path / "nan.obj").write_text("v 0 0 0\nv 1 0 0\nv nan 1 0\nv 0 0 1\nf 1 2 3\nf 1 2 4\n")
    with pytest.raises(MeshInputError, match=r"nan.obj: line 3 has a non-finite number"):
        load_surface(tmp_path / "nan.obj")


def test_save_load_round_trip(tmp_path):
    s = tet()
    s.set_vertex_attribute("scalar", np.array([0.5, 1.5, 2.5, 3.5]))
    p = save_surface(s, tmp_path / "t.ply")
    back = load_surface(p)
    assert np.allclose(back.vertices, s.vertices) and np.array_equal(back.faces, s.faces)
    assert np.allclose(back.vertex_attributes["scalar"], s.vertex_attributes["scalar"])
    assert "color" not in back.vertex_attributes  # not invented on save
    with pytest.raises(MeshInputError, match="overwrite=False"):
        save_surface(s, p, overwrite=False)
    with pytest.raises(MeshInputError, match="does not exist"):
        save_surface(s, tmp_path / "nope" / "t.ply")
    with pytest.raises(MeshInputError, match="cannot write files with extension ..xyz1."):
        save_surface(s, tmp_path / "t.xyz1")
    # STL is a triangle soup on disk: loading merges the corners again
    stl = save_surface(s, tmp_path / "t.stl")
    assert load_surface(stl).n_vertices == 4


def test_merge_close_vertices():
    soup_V = TET_V[TET_F].reshape(-1, 3)
    soup_F = np.arange(12).reshape(4, 3)
    soup = SurfaceMesh(soup_V + 1e-12 * np.arange(12)[:, None], soup_F)
    merged = merge_close_vertices(soup)
    assert merged.n_vertices == 4 and merged.is_manifold and merged.euler_characteristic == 2
    assert merge_close_vertices(soup, rel_tol=0.0).n_vertices == 12  # not exactly equal
    exact = merge_close_vertices(SurfaceMesh(soup_V, soup_F), rel_tol=0.0)
    assert exact.n_vertices == 4
    # collapsing a short edge removes the faces it degenerates
    V = np.vstack([SQUARE_V, [[1, 1e-12]]])
    sq = SurfaceMesh(V, [[0, 1, 4], [0, 4, 2], [0, 2, 3]], face_attributes={"scalar": np.array([1.0, 2.0, 3.0])})
    m = merge_close_vertices(sq)
    assert m.n_vertices == 4 and m.n_faces == 2
    assert m.face_attributes["scalar"].tolist() == [2.0, 3.0]
