"""The registry of meshlab_smooth filters.

Every smoother, flip, quality measure and tetrahedral operation of this package
is a *filter*: a function over a :class:`meshlab_smooth.MeshSet` with a
pymeshlab-style name, a MeshLab display name (the one written in ``.mlx``
scripts) and typed parameters. Registered filters become methods of
``meshlab_smooth.MeshSet`` and names accepted by its ``apply_filter``, next to
every native pymeshlab filter, and they are recorded in and replayed from
MeshLab filter scripts.

Writing a filter
----------------
Put it in a module of ``meshlab_smooth/filters/`` and add the module to
``FILTER_MODULES`` in ``meshlab_smooth/filters/__init__.py``::

    from .params import Param
    from .registry import register_filter

    @register_filter(
        name="compute_scalar_by_triangle_quality_per_face",   # pymeshlab naming
        display_name="Per Face Quality: Verdict Triangle Metric",  # MeshLab name, unique
        description="Compute a Verdict triangle quality metric per face ...",
        category="quality",
        params=[
            Param.enum("metric", ["min_angle", "radius_ratio"], "radius_ratio", "Metric"),
            Param.bool("selected", False, "Affect only selected faces"),
        ],
    )
    def compute_scalar_by_triangle_quality_per_face(ms, *, metric, selected):
        surface = ms.current_surface()        # a SurfaceMesh copy of the current layer
        ...compute everything first...
        ms.replace_current_mesh(new_surface)  # commit, once, at the end
        return {"min": ...}                   # optional dict, like pymeshlab's get_* filters

The function receives the MeshSet and every parameter as a keyword, already
validated and converted (``RichAbsPerc`` arrives as an absolute length).
It must compute its whole result before it changes the MeshSet, so that an
error leaves the MeshSet as it was; ``MeshSet.apply_filter`` also restores a
snapshot if the function raises after changing something. Raise the classes
of :mod:`meshlab_smooth.errors` for user mistakes.

MeshSet helpers available to filters: ``ms.current_surface()``,
``ms.replace_current_mesh(surface)``, ``ms.add_surface(surface, name)``,
``ms.current_tet_mesh()`` (the tetrahedral mesh attached to the current layer;
``FilterError`` if none), ``ms.set_tet_mesh(tet, layer_id=None)`` (attach a
``TetMesh`` to a layer, default the current one), ``ms.tet_meshes`` (dict
layer id -> TetMesh), ``ms.native(name, **kwargs)`` (run a native pymeshlab
filter from inside a filter without recording it as a separate script step),
``ms.verbose`` (False: show no progress).

Naming: no filter may take the name of a native pymeshlab filter (checked at
registration), and display names are unique.
"""

from __future__ import annotations

import difflib
from dataclasses import dataclass, field
from typing import Any, Callable, Iterable, Mapping

import pymeshlab

from ..errors import FilterError
from .params import Param


@dataclass(frozen=True)
class FilterSpec:
    """Everything the registry knows about one filter."""

    name: str
    display_name: str
    description: str
    params: tuple[Param, ...]
    function: Callable[..., Any]
    category: str = "other"
    requires_mesh: bool = True
    #: set by register_filter; used to sort filter_list() like pymeshlab
    order: int = field(default=0, compare=False)

    def param(self, name: str) -> Param | None:
        for p in self.params:
            if p.name == name:
                return p
        return None

    def bind(self, kwargs: dict[str, Any], diagonal: float | None) -> dict[str, Any]:
        """Validate ``kwargs`` and fill in defaults; return what the function receives."""
        known = {p.name for p in self.params}
        for key in kwargs:
            if key not in known:
                close = difflib.get_close_matches(key, sorted(known), n=3)
                hint = f"; did you mean {', '.join(close)}?" if close else (
                    f"; its parameters are: {', '.join(sorted(known)) or '(none)'}")
                raise FilterError(f"filter '{self.name}' has no parameter '{key}'{hint}")
        values = {}
        for p in self.params:
            value = kwargs.get(p.name, p.default)
            values[p.name] = p.convert(value, self.name, diagonal)
        return values

    def parameter_list_text(self) -> str:
        """The text pymeshlab's ``print_filter_parameter_list`` prints, for our filter."""
        lines = [f"{self.name} filter - list of parameter names:"]
        for p in self.params:
            lines.append(f"\t{p.name} : {p.python_type} = {p.default_text()}")
            lines.append(f"\t\t{p.description}" + (f": {p.tooltip}" if p.tooltip else ""))
        if not self.params:
            lines.append("\t(no parameters)")
        return "\n".join(lines)


