"""Quality remeshing: change the vertex set where smoothing alone cannot reach.

CAD exports and scans carry triangles no vertex move can fix (slivers from a hole's rim to a
plate's edge, caps and needles between feature curves). Each iteration here

1. splits edges longer than 4/3 of their target length, new points on the input surface or
   exactly on the input's feature and boundary curves;
2. collapses edges shorter than 4/5 of it where topology, features, quality and distance allow
   (:mod:`meshlab_smooth.remeshing.edge_ops`);
3. restores the Delaunay property by flips and moves every vertex towards its ODT point where
   that does not lower the smallest angle around it (the thesis's smart variant of Algorithm 1,
   T. Prasad, "A comparative study of mesh smoothing methods with flipping in 2D and 3D",
   Rutgers-Camden 2018), projected back onto the input surface or curve;

and the worst faces are polished at the end (:mod:`meshlab_smooth.smoothing.polish`). Target
lengths are adaptive by default (:mod:`meshlab_smooth.remeshing.sizing`) or one given length.

Features: edges sharper than ``feature_angle`` and boundary edges stay on the input's curves
(new curve points are projected onto them, a curve vertex leaves only along its curve, and only
while the shortened curve stays within ``curve_tolerance`` of the input curve); corners (curve
ends, vertices where other than two curve edges meet, turns sharper than ``corner_angle``, cone
points such as a cone's tip, and
input curve vertices where the curve bends by more than ``curve_tolerance``: sliding them would
cut the bend) never move. Every change is checked: no inverted, folded (``max_normal_angle`` from the input normal) or
degenerate face, manifold with the same genus and boundary loops, orientation kept, and with
``max_distance`` every collapsed, flipped or moved face stays that close to the input.

The iteration scheme is M. Botsch and L. Kobbelt's, "A remeshing approach to multiresolution
modeling", SGP 2004; the operators are H. Hoppe et al.'s, "Mesh optimization", SIGGRAPH 1993.
"""

from __future__ import annotations

import math
import time

import numpy as np

from meshlab_smooth.errors import FilterError
from meshlab_smooth.flips.surface_flip import DEFAULT_MAX_NORMAL_ANGLE, FlipState, robust_face_normals
from meshlab_smooth.remeshing.edge_ops import collapse_pass_nb, split_pass_nb
from meshlab_smooth.remeshing.sizing import (
    GRADATION,
    SizeField,
    adaptive_lengths,
    curve_bend_spacing,
    curve_gaps,
    edge_sources,
    faces_for_sizes,
    fixed_curve_spacing,
)
from meshlab_smooth.smoothing.framework import check_input
from meshlab_smooth.smoothing.methods import CODES
from meshlab_smooth.smoothing.polish import DEFAULT_POLISH_ANGLE, polish_worst
from meshlab_smooth.smoothing.sequential import sweep_nb
from meshlab_smooth.smoothing.untangle import untangle_folds
from meshlab_smooth.smoothing.vertex_ops import DistanceCertificates
from meshlab_smooth.surface.features import (
    AGREE_ANGLE,
    CONE_DEFICIT,
    FIXED,
    FREE,
    SLIDE,
    VertexMoves,
    vertex_constraints,
)
from meshlab_smooth.surface.geometry import face_normals, largest_corner_move, sin_min_angle
from meshlab_smooth.surface.manifold import needs_part
from meshlab_smooth.surface.mesh import SurfaceMesh
from meshlab_smooth.surface.orientation import against_orientation, folded_faces, local_orientation
from meshlab_smooth.surface.operators import compact, editable_mesh, grown_rows, more_rows
from meshlab_smooth.surface.projection import InputSurface
from meshlab_smooth.surface.topology import Topology, curve_neighbors

