"""``meshlab_smooth.MeshSet``: a ``pymeshlab.MeshSet`` that also runs our filters.

pymeshlab generates one method per native filter, and each of them calls
``self.apply_filter(name, **kwargs)``. This subclass overrides ``apply_filter``,
so every native filter keeps working untouched while our filters (see
:mod:`meshlab_smooth.filters.registry`) become methods and ``apply_filter``
names too. It records every filter applied, native and ours, in order, so that
``save_filter_script`` writes a MeshLab script that replays the whole session,
and it runs MeshLab scripts that mix both kinds, all or nothing.

Layers keep their ids. Replacing a layer's mesh (which our filters do) keeps
positions, faces, normals, colours, quality, texture coordinates and the label;
it does not keep selections, textures, custom attributes or the layer's
transformation matrix, which pymeshlab does not let us copy.
"""

from __future__ import annotations

import copy
import os
import tempfile
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from typing import Any

import numpy as np
import pymeshlab

from ..errors import FilterError, FilterScriptError, MeshLabSmoothError
from . import native
from .registry import FilterSpec, closest_filter_names, get_filter, on_register
from .script import ScriptStep, our_filter_element, read_filter_script, write_filter_script


def copy_pymeshlab_mesh(mesh: pymeshlab.Mesh, **overrides: Any) -> pymeshlab.Mesh:
    """An independent copy of ``mesh`` (``MeshSet.mesh()`` returns a reference that
    dies with its MeshSet) keeping geometry, normals, colours, quality and texcoords.

    ``overrides`` are ``pymeshlab.Mesh`` constructor arguments that replace the
    copied ones (e.g. ``f_scalar_array=`` to set the per-face quality)."""
    kwargs: dict[str, Any] = {
        "vertex_matrix": np.array(mesh.vertex_matrix(), dtype=np.float64),
        "face_matrix": np.array(mesh.face_matrix(), dtype=np.int32),
    }
    if mesh.edge_number():
        kwargs["edge_matrix"] = np.array(mesh.edge_matrix(), dtype=np.int32)
    if mesh.vertex_number():
        kwargs["v_normals_matrix"] = np.array(mesh.vertex_normal_matrix(), dtype=np.float64)
        if mesh.has_vertex_scalar():
            kwargs["v_scalar_array"] = np.array(mesh.vertex_scalar_array(), dtype=np.float64)
        if mesh.has_vertex_color():
            kwargs["v_color_matrix"] = np.array(mesh.vertex_color_matrix(), dtype=np.float64)
        if mesh.has_vertex_tex_coord():
            kwargs["v_tex_coords_matrix"] = np.array(mesh.vertex_tex_coord_matrix(), dtype=np.float64)
    if mesh.face_number():
        kwargs["f_normals_matrix"] = np.array(mesh.face_normal_matrix(), dtype=np.float64)
        if mesh.has_face_scalar():
            kwargs["f_scalar_array"] = np.array(mesh.face_scalar_array(), dtype=np.float64)
        if mesh.has_face_color():
            kwargs["f_color_matrix"] = np.array(mesh.face_color_matrix(), dtype=np.float64)
        if mesh.has_wedge_tex_coord():
            kwargs["w_tex_coords_matrix"] = np.array(mesh.wedge_tex_coord_matrix(), dtype=np.float64)
    kwargs.update(overrides)
    return pymeshlab.Mesh(**kwargs)


@dataclass
class _Snapshot:
    layers: list[tuple[int, pymeshlab.Mesh, str]]
    current_id: int
    tet_meshes: dict[int, Any]
    history_length: int


