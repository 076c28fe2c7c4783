"""Typed filter parameters that mirror MeshLab's ``Rich*`` parameter classes.

A :class:`Param` knows its pymeshlab-style name (lower case, as pymeshlab's
``apply_filter`` expects it), its MeshLab type (``RichBool``, ``RichInt``,
``RichFloat``, ``RichEnum``, ``RichAbsPerc``, ``RichString``, ``RichSaveFile``,
``RichOpenFile``), a default, and a description. It converts a user value into
the value the filter function receives, and writes/reads itself as a
``<Param .../>`` element of a MeshLab filter script.

``RichAbsPerc`` follows MeshLab: the value is an absolute length, or a
percentage of the current mesh's bounding-box diagonal given as
``pymeshlab.PercentageValue(p)``; the filter function always receives the
absolute length, and scripts store the absolute length (as MeshLab does).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Sequence

import pymeshlab

from ..errors import FilterError

#: MeshLab parameter types this module knows how to validate and write.
RICH_TYPES = (
    "RichBool",
    "RichInt",
    "RichFloat",
    "RichEnum",
    "RichAbsPerc",
    "RichString",
    "RichSaveFile",
    "RichOpenFile",
)

_NOT_GIVEN = object()


@dataclass(frozen=True)
class Param:
    """One filter parameter.

    Parameters
    ----------
    name : str
        pymeshlab-style keyword (lower case, no spaces).
    rich_type : str
        One of :data:`RICH_TYPES`.
    default : Any
        Default value. For ``RichAbsPerc`` a float (absolute) or a
        ``pymeshlab.PercentageValue``; ``None`` means "required".
    description : str
        Short label (MeshLab's ``description`` attribute).
    tooltip : str
        Longer help (MeshLab's ``tooltip`` attribute); defaults to the description.
    choices : sequence of str
        Allowed values of a ``RichEnum``, in index order.
    minimum, maximum : float or None
        Inclusive bounds for numeric parameters (``None``: unbounded).
    """

    name: str
    rich_type: str
    default: Any
    description: str
    tooltip: str = ""
    choices: tuple[str, ...] = field(default_factory=tuple)
    minimum: float | None = None
    maximum: float | None = None

    def __post_init__(self) -> None:
        if self.rich_type not in RICH_TYPES:
            raise ValueError(f"unknown MeshLab parameter type {self.rich_type!r}")
        if self.rich_type == "RichEnum" and not self.choices:
            raise ValueError(f"enum parameter {self.name!r} needs choices")

    # -- constructors named after MeshLab's classes --------------------------------
    @classmethod
    def bool(cls, name: str, default: bool, description: str, tooltip: str = "") -> "Param":
        return cls(name, "RichBool", bool(default), description, tooltip)

    @classmethod
    def int(cls, name: str, default: int, description: str, tooltip: str = "",
            minimum: float | None = None, maximum: float | None = None) -> "Param":
        return cls(name, "RichInt", default, description, tooltip, minimum=minimum, maximum=maximum)

    @classmethod
    def float(cls, name: str, default: float, description: str, tooltip: str = "",
              minimum: float | None = None, maximum: float | None = None) -> "Param":
        return cls(name, "RichFloat", default, description, tooltip, minimum=minimum, maximum=maximum)

    @classmethod
    def enum(cls, name: str, choices: Sequence[str], default: str, description: str,
             tooltip: str = "") -> "Param":
        choices = tuple(choices)
        if default not in choices:
            raise ValueError(f"default {default!r} of {name!r} is not one of {choices}")
        return cls(name, "RichEnum", default, description, tooltip, choices=choices)

    @classmethod
    def abs_perc(cls, name: str, default: Any, description: str, tooltip: str = "",
                 minimum: float | None = 0.0) -> "Param":
        return cls(name, "RichAbsPerc", default, description, tooltip, minimum=minimum)

    @classmethod
    def string(cls, name: str, default: str, description: str, tooltip: str = "") -> "Param":
        return cls(name, "RichString", default, description, tooltip)

    @classmethod
    def save_file(cls, name: str, default: str | None, description: str, tooltip: str = "") -> "Param":
        return cls(name, "RichSaveFile", default, description, tooltip)

    @classmethod
    def open_file(cls, name: str, default: str | None, description: str, tooltip: str = "") -> "Param":
        return cls(name, "RichOpenFile", default, description, tooltip)

    # -- conversion ------------------------------------------------------------
    @property
    def python_type(self) -> str:
        return {
            "RichBool": "bool",
            "RichInt": "int",
            "RichFloat": "float",
            "RichEnum": "str",
            "RichAbsPerc": "PercentageValue",
            "RichString": "str",
            "RichSaveFile": "str",
            "RichOpenFile": "str",
        }[self.rich_type]

    def convert(self, value: Any, filter_name: str, diagonal: float | None) -> Any:
        """Return ``value`` as the filter function receives it, or raise FilterError.

        ``diagonal`` is the current mesh's bounding-box diagonal, needed to turn a
        percentage into an absolute length (``None`` when no mesh is loaded).
        """
        where = f"filter '{filter_name}': parameter '{self.name}'"
        t = self.rich_type
        if value is None:
            raise FilterError(f"{where} is required")
        if t == "RichBool":
            if isinstance(value, str) and value.lower() in ("true", "false"):
                return value.lower() == "true"
            if isinstance(value, bool) or (isinstance(value, int) and value in (0, 1)):
                return bool(value)
            raise FilterError(f"{where} expects a bool, got {_value_text(value)}")
        if t == "RichInt":
            out = _as_int(value)
            if out is None:
                raise FilterError(f"{where} expects an integer, got {_value_text(value)}")
            return self._check_range(out, where)
        if t == "RichFloat":
            out = _as_float(value)
            if out is None or not math.isfinite(out):
                raise FilterError(f"{where} expects a finite number, got {_value_text(value)}")
            return self._check_range(out, where)
        if t == "RichEnum":
            if isinstance(value, str):
                for choice in self.choices:
                    if choice.lower() == value.lower():
                        return choice
            elif _as_int(value) is not None and 0 <= _as_int(value) < len(self.choices):
                return self.choices[_as_int(value)]
            raise FilterError(f"{where} must be one of {list(self.choices)}, got {_value_text(value)}")
        if t == "RichAbsPerc":
            if isinstance(value, pymeshlab.PercentageValue):
                if diagonal is None:
                    raise FilterError(f"{where}: a percentage needs a current mesh")
                if not math.isfinite(diagonal):
                    raise FilterError(f"{where}: {value.value():g}% of the current mesh's bounding-box diagonal "
                                      f"({diagonal}) is not a length")
                out = value.value() / 100.0 * diagonal
            elif isinstance(value, pymeshlab.PureValue):
                out = float(value.value())
            else:
                out = _as_float(value)
                if out is None:
                    raise FilterError(f"{where} expects a length or pymeshlab.PercentageValue, got {_value_text(value)}")
            if not math.isfinite(out):
                raise FilterError(f"{where} must be finite, got {_value_text(value)}")
            return self._check_range(out, where)
        # strings and file names
        if not isinstance(value, (str, bytes)) and not hasattr(value, "__fspath__"):
            raise FilterError(f"{where} expects a string, got {_value_text(value)}")
        return str(value if not isinstance(value, bytes) else value.decode())

    def _check_range(self, value: Any, where: str) -> Any:
        if self.minimum is not None and value < self.minimum:
            raise FilterError(f"{where} must be >= {self.minimum}, got {value}")
        if self.maximum is not None and value > self.maximum:
            raise FilterError(f"{where} must be <= {self.maximum}, got {value}")
        return value

    def default_text(self) -> str:
        """The default as pymeshlab's ``print_filter_parameter_list`` shows it."""
        d = self.default
        if isinstance(d, pymeshlab.PercentageValue):
            return f"{d.value():g}%"
        if d is None:
            return "(required)"
        return repr(d)

    # -- MeshLab XML -----------------------------------------------------------
    def xml_attributes(self, value: Any, diagonal: float | None) -> dict[str, str]:
        """Attributes of the ``<Param>`` element that stores ``value`` (already converted)."""
        attrs = {
            "name": self.name,
            "type": self.rich_type,
            "description": self.description,
            "tooltip": self.tooltip or self.description,
        }
        t = self.rich_type
        if t == "RichBool":
            attrs["value"] = "true" if value else "false"
        elif t == "RichInt":
            attrs["value"] = str(int(value))
        elif t in ("RichFloat", "RichAbsPerc"):
            attrs["value"] = repr(float(value))
            if t == "RichAbsPerc":
                attrs["min"] = "0"
                attrs["max"] = repr(float(diagonal)) if diagonal else "0"
        elif t == "RichEnum":
            attrs["value"] = str(self.choices.index(value))
            attrs["enum_cardinality"] = str(len(self.choices))
            for i, choice in enumerate(self.choices):
                attrs[f"enum_val{i}"] = choice
        else:
            attrs["value"] = str(value)
        return attrs

    def from_xml(self, attrs: dict[str, str], filter_name: str) -> Any:
        """Value stored by a ``<Param>`` element, as accepted by :meth:`convert`."""
        if "value" not in attrs:
            raise FilterError(f"filter '{filter_name}': parameter '{self.name}' has no value attribute")
        raw = attrs["value"]
        if self.rich_type == "RichEnum":
            index = _as_int(raw)
            if index is not None:
                return index
        return raw


def _as_int(value: Any) -> int | None:
    if isinstance(value, bool):
        return None
    if isinstance(value, int):
        return value
    if isinstance(value, float) and value.is_integer():
        return int(value)
    if isinstance(value, str):
        try:
            return int(value.strip())
        except ValueError:
            return None
    try:  # numpy integers
        import numpy as np

        if isinstance(value, np.integer):
            return int(value)
    except ImportError:  # pragma: no cover
        pass
    return None


def _value_text(value: Any) -> str:
    """``value`` as a message shows it (pymeshlab's value classes have no readable repr)."""
    if isinstance(value, pymeshlab.PercentageValue):
        return f"PercentageValue({value.value():g})"
    if isinstance(value, pymeshlab.PureValue):
        return f"PureValue({value.value():g})"
    return repr(value)


def _as_float(value: Any) -> float | None:
    if isinstance(value, bool):
        return None
    try:
        return float(value)
    except (TypeError, ValueError):
        return None
