"""Batch cleanup on local processes: good and bad meshes, summaries, resume, --force,
interrupted and killed runs, input expansion and the CLI's exit codes."""

from __future__ import annotations

import csv
import hashlib
import json
import os
import signal
import threading
import time
from pathlib import Path

import pymeshlab
import pytest

from meshlab_smooth import MeshInputError, MeshLabSmoothError, MeshSet
from meshlab_smooth.batch import collect_inputs, run_batch
from meshlab_smooth.cli.main import main
from meshlab_smooth.surface.convert import to_pymeshlab
from meshlab_smooth.samples import bumpy_torus_isosurface, jittered_patch, square_delaunay

GOOD = ("torus.ply", "sub/square.obj", "sub/deeper/patch.ply")
BAD = {  # name -> (content, words of the expected one-line error)
    "corrupt.ply": ("ply\nformat nonsense\n", "cannot read this mesh file"),
    "nan.obj": ("v 0 0 0\nv 1 nan 0\nv 0 1 0\nf 1 2 3\n", "non-finite"),
    "empty.obj": ("", "empty"),
}


def digest(path: Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def write_mesh(surface, path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    ms = pymeshlab.MeshSet()
    ms.add_mesh(to_pymeshlab(surface))
    ms.save_current_mesh(str(path))
    return path


def make_inputs(folder: Path) -> Path:
    write_mesh(bumpy_torus_isosurface(voxel_size=0.15), folder / GOOD[0])
    write_mesh(square_delaunay(n_interior=60, n_per_side=6), folder / GOOD[1])
    write_mesh(jittered_patch(n=8, seed=3), folder / GOOD[2])
    for name, (text, _) in BAD.items():
        (folder / name).write_text(text)
    return folder


@pytest.fixture
def inputs(tmp_path) -> Path:
    return make_inputs(tmp_path / "in")


@pytest.fixture
def script(tmp_path) -> Path:
    """Native cleaning filters plus our per-face quality, saved by MeshSet.save_filter_script."""
    ms = MeshSet()
    ms.create_sphere(subdiv=1)
    ms.clear_filter_script()
    ms.meshing_remove_duplicate_vertices()
    ms.meshing_remove_duplicate_faces()
    ms.meshing_remove_null_faces()
    ms.meshing_remove_unreferenced_vertices()
    ms.compute_scalar_by_triangle_quality_per_face(metric="radius_ratio")
    path = tmp_path / "clean.mlx"
    ms.save_filter_script(path)
    return path


def leftovers(folder: Path) -> list[Path]:
    """Temporary or hidden files and folders anywhere under ``folder``."""
    return [p for p in folder.rglob("*") if p.name.startswith(".") or ".tmp" in p.name or "batch-tmp" in p.name]


def by_name(report) -> dict[str, object]:
    return {Path(r.input).name: r for r in report.results}


def check_mix(report, inputs: Path, out: Path) -> None:
    results = by_name(report)
    assert len(report.results) == len(GOOD) + len(BAD)
    for rel in GOOD:
        r = results[Path(rel).name]
        assert r.status == "ok", r.error
        assert Path(r.output) == out / rel  # relative layout kept
        ms = pymeshlab.MeshSet()
        ms.load_new_mesh(r.output)
        if rel.endswith(".ply"):  # OBJ has no per-face quality
            assert ms.current_mesh().has_face_scalar()  # the script ran
        assert r.before["faces"] > 0 and r.after["faces"] == ms.current_mesh().face_number()
    for name, (_, words) in BAD.items():
        r = results[name]
        assert r.status == "failed" and words in r.error and name in r.error
        assert "\n" not in r.error and r.after is None
        assert not Path(r.output).exists()
    assert report.counts == {"ok": 3, "failed": 3, "skipped": 0, "interrupted": 0}
    assert report.exit_code == 1
    assert leftovers(out) == []


def test_local_pool_mix_of_good_and_bad_meshes(inputs, script, tmp_path):
    before = {p: digest(p) for p in inputs.rglob("*") if p.is_file()}
    out = tmp_path / "out"
    report = run_batch(inputs, script, out, workers=2, progress=False)
    check_mix(report, inputs, out)
    assert {p: digest(p) for p in inputs.rglob("*") if p.is_file()} == before  # inputs untouched

    rows = list(csv.DictReader((out / "summary.csv").open()))
    assert [Path(r["input"]).name for r in rows] == [Path(r.input).name for r in report.results]
    patch = next(r for r in rows if r["input"].endswith("patch.ply"))
    assert patch["status"] == "ok" and float(patch["seconds"]) > 0
    assert int(patch["before_faces"]) == 128 and 0 < float(patch["before_min_angle_min"]) < 60
    assert 0 <= float(patch["after_share_min_angle_lt_30"]) <= 1
    assert float(patch["after_radius_ratio_max"]) >= 1
    corrupt = next(r for r in rows if r["input"].endswith("corrupt.ply"))
    assert corrupt["status"] == "failed" and corrupt["after_faces"] == ""

    data = json.loads((out / "summary.json").read_text())
    assert data["counts"]["failed"] == 3 and len(data["meshes"]) == 6
    torus = next(m for m in data["meshes"] if m["input"].endswith("torus.ply"))
    assert torus["after"]["metrics"]["min_angle"]["min"] == torus["after_min_angle_min"]


def test_in_process_run_matches_pool_run(inputs, script, tmp_path):
    a = run_batch(inputs, script, tmp_path / "a", workers=0, progress=False)
    b = run_batch(inputs, script, tmp_path / "b", workers=2, progress=False)
    check_mix(a, inputs, tmp_path / "a")
    for x, y in zip(a.results, b.results):
        assert (x.status, x.error, x.after) == (y.status, y.error, y.after)


def test_resume_skips_finished_work_and_force_reruns(inputs, script, tmp_path):
    out = tmp_path / "out"
    first = run_batch(inputs, script, out, workers=0, progress=False)
    mtimes = {r.output: os.stat(r.output).st_mtime_ns for r in first.results if r.status == "ok"}

    again = run_batch(inputs, script, out, workers=0, progress=False)
    results = by_name(again)
    for rel in GOOD:
        r = results[Path(rel).name]
        assert r.status == "skipped" and r.seconds == 0
        assert r.after["faces"] == by_name(first)[Path(rel).name].after["faces"]  # carried over
    assert all(results[name].status == "failed" for name in BAD)  # no output: tried again
    assert {o: os.stat(o).st_mtime_ns for o in mtimes} == mtimes
    assert again.exit_code == 1 and again.counts["skipped"] == 3

    # an input newer than its output is processed again, the others still skipped
    square_out = out / GOOD[1]
    just_after = square_out.stat().st_mtime_ns + 1000
    os.utime(inputs / GOOD[1], ns=(just_after, just_after))
    third = by_name(run_batch(inputs, script, out, workers=0, progress=False))
    assert third["square.obj"].status == "ok" and square_out.stat().st_mtime_ns > just_after
    assert third["torus.ply"].status == third["patch.ply"].status == "skipped"

    # a script newer than the outputs makes every mesh stale
    just_after = max(os.stat(o).st_mtime_ns for o in mtimes) + 1000
    os.utime(script, ns=(just_after, just_after))
    fourth = run_batch(inputs, script, out, workers=0, progress=False)
    assert fourth.counts["skipped"] == 0 and fourth.counts["ok"] == 3
    mtimes = {r.output: os.stat(r.output).st_mtime_ns for r in fourth.results if r.status == "ok"}
    assert run_batch(inputs, script, out, workers=0, progress=False).counts["skipped"] == 3

    forced = run_batch(inputs, script, out, workers=0, progress=False, force=True)
    assert forced.counts == {"ok": 3, "failed": 3, "skipped": 0, "interrupted": 0}
    assert all(os.stat(r.output).st_mtime_ns > mtimes[r.output] for r in forced.results if r.status == "ok")


def _partial_write_then(action):
    """A MeshSet.save_current_mesh that writes half a file, then does ``action(path)``."""
    real = MeshSet.save_current_mesh

    def save(self, file_name, **kwargs):
        path = Path(file_name)
        if "square" not in path.name:
            return real(self, file_name, **kwargs)
        path.write_bytes(b"ply\nformat ascii 1.0\nelement vertex 100\n")  # half a header
        action(path)

    return save


def test_interrupt_during_write_leaves_previous_output_and_no_temp_files(inputs, script, tmp_path, monkeypatch):
    out = tmp_path / "out"
    run_batch(inputs, script, out, workers=0, progress=False)
    square_out = out / GOOD[1]
    good_bytes = square_out.read_bytes()

    def interrupt(path):
        raise KeyboardInterrupt

    monkeypatch.setattr(MeshSet, "save_current_mesh", _partial_write_then(interrupt))
    with pytest.raises(KeyboardInterrupt):
        run_batch(inputs, script, out, workers=0, progress=False, force=True)
    assert square_out.read_bytes() == good_bytes  # the old output, whole
    assert leftovers(out) == []
    data = json.loads((out / "summary.json").read_text())
    status = {Path(m["input"]).name: m["status"] for m in data["meshes"]}
    assert status["square.obj"] == "interrupted" and status["torus.ply"] == "ok"
    assert status["patch.ply"] == "interrupted"  # after square in input order: never run


def test_ctrl_c_with_worker_processes_kills_them_and_cleans_up(inputs, script, tmp_path, monkeypatch):
    # a shell's background job (`cmd &` without job control) starts with SIGINT ignored, and
    # Python then keeps it ignored: give the test the Ctrl-C a terminal user has
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        _ctrl_c_with_worker_processes(inputs, script, tmp_path, monkeypatch)
    finally:
        signal.signal(signal.SIGINT, previous)


def _ctrl_c_with_worker_processes(inputs, script, tmp_path, monkeypatch):
    out = tmp_path / "out"
    monkeypatch.setattr(MeshSet, "save_current_mesh", _partial_write_then(lambda path: time.sleep(60)))

    def press_ctrl_c_when_writing():
        deadline = time.time() + 30
        while time.time() < deadline:
            if any(p.name.startswith(".square") for p in out.rglob("*")):
                os.kill(os.getpid(), signal.SIGINT)
                return
            time.sleep(0.02)

    watcher = threading.Thread(target=press_ctrl_c_when_writing, daemon=True)
    watcher.start()
    start = time.time()
    with pytest.raises(KeyboardInterrupt):
        run_batch(inputs, script, out, workers=2, progress=False, mp_context="fork")
    watcher.join()
    assert time.time() - start < 50  # the sleeping worker was killed, not waited for
    assert not (out / GOOD[1]).exists()
    assert leftovers(out) == []
    status = {Path(m["input"]).name: m["status"] for m in json.loads((out / "summary.json").read_text())["meshes"]}
    assert status["square.obj"] == "interrupted"


def test_worker_killed_mid_write_fails_that_mesh_only(inputs, script, tmp_path, monkeypatch):
    out = tmp_path / "out"
    monkeypatch.setattr(MeshSet, "save_current_mesh",
                        _partial_write_then(lambda path: os.kill(os.getpid(), signal.SIGKILL)))
    report = run_batch(inputs, script, out, workers=2, progress=False, mp_context="fork")
    results = by_name(report)
    assert results["square.obj"].status == "failed"
    assert "worker process died" in results["square.obj"].error
    assert results["torus.ply"].status == results["patch.ply"].status == "ok"
    assert all(results[name].status == "failed" and "died" not in results[name].error for name in BAD)
    assert not (out / GOOD[1]).exists()
    assert leftovers(out) == []
    assert report.exit_code == 1


def test_collect_inputs_globs_lists_duplicates_and_layout(inputs, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (inputs / "notes.md").write_text("not a mesh")
    (inputs / ".hidden.ply").write_text("x")
    files = collect_inputs(["in"])
    rels = sorted(str(f.rel) for f in files)
    assert rels == sorted(list(GOOD) + list(BAD))  # notes.md and hidden files not taken
    # a glob (its folder is the root), a duplicate, and a list file with relative entries
    lst = tmp_path / "in" / "sub" / "list.txt"
    lst.write_text("# meshes\nsquare.obj\n\ndeeper/patch.ply\nmissing.ply\n")
    files = collect_inputs(["in/sub/**/*.ply", "in/sub/square.obj", "in/sub/square.obj", f"@{lst}"])
    assert [str(f.rel) for f in files] == ["deeper/patch.ply", "square.obj", "missing.ply"]
    assert all(f.source.is_absolute() for f in files)
    # two folders keep their names below the common parent
    (tmp_path / "other").mkdir()
    write_mesh(jittered_patch(n=2), tmp_path / "other" / "torus.ply")
    files = collect_inputs(["in", "other"], pattern="*.ply")
    assert sorted(str(f.rel) for f in files) == ["in/corrupt.ply", "in/sub/deeper/patch.ply",
                                                 "in/torus.ply", "other/torus.ply"]
    # the output folder is never read back
    files = collect_inputs(["in"], exclude=tmp_path / "in" / "sub")
    assert sorted(str(f.rel) for f in files) == sorted(["torus.ply"] + list(BAD))
    with pytest.raises(MeshInputError, match="no such file"):
        collect_inputs(["in/nothing.ply"])
    with pytest.raises(MeshInputError, match="list file"):
        collect_inputs(["@nolist.txt"])


def test_list_file_entries_and_format_option(inputs, script, tmp_path):
    lst = tmp_path / "meshes.txt"
    lst.write_text(f"{inputs / GOOD[0]}\n{inputs / GOOD[2]}\n{inputs / 'gone.ply'}\n")
    out = tmp_path / "out"
    report = run_batch([lst], script, out, workers=0, progress=False, out_format="stl")
    results = by_name(report)
    assert results["torus.ply"].status == "ok" and Path(results["torus.ply"].output).suffix == ".stl"
    assert Path(results["patch.ply"].output) == out / "sub" / "deeper" / "patch.stl"
    assert results["gone.ply"].status == "failed" and "not found" in results["gone.ply"].error


def test_user_mistakes_raise_before_any_work(inputs, script, tmp_path):
    out = tmp_path / "out"
    bad_script = tmp_path / "bad.mlx"
    bad_script.write_text('<FilterScript><filter name="Smooth Everything"/></FilterScript>')
    with pytest.raises(MeshLabSmoothError, match="unknown filter"):
        run_batch(inputs, bad_script, out, progress=False)
    assert not out.exists()
    (tmp_path / "empty").mkdir()
    with pytest.raises(MeshInputError, match="no mesh files"):
        run_batch(tmp_path / "empty", script, out, progress=False)
    blocker = tmp_path / "blocker"
    blocker.write_text("a file")
    with pytest.raises(MeshInputError, match="cannot be created"):
        run_batch(inputs, script, blocker / "out", progress=False)
    with pytest.raises(MeshInputError, match="would overwrite"):
        run_batch(inputs / GOOD[0], script, inputs, progress=False)
    with pytest.raises(MeshInputError, match="both be written"):
        run_batch([inputs / "torus.ply", _twin(inputs)], script, out, out_format="ply", progress=False)
    with pytest.raises(MeshLabSmoothError, match="workers"):
        run_batch(inputs, script, out, workers=-1, progress=False)


def _twin(inputs: Path) -> Path:
    """torus.obj next to torus.ply: both become torus.ply with --format ply."""
    twin = inputs / "torus.obj"
    twin.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    return twin


def run_cli(args, capsys):
    code = main(["batch"] + [str(a) for a in args])
    out = capsys.readouterr()
    return code, out.out, out.err


def test_cli_exit_codes(inputs, script, tmp_path, capsys):
    good = tmp_path / "good"
    write_mesh(jittered_patch(n=6), good / "a.ply")
    write_mesh(jittered_patch(n=6, seed=1), good / "b.ply")
    code, out, err = run_cli([good, "-s", script, "--out", tmp_path / "o1", "--workers", "0"], capsys)
    assert code == 0, err
    assert "2 meshes: 2 ok" in out and (tmp_path / "o1" / "a.ply").exists()
    code, out, err = run_cli([good, "-s", script, "--out", tmp_path / "o1", "--workers", "0", "-q"], capsys)
    assert code == 0 and out == "" and err == ""  # all skipped, quiet

    code, out, err = run_cli([inputs, "-s", script, "--out", tmp_path / "o2", "--workers", "1", "--quiet"], capsys)
    assert code == 1 and out == ""
    assert "3 of 6 meshes failed" in err and "corrupt.ply" in err

    bad = tmp_path / "bad.mlx"
    bad.write_text("<FilterScript><filter>")
    for args in ([inputs, "-s", bad, "--out", tmp_path / "o3"],
                 [tmp_path / "nothing", "-s", script, "--out", tmp_path / "o3"],
                 [inputs, "-s", script, "--out", script / "o3"]):
        code, out, err = run_cli(args, capsys)
        assert code == 2, err
        lines = err.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("meshlab-smooth: error:") and "Traceback" not in err
    assert not (tmp_path / "o3").exists()
    with pytest.raises(SystemExit) as info:  # argparse's own exit for a usage error
        run_cli([inputs, "-s", script, "--out", tmp_path / "o4", "--workers", "2",
                 "--scheduler", "tcp://localhost:1"], capsys)
    assert info.value.code == 2 and "not allowed with" in capsys.readouterr().err


@pytest.mark.shared
def test_shared_bad_meshes_are_recorded_and_left_untouched(shared_meshes, script, tmp_path):
    bad = shared_meshes / "bad"
    before = {p: digest(p) for p in bad.iterdir()}
    good = write_mesh(jittered_patch(n=6), tmp_path / "good" / "patch.ply")
    out = tmp_path / "out"
    report = run_batch([bad, good], script, out, workers=2, progress=False)
    assert {p: digest(p) for p in bad.iterdir()} == before
    results = by_name(report)
    assert set(results) == {p.name for p in bad.iterdir() if p.suffix in (".ply", ".stl", ".obj")} | {"patch.ply"}
    for r in report.results:
        assert r.status in ("ok", "failed") and "\n" not in r.error
        assert Path(r.output).is_relative_to(out)
        assert (r.status == "ok") == Path(r.output).exists()
    gear = results["cycloidal_nonmanifold.ply"]
    assert gear.before is not None and gear.before["nonmanifold_edges"] > 0
    wall = results["wallhole_degenerate.obj"]
    if wall.status == "ok":  # the cleaning script removes its zero-area triangles
        assert wall.before["degenerate_faces"] > 0 and wall.after["degenerate_faces"] == 0
    assert leftovers(out) == []
