"""MeshLab sessions: our filters change only the current layer and keep what the change does not
invalidate (selections, colours, quality, custom attributes, textures, transform, visibility, ids)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pymeshlab
import pytest
import trimesh
from scipy.spatial import cKDTree

import meshlab_smooth as mls
from meshlab_smooth.errors import FilterScriptError
from meshlab_smooth.filters import layers

SAMPLES = Path(pymeshlab.__file__).parent / "tests" / "sample_meshes"
BUNNY = SAMPLES / "bunny10k_textured.obj"
BONE = SAMPLES / "bone.ply"


def _state(mesh: pymeshlab.Mesh) -> dict:
    """Everything a test can read back from a layer."""
    return {
        "V": np.array(mesh.vertex_matrix()),
        "F": np.array(mesh.face_matrix()),
        "vsel": np.array(mesh.vertex_selection_array()),
        "fsel": np.array(mesh.face_selection_array()),
        "textures": sorted(mesh.textures()),
        "texture_number": mesh.texture_number(),
        "matrix": np.array(mesh.transform_matrix()),
        "visible": mesh.is_visible(),
        "label": mesh.label(),
        "wedges": np.array(mesh.wedge_tex_coord_matrix()) if mesh.has_wedge_tex_coord() else None,
        "fcolor": np.array(mesh.face_color_matrix()) if mesh.has_face_color() else None,
    }


def _assert_same(a: dict, b: dict, skip=()) -> None:
    for key in a:
        if key in skip:
            continue
        if isinstance(a[key], np.ndarray):
            np.testing.assert_array_equal(a[key], b[key], err_msg=key)
        else:
            assert a[key] == b[key], key


def _session() -> mls.MeshSet:
    """The issue's session: layer 0 the textured bunny with a vertex selection, moved and hidden;
    layer 1 bone.ply with a face selection."""
    ms = mls.MeshSet()
    ms.load_new_mesh(str(BUNNY))
    ms.compute_selection_by_condition_per_vertex(condselect="vi < 300")
    ms.set_matrix(transformmatrix=np.diag([2.0, 1.0, 1.0, 1.0]), freeze=False)
    ms.set_mesh_visibility(0, False)
    ms.load_new_mesh(str(BONE))
    ms.compute_selection_by_condition_per_face(condselect="fi < 100")
    return ms


def _uv_error(before, after, k=12):
    """|UV of every output face centroid - the input's UV at the closest input point|."""
    W_in, W_out = before.face_attributes["wedge_texcoord"], after.face_attributes["wedge_texcoord"]
    c = after.vertices[after.faces].mean(axis=1)
    T = before.vertices[before.faces]
    _, cand = cKDTree(T.mean(axis=1)).query(c, k=k)
    best, bt, bq = np.full(len(c), np.inf), np.zeros(len(c), int), np.zeros((len(c), 3))
    for j in range(k):
        t = cand[:, j]
        q = trimesh.triangles.closest_point(T[t], c)
        d = np.linalg.norm(q - c, axis=1)
        better = d < best
        best[better], bt[better], bq[better] = d[better], t[better], q[better]
    bc = trimesh.triangles.points_to_barycentric(T[bt], bq)
    return np.linalg.norm(W_out.mean(axis=1) - (bc[:, :, None] * W_in[bt]).sum(axis=1), axis=1)


def _seams(surface) -> set:
    from meshlab_smooth.surface.texture import seam_halfedges

    he = seam_halfedges(surface, surface.face_attributes["wedge_texcoord"])
    f, i = np.nonzero(he)
    a, b = surface.faces[f, i], surface.faces[f, (i + 1) % 3]
    return set(zip(np.minimum(a, b).tolist(), np.maximum(a, b).tolist()))


def test_smoothing_one_layer_leaves_the_other_exactly_as_it_was():
    ms = _session()
    layer0 = _state(ms.mesh(0))
    layer1 = _state(ms.mesh(1))
    r = ms.apply_coord_odt_smoothing()
    assert r["layer_id"] == 1 and ms.current_mesh_id() == 1 and ms.mesh_number() == 2
    _assert_same(layer0, _state(ms.mesh(0)))
    after = _state(ms.mesh(1))
    assert not np.array_equal(after["V"], layer1["V"])
    # what smoothing does not invalidate stays: selection, label, visibility, transform
    np.testing.assert_array_equal(after["fsel"], layer1["fsel"])
    assert after["label"] == layer1["label"] and after["visible"] and after["fsel"].sum() == 100


