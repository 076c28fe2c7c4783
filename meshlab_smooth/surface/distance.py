"""Two-sided distance between two surfaces, measured on dense samples.

This is the measure a ``max_distance`` bound is checked against (tests, benchmarks): every
vertex, and a barycentric grid of ``level`` x ``level`` sub-triangles on every face (its nodes include points along every edge), of one surface; the exact distance
of each sample to the other surface (:meth:`meshlab_smooth.surface.projection.InputSurface.distances`);
then the same the other way. The result is the largest of each side (a sampled one-sided
Hausdorff distance): a lower bound of the true value that tends to it as ``level`` grows.
"""

from __future__ import annotations

import numpy as np

from meshlab_smooth.surface.mesh import SurfaceMesh
from meshlab_smooth.surface.projection import InputSurface

#: sub-triangles per face edge of the sampling grid (28 samples per face at 6)
DEFAULT_SAMPLE_LEVEL = 6


def barycentric_grid(level: int = DEFAULT_SAMPLE_LEVEL) -> np.ndarray:
    """(k, 3) barycentric weights of the nodes of a ``level`` x ``level`` grid on a triangle."""
    if level < 1:
        raise ValueError(f"level must be >= 1, got {level}")
    i, j = np.meshgrid(np.arange(level + 1), np.arange(level + 1), indexing="ij")
    keep = i + j <= level
    a, b = i[keep] / level, j[keep] / level
    return np.column_stack([a, b, 1.0 - a - b])


def dense_samples(surface: SurfaceMesh, level: int = DEFAULT_SAMPLE_LEVEL) -> np.ndarray:
    """(n + m k, 3) the vertices of ``surface`` and the grid nodes of every face."""
    W = barycentric_grid(level)
    P = np.einsum("sw,fwc->fsc", W, surface.vertices[surface.faces]).reshape(-1, 3)
    return np.vstack([surface.vertices, P])


def one_sided_distance(source: SurfaceMesh, target: SurfaceMesh, level: int = DEFAULT_SAMPLE_LEVEL) -> float:
    """Largest distance from the dense samples of ``source`` to the surface ``target``."""
    d = InputSurface(target.vertices, target.faces).distances(dense_samples(source, level))
    return float(d.max()) if d.size else 0.0


def two_sided_distance(a: SurfaceMesh, b: SurfaceMesh, level: int = DEFAULT_SAMPLE_LEVEL) -> tuple[float, float]:
    """``(a to b, b to a)``: the largest distance from the dense samples of each surface to the other
    (absolute lengths; the two-sided Hausdorff distance is their max)."""
    return one_sided_distance(a, b, level), one_sided_distance(b, a, level)
