"""The meshlab-smooth command line: meshlabserver mode, quality, filters, and its errors."""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from meshlab_smooth.cli.main import main

SAMPLES = Path(__file__).resolve().parents[1] / "sample_meshes"


def run(args, capsys):
    code = main([str(a) for a in args])
    out = capsys.readouterr()
    return code, out.out, out.err


def digest(path: Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


@pytest.fixture
def torus(tmp_path):
    path = tmp_path / "torus.ply"
    shutil.copy(SAMPLES / "bumpy_torus.ply", path)
    return path


@pytest.fixture
def quality_script(tmp_path):
    from meshlab_smooth import MeshSet

    ms = MeshSet()
    ms.create_sphere(subdiv=1)
    ms.clear_filter_script()  # keep only what follows
    ms.meshing_remove_duplicate_vertices()
    ms.compute_scalar_by_triangle_quality_per_face(metric="radius_ratio")
    path = tmp_path / "quality.mlx"
    ms.save_filter_script(path)
    return path


def test_server_mode_runs_script_and_prints_before_after(torus, quality_script, tmp_path, capsys):
    out_path = tmp_path / "out.ply"
    before = digest(torus)
    code, out, err = run(["-i", torus, "-o", out_path, "-s", quality_script], capsys)
    assert code == 0, err
    assert "before" in out and "after" in out and "min_angle" in out
    assert out_path.exists() and digest(torus) == before
    import pymeshlab

    ms = pymeshlab.MeshSet()
    ms.load_new_mesh(str(out_path))
    assert ms.current_mesh().has_face_scalar()


def test_server_mode_json_and_saved_script(torus, quality_script, tmp_path, capsys):
    saved = tmp_path / "again.mlx"
    code, out, _ = run(["-i", torus, "-s", quality_script, "--json", "--save-script", saved], capsys)
    assert code == 0
    data = json.loads(out)
    assert data["before"]["faces"] == data["after"]["faces"] > 0
    assert "Per Face Quality: Verdict Triangle Metric" in saved.read_text()


def test_quality_command(torus, tmp_path, capsys):
    code, out, _ = run(["quality", torus, "--json", "--histogram", tmp_path / "h.png"], capsys)
    assert code == 0
    summary = json.loads(out)
    assert summary["faces"] > 1000 and 0 < summary["metrics"]["min_angle"]["min"] < 60
    assert (tmp_path / "h.png").read_bytes()[:4] == b"\x89PNG"
    code, out, _ = run(["quality", torus], capsys)
    assert code == 0 and "radius_ratio" in out


def test_quality_compares_two_meshes(torus, tmp_path, capsys):
    from meshlab_smooth import MeshSet

    ms = MeshSet()
    ms.load_new_mesh(torus)
    ms.apply_coord_laplacian_smoothing(stepsmoothnum=1)
    smoothed = tmp_path / "smoothed.ply"
    ms.save_current_mesh(smoothed)
    code, out, _ = run(["quality", torus, smoothed, "--json", "--histogram", tmp_path / "ba.png"], capsys)
    assert code == 0
    data = json.loads(out)
    assert data["before"]["faces"] == data["after"]["faces"]
    assert data["before"]["metrics"]["min_angle"]["mean"] != data["after"]["metrics"]["min_angle"]["mean"]
    assert (tmp_path / "ba.png").stat().st_size > 1000


def test_filters_command(capsys):
    code, out, _ = run(["filters"], capsys)
    assert code == 0 and "compute_scalar_by_triangle_quality_per_face" in out
    code, out, _ = run(["filters", "compute_scalar_by_triangle_quality_per_face"], capsys)
    assert code == 0 and "metric : str" in out
    code, out, _ = run(["filters", "apply_coord_laplacian_smoothing"], capsys)
    assert code == 0 and "stepsmoothnum" in out


@pytest.mark.parametrize("case", [
    "missing_input", "unknown_extension", "corrupt", "empty", "nan", "unknown_filter_name",
    "missing_script", "bad_xml", "unknown_filter_in_script", "bad_param", "output_not_writable",
    "output_folder_missing", "bad_output_extension",
])
def test_user_mistakes_are_one_line_errors_with_code_2(case, torus, quality_script, tmp_path, capsys):
    args = {
        "missing_input": ["-i", tmp_path / "nope.ply", "-s", quality_script],
        "unknown_extension": ["-i", _file(tmp_path / "m.xyzw", "x"), "-s", quality_script],
        "corrupt": ["-i", _file(tmp_path / "c.ply", "ply\ngarbage\n"), "-s", quality_script],
        "empty": ["-i", _file(tmp_path / "e.obj", "\n"), "-s", quality_script],
        "nan": ["-i", _file(tmp_path / "n.obj", "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n"), "-s", quality_script],
        "unknown_filter_name": ["filters", "compute_scalar_by_triangle_quality_per_fac"],
        "missing_script": ["-i", torus, "-s", tmp_path / "none.mlx"],
        "bad_xml": ["-i", torus, "-s", _file(tmp_path / "b.mlx", "<FilterScript><filter></FilterScript>")],
        "unknown_filter_in_script": ["-i", torus, "-s", _file(
            tmp_path / "u.mlx", '<FilterScript><filter name="Smooth Everything"/></FilterScript>')],
        "bad_param": ["-i", torus, "-s", _file(
            tmp_path / "p.mlx", '<FilterScript><filter name="Laplacian Smooth">'
            '<Param type="RichBool" name="Boundary" value="perhaps"/></filter></FilterScript>')],
        "output_not_writable": ["-i", torus, "-s", quality_script, "-o", _readonly_dir(tmp_path) / "o.ply"],
        "output_folder_missing": ["-i", torus, "-s", quality_script, "-o", tmp_path / "no" / "o.ply"],
        "bad_output_extension": ["-i", torus, "-s", quality_script, "-o", tmp_path / "o.docx"],
    }[case]
    before = digest(torus)
    code, out, err = run(args, capsys)
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("meshlab-smooth: error:"), err
    assert "Traceback" not in err
    assert digest(torus) == before


def _file(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


def _readonly_dir(tmp_path: Path) -> Path:
    d = tmp_path / "ro"
    d.mkdir()
    d.chmod(0o500)
    if os.access(d, os.W_OK):  # root ignores permissions: use a path that cannot be a folder
        f = tmp_path / "a_file"
        f.write_text("x")
        return f
    return d


def test_console_script_is_installed_and_exits_2_on_error(tmp_path):
    exe = Path(sys.executable).with_name("meshlab-smooth")
    if not exe.exists():
        pytest.skip("console script not installed in this environment (pip install -e . installs it)")
    proc = subprocess.run([str(exe), "quality", str(tmp_path / "none.ply")], capture_output=True, text=True)
    assert proc.returncode == 2
    assert proc.stderr.strip() == f"meshlab-smooth: error: {tmp_path / 'none.ply'}: file not found"
