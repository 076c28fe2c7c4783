"""Names and kernel codes of the tetrahedral smoothing methods (no kernels: cheap to import)."""

M_LAPLACIAN, M_SMART, M_ODT, M_CVT, M_ASPECT, M_OPTIMIZE = range(6)

#: method name -> the code the smoothing kernels branch on
CODES = {"laplacian": M_LAPLACIAN, "smart_laplacian": M_SMART, "odt": M_ODT, "cvt": M_CVT,
         "aspect_ratio": M_ASPECT, "optimize": M_OPTIMIZE}
#: the methods of :func:`meshlab_smooth.tet.improve.smoothing.smooth_tet_mesh`
METHODS = tuple(CODES)
