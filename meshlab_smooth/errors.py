"""Exceptions raised for user mistakes and bad input.

Every error a user can cause is a :class:`MeshLabSmoothError`; the command line
prints its message on one line and exits with code 2, never a traceback.
"""


def first_ids(ids, k: int = 5) -> str:
    """The first ``k`` ids of an array, for a message: ``"3, 7, 12, ..."``."""
    ids = [int(i) for i in getattr(ids, "ravel", lambda: ids)()]
    return ", ".join(str(i) for i in ids[:k]) + (", ..." if len(ids) > k else "")


class MeshLabSmoothError(Exception):
    """Base class of every error this package raises on purpose."""


class MeshInputError(MeshLabSmoothError, ValueError):
    """A mesh (file or arrays) cannot be used: missing, corrupt, empty, non-finite,
    non-manifold where manifoldness is required, and so on. The message names the
    file or element and says what is wrong."""


class FilterError(MeshLabSmoothError):
    """A filter name is unknown, a parameter value is invalid, or a filter failed."""


class FilterScriptError(FilterError):
    """A MeshLab filter script (.mlx) is missing, not valid XML, or names an
    unknown filter or parameter."""


class GeometryError(MeshLabSmoothError, ValueError):
    """Input points or elements are geometrically unusable (too few distinct
    points, all collinear or coplanar, NaN coordinates, ...)."""
