"""Volume mesh files through meshio: real files, round trips, mixed cells, bad files."""

import warnings

import meshio
import numpy as np
import pytest
import trimesh

from meshlab_smooth.errors import MeshInputError
from meshlab_smooth.io.volume import DroppedCellsWarning, read_tet_mesh, write_tet_mesh
from meshlab_smooth.tet.generate import generate_tet_mesh
from meshlab_smooth.tet.mesh import TetMesh

TET_P = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1.0], [1, 1, 1.0]])


@pytest.fixture(scope="module")
def ball():
    s = trimesh.creation.icosphere(1)
    m = generate_tet_mesh(s.vertices, s.faces, max_volume=0.02)
    m.cell_data["region"] = (np.arange(m.n_tets) % 3 + 1).astype(np.int64)
    return m


def test_read_medit_elbow(shared_meshes):
    m = read_tet_mesh(shared_meshes / "tet" / "elbow.mesh")
    assert (m.n_points, m.n_tets) == (1823, 8161)
    assert np.all(m.orientation() == 1)
    assert "medit:ref" in m.cell_data and len(m.cell_data["medit:ref"]) == 8161
    assert m.source == shared_meshes / "tet" / "elbow.mesh"
    assert len(m.boundary_faces) > 0 and len(m.interior_vertices) > 0


@pytest.mark.parametrize("name", ["octahedron.node", "octahedron.ele"])
def test_read_tetgen_pair(shared_meshes, name):
    m = read_tet_mesh(shared_meshes / "tet" / name)
    assert (m.n_points, m.n_tets) == (330, 1224)
    assert np.all(m.cell_data["tetgen:ref"] == 100)
    raw = meshio.read(shared_meshes / "tet" / "octahedron.node")
    assert np.array_equal(m.points, raw.points)


ROUND_TRIPS = [
    ("m.mesh", None, "medit:ref"),
    ("m.vtk", None, "region"),
    ("m.vtu", None, "region"),
    ("m22.msh", "gmsh22", "gmsh:physical"),
    ("m41.msh", "gmsh", "region"),
    ("m.node", None, "tetgen:ref"),
    ("m.inp", None, None),
    ("m.vol", None, "netgen:index"),
    ("m.su2", None, None),
    ("m.dat", None, "region"),
    ("m.avs", None, "avsucd:material"),
    ("m.f3grid", None, None),
    ("m.post", None, None),
    ("m.mdpa", None, None),
    ("m.xml", None, None),
]


@pytest.mark.parametrize("name, fmt, region_key", ROUND_TRIPS)
def test_round_trip(ball, tmp_path, name, fmt, region_key):
    quality = np.linspace(0.5, 2.0, ball.n_tets)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        out = write_tet_mesh(tmp_path / name, ball, cell_data={"q": quality}, file_format=fmt)
        back = read_tet_mesh(out)
    assert np.allclose(back.points, ball.points, rtol=1e-12, atol=1e-12)
    assert np.array_equal(back.tets, ball.tets)
    assert back.flipped_tets.size == 0
    if region_key is not None:
        assert np.array_equal(back.cell_data[region_key], ball.cell_data["region"])
    named = name.endswith((".vtk", ".vtu", ".msh", ".dat"))
    if named:
        assert np.allclose(back.cell_data["q"], quality)
    else:  # the arrays the format cannot hold are named in a warning
        msgs = [str(w.message) for w in caught if issubclass(w.category, DroppedCellsWarning)]
        assert any("dropped" in m and "q" in m for m in msgs)


def test_mixed_cells_keep_tets_with_a_warning(tmp_path):
    mesh = meshio.Mesh(
        TET_P,
        [("tetra", np.array([[0, 1, 2, 3], [1, 2, 3, 4]])), ("triangle", np.array([[0, 1, 2], [1, 2, 4]])), ("line", np.array([[0, 1]]))],
        cell_data={"ref": [np.array([7, 8]), np.array([1, 1]), np.array([2])]},
    )
    path = tmp_path / "mixed.vtu"
    meshio.write(path, mesh)
    with pytest.warns(DroppedCellsWarning, match=r"kept 2 tetra cells, dropped 3 other cells \(2 triangle, 1 line\)"):
        m = read_tet_mesh(path)
    assert m.n_tets == 2 and list(m.cell_data["ref"]) == [7, 8]


def test_quadratic_tets_read_as_linear(tmp_path):
    p = np.vstack([TET_P[:4], (TET_P[[0, 1, 2, 0, 0, 1]] + TET_P[[1, 2, 0, 3, 3, 3]][[0, 1, 2, 3, 4, 5]]) / 2])
    cells = [("tetra10", np.array([[0, 1, 2, 3, 4, 5, 6, 7, 8, 9]]))]
    path = tmp_path / "quad.vtu"
    meshio.write(path, meshio.Mesh(p, cells))
    with pytest.warns(UserWarning) as caught:
        m = read_tet_mesh(path)
    text = " | ".join(str(w.message) for w in caught)
    assert "1 quadratic tetra10 cells read as linear" in text and "dropped 6 unreferenced points" in text
    assert m.n_tets == 1 and m.n_points == 4 and list(m.point_map[4:]) == [-1] * 6


