"""Robust geometric predicates: exact signs for every float64 input.

Vectorized API (numpy arrays of points, last axis = coordinates):
:func:`orient2d`, :func:`incircle`, :func:`orient3d`, :func:`insphere`, and the
symbolically perturbed :func:`incircle_sos`, :func:`insphere_sos`.
Scalar numba kernels for use inside ``numba.njit`` code live in
:mod:`meshlab_smooth.predicates.kernels` (``orient2d_nb``, ``incircle_nb``,
``orient3d_nb``, ``insphere_nb``, ...).

Sign conventions: ``orient3d(a, b, c, d) = +1`` iff det[b-a, c-a, d-a] > 0
(positive signed volume; the NEGATIVE of Shewchuk's orient3d), and
``insphere`` is +1 inside the circumsphere of a positively oriented
tetrahedron. ``orient2d``/``incircle`` follow Shewchuk (counterclockwise = +1,
inside = +1 for a counterclockwise triangle).
"""

from .api import incircle, incircle_sos, insphere, insphere_sos, orient2d, orient3d

__all__ = ["orient2d", "incircle", "orient3d", "insphere", "incircle_sos", "insphere_sos"]
