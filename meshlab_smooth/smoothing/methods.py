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

#: name -> vectorized target function(V, F, N=, normals=, open_star=) -> (n, 3)
TARGETS = {
    "tangential_laplacian": laplacian_targets,
    "smart_laplacian": laplacian_targets,
    "odt": odt_targets,
    "cvt": cvt_targets,
    "average_circumcenter": average_circumcenter_targets,
    "aspect_ratio": aspect_ratio_targets,
    "angle_based": angle_based_targets,
}

#: name -> integer code used by the numba sequential kernel
CODES = {name: k for k, name in enumerate(TARGETS)}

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
