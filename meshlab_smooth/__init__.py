"""meshlab_smooth: quality-driven smoothing and flipping of triangle and tetrahedral meshes."""
__version__ = "0.1.0"
