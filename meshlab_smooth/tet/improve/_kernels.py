"""Numba kernels shared by the tetrahedral improvement operations: exact
orientation / insphere signs and per-tet quality.

Orientation and insphere come from :mod:`meshlab_smooth.predicates.kernels`
(Shewchuk-style filtered exact predicates; J. R. Shewchuk, "Adaptive Precision
Floating-Point Arithmetic and Fast Robust Geometric Predicates", 1997). A tet is
*valid* only when the exact ``orient3d`` is +1, so no operation built on these
kernels can create an inverted or zero-volume tet.

Quality measures (ideal 1 for the regular tet, the larger the better), selected by
an integer code so the kernels stay monomorphic:

* ``Q_DIHEDRAL`` (0): smallest dihedral angle / arccos(1/3) (thesis Table 2.1-2.2);
* ``Q_SOLID`` (1): smallest vertex solid angle / (3 arccos(1/3) - pi), the
  criterion of "On Measuring the Quality of 3-D Triangulation" (seed 0), by the
  Van Oosterom-Strackee formula;
* ``Q_COMBINED`` (2): min(dihedral measure, ``SOLID_WEIGHT`` x solid measure), the
  weight chosen so that 30 deg of dihedral and 0.25 of normalized solid angle score
  the same: both angles are raised together (a needle has good dihedrals and a
  tiny solid angle; a small dihedral only bounds the solid angle by 2 theta);
* ``Q_RADIUS`` (3): 1 / radius ratio, 3 r / R.

An invalid (not positively oriented) tet scores -1.
"""

from __future__ import annotations

import math

import numba
import numpy as np

try:
    from meshlab_smooth.predicates.kernels import insphere_xyz, orient3d_xyz
except ImportError as _exc:  # pragma: no cover - the predicates package is a sibling module
    raise ImportError("meshlab_smooth.tet.improve needs meshlab_smooth.predicates.kernels") from _exc

Q_DIHEDRAL = 0
Q_SOLID = 1
Q_COMBINED = 2
Q_RADIUS = 3

#: arccos(1/3): dihedral angle of the regular tet (radians).
REG_DIHEDRAL = math.acos(1.0 / 3.0)
#: 3 arccos(1/3) - pi: solid angle at a vertex of the regular tet (sr).
REG_SOLID = 3.0 * math.acos(1.0 / 3.0) - math.pi
#: Weight of the solid angle in Q_COMBINED: (30 deg / 70.53 deg) / 0.25.
SOLID_WEIGHT = (math.radians(30.0) / REG_DIHEDRAL) / 0.25
#: Radius ratio R / (3 r) above which a tet is a sliver (thesis sec. 4.3).
SLIVER_RR = 10.0

QUALITY_CODES = {"min_dihedral": Q_DIHEDRAL, "solid_angle": Q_SOLID, "combined": Q_COMBINED,
                 "radius_ratio": Q_RADIUS}


@numba.njit(cache=True, inline="always")
def orient(P, a, b, c, d):
    """Exact sign of det[b-a, c-a, d-a] for point ids a, b, c, d of ``P``."""
    return orient3d_xyz(P[a, 0], P[a, 1], P[a, 2], P[b, 0], P[b, 1], P[b, 2],
                        P[c, 0], P[c, 1], P[c, 2], P[d, 0], P[d, 1], P[d, 2])


@numba.njit(cache=True)
def insphere(P, a, b, c, d, e):
    """+1 if point e is strictly inside the circumsphere of the positive tet
    (a, b, c, d), -1 outside, 0 cospherical (exact)."""
    return insphere_xyz(P[a, 0], P[a, 1], P[a, 2], P[b, 0], P[b, 1], P[b, 2],
                        P[c, 0], P[c, 1], P[c, 2], P[d, 0], P[d, 1], P[d, 2],
                        P[e, 0], P[e, 1], P[e, 2])


@numba.njit(cache=True, inline="always")
def _cross(ux, uy, uz, vx, vy, vz):
    return uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx


