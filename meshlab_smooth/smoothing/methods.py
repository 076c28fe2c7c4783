"""The smoothing methods by name: vectorized target functions and their numba twins.

===================== ====================================================== ==================
name                  target                                                 module
===================== ====================================================== ==================
tangential_laplacian  neighbour centroid (eq. 2.1), moved in the tangent plane  laplace
smart_laplacian       neighbour centroid, move only if the star improves     laplace
odt                   Chen and Xu's ODT point (eq. 2.5)                      odt
cvt                   area-weighted centroid of circumcenters (eq. 2.4)      cvt
average_circumcenter  plain mean of circumcenters                            cvt
aspect_ratio          mean circumcircle apex, edge ratio > 1.5 (sec. 2.2.6)  aspect_ratio
angle_based           Zhou-Shimada angle bisectors                           angle_based
===================== ====================================================== ==================
"""

from __future__ import annotations

from meshlab_smooth.errors import FilterError
from meshlab_smooth.smoothing.angle_based import angle_based_targets
from meshlab_smooth.smoothing.aspect_ratio import aspect_ratio_targets
from meshlab_smooth.smoothing.cvt import average_circumcenter_targets, cvt_targets
from meshlab_smooth.smoothing.laplace import laplacian_targets
from meshlab_smooth.smoothing.odt import odt_targets

#: name -> vectorized target function, called as ``f(V, F, N=..., normals=..., open_star=..., geom=...)``
#: and returning the (n, 3) targets: ``V`` (n, 3) current positions, ``F`` (m, 3) current faces,
#: ``N`` (m, 3) face across each half-edge (-1 on the boundary), ``normals`` (n, 3) vertex normals
#: (the plane of zero-area faces, whose own normal is undefined), ``open_star`` (n,) bool vertices
#: whose star is not closed (boundary vertices), ``geom`` the precomputed
#: :class:`~meshlab_smooth.surface.stars.FaceGeometry` of ``V, F``; each takes what it needs
#: (the others default to None: computed from ``V, F``, or no open star) and ignores the rest
TARGETS = {
    "tangential_laplacian": laplacian_targets,
    "smart_laplacian": laplacian_targets,
    "odt": odt_targets,
    "cvt": cvt_targets,
    "average_circumcenter": average_circumcenter_targets,
    "aspect_ratio": aspect_ratio_targets,
    "angle_based": angle_based_targets,
}

#: the numba sequential kernel's code of each target rule
CODE_LAPLACIAN, CODE_ODT, CODE_CVT, CODE_AVERAGE_CIRCUMCENTER, CODE_ASPECT_RATIO, CODE_ANGLE_BASED = range(6)
#: name -> code of its target rule (both Laplacians share one)
CODES = {
    "tangential_laplacian": CODE_LAPLACIAN,
    "smart_laplacian": CODE_LAPLACIAN,
    "odt": CODE_ODT,
    "cvt": CODE_CVT,
    "average_circumcenter": CODE_AVERAGE_CIRCUMCENTER,
    "aspect_ratio": CODE_ASPECT_RATIO,
    "angle_based": CODE_ANGLE_BASED,
}

#: methods that always move a vertex only when its star's worst quality does not get worse
SMART = frozenset({"smart_laplacian"})

METHODS = tuple(TARGETS)

#: other names users write: on a surface the Laplacian is always the tangential one
ALIASES = {"laplacian": "tangential_laplacian"}


def method_name(method: str) -> str:
    """Normalise a method name ('ODT', 'smart-laplacian', 'laplacian' ...) or raise FilterError
    listing the valid ones."""
    key = str(method).strip().lower().replace("-", "_").replace(" ", "_")
    key = ALIASES.get(key, key)
    if key not in TARGETS:
        raise FilterError(f"unknown smoothing method '{method}'; valid methods: {', '.join(METHODS)}")
    return key
