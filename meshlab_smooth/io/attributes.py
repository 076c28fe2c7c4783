"""Custom attributes of a pymeshlab layer: read and added by kind and name.

pymeshlab cannot list a layer's custom attributes, only read or add one whose kind and name are
known: ``(kind, name)`` pairs, kind one of :data:`CUSTOM_KINDS`.
"""

from __future__ import annotations

import numpy as np
import pymeshlab

#: the kinds of custom attributes, as (element, value) pairs
CUSTOM_KINDS = ("vertex_scalar", "vertex_point", "face_scalar", "face_point")


def read_custom_attributes(mesh: pymeshlab.Mesh, names) -> dict[tuple[str, str], np.ndarray]:
    """The custom attributes ``(kind, name)`` of ``mesh`` among ``names`` that exist, as copies."""
    getters = {
        "vertex_scalar": mesh.vertex_custom_scalar_attribute_array,
        "vertex_point": mesh.vertex_custom_point_attribute_matrix,
        "face_scalar": mesh.face_custom_scalar_attribute_array,
        "face_point": mesh.face_custom_point_attribute_matrix,
    }
    out = {}
    for kind, name in sorted(names):
        try:
            out[(kind, name)] = np.array(getters[kind](name), dtype=np.float64, copy=True)
        except (pymeshlab.PyMeshLabException, RuntimeError, ValueError):
            continue  # not on this layer (or removed by a topology-changing native filter)
    return out


def add_custom_attributes(mesh: pymeshlab.Mesh, values: dict[tuple[str, str], np.ndarray]) -> None:
    """Add custom attributes ``(kind, name) -> array`` to ``mesh``."""
    adders = {
        "vertex_scalar": mesh.add_vertex_custom_scalar_attribute,
        "vertex_point": mesh.add_vertex_custom_point_attribute,
        "face_scalar": mesh.add_face_custom_scalar_attribute,
        "face_point": mesh.add_face_custom_point_attribute,
    }
    for (kind, name), a in values.items():
        adders[kind](np.ascontiguousarray(a, dtype=np.float64), name)
