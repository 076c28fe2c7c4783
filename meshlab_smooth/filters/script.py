"""MeshLab filter scripts (``.mlx``): read, check and write.

The format is MeshLab's own::

    <!DOCTYPE FilterScript>
    <FilterScript>
     <filter name="Laplacian Smooth">
      <Param type="RichInt" name="stepSmoothNum" value="3" description="..." tooltip="..."/>
     </filter>
    </FilterScript>

A script may mix native filters and ours. :func:`read_filter_script` checks the
whole script before anything runs: a missing file, bad XML, an unknown filter
(with the closest known names) or a bad parameter is a
:class:`~meshlab_smooth.errors.FilterScriptError` that says which.
"""

from __future__ import annotations

import os
import warnings
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..errors import FilterError, FilterScriptError
from . import native
from .registry import (
    FilterSpec,
    closest_filter_names,
    filter_by_display_name,
    former_display_name_note,
    get_filter,
)


@dataclass
class ScriptStep:
    """One ``<filter>`` of a script, resolved to a filter we can run."""

    filter_name: str  #: pymeshlab-style name passed to apply_filter
    display_name: str  #: the name written in the script
    params: dict[str, Any] = field(default_factory=dict)
    is_native: bool = True
    index: int = 0  #: position in the script, from 0


def read_filter_script(path: str | os.PathLike) -> list[ScriptStep]:
    """Parse and check the script at ``path``; return its steps in order."""
    path = Path(path)
    if not path.exists():
        raise FilterScriptError(f"filter script '{path}' does not exist")
    if path.is_dir():
        raise FilterScriptError(f"filter script '{path}' is a directory, not a file")
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise FilterScriptError(f"filter script '{path}' cannot be read: {exc}") from None
    return parse_filter_script(text, source=str(path))


def parse_filter_script(text: str, source: str = "<string>") -> list[ScriptStep]:
    """Parse and check script ``text``; ``source`` names it in error messages."""
    # ElementTree does not accept the DOCTYPE-less MeshLab header in every
    # version, and MeshLab itself writes "<!DOCTYPE FilterScript>": drop it.
    body = text.replace("<!DOCTYPE FilterScript>", "", 1)
    try:
        root = ET.fromstring(body)
    except ET.ParseError as exc:
        line, col = exc.position
        raise FilterScriptError(
            f"filter script '{source}' is not valid XML (line {line}, column {col}): {exc.msg if hasattr(exc, 'msg') else exc}"
        ) from None
    if root.tag != "FilterScript":
        raise FilterScriptError(
            f"filter script '{source}': the root element is <{root.tag}>, expected <FilterScript>")
    steps = []
    for index, elem in enumerate(root):
        if elem.tag != "filter":
            raise FilterScriptError(
                f"filter script '{source}': element {index + 1} is <{elem.tag}>, expected <filter>")
        steps.append(_parse_step(elem, index, source))
    return steps


def _parse_step(elem: ET.Element, index: int, source: str) -> ScriptStep:
    display = elem.get("name")
    where = f"filter script '{source}', filter {index + 1}"
    if not display:
        raise FilterScriptError(f"{where}: <filter> has no name attribute")
    ours = filter_by_display_name(display) or get_filter(display)
    params_xml = [dict(p.attrib) for p in elem if p.tag == "Param"]
    if ours is not None:
        note = former_display_name_note(display)
        if note:
            warnings.warn(f"{where}: '{display}' is the former name of '{ours.display_name}': {note}",
                          stacklevel=2)
        return ScriptStep(ours.name, display, _our_params(ours, params_xml, where), False, index)
    name = native.native_name_for_display(display)
    if name is None:
        close = list(dict.fromkeys(native.closest_native_names(display) + closest_filter_names(display)))[:4]
        hint = f"; closest known names: {', '.join(repr(c) for c in close)}" if close else ""
        raise FilterScriptError(f"{where}: unknown filter '{display}'{hint}")
    params: dict[str, Any] = {}
    known = native.native_parameter_names(name)
    for attrs in params_xml:
        try:
            key, value = native.convert_native_param(display, attrs)
        except FilterScriptError as exc:
            raise FilterScriptError(f"{where}: {exc}") from None
        if known is not None and key not in known:
            raise FilterScriptError(
                f"{where}: filter '{display}' has no parameter '{attrs.get('name')}'"
                f" (its parameters: {', '.join(sorted(known)) or 'none'})")
        params[key] = value
    return ScriptStep(name, display, params, True, index)


def _our_params(spec: FilterSpec, params_xml: list[dict[str, str]], where: str) -> dict[str, Any]:
    params: dict[str, Any] = {}
    for attrs in params_xml:
        pname = (attrs.get("name") or "").lower()
        param = spec.param(pname)
        if param is None:
            known = ", ".join(p.name for p in spec.params) or "none"
            raise FilterScriptError(
                f"{where}: filter '{spec.display_name}' has no parameter '{attrs.get('name')}'"
                f" (its parameters: {known})")
        try:
            raw = param.from_xml(attrs, spec.name)
            # AbsPerc values in a script are absolute lengths: no mesh needed to check them
            params[param.name] = param.convert(raw, spec.name, diagonal=None)
        except FilterError as exc:
            raise FilterScriptError(f"{where}: {exc}") from None
    return params


def write_filter_script(path: str | os.PathLike, elements: list[ET.Element]) -> None:
    """Write ``<filter>`` elements as a MeshLab script, in MeshLab's layout."""
    root = ET.Element("FilterScript")
    root.extend(elements)
    ET.indent(root, space=" ")
    text = "<!DOCTYPE FilterScript>\n" + ET.tostring(root, encoding="unicode") + "\n"
    path = Path(path)
    try:
        path.write_text(text, encoding="utf-8")
    except OSError as exc:
        raise FilterScriptError(f"cannot write filter script '{path}': {exc.strerror or exc}") from None


def our_filter_element(spec: FilterSpec, values: dict[str, Any], diagonal: float | None) -> ET.Element:
    """The ``<filter>`` element recording one run of our filter with ``values``."""
    elem = ET.Element("filter", {"name": spec.display_name})
    for param in spec.params:
        ET.SubElement(elem, "Param", param.xml_attributes(values[param.name], diagonal))
    return elem
