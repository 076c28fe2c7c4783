"""Per-tet data (region ids, fields) through the tet operations (``tet/improve/regions.py``).

Each operation that replaces tets used to return a mesh without the input's cell data: a
Medit file's region refs were lost by ``meshlab-smooth tet --improve``, and two materials were
merged into one mesh whose interface could be flipped and smoothed away.
"""

from __future__ import annotations

import meshio
import numpy as np
import pytest
from _tet_improve_helpers import check_invariants, small_box

from meshlab_smooth.cli.main import main
from meshlab_smooth.errors import MeshInputError
from meshlab_smooth.tet.improve import flip_tet_mesh, improve_tet_mesh, smooth_tet_mesh
from meshlab_smooth.tet.mesh import TetMesh


def _two_materials() -> TetMesh:
    """A box whose tets are material 1 or 2 by the side of x = 0.1 their centroid is on (a
    jagged interface, as a mesh of two bodies has), with a real-valued field."""
    box = small_box()
    c = box.points[box.tets].mean(axis=1)
    ref = np.where(c[:, 0] > 0.1, 1, 2)
    return TetMesh(box.points, box.tets, cell_data={"medit:ref": ref, "temperature": 20.0 + c[:, 1]},
                   name="two materials")


def _interface(tet: TetMesh) -> set:
    """The triangles between tets of different refs, by coordinates."""
    ref = tet.cell_data["medit:ref"]
    ft = tet.face_tets
    inner = (ft >= 0).all(axis=1)
    faces = tet.faces[inner][ref[ft[inner, 0]] != ref[ft[inner, 1]]]
    return {tuple(sorted(tuple(map(float, p)) for p in tet.points[f])) for f in faces}


def test_one_region_keeps_its_ref_through_the_pipeline():
    box = small_box()
    tet = TetMesh(box.points, box.tets, cell_data={"medit:ref": np.full(box.n_tets, 7)}, name="one")
    out, stats = improve_tet_mesh(tet, time_limit=5.0, threshold=0.8)
    assert out.n_tets != tet.n_tets or not np.array_equal(out.tets, tet.tets)  # the tets did change
    assert np.array_equal(np.unique(out.cell_data["medit:ref"]), [7]) and len(out.cell_data["medit:ref"]) == out.n_tets
    assert "regions" not in stats


def test_two_materials_keep_their_interface_and_refs():
    tet = _two_materials()
    out, stats = improve_tet_mesh(tet, time_limit=10.0, threshold=0.8)
    check_invariants(tet, out)  # valid, conforming, volume kept, outer boundary frozen
    assert len(stats["regions"]) == 2
    assert _interface(out) == _interface(tet)  # the interface triangles are the input's, none lost or added
    ref, ref0 = out.cell_data["medit:ref"], tet.cell_data["medit:ref"]
    for r in (1, 2):  # each material fills the same volume
        assert np.isclose(out.signed_volumes()[ref == r].sum(), tet.signed_volumes()[ref0 == r].sum())
    assert stats["final_min_quality"] >= stats["initial_min_quality"] and stats["rounds"] > 0
    # the field is carried (values of input tets, of the same material)
    temp = out.cell_data["temperature"]
    assert np.isin(temp, tet.cell_data["temperature"]).all()
    assert (np.abs(temp - (20.0 + out.points[out.tets].mean(axis=1)[:, 1])) < 0.5).all()


def test_smoothing_two_materials_keeps_every_id_and_the_interface():
    tet = _two_materials()
    out, _ = smooth_tet_mesh(tet, "cvt", 3)
    assert np.array_equal(out.tets, tet.tets)  # vertices moved, tets and their order kept
    for k, v in tet.cell_data.items():
        assert np.array_equal(out.cell_data[k], v)
    assert _interface(out) == _interface(tet)
    assert not np.allclose(out.points, tet.points)


def test_flips_keep_the_interface():
    tet = _two_materials()
    out, _ = flip_tet_mesh(tet, "quality")
    assert _interface(out) == _interface(tet)
    assert set(out.cell_data) == {"medit:ref", "temperature"}


def test_a_moving_boundary_is_refused_for_several_regions():
    with pytest.raises(MeshInputError, match=r"2 regions \(cell data 'medit:ref'\).*boundary='frozen'"):
        improve_tet_mesh(_two_materials(), boundary="surface", time_limit=2.0)


def test_the_cli_writes_the_refs_of_an_improved_medit_file(tmp_path):
    tet = _two_materials()
    src, out = tmp_path / "two.mesh", tmp_path / "out.mesh"
    refs = {"medit:ref": [tet.cell_data["medit:ref"]]}
    meshio.write(src, meshio.Mesh(tet.points, [("tetra", tet.tets)], cell_data=refs))
    assert main(["tet", str(src), "--improve", "--max-time", "5", "-o", str(out), "-q"]) == 0
    raw = meshio.read(out)
    ref = raw.cell_data["medit:ref"][0]
    assert len(ref) == len(raw.cells_dict["tetra"]) and set(np.unique(ref)) == {1, 2}