class MeshSet(pymeshlab.MeshSet):
    """A pymeshlab MeshSet with meshlab_smooth's filters, scripts and tet meshes.

    Parameters
    ----------
    verbose : bool
        Show progress bars and per-iteration lines of long filters. Default False
        (like pymeshlab, which prints nothing).
    """

    def __init__(self, verbose: bool = False) -> None:
        super().__init__()
        self.verbose = verbose
        #: tetrahedral meshes attached to layers, by layer id
        self.tet_meshes: dict[int, Any] = {}
        # What save_filter_script writes: ("native", k) is the k-th native filter
        # pymeshlab recorded; ("ours", name, values, diagonal) one of our runs.
        self._history: list[tuple] = []
        self._native_count = 0
        self._depth = 0  # > 0 while one of our filters runs
        self._script: list[ScriptStep] | None = None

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
            result = super().apply_filter(filter_name, **kwargs)
        except pymeshlab.PyMeshLabException as exc:
            raise FilterError(f"filter '{filter_name}' failed: {str(exc).strip()}") from None
        except (RuntimeError, TypeError, ValueError) as exc:
            raise FilterError(f"filter '{filter_name}': bad parameter value ({exc})") from None
        self._native_count += 1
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
        values = spec.bind(kwargs, diagonal)
        snapshot = self._snapshot() if self._depth == 0 else None
        self._depth += 1
        try:
            result = spec.function(self, **values)
        except BaseException as exc:
            self._depth -= 1
            if snapshot is not None:
                self._restore(snapshot)
            if isinstance(exc, MeshLabSmoothError) or not isinstance(exc, Exception):
                raise
            raise FilterError(f"filter '{spec.name}' failed: {type(exc).__name__}: {exc}") from exc
        self._depth -= 1
        if self._depth == 0:
            self._history.append(("ours", spec.name, values, diagonal))
        return result

    def _diagonal(self) -> float:
        return float(self.current_mesh().bounding_box().diagonal())

    def load_new_mesh(self, file_name: str | os.PathLike, **kwargs: Any) -> None:
        """Load a mesh file as a new layer, like pymeshlab, but with clear errors:
        missing file, unknown extension, corrupt file, empty mesh and NaN/inf
        coordinates (which pymeshlab drops silently) are ``MeshInputError``."""
        from ..io.surface import load_mesh

        load_mesh(self, file_name, require_faces=False, **kwargs)

    def save_current_mesh(self, file_name: str | os.PathLike, **kwargs: Any) -> None:
        """Save the current layer, like pymeshlab, with clear errors for a bad path."""
        from ..io.surface import save_mesh

        save_mesh(self, file_name, **kwargs)

    # -- helpers for filters ---------------------------------------------------
    def current_surface(self):
        """A :class:`~meshlab_smooth.mesh.surface.SurfaceMesh` copy of the current layer."""
        from ..mesh.pymeshlab_convert import from_pymeshlab

        if self.mesh_number() == 0:
            raise FilterError("the MeshSet has no mesh")
        return from_pymeshlab(self.current_mesh())

    def replace_current_mesh(self, surface_or_mesh: Any) -> None:
        """Replace the current layer's mesh, keeping its id, label and the other layers."""
        if isinstance(surface_or_mesh, pymeshlab.Mesh):
            new = surface_or_mesh
        else:
            from ..mesh.pymeshlab_convert import to_pymeshlab

            new = to_pymeshlab(surface_or_mesh)
        snap = self._snapshot()
        layers = [(i, new if i == snap.current_id else m, label) for i, m, label in snap.layers]
        self._rebuild(layers, snap.current_id)

    def add_surface(self, surface: Any, name: str = "", set_as_current: bool = True) -> int:
        """Add a SurfaceMesh (or pymeshlab.Mesh) as a new layer; return its id."""
        from ..mesh.pymeshlab_convert import to_pymeshlab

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

    # -- all-or-nothing support -------------------------------------------------
    def _snapshot(self) -> _Snapshot:
        layers = []
        if self.mesh_number():
            current = self.current_mesh_id()
            found, i = 0, 0
            while found < self.mesh_number():
                if self.mesh_id_exists(i):
                    m = self.mesh(i)
                    layers.append((i, copy_pymeshlab_mesh(m), m.label()))
                    found += 1
                i += 1
        else:
            current = -1
        return _Snapshot(layers, current, dict(self.tet_meshes), len(self._history))

    def _rebuild(self, layers: list[tuple[int, pymeshlab.Mesh, str]], current_id: int) -> None:
        # pymeshlab numbers layers 0, 1, ... after clear(); placeholder layers fill
        # the gaps left by deleted ones so that every id comes back unchanged.
        self.clear()
        if not layers:
            return
        by_id = {i: (m, label) for i, m, label in layers}
        placeholders = []
        for i in range(max(by_id) + 1):
            if i in by_id:
                self.add_mesh(by_id[i][0], by_id[i][1])
            else:
                self.add_mesh(pymeshlab.Mesh(np.zeros((1, 3))), "placeholder")
                placeholders.append(i)
        for i in placeholders:
            self.set_current_mesh(i)
            self.delete_current_mesh()
        self.set_current_mesh(current_id)

    def _restore(self, snap: _Snapshot) -> None:
        self._rebuild(snap.layers, snap.current_id)
        self.tet_meshes = dict(snap.tet_meshes)
        del self._history[snap.history_length:]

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
        snapshot = self._snapshot()
        for step in steps:
            try:
                self.apply_filter(step.filter_name, **step.params)
            except MeshLabSmoothError as exc:
                self._restore(snapshot)
                raise FilterScriptError(
                    f"script step {step.index + 1} ('{step.display_name}') failed, "
                    f"mesh set restored: {exc}") from None


def _install_method(spec: FilterSpec) -> None:
    def method(self: MeshSet, **kwargs: Any) -> Any:
        return self.apply_filter(spec.name, **kwargs)

    method.__name__ = spec.name
    method.__doc__ = spec.description + "\n\n" + spec.parameter_list_text()
    setattr(MeshSet, spec.name, method)


on_register(_install_method)
