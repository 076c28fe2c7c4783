"""Filters: the registry, typed parameters, MeshLab scripts and the MeshSet that runs them.

Importing this package registers every filter module listed in FILTER_MODULES.
"""

import importlib

from .meshset import MeshSet
from .params import Param
from .registry import FilterSpec, get_filter, our_filters, register_filter

#: Modules that register filters (one line each; keep the list sorted by topic).
FILTER_MODULES = [
    "meshlab_smooth.filters.quality_filters",
    "meshlab_smooth.filters.delaunay_filters",
    "meshlab_smooth.filters.tet_filters",
    "meshlab_smooth.filters.smoothing_filters",
    "meshlab_smooth.filters.remeshing_filters",
    "meshlab_smooth.filters.tet_improvement_filters",
]

for _module in FILTER_MODULES:
    try:
        importlib.import_module(_module)
    except ModuleNotFoundError as _exc:  # a module not written yet
        if _exc.name != _module:
            raise

__all__ = ["MeshSet", "FilterSpec", "Param", "get_filter", "our_filters", "register_filter"]
