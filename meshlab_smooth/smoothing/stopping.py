"""When the smoothing sweeps stop: the moves have settled, or the quality has.

The thesis iterates until the largest move is below a tolerance. On curved
surfaces ODT and its relatives keep a few vertices drifting along the surface
long after the triangles stopped improving (after 50 sweeps the largest move
is still 0.1-0.2 of the mean edge length on a jittered sphere, a marching-cubes
torus and a scanned figure, while the 1st percentile of the smallest angle
changed by less than 0.1 degree over the last 20), so sweeps also stop when the
quality has stalled: the 1st percentile of the smallest angle (of the faces
around the vertices that may move) rose by less than ``STALL_GAIN`` degrees over
the last ``STALL_SWEEPS`` sweeps. The worst triangles are the final polish's
job (:mod:`meshlab_smooth.smoothing.polish`).
"""

from __future__ import annotations

import math

import numpy as np

from meshlab_smooth.surface.geometry import sin_min_angle

#: sweeps over which the quality must rise by STALL_GAIN
STALL_SWEEPS = 5
#: degrees; the least rise of the 1st percentile of the smallest angle over STALL_SWEEPS sweeps
STALL_GAIN = 0.1


class StallRule:
    """Remembers the 1st percentile of the smallest angle after every sweep.

    Parameters
    ----------
    allowed : (n,) bool array or None
        Vertices that may move; the percentile is over the faces around them (None: all faces).
    """

    def __init__(self, allowed=None):
        self.allowed = None if allowed is None else np.asarray(allowed, dtype=bool)
        self.history: list[float] = []

    def stalled(self, V: np.ndarray, F: np.ndarray) -> bool:
        """Record the quality of ``(V, F)`` after a sweep; True once it has stalled."""
        faces = F if self.allowed is None else F[self.allowed[F].any(axis=1)]
        if faces.shape[0] == 0:
            return True
        q = sin_min_angle(V, faces)
        k = int(0.01 * (q.size - 1))
        p1 = math.degrees(math.asin(min(1.0, max(0.0, float(np.partition(q, k)[k])))))
        self.history.append(p1)
        h = self.history
        return len(h) > STALL_SWEEPS and h[-1] - h[-1 - STALL_SWEEPS] < STALL_GAIN
