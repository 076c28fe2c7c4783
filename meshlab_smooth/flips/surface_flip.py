"""Delaunay edge flips on triangle surfaces (Lawson's algorithm with a queue).

An interior edge ``a-b`` shared by triangles ``(a, b, c)`` and ``(b, a, d)``
is replaced by ``c-d`` (triangles ``(c, a, d)`` and ``(d, b, c)``) when it is
not Delaunay and the flip is safe:

* **planar meshes**: ``d`` lies strictly inside the circumcircle of ``(a, b, c)``
  by the exact predicate :func:`meshlab_smooth.predicates.kernels.incircle_lazy_nb`,
  and both new triangles are strictly counter-clockwise by the exact
  :func:`~meshlab_smooth.predicates.kernels.orient2d_lazy_nb` (the quad is convex).
  Lawson's algorithm then terminates in the Delaunay triangulation of the
  vertices (with the boundary edges kept);
* **curved surfaces**: the four points are nearly coplanar, the angles
  opposite the edge sum to more than ``pi + angle_tol`` (the Delaunay criterion
  alpha + beta <= pi of the planar case, measured in 3D), the flip strictly
  lowers that sum, neither new triangle is degenerate or folded onto the other,
  and the new normals stay within ``max_normal_angle`` of the reference normal
  of the old pair (so no face folds against the input).

  *Nearly coplanar* is measured by the gap between the old and the new diagonal
  (the distance between the lines ``ab`` and ``cd``, i.e. the height of the
  tetrahedron ``abcd`` over them), which must be at most
  ``tan(dihedral_angle / 2) / 2`` times ``|cd|``: for a symmetric quad this is
  exactly "the two triangles' normals differ by at most ``dihedral_angle``",
  but unlike the normals of a needle triangle (noise, typical of marching
  cubes) the gap is well defined for any shape. It is also the largest change
  of the surface the flip makes. With a distance guard (the input surface and
  a limit, as the smoother passes it), the two new triangles must also stay
  within the limit of the input surface at every sample point
  (:func:`meshlab_smooth.surface.projection.face_far_nb`).

In both cases the edge must not be a boundary or locked (feature) edge, and
``c-d`` must not already be an edge (which would make the mesh non-manifold).
Flips keep the vertex set, the Euler characteristic and manifoldness.

The thesis uses this as Algorithm 2 (makeDelaunay) after every vertex move
(T. Prasad, "A comparative study of mesh smoothing methods with flipping in 2D
and 3D", ch. 2.1.2 and 3.1); Lawson's flip algorithm: C. L. Lawson,
"Software for C1 surface interpolation", 1977.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from meshlab_smooth.jit import kernel, prange
from meshlab_smooth.predicates.kernels import incircle_lazy_nb, incircle_nb, orient2d_lazy_nb
from meshlab_smooth.surface.features import halfedge_dihedral_angles, pinned_halfedges
from meshlab_smooth.surface.geometry import NEAR_DEGENERATE_REL_TOL, unit_scale
from meshlab_smooth.surface.left_behind import input_left_behind_nb, pair_hull_depth_nb
from meshlab_smooth.surface.manifold import manifold_part, merge_back, needs_part
from meshlab_smooth.surface.projection import (
    DistanceGuard,
    InputSurface,
    face_far_nb,
    no_distance_guard,
    walk_to_surface_nb,
)
from meshlab_smooth.surface.stars import FaceGeometry
from meshlab_smooth.surface.texture import carry_texture, seam_halfedges
from meshlab_smooth.surface.topology import Topology, append_unique_nb, has_edge_nb, replace_neighbor_nb, star_nb
from meshlab_smooth.surface.vectors import (corner_angle, cross, dot, norm, segment_toward_line, sub, tri_cross,
                                            tri_max_edge_sq)

#: default largest angle (degrees) between the normals of the two triangles of a flipped edge
DEFAULT_DIHEDRAL_ANGLE = 20.0
#: default largest angle (degrees) between a new triangle's normal and the old pair's reference normal
DEFAULT_MAX_NORMAL_ANGLE = 60.0
#: tolerance (radians) on alpha + beta > pi for curved surfaces
DEFAULT_ANGLE_TOL = 1e-9


class FlipMesh(NamedTuple):
    """The connectivity the flip kernels change in place (one argument)."""

    F: np.ndarray  #: (m, 3) faces
    N: np.ndarray  #: (m, 3) neighbour across each half-edge (-1: boundary)
    vf: np.ndarray  #: (n,) one face at every vertex
    locked: np.ndarray  #: (m, 3) bool, half-edges never flipped
    RN: np.ndarray  #: (m, 3) reference normals


class FlipRules(NamedTuple):
    """When an edge may flip (one argument of the flip kernels)."""

    allowed: np.ndarray  #: (n,) bool, an edge flips only with an allowed endpoint
    planar: bool  #: exact planar predicates (True) or the surface rules
    gap_ratio: float  #: largest gap between the diagonals over the new one's length (surfaces)
    cos_ref: float  #: cosine of the largest turn of a new normal from the reference normal
    angle_tol: float  #: radians, alpha + beta > pi + angle_tol is non-Delaunay (surfaces)
    guard: DistanceGuard  #: new triangles stay near the input (limit <= 0: no guard)


@kernel
def _twin_slot(F, g, a, b):  # pragma: no cover - compiled
    """Slot ``j`` of half-edge ``b -> a`` in face ``g`` (-1 if absent)."""
    for j in range(3):
        if F[g, j] == b and F[g, (j + 1) % 3] == a:
            return j
    return -1


@kernel
def _unit_tri_normal(P, a, b, c):  # pragma: no cover - compiled
    """Unit normal of ``(a, b, c)`` and whether it is non-degenerate."""
    cr = tri_cross(P, a, b, c)
    n = norm(cr)
    if n <= NEAR_DEGENERATE_REL_TOL * tri_max_edge_sq(P, a, b, c) or n == 0.0:
        return (0.0, 0.0, 0.0), False
    return (cr[0] / n, cr[1] / n, cr[2] / n), True


@kernel
def _crossing_far(V, a, b, c, d, foot, V0, F0, vptr, vidx, limit, max_steps):  # pragma: no cover - compiled
    """True if the point of segment ``cd`` closest to line ``ab`` is farther than ``limit`` from the input."""
    u = sub(V, d, c)
    t, ok = segment_toward_line(u, sub(V, b, a), sub(V, c, a))
    if not ok:
        return False
    px = V[c, 0] + t * u[0]
    py = V[c, 1] + t * u[1]
    pz = V[c, 2] + t * u[2]
    _, _, _, d2, _, _ = walk_to_surface_nb(px, py, pz, foot, V0, F0, vptr, vidx, max_steps)
    return d2 > limit * limit


@kernel
def _leaves_input_behind(V, F, N, M_vf, f, g, a, b, c, d, G):  # pragma: no cover - compiled
    """True if flipping ``f = (a, b, c)``, ``g = (b, a, d)`` into ``(c, a, d)``, ``(d, b, c)`` leaves an
    input vertex near the old pair farther than ``G.limit`` from the new pair and the faces around
    the quad (:func:`meshlab_smooth.surface.left_behind.input_left_behind_nb`)."""
    old = np.empty((2, 3, 3))
    new = np.empty((63, 3, 3))
    tri = ((a, b, c), (b, a, d), (c, a, d), (d, b, c))
    for k in range(4):
        for j in range(3):
            u = tri[k][j]
            for x in range(3):
                if k < 2:
                    old[k, j, x] = V[u, x]
                else:
                    new[k - 2, j, x] = V[u, x]
    # the unchanged faces around the quad's corners: what input near its rim is near
    ring = np.empty(new.shape[0] - 2, np.int64)  # their ids: new[2 + k] is face ring[k]
    n_ring = 0
    star = np.empty(64, np.int64)
    for u in (a, b, c, d):
        count, _ = star_nb(u, F, N, M_vf, star)
        for t in range(max(count, 0)):
            e = star[t]
            if e == f or e == g or n_ring >= ring.shape[0]:
                continue
            grown = append_unique_nb(ring, n_ring, e)
            if grown > n_ring:
                for i in range(3):
                    for x in range(3):
                        new[2 + n_ring, i, x] = V[F[e, i], x]
                n_ring = grown
    n_new = 2 + n_ring
    # the tetrahedron abcd: its faces are the old pair and the new one, and each of its points is
    # within shift of the new pair (a and b: the corners of new[0] and new[1] off their edge cd)
    shift = pair_hull_depth_nb(new[0], new[1], np.int64(1), np.int64(1))
    hull = np.empty((4, 3))
    for k in range(4):
        u = (a, b, c, d)[k]
        for x in range(3):
            hull[k, x] = V[u, x]
    feet = G.feet
    starts = np.array((feet[a], feet[b], feet[c], feet[d]))
    return input_left_behind_nb(old, 2, hull, new, n_new, shift, starts, G.V0, G.F0, G.vptr, G.vidx, G.limit)


@kernel
def flip_test_nb(f, i, V, P2, M, R, buf):  # pragma: no cover - compiled
    """Should half-edge ``(f, i)`` of ``M`` (:class:`FlipMesh`) be flipped by the rules ``R``
    (:class:`FlipRules`)? Returns the twin slot in ``N[f, i]``, or -1."""
    F, N, locked, RN = M.F, M.N, M.locked, M.RN
    gap_ratio, cos_ref, angle_tol, G = R.gap_ratio, R.cos_ref, R.angle_tol, R.guard
    g = N[f, i]
    if g < 0 or locked[f, i]:
        return -1
    a = F[f, i]
    b = F[f, (i + 1) % 3]
    c = F[f, (i + 2) % 3]
    j = _twin_slot(F, g, a, b)
    if j < 0:
        return -1
    d = F[g, (j + 2) % 3]
    if c == d:
        return -1
    if not (R.allowed[a] or R.allowed[b]):
        return -1
    if R.planar:
        if incircle_lazy_nb(P2[a, 0], P2[a, 1], P2[b, 0], P2[b, 1], P2[c, 0], P2[c, 1], P2[d, 0], P2[d, 1]) <= 0:
            return -1
        if orient2d_lazy_nb(P2[c, 0], P2[c, 1], P2[a, 0], P2[a, 1], P2[d, 0], P2[d, 1]) <= 0:
            return -1
        if orient2d_lazy_nb(P2[d, 0], P2[d, 1], P2[b, 0], P2[b, 1], P2[c, 0], P2[c, 1]) <= 0:
            return -1
    else:
        # cheap pretest, no trigonometry: alpha + beta > pi + tol <=> sin(alpha + beta) < -sin(tol)
        ca = sub(V, a, c)
        cb = sub(V, b, c)
        da = sub(V, a, d)
        db = sub(V, b, d)
        x1 = norm(cross(ca, cb))
        x2 = norm(cross(db, da))
        d1 = dot(ca, cb)
        d2 = dot(db, da)
        l12 = norm(ca) * norm(cb) * norm(da) * norm(db)
        if l12 == 0.0 or x1 * d2 + d1 * x2 >= -math.sin(angle_tol) * l12:
            return -1
        # gap between the lines ab and cd: |det(b-a, c-a, d-a)| / |(b-a) x (d-c)|
        ab = sub(V, b, a)
        cd = sub(V, d, c)
        w = cross(ab, cd)
        wl = norm(w)
        lcd = norm(cd)
        if wl <= NEAR_DEGENERATE_REL_TOL * norm(ab) * lcd or wl == 0.0:
            return -1  # parallel diagonals: not a convex quad
        gap = abs(dot(sub(V, c, a), w)) / wl
        if gap > gap_ratio * lcd:
            return -1  # a crease: flipping would change the shape
        alpha = corner_angle(V, c, a, b)
        beta = corner_angle(V, d, b, a)
        if alpha + beta <= math.pi + angle_tol:
            return -1
        n1, ok1 = _unit_tri_normal(V, c, a, d)
        n2, ok2 = _unit_tri_normal(V, d, b, c)
        if not (ok1 and ok2):
            return -1
        if dot(n1, n2) <= 0.0:
            return -1
        r = (RN[f, 0] + RN[g, 0], RN[f, 1] + RN[g, 1], RN[f, 2] + RN[g, 2])
        rn = norm(r)
        if rn > 0.0:
            r = (r[0] / rn, r[1] / rn, r[2] / rn)
            if dot(n1, r) < cos_ref or dot(n2, r) < cos_ref:
                return -1
        gamma = corner_angle(V, a, c, d)
        delta = corner_angle(V, b, d, c)
        if gamma + delta >= alpha + beta - angle_tol:
            return -1  # must strictly improve (guarantees termination)
        if G.limit > 0.0:
            feet = G.feet
            foot = feet[c]
            if face_far_nb(V, c, a, d, foot, feet[a], feet[d], G.V0, G.F0, G.vptr, G.vidx, G.limit, G.max_steps,
                           G.two_sided):
                return -1
            if face_far_nb(V, d, b, c, feet[d], feet[b], foot, G.V0, G.F0, G.vptr, G.vidx, G.limit, G.max_steps,
                           G.two_sided):
                return -1
            # the new diagonal passes farthest from the old surface where it crosses the old
            # diagonal (not at its midpoint unless the quad is symmetric): sample there too
            if _crossing_far(V, a, b, c, d, foot, G.V0, G.F0, G.vptr, G.vidx, G.limit, G.max_steps):
                return -1
            if G.two_sided and _leaves_input_behind(V, F, N, M.vf, f, g, a, b, c, d, G):
                return -1
    if has_edge_nb(c, d, F, N, M.vf, buf):
        return -1
    return j


@kernel
def flip_edge_nb(f, i, j, M):  # pragma: no cover - compiled
    """Flip half-edge ``(f, i)`` of ``M`` (:class:`FlipMesh`) whose twin is slot ``j`` of
    ``g = N[f, i]``, in place.

    ``f = (a, b, c)``, ``g = (b, a, d)`` become ``f = (c, a, d)``, ``g = (d, b, c)``;
    neighbours, locked flags, ``vf`` and the reference normals ``RN`` follow.
    """
    F, N, vf, locked, RN = M.F, M.N, M.vf, M.locked, M.RN
    g = N[f, i]
    a = F[f, i]
    b = F[f, (i + 1) % 3]
    c = F[f, (i + 2) % 3]
    d = F[g, (j + 2) % 3]
    h_bc = N[f, (i + 1) % 3]
    h_ca = N[f, (i + 2) % 3]
    h_ad = N[g, (j + 1) % 3]
    h_db = N[g, (j + 2) % 3]
    l_bc = locked[f, (i + 1) % 3]
    l_ca = locked[f, (i + 2) % 3]
    l_ad = locked[g, (j + 1) % 3]
    l_db = locked[g, (j + 2) % 3]
    F[f, 0] = c
    F[f, 1] = a
    F[f, 2] = d
    N[f, 0] = h_ca
    N[f, 1] = h_ad
    N[f, 2] = g
    locked[f, 0] = l_ca
    locked[f, 1] = l_ad
    locked[f, 2] = False
    F[g, 0] = d
    F[g, 1] = b
    F[g, 2] = c
    N[g, 0] = h_db
    N[g, 1] = h_bc
    N[g, 2] = f
    locked[g, 0] = l_db
    locked[g, 1] = l_bc
    locked[g, 2] = False
    replace_neighbor_nb(F, N, h_ad, g, f, d, a)
    replace_neighbor_nb(F, N, h_bc, f, g, c, b)
    if vf[a] == g:
        vf[a] = f
    if vf[b] == f:
        vf[b] = g
    r0 = RN[f, 0] + RN[g, 0]
    r1 = RN[f, 1] + RN[g, 1]
    r2 = RN[f, 2] + RN[g, 2]
    rn = math.sqrt(r0 * r0 + r1 * r1 + r2 * r2)
    if rn > 0.0:
        r0 /= rn
        r1 /= rn
        r2 /= rn
    RN[f, 0] = r0
    RN[f, 1] = r1
    RN[f, 2] = r2
    RN[g, 0] = r0
    RN[g, 1] = r1
    RN[g, 2] = r2


@kernel
def lawson_nb(V, P2, M, R, seeds, max_flips):  # pragma: no cover - compiled
    """Lawson's flip loop over a FIFO queue of half-edges ``3 * f + i`` (Algorithm 2) of ``M``
    (:class:`FlipMesh`, changed in place) by the rules ``R`` (:class:`FlipRules`).

    Every flip enqueues the four outer edges of its quad. Stops when the queue
    is empty or after ``max_flips`` flips. Returns the number of flips.
    """
    cap = max(64, 2 * seeds.shape[0])
    q = np.empty(cap, np.int64)
    q[: seeds.shape[0]] = seeds
    head = 0
    tail = seeds.shape[0]
    buf = np.empty(512, np.int64)
    nflips = 0
    while head < tail:
        code = q[head]
        head += 1
        f = code // 3
        i = code % 3
        j = flip_test_nb(f, i, V, P2, M, R, buf)
        if j < 0:
            continue
        g = M.N[f, i]
        flip_edge_nb(f, i, j, M)
        nflips += 1
        if nflips >= max_flips:
            break
        if tail + 4 > cap:
            live = tail - head
            if head >= cap // 2:
                q[:live] = q[head:tail].copy()
            else:
                grown = np.empty(2 * cap, np.int64)
                grown[:live] = q[head:tail]
                q = grown
                cap = 2 * cap
            head = 0
            tail = live
        q[tail] = 3 * f
        q[tail + 1] = 3 * f + 1
        q[tail + 2] = 3 * g
        q[tail + 3] = 3 * g + 1
        tail += 4
    return nflips


#: faces per task of the parallel flip test (one scratch buffer per task)
_CHUNK = 4096


@kernel(parallel=True)
def non_delaunay_nb(V, P2, M, R):  # pragma: no cover - compiled
    """(m, 3) bool: half-edge ``(f, i)`` (with ``f < N[f, i]``) passes :func:`flip_test_nb`
    (read-only: in parallel over chunks of faces)."""
    # the parallel loop takes arrays and scalars only: the records are rebuilt inside it
    F, N, vf, locked, RN = M.F, M.N, M.vf, M.locked, M.RN
    allowed, planar, gap_ratio, cos_ref, angle_tol = R.allowed, R.planar, R.gap_ratio, R.cos_ref, R.angle_tol
    G = R.guard
    V0, F0, vptr, vidx, feet, limit, max_steps = G.V0, G.F0, G.vptr, G.vidx, G.feet, G.limit, G.max_steps
    two_sided = G.two_sided
    m = F.shape[0]
    out = np.zeros(F.shape, np.bool_)
    for ch in prange((m + _CHUNK - 1) // _CHUNK):
        M1 = FlipMesh(F, N, vf, locked, RN)
        R1 = FlipRules(allowed, planar, gap_ratio, cos_ref, angle_tol,
                       DistanceGuard(V0, F0, vptr, vidx, feet, limit, max_steps, two_sided))
        buf = np.empty(512, np.int64)
        for f in range(ch * _CHUNK, min(m, (ch + 1) * _CHUNK)):
            for i in range(3):
                if N[f, i] > f:
                    out[f, i] = flip_test_nb(f, i, V, P2, M1, R1, buf) >= 0
    return out


# --------------------------------------------------------------------- python API
def robust_face_normals(V: np.ndarray, F: np.ndarray, geom=None) -> np.ndarray:
    """(m, 3) unit sum of the area-weighted vertex normals of every face's corners.

    Near-degenerate triangles (needles and caps) have numerically meaningless
    normals; the area-weighted vertex normals around them are dominated by the
    well-shaped neighbours, so their sum is the surface's normal there. Falls
    back to the face's own normal where the sum vanishes.

    Parameters
    ----------
    V : (n, 3) array
        Positions.
    F : (m, 3) int array
        Faces.
    geom : FaceGeometry or None, default None
        Precomputed face geometry of ``V, F``.
    """
    g = FaceGeometry(V, F) if geom is None else geom
    return _robust_normals_nb(np.ascontiguousarray(F, dtype=np.int64), g.vertex_normals(), g.normal)


@kernel
def _robust_normals_nb(F, vn, fn):  # pragma: no cover - compiled
    out = np.empty((F.shape[0], 3))
    for f in range(F.shape[0]):
        a, b, c = F[f, 0], F[f, 1], F[f, 2]
        x = vn[a, 0] + vn[b, 0] + vn[c, 0]
        y = vn[a, 1] + vn[b, 1] + vn[c, 1]
        z = vn[a, 2] + vn[b, 2] + vn[c, 2]
        ln = math.sqrt(x * x + y * y + z * z)
        if ln > 1e-12:
            out[f, 0] = x / ln
            out[f, 1] = y / ln
            out[f, 2] = z / ln
        else:
            out[f, 0] = fn[f, 0]
            out[f, 1] = fn[f, 1]
            out[f, 2] = fn[f, 2]
    return out


class FlipState:
    """The mutable connectivity of a mesh under flips, plus the flip rules.

    Parameters
    ----------
    surface : SurfaceMesh
        Manifold, consistently oriented mesh (else MeshInputError). Not modified.
    planar : bool or None, default None
        Use the exact planar predicates on the mesh's plane coordinates. None:
        decide by :meth:`SurfaceMesh.planar_frame`.
    locked : (m, 3) or (e,) bool array or None, default None
        Half-edges (or edges, ids of ``surface.edges``) that must never flip, e.g. features.
    dihedral_angle : float, default 20
        Degrees; only nearly coplanar quads are flipped on surfaces: the gap between the two
        diagonals must be at most ``tan(dihedral_angle / 2) / 2`` times the new diagonal's
        length (for a symmetric quad: the triangles' normals differ by at most this angle).
    max_normal_angle : float, default 60
        Degrees; a new triangle's normal must stay within this of the reference normal (surfaces).
    angle_tol : float, default 1e-9
        Radians; an edge is non-Delaunay on a surface when alpha + beta > pi + angle_tol.
    reference_normals : (m, 3) array or None, default None
        Reference normal of every face (default: :func:`robust_face_normals` of the surface).
    guard : DistanceGuard or None, default None
        From :meth:`meshlab_smooth.surface.projection.InputSurface.guard`: new triangles must
        stay within its ``limit`` of that input surface (None: no guard).
    topology : :class:`meshlab_smooth.surface.topology.Topology` or None, default None
        The mesh's adjacency if already computed (it is copied).
    name : str, default "mesh"
        How the mesh is called in error messages.
    """

    def __init__(self, surface, planar=None, locked=None, dihedral_angle=DEFAULT_DIHEDRAL_ANGLE,
                 max_normal_angle=DEFAULT_MAX_NORMAL_ANGLE, angle_tol=DEFAULT_ANGLE_TOL,
                 reference_normals=None, guard=None, topology=None, name="mesh"):
        if topology is None:
            topology = Topology(surface.faces, surface.n_vertices).check(name)
        self.F = topology.F.copy()
        self.N = topology.N.copy()
        self.vf = topology.vf.copy()
        m = self.F.shape[0]
        self.locked = np.zeros((m, 3), dtype=bool)
        if locked is not None:
            locked = np.asarray(locked, dtype=bool)
            self.locked[:] = locked if locked.shape == (m, 3) else locked[surface.face_edges]
        if reference_normals is None:
            reference_normals = robust_face_normals(surface.vertices, self.F)
        self.RN = np.array(reference_normals, dtype=np.float64, copy=True)
        frame = surface.planar_frame() if planar is not False else None
        if planar is None:
            planar = frame is not None
        self.planar = bool(planar)
        if self.planar and frame is None:
            raise ValueError("planar=True but the mesh is not planar")
        self.frame = frame if self.planar else None
        self.gap_ratio = 0.5 * math.tan(math.radians(min(max(dihedral_angle, 0.0), 179.0)) / 2.0)
        self.cos_ref = math.cos(math.radians(max_normal_angle))
        self.angle_tol = float(angle_tol)
        self.guard = no_distance_guard(surface.n_vertices) if guard is None else guard

    @property
    def mesh(self) -> FlipMesh:
        """The connectivity arrays as one kernel argument (the kernels change them in place)."""
        return FlipMesh(self.F, self.N, self.vf, self.locked, self.RN)

    def rules(self, allowed: np.ndarray) -> FlipRules:
        """The flip rules as one kernel argument, with ``allowed`` (n,) bool the vertices whose
        edges may flip."""
        return FlipRules(allowed, self.planar, self.gap_ratio, self.cos_ref, self.angle_tol, self.guard)

    def plane_coords(self, V: np.ndarray) -> np.ndarray:
        """(n, 2) coordinates in the mesh plane (a dummy (1, 2) array for curved surfaces).

        Always a strided view of an (n, 3) array, like the ``V[:, :2]`` the smoothing kernels
        pass: numba compiles the flip kernels once per array layout."""
        X = np.zeros((2 if not self.planar else max(V.shape[0], 2), 3))  # 2 rows: never contiguous
        if self.planar:
            origin, _, u, v = self.frame
            D = V - origin
            X[:, 0] = D @ u
            X[:, 1] = D @ v
        return X[:, :2]

    def flip(self, V: np.ndarray, seeds: np.ndarray | None = None, allowed: np.ndarray | None = None,
             max_flips: int | None = None) -> int:
        """Run Lawson's queue from ``seeds`` (half-edge codes 3f+i; default: every edge); return the flip count.

        Parameters
        ----------
        V : (n, 3) array
            Current positions (not changed).
        seeds : (k,) int array or None, default None
            Half-edges to test first; None: every interior edge.
        allowed : (n,) bool array or None, default None
            Only edges with an allowed endpoint flip; None: all.
        max_flips : int or None, default None
            Safety cap; None: 50 x the face count.
        """
        V = np.ascontiguousarray(V, dtype=np.float64)
        n = V.shape[0]
        if allowed is None:
            allowed = np.ones(n, dtype=bool)
        if seeds is None:
            # every edge: test them all at once (in parallel), queue the ones that flip now; an edge
            # that a flip makes flippable borders that flip's quad and is queued by it
            f, i = np.nonzero(non_delaunay_nb(V, self.plane_coords(V), self.mesh, self.rules(allowed)))
            seeds = 3 * f + i
        if max_flips is None:
            max_flips = 50 * max(self.F.shape[0], 1)
        return int(lawson_nb(V, self.plane_coords(V), self.mesh, self.rules(allowed),
                             np.ascontiguousarray(seeds, dtype=np.int64), int(max_flips)))

    def non_delaunay(self, V: np.ndarray, allowed: np.ndarray | None = None) -> np.ndarray:
        """(k, 2) vertex pairs of the edges a flip would change now.

        Parameters
        ----------
        V : (n, 3) array
            Current positions.
        allowed : (n,) bool array or None, default None
            As in :meth:`flip`.
        """
        V = np.ascontiguousarray(V, dtype=np.float64)
        if allowed is None:
            allowed = np.ones(V.shape[0], dtype=bool)
        mask = non_delaunay_nb(V, self.plane_coords(V), self.mesh, self.rules(allowed))
        f, i = np.nonzero(mask)
        return np.c_[self.F[f, i], self.F[f, (i + 1) % 3]]


def flip_to_delaunay(surface, *, planar=None, feature_angle=None, dihedral_angle=DEFAULT_DIHEDRAL_ANGLE,
                     max_normal_angle=DEFAULT_MAX_NORMAL_ANGLE, selected=None, max_flips=None,
                     max_distance=None, texture_seams=True, name="mesh"):
    """Flip edges of ``surface`` until no safe flip is left (Lawson's algorithm).

    Parameters
    ----------
    surface : SurfaceMesh
        Input; not modified. Non-manifold spots and orientation flips are left as they
        are, with no flip in the faces around them (:mod:`meshlab_smooth.surface.manifold`).
    planar : bool or None, default None
        Exact planar Delaunay (True), surface criterion (False), or decide from the geometry (None).
    feature_angle : float or None, default None
        Degrees; edges whose dihedral angle exceeds it are never flipped (None: no feature edges
        beyond what ``dihedral_angle`` already excludes).
    dihedral_angle : float, default 20
        Degrees; see :class:`FlipState`.
    max_normal_angle : float, default 60
        Degrees; see :class:`FlipState`.
    selected : (n,) bool array or None, default None
        Only edges with at least one selected endpoint may flip (None: all).
    max_flips : int or None, default None
        Stop after this many flips (None: 50 x the face count, a safety cap).
    max_distance : float or None, default None
        New triangles must stay within this distance of the input surface (sampled; None: no limit).
    texture_seams : bool, default True
        Never flip texture seams (edges whose faces' per-wedge texture coordinates differ).
    name : str, default "mesh"
        How the mesh is called in error messages.

    Returns ``(new_surface, n_flips)``: the same vertices (positions, order,
    attributes) and new faces (face attributes follow the face slots, texture
    coordinates are carried).
    """
    surface.validate(name=name)
    scale = unit_scale(surface.vertices)
    if scale != 1.0:
        # decide at unit scale (exact: a power of two), so the flips do not depend on the units
        out, n_flips = flip_to_delaunay(
            surface.with_vertices(surface.vertices * scale), planar=planar, feature_angle=feature_angle,
            dihedral_angle=dihedral_angle, max_normal_angle=max_normal_angle, selected=selected,
            max_flips=max_flips, max_distance=None if max_distance is None else max_distance * scale,
            texture_seams=texture_seams, name=name)
        out.vertices = surface.vertices
        return out, n_flips
    part = manifold_part(surface) if needs_part(surface) else None
    work = surface if part is None else part.surface
    if work.n_faces == 0:
        return surface.copy(), 0
    topo = Topology(work.faces, work.n_vertices).check(name)
    locked = np.zeros(topo.F.shape, dtype=bool)
    if feature_angle is not None:
        # every sharp edge is locked (locking a noisy one costs nothing here)
        locked |= halfedge_dihedral_angles(work.vertices, topo.F, topo.N) > float(feature_angle)
    if part is not None:
        locked |= pinned_halfedges(topo.F, topo.N, part.held)
    seams = None
    if "wedge_texcoord" in work.face_attributes:
        seams = seam_halfedges(work, work.face_attributes["wedge_texcoord"])
        if texture_seams:
            locked |= seams
    guard = None
    if max_distance is not None:
        inp = InputSurface(work.vertices, work.faces)
        guard = inp.guard(inp.initial_feet(), float(max_distance))
    state = FlipState(work, planar=planar, locked=locked, dihedral_angle=dihedral_angle,
                      max_normal_angle=max_normal_angle, guard=guard, topology=topo, name=name)
    allowed = None
    if selected is not None:
        allowed = np.asarray(selected, dtype=bool)
        allowed = allowed if part is None else allowed[part.vertex_origin]
    n_flips = state.flip(work.vertices, allowed=allowed, max_flips=max_flips)
    out = work.copy()
    if n_flips:
        out.faces = state.F  # same count: face attributes stay with their slots
        carry_texture(work, out, seams)
    if part is not None:
        out = merge_back(surface, part, out)
    return out, n_flips


def is_delaunay(surface, *, planar=None, dihedral_angle=DEFAULT_DIHEDRAL_ANGLE,
                max_normal_angle=DEFAULT_MAX_NORMAL_ANGLE) -> bool:
    """True if no edge of ``surface`` would be flipped by :func:`flip_to_delaunay`.

    For a planar mesh (``planar`` None or True) this is the exact empty-circumcircle
    test of every interior edge (plus the convexity a flip needs); parameters as
    in :func:`flip_to_delaunay`.
    """
    state = FlipState(surface, planar=planar, dihedral_angle=dihedral_angle, max_normal_angle=max_normal_angle)
    return state.non_delaunay(surface.vertices).shape[0] == 0


def locally_delaunay_planar(surface) -> np.ndarray:
    """(k, 2) interior edges of a planar mesh whose opposite vertex lies strictly inside the
    circumcircle (exact incircle), whether or not a flip could fix them (concave quads count).

    Parameters
    ----------
    surface : SurfaceMesh
        Planar, manifold, consistently oriented mesh.
    """
    frame = surface.planar_frame()
    if frame is None:
        raise ValueError("locally_delaunay_planar needs a planar mesh")
    origin, _, u, v = frame
    D = surface.vertices - origin
    P = np.ascontiguousarray(np.c_[D @ u, D @ v])
    topo = Topology(surface.faces, surface.n_vertices)
    return _bad_incircle_edges(P, topo.F, topo.N)


@kernel
def _bad_incircle_nb(P, F, N):  # pragma: no cover - compiled
    out = np.zeros(F.shape, np.bool_)
    for f in range(F.shape[0]):
        for i in range(3):
            g = N[f, i]
            if g <= f:
                continue
            a = F[f, i]
            b = F[f, (i + 1) % 3]
            c = F[f, (i + 2) % 3]
            d = F[g, 0] + F[g, 1] + F[g, 2] - a - b
            if incircle_nb(P[a, 0], P[a, 1], P[b, 0], P[b, 1], P[c, 0], P[c, 1], P[d, 0], P[d, 1]) > 0:
                out[f, i] = True
    return out


def _bad_incircle_edges(P, F, N):
    mask = _bad_incircle_nb(P, F, N)
    f, i = np.nonzero(mask)
    return np.c_[F[f, i], F[f, (i + 1) % 3]]
