"""Tetrahedral meshes: the :class:`TetMesh` core, TetGen generation, quality, plots.

See :mod:`meshlab_smooth.tet.mesh`, :mod:`~meshlab_smooth.tet.generate`,
:mod:`~meshlab_smooth.tet.quality`, :mod:`~meshlab_smooth.tet.plots`. Files are read and
written one layer up, by :mod:`meshlab_smooth.io.volume` (VTK, Gmsh, ...) and
:mod:`meshlab_smooth.io.inspection` (quality volumes and MeshLab-readable surfaces).
"""

from .generate import check_closed_surface, generate_tet_mesh, tetgen_switches
from .mesh import LOCAL_EDGES, LOCAL_FACES, TetMesh, orient3d, signed_volumes, tet_orientation
from .plots import plot_quality_histograms
from .quality import (
    METRICS,
    REGULAR_SOLID_ANGLE,
    SLIVER_RADIUS_RATIO,
    SOLID_ANGLE_BOUND,
    dihedral_angles,
    quality_summary,
    solid_angles,
    tet_quality,
)

__all__ = [
    "LOCAL_EDGES", "LOCAL_FACES", "TetMesh", "orient3d", "signed_volumes", "tet_orientation",
    "METRICS", "REGULAR_SOLID_ANGLE", "SLIVER_RADIUS_RATIO", "SOLID_ANGLE_BOUND",
    "dihedral_angles", "quality_summary", "solid_angles", "tet_quality",
    "check_closed_surface", "generate_tet_mesh", "tetgen_switches",
    "plot_quality_histograms",
]
