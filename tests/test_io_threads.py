"""MeshLab's importers and exporters change the process's working directory while they work
(pymeshlab opens the bare file name after a chdir): loads and saves from several threads
(threaded Dask workers) go one at a time, behind ``io.surface.MESHLAB_LOCK``."""

from __future__ import annotations

import os
import threading

import pymeshlab

import meshlab_smooth as mls
from meshlab_smooth.io.surface import MESHLAB_LOCK
from meshlab_smooth.io.surface import save_surface as write_surface
from meshlab_smooth.samples.generators import jittered_patch, square_delaunay


def save_surface(mesh, path):
    path.parent.mkdir(parents=True, exist_ok=True)
    return write_surface(mesh, path)


def test_pymeshlab_changes_the_working_directory_while_loading(tmp_path):
    # the reason for the lock: if this stops holding, the lock can go
    path = save_surface(square_delaunay(n_interior=60, n_per_side=6), tmp_path / "sub" / "m.obj")
    seen, stop = set(), threading.Event()

    def watch():
        while not stop.is_set():
            seen.add(os.getcwd())

    t = threading.Thread(target=watch)
    t.start()
    for _ in range(30):
        pymeshlab.MeshSet().load_new_mesh(str(path))
    stop.set()
    t.join()
    assert str(path.parent) in seen


def test_loads_and_saves_wait_for_the_file_lock(tmp_path):
    path = save_surface(jittered_patch(n=8, seed=3), tmp_path / "a" / "m.obj")
    done = threading.Event()

    def work():
        ms = mls.MeshSet()
        ms.load_new_mesh(str(path))
        ms.save_current_mesh(str(tmp_path / "a" / "out.ply"))
        done.set()

    with MESHLAB_LOCK:
        t = threading.Thread(target=work)
        t.start()
        assert not done.wait(0.5)  # blocked while another thread does file I/O
    t.join(30)
    assert done.is_set() and (tmp_path / "a" / "out.ply").exists()


def test_concurrent_loads_from_different_folders(tmp_path):
    paths = [save_surface(m, tmp_path / f"d{k}" / "sub" / f"m{k}.obj")
             for k, m in enumerate((square_delaunay(n_interior=60, n_per_side=6), jittered_patch(n=8, seed=3)))]
    errors = []

    def work(path):
        try:
            for _ in range(20):
                ms = mls.MeshSet()
                ms.load_new_mesh(str(path))
                ms.save_current_mesh(str(path.with_name(f"out_{threading.get_ident()}.ply")))
        except Exception as exc:  # noqa: BLE001 - collected for the assertion
            errors.append(repr(exc))

    threads = [threading.Thread(target=work, args=(p,)) for p in paths * 2]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert errors == []
