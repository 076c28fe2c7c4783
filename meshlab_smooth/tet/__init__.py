"""Tetrahedral meshes: the :class:`TetMesh` core, TetGen generation, quality, export.

See :mod:`meshlab_smooth.tet.mesh`, :mod:`~meshlab_smooth.tet.generate`,
:mod:`~meshlab_smooth.tet.quality`, :mod:`~meshlab_smooth.io.inspection`,
:mod:`~meshlab_smooth.tet.plots`; files are read and written by
:mod:`meshlab_smooth.io.volume`.
"""

from meshlab_smooth.io.inspection import (
    worst_tets,
    write_boundary_quality_ply,
    write_quality_volume,
    write_worst_tets_ply,
)

from .generate import check_closed_surface, generate_tet_mesh, tetgen_switches
from .mesh import (
    LOCAL_EDGES,
    LOCAL_FACES,
    TetMesh,
    orient3d,
    signed_volumes,
    tet_orientation,
)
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
    "write_boundary_quality_ply", "write_quality_volume", "write_worst_tets_ply", "worst_tets",
    "plot_quality_histograms",
]
