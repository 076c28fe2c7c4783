"""Exact evaluation of the predicate determinants with Python rationals.

This is the last-resort path of :mod:`meshlab_smooth.predicates.kernels`: it is
only taken (through ``numba.objmode``) when the input spans so many binary
orders of magnitude (more than about 2**160 between the largest and the
smallest nonzero coordinate of one call) that even expansion arithmetic would
underflow. Every float64 is a dyadic rational, so ``fractions.Fraction`` gives
the exact sign.
"""

from __future__ import annotations

from fractions import Fraction


def _det2(a, b, c, d):
    return a * d - b * c


def _det3(m):
    return (
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
        - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
        + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    )


def _det4(m):
    total = Fraction(0)
    for j in range(4):
        minor = [[m[i][k] for k in range(4) if k != j] for i in range(1, 4)]
        term = m[0][j] * _det3(minor)
        total += term if j % 2 == 0 else -term
    return total


def _sign(x):
    return (x > 0) - (x < 0)


def orient2d_value(a, b, c):
    """det[[ax-cx, ay-cy], [bx-cx, by-cy]] exactly (Fractions in, Fraction out)."""
    return _det2(a[0] - c[0], a[1] - c[1], b[0] - c[0], b[1] - c[1])


def incircle_value(a, b, c, d):
    """Shewchuk's incircle determinant: positive when d is inside the circle
    through a, b, c given counterclockwise."""
    rows = []
    for p in (a, b, c):
        x, y = p[0] - d[0], p[1] - d[1]
        rows.append([x, y, x * x + y * y])
    return _det3(rows)


def orient3d_value(a, b, c, d):
    """det[b-a, c-a, d-a]: positive when (a, b, c, d) has positive volume
    (the package convention, the negative of Shewchuk's orient3d)."""
    return _det3([[q[k] - a[k] for k in range(3)] for q in (b, c, d)])


def insphere_value(a, b, c, d, e):
    """Positive when e is inside the sphere through a, b, c, d given with
    orient3d_value(a, b, c, d) > 0 (package convention)."""
    rows = []
    for p in (a, b, c, d):
        v = [p[k] - e[k] for k in range(3)]
        rows.append(v + [v[0] * v[0] + v[1] * v[1] + v[2] * v[2]])
    # Shewchuk's insphere is +det4 for his (opposite) orientation convention.
    return -_det4(rows)


_VALUE = {0: (orient2d_value, 2), 1: (incircle_value, 2), 2: (orient3d_value, 3), 3: (insphere_value, 3)}


def exact_sign(kind, coords):
    """Exact sign of predicate ``kind`` (0 orient2d, 1 incircle, 2 orient3d,
    3 insphere) for a flat float64 array of point coordinates."""
    func, dim = _VALUE[int(kind)]
    vals = [Fraction(float(x)) for x in coords]
    pts = [vals[i : i + dim] for i in range(0, len(vals), dim)]
    return _sign(func(*pts))