_FILTERS: dict[str, FilterSpec] = {}
_BY_DISPLAY: dict[str, str] = {}
_FORMER: dict[str, str] = {}  # former display name (lower case) -> what changed
_HOOKS: list[Callable[[FilterSpec], None]] = []


def native_filter_names() -> list[str]:
    """Names of pymeshlab's own filters (the plugins loaded by pymeshlab)."""
    return list(pymeshlab.filter_list())


def register_filter(
    name: str,
    display_name: str,
    description: str,
    params: Iterable[Param] = (),
    category: str = "other",
    requires_mesh: bool = True,
    former_display_names: Mapping[str, str] | None = None,
) -> Callable[[Callable[..., Any]], Callable[..., Any]]:
    """Decorator that registers ``function`` as the filter ``name``.

    Parameters
    ----------
    name : str
        pymeshlab-style name, e.g. ``apply_coord_odt_smoothing``; must not be a native one.
    display_name : str
        MeshLab display name used in ``.mlx`` scripts; unique.
    description : str
        What the filter does (shown by ``meshlab-smooth filters NAME``).
    params : iterable of Param
        Typed parameters, in the order MeshLab shows them. Default: none.
    category : str
        Group shown by ``meshlab-smooth filters`` (quality, smoothing, flip, tet, delaunay, ...).
        Default ``"other"``.
    requires_mesh : bool
        True (default) if the MeshSet must have a current mesh.
    former_display_names : mapping of str to str, optional
        Display names the filter had in earlier versions, each with a note on what changed:
        scripts recorded with them still load, with that note as a warning
        (:func:`former_display_name_note`). Default: none.
    """

    def decorate(function: Callable[..., Any]) -> Callable[..., Any]:
        if name in _FILTERS and _FILTERS[name].function is not function:
            raise ValueError(f"filter {name!r} is registered twice")
        if name in native_filter_names():
            raise ValueError(f"filter {name!r} would shadow a native pymeshlab filter")
        owner = _BY_DISPLAY.get(display_name.lower())
        if owner is not None and owner != name:
            raise ValueError(f"display name {display_name!r} is already used by {owner!r}")
        spec = FilterSpec(name, display_name, description, tuple(params), function,
                          category, requires_mesh, order=len(_FILTERS))
        _FILTERS[name] = spec
        _BY_DISPLAY[display_name.lower()] = name
        for former, note in (former_display_names or {}).items():
            _BY_DISPLAY[former.lower()] = name
            _FORMER[former.lower()] = note
        for hook in _HOOKS:
            hook(spec)
        return function

    return decorate


def on_register(hook: Callable[[FilterSpec], None]) -> None:
    """Call ``hook(spec)`` for every filter registered so far and every later one."""
    _HOOKS.append(hook)
    for spec in list(_FILTERS.values()):
        hook(spec)


def get_filter(name: str) -> FilterSpec | None:
    """Our filter called ``name`` (pymeshlab name), or None."""
    return _FILTERS.get(name)


def filter_by_display_name(display_name: str) -> FilterSpec | None:
    """Our filter whose MeshLab display name is ``display_name`` (case-insensitive), or None."""
    name = _BY_DISPLAY.get(display_name.strip().lower())
    return _FILTERS[name] if name else None


def former_display_name_note(display_name: str) -> str | None:
    """What changed, if ``display_name`` is a filter's former display name; else None."""
    return _FORMER.get(display_name.strip().lower())


def our_filters() -> list[FilterSpec]:
    """Every registered filter of this package, in registration order."""
    return sorted(_FILTERS.values(), key=lambda s: s.order)


def closest_filter_names(name: str, extra: Iterable[str] = (), n: int = 3) -> list[str]:
    """Known filter names (ours and native, plus ``extra``) closest to ``name``."""
    candidates = set(_FILTERS) | set(native_filter_names()) | set(extra)
    candidates |= {s.display_name for s in _FILTERS.values()}
    return difflib.get_close_matches(name, sorted(candidates), n=n, cutoff=0.5)