def test_flips_on_a_textured_layer_keep_the_texture_valid(tmp_path):
    ms = _session()
    ms.set_current_mesh(0)
    ms.compute_selection_by_condition_per_face(condselect="fi < 500")
    ms.compute_new_custom_scalar_attribute_per_vertex(name="height", expr="y")
    ms.compute_new_custom_scalar_attribute_per_face(name="ident", expr="fi")
    before_state = _state(ms.mesh(0))
    before = ms.current_surface()
    layer1 = _state(ms.mesh(1))
    r = ms.apply_coord_odt_smoothing()
    assert r["flips"] > 100 and r["layer_id"] == 0 and ms.current_mesh_id() == 0
    _assert_same(layer1, _state(ms.mesh(1)))  # the other layer untouched
    mesh = ms.current_mesh()
    st = _state(mesh)
    after = ms.current_surface()
    assert not np.array_equal(st["F"], before_state["F"])
    # layer properties, texture, selections and colours stay
    for key in ("textures", "texture_number", "matrix", "visible", "label", "vsel", "fsel", "fcolor"):
        a, b = st[key], before_state[key]
        assert np.array_equal(a, b) if isinstance(a, np.ndarray) else a == b, key
    # custom attributes: per vertex by index, per face by slot (a flip reuses its two slots)
    np.testing.assert_array_equal(mesh.vertex_custom_scalar_attribute_array("height"), before.vertices[:, 1])
    np.testing.assert_array_equal(mesh.face_custom_scalar_attribute_array("ident"), np.arange(before.n_faces))
    # seams stay where they were, the texture stays on the surface (re-sampled coordinates
    # are 3x closer to the input's than the stale ones)
    assert _seams(after) == _seams(before)
    err = _uv_error(before, after)
    stale = after.copy()
    from meshlab_smooth.surface.texture import carry_wedge_texcoords, seam_halfedges

    stale.face_attributes["wedge_texcoord"] = carry_wedge_texcoords(
        before, after, seam_halfedges(before, before.face_attributes["wedge_texcoord"]))
    assert np.median(err) < np.median(_uv_error(before, stale)) / 3
    assert np.median(err) < 1e-3
    # saved as OBJ, the material still names the image and the image is written beside it
    ms.save_current_mesh(str(tmp_path / "bunny.obj"))
    assert "map_Kd TextureDouble_A.png" in (tmp_path / "bunny.obj.mtl").read_text()
    assert (tmp_path / "TextureDouble_A.png").exists()


def test_quality_filter_writes_in_place():
    ms = _session()
    ms.compute_new_custom_scalar_attribute_per_vertex(name="mark", expr="vi")
    before = _state(ms.current_mesh())
    layer0 = _state(ms.mesh(0))
    r = ms.compute_scalar_by_triangle_quality_per_face(metric="min_angle")
    mesh = ms.current_mesh()
    # MeshLab's per-face quality function enables face colour (bone.ply had none)
    _assert_same(before, _state(mesh), skip=("fcolor",))
    _assert_same(layer0, _state(ms.mesh(0)))
    q = np.array(mesh.face_scalar_array())
    assert q.min() == pytest.approx(r["min"]) and q.max() <= 60.0
    np.testing.assert_array_equal(mesh.vertex_custom_scalar_attribute_array("mark"), np.arange(mesh.vertex_number()))


def test_a_failing_script_restores_every_layer_with_its_texture(tmp_path):
    ms = _session()
    layer0, layer1 = _state(ms.mesh(0)), _state(ms.mesh(1))
    script = tmp_path / "fails.mlx"
    script.write_text(
        '<!DOCTYPE FilterScript>\n<FilterScript>\n'
        ' <filter name="Surface Smoothing: ODT with Delaunay Flips"/>\n'
        ' <filter name="Per Face Quality: Verdict Triangle Metric"/>\n'
        ' <filter name="Per Vertex Quality Function">\n'
        '  <Param type="RichString" name="q" value="no_such_variable"/>\n'
        ' </filter>\n'
        '</FilterScript>\n')
    ms.set_current_mesh(0)
    ms.load_filter_script(str(script))
    with pytest.raises(FilterScriptError, match="restored"):
        ms.apply_filter_script()
    assert ms.current_mesh_id() == 0
    _assert_same(layer0, _state(ms.mesh(0)))
    _assert_same(layer1, _state(ms.mesh(1)))
    ms.save_current_mesh(str(tmp_path / "bunny.obj"))
    assert "map_Kd TextureDouble_A.png" in (tmp_path / "bunny.obj.mtl").read_text()


