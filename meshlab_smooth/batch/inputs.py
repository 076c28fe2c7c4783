"""Expand batch inputs (files, globs, directories, list files) into mesh files and output names.

An input is one of

* a file: taken as named, whatever its extension (a file that cannot be read
  becomes a failed entry of the batch, not a stop);
* a directory: scanned recursively for files whose extension is in
  :data:`meshlab_smooth.io.surface.READ_EXTENSIONS` (hidden files and folders,
  those starting with ".", are skipped);
* a glob (``*``, ``?``, ``[...]``; ``**`` crosses folders): its matches, mesh
  files only (MeshLab projects too when the glob ends in ``.mlp``), folders among
  them scanned as above;
* a list file: ``@list.txt`` or any ``.txt`` file, one input per line (blank
  lines and lines starting with ``#`` skipped), relative entries taken from the
  list file's folder. Entries may be files, globs, directories or list files;
  an entry naming a missing file is kept (and fails in the batch), so one stale
  line does not stop a long list.

Duplicates (the same file reached twice, through symlinks too) are removed,
the first occurrence kept. The output layout keeps the inputs' relative layout:
every input has a root (a directory input itself, a glob's folder before its
first wildcard, a file's folder) and output names are paths relative to the
deepest folder that contains every root. ``scans/a scans/b`` gives ``a/...``
and ``b/...``; a single directory gives the layout inside it.
"""

from __future__ import annotations

import fnmatch
import glob as globlib
import os
from dataclasses import dataclass
from pathlib import Path, PurePath
from typing import Iterable, Sequence

from ..errors import MeshInputError
from ..io.project import is_project
from ..io.surface import READ_EXTENSIONS

_MAGIC = set("*?[")


@dataclass(frozen=True)
class InputFile:
    """One mesh of a batch."""

    source: Path  #: absolute path of the input (not resolved through symlinks)
    rel: PurePath  #: output path relative to the output folder (before any --format change)


def _has_magic(text: str) -> bool:
    return any(c in _MAGIC for c in text)


def _is_list_file(text: str) -> bool:
    return text.startswith("@") or (text.lower().endswith(".txt") and not _has_magic(text))


def _is_mesh_name(name: str, pattern: str | None) -> bool:
    if pattern is not None:
        return fnmatch.fnmatch(name, pattern)
    ext = os.path.splitext(name)[1].lower().lstrip(".")
    return ext in READ_EXTENSIONS


def _glob_root(pattern: str) -> str:
    parts = Path(pattern).parts
    head = []
    for part in parts:
        if _has_magic(part):
            break
        head.append(part)
    return os.path.abspath(os.path.join(*head)) if head else os.getcwd()


def _inside(path: str, folder: str | None) -> bool:
    return folder is not None and (path == folder or path.startswith(folder + os.sep))


class _Collector:
    def __init__(self, pattern: str | None, exclude: str | None) -> None:
        self.pattern = pattern
        self.exclude = exclude  # resolved output folder: never read our own outputs back
        self.found: list[tuple[str, str]] = []  # (absolute file, root folder)
        self.seen: set[str] = set()
        self.list_files: set[str] = set()

    def add_file(self, path: str, root: str, named: bool = False) -> None:
        key = os.path.realpath(path)
        # a file named explicitly is taken even in the excluded folder (the batch then
        # refuses to overwrite it); found by a scan or glob, it is left out
        if key in self.seen or (not named and _inside(key, self.exclude)):
            return
        self.seen.add(key)
        self.found.append((os.path.abspath(path), root))

    def add_directory(self, folder: str, root: str) -> None:
        if _inside(os.path.realpath(folder), self.exclude):
            return
        for dirpath, dirnames, filenames in os.walk(folder):
            dirnames[:] = sorted(d for d in dirnames if not d.startswith(".")
                                 and not _inside(os.path.realpath(os.path.join(dirpath, d)), self.exclude))
            for name in sorted(filenames):
                if not name.startswith(".") and _is_mesh_name(name, self.pattern):
                    self.add_file(os.path.join(dirpath, name), root)

    def add(self, item: str, base: str, from_list: bool) -> bool:
        """Add one input; return False if it names nothing (a plain missing path)."""
        if _is_list_file(item):
            self.add_list(item[1:] if item.startswith("@") else item, base)
            return True
        path = item if os.path.isabs(item) else os.path.join(base, item)
        if _has_magic(item):
            root = _glob_root(path)
            for match in sorted(globlib.glob(path, recursive=True)):
                if os.path.isdir(match):
                    self.add_directory(match, root)
                elif _is_mesh_name(os.path.basename(match), self.pattern) or (
                        is_project(match) and is_project(item)):  # "*.mlp" asks for projects
                    self.add_file(match, root)
            return True
        if os.path.isdir(path):
            self.add_directory(path, os.path.abspath(path))
            return True
        if os.path.exists(path) or from_list:
            self.add_file(path, os.path.dirname(os.path.abspath(path)), named=True)
            return True
        return False

    def add_list(self, list_path: str, base: str) -> None:
        path = list_path if os.path.isabs(list_path) else os.path.join(base, list_path)
        key = os.path.realpath(path)
        if key in self.list_files:  # a list that names itself (or a cycle of lists)
            return
        self.list_files.add(key)
        try:
            text = Path(path).read_text(encoding="utf-8")
        except FileNotFoundError:
            raise MeshInputError(f"list file '{path}' not found") from None
        except (OSError, UnicodeDecodeError) as exc:
            raise MeshInputError(f"list file '{path}' cannot be read: {exc}") from None
        folder = os.path.dirname(os.path.abspath(path))
        for line in text.splitlines():
            entry = line.strip()
            if entry and not entry.startswith("#"):
                self.add(entry, folder, from_list=True)


def collect_inputs(inputs: str | os.PathLike | Sequence[str | os.PathLike],
                   pattern: str | None = None,
                   exclude: str | os.PathLike | None = None) -> list[InputFile]:
    """The mesh files named by ``inputs``, in order, without duplicates.

    Parameters
    ----------
    inputs : path or sequence of paths
        Files, directories, globs and list files (see the module docstring).
    pattern : str or None
        File-name glob (e.g. ``"*.ply"``) that selects files when scanning
        directories and glob matches. Default None: every readable mesh extension.
    exclude : path or None
        Folder whose contents directory scans and globs never take (the batch's
        output folder, so a second run does not read the first run's outputs).
        Files named one by one are still taken. Default None.

    Raises MeshInputError for an input that names no existing path and no glob,
    and for a list file that cannot be read.
    """
    items: Iterable = [inputs] if isinstance(inputs, (str, os.PathLike)) else inputs
    collector = _Collector(pattern, os.path.realpath(exclude) if exclude is not None else None)
    cwd = os.getcwd()
    for item in items:
        text = os.fspath(item)
        if not collector.add(text, cwd, from_list=False):
            raise MeshInputError(f"input '{text}': no such file, folder or glob match")
    if not collector.found:
        return []
    roots = sorted({root for _, root in collector.found})
    base = os.path.commonpath(roots)
    return [InputFile(Path(path), PurePath(os.path.relpath(path, base))) for path, _ in collector.found]
