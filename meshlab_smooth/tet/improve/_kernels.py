"""Numba kernels shared by the tetrahedral improvement operations: exact
orientation / insphere signs and per-tet quality.

Orientation and insphere come from :mod:`meshlab_smooth.predicates.kernels`
(Shewchuk-style filtered exact predicates; J. R. Shewchuk, "Adaptive Precision
Floating-Point Arithmetic and Fast Robust Geometric Predicates", 1997), called
through a C symbol (see ``_predicate``) so that each kernel compiles fast. A tet is
*valid* only when the exact ``orient3d`` is +1, so no operation built on these
kernels can create an inverted or zero-volume tet.

Quality measures (ideal 1 for the regular tet, the larger the better), selected by
an integer code so the kernels stay monomorphic:

* ``Q_DIHEDRAL`` (0): smallest dihedral angle / arccos(1/3) (thesis Table 2.1-2.2);
* ``Q_SOLID`` (1): smallest vertex solid angle / (3 arccos(1/3) - pi), the
  criterion of "On Measuring the Quality of 3-D Triangulation", by the
  Van Oosterom-Strackee formula;
* ``Q_COMBINED`` (2): min(dihedral measure, ``SOLID_WEIGHT`` x solid measure,
  ``SLIVER_Q`` x (``SLIVER_RR`` / radius ratio)^2). The solid weight is chosen so
  that 30 deg of dihedral and 0.25 of normalized solid angle score the same: both
  angles are raised together (a needle has good dihedrals and a tiny solid angle;
  a small dihedral only bounds the solid angle by 2 theta). The radius-ratio term
  scores a tet at the thesis's sliver limit (radius ratio 10) like a 7 deg
  dihedral and falls with its square, so it is inactive for shapely tets (above
  0.5 below a ratio of 4.5) but makes the tets the thesis counts as slivers the
  worst ones: maximizing the two angles alone left wedge-shaped tets with ratios
  up to 70 (blub: 197 of them after node insertion);
* ``Q_RADIUS`` (3): 1 / radius ratio, 3 r / R.

An invalid (not positively oriented) tet scores -1.
"""

from __future__ import annotations

import math

import llvmlite.binding as _llvm
import numba
import numpy as np
from llvmlite import ir as _ir
from numba import types as _types
from numba.core import cgutils as _cgutils
from numba.extending import intrinsic as _intrinsic

from meshlab_smooth.jit import kernel

try:
    from meshlab_smooth.predicates.kernels import insphere_xyz, orient3d_xyz
except ImportError as _exc:  # pragma: no cover - the predicates package is a sibling module
    raise ImportError("meshlab_smooth.tet.improve needs meshlab_smooth.predicates.kernels") from _exc

# The exact predicates are reached through one C-callable function bound to a
# global symbol. A direct call would link their exact stage (expansion
# arithmetic and a Python-rational fallback) into every kernel that uses them,
# and numba optimises and compiles linked code again in each caller: about 2 s
# per kernel on a fresh cache. Through the symbol a caller holds just the call.
_PRED_SIG = _types.int64(_types.int64, *([_types.float64] * 15))
_PRED_SYMBOL = "meshlab_smooth_tet_improve_predicate"
PRED_ORIENT = 0
PRED_INSPHERE = 1


@numba.cfunc(_PRED_SIG, cache=True)
def _predicate_cfunc(kind, ax, ay, az, bx, by, bz, cx, cy, cz, dx, dy, dz, ex, ey, ez):
    if kind == PRED_ORIENT:
        return orient3d_xyz(ax, ay, az, bx, by, bz, cx, cy, cz, dx, dy, dz)
    return insphere_xyz(ax, ay, az, bx, by, bz, cx, cy, cz, dx, dy, dz, ex, ey, ez)


_llvm.add_symbol(_PRED_SYMBOL, _predicate_cfunc.address)


@_intrinsic
def _predicate(typingctx, kind, ax, ay, az, bx, by, bz, cx, cy, cz, dx, dy, dz, ex, ey, ez):
    """Call of :func:`_predicate_cfunc` by its symbol (arguments as its signature)."""
    def codegen(context, builder, signature, args):
        fnty = _ir.FunctionType(_ir.IntType(64), [_ir.IntType(64)] + [_ir.DoubleType()] * 15)
        fn = _cgutils.get_or_insert_function(builder.module, fnty, _PRED_SYMBOL)
        return builder.call(fn, args)

    return _PRED_SIG, codegen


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
#: Q_COMBINED value of a tet whose radius ratio is ``SLIVER_RR`` (a 7 deg dihedral).
SLIVER_Q = 0.1

