"""The filter registry, the MeshSet subclass and MeshLab filter scripts."""

from __future__ import annotations

import io
import contextlib

import numpy as np
import pymeshlab
import pytest

import meshlab_smooth
from meshlab_smooth import FilterError, FilterScriptError, MeshSet
from meshlab_smooth.filters.params import Param
from meshlab_smooth.filters.registry import register_filter
from meshlab_smooth.samples import pymeshlab_sample_path

from _checks import assert_same_layer


def test_native_filters_work_untouched():
    ours, plain = MeshSet(), pymeshlab.MeshSet()
    for ms in (ours, plain):
        ms.create_sphere(subdiv=2)
        ms.apply_coord_laplacian_smoothing(stepsmoothnum=2)
    assert_same_layer(ours, plain, atol=1e-7)
    assert ours.get_geometric_measures()["surface_area"] == pytest.approx(
        plain.get_geometric_measures()["surface_area"])


def test_our_filters_are_methods_and_apply_filter_names():
    ms = MeshSet()
    ms.create_sphere(subdiv=1)
    by_method = ms.compute_scalar_by_triangle_quality_per_face(metric="min_angle")
    by_name = ms.apply_filter("compute_scalar_by_triangle_quality_per_face", metric="min_angle")
    assert by_method == by_name
    assert 30 < by_method["min"] <= 60
    q = ms.current_mesh().face_scalar_array()
    assert q.shape == (ms.current_mesh().face_number(),)
    assert q.min() == pytest.approx(by_method["min"])


def test_filter_list_and_parameter_listing():
    names = meshlab_smooth.filter_list()
    assert "apply_coord_laplacian_smoothing" in names
    assert "compute_scalar_by_triangle_quality_per_face" in names
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        meshlab_smooth.print_filter_parameter_list("compute_scalar_by_triangle_quality_per_face")
    assert "metric : str = 'min_angle'" in out.getvalue()
    with pytest.raises(FilterError, match="did you mean"):
        meshlab_smooth.print_filter_parameter_list("compute_scalar_by_triangle_quality_per_fac")


def test_no_filter_may_shadow_a_native_one():
    with pytest.raises(ValueError, match="shadow"):
        register_filter("apply_coord_laplacian_smoothing", "Shadow", "x")(lambda ms: None)
    with pytest.raises(ValueError, match="already used"):
        register_filter("some_new_filter_name", "Per Face Quality: Verdict Triangle Metric", "x")(
            lambda ms: None)


def test_bad_parameters_are_clear_errors():
    ms = MeshSet()
    ms.create_sphere(subdiv=1)
    with pytest.raises(FilterError, match="must be one of"):
        ms.compute_scalar_by_triangle_quality_per_face(metric="beauty")
    with pytest.raises(FilterError, match="has no parameter 'metrc'.*metric"):
        ms.compute_scalar_by_triangle_quality_per_face(metrc="min_angle")
    with pytest.raises(FilterError, match="unknown filter 'apply_coord_laplacian_smothing'"):
        ms.apply_filter("apply_coord_laplacian_smothing")
    with pytest.raises(FilterError, match="needs a current mesh"):
        MeshSet().compute_scalar_by_triangle_quality_per_face()


def test_param_conversion_rules():
    p = Param.abs_perc("len", pymeshlab.PercentageValue(1.0), "Length")
    assert p.convert(pymeshlab.PercentageValue(10), "f", diagonal=2.0) == pytest.approx(0.2)
    assert p.convert(0.5, "f", diagonal=2.0) == 0.5
    with pytest.raises(FilterError, match=">= 0"):
        p.convert(-1.0, "f", diagonal=2.0)
    b = Param.bool("flag", True, "Flag")
    assert b.convert("false", "f", None) is False
    with pytest.raises(FilterError, match="expects a bool"):
        b.convert("maybe", "f", None)
    i = Param.int("n", 3, "N", minimum=0)
    with pytest.raises(FilterError, match="expects an integer"):
        i.convert(2.5, "f", None)


