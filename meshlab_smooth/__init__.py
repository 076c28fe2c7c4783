"""meshlab_smooth: quality-driven smoothing and flipping of triangle and tetrahedral meshes.

Every smoother and quality measure is a filter on :class:`meshlab_smooth.MeshSet`,
a subclass of ``pymeshlab.MeshSet``: native pymeshlab filters keep working, ours
are methods and ``apply_filter`` names, and ``save_filter_script`` /
``load_filter_script`` / ``apply_filter_script`` handle MeshLab ``.mlx`` scripts
that mix both.
"""

__version__ = "0.1.0"

from . import jit  # noqa: E402,F401  first: starts the threading layer before pymeshlab loads its libtbb
from .errors import (  # noqa: E402
    FilterError,
    FilterScriptError,
    GeometryError,
    MeshInputError,
    MeshLabSmoothError,
)
from .filters import MeshSet  # noqa: E402
from .filters.catalog import filter_list, print_filter_parameter_list  # noqa: E402

__all__ = [
    "MeshSet",
    "filter_list",
    "print_filter_parameter_list",
    "MeshLabSmoothError",
    "MeshInputError",
    "FilterError",
    "FilterScriptError",
    "GeometryError",
]