QUALITY_CODES = {"min_dihedral": Q_DIHEDRAL, "solid_angle": Q_SOLID, "combined": Q_COMBINED,
                 "radius_ratio": Q_RADIUS}

# numba types of the work-mesh arrays, for explicit signatures: a helper called
# from other kernels with literal arguments would otherwise be compiled again for
# every combination of literal values (10 times for replace_cavity).
P2 = "float64[:, ::1]"  # points, frames, DP tables
I2 = "int64[:, ::1]"    # tets, neighbours, new-tet rows
I1 = "int64[::1]"       # index arrays
F1 = "float64[::1]"     # qualities
B1 = "int8[::1]"        # vertex classes


def signature(ret: str, *args: str) -> str:
    """numba signature string ``ret(args...)``."""
    return f"{ret}({', '.join(args)})"


_PQ = signature("float64", P2, "int64", "int64", "int64", "int64")


@kernel(inline="always")
def orient(P, a, b, c, d):
    """Exact sign of det[b-a, c-a, d-a] for point ids a, b, c, d of ``P``."""
    return _predicate(PRED_ORIENT, P[a, 0], P[a, 1], P[a, 2], P[b, 0], P[b, 1], P[b, 2],
                      P[c, 0], P[c, 1], P[c, 2], P[d, 0], P[d, 1], P[d, 2], 0.0, 0.0, 0.0)


@kernel
def insphere(P, a, b, c, d, e):
    """+1 if point e is strictly inside the circumsphere of the positive tet
    (a, b, c, d), -1 outside, 0 cospherical (exact)."""
    return _predicate(PRED_INSPHERE, P[a, 0], P[a, 1], P[a, 2], P[b, 0], P[b, 1], P[b, 2],
                      P[c, 0], P[c, 1], P[c, 2], P[d, 0], P[d, 1], P[d, 2], P[e, 0], P[e, 1], P[e, 2])


@kernel(inline="always")
def _cross(ux, uy, uz, vx, vy, vz):
    return uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx


@kernel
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


@kernel
def _min_solid(P, a, b, c, d):
    """Smallest of the four vertex solid angles (sr), Van Oosterom-Strackee:
    tan(omega_o / 2) = 6V / den_o with den_o = l_j l_k l_l + (e_j.e_k) l_l +
    (e_j.e_l) l_k + (e_k.e_l) l_j over the edges e from vertex o. 6V is common to
    the four vertices and atan2(6V, x) falls with x, so the smallest angle is the
    one of the largest den: a single atan2. The dot products come from the six
    squared edge lengths (e_j.e_k = (L_oj + L_ok - L_jk) / 2)."""
    x0, y0, z0 = P[a, 0], P[a, 1], P[a, 2]
    ux, uy, uz = P[b, 0] - x0, P[b, 1] - y0, P[b, 2] - z0
    vx, vy, vz = P[c, 0] - x0, P[c, 1] - y0, P[c, 2] - z0
    wx, wy, wz = P[d, 0] - x0, P[d, 1] - y0, P[d, 2] - z0
    cx, cy, cz = _cross(vx, vy, vz, wx, wy, wz)
    vol6 = abs(ux * cx + uy * cy + uz * cz)
    # squared edge lengths
    L01 = ux * ux + uy * uy + uz * uz
    L02 = vx * vx + vy * vy + vz * vz
    L03 = wx * wx + wy * wy + wz * wz
    L12 = (vx - ux) ** 2 + (vy - uy) ** 2 + (vz - uz) ** 2
    L13 = (wx - ux) ** 2 + (wy - uy) ** 2 + (wz - uz) ** 2
    L23 = (wx - vx) ** 2 + (wy - vy) ** 2 + (wz - vz) ** 2
    l01, l02, l03 = math.sqrt(L01), math.sqrt(L02), math.sqrt(L03)
    l12, l13, l23 = math.sqrt(L12), math.sqrt(L13), math.sqrt(L23)
    # vertex 0: edges to 1, 2, 3 (exact dot products from the vectors)
    d0 = (l01 * l02 * l03 + (ux * vx + uy * vy + uz * vz) * l03
          + (ux * wx + uy * wy + uz * wz) * l02 + (vx * wx + vy * wy + vz * wz) * l01)
    d1 = (l01 * l12 * l13 + 0.5 * (L01 + L12 - L02) * l13
          + 0.5 * (L01 + L13 - L03) * l12 + 0.5 * (L12 + L13 - L23) * l01)
    d2 = (l02 * l12 * l23 + 0.5 * (L02 + L12 - L01) * l23
          + 0.5 * (L02 + L23 - L03) * l12 + 0.5 * (L12 + L23 - L13) * l02)
    d3 = (l03 * l13 * l23 + 0.5 * (L03 + L13 - L01) * l23
          + 0.5 * (L03 + L23 - L02) * l13 + 0.5 * (L13 + L23 - L12) * l03)
    return 2.0 * math.atan2(vol6, max(max(d0, d1), max(d2, d3)))


