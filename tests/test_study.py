"""The comparison study: report produced, every table number traced to the run,
deterministic for a seed, sensitive to the input, clear errors on bad input."""

from __future__ import annotations

import copy
import json
import math
import subprocess
import sys

import numpy as np
import pytest

from meshlab_smooth.errors import FilterError, MeshInputError
from meshlab_smooth.io.surface import save_surface
from meshlab_smooth.surface.mesh import SurfaceMesh
from meshlab_smooth.samples import jittered_patch, square_delaunay
from meshlab_smooth.study import run_study
from meshlab_smooth.study.grading import grading_metrics, vertex_mean_edge_length
from meshlab_smooth.study.labels import relative_labels

METHODS = "odt,smart_laplacian"


def _sphere_tets():
    import trimesh

    from meshlab_smooth.tet.generate import generate_tet_mesh

    ico = trimesh.creation.icosphere(subdivisions=1)
    return generate_tet_mesh(ico.vertices, ico.faces, mode="thesis", name="icosphere")


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    from meshlab_smooth.io.volume import write_tet_mesh

    d = tmp_path_factory.mktemp("study_inputs")
    planar = d / "square.ply"
    save_surface(square_delaunay(n_interior=40, n_per_side=5, seed=3), planar)
    tet = d / "sphere.vtu"
    write_tet_mesh(tet, _sphere_tets())
    patch = d / "patch.ply"
    save_surface(jittered_patch(n=3), patch)
    return {"planar": planar, "tet": tet, "open": patch, "dir": d}


@pytest.fixture(scope="module")
def study(files, tmp_path_factory):
    out = tmp_path_factory.mktemp("study_out")
    return run_study([files["planar"], files["tet"]], methods=METHODS, out_dir=out, seed=0, iterations=2,
                     progress=False)


# -- the report --------------------------------------------------------------------------
def parse_tables(md: str) -> dict[str, list[list[str]]]:
    """Tables of report.md by their '### title' heading: header row first, then the body rows."""
    tables, title, rows = {}, None, None
    for line in md.splitlines() + [""]:
        if line.startswith("### "):
            title, rows = line[4:].strip(), []
        elif title is not None and line.startswith("|"):
            cells = [c.strip() for c in line.strip().strip("|").split("|")]
            if not all(set(c) <= {"-"} and c for c in cells):
                rows.append(cells)
        elif title is not None and rows:
            tables[title] = rows
            title, rows = None, None
    return tables


def resolve(data, ref):
    for k in ref:
        data = data[k]
    return data


def cell_matches(cell: str, value, decimals, scale, sig=None) -> bool:
    """Does a report cell show ``value`` (from results.json) at the shown precision?"""
    if isinstance(value, bool):
        return cell == ("yes" if value else "no")
    if isinstance(value, str):  # labels, method names, and "inf" / "nan" from strict JSON
        return cell == value
    if isinstance(value, int):
        return cell == str(value)
    shown = float(cell)
    if sig is not None:
        return math.isclose(shown, value * scale, rel_tol=0.5 * 10.0 ** (1 - sig), abs_tol=1e-300)
    tol = 0.5 * 10.0 ** -(3 if decimals is None else decimals) + 1e-12
    return abs(shown - value * scale) <= tol


def test_report_files_written(study):
    assert study.report.is_file() and study.results_json.is_file()
    assert len(study.figures) == 2 + 3  # planar: without / with flips; tets: none / naive / guarded
    for p in study.figures:
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and p.stat().st_size > 10_000
    md = study.report.read_text()
    for p in study.figures:
        assert f"]({p.name})" in md
    data = json.loads(study.results_json.read_text())
    kinds = sorted({(r["kind"], r["method"], r["flip_mode"]) for r in data["runs"]})
    assert len(kinds) == 2 * 2 + 2 * 3
    assert all(r["error"] is None for r in data["runs"])
    titles = [t["title"] for t in data["tables"]]
    assert any("Table 4.1" in t for t in titles) and any("Table 4.2" in t for t in titles)
    assert any("Table 4.3" in t for t in titles) and any("Table 4.4" in t for t in titles)
    assert "Thesis findings re-checked" in md


def test_every_table_cell_is_the_runs_number(study):
    data = json.loads(study.results_json.read_text())
    parsed = parse_tables(study.report.read_text())
    assert len(parsed) == len(data["tables"])
    checked = 0
    for spec in data["tables"]:
        rows = parsed[spec["title"]]
        assert rows[0] == spec["header"]
        assert len(rows) - 1 == len(spec["rows"])
        for got, want in zip(rows[1:], spec["rows"]):
            assert len(got) == len(want)
            for j, (cell, c) in enumerate(zip(got, want)):
                if "text" in c:
                    # only row labels are literal text: no constant numbers in a table
                    assert j < 2 and not _is_number(cell), (spec["title"], cell)
                    assert cell == c["text"]
                    continue
                value = resolve(data, c["ref"])
                assert cell_matches(cell, value, c["decimals"], c["scale"], c.get("sig")), \
                    (spec["title"], c["ref"], cell, value)
                checked += 1
    assert checked > 200