#: defaults as fractions of the bounding-box diagonal
APPROX_ERROR = 3e-4
MIN_LENGTH = 2.5e-3
MAX_LENGTH = 5e-2
MAX_DISTANCE = 5e-4
CURVE_TOLERANCE = 5e-5
#: degrees; a curve turning more than this at a vertex makes it a corner
CORNER_ANGLE = 30.0
#: split above and collapse below these multiples of the target length (Botsch and Kobbelt)
SPLIT_RATIO = 4.0 / 3.0
COLLAPSE_RATIO = 4.0 / 5.0
#: split passes per iteration (each halves the edges still too long)
SPLIT_PASSES = 4
#: an iteration's splits stop at this multiple of the vertex count the target lengths ask for
SPLIT_BUDGET = 2
#: most faces the sizes may ask for (a target length given in the wrong unit would otherwise fill the memory)
MAX_FACES = 10_000_000
#: an iteration whose splits and collapses change fewer than this share of the vertices makes
#: the next one the last
SETTLED_SHARE = 0.05
#: smart ODT sweeps per iteration, and in the last one
SMOOTHING_SWEEPS = 1
FINAL_SWEEPS = 2
#: the polish treats the faces within this many degrees of the smallest angle or in this lowest
#: percentage of the faces (under 40 degrees), in up to POLISH_SWEEPS passes
POLISH_MARGIN = 15.0
POLISH_SHARE = 3.0
POLISH_SWEEPS = 8


def _reference_normals(V: np.ndarray, F: np.ndarray, N: np.ndarray) -> np.ndarray:
    """(m, 3) the normal every face is checked against: its own where it agrees with a neighbour's
    (a CAD sliver on a flat face: exact), the robust one elsewhere (a marching-cubes needle's own
    normal is noise)."""
    own = face_normals(V, F)
    robust = robust_face_normals(V, F)
    g = np.maximum(N, 0)
    cos = np.stack([np.einsum("ij,ij->i", own, own[g[:, i]]) for i in range(3)], axis=1)
    agree = ((N >= 0) & (cos > math.cos(math.radians(AGREE_ANGLE)))).any(axis=1)
    agree &= np.linalg.norm(own, axis=1) > 0.5
    return np.where(agree[:, None], own, robust)


def _curve_neighbors(F: np.ndarray, N: np.ndarray, locked: np.ndarray, kind: np.ndarray):
    """(prev, next) curve neighbours of every sliding vertex (-1 elsewhere; a sliding vertex
    without exactly two becomes FIXED, in ``kind``)."""
    f, i = np.nonzero((N < 0) | (locked & (N > np.arange(F.shape[0])[:, None])))
    prev, nxt, deg = curve_neighbors(F[f, i], F[f, (i + 1) % 3], kind.shape[0])
    slide = kind == SLIDE
    prev[~slide] = -1
    nxt[~slide] = -1
    kind[slide & (deg != 2)] = FIXED
    return prev, nxt


def _curve_bends(V: np.ndarray, topology: Topology, locked: np.ndarray, kind: np.ndarray,
                 curve_tol: float) -> np.ndarray:
    """Sliding input vertices where the input curve bends by more than ``curve_tol``: the distance
    from the vertex to the chord of its two curve neighbours. Sliding such a vertex along the curve
    would cut the bend (a polygonal hole rim: every input vertex), so it stays where it is."""
    probe = kind.copy()
    prev, nxt = _curve_neighbors(topology.F, topology.N, locked, probe)
    v = np.flatnonzero((probe == SLIDE) & (prev >= 0))
    a, b = V[prev[v]], V[nxt[v]]
    ab = b - a
    t = np.clip(np.einsum("ij,ij->i", V[v] - a, ab) / np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-300), 0.0, 1.0)
    dev = np.linalg.norm(V[v] - (a + t[:, None] * ab), axis=1)
    out = np.zeros(kind.shape[0], dtype=bool)
    out[v[dev > curve_tol]] = True
    return out