@numba.njit(cache=True)
def _min_dihedral_cos(P, a, b, c, d):
    """Largest cosine of the six dihedral angles (-> smallest angle)."""
    x0, y0, z0 = P[a, 0], P[a, 1], P[a, 2]
    x1, y1, z1 = P[b, 0], P[b, 1], P[b, 2]
    x2, y2, z2 = P[c, 0], P[c, 1], P[c, 2]
    x3, y3, z3 = P[d, 0], P[d, 1], P[d, 2]
    # outward area normals of the faces opposite each vertex (LOCAL_FACES order)
    n0x, n0y, n0z = _cross(x2 - x1, y2 - y1, z2 - z1, x3 - x1, y3 - y1, z3 - z1)
    n1x, n1y, n1z = _cross(x3 - x0, y3 - y0, z3 - z0, x2 - x0, y2 - y0, z2 - z0)
    n2x, n2y, n2z = _cross(x1 - x0, y1 - y0, z1 - z0, x3 - x0, y3 - y0, z3 - z0)
    n3x, n3y, n3z = _cross(x2 - x0, y2 - y0, z2 - z0, x1 - x0, y1 - y0, z1 - z0)
    l0 = math.sqrt(n0x * n0x + n0y * n0y + n0z * n0z)
    l1 = math.sqrt(n1x * n1x + n1y * n1y + n1z * n1z)
    l2 = math.sqrt(n2x * n2x + n2y * n2y + n2z * n2z)
    l3 = math.sqrt(n3x * n3x + n3y * n3y + n3z * n3z)
    if l0 == 0.0 or l1 == 0.0 or l2 == 0.0 or l3 == 0.0:
        return 1.0
    # dihedral at edge ij is pi minus the angle between the outward normals of
    # the two faces through ij: cos(theta) = -n_k . n_l / (|n_k| |n_l|)
    c = -(n2x * n3x + n2y * n3y + n2z * n3z) / (l2 * l3)  # edge 01
    c = max(c, -(n1x * n3x + n1y * n3y + n1z * n3z) / (l1 * l3))  # 02
    c = max(c, -(n1x * n2x + n1y * n2y + n1z * n2z) / (l1 * l2))  # 03
    c = max(c, -(n0x * n3x + n0y * n3y + n0z * n3z) / (l0 * l3))  # 12
    c = max(c, -(n0x * n2x + n0y * n2y + n0z * n2z) / (l0 * l2))  # 13
    c = max(c, -(n0x * n1x + n0y * n1y + n0z * n1z) / (l0 * l1))  # 23
    return min(c, 1.0)


@numba.njit(cache=True)
def _min_solid(P, a, b, c, d):
    """Smallest of the four vertex solid angles (sr), Van Oosterom-Strackee."""
    best = 1e300
    ids = (a, b, c, d)
    x0, y0, z0 = P[a, 0], P[a, 1], P[a, 2]
    ux, uy, uz = P[b, 0] - x0, P[b, 1] - y0, P[b, 2] - z0
    vx, vy, vz = P[c, 0] - x0, P[c, 1] - y0, P[c, 2] - z0
    wx, wy, wz = P[d, 0] - x0, P[d, 1] - y0, P[d, 2] - z0
    cx, cy, cz = _cross(vx, vy, vz, wx, wy, wz)
    vol6 = abs(ux * cx + uy * cy + uz * cz)
    for i in range(4):
        o = ids[i]
        ox, oy, oz = P[o, 0], P[o, 1], P[o, 2]
        j0 = ids[(i + 1) % 4]
        j1 = ids[(i + 2) % 4]
        j2 = ids[(i + 3) % 4]
        ax_, ay_, az_ = P[j0, 0] - ox, P[j0, 1] - oy, P[j0, 2] - oz
        bx_, by_, bz_ = P[j1, 0] - ox, P[j1, 1] - oy, P[j1, 2] - oz
        cx_, cy_, cz_ = P[j2, 0] - ox, P[j2, 1] - oy, P[j2, 2] - oz
        la = math.sqrt(ax_ * ax_ + ay_ * ay_ + az_ * az_)
        lb = math.sqrt(bx_ * bx_ + by_ * by_ + bz_ * bz_)
        lc = math.sqrt(cx_ * cx_ + cy_ * cy_ + cz_ * cz_)
        den = (la * lb * lc + (ax_ * bx_ + ay_ * by_ + az_ * bz_) * lc
               + (ax_ * cx_ + ay_ * cy_ + az_ * cz_) * lb + (bx_ * cx_ + by_ * cy_ + bz_ * cz_) * la)
        om = 2.0 * math.atan2(vol6, den)
        if om < best:
            best = om
    return best


