"""What we need to know about pymeshlab's native filters to replay MeshLab scripts.

A MeshLab ``.mlx`` script names filters by their MeshLab display name
("Laplacian Smooth") and parameters by MeshLab's names ("stepSmoothNum").
pymeshlab calls the same filter ``apply_coord_laplacian_smoothing`` with the
keyword ``stepsmoothnum``. pymeshlab derives its old names from the display name
(lower case, runs of other characters as ``_``) and maps old to new names in
the ``keys.txt`` file shipped in its wheel; parameter keywords are MeshLab's
names in lower case. This module uses exactly that rule, and converts the
``<Param>`` values of each MeshLab type into what ``apply_filter`` accepts.
"""

from __future__ import annotations

import functools
import re
from pathlib import Path
from typing import Any

import numpy as np
import pymeshlab

from ..errors import FilterScriptError
from ..io.surface import MESHLAB_LOCK


def _normalise(display_name: str) -> str:
    return re.sub(r"[^0-9a-z]+", "_", display_name.lower()).strip("_")


@functools.lru_cache(maxsize=1)
def _old_to_new() -> dict[str, str]:
    keys = Path(pymeshlab.__file__).with_name("keys.txt")
    table: dict[str, str] = {}
    if keys.exists():
        for line in keys.read_text().splitlines():
            parts = line.split()
            if len(parts) == 2:
                table[parts[0]] = parts[1]
    return table


@functools.lru_cache(maxsize=1)
def native_names() -> frozenset[str]:
    return frozenset(pymeshlab.filter_list())


def native_name_for_display(display_name: str) -> str | None:
    """pymeshlab name of the native filter with this MeshLab display name, or None.

    Also accepts a pymeshlab name given directly.
    """
    if display_name in native_names():
        return display_name
    old = _normalise(display_name)
    table = _old_to_new()
    new = table.get(old, old)
    if new in native_names():
        return new
    # A few keys.txt entries are stale: MeshLab corrected a spelling in both the
    # display name and the pymeshlab name ("coherentely" -> "coherently"), and the
    # key still maps the old spelling to the old name. Only for those stale entries
    # accept a near-identical spelling, so a typo in a script is still an error.
    import difflib

    def near(name: str, candidates) -> str | None:
        close = difflib.get_close_matches(name, list(candidates), n=2, cutoff=0.95)
        return close[0] if len(close) == 1 else None

    stale = [k for k, v in table.items() if v not in native_names()]
    key = near(old, stale)
    return near(table[key], native_names()) if key else None


def closest_native_names(display_name: str, n: int = 3) -> list[str]:
    """pymeshlab names of the native filters whose display names are closest to ``display_name``."""
    import difflib

    table = _old_to_new()
    keys = sorted(set(table) | set(native_names()))
    close = difflib.get_close_matches(_normalise(display_name), keys, n=n, cutoff=0.6)
    return [table.get(k, k) for k in close]


@functools.lru_cache(maxsize=None)
def native_parameter_defaults(filter_name: str) -> dict[str, Any] | None:
    """Default keyword values of a native filter, or None when pymeshlab cannot list them here.

    pymeshlab lists defaults only with a mesh loaded, so we ask a scratch MeshSet
    holding a unit cube (the same mesh pymeshlab's own documentation uses).
    """
    with MESHLAB_LOCK:  # MeshLab's filters share state between threads
        ms = pymeshlab.MeshSet()
        ms.create_cube()
        try:
            return dict(ms.filter_parameter_values(filter_name))
        except Exception:  # filters needing several meshes, rasters, ...
            return None


def native_parameter_names(filter_name: str) -> frozenset[str] | None:
    """Keyword names of a native filter, or None when pymeshlab cannot list them here."""
    defaults = native_parameter_defaults(filter_name)
    return None if defaults is None else frozenset(defaults)


def convert_native_param(filter_name: str, attrs: dict[str, str]) -> tuple[str, Any]:
    """(keyword, value) for one ``<Param>`` of a native filter in a script."""
    name = attrs.get("name")
    kind = attrs.get("type")
    if not name or not kind:
        raise FilterScriptError(f"filter '{filter_name}': a <Param> has no name or type attribute")
    key = name.lower()
    where = f"filter '{filter_name}': parameter '{name}' ({kind})"
    try:
        if kind == "RichBool":
            value = attrs["value"].strip().lower()
            if value not in ("true", "false"):
                raise ValueError(value)
            return key, value == "true"
        if kind == "RichInt" or kind == "RichMesh":
            return key, int(attrs["value"])
        if kind in ("RichFloat", "RichDynamicFloat"):
            return key, float(attrs["value"])
        if kind == "RichAbsPerc":
            return key, pymeshlab.PureValue(float(attrs["value"]))
        if kind == "RichEnum":
            index = int(attrs["value"])
            label = attrs.get(f"enum_val{index}")
            return key, label if label is not None else index
        if kind in ("RichString", "RichOpenFile", "RichSaveFile"):
            return key, attrs["value"]
        if kind == "RichColor":
            rgba = [int(float(attrs[c])) for c in ("r", "g", "b", "a")]
            return key, pymeshlab.Color(*rgba)
        if kind in ("RichPosition", "RichPoint3f", "RichDirection"):
            return key, np.array([float(attrs[c]) for c in ("x", "y", "z")])
        if kind == "RichMatrix44f":
            vals = [float(attrs[f"val{i}"]) for i in range(16)]
            return key, np.array(vals).reshape(4, 4)
    except (KeyError, ValueError) as exc:
        raise FilterScriptError(f"{where} has an invalid value: {exc}") from None
    raise FilterScriptError(f"{where}: parameter type '{kind}' is not supported")