@kernel(_PQ)
def radius_ratio(P, a, b, c, d):
    """R / (3 r) of the tet (inf when flat)."""
    x0, y0, z0 = P[a, 0], P[a, 1], P[a, 2]
    ux, uy, uz = P[b, 0] - x0, P[b, 1] - y0, P[b, 2] - z0
    vx, vy, vz = P[c, 0] - x0, P[c, 1] - y0, P[c, 2] - z0
    wx, wy, wz = P[d, 0] - x0, P[d, 1] - y0, P[d, 2] - z0
    lab = math.sqrt(ux * ux + uy * uy + uz * uz)
    lac = math.sqrt(vx * vx + vy * vy + vz * vz)
    lad = math.sqrt(wx * wx + wy * wy + wz * wz)
    lbc = math.sqrt((vx - ux) ** 2 + (vy - uy) ** 2 + (vz - uz) ** 2)
    lbd = math.sqrt((wx - ux) ** 2 + (wy - uy) ** 2 + (wz - uz) ** 2)
    lcd = math.sqrt((wx - vx) ** 2 + (wy - vy) ** 2 + (wz - vz) ** 2)
    p = lab * lcd
    q = lac * lbd
    r = lad * lbc
    prod = (p + q + r) * (p + q - r) * (p - q + r) * (-p + q + r)
    if prod < 0.0:
        prod = 0.0
    cx, cy, cz = _cross(vx, vy, vz, wx, wy, wz)
    vol = abs(ux * cx + uy * cy + uz * cz) / 6.0
    # twice the face areas: |u x v|, |u x w|, |v x w| (= |c|) and |(v-u) x (w-u)|
    ax, ay, az = _cross(ux, uy, uz, vx, vy, vz)
    bx, by, bz = _cross(ux, uy, uz, wx, wy, wz)
    ex, ey, ez = _cross(vx - ux, vy - uy, vz - uz, wx - ux, wy - uy, wz - uz)
    area = 0.5 * (math.sqrt(ax * ax + ay * ay + az * az) + math.sqrt(bx * bx + by * by + bz * bz)
                  + math.sqrt(cx * cx + cy * cy + cz * cz) + math.sqrt(ex * ex + ey * ey + ez * ez))
    # a (nearly) flat tet: its vertices are nearly cocircular-coplanar, where the
    # Ptolemy product rounds to 0 and R / r becomes 0 / 0; it is the worst sliver
    if vol == 0.0 or prod <= 0.0:
        return np.inf
    rr = math.sqrt(prod) * area / (216.0 * vol * vol)
    return rr if rr >= 1.0 else np.inf  # below the ideal 1 only by cancellation


@kernel(signature("float64", P2, "int64", "int64", "int64", "int64", "int64"))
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
        qr = SLIVER_RR / radius_ratio(P, a, b, c, d)
        q = min(min(qd, qs), SLIVER_Q * qr * qr)
    # a positive tet whose float quality underflows still ranks above invalid ones
    return max(q, 1e-300)


@kernel
def is_sliver(P, a, b, c, d):
    """Radius ratio above the thesis's sliver threshold (10)."""
    return radius_ratio(P, a, b, c, d) > SLIVER_RR


@kernel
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


@kernel(_PQ)
def tet_volume(P, a, b, c, d):
    """Float signed volume det[b-a, c-a, d-a] / 6."""
    ux, uy, uz = P[b, 0] - P[a, 0], P[b, 1] - P[a, 1], P[b, 2] - P[a, 2]
    vx, vy, vz = P[c, 0] - P[a, 0], P[c, 1] - P[a, 1], P[c, 2] - P[a, 2]
    wx, wy, wz = P[d, 0] - P[a, 0], P[d, 1] - P[a, 1], P[d, 2] - P[a, 2]
    cx, cy, cz = _cross(vx, vy, vz, wx, wy, wz)
    return (ux * cx + uy * cy + uz * cz) / 6.0