def test_non_manifold_vertex_of_the_cow_is_held():
    ms = mls.MeshSet()
    ms.load_new_mesh(str(SAMPLES / "cow.obj"))
    ms.meshing_remove_duplicate_vertices()  # merging the duplicates makes vertex 44 non-manifold
    surface = ms.current_surface()
    assert surface.nonmanifold_vertices.tolist() == [44]
    r = ms.apply_coord_odt_smoothing()
    assert r["held_vertices"] == 1 and r["flips"] > 0
    assert r["after_min_angle"] > r["before_min_angle"] + 1  # within the default distance bound
    out = ms.current_surface()
    np.testing.assert_array_equal(out.vertices[44], surface.vertices[44])
    star = lambda s: sorted(map(tuple, np.sort(s.faces[np.any(s.faces == 44, axis=1)], axis=1)))  # noqa: E731
    assert star(out) == star(surface)
    assert out.nonmanifold_vertices.tolist() == [44] and out.nonmanifold_edges.size == 0
    r = ms.meshing_edge_flip_by_delaunay()
    assert r["held_vertices"] == 1


# -- MeshLab projects ---------------------------------------------------------------------------
def _copy_project(folder: Path) -> Path:
    import shutil

    for name in ("sample_project.mlp", "airplane.obj", "bone.ply"):
        shutil.copy(SAMPLES / name, folder / name)
    # a transform and a hidden layer, so that the round trip has something to keep
    text = (folder / "sample_project.mlp").read_text()
    text = text.replace('<MLMesh visible="1" label="bone.ply"', '<MLMesh visible="0" label="bone.ply"', 1)
    first = text.index("<MLMatrix44>") + len("<MLMatrix44>")
    end = text.index("</MLMatrix44>")
    text = text[:first] + "\n2 0 0 1 \n0 1 0 0 \n0 0 1 0 \n0 0 0 1 \n" + text[end:]
    (folder / "sample_project.mlp").write_text(text)
    return folder / "sample_project.mlp"


def _digest(folder: Path) -> dict:
    import hashlib

    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in folder.iterdir() if p.is_file()}


def test_project_round_trip_through_the_cli(tmp_path):
    from meshlab_smooth.cli.main import main

    project = _copy_project(tmp_path)
    inputs = _digest(tmp_path)
    ROOT = Path(__file__).resolve().parents[1]
    code = main(["-i", str(project), "-o", str(tmp_path / "result.mlp"), "-s",
                 str(ROOT / "filters" / "odt_smoothing.mlx"), "-q"])
    assert code == 0
    after = _digest(tmp_path)
    assert all(after[name] == digest for name, digest in inputs.items())  # inputs untouched
    # pymeshlab opens the project: both layers, their labels, transform and visibility
    ms = pymeshlab.MeshSet()
    ms.load_project(str(tmp_path / "result.mlp"))
    assert ms.mesh_number() == 2
    labels = [ms.mesh(i).label() for i in range(2)]
    assert labels == ["airplane.obj", "bone.ply"]
    np.testing.assert_allclose(ms.mesh(0).transform_matrix()[0], [2, 0, 0, 1])
    assert ms.mesh(0).is_visible() and not ms.mesh(1).is_visible()
    # the current layer (the last loaded, bone) was smoothed; the other came through unchanged
    ours = mls.MeshSet()
    ours.load_project(str(project))
    V_air = np.array(ours.mesh(0).vertex_matrix())
    V_bone = np.array(ours.mesh(1).vertex_matrix())
    np.testing.assert_allclose(ms.mesh(0).vertex_matrix(), V_air)
    assert ms.mesh(1).vertex_number() == len(V_bone)
    assert not np.allclose(ms.mesh(1).vertex_matrix(), V_bone)


