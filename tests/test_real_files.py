"""Files from everyday sources: malformed files get a one-line error naming the file and the problem
(never a hang or a crash), and results do not depend on the units."""

from __future__ import annotations

import struct
import subprocess
import sys
from pathlib import Path

import numpy as np
import pymeshlab
import pytest

import meshlab_smooth as mls
from meshlab_smooth.errors import MeshInputError
from meshlab_smooth.quality.triangle import triangle_quality

ROOT = Path(__file__).resolve().parents[1]
TORUS = ROOT / "sample_meshes" / "bumpy_torus.ply"
CLEANUP = ROOT / "filters" / "surface_cleanup.mlx"


def _binary_stl(path: Path, claimed: int, held: int, header: bytes = b"binary STL") -> Path:
    rng = np.random.default_rng(0)
    with open(path, "wb") as fh:
        fh.write(header.ljust(80, b" "))
        fh.write(struct.pack("<I", claimed))
        for _ in range(held):
            fh.write(struct.pack("<12fH", *rng.random(12), 0))
    return path


@pytest.mark.parametrize("claimed, held, header", [(101, 100, b"binary STL"), (1000, 2, b"solid part"),
                                                   (2**32 - 1, 5, b"")])
def test_binary_stl_with_a_wrong_triangle_count(tmp_path, claimed, held, header):
    path = _binary_stl(tmp_path / "part.stl", claimed, held, header)
    ms = mls.MeshSet()
    with pytest.raises(MeshInputError, match=rf"part.stl: broken binary STL: the header says {claimed} triangles, "
                                             rf"the file holds {held}"):
        ms.load_new_mesh(str(path))
    assert ms.mesh_number() == 0
    ok = _binary_stl(tmp_path / "ok.stl", 7, 7, b"solid but binary")  # "solid" header, right size
    ms.load_new_mesh(str(ok))
    assert ms.current_mesh().face_number() == 7


def test_cli_answers_a_broken_stl_at_once(tmp_path):
    path = _binary_stl(tmp_path / "part.stl", 50_000_000, 3)
    proc = subprocess.run([sys.executable, "-m", "meshlab_smooth", "quality", str(path)], capture_output=True,
                          text=True, timeout=60, stdin=subprocess.DEVNULL)
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1
    assert "part.stl: broken binary STL" in proc.stderr and "Traceback" not in proc.stderr


@pytest.mark.parametrize("name, text, message", [
    ("beyond.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3\nf 2 4 9\n", "refers to vertex 9, but the file has 4"),
    ("negative.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3\nf 2 4 -9\n", "refers to vertex -9"),
    ("zero.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n", "refers to vertex 0"),
    ("beyond.off", "OFF\n4 2 0\n0 0 0\n1 0 0\n0 1 0\n1 1 0\n3 0 1 2\n3 1 3 99\n",
     r"face 1 refers to vertex 99, but the file has 4 vertices"),
])
def test_faces_naming_missing_vertices(tmp_path, name, text, message):
    path = tmp_path / name
    path.write_text(text)
    ms = mls.MeshSet()
    with pytest.raises(MeshInputError, match=rf"{name}: .*{message}"):
        ms.load_new_mesh(str(path))
    assert ms.mesh_number() == 0


def test_a_layer_with_bad_faces_is_refused_before_any_kernel_reads_it():
    # pymeshlab's OFF reader can keep such a face (reading past its vertices, which also corrupts
    # its own memory, so it is not loaded here): our conversion of any layer refuses it
    from meshlab_smooth.surface.convert import from_pymeshlab

    class Layer:  # what such a layer answers
        def is_compact(self):
            return True

        def vertex_matrix(self):
            return np.eye(4, 3)

        def face_matrix(self):
            return np.array([[0, 1, 2], [1, 3, 99]], dtype=np.int32)

        def __getattr__(self, name):
            return lambda *a: False

    with pytest.raises(MeshInputError, match=r"bone: 1 faces refer to vertices that do not exist .*\[1, 3, 99\]"):
        from_pymeshlab(Layer(), name="bone")


def test_coordinates_near_1e300_are_a_mesh_like_any_other(tmp_path):
    path = tmp_path / "huge.obj"
    path.write_text("v 0 0 0\nv 1e300 0 0\nv 0 1e300 0\nv 1e300 1e300 0\nv 0.4e300 0.45e300 0\n"
                    "f 1 2 5\nf 2 4 5\nf 4 3 5\nf 3 1 5\n")
    ms = mls.MeshSet()
    ms.load_new_mesh(str(path))
    q = ms.get_triangle_quality_measures()
    assert q["degenerate_faces"] == 0 and 0 < q["metrics"]["min_angle"]["min"] < 45
    r = ms.apply_coord_odt_smoothing()
    assert r["after_min_angle"] == pytest.approx(45.0, abs=1e-6)
    V = np.array(ms.current_mesh().vertex_matrix())
    np.testing.assert_allclose(V[4], [0.5e300, 0.5e300, 0], rtol=1e-9)


def _cleanup_at(scale: float):
    ms = mls.MeshSet()
    ms.load_new_mesh(str(TORUS))
    mesh = ms.current_mesh()
    V, F = np.array(mesh.vertex_matrix()) * scale, np.array(mesh.face_matrix())
    ms = mls.MeshSet()
    ms.add_mesh(pymeshlab.Mesh(V, F), "torus")
    ms.load_filter_script(str(CLEANUP))
    ms.apply_filter_script()
    mesh = ms.current_mesh()
    return np.array(mesh.vertex_matrix()) / scale, np.array(mesh.face_matrix())


def test_the_cleanup_script_does_not_depend_on_the_units():
    V1, F1 = _cleanup_at(1.0)
    q1 = triangle_quality(V1, F1, "min_angle")
    assert q1.min() > 35.0
    # a power of two is exact: the very same mesh, scaled
    V, F = _cleanup_at(2.0**-20)
    np.testing.assert_array_equal(F, F1)
    np.testing.assert_array_equal(V, V1)
    for scale in (1e-6, 1e30):  # not exact: the input itself is rounded, so the result is close
        V, F = _cleanup_at(scale)
        np.testing.assert_array_equal(F, F1)
        q = triangle_quality(V, F, "min_angle")
        assert abs(q.min() - q1.min()) < 0.05 and abs(np.percentile(q, 1) - np.percentile(q1, 1)) < 0.05
        # the rounded input may take one smoothing sweep more or less (the stall rule), which moves
        # some vertices along the surface by a fraction of an edge: same faces, same quality
        assert np.abs(V - V1).max() < 1e-2 * np.ptp(V1, axis=0).max()


def test_obj_face_lines_continued_with_a_backslash_are_read(tmp_path):
    path = tmp_path / "quad.obj"
    path.write_text("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 \\\n3 4\n")
    ms = mls.MeshSet()
    ms.load_new_mesh(str(path))
    assert ms.current_mesh().face_number() == 2