def test_saved_mixed_script_reloads_and_reproduces(tmp_path):
    ms = MeshSet()
    ms.create_sphere(subdiv=2)
    ms.apply_coord_laplacian_smoothing(stepsmoothnum=1)
    ms.compute_scalar_by_triangle_quality_per_face(metric="radius_ratio")
    ms.meshing_isotropic_explicit_remeshing(iterations=1, targetlen=pymeshlab.PercentageValue(5))
    ms.compute_scalar_by_triangle_quality_per_vertex(metric="min_angle")
    script = tmp_path / "mixed.mlx"
    ms.save_filter_script(script)
    text = script.read_text()
    assert text.startswith("<!DOCTYPE FilterScript>")
    names = [line.split('"')[1] for line in text.splitlines() if line.strip().startswith("<filter")]
    assert names == ["Sphere", "Laplacian Smooth", "Per Face Quality: Verdict Triangle Metric",
                     "Remeshing: Isotropic Explicit Remeshing",
                     "Per Vertex Quality: Worst Incident Verdict Triangle Metric"]

    replay = MeshSet()
    replay.load_filter_script(script)
    replay.apply_filter_script()
    assert_same_layer(ms, replay)
    np.testing.assert_allclose(replay.current_mesh().vertex_scalar_array(),
                               ms.current_mesh().vertex_scalar_array())


def test_plain_pymeshlab_script_runs_unchanged():
    script = pymeshlab_sample_path("sample_filter_script.mlx")
    plain = pymeshlab.MeshSet()
    plain.load_filter_script(str(script))
    plain.apply_filter_script()
    ours = MeshSet()
    ours.load_filter_script(script)
    ours.apply_filter_script()
    assert_same_layer(plain, ours, atol=1e-7)


def test_script_saved_by_plain_pymeshlab_with_quality(tmp_path):
    plain = pymeshlab.MeshSet()
    plain.create_torus()
    plain.compute_scalar_by_aspect_ratio_per_face(metric="Mean ratio")
    plain.compute_color_from_scalar_per_face()
    path = tmp_path / "plain.mlx"
    plain.save_filter_script(str(path))
    ours = MeshSet()
    ours.load_filter_script(path)
    ours.apply_filter_script()
    np.testing.assert_allclose(ours.current_mesh().face_scalar_array(),
                               plain.current_mesh().face_scalar_array())
    np.testing.assert_allclose(ours.current_mesh().face_color_matrix(),
                               plain.current_mesh().face_color_matrix())


def _write(tmp_path, body, name="s.mlx"):
    path = tmp_path / name
    path.write_text("<!DOCTYPE FilterScript>\n<FilterScript>\n" + body + "\n</FilterScript>\n")
    return path


def test_script_errors_name_the_problem(tmp_path):
    ms = MeshSet()
    with pytest.raises(FilterScriptError, match="does not exist"):
        ms.load_filter_script(tmp_path / "missing.mlx")
    bad_xml = tmp_path / "bad.mlx"
    bad_xml.write_text("<FilterScript><filter name='Sphere'></FilterScript>")
    with pytest.raises(FilterScriptError, match="not valid XML.*line 1"):
        ms.load_filter_script(bad_xml)
    with pytest.raises(FilterScriptError, match="unknown filter 'Laplacian Smoth'.*'apply_coord_laplacian_smoothing'"):
        ms.load_filter_script(_write(tmp_path, ' <filter name="Sphere"/>\n <filter name="Laplacian Smoth"/>'))
    with pytest.raises(FilterScriptError, match="filter 2.*has no parameter 'stepsmooth'"):
        ms.load_filter_script(_write(tmp_path, ' <filter name="Sphere"/>\n <filter name="Laplacian Smooth">'
                                     '<Param type="RichInt" name="stepsmooth" value="2"/></filter>'))
    with pytest.raises(FilterScriptError, match="stepSmoothNum.*invalid value"):
        ms.load_filter_script(_write(tmp_path, '<filter name="Laplacian Smooth">'
                                     '<Param type="RichInt" name="stepSmoothNum" value="two"/></filter>'))
    with pytest.raises(FilterScriptError, match="metric.*must be one of"):
        ms.load_filter_script(_write(tmp_path, '<filter name="Per Face Quality: Verdict Triangle Metric">'
                                     '<Param type="RichEnum" name="metric" value="42"/></filter>'))
    with pytest.raises(FilterScriptError, match="no filter script loaded"):
        MeshSet().apply_filter_script()