def test_project_in_a_batch(tmp_path):
    from meshlab_smooth.batch.run import run_batch

    folder = tmp_path / "in"
    folder.mkdir()
    project = _copy_project(folder)
    ROOT = Path(__file__).resolve().parents[1]
    report = run_batch([str(folder / "*.mlp")], ROOT / "filters" / "odt_smoothing.mlx", tmp_path / "out",
                       workers=0, progress=False)
    assert [r.status for r in report.results] == ["ok"]
    out = tmp_path / "out" / project.name
    ms = mls.MeshSet()
    ms.load_project(str(out))
    assert ms.mesh_number() == 2 and not ms.mesh(1).is_visible()


def test_broken_project_files_are_named(tmp_path):
    project = _copy_project(tmp_path)
    (tmp_path / "bone.ply").unlink()
    ms = mls.MeshSet()
    with pytest.raises(mls.MeshInputError, match=r"sample_project.mlp: layer 'bone.ply'.*not found"):
        ms.load_project(str(project))
    assert ms.mesh_number() == 0
    (tmp_path / "bad.mlp").write_text("<MeshLabProject><MeshGroup>")
    with pytest.raises(mls.MeshInputError, match="bad.mlp: not a valid MeshLab project"):
        ms.load_project(str(tmp_path / "bad.mlp"))


@pytest.mark.slow
@pytest.mark.shared
def test_the_cleanup_script_repairs_and_smooths_the_non_manifold_gear(shared_meshes):
    # MeshLab's repairs (non-manifold edges and vertices, orientation) then our smoother: no step fails
    ms = mls.MeshSet()
    ms.load_new_mesh(str(shared_meshes / "bad" / "cycloidal_nonmanifold.ply"))
    before = ms.get_triangle_quality_measures()
    ms.load_filter_script(str(Path(__file__).resolve().parents[1] / "filters" / "surface_cleanup.mlx"))
    ms.apply_filter_script()
    after = ms.get_triangle_quality_measures()
    # what MeshLab's re-orientation cannot orient (a few faces) the smoother holds
    assert after["faces"] > 40000 and after["nonmanifold_edges"] == 0
    assert after["metrics"]["min_angle"]["p50"] > before["metrics"]["min_angle"]["p50"]


def _ply_with_fields(path: Path, text: bool) -> tuple[np.ndarray, np.ndarray]:
    """A jittered, bumpy 16 x 16 grid as PLY with the fields a scan or a simulation brings:
    per-vertex ``temperature`` (20 + 10 x) and ``label`` (uchar), per-face ``pressure`` (its index)."""
    from plyfile import PlyData, PlyElement

    rng = np.random.default_rng(1)
    n = 16
    X, Y = np.meshgrid(np.linspace(0, 1, n), np.linspace(0, 1, n))
    inner = (X > 0) & (X < 1) & (Y > 0) & (Y < 1)
    X = X + rng.uniform(-0.4, 0.4, X.shape) / n * inner
    Y = Y + rng.uniform(-0.4, 0.4, Y.shape) / n * inner
    V = np.c_[X.ravel(), Y.ravel(), 0.1 * np.sin(3 * X.ravel()) * np.cos(2 * Y.ravel())]
    a = (np.arange(n - 1)[:, None] * n + np.arange(n - 1)[None, :]).ravel()
    F = np.r_[np.c_[a, a + 1, a + n + 1], np.c_[a, a + n + 1, a + n]]
    vert = np.zeros(len(V), dtype=[("x", "f4"), ("y", "f4"), ("z", "f4"), ("temperature", "f4"), ("label", "u1")])
    vert["x"], vert["y"], vert["z"] = V.T
    vert["temperature"] = 20 + 10 * V[:, 0]
    vert["label"] = np.arange(len(V)) % 7
    face = np.zeros(len(F), dtype=[("vertex_indices", "i4", (3,)), ("pressure", "f4")])
    face["vertex_indices"], face["pressure"] = F, np.arange(len(F))
    PlyData([PlyElement.describe(vert, "vertex"), PlyElement.describe(face, "face")], text=text).write(str(path))
    return V, F