def _is_number(s: str) -> bool:
    try:
        float(s)
    except ValueError:
        return False
    return True


def test_labels_follow_the_stated_rule(study):
    data = study.data
    for name in {r["input"] for r in data["runs"]}:
        rs = [r for r in data["runs"] if r["input"] == name]
        q = relative_labels([r["quality"]["quality_score"] for r in rs])
        g = relative_labels([r["grading"]["score"] for r in rs])
        assert [r["labels"]["quality"] for r in rs] == q
        assert [r["labels"]["grading"] for r in rs] == g


def test_numbers_are_computed_from_the_smoothed_meshes(study, files):
    """Independent recomputation: the input row and one triangle and one tet run."""
    from meshlab_smooth.io.surface import load_surface
    from meshlab_smooth.io.volume import read_tet_mesh
    from meshlab_smooth.quality.summary import triangle_quality_summary
    from meshlab_smooth.smoothing.framework import smooth_surface
    from meshlab_smooth.tet.improve import smooth_tet_mesh
    from meshlab_smooth.tet.quality import quality_summary

    surface = load_surface(files["planar"])
    s0 = triangle_quality_summary(surface)
    orig = study.data["inputs"][0]["original"]
    assert orig["angle_min"] == pytest.approx(s0["metrics"]["min_angle"]["min"])
    assert orig["angle_lt_30"] == s0["min_angle_lt_30"]

    out, st = smooth_surface(surface, method="odt", iterations=2, delaunay_flips=True, schedule="sequential",
                             seed=0, polish=False)
    r = study.run("square", "odt", "flips")
    s1 = triangle_quality_summary(out)
    assert r["quality"]["angle_mean"] == pytest.approx(s1["metrics"]["min_angle"]["mean"])
    assert r["quality"]["radius_ratio_gt_2"] == s1["radius_ratio_gt_2"]
    assert r["speed"]["moves"] == sum(st["moved"]) and r["speed"]["iterations"] == st["iterations"]
    g = grading_metrics(surface.vertices, surface.faces, out.vertices, out.faces)
    assert r["grading"]["correlation"] == pytest.approx(g["correlation"])

    tet = read_tet_mesh(files["tet"])
    assert study.data["inputs"][1]["original"]["slivers"] == quality_summary(tet)["slivers"]
    cur = tet
    for _ in range(study.run("sphere", "smart_laplacian", "naive")["speed"]["iterations"]):
        cur, _st = smooth_tet_mesh(cur, method="smart_laplacian", iterations=1, flip=True, flip_mode="naive")
    q = quality_summary(cur)
    r = study.run("sphere", "smart_laplacian", "naive")
    assert r["quality"]["slivers"] == q["slivers"]
    assert r["quality"]["angle_mean"] == pytest.approx(q["min_dihedral_mean"])
    assert r["quality"]["share_below_solid_angle_bound"] == pytest.approx(q["share_below_solid_angle_bound"])
    assert r["quality"]["min_solid_angle_normalized"] == pytest.approx(q["min_solid_angle_normalized_min"])


def _deterministic(data: dict) -> dict:
    """results.json without the seconds and what derives from them (Speed labels, the command's wall time)."""
    d = copy.deepcopy({k: data[k] for k in ("inputs", "runs", "findings")})
    for r in d["runs"]:
        r.get("speed", {}).pop("seconds", None)
        r.get("labels", {}).pop("speed", None)
    d["findings"] = [f for f in d["findings"] if "labels" not in f["claim"].lower()]
    return d


def test_same_seed_same_numbers(study, files, tmp_path):
    again = run_study([files["planar"], files["tet"]], methods=METHODS, out_dir=tmp_path, seed=0, iterations=2,
                      progress=False, figures=False)
    assert _deterministic(json.loads(again.results_json.read_text())) == \
        _deterministic(json.loads(study.results_json.read_text()))
    other = run_study([files["planar"]], methods="odt", out_dir=tmp_path / "s1", seed=1, iterations=2,
                      progress=False, figures=False)
    # another seed visits the vertices in another order: other numbers
    a = study.run("square", "odt", "flips")["quality"]
    b = other.run("square", "odt", "flips")["quality"]
    assert a != b


def test_perturbed_input_changes_the_numbers(study, files, tmp_path):
    from meshlab_smooth.io.surface import load_surface

    s = load_surface(files["planar"])
    V = s.vertices.copy()
    inner = ~s.boundary_vertices
    V[inner, :2] += np.random.default_rng(5).uniform(-4e-3, 4e-3, size=(int(inner.sum()), 2))
    path = tmp_path / "square.ply"
    save_surface(SurfaceMesh(V, s.faces), path)
    res = run_study([path], methods=METHODS, out_dir=tmp_path / "out", iterations=2, progress=False,
                    figures=False)
    assert res.data["inputs"][0]["original"] != study.data["inputs"][0]["original"]
    for m in ("odt", "smart_laplacian"):
        for mode in ("none", "flips"):
            assert res.run("square", m, mode)["quality"] != study.run("square", m, mode)["quality"]


