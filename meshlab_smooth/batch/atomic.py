"""Atomic mesh output: write into a temporary folder beside the output, then rename.

Why a folder and not a single temporary file: pymeshlab writes companion files
named after the mesh (``mesh.obj`` comes with ``mesh.obj.mtl``, which the OBJ
names inside; a project ``session.mlp`` comes with its layer files
``session_<n>_<label>``), so the mesh must be written under its final name. The
temporary folder ``.NAME.TOKEN.batch-tmp`` sits in the output's own folder, so
``os.replace`` is a rename on one file system: a reader sees the old output or
the complete new one, never half a file. Companions are moved first and the
mesh last, so a mesh file present means its companions are too.

``TOKEN`` names one batch run; a worker killed mid-write leaves its temporary
folder behind, and the run that started it removes it (:func:`remove_temp_dir`),
as does the next run for temporary folders of earlier runs
(:func:`remove_stale_temp_dirs`).
"""

from __future__ import annotations

import os
import re
import shutil
from pathlib import Path
from typing import Iterable

from ..io.project import is_project

_SUFFIX = ".batch-tmp"
_STALE = re.compile(r"^\.(?P<name>.+)\.[0-9a-f]{8,32}" + re.escape(_SUFFIX) + "$")


def temp_dir_for(output: Path, token: str) -> Path:
    """The temporary folder where run ``token`` writes ``output`` before renaming it."""
    return output.parent / f".{output.name}.{token}{_SUFFIX}"


def save_atomically(ms, output: Path, token: str) -> None:
    """Save the current layer of ``ms`` (a meshlab_smooth MeshSet) to ``output`` atomically.

    Parameters
    ----------
    ms : meshlab_smooth.MeshSet
        Mesh set whose current layer is written (format from ``output``'s extension).
    output : Path
        Final path. Its folder is created if needed.
    token : str
        Hex id of the batch run (names the temporary folder).

    The temporary folder is removed on every exit, KeyboardInterrupt included.
    """
    output.parent.mkdir(parents=True, exist_ok=True)
    tmp = temp_dir_for(output, token)
    shutil.rmtree(tmp, ignore_errors=True)  # left by an attempt of this run that was killed
    tmp.mkdir()
    try:
        target = tmp / output.name
        if is_project(output):
            ms.save_project(target)  # its layer files are companions
        else:
            ms.save_current_mesh(target)
        for companion in sorted(p for p in tmp.iterdir() if p.name != output.name):
            os.replace(companion, output.parent / companion.name)
        os.replace(target, output)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def remove_temp_dir(output: Path, token: str) -> bool:
    """Remove run ``token``'s temporary folder for ``output``; return whether there was one."""
    tmp = temp_dir_for(output, token)
    if tmp.is_dir():
        shutil.rmtree(tmp, ignore_errors=True)
        return True
    return False


def remove_stale_temp_dirs(outputs: Iterable[Path]) -> int:
    """Remove temporary folders that earlier (killed) runs left for these outputs; return how many.

    Only folders named like ours for one of ``outputs`` are touched.
    """
    by_folder: dict[Path, set[str]] = {}
    for out in outputs:
        by_folder.setdefault(out.parent, set()).add(out.name)
    removed = 0
    for folder, names in by_folder.items():
        try:
            entries = list(os.scandir(folder))
        except OSError:  # folder not created yet: nothing stale in it
            continue
        for entry in entries:
            m = _STALE.match(entry.name)
            if m and m.group("name") in names and entry.is_dir(follow_symlinks=False):
                shutil.rmtree(entry.path, ignore_errors=True)
                removed += 1
    return removed