@pytest.mark.parametrize("text", [True, False])
def test_ply_fields_meshlab_does_not_read_come_through_smoothing_remeshing_and_projects(tmp_path, text):
    # pymeshlab drops PLY properties it does not know: we carry them as custom attributes and write
    # them back (plain pymeshlab loses them both on loading and on saving)
    from plyfile import PlyData

    from meshlab_smooth.cli.main import main

    src = tmp_path / "field.ply"
    V, F = _ply_with_fields(src, text)
    plain = pymeshlab.MeshSet()
    plain.load_new_mesh(str(src))
    with pytest.raises(pymeshlab.PyMeshLabException):
        plain.current_mesh().vertex_custom_scalar_attribute_array("temperature")
    before = src.read_bytes()
    ROOT = Path(__file__).resolve().parents[1]
    out = tmp_path / "smoothed.ply"
    assert main(["-i", str(src), "-o", str(out), "-s", str(ROOT / "filters" / "odt_smoothing.mlx"), "-q"]) == 0
    assert src.read_bytes() == before
    data = PlyData.read(str(out))
    assert data.text == False  # noqa: E712 - MeshLab's exporter writes binary; we append to it
    vert, face = data["vertex"], data["face"]
    assert vert.count == len(V) and face.count == len(F)
    np.testing.assert_allclose(vert["temperature"], (20 + 10 * V[:, 0]).astype(np.float32))
    np.testing.assert_array_equal(vert["label"], np.arange(len(V)) % 7)
    np.testing.assert_array_equal(np.sort(face["pressure"]), np.arange(len(F)))  # flips keep the slots
    moved = np.c_[vert["x"], vert["y"], vert["z"]]
    assert not np.allclose(moved, V)

    # remeshing changes the vertex set: a new vertex takes the values of the input vertex it comes
    # from (the nearest corner of the input face under it), a face those of its input face
    ms = mls.MeshSet()
    ms.load_new_mesh(src)
    assert ms.custom_attribute_names() == [("face_scalar", "pressure"), ("vertex_scalar", "label"),
                                           ("vertex_scalar", "temperature")]
    ms.meshing_quality_remeshing(target_length=pymeshlab.PercentageValue(3))
    ms.save_project(tmp_path / "session.mlp")
    layer = tmp_path / "session_0_field.ply"
    data = PlyData.read(str(layer))
    vert, face = data["vertex"], data["face"]
    assert vert.count == ms.current_mesh().vertex_number() != len(V)
    x = np.asarray(vert["x"])
    assert np.abs(vert["temperature"] - (20 + 10 * x)).max() < 10 * 0.1  # a corner within a cell
    assert set(np.unique(vert["label"])) <= set(range(7))
    assert face.count == ms.current_mesh().face_number() and set(face["pressure"]) <= set(range(len(F)))
    ms.compute_scalar_by_triangle_quality_per_face()  # MeshLab's per-face function filters after the change
    # and a project brings them back in
    again = mls.MeshSet()
    again.load_project(tmp_path / "session.mlp")
    np.testing.assert_array_equal(again.current_mesh().vertex_custom_scalar_attribute_array("temperature"),
                                  vert["temperature"])


def test_ply_vertex_fields_of_polygon_files_are_kept_and_other_formats_warn(tmp_path):
    from plyfile import PlyData, PlyElement

    vert = np.zeros(4, dtype=[("x", "f4"), ("y", "f4"), ("z", "f4"), ("weight", "f8")])
    vert["x"], vert["y"], vert["weight"] = [0, 1, 1, 0], [0, 0, 1, 1], [1, 2, 3, 4]
    face = np.zeros(1, dtype=[("vertex_indices", "O"), ("region", "i4")])
    face["vertex_indices"][0] = np.array([0, 1, 2, 3], np.int32)
    path = tmp_path / "quad.ply"
    PlyData([PlyElement.describe(vert, "vertex"), PlyElement.describe(face, "face")], text=True).write(str(path))
    ms = mls.MeshSet()
    with pytest.warns(UserWarning, match="face fields region are not read: the file's 1 faces are 2 triangles"):
        ms.load_new_mesh(path)
    assert ms.current_mesh().face_number() == 2
    assert ms.custom_attribute_names() == [("vertex_scalar", "weight")]
    with pytest.warns(UserWarning, match="fields weight are not saved: .obj files have no place for them"):
        ms.save_current_mesh(tmp_path / "quad.obj")
    ms.save_current_mesh(tmp_path / "quad_out.ply")
    np.testing.assert_array_equal(PlyData.read(str(tmp_path / "quad_out.ply"))["vertex"]["weight"], [1, 2, 3, 4])