def remesh_surface(surface: SurfaceMesh, *, target_length: float | None = None, approx_error: float | None = None,
                   min_length: float | None = None, max_length: float | None = None, input_resolution: float = 0.5,
                   iterations: int = 8,
                   feature_angle: float | None = 60.0, corner_angle: float = CORNER_ANGLE,
                   max_distance: float | None = None, curve_tolerance: float | None = None,
                   max_normal_angle: float = DEFAULT_MAX_NORMAL_ANGLE, smoothing_sweeps: int = SMOOTHING_SWEEPS,
                   final_sweeps: int = FINAL_SWEEPS, polish: bool = True, seed: int = 0, progress: bool = False,
                   max_faces: int = MAX_FACES, name: str = "mesh"):
    """Remesh ``surface`` for triangle quality; return ``(new_surface, stats)``.

    Parameters
    ----------
    surface : SurfaceMesh
        Manifold, consistently oriented input without zero-area faces; not modified.
    target_length : float or None, default None
        One target edge length (absolute) everywhere. None: adaptive, from the curvature.
    approx_error : float or None, default None
        Adaptive sizing: wanted distance between an edge and the surface under it (absolute;
        default 3e-4 of the bounding-box diagonal).
    min_length, max_length : float or None, default None
        Bounds of the adaptive target length (absolute; defaults 2.5e-3 and 5e-2 of the diagonal).
    input_resolution : float, default 0.5
        Adaptive sizing: keep target lengths above this times the spacing at which the input's
        curvature was measured, its facet width (:func:`meshlab_smooth.remeshing.sizing.adaptive_lengths`;
        0: no floor).
    iterations : int, default 8
        Most split, collapse, flip and smooth rounds (the round after one that changed fewer than
        1% of the vertices is the last).
    feature_angle : float or None, default 60
        Degrees; sharper edges are feature curves and stay exact. None: no features.
    corner_angle : float, default 30
        Degrees; curve vertices where the curve turns more than this are corners (never move).
    max_distance : float or None, default None
        Largest sampled distance of any changed face from the input (absolute; default 5e-4 of
        the diagonal).
    curve_tolerance : float or None, default None
        Largest distance of a shortened curve edge from the input curve (absolute; default 5e-5
        of the diagonal).
    max_normal_angle : float, default 60
        Degrees; no face turns further than this from the input normal under it.
    smoothing_sweeps : int, default 1
        Smart ODT sweeps per iteration.
    final_sweeps : int, default 2
        Smart ODT sweeps in the last iteration.
    polish : bool, default True
        Polish the worst faces at the end (those within 15 degrees of the smallest angle or in the
        lowest 3%, under 40 degrees).
    seed : int, default 0
        Vertex order of the smoothing sweeps.
    progress : bool, default False
        Print one line per iteration.
    max_faces : int, default 10,000,000
        Refuse sizes that ask for more faces than this (over the input's area, equilateral triangles).
    name : str, default "mesh"
        How the mesh is called in error messages.

    Returns
    -------
    new_surface : SurfaceMesh
        The remeshed surface. Input vertices that survive keep their order and come first; a
        new vertex takes the attributes of the nearest corner of the input face under it, every
        face those of the input face it descends from (per-wedge texture coordinates are dropped:
        ``stats["dropped"]``).
    stats : dict
        Per-iteration splits, collapses, faces and smallest angle; seconds; vertex counts by kind;
        ``vertex_origin`` (the input vertex whose attributes every vertex took) and ``face_origin``
        (the input face of every face).
    """
    t0 = time.perf_counter()
    if iterations < 0:
        raise FilterError(f"iterations must be >= 0, got {iterations}")
    for label, value in (("target_length", target_length), ("approx_error", approx_error),
                         ("min_length", min_length), ("max_length", max_length),
                         ("max_distance", max_distance), ("curve_tolerance", curve_tolerance)):
        if value is not None and not (value > 0 and math.isfinite(value)):
            raise FilterError(f"{label} must be a positive length or None, got {value}")
    topology = check_input(surface, name=name)
    # check_input's topology is of the manifold part when the mesh is not all manifold and coherently oriented
    if topology is None or needs_part(surface):
        raise FilterError(f"{name}: remeshing needs a manifold, consistently oriented mesh; repair it "
                          "first (MeshLab: meshing_repair_non_manifold_edges / _vertices, "
                          "meshing_re_orient_faces_coherently)")
    diag = surface.bounding_box_diagonal
    frame = surface.planar_frame()
    planar = frame is not None
    if planar:
        origin, normal, u, v = frame
        D = surface.vertices - origin
        W = np.c_[D @ u, D @ v, np.zeros(surface.n_vertices)]
        work = SurfaceMesh(W, surface.faces)
    else:
        work = surface
    V0, F0 = work.vertices, topology.F
    limit = float(max_distance) if max_distance is not None else MAX_DISTANCE * diag
    curve_tol = float(curve_tolerance) if curve_tolerance is not None else CURVE_TOLERANCE * diag
    # folded input faces are untangled first, on the input surface and within the distance bound
    # (a deep pleat needs a larger max_distance than the default); the untangled mesh is then the
    # input of everything below (the normals of folded input faces would make later checks keep
    # the folds), its features found as on any input; folds left stay as they were
    orientation = local_orientation(V0, F0)
    folded = folded_faces(V0, F0, orientation)
    V1, untangled = V0, None
    if folded.any():
        cons = vertex_constraints(work, boundary="slide", feature_angle=feature_angle, corner_angle=corner_angle,
                                  topology=topology, folded=against_orientation(V0, F0, orientation))
        inp = InputSurface(V0, F0, cons.curve_edges, curve_through=cons.kind == SLIDE, two_sided=False)
        V1, _, untangled = untangle_folds(V0, F0, cons.kind == FREE, orientation, None if planar else inp,
                                          inp.initial_feet(), limit, folded=folded)
    work1 = work if V1 is V0 else SurfaceMesh(V1, F0)
    cons = vertex_constraints(work1, boundary="slide", feature_angle=feature_angle, corner_angle=corner_angle,
                              topology=topology, cone_deficit=CONE_DEFICIT)
    kind = cons.kind.copy()
    kind[_curve_bends(V1, topology, cons.locked, kind, curve_tol)] = FIXED
    n_fixed = int((kind == FIXED).sum())
    # the sampled check from the faces' side: the two-sided one refuses too many of the operations
    # that mend slivers (whose planes are ill-defined), and a refused mend can leave a worse face
    inp = InputSurface(V1, F0, cons.curve_edges, curve_through=kind == SLIDE, two_sided=False)
    feet = inp.initial_feet()
    sources = ()
    lo = None
    if target_length is not None:
        h_in = np.full(V0.shape[0], float(target_length))
        h_face = np.full(F0.shape[0], float(target_length))
    else:
        eps = approx_error if approx_error is not None else APPROX_ERROR * diag
        lo = min_length if min_length is not None else MIN_LENGTH * diag
        hi = max_length if max_length is not None else MAX_LENGTH * diag
        if lo > hi:
            raise FilterError(f"min_length {lo} is larger than max_length {hi}")
        # the spacing the feature curves keep: fixed rims their input spacing, sliding ones what the
        # curve tolerance allows
        upper = np.minimum(fixed_curve_spacing(V1, cons.curve_edges, kind == FIXED),
                           curve_bend_spacing(V1, cons.curve_prev, cons.curve_next, kind == SLIDE, curve_tol,
                                              corner_angle))
        h_in, h_face = adaptive_lengths(V1, F0, topology.N, cons.feature, eps, lo, hi, GRADATION, input_resolution,
                                        upper=upper)
        # before the size sources, whose samples a tiny length would multiply (they only lower the sizes)
        _refuse_too_many_faces(faces_for_sizes(V1, F0, h_face), max_faces, None, lo, diag, name)
        sources = (edge_sources(V1, F0, topology.N, h_face),
                   curve_gaps(V1, cons.curve_edges, spacing=lo, reach=hi, min_length=lo))
    size_at = SizeField(V1, h_in, h_face, GRADATION, sources)
    h_in = size_at.vertex_sizes
    expected_faces = size_at.expected_faces(V1, F0)
    _refuse_too_many_faces(expected_faces, max_faces, target_length, lo, diag, name)
    cos_ref = math.cos(math.radians(max_normal_angle))
    rng = np.random.default_rng(seed)

    # the state carried from one round to the next
    V = V1.copy()
    F, N, vf = topology.F.copy(), topology.N.copy(), topology.vf.copy()
    locked = cons.locked.copy()
    RN = _reference_normals(V1, F0, topology.N)
    segs = inp.initial_segments()
    vsrc = np.arange(V.shape[0], dtype=np.int64)
    face_origin = np.arange(F.shape[0], dtype=np.int64)
    # upper bounds of the faces' distances to the input (the input's own faces: 0), which spare the
    # smoothing the distance check of a face that moves by less than its slack
    bounds = np.zeros(F.shape[0])
    rounds = []
    settled = False
    for it in range(iterations):
        h = h_in[np.maximum(vsrc, 0)]
        new = np.flatnonzero(vsrc < 0)  # input vertices keep their sizes, new ones read the field
        h[new] = size_at(V[new], feet[new])
        # splits stop at a multiple of the vertex count the sizes ask for: never millions of
        # triangles to repair one sliver
        cap = V.shape[0] + SPLIT_BUDGET * expected_faces // 2 + 1024
        spare = max(V.shape[0], 1024)
        M = editable_mesh(V, F, N, vf, locked, RN, spare)
        kind_c, h_c, feet_c, segs_c, vsrc_c = _vertex_rows(spare, kind, h, feet, segs, vsrc)
        splits = passes = 0
        while passes < SPLIT_PASSES:
            s, full = split_pass_nb(M, h_c, kind_c, feet_c, segs_c, vsrc_c, inp.arrays, SPLIT_RATIO, cos_ref,
                                    planar)
            splits += int(s)
            if full and M.cnt[0] < cap:  # out of spare rows: grow them and finish the pass (an
                # unsplit long curve edge would leave the faces along it to the smoothing, which
                # flattens them)
                spare = max(min(int(M.cnt[0]), cap - int(M.cnt[0])), 1024)
                M = more_rows(M, spare)
                kind_c, h_c, feet_c, segs_c, vsrc_c = _vertex_rows(spare, kind_c, h_c, feet_c, segs_c, vsrc_c)
                continue
            passes += 1
            if s == 0 or full:
                break
        collapses = int(collapse_pass_nb(M, h_c, kind_c, feet_c, segs_c, inp.arrays, COLLAPSE_RATIO, SPLIT_RATIO,
                                         cos_ref, curve_tol, limit))
        C = compact(M)
        bounds = _carried_bounds(bounds, V, F, C)
        keep = C.vertex_source
        V, F, locked, RN = C.V, C.F, C.locked, C.RN
        kind, feet, segs, vsrc = kind_c[keep], feet_c[keep], segs_c[keep], vsrc_c[keep]
        face_origin = face_origin[C.origin]
        # once the splits and collapses have (nearly) stopped, the next round is the last
        last = it == iterations - 1 or settled
        settled = splits + collapses <= SETTLED_SHARE * V.shape[0]
        flips = _smooth(V, F, locked, RN, kind, feet, segs, inp, limit, planar,
                        final_sweeps if last else smoothing_sweeps, rng, polish and last, max_normal_angle, bounds)
        F, N, locked, RN = flips["F"], flips["N"], flips["locked"], flips["RN"]
        vf = flips["vf"]
        q = sin_min_angle(V, F)
        rounds.append({"splits": splits, "collapses": collapses, "flips": flips["count"],
                       "faces": int(F.shape[0]), "min_angle": float(np.degrees(np.arcsin(q.min()))),
                       "under_20": int((q < math.sin(math.radians(20.0))).sum())})
        if progress:
            r = rounds[-1]
            print(f"remeshing {it + 1}/{iterations}: {r['splits']} splits, {r['collapses']} collapses, "
                  f"{r['flips']} flips, {r['faces']} faces, min angle {r['min_angle']:.2f} deg, "
                  f"{r['under_20']} under 20 deg", flush=True)
        if last:
            break
    if planar:
        origin, normal, u, v = frame
        V = origin + V[:, :1] * u + V[:, 1:2] * v
    out, dropped, vertex_origin = _with_attributes(surface, V, F, vsrc, feet, F0, face_origin)
    stats = {"vertex_origin": vertex_origin, "face_origin": face_origin, "iterations": rounds,
             "seconds": time.perf_counter() - t0, "input_faces": int(surface.n_faces),
             "faces": int(F.shape[0]), "expected_faces": expected_faces, "vertices": int(V.shape[0]), "dropped": dropped,
             "fixed_vertices": n_fixed, "feature_edges": cons.n_feature_edges,
             "max_distance": limit, "curve_tolerance": curve_tol,
             "folded_faces": [int(folded.sum()), int(folded_faces(V, F).sum())], "untangle": untangled}
    return out, stats


