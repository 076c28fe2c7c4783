"""Tetrahedral meshes from closed triangle surfaces with TetGen.

Uses the ``tetgen`` PyPI package (H. Si, "TetGen, a Delaunay-based quality
tetrahedral mesh generator", ACM TOMS 41(2), 2015). Two switch presets:

* ``mode="thesis"``: how the thesis ("A Comparative Study of Mesh Smoothing Methods
  with Flipping in 2D and 3D", sec. 4.3) made its inputs, "without any
  optimization switches on": ``pYa<V>O0`` (piecewise linear complex, boundary
  kept, volume bound only, no mesh optimization). Such meshes keep their slivers,
  which is what smoothing is meant to remove.
* ``mode="quality"``: ``pYq<ratio>a<V>`` with radius-edge bound ``ratio``
  (default 1.414), TetGen's quality refinement.

``Y`` keeps the input surface as the boundary (no Steiner points on it), so the
boundary faces of the result are exactly the input faces and the first surface
vertices keep their order. ``switches`` replaces the preset entirely.

The surface is checked first (finite coordinates, valid ids, no repeated vertex in
a face, no zero-area or duplicate faces, every edge in exactly two faces) and
TetGen's own failures (self-intersections, ...) become :class:`MeshInputError`.
"""

from __future__ import annotations

import ctypes
import os
import pickle
import sys
import tempfile
import warnings
from contextlib import contextmanager

import numpy as np

from meshlab_smooth.errors import MeshInputError, first_ids
from meshlab_smooth.tet.mesh import SHOW_IDS, TetMesh, unique_rows

#: Default radius-edge ratio bound of ``mode="quality"``.
QUALITY_RATIO = 1.414


def check_closed_surface(vertices, faces, name: str = "surface") -> tuple[np.ndarray, np.ndarray]:
    """Validate a closed triangle surface for TetGen.

    Parameters
    ----------
    vertices : array_like (n, 3)
    faces : array_like (f, 3) of int
    name : str, default "surface"
        How messages name the surface.

    Returns
    -------
    (vertices float64, faces int64)

    Raises
    ------
    MeshInputError
        Naming the count and ids of the offending vertices, faces or edges.
    """
    v = np.asarray(vertices, dtype=np.float64)
    f = np.asarray(faces)
    if v.ndim != 2 or v.shape[1] != 3 or len(v) < 4:
        raise MeshInputError(f"{name}: vertices must have shape (n >= 4, 3), got {v.shape}")
    if f.ndim != 2 or f.shape[1] != 3 or len(f) < 4:
        raise MeshInputError(f"{name}: faces must be triangles, shape (f >= 4, 3), got {f.shape}")
    if not np.issubdtype(f.dtype, np.integer):
        raise MeshInputError(f"{name}: face vertex ids must be integers")
    f = f.astype(np.int64)
    bad = np.flatnonzero(~np.isfinite(v).all(axis=1))
    if bad.size:
        raise MeshInputError(f"{name}: {bad.size} vertices are not finite (ids {first_ids(bad, SHOW_IDS)})")
    out = np.flatnonzero(((f < 0) | (f >= len(v))).any(axis=1))
    if out.size:
        raise MeshInputError(
            f"{name}: {out.size} faces use vertex ids outside [0, {len(v)}) (face ids {first_ids(out, SHOW_IDS)})"
        )
    sf = np.sort(f, axis=1)
    rep = np.flatnonzero((sf[:, 1:] == sf[:, :-1]).any(axis=1))
    if rep.size:
        raise MeshInputError(f"{name}: {rep.size} faces repeat a vertex (face ids {first_ids(rep, SHOW_IDS)})")
    p = v[f]
    area2 = np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1)
    flat = np.flatnonzero(area2 == 0)
    if flat.size:
        raise MeshInputError(f"{name}: {flat.size} faces have zero area (face ids {first_ids(flat, SHOW_IDS)})")
    _, inv, cnt = unique_rows(sf)
    dup = np.flatnonzero(cnt[inv] > 1)
    if dup.size:
        raise MeshInputError(f"{name}: {dup.size} faces are duplicates (face ids {first_ids(dup, SHOW_IDS)})")
    edges, _, ecnt = unique_rows(np.sort(f[:, [[0, 1], [1, 2], [2, 0]]].reshape(-1, 2), axis=1))
    open_ = edges[ecnt == 1]
    if len(open_):
        raise MeshInputError(
            f"{name}: the surface is not closed: {len(open_)} edges belong to one face only "
            f"(edges {', '.join(f'({a}, {b})' for a, b in open_[:10])}"
            f"{', ...' if len(open_) > 10 else ''}); close the holes or merge duplicate vertices"
        )
    nonman = edges[ecnt > 2]
    if len(nonman):
        raise MeshInputError(
            f"{name}: the surface is not manifold: {len(nonman)} edges belong to more than two "
            f"faces (edges {', '.join(f'({a}, {b})' for a, b in nonman[:10])}"
            f"{', ...' if len(nonman) > 10 else ''})"
        )
    return v, f