# -- grading and labels ------------------------------------------------------------------
def test_grading_metrics():
    s = square_delaunay(n_interior=60, n_per_side=6, seed=1)
    same = grading_metrics(s.vertices, s.faces, s.vertices, s.faces)
    assert same["correlation"] == pytest.approx(1.0) and same["cv_ratio"] == pytest.approx(1.0)
    assert same["score"] == pytest.approx(1.0)
    scaled = grading_metrics(s.vertices, s.faces, 3.0 * s.vertices, s.faces)  # a size field scaled is kept
    assert scaled["score"] == pytest.approx(1.0)
    rng = np.random.default_rng(0)
    h = vertex_mean_edge_length(s.vertices, s.faces)
    V = s.vertices.copy()
    V[:, :2] += rng.normal(scale=0.3 * np.nanmean(h), size=(len(V), 2))
    noisy = grading_metrics(s.vertices, s.faces, V, s.faces)
    assert noisy["score"] < 0.9
    # hand-checked: a unit right triangle
    h = vertex_mean_edge_length(np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0]]), np.array([[0, 1, 2]]))
    assert h == pytest.approx([1.0, (1 + math.sqrt(2)) / 2, (1 + math.sqrt(2)) / 2])


def test_relative_labels():
    assert relative_labels([0.0, 0.5, 1.0]) == ["Poor", "Medium", "Good"]
    assert relative_labels([1.0, 2.0, 10.0], higher_is_better=False) == ["Good", "Good", "Poor"]
    assert relative_labels([2.0, 2.0]) == ["Good", "Good"]
    assert relative_labels([float("nan"), 1.0, 0.0]) == ["n/a", "Good", "Poor"]
    # seconds on a log scale: 10x slower is Medium between 1x and 100x
    assert relative_labels([0.1, 1.0, 10.0], higher_is_better=False, log=True) == ["Good", "Medium", "Poor"]
    assert relative_labels([0.1, 1.0, 10.0], higher_is_better=False) == ["Good", "Good", "Poor"]


# -- bad input ---------------------------------------------------------------------------
def test_missing_file_is_a_clear_error(tmp_path):
    with pytest.raises(MeshInputError, match="nope.ply: file does not exist"):
        run_study([tmp_path / "nope.ply"], out_dir=tmp_path / "o", progress=False)


def test_open_surface_for_tets_is_a_clear_error(files, tmp_path):
    with pytest.raises(MeshInputError, match=r"patch\.ply.*not closed"):
        run_study([files["open"]], tets=True, out_dir=tmp_path / "o", progress=False)
    with pytest.raises(MeshInputError, match="volume factor must be a positive number"):
        run_study([files["planar"]], tets=True, volume_factor=0.0, out_dir=tmp_path / "o", progress=False)


@pytest.mark.shared
def test_degenerate_surface_is_a_clear_error(shared_meshes, tmp_path):
    bad = shared_meshes / "bad" / "wallhole_degenerate.obj"
    with pytest.raises(MeshInputError, match=r"wallhole_degenerate\.obj.*zero-area faces"):
        run_study([bad], out_dir=tmp_path / "o", progress=False)


def test_unknown_method_and_bad_iterations(files, tmp_path):
    with pytest.raises(FilterError, match="unknown smoothing method 'lloyd'; known methods: .*odt"):
        run_study([files["planar"]], methods="odt,lloyd", out_dir=tmp_path / "o", progress=False)
    with pytest.raises(FilterError, match="iterations must be >= 1"):
        run_study([files["planar"]], iterations=0, out_dir=tmp_path / "o", progress=False)


def test_cli(files, tmp_path):
    from meshlab_smooth.cli.main import main

    out = tmp_path / "cli"
    assert main(["study", str(files["planar"]), "--methods", "smart_laplacian", "--methods", "odt",
                 "--iterations", "1", "--out", str(out), "--no-figures", "-q"]) == 0
    data = json.loads((out / "results.json").read_text())
    assert [(r["method"], r["flip_mode"]) for r in data["runs"]] == [
        ("smart_laplacian", "none"), ("smart_laplacian", "flips"), ("odt", "none"), ("odt", "flips")]
    assert "--methods smart_laplacian,odt" in (out / "report.md").read_text()
    # a fresh process, as a user runs it: one line on stderr, exit code 2, no traceback
    code = "import sys; from meshlab_smooth.cli.main import main; sys.exit(main())"
    proc = subprocess.run([sys.executable, "-c", code, "study", str(files["open"]), "--tets",
                           "--out", str(tmp_path / "x"), "-q"], capture_output=True, text=True)
    assert proc.returncode == 2
    assert proc.stderr.count("\n") == 1 and "Traceback" not in proc.stderr
    assert "patch.ply" in proc.stderr and "not closed" in proc.stderr