_COPIED_ATTRIBUTES = """
# meshlab_smooth first, as users should: its parallel kernels (pymeshlab first: a serial build to compile)
import meshlab_smooth as mls
import numpy as np, pymeshlab
ms = mls.MeshSet()
base = pymeshlab.MeshSet(); base.create_sphere(subdiv=3)
V = np.array(base.current_mesh().vertex_matrix())
V += 0.02 * np.random.default_rng(0).standard_normal(V.shape)
F = np.array(base.current_mesh().face_matrix())
ms.add_mesh(pymeshlab.Mesh(V, F), "other")
ms.compute_new_custom_scalar_attribute_per_face(name="ident", expr="fi")
ms.add_mesh(pymeshlab.Mesh(V, F), "changed")
ms.compute_new_custom_scalar_attribute_per_face(name="ident", expr="fi")
ms.meshing_edge_flip_by_delaunay()           # a change of connectivity: the layer is rebuilt
changed = ms.current_mesh_id()
carried = np.array(ms.current_mesh().face_custom_scalar_attribute_array("ident"))
ms.compute_scalar_by_triangle_quality_per_face()            # MeshLab's per-face function filters run
ms.compute_scalar_by_function_per_face(q="ident")           # read the attribute as MeshLab does
assert np.array_equal(ms.current_mesh().face_scalar_array(), carried)
ms.set_current_mesh([i for i in range(10) if ms.mesh_id_exists(i) and i != changed][0])
ms.compute_scalar_by_function_per_face(q="ident")
assert np.array_equal(ms.current_mesh().face_scalar_array(), np.arange(len(F)))
print("ok")
"""


def test_custom_attributes_read_by_meshlab_filters_after_a_change_of_connectivity():
    # pymeshlab's add_mesh copies a custom attribute so that MeshLab's function filters still read
    # the original's storage: after our rebuild of a layer they read garbage or crashed (segmentation
    # fault), on the changed layer and on the others. A child process: a crash cannot end the run
    import subprocess
    import sys

    run = subprocess.run([sys.executable, "-c", _COPIED_ATTRIBUTES], capture_output=True, text=True, timeout=600)
    assert run.returncode == 0 and run.stdout.strip().endswith("ok"), run.stdout[-1000:] + run.stderr[-2000:]


_RESTORED_ATTRIBUTES = """
import sys
import numpy as np
import meshlab_smooth as mls
from meshlab_smooth.errors import FilterScriptError
ms = mls.MeshSet()
ms.create_sphere(subdiv=3)
ms.compute_new_custom_scalar_attribute_per_vertex(name="t", expr="x")   # a named custom attribute
ms.create_sphere(subdiv=2)
ms.apply_coord_odt_smoothing(iterations=2)  # an in-place write: temporary custom attributes on this layer
smoothed = np.array(ms.current_mesh().vertex_matrix())
x = np.array(ms.mesh(0).vertex_matrix())[:, 0]
open(sys.argv[1], "w").write(
    '<!DOCTYPE FilterScript>\\n<FilterScript>\\n'
    ' <filter name="Surface Smoothing: ODT with Delaunay Flips"/>\\n'
    ' <filter name="Per Vertex Quality Function">\\n'
    '  <Param type="RichString" name="q" value="no_such_variable"/>\\n'
    ' </filter>\\n'
    '</FilterScript>\\n')
for layer in (0, 1):
    ms.set_current_mesh(layer)
    ms.load_filter_script(sys.argv[1])
    try:
        ms.apply_filter_script()
        raise SystemExit("the script should fail")
    except FilterScriptError:
        pass
assert np.array_equal(ms.mesh(1).vertex_matrix(), smoothed)
ms.set_current_mesh(0)
ms.compute_scalar_by_function_per_vertex(q="t")       # the named attribute, read as MeshLab does
assert np.array_equal(ms.current_mesh().vertex_scalar_array(), x)
assert ms.custom_attribute_names() == [("vertex_scalar", "t")]
ms.set_current_mesh(1)
ms.compute_scalar_by_function_per_vertex(q="x")       # every custom attribute of the layer is read
ms.apply_coord_odt_smoothing(iterations=2)            # our in-place writes use the same filters
print("ok")
"""