def default_max_volume(vertices, faces) -> float:
    """Volume of the regular tet whose edge is the surface's mean edge length.

    Interior tets then have about the size the surface triangles suggest.
    """
    p = np.asarray(vertices, dtype=np.float64)[np.asarray(faces)]
    lengths = np.linalg.norm(p[:, [1, 2, 0]] - p, axis=2)
    h = float(lengths.mean())
    return h**3 / (6.0 * np.sqrt(2.0))


def _num(x: float) -> str:
    # positional digits: TetGen's switch parser wants no exponent
    return np.format_float_positional(float(x), precision=6, unique=False, fractional=False, trim="-")


def tetgen_switches(mode: str = "thesis", max_volume: float | None = None, ratio: float = QUALITY_RATIO) -> str:
    """The TetGen switch string of a preset.

    Parameters
    ----------
    mode : {"thesis", "quality"}, default "thesis"
        ``pYa<V>O0`` or ``pYq<ratio>a<V>``; ``Q`` (quiet) is appended.
    max_volume : float, optional
        Tet volume bound V; None or <= 0 or inf leaves out the ``a`` switch.
    ratio : float, default 1.414
        Radius-edge bound of the quality mode (> 1).
    """
    if mode not in ("thesis", "quality"):
        raise MeshInputError(f"mode must be 'thesis' or 'quality', got {mode!r}")
    vol = ""
    if max_volume is not None and np.isfinite(max_volume) and max_volume > 0:
        vol = "a" + _num(max_volume)
    if mode == "thesis":
        return f"pY{vol}O0Q"
    if not ratio > 1.0:
        raise MeshInputError(f"quality ratio must be > 1, got {ratio}")
    return f"pYq{_num(ratio)}{vol}Q"


@contextmanager
def _tetgen_sandbox(scratch: str):
    """Run TetGen in the folder ``scratch``, collecting what it prints.

    TetGen prints progress on the C stdout/stderr and, on self-intersecting input,
    writes ``tetgen-tmpfile_skipped.*`` into the working folder; both are kept
    out of the user's terminal and folder.
    """
    box: list[str] = []
    sys.stdout.flush()
    sys.stderr.flush()
    libc = None
    try:
        libc = ctypes.CDLL(None)
    except OSError:
        pass
    cwd = os.getcwd()
    with tempfile.TemporaryFile(dir=scratch) as tmp:
        saved = [os.dup(1), os.dup(2)]
        try:
            os.chdir(scratch)
            os.dup2(tmp.fileno(), 1)
            os.dup2(tmp.fileno(), 2)
            yield box
        finally:
            if libc is not None:
                libc.fflush(None)
            os.dup2(saved[0], 1)
            os.dup2(saved[1], 2)
            for fd in saved:
                os.close(fd)
            os.chdir(cwd)
            tmp.seek(0)
            box.append(tmp.read().decode(errors="replace"))


def _tetrahedralize(sv: np.ndarray, sfaces: np.ndarray, switches: str, scratch: str):
    """TetGen on the surface ``(sv, sfaces)``, run in the folder ``scratch``: ``(result, error,
    output)``, the error of a refusal (TetGen's RuntimeError or ValueError) as text."""
    import tetgen

    with _tetgen_sandbox(scratch) as log:
        try:
            gen = tetgen.TetGen(sv, sfaces.astype(np.int32))
            result, error = gen.tetrahedralize(switches=switches)[:2], None
        except (RuntimeError, ValueError, TypeError) as exc:
            result, error = None, str(exc)
    return result, error, log[0] if log else ""


