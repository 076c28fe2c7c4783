"""The boundary remeshed and the inside tetrahedralized again (``boundary="remesh"``).

Local changes cannot repair every boundary: a cylinder whose side is 40 triangles as long as
the body (a CAD export's tessellation) has no interior vertex, every tet spans from side to
side, and each single split, flip or move leaves its worst tet as bad (the surface mode ends
at the input's 0.75 deg there). As MMG does, the boundary is then remeshed first:

1. the boundary surface is remeshed for triangle quality within a share
   (:data:`REMESH_SHARE`) of the distance budget, feature curves sharper than the feature
   angle kept exactly (:func:`meshlab_smooth.remeshing.quality_remeshing.remesh_surface`), and
   its bound is two-sided, and is what the next step counts as used (measuring it on dense
   samples against a long-triangle input cost more than the remeshing: the benchmark and the
   tests measure the result against the input that way);
2. TetGen fills it in its quality mode (radius-edge ratio 1.414), no tet larger than
   :data:`VOLUME_FACTOR` times the input's mean tet, which gives about the input's number of tets
   where the boundary does not ask for more (TetGen's tets under a bound average about half of it;
   the input's largest tet as the bound gave bob 76k tets for its 199k, twice the mean 184k)
   (:func:`meshlab_smooth.tet.generate.generate_tet_mesh`);
3. :func:`~meshlab_smooth.tet.improve.pipeline.improve_tet_mesh` then runs in the surface mode on
   that mesh with the rest of the budget (the two distances add up to at most the budget, by the
   triangle inequality of the Hausdorff distance).

Every tet and interior vertex is new: per-tet data follows by the nearest input tet
(:mod:`~meshlab_smooth.tet.improve.regions`), and a mesh of several regions is refused there.
"""

from __future__ import annotations

import time

from meshlab_smooth.errors import MeshInputError, MeshLabSmoothError
from meshlab_smooth.remeshing.quality_remeshing import remesh_surface
from meshlab_smooth.surface.mesh import SurfaceMesh
from meshlab_smooth.tet.generate import generate_tet_mesh
from meshlab_smooth.tet.mesh import TetMesh

#: share of the distance budget the boundary's remeshing may use; the surface mode has the rest
REMESH_SHARE = 0.5
#: TetGen's volume bound in the rebuild, times the input's mean tet volume
VOLUME_FACTOR = 2.0


def rebuild_tet_mesh(tet: TetMesh, *, max_distance: float, feature_angle: float = 30.0,
                     verbose: bool = False) -> tuple[TetMesh, dict]:
    """Remesh the boundary of ``tet`` within ``max_distance`` and tetrahedralize it again.

    Parameters
    ----------
    tet : TetMesh
        Input (not modified); its boundary must be one closed surface or several disjoint ones
        (no cavity inside another body: TetGen would fill it).
    max_distance : float
        Largest two-sided distance between the new boundary and the input's (absolute).
    feature_angle : float, default 30.0
        Boundary edges sharper than this (degrees) are feature curves of the remeshing.
    verbose : bool, default False
        Print what each step did.

    Returns
    -------
    (TetMesh, dict)
        The new mesh, and ``boundary_faces`` (before, after), ``distance`` (the remeshing's
        two-sided bound, absolute), ``remesh_seconds``, ``tetgen_seconds``.
    """
    t0 = time.perf_counter()
    points, faces = tet.boundary_surface()[:2]
    surface, name = SurfaceMesh(points, faces), f"boundary of {tet.name}"
    try:
        new, _ = remesh_surface(surface, feature_angle=feature_angle, max_distance=REMESH_SHARE * max_distance,
                                name=name)
        d = REMESH_SHARE * max_distance
        t1 = time.perf_counter()
        max_volume = VOLUME_FACTOR * float(tet.signed_volumes().mean())
        out = generate_tet_mesh(new.vertices, new.faces, mode="quality", max_volume=max_volume, name=name)
    except MeshLabSmoothError as exc:
        raise MeshInputError(f"{tet.name}: boundary='remesh' could not rebuild the mesh ({exc}); "
                             "boundary='surface' moves the boundary without rebuilding") from exc
    if len(out.boundary_faces) != len(new.faces):
        # a closed surface inside the body (a cavity) became interior faces: TetGen filled it
        raise MeshInputError(f"{tet.name}: boundary='remesh' cannot rebuild a body with a cavity or nested "
                             f"boundary surfaces ({len(new.faces)} boundary triangles remeshed, "
                             f"{len(out.boundary_faces)} bound the new tets); use boundary='surface'")
    info = {"boundary_faces": (len(faces), len(new.faces)), "distance": float(d),
            "remesh_seconds": t1 - t0, "tetgen_seconds": time.perf_counter() - t1}
    if verbose:
        print(f"remeshed the boundary: {len(faces)} -> {len(new.faces)} triangles within "
              f"{d:.3g} of the {max_distance:.3g} allowed, {info['remesh_seconds']:.1f} s; TetGen: "
              f"{out.n_tets} tets, {info['tetgen_seconds']:.1f} s", flush=True)
    return out, info

