"""``meshlab_smooth.MeshSet``: a ``pymeshlab.MeshSet`` that also runs our filters.

pymeshlab generates one method per native filter, and each of them calls
``self.apply_filter(name, **kwargs)``. This subclass overrides ``apply_filter``,
so every native filter keeps working untouched while our filters (see
:mod:`meshlab_smooth.filters.registry`) become methods and ``apply_filter``
names too. It records every filter applied, native and ours, in order, so that
``save_filter_script`` writes a MeshLab script that replays the whole session,
and it runs MeshLab scripts that mix both kinds, all or nothing.

Our filters change only the current layer, and keep on it what their change
does not invalidate (:mod:`meshlab_smooth.filters.layers` says how and what
pymeshlab cannot keep). Every layer keeps its id.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
import xml.etree.ElementTree as ET
from typing import Any

import numpy as np
import pymeshlab

from meshlab_smooth.surface.convert import from_pymeshlab, standard_attribute_changes, to_pymeshlab
from meshlab_smooth.surface.geometry import box_diagonal

from ..smoothing.first_run import announce_compilation
from ..errors import FilterError, FilterScriptError, MeshInputError, MeshLabSmoothError, first_ids
from ..io.attributes import CUSTOM_KINDS, add_custom_attributes
from ..io.project import load_project, save_project
from ..io.surface import MESHLAB_LOCK, load_mesh, save_mesh
from . import layers, native
from .registry import FilterSpec, closest_filter_names, get_filter, on_register
from .script import ScriptStep, our_filter_element, read_filter_script, write_filter_script

#: native filters that create a custom attribute: filter name -> kind (CUSTOM_KINDS)
_CUSTOM_ATTRIBUTE_FILTERS = {
    "compute_new_custom_scalar_attribute_per_vertex": "vertex_scalar",
    "compute_new_custom_scalar_attribute_per_face": "face_scalar",
    "compute_new_custom_point_attribute_per_vertex": "vertex_point",
    "compute_new_custom_point_attribute_per_face": "face_point",
}


class MeshSet(pymeshlab.MeshSet):
    """A pymeshlab MeshSet with meshlab_smooth's filters, scripts and tet meshes.

    Parameters
    ----------
    verbose : bool
        Show progress bars and per-iteration lines of long filters. Default False
        (like pymeshlab, which prints nothing).
    quiet : bool
        Not even the one line that says the kernels are being compiled (first run after
        an install only, :mod:`meshlab_smooth.warmup`). Default False.
    """

    def __init__(self, verbose: bool = False, quiet: bool = False) -> None:
        super().__init__()
        self.verbose = verbose
        #: print nothing at all, not even the one-time "compiling kernels" notice
        self.quiet = quiet
        #: tetrahedral meshes attached to layers, by layer id
        self.tet_meshes: dict[int, Any] = {}
        # What save_filter_script writes: ("native", k) is the k-th native filter
        # pymeshlab recorded; ("ours", name, values, diagonal) one of our runs.
        self._history: list[tuple] = []
        self._native_count = 0
        self._depth = 0  # > 0 while one of our filters runs
        self._script: list[ScriptStep] | None = None
        # custom attributes known by name, per layer id: {(kind, name)} (pymeshlab cannot list them)
        self._custom_names: dict[int, set[tuple[str, str]]] = {}
        # lossless copy of the current layer taken before one of our filters first changed it
        self._undo: layers.LayerCopies | None = None

    # -- applying filters ----------------------------------------------------
    def apply_filter(self, filter_name: str, **kwargs: Any) -> Any:
        """Apply the filter ``filter_name`` (native pymeshlab or ours) with ``kwargs``."""
        spec = get_filter(filter_name)
        if spec is not None:
            return self._apply_ours(spec, kwargs)
        if filter_name not in native.native_names():
            close = closest_filter_names(filter_name)
            hint = f"; did you mean {', '.join(close)}?" if close else ""
            raise FilterError(f"unknown filter '{filter_name}'{hint}")
        try:
            with MESHLAB_LOCK:
                result = super().apply_filter(filter_name, **kwargs)
        except pymeshlab.PyMeshLabException as exc:
            raise FilterError(f"filter '{filter_name}' failed: {str(exc).strip()}") from None
        except (RuntimeError, TypeError, ValueError) as exc:
            raise FilterError(f"filter '{filter_name}': bad parameter value ({exc})") from None
        self._native_count += 1
        kind = _CUSTOM_ATTRIBUTE_FILTERS.get(filter_name)
        if kind is not None and "name" in kwargs:
            self.keep_custom_attribute(str(kwargs["name"]), kind)
        if self._depth == 0:
            self._history.append(("native", self._native_count - 1))
        return result

    def native(self, filter_name: str, **kwargs: Any) -> Any:
        """Run a native filter from inside one of our filters (not a separate script step)."""
        if filter_name not in native.native_names():
            raise FilterError(f"'{filter_name}' is not a native pymeshlab filter")
        self._depth += 1
        try:
            return self.apply_filter(filter_name, **kwargs)
        finally:
            self._depth -= 1

    def _apply_ours(self, spec: FilterSpec, kwargs: dict[str, Any]) -> Any:
        has_mesh = self.mesh_number() > 0
        if spec.requires_mesh and not has_mesh:
            raise FilterError(f"filter '{spec.name}' needs a current mesh; the MeshSet is empty")
        diagonal = self._diagonal() if has_mesh else None
        try:
            values = spec.bind(kwargs, diagonal)
        except FilterError as exc:
            if diagonal is None or np.isfinite(diagonal):
                raise
            # a percentage of an infinite diagonal: the mesh is what is wrong
            bad = np.flatnonzero(~np.all(np.isfinite(self.current_mesh().vertex_matrix()), axis=1))
            raise MeshInputError(f"current mesh: {bad.size} vertices have NaN or infinite coordinates "
                                 f"(first ids: {first_ids(bad)}), so filter '{spec.name}' cannot take its "
                                 "lengths as percentages of the bounding-box diagonal") from exc
        outer = self._depth == 0
        if outer and spec.category in ("smoothing", "flip"):
            announce_compilation(quiet=self.quiet)
        if outer:
            # no copy up front: a filter computes first and changes the current layer at the
            # end; its first change takes a lossless copy of that layer (changing_current_layer)
            ids_before = set(layers.layer_ids(self))
            current_before = self.current_mesh_id() if has_mesh else -1
            tets_before = dict(self.tet_meshes)
            self._undo = None
        self._depth += 1
        try:
            result = spec.function(self, **values)
        except BaseException as exc:
            self._depth -= 1
            if outer:
                self._undo_filter(ids_before, current_before, tets_before)
            if isinstance(exc, MeshLabSmoothError) or not isinstance(exc, Exception):
                raise
            raise FilterError(f"filter '{spec.name}' failed: {type(exc).__name__}: {exc}") from exc
        self._depth -= 1
        if outer:
            self._undo = None
            self._history.append(("ours", spec.name, values, diagonal))
        return result

    def _undo_filter(self, ids_before: set[int], current_before: int, tets_before: dict) -> None:
        """After a failed filter: the layer it changed back, the layers it added gone."""
        undo, self._undo = self._undo, None
        for i in sorted(set(layers.layer_ids(self)) - ids_before):
            self.set_current_mesh(i)
            self.delete_current_mesh()
        if undo is not None:
            (changed, _, _), = undo.entries
            others = layers.LayerCopies(self, [i for i in layers.layer_ids(self) if i != changed])
            layers.rebuild(self, others.layers() + undo.layers(), current_before)
        elif current_before >= 0 and self.mesh_id_exists(current_before):
            self.set_current_mesh(current_before)
        self.tet_meshes = tets_before

    @contextlib.contextmanager
    def changing_current_layer(self):
        """Context for a filter about to change the current layer: the first use in a filter
        run keeps a lossless copy of the layer, so that a failure puts it back."""
        if self._depth > 0 and self._undo is None and self.mesh_number():
            self._undo = layers.LayerCopies(self, [self.current_mesh_id()])
        yield

    def clear(self) -> None:
        """Remove every layer, like pymeshlab (whose next layers are numbered from 0 again): the tet meshes
        attached to them, the names of their custom attributes and the record of in-place writes go too,
        so that no new layer inherits them."""
        pymeshlab.MeshSet.clear(self)
        self.tet_meshes = {}
        self._custom_names.clear()
        layers.forget_temporaries(self)

    def keep_custom_attribute(self, name: str, kind: str = "vertex_scalar", layer_id: int | None = None) -> None:
        """Name a custom attribute of a layer (default: the current one) so that our filters
        carry it when they change the layer's connectivity. pymeshlab cannot list custom
        attributes; those made by MeshLab's ``compute_new_custom_*`` filters through this
        MeshSet are named automatically. ``kind``: vertex_scalar, vertex_point, face_scalar
        or face_point."""
        if kind not in CUSTOM_KINDS:
            raise FilterError(f"custom attribute kind must be one of {', '.join(CUSTOM_KINDS)}, got {kind!r}")
        lid = self.current_mesh_id() if layer_id is None else layer_id
        self._custom_names.setdefault(lid, set()).add((kind, name))

    def custom_attribute_names(self, layer_id: int | None = None) -> list[tuple[str, str]]:
        """``(kind, name)`` of the custom attributes of a layer (default: the current one) that our
        filters carry (:meth:`keep_custom_attribute`); a saved PLY file gets the scalar ones."""
        lid = self.current_mesh_id() if layer_id is None else layer_id
        return sorted(self._custom_names.get(lid, set()))

    def _diagonal(self) -> float:
        box = self.current_mesh().bounding_box()  # its diagonal() overflows near 1e300
        return box_diagonal(box.min(), box.max())

    def load_new_mesh(self, file_name: str | os.PathLike, **kwargs: Any) -> None:
        """Load a mesh file as a new layer, like pymeshlab, but with clear errors:
        missing file, unknown extension, corrupt file, empty mesh and NaN/inf
        coordinates (which pymeshlab drops silently) are ``MeshInputError``."""
        names: list[tuple[str, str]] = []
        load_mesh(self, file_name, require_faces=False, custom=names, **kwargs)
        for kind, name in names:  # the file's PLY properties MeshLab does not read, carried by our filters
            self.keep_custom_attribute(name, kind)

    def save_current_mesh(self, file_name: str | os.PathLike, **kwargs: Any) -> None:
        """Save the current layer, like pymeshlab, with clear errors for a bad path."""
        save_mesh(self, file_name, custom=self.custom_attribute_names(), **kwargs)

    def load_project(self, file_name: str | os.PathLike) -> None:
        """Load every layer of a MeshLab project (``.mlp``), like pymeshlab, with its mesh files
        checked first (a missing or broken one is a ``MeshInputError`` naming it)."""
        names: list[tuple[int, str, str]] = []
        load_project(self, file_name, custom=names)
        for lid, kind, name in names:  # the layer files' PLY properties MeshLab does not read
            self.keep_custom_attribute(name, kind, lid)

    def save_project(self, file_name: str | os.PathLike, protect=None) -> list[str]:
        """Save the session as a MeshLab project: every layer's mesh is written beside
        ``file_name`` (``<project>_<n>_<label>``) and the ``.mlp`` names them (pymeshlab's
        own ``save_project`` writes only the ``.mlp``, pointing at the files the layers came
        from). ``protect``: paths that must not be overwritten. Returns notes on what a project
        cannot hold."""
        return save_project(self, file_name, protect=protect, custom=self._custom_names)

    # -- helpers for filters ---------------------------------------------------
    def current_surface(self, attributes: bool = True):
        """A :class:`~meshlab_smooth.surface.mesh.SurfaceMesh` copy of the current layer (its
        selections are the 'selection' attributes; ``attributes=False``: the geometry only)."""
        if self.mesh_number() == 0:
            raise FilterError("the MeshSet has no mesh")
        return from_pymeshlab(self.current_mesh(), name=self.current_mesh().label() or "current mesh",
                              attributes=attributes)

    def commit_surface(self, out: Any, before: Any, *, vertex_origin: np.ndarray | None = None,
                       face_origin: np.ndarray | None = None) -> int:
        """Write a filter's result ``out`` (SurfaceMesh) over the current layer, which was read as
        ``before``; return the layer's id.

        With the same faces the layer changes in place (positions and every standard attribute
        that differs); otherwise it is rebuilt (:func:`meshlab_smooth.filters.layers.replace_current_layer`)
        with its textures, selections and named custom attributes: per vertex through
        ``vertex_origin`` (the input vertex of every output vertex; default the same index) and
        per face through ``face_origin`` (default the same slot: flips keep slots).
        """
        mesh = self.current_mesh()
        with self.changing_current_layer():
            if out.n_vertices == before.n_vertices and np.array_equal(out.faces, before.faces):
                if not np.array_equal(out.vertices, before.vertices):
                    layers.write_vertex_positions(self, out.vertices)
                for writer, values in standard_attribute_changes(before, out):
                    getattr(layers, writer)(self, values)
                return self.current_mesh_id()
            custom = layers.carried_custom_attributes(
                mesh, self._custom_names.get(self.current_mesh_id(), set()), (before.n_vertices, before.n_faces),
                np.arange(out.n_vertices) if vertex_origin is None else np.asarray(vertex_origin),
                np.arange(out.n_faces) if face_origin is None else np.asarray(face_origin))
            textures = dict(mesh.textures()) if mesh.texture_number() == 1 else None
            cur = self.current_mesh_id()
            lid = layers.replace_current_layer(self, layers.build_layer(out, textures=textures))
            if lid != cur:  # the layer's custom attribute names follow it to its new id
                self._custom_names[lid] = self._custom_names.pop(cur, set())
            # the custom attributes go onto the layer in its place, not onto the scratch layer before
            # the copy: pymeshlab's add_mesh leaves a copied custom attribute reading the source's
            # storage in MeshLab's function filters (garbage, or a crash once the source is gone)
            add_custom_attributes(self.current_mesh(), custom)
            return lid

    def replace_current_mesh(self, surface_or_mesh: Any) -> None:
        """Replace the current layer's mesh by a new one (SurfaceMesh or pymeshlab.Mesh), keeping
        its id, label, visibility and transform; the other layers stay as they are."""
        if isinstance(surface_or_mesh, pymeshlab.Mesh):
            scratch = pymeshlab.MeshSet()
            scratch.add_mesh(surface_or_mesh)
        else:
            scratch = layers.build_layer(surface_or_mesh)
        with self.changing_current_layer():
            layers.replace_current_layer(self, scratch)

    def add_surface(self, surface: Any, name: str = "", set_as_current: bool = True) -> int:
        """Add a SurfaceMesh (or pymeshlab.Mesh) as a new layer; return its id."""
        mesh = surface if isinstance(surface, pymeshlab.Mesh) else to_pymeshlab(surface)
        previous = self.current_mesh_id() if self.mesh_number() else None
        self.add_mesh(mesh, name)
        new_id = self.current_mesh_id()
        if not set_as_current and previous is not None:
            self.set_current_mesh(previous)
        return new_id

    def current_tet_mesh(self) -> Any:
        """The tetrahedral mesh attached to the current layer."""
        if self.mesh_number() == 0 or self.current_mesh_id() not in self.tet_meshes:
            raise FilterError(
                "the current layer has no tetrahedral mesh: run generate_tetrahedral_mesh or "
                "load_tetrahedral_mesh first")
        return self.tet_meshes[self.current_mesh_id()]

    def set_tet_mesh(self, tet: Any, layer_id: int | None = None) -> None:
        """Attach ``tet`` to layer ``layer_id`` (default: the current layer)."""
        if layer_id is None:
            if self.mesh_number() == 0:
                raise FilterError("no layer to attach the tetrahedral mesh to")
            layer_id = self.current_mesh_id()
        self.tet_meshes[layer_id] = tet

    # -- filter scripts ------------------------------------------------------
    def save_filter_script(self, file_path: str | os.PathLike) -> None:
        """Write every filter applied so far (native and ours, in order) as a MeshLab script."""
        native_elems: list[ET.Element] = []
        if self._native_count:
            with tempfile.TemporaryDirectory() as tmp:
                tmp_path = os.path.join(tmp, "native.mlx")
                super().save_filter_script(tmp_path)
                root = ET.fromstring(open(tmp_path, encoding="utf-8").read()
                                     .replace("<!DOCTYPE FilterScript>", "", 1))
                native_elems = [e for e in root if e.tag == "filter"]
        elements = []
        for entry in self._history:
            if entry[0] == "native":
                if entry[1] >= len(native_elems):
                    raise FilterScriptError(
                        "pymeshlab's record of native filters is shorter than expected; "
                        "was clear_filter_script called on the pymeshlab base class?")
                elements.append(native_elems[entry[1]])
            else:
                _, name, values, diagonal = entry
                elements.append(our_filter_element(get_filter(name), values, diagonal))
        write_filter_script(file_path, elements)

    def clear_filter_script(self) -> None:
        """Forget the filters applied so far (the next save starts from here)."""
        super().clear_filter_script()
        self._history.clear()
        self._native_count = 0

    def load_filter_script(self, file_path: str | os.PathLike) -> None:
        """Read and check a MeshLab script; ``apply_filter_script`` runs it.

        Unlike pymeshlab, a missing file, bad XML, an unknown filter or a bad
        parameter is an error here, raised before anything runs.
        """
        self._script = read_filter_script(file_path)

    def apply_filter_script(self) -> None:
        """Run the loaded script; if any filter fails, the MeshSet is left as it was."""
        if self._script is None:
            raise FilterScriptError("no filter script loaded: call load_filter_script first")
        self.run_filter_steps(self._script)

    def run_filter_steps(self, steps: list[ScriptStep]) -> None:
        """Apply script steps in order, all or nothing."""
        # native steps may change any layer: keep a lossless copy of all of them
        snapshot = layers.LayerCopies(self)
        tets, history = dict(self.tet_meshes), len(self._history)
        for step in steps:
            try:
                self.apply_filter(step.filter_name, **step.params)
            except MeshLabSmoothError as exc:
                lost = layers.restore(self, snapshot)
                self.tet_meshes = tets
                del self._history[history:]
                note = (f" (the texture images of {', '.join(lost)} could not be put back: pymeshlab "
                        "restores one texture per layer)") if lost else ""
                raise FilterScriptError(
                    f"script step {step.index + 1} ('{step.display_name}') failed, "
                    f"mesh set restored{note}: {exc}") from None


def _install_method(spec: FilterSpec) -> None:
    def method(self: MeshSet, **kwargs: Any) -> Any:
        return self.apply_filter(spec.name, **kwargs)

    method.__name__ = spec.name
    method.__doc__ = spec.description + "\n\n" + spec.parameter_list_text()
    setattr(MeshSet, spec.name, method)


on_register(_install_method)