def test_inverted_tets_and_stray_points_fixed_with_a_warning(tmp_path):
    path = tmp_path / "inv.vtu"
    p = np.vstack([TET_P, [[7.0, 7, 7]]])
    meshio.write(path, meshio.Mesh(p, [("tetra", np.array([[0, 2, 1, 3], [1, 2, 3, 4]]))]))
    with pytest.warns(UserWarning, match=r"inv.vtu: reordered 1 tets listed in the other vertex order and dropped 1 unreferenced points"):
        m = read_tet_mesh(path)
    assert list(m.flipped_tets) == [0] and m.n_points == 5
    with pytest.raises(MeshInputError, match=r"inv.vtu: 1 tets are inverted .*tet ids 0"):
        read_tet_mesh(path, orient="reject")


def test_file_without_tets(tmp_path):
    path = tmp_path / "surf.vtu"
    meshio.write(path, meshio.Mesh(TET_P, [("triangle", np.array([[0, 1, 2]]))]))
    with pytest.raises(MeshInputError, match=r"surf.vtu: the file contains no tetrahedra \(cells: 1 triangle\)"):
        read_tet_mesh(path)


def test_missing_unknown_and_corrupt_files(tmp_path):
    with pytest.raises(MeshInputError, match=r"nope.mesh: file does not exist"):
        read_tet_mesh(tmp_path / "nope.mesh")
    odd = tmp_path / "mesh.xyz123"
    odd.write_text("1 2 3\n")
    with pytest.raises(MeshInputError, match=r"mesh.xyz123: unknown mesh file extension '.xyz123'; volume formats: .*\.vtu"):
        read_tet_mesh(odd)
    for name, text in [("bad.mesh", "MeshVersionFormatted 1\nDimension 3\nVertices\n5\n1 2\n"), ("bad.vtu", "<VTKFile garbage"),
                       ("bad.msh", "$MeshFormat\n9.9 0 8\n$EndMeshFormat\n"), ("bad.vtk", "\x00\x01\x02garbage")]:
        path = tmp_path / name
        path.write_text(text)
        with pytest.raises(MeshInputError, match=rf"{name}: cannot read the file"):
            read_tet_mesh(path)
    lone = tmp_path / "lone.node"
    lone.write_text("4 3 0 0\n")
    with pytest.raises(MeshInputError, match=r"lone.node: the TetGen pair file .*lone.ele does not exist"):
        read_tet_mesh(lone)


def test_invalid_mesh_in_file_named(tmp_path):
    path = tmp_path / "flat.vtu"
    p = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0.0]])
    meshio.write(path, meshio.Mesh(p, [("tetra", np.array([[0, 1, 2, 3]]))]))
    with pytest.raises(MeshInputError, match=r"flat.vtu: 1 tets have zero volume"):
        read_tet_mesh(path)


def test_never_overwrite_the_input(ball, tmp_path):
    src = write_tet_mesh(tmp_path / "in.vtu", ball)
    m = read_tet_mesh(src)
    before = src.read_bytes()
    with pytest.raises(MeshInputError, match="refusing to overwrite the input file"):
        write_tet_mesh(src, m)
    assert src.read_bytes() == before
    write_tet_mesh(tmp_path / "other.vtu", m)
    write_tet_mesh(src, m, cell_data={"x": np.zeros(m.n_tets)}, overwrite_input=True)
    assert "x" in read_tet_mesh(src).cell_data
    # a TetGen pair counts as one input: writing its .ele is refused too
    node = write_tet_mesh(tmp_path / "pair.node", ball)
    t = read_tet_mesh(node)
    with pytest.raises(MeshInputError, match="refusing"):
        write_tet_mesh(tmp_path / "pair.ele", t)


def test_write_errors(ball, tmp_path):
    with pytest.raises(MeshInputError, match="cannot store tetrahedra"):
        write_tet_mesh(tmp_path / "x.stl", ball)
    with pytest.raises(MeshInputError, match="unknown mesh file extension"):
        write_tet_mesh(tmp_path / "x.qqq", ball)
    with pytest.raises(MeshInputError, match="unknown meshio format 'nope'"):
        write_tet_mesh(tmp_path / "x.vtu", ball, file_format="nope")
    with pytest.raises(MeshInputError, match="does not exist"):
        write_tet_mesh(tmp_path / "no" / "x.vtu", ball)
    with pytest.raises(MeshInputError, match=r"cell data 'q' has \(3,\) values"):
        write_tet_mesh(tmp_path / "x.vtu", ball, cell_data={"q": [1, 2, 3]})
    with pytest.raises(MeshInputError, match="needs a TetMesh"):
        write_tet_mesh(tmp_path / "x.vtu", (ball.points, ball.tets))


def test_gmsh_versions_written(ball, tmp_path):
    write_tet_mesh(tmp_path / "a.msh", ball, file_format="gmsh22")
    write_tet_mesh(tmp_path / "b.msh", ball)  # .msh means Gmsh 4.1
    assert "2.2" in (tmp_path / "a.msh").read_text(errors="ignore").splitlines()[1]
    assert (tmp_path / "b.msh").read_bytes().splitlines()[1].startswith(b"4.1")
    assert isinstance(read_tet_mesh(tmp_path / "b.msh"), TetMesh)