def test_failing_script_leaves_meshset_unchanged(tmp_path):
    ms = MeshSet()
    ms.create_sphere(subdiv=2)
    ms.create_torus()
    ms.set_current_mesh(0)
    before = [_arrays_of(ms, i) for i in (0, 1)]
    # step 1 changes the mesh, step 2 adds a layer, step 3 fails (distance of a mesh to itself)
    script = _write(tmp_path, '<filter name="Laplacian Smooth"><Param type="RichInt" name="stepSmoothNum" value="3"/></filter>\n'
                    '<filter name="Per Face Quality: Verdict Triangle Metric"/>\n'
                    '<filter name="Sphere"/>\n'
                    '<filter name="Distance from Reference Mesh"><Param type="RichMesh" name="measureMesh" value="0"/>'
                    '<Param type="RichMesh" name="refMesh" value="0"/></filter>')
    ms.load_filter_script(script)
    with pytest.raises(FilterScriptError, match="step 4.*restored"):
        ms.apply_filter_script()
    assert ms.mesh_number() == 2 and ms.current_mesh_id() == 0
    for i in (0, 1):
        v, f = _arrays_of(ms, i)
        np.testing.assert_array_equal(v, before[i][0])
        np.testing.assert_array_equal(f, before[i][1])
    assert not ms.current_mesh().has_face_scalar()


def _arrays_of(ms, i):
    m = ms.mesh(i)
    return np.array(m.vertex_matrix()), np.array(m.face_matrix())


def test_replacing_a_layer_keeps_every_layer_id():
    ms = MeshSet()
    ms.create_cube()
    ms.create_sphere()
    ms.create_torus()
    ms.set_current_mesh(1)
    ms.delete_current_mesh()  # ids 0 and 2 remain
    ms.set_current_mesh(2)
    n_faces = ms.current_mesh().face_number()
    ms.compute_scalar_by_triangle_quality_per_face()
    assert ms.current_mesh_id() == 2
    assert [ms.mesh_id_exists(i) for i in range(4)] == [True, False, True, False]
    assert ms.current_mesh().face_number() == n_faces
    assert ms.mesh(0).face_number() == 12


def test_display_names_resolve_like_meshlab():
    from meshlab_smooth.filters.native import native_name_for_display

    assert native_name_for_display("Laplacian Smooth") == "apply_coord_laplacian_smoothing"
    assert native_name_for_display("Remove Zero Area Faces") == "meshing_remove_null_faces"
    # pymeshlab's keys.txt still spells this one "coherentely"
    assert native_name_for_display("Re-Orient all faces coherently") == "meshing_re_orient_faces_coherently"
    assert native_name_for_display("Laplacian Smoth") is None


def test_script_with_a_former_display_name_still_runs_and_says_what_changed(tmp_path):
    # scripts recorded before CVT became the dual-cell centroid named the filter differently
    path = tmp_path / "old_cvt.mlx"
    path.write_text('<!DOCTYPE FilterScript>\n<FilterScript>\n'
                    ' <filter name="Surface Smoothing: CVT (Weighted Circumcenters) with Delaunay Flips">\n'
                    '  <Param type="RichInt" name="iterations" value="2" description="" tooltip=""/>\n'
                    ' </filter>\n</FilterScript>\n')
    ms = MeshSet()
    ms.load_new_mesh(str(pymeshlab_sample_path("bone.ply")))
    v0 = ms.current_mesh().vertex_matrix().copy()
    with pytest.warns(UserWarning, match="former name of 'Surface Smoothing: CVT \\(Voronoi Cell Centroids\\)"):
        ms.load_filter_script(str(path))
    ms.apply_filter_script()
    assert not np.array_equal(ms.current_mesh().vertex_matrix(), v0)
