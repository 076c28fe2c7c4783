"""``filter_list`` and ``print_filter_parameter_list``, like pymeshlab's, over native and our filters."""

from __future__ import annotations

import pymeshlab

from ..errors import FilterError
from . import native
from .registry import closest_filter_names, get_filter, our_filters


def filter_list() -> list[str]:
    """Names of every filter a ``meshlab_smooth.MeshSet`` accepts: pymeshlab's, then ours."""
    return list(pymeshlab.filter_list()) + [s.name for s in our_filters()]


def filter_parameter_list_text(filter_name: str) -> str:
    """The parameter listing of ``filter_name`` (ours or native) as text."""
    spec = get_filter(filter_name)
    if spec is not None:
        return spec.parameter_list_text()
    if filter_name not in pymeshlab.filter_list():
        close = closest_filter_names(filter_name)
        hint = f"; did you mean {', '.join(close)}?" if close else ""
        raise FilterError(f"unknown filter '{filter_name}'{hint}")
    values = native.native_parameter_defaults(filter_name)
    lines = [f"{filter_name} filter - list of parameter names:"]
    if values is None:
        lines.append("\t(pymeshlab cannot list them without suitable meshes loaded)")
    for key, value in (values or {}).items():
        shown = f"{value.value():g}%" if isinstance(value, pymeshlab.PercentageValue) else repr(value)
        lines.append(f"\t{key} : {type(value).__name__} = {shown}")
    lines.append("(defaults computed on a 1x1x1 cube, as pymeshlab documents them; percentages and "
                 "mesh-dependent values follow the input mesh)")
    return "\n".join(lines)


def print_filter_parameter_list(filter_name: str) -> None:
    """Print the parameters of ``filter_name`` (ours or native) with their defaults."""
    print(filter_parameter_list_text(filter_name))