def _refuse_too_many_faces(faces, max_faces, target_length, min_length, diag, name):
    """Raise if sizes asking for about ``faces`` faces ask for more than ``max_faces``."""
    if faces <= max_faces:
        return
    asked = f"target_length {target_length:g}" if target_length is not None else f"min_length {min_length:g}"
    raise FilterError(f"{name}: {asked} asks for about {faces:.3g} faces, more than max_faces ({max_faces:g}); "
                      f"choose a larger length (the bounding-box diagonal is {diag:g})")


def _vertex_rows(spare, kind, h, feet, segs, vsrc):
    """The per-vertex arrays that travel with the editable mesh, with ``spare`` rows for new
    vertices (a spare vertex is FIXED, of size 0, over no input face or segment, from no input
    vertex until a split sets it)."""
    return (grown_rows(kind, spare, FIXED), grown_rows(h, spare, 0.0), grown_rows(feet, spare, -1),
            grown_rows(segs, spare, -1), grown_rows(vsrc, spare, -1))


def _carried_bounds(bounds, V, F, C):
    """The faces' distance bounds ``bounds`` of the mesh ``(V, F)`` carried to ``C``, the compacted mesh
    after a round's splits and collapses: a face with the same vertices keeps its bound plus its corners'
    move; any other face has none (inf)."""
    out = np.full(C.F.shape[0], np.inf)
    src = C.face_source
    f = np.flatnonzero(src < F.shape[0])
    f = f[np.all(C.vertex_source[C.F[f]] == F[src[f]], axis=1)]
    out[f] = bounds[src[f]] + largest_corner_move(C.V[C.F[f]], V[F[src[f]]])
    return out


