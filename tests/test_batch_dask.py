"""Batch cleanup on a Dask LocalCluster started by the test (no external service)."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from meshlab_smooth import MeshLabSmoothError
from meshlab_smooth.batch import run_batch
from meshlab_smooth.cli.main import main

from test_batch import GOOD, check_mix, leftovers, make_inputs, script  # noqa: F401 (script: fixture)

distributed = pytest.importorskip("dask.distributed", reason="dask[distributed] not installed")


@pytest.fixture(scope="module")
def cluster():
    # threads in this process: quick to start, and enough to exercise the Client path
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as c:
        yield c


@pytest.fixture
def inputs(tmp_path) -> Path:
    return make_inputs(tmp_path / "in")


def test_dask_cluster_mix_of_good_and_bad_meshes_matches_local(cluster, inputs, script, tmp_path):
    out = tmp_path / "out"
    report = run_batch(inputs, script, out, scheduler=cluster.scheduler_address, progress=False)
    check_mix(report, inputs, out)
    assert report.engine == f"dask: {cluster.scheduler_address}"
    local = run_batch(inputs, script, tmp_path / "local", workers=0, progress=False)
    for x, y in zip(report.results, local.results):
        assert (x.input, x.status, x.error, x.after) == (y.input, y.status, y.error, y.after)


def test_dask_resume_and_force(cluster, inputs, script, tmp_path):
    out = tmp_path / "out"
    with distributed.Client(cluster) as client:  # a Client of the caller's is used and left open
        run_batch(inputs, script, out, scheduler=client, progress=False)
        again = run_batch(inputs, script, out, scheduler=client, progress=False)
        assert again.counts == {"ok": 0, "failed": 3, "skipped": 3, "interrupted": 0}
        forced = run_batch(inputs, script, out, scheduler=client, progress=False, force=True)
        assert forced.counts["ok"] == 3
        assert client.status == "running"
    assert leftovers(out) == []


def test_cli_with_scheduler(cluster, inputs, script, tmp_path, capsys):
    code = main(["batch", str(inputs), "-s", str(script), "--out", str(tmp_path / "out"),
                 "--scheduler", cluster.scheduler_address, "-q"])
    err = capsys.readouterr().err
    assert code == 1 and "3 of 6 meshes failed" in err
    # the script's per-face quality enables face colour (as MeshLab's own quality filters do),
    # so an OBJ output comes with its material file
    assert sorted(p.name for p in (tmp_path / "out").rglob("*") if p.is_file()) == sorted(
        [Path(g).name for g in GOOD] + [Path(g).name + ".mtl" for g in GOOD if g.endswith(".obj")]
        + ["summary.csv", "summary.json"])


def test_unreachable_scheduler_and_missing_dask_are_user_errors(inputs, script, tmp_path, monkeypatch):
    with pytest.raises(MeshLabSmoothError, match="cannot connect to the Dask scheduler"):
        run_batch(inputs, script, tmp_path / "out", scheduler="tcp://127.0.0.1:1", connect_timeout=0.5,
                  progress=False)
    monkeypatch.setitem(sys.modules, "dask.distributed", None)  # import fails as if not installed
    with pytest.raises(MeshLabSmoothError, match=r"pip install 'meshlab_smooth\[dask\]'"):
        run_batch(inputs, script, tmp_path / "out", scheduler="tcp://127.0.0.1:1", progress=False)