def test_a_failed_script_puts_back_layers_that_meshlab_filters_can_read(tmp_path):
    # a failed script puts back the layers from copies made by pymeshlab's add_mesh; a copy's custom
    # attributes (named ones, and the temporary ones of our in-place writes) pointed at the storage of
    # the original, gone: the next MeshLab function filter on the layer, whatever its expression, and so
    # our next smoothing, ended the process with a segmentation fault. A child process: a crash cannot
    # end the run
    import subprocess
    import sys

    run = subprocess.run([sys.executable, "-c", _RESTORED_ATTRIBUTES, str(tmp_path / "fails.mlx")],
                         capture_output=True, text=True, timeout=600)
    assert run.returncode == 0 and run.stdout.strip().endswith("ok"), run.stdout[-1000:] + run.stderr[-2000:]


_OTHER_LAYER_WRITTEN_IN_PLACE = """
# meshlab_smooth first, as users should: its parallel kernels (pymeshlab first: a serial build to compile)
import meshlab_smooth as mls
import numpy as np, pymeshlab
base = pymeshlab.MeshSet(); base.create_sphere(subdiv=3)
V = np.array(base.current_mesh().vertex_matrix())
V += 0.02 * np.random.default_rng(0).standard_normal(V.shape)
ms = mls.MeshSet()
ms.add_mesh(pymeshlab.Mesh(V, np.array(base.current_mesh().face_matrix())), "jittered")
ms.create_torus()
ms.apply_coord_odt_smoothing(iterations=2, delaunay_flips=False)  # in place: temporary attributes on layer 1
torus = np.array(ms.current_mesh().vertex_matrix())
ms.set_current_mesh(0)
assert ms.meshing_edge_flip_by_delaunay()["flips"] > 0   # a change of connectivity: layer 0 rebuilt
flipped = ms.current_mesh_id()
other = [i for i in range(4) if ms.mesh_id_exists(i) and i != flipped]
assert len(other) == 1 and np.array_equal(ms.mesh(other[0]).vertex_matrix(), torus)
ms.set_current_mesh(other[0])
ms.compute_scalar_by_function_per_vertex(q="x")
assert np.array_equal(ms.current_mesh().vertex_scalar_array(), torus[:, 0])
ms.apply_coord_odt_smoothing(iterations=2, delaunay_flips=False)
print("ok")
"""


def test_a_change_of_connectivity_leaves_a_layer_written_in_place_alone():
    # the layer rebuilt for a change of connectivity used to copy every other layer with pymeshlab's
    # add_mesh, temporary attributes of in-place writes included: a crash in the next function filter
    # there. Such a layer now stays where it is, untouched (the changed layer gets a new id)
    import subprocess
    import sys

    run = subprocess.run([sys.executable, "-c", _OTHER_LAYER_WRITTEN_IN_PLACE], capture_output=True, text=True,
                         timeout=600)
    assert run.returncode == 0 and run.stdout.strip().endswith("ok"), run.stdout[-1000:] + run.stderr[-2000:]


def test_clear_leaves_nothing_for_the_next_layers():
    # pymeshlab numbers layers from 0 again after clear(): the torus loaded after it had the sphere's
    # tet mesh (a quality filter measured the sphere's tets) and its custom attribute names
    ms = mls.MeshSet()
    ms.create_sphere(subdiv=2)
    ms.compute_new_custom_scalar_attribute_per_vertex(name="t", expr="x")
    ms.generate_tetrahedral_mesh(max_volume=0.05)
    ms.apply_coord_random_displacement(displacement=pymeshlab.PercentageValue(0.5))  # so that smoothing moves
    ms.apply_coord_odt_smoothing()  # an in-place write: its temporary attributes are recorded per layer
    assert layers.holds_custom_attributes(ms, ms.current_mesh_id())
    ms.clear()
    ms.create_torus()
    assert ms.custom_attribute_names() == []
    assert not layers.holds_custom_attributes(ms, ms.current_mesh_id())
    with pytest.raises(mls.FilterError, match="no tetrahedral mesh"):
        ms.current_tet_mesh()