def _contained(function, *args):
    """``function(*args)`` in a forked child process, its result sent back through a pipe; None if
    the child died (TetGen corrupts its heap and aborts on some self-intersecting surfaces, which
    would take the user's session with it). Where there is no fork, it runs here."""
    if not hasattr(os, "fork"):  # pragma: no cover - Windows
        return function(*args)
    sys.stdout.flush()
    sys.stderr.flush()
    read_end, write_end = os.pipe()
    pid = os.fork()
    if pid == 0:  # pragma: no cover - the child (coverage cannot follow it)
        code = 1
        try:
            os.close(read_end)
            with os.fdopen(write_end, "wb") as pipe:
                pickle.dump(function(*args), pipe, protocol=pickle.HIGHEST_PROTOCOL)
            code = 0
        finally:
            os._exit(code)
    os.close(write_end)
    with os.fdopen(read_end, "rb") as pipe:
        data = pipe.read()
    _, status = os.waitpid(pid, 0)
    if status != 0 or not data:
        return None
    return pickle.loads(data)


def generate_tet_mesh(
    vertices,
    faces,
    *,
    mode: str = "thesis",
    max_volume: float | None = None,
    ratio: float = QUALITY_RATIO,
    switches: str | None = None,
    name: str = "surface",
    return_map: bool = False,
):
    """Tetrahedralize the inside of a closed triangle surface with TetGen.

    Parameters
    ----------
    vertices : array_like (n, 3)
    faces : array_like (f, 3) of int
        A closed, manifold, non-self-intersecting surface.
    mode : {"thesis", "quality"}, default "thesis"
        Switch preset, see the module docstring.
    max_volume : float, optional
        Tet volume bound; default (None) :func:`default_max_volume`. Pass ``inf``
        for no bound.
    ratio : float, default 1.414
        Radius-edge bound of ``mode="quality"``.
    switches : str, optional
        TetGen switches used verbatim instead of the preset (e.g. ``"pq1.2a0.1Q"``).
    name : str, default "surface"
        How error messages name the surface.
    return_map : bool, default False
        Also return ``vertex_map`` (n,): tet point id of each input vertex, -1 for
        vertices used by no face (they are not given to TetGen).

    Returns
    -------
    TetMesh, or (TetMesh, vertex_map) with ``return_map``.

    Raises
    ------
    MeshInputError
        The surface is invalid (see :func:`check_closed_surface`) or TetGen fails
        (self-intersections, ...); the message quotes TetGen.
    """
    v, f = check_closed_surface(vertices, faces, name)
    used = np.zeros(len(v), dtype=bool)
    used[f.ravel()] = True
    vmap = np.full(len(v), -1, dtype=np.int64)
    vmap[used] = np.arange(int(used.sum()))
    sv, sfaces = v[used], vmap[f]
    if switches is None:
        vol = default_max_volume(sv, sfaces) if max_volume is None else max_volume
        switches = tetgen_switches(mode, vol, ratio)
    try:
        import tetgen  # noqa: F401
    except ImportError as exc:  # pragma: no cover - a declared dependency
        raise MeshInputError("the 'tetgen' package is needed to generate tet meshes") from exc
    with tempfile.TemporaryDirectory(prefix="meshlab_smooth_tetgen_") as scratch:  # gone even after a crash
        outcome = _contained(_tetrahedralize, sv, sfaces, switches, scratch)
    if outcome is None:
        raise MeshInputError(
            f"{name}: TetGen crashed with switches {switches!r} (its process aborted; MeshLab's "
            "compute_selection_by_self_intersections_per_face shows whether the surface intersects "
            "itself, which TetGen does not always detect)")
    result, error, log = outcome
    # drop TetGen's fixed chatter, keep anything that explains a failure
    text = " ".join(log.replace("parsing switches", "").replace("success", "").split())
    if error is not None:
        raise MeshInputError(
            f"{name}: TetGen failed with switches {switches!r}: {error}"
            + (f" (TetGen output: {text[-300:]})" if text else "")
        ) from None
    nodes, elems = np.asarray(result[0]), np.asarray(result[1])
    if len(elems) == 0:
        raise MeshInputError(f"{name}: TetGen produced no tetrahedra with switches {switches!r}")
    mesh = TetMesh(nodes, elems[:, :4], orient="fix", name=f"TetGen mesh of {name}")
    if "Y" in switches and len(nodes) >= len(sv):
        same_points = np.array_equal(mesh.points[: len(sv)], sv)
        bset = unique_rows(np.sort(mesh.boundary_faces, axis=1))[0]
        fset = unique_rows(np.sort(sfaces, axis=1))[0]
        if not (same_points and bset.shape == fset.shape and np.array_equal(bset, fset)):
            warnings.warn(f"{name}: TetGen changed the boundary despite the Y switch", stacklevel=2)
    if return_map:
        # TetMesh drops points no tet uses; compose with its map
        vmap = np.where(vmap >= 0, mesh.point_map[np.maximum(vmap, 0)], -1)
        return mesh, vmap
    return mesh