@numba.njit(cache=True)
def radius_ratio(P, a, b, c, d):
    """R / (3 r) of the tet (inf when flat)."""
    pa, pb, pc, pd = P[a], P[b], P[c], P[d]
    lab = math.sqrt(((pa - pb) ** 2).sum())
    lac = math.sqrt(((pa - pc) ** 2).sum())
    lad = math.sqrt(((pa - pd) ** 2).sum())
    lbc = math.sqrt(((pb - pc) ** 2).sum())
    lbd = math.sqrt(((pb - pd) ** 2).sum())
    lcd = math.sqrt(((pc - pd) ** 2).sum())
    p = lab * lcd
    q = lac * lbd
    r = lad * lbc
    prod = (p + q + r) * (p + q - r) * (p - q + r) * (-p + q + r)
    if prod < 0.0:
        prod = 0.0
    ux, uy, uz = pb[0] - pa[0], pb[1] - pa[1], pb[2] - pa[2]
    vx, vy, vz = pc[0] - pa[0], pc[1] - pa[1], pc[2] - pa[2]
    wx, wy, wz = pd[0] - pa[0], pd[1] - pa[1], pd[2] - pa[2]
    cx, cy, cz = _cross(vx, vy, vz, wx, wy, wz)
    vol = abs(ux * cx + uy * cy + uz * cz) / 6.0
    area = 0.0
    for (i, j, k) in ((a, b, c), (a, b, d), (a, c, d), (b, c, d)):
        ex, ey, ez = P[j, 0] - P[i, 0], P[j, 1] - P[i, 1], P[j, 2] - P[i, 2]
        fx, fy, fz = P[k, 0] - P[i, 0], P[k, 1] - P[i, 1], P[k, 2] - P[i, 2]
        nx, ny, nz = _cross(ex, ey, ez, fx, fy, fz)
        area += 0.5 * math.sqrt(nx * nx + ny * ny + nz * nz)
    # a (nearly) flat tet: its vertices are nearly cocircular-coplanar, where the
    # Ptolemy product rounds to 0 and R / r becomes 0 / 0; it is the worst sliver
    if vol == 0.0 or prod <= 0.0:
        return np.inf
    rr = math.sqrt(prod) * area / (216.0 * vol * vol)
    return rr if rr >= 1.0 else np.inf  # below the ideal 1 only by cancellation


@numba.njit(cache=True)
def tet_quality(P, a, b, c, d, qm):
    """Quality of tet (a, b, c, d) by measure code ``qm``; -1 unless exactly positive."""
    if orient(P, a, b, c, d) <= 0:
        return -1.0
    if qm == Q_RADIUS:
        rr = radius_ratio(P, a, b, c, d)
        q = 1.0 / rr
    elif qm == Q_SOLID:
        q = _min_solid(P, a, b, c, d) / REG_SOLID
    elif qm == Q_DIHEDRAL:
        q = math.acos(_min_dihedral_cos(P, a, b, c, d)) / REG_DIHEDRAL
    else:
        qd = math.acos(_min_dihedral_cos(P, a, b, c, d)) / REG_DIHEDRAL
        qs = SOLID_WEIGHT * _min_solid(P, a, b, c, d) / REG_SOLID
        q = min(qd, qs)
    # a positive tet whose float quality underflows still ranks above invalid ones
    return max(q, 1e-300)


@numba.njit(cache=True)
def is_sliver(P, a, b, c, d):
    """Radius ratio above the thesis's sliver threshold (10)."""
    return radius_ratio(P, a, b, c, d) > SLIVER_RR


@numba.njit(cache=True)
def circumcenter(P, a, b, c, d, out):
    """Circumcenter of tet (a, b, c, d) into ``out`` (3,); False if flat."""
    ax, ay, az = P[a, 0], P[a, 1], P[a, 2]
    ux, uy, uz = P[b, 0] - ax, P[b, 1] - ay, P[b, 2] - az
    vx, vy, vz = P[c, 0] - ax, P[c, 1] - ay, P[c, 2] - az
    wx, wy, wz = P[d, 0] - ax, P[d, 1] - ay, P[d, 2] - az
    lu = ux * ux + uy * uy + uz * uz
    lv = vx * vx + vy * vy + vz * vz
    lw = wx * wx + wy * wy + wz * wz
    vwx, vwy, vwz = _cross(vx, vy, vz, wx, wy, wz)
    wux, wuy, wuz = _cross(wx, wy, wz, ux, uy, uz)
    uvx, uvy, uvz = _cross(ux, uy, uz, vx, vy, vz)
    det = 2.0 * (ux * vwx + uy * vwy + uz * vwz)
    if det == 0.0:
        return False
    out[0] = ax + (lu * vwx + lv * wux + lw * uvx) / det
    out[1] = ay + (lu * vwy + lv * wuy + lw * uvy) / det
    out[2] = az + (lu * vwz + lv * wuz + lw * uvz) / det
    return True


@numba.njit(cache=True)
def tet_volume(P, a, b, c, d):
    """Float signed volume det[b-a, c-a, d-a] / 6."""
    ux, uy, uz = P[b, 0] - P[a, 0], P[b, 1] - P[a, 1], P[b, 2] - P[a, 2]
    vx, vy, vz = P[c, 0] - P[a, 0], P[c, 1] - P[a, 1], P[c, 2] - P[a, 2]
    wx, wy, wz = P[d, 0] - P[a, 0], P[d, 1] - P[a, 1], P[d, 2] - P[a, 2]
    cx, cy, cz = _cross(vx, vy, vz, wx, wy, wz)
    return (ux * cx + uy * cy + uz * cz) / 6.0