def _smooth(V, F, locked, RN, kind, feet, segs, inp, limit, planar, sweeps, rng, polish, max_normal_angle, bounds):
    """Delaunay flips, then ``sweeps`` smart ODT sweeps (and the polish), in place on ``V``, ``feet``,
    ``segs`` and the faces' distance bounds ``bounds`` (which faces keep through the flips: their slots
    stay); returns the new connectivity."""
    n = V.shape[0]
    st = FlipState(SurfaceMesh(V, F), planar=planar, locked=locked, reference_normals=RN,
                   max_normal_angle=max_normal_angle, guard=inp.guard(feet, limit), topology=Topology(F, n))
    count = st.flip(V)
    bounds[np.any(st.F != F, axis=1)] = limit  # the flips' guard checked them at the limit
    cert = DistanceCertificates.from_bounds(bounds, V, st.F)
    prev, nxt = _curve_neighbors(st.F, st.N, st.locked, kind)
    moves = VertexMoves(kind, prev, nxt)
    movable = np.flatnonzero(kind != FIXED)
    allowed = np.ones(n, dtype=bool)
    for _ in range(sweeps):
        order = np.ascontiguousarray(rng.permutation(movable), dtype=np.int64)
        # smart moves (no star gets worse) without immediate flips: the round's flips and the
        # polish restore Delaunay; flipping after every move cost four times the sweep's time
        _, _, nflips, _ = sweep_nb(order, CODES["odt"], True, False, V, st.mesh, st.rules(allowed), moves,
                                   not planar, inp.arrays, feet, segs, limit, 50 * max(n, 1), cert.d, cert.F, cert.X)
        count += int(nflips)
    bounds[:] = cert.bounds(V, st.F, limit)
    if polish:
        # only the worst few percent of the faces: a remeshed CAD part has thousands under 40 deg,
        # and polishing them all cost most of the run for little
        q = np.degrees(np.arcsin(np.minimum(sin_min_angle(V, st.F), 1.0)))
        angle = min(DEFAULT_POLISH_ANGLE, max(q.min() + POLISH_MARGIN, np.percentile(q, POLISH_SHARE)))
        count += polish_worst(V, st, inp, moves, feet, segs, project=not planar, max_distance=limit,
                              angle=angle, sweeps=POLISH_SWEEPS, distance_bounds=bounds)["flips"]
    return {"F": st.F, "N": st.N, "vf": st.vf, "locked": st.locked, "RN": st.RN, "count": count}


def _with_attributes(surface: SurfaceMesh, V, F, vsrc, feet, F0, face_origin):
    """The result as a SurfaceMesh with the input's attributes carried (see remesh_surface)."""
    src = vsrc.copy()
    new = np.flatnonzero(src < 0)
    if new.size:
        corners = F0[feet[new]]
        d = np.linalg.norm(surface.vertices[corners] - V[new][:, None, :], axis=2)
        src[new] = corners[np.arange(new.size), d.argmin(axis=1)]
    vattrs = {k: np.asarray(a)[src] for k, a in surface.vertex_attributes.items()}
    fattrs, dropped = {}, []
    for k, a in surface.face_attributes.items():
        if k == "wedge_texcoord":
            dropped.append(k)
            continue
        fattrs[k] = np.asarray(a)[face_origin]
    return SurfaceMesh(V, F, vertex_attributes=vattrs, face_attributes=fattrs), dropped, src
