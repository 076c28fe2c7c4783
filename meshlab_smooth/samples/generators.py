"""Generators of the example meshes in ``sample_meshes/``."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pymeshlab
from scipy.spatial import Delaunay

from meshlab_smooth.surface.convert import to_pymeshlab
from meshlab_smooth.surface.mesh import SurfaceMesh

from ..io.surface import MESHLAB_LOCK


def bumpy_torus_isosurface(voxel_size: float = 0.05, bumps: float = 0.08) -> SurfaceMesh:
    """Marching-cubes isosurface of a bumpy torus (pymeshlab ``create_implicit_surface``).

    Marching cubes leaves many needles and caps: a realistic input for smoothing.

    Parameters
    ----------
    voxel_size : float
        Grid step; 0.05 gives about 20k faces (the benchmark's case), 0.08 about 8k. Default 0.05.
    bumps : float
        Amplitude of the sinusoidal bumps on the tube radius. Default 0.08.
    """
    # torus of radii 1 and 0.4 with 6x3 bumps on the tube
    expr = (f"(sqrt(x*x+y*y)-1)*(sqrt(x*x+y*y)-1)+z*z-"
            f"(0.4+{bumps}*sin(6*atan2(y,x))*cos(3*atan2(z,sqrt(x*x+y*y)-1)))^2")
    with MESHLAB_LOCK:  # MeshLab's filters share state between threads
        ms = pymeshlab.MeshSet()
        # the box leaves more than a voxel of margin around the surface (|z| <= 0.48,
        # radius <= 1.48), or marching cubes leaves holes where it touches the box
        ms.create_implicit_surface(voxelsize=voxel_size, minx=-1.8, miny=-1.8, minz=-0.8,
                                   maxx=1.8, maxy=1.8, maxz=0.8, expr=expr)
        ms.meshing_remove_duplicate_vertices()
        ms.meshing_remove_null_faces()
        ms.meshing_remove_unreferenced_vertices()
        m = ms.current_mesh()
    return SurfaceMesh(np.array(m.vertex_matrix()), np.array(m.face_matrix(), dtype=np.int64))


def square_delaunay(n_interior: int = 300, n_per_side: int = 12, seed: int = 0) -> SurfaceMesh:
    """Planar Delaunay triangulation of random points in the unit square plus boundary points.

    The thesis's 2D test case (section 4.1: about 300 points in a square).

    Parameters
    ----------
    n_interior : int
        Random interior points. Default 300.
    n_per_side : int
        Points per side of the square, corners included once. Default 12.
    seed : int
        Random seed. Default 0.
    """
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, 1.0, n_per_side, endpoint=False)
    zeros, ones = np.zeros_like(t), np.ones_like(t)
    boundary = np.concatenate([np.c_[t, zeros], np.c_[ones, t], np.c_[1 - t, ones], np.c_[zeros, 1 - t]])
    interior = rng.uniform(0.02, 0.98, size=(n_interior, 2))
    points = np.concatenate([boundary, interior])
    tri = Delaunay(points).simplices.astype(np.int64)
    # counterclockwise, so the normals point to +z
    a, b, c = points[tri[:, 0]], points[tri[:, 1]], points[tri[:, 2]]
    cross = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
    tri[cross < 0] = tri[cross < 0][:, [0, 2, 1]]
    return SurfaceMesh(np.c_[points, np.zeros(len(points))], tri)


def plate_with_hole(size: float = 100.0, thickness: float = 3.0, radius: float = 2.0,
                    segments: int = 128, counterbore: tuple[float, float] | None = None) -> SurfaceMesh:
    """A square plate with a round hole through its middle, tessellated as CAD exporters do.

    Each face of the plate is a fan from its four corners to the hole's rim (long slivers
    towards the rim), each side wall two triangles (needles as long as the plate), every wall of
    the hole one strip of two triangles per rim segment: a closed, consistently oriented surface
    whose every triangle but the fans' is a sliver.

    Parameters
    ----------
    size : float
        Side of the square. Default 100.
    thickness : float
        Height of the plate (z from 0 to ``thickness``). Default 3.
    radius : float
        Radius of the hole. Default 2.
    segments : int
        Rim segments, a multiple of 4 (a rim vertex sits under each corner's sector boundary).
        Default 128.
    counterbore : (radius, depth) or None
        A wider hole of this radius from the top down to this depth (a narrow floor ring between
        two walls). Default None.
    """
    if segments % 4 or segments < 8:
        raise ValueError(f"segments must be a multiple of 4 and at least 8, got {segments}")
    outer = radius if counterbore is None else counterbore[0]
    if not 0 < radius <= outer < 0.5 * size:
        raise ValueError(f"the hole's radii must lie between 0 and half the size, got {radius}, {outer}")
    if counterbore is not None and not 0 < counterbore[1] < thickness:
        raise ValueError(f"the counterbore's depth must lie between 0 and the thickness, got {counterbore[1]}")
    c = 0.5 * size
    angle = 2.0 * np.pi * np.arange(segments) / segments
    circle = np.c_[np.cos(angle), np.sin(angle)]
    corners = c * np.array([[1.0, 1.0], [-1.0, 1.0], [-1.0, -1.0], [1.0, -1.0]])
    # rims from the bottom up: (radius, z)
    rims = [(radius, 0.0), (radius, thickness)]
    if counterbore is not None:
        depth = thickness - counterbore[1]
        rims = [(radius, 0.0), (radius, depth), (outer, depth), (outer, thickness)]
    V = np.r_[np.c_[corners, np.full(4, thickness)], np.c_[corners, np.zeros(4)]]
    first = []
    for r, z in rims:
        first.append(V.shape[0])
        V = np.r_[V, np.c_[r * circle, np.full(segments, z)]]
    quarter = segments // 4
    faces = []
    for k in range(4):  # the top fan, counterclockwise seen from +z, and the bottom one reversed
        t, b = first[-1], first[0]
        for i in range(k * quarter, (k + 1) * quarter):
            faces.append([t + i, k, t + (i + 1) % segments])
            faces.append([b + (i + 1) % segments, 4 + k, b + i])
        j = ((k + 1) * quarter) % segments
        faces.append([t + j, k, (k + 1) % 4])
        faces.append([4 + (k + 1) % 4, 4 + k, b + j])
    for lower, upper in zip(first[:-1], first[1:]):  # walls and floor ring, facing the hole
        for i in range(segments):
            a, b = upper + i, upper + (i + 1) % segments
            a0, b0 = lower + i, lower + (i + 1) % segments
            faces += [[a, b, a0], [b, b0, a0]]
    for k in range(4):  # the sides face outwards
        a, b = k, (k + 1) % 4
        faces += [[a, a + 4, b], [b, a + 4, b + 4]]
    return SurfaceMesh(V, np.asarray(faces, np.int64))


def jittered_patch(n: int = 24, jitter: float = 0.35, height: float = 0.15, seed: int = 0) -> SurfaceMesh:
    """Open, gently curved grid patch with jittered vertices (one boundary loop).

    Parameters
    ----------
    n : int
        Grid cells per side. Default 24.
    jitter : float
        Random in-plane displacement of interior vertices, as a fraction of the cell size. Default 0.35.
    height : float
        Amplitude of the bump z = height * sin(pi x) sin(pi y). Default 0.15.
    seed : int
        Random seed. Default 0.
    """
    rng = np.random.default_rng(seed)
    g = np.linspace(0.0, 1.0, n + 1)
    x, y = np.meshgrid(g, g, indexing="ij")
    xy = np.c_[x.ravel(), y.ravel()]
    interior = (xy > 0).all(axis=1) & (xy < 1).all(axis=1)
    xy[interior] += rng.uniform(-jitter, jitter, size=(interior.sum(), 2)) / n
    z = height * np.sin(np.pi * xy[:, 0]) * np.sin(np.pi * xy[:, 1])
    idx = np.arange((n + 1) ** 2).reshape(n + 1, n + 1)
    a, b, c, d = idx[:-1, :-1].ravel(), idx[1:, :-1].ravel(), idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()
    faces = np.concatenate([np.c_[a, b, c], np.c_[a, c, d]]).astype(np.int64)
    return SurfaceMesh(np.c_[xy, z], faces)


def tangled_sphere(subdiv: int = 5, noise: float = 0.3, seed: int = 0) -> SurfaceMesh:
    """pymeshlab's icosphere (``create_sphere(subdiv)``, radius 1) with folded triangles.

    Every vertex moves in its tangent plane by a normal random offset of standard deviation
    ``noise`` x the mean edge length and is put back on the sphere; at the defaults (20,480
    faces) 649 triangles are folded over (their normal points into the sphere).

    Parameters
    ----------
    subdiv : int, default 5
        Subdivision level (5: 20,480 faces, 8: 1.31M).
    noise : float, default 0.3
        Offset scale in mean edge lengths (0.15: no folds).
    seed : int, default 0
        Random seed.
    """
    ms = pymeshlab.MeshSet()
    ms.create_sphere(subdiv=subdiv)
    m = ms.current_mesh()
    V = np.array(m.vertex_matrix(), dtype=np.float64)
    F = np.array(m.face_matrix(), dtype=np.int64)
    h = SurfaceMesh(V, F).mean_edge_length
    r = np.linalg.norm(V, axis=1, keepdims=True)
    n = V / r
    d = np.random.default_rng(seed).normal(size=V.shape) * (noise * h)
    d -= np.einsum("ij,ij->i", d, n)[:, None] * n
    W = V + d
    return SurfaceMesh(W / np.linalg.norm(W, axis=1, keepdims=True) * r, F)


def tangled_surface(surface: SurfaceMesh, noise: float = 0.3, normal_noise: float = 0.0,
                    seed: int = 0) -> SurfaceMesh:
    """A copy of ``surface`` with folded triangles, as noisy tessellations and scans have.

    Every interior vertex moves in its tangent plane by a normal random offset of standard
    deviation ``noise`` x the mean edge length and is put back on ``surface`` (closest point);
    then, with ``normal_noise``, along its normal by such an offset (scanner noise). Boundary
    vertices stay.

    Parameters
    ----------
    surface : SurfaceMesh
        A manifold mesh.
    noise : float, default 0.3
        Tangential offset scale in mean edge lengths.
    normal_noise : float, default 0
        Offset scale along the normal, in mean edge lengths.
    seed : int, default 0
        Random seed.
    """
    from meshlab_smooth.surface.geometry import degenerate_face_mask
    from meshlab_smooth.surface.projection import InputSurface
    from meshlab_smooth.surface.stars import FaceGeometry

    V = np.asarray(surface.vertices, dtype=np.float64)
    F = np.asarray(surface.faces, dtype=np.int64)
    h = surface.mean_edge_length
    normals = FaceGeometry(V, F).vertex_normals()
    rng = np.random.default_rng(seed)
    d = rng.normal(size=V.shape) * (noise * h)
    d -= np.einsum("ij,ij->i", d, normals)[:, None] * normals
    inner = ~np.isin(np.arange(V.shape[0]), surface.edges[surface.edge_face_count == 1].reshape(-1))
    inp = InputSurface(V, F)
    Q, _, _ = inp.project(V[inner] + d[inner], inp.initial_feet()[inner])
    W = V.copy()
    W[inner] = Q
    # two vertices pushed onto the same input edge or corner make a zero-area face: put them back
    for _ in range(20):
        flat = degenerate_face_mask(W, F)
        if not flat.any():
            break
        back = np.unique(F[flat])
        W[back] = V[back]
    if normal_noise:
        W[inner] += rng.normal(size=(int(inner.sum()), 1)) * (normal_noise * h) * normals[inner]
    return SurfaceMesh(W, F)


def tangled_tet_mesh(tet, share: float = 0.01, seed: int = 0):
    """A copy of the tet mesh ``tet`` whose interior points are jittered until ``share`` of its
    tets are inverted (a consistently listed, tangled mesh; the boundary stays).

    The jitter is a fixed normal random direction per point, scaled up in 100 steps of 0.01 x
    the mean edge length until the share of inverted tets is reached.

    Parameters
    ----------
    tet : TetMesh
        A valid mesh.
    share : float, default 0.01
        Share of inverted tets to reach.
    seed : int, default 0
        Random seed.
    """
    from meshlab_smooth.tet.mesh import TetMesh, tet_orientation

    rng = np.random.default_rng(seed)
    P, T = tet.points, tet.tets
    e = tet.edges
    h = float(np.linalg.norm(P[e[:, 0]] - P[e[:, 1]], axis=1).mean())
    inner = tet.vertex_class == 0
    noise = rng.normal(size=(int(inner.sum()), 3))
    for scale in np.linspace(0.01, 1.0, 100):
        Q = P.copy()
        Q[inner] += noise * scale * h
        if (tet_orientation(Q, T) < 0).mean() >= share:
            break
    return TetMesh(Q, T, name=f"tangled {tet.name}")


def pymeshlab_sample_path(name: str) -> Path:
    """Path of a mesh shipped in the installed pymeshlab wheel (e.g. ``"bunny.obj"``)."""
    path = Path(pymeshlab.__file__).parent / "tests" / "sample_meshes" / name
    if not path.exists():
        raise FileNotFoundError(f"pymeshlab ships no sample mesh called {name!r} ({path})")
    return path


#: file name -> generator of the files in sample_meshes/
SAMPLES = {
    "bumpy_torus.ply": lambda: bumpy_torus_isosurface(voxel_size=0.08),
    "square_delaunay.ply": square_delaunay,
    "jittered_patch.ply": jittered_patch,
}


def write_samples(folder: str | Path) -> list[Path]:
    """Write every sample mesh into ``folder``; return the paths."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, make in SAMPLES.items():
        ms = pymeshlab.MeshSet()
        ms.add_mesh(to_pymeshlab(make()), name)
        path = folder / name
        with MESHLAB_LOCK:
            ms.save_current_mesh(str(path), binary=True, save_vertex_normal=False)
        paths.append(path)
    return paths
