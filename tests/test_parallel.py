"""The parallel kernels: TBB is used when installed, and the thread count does not change results."""

import os
import subprocess
import sys

import pytest

from meshlab_smooth import jit

SCRIPT = """
import hashlib
import meshlab_smooth
from meshlab_smooth import jit
from meshlab_smooth.samples.generators import tangled_sphere
from meshlab_smooth.smoothing import smooth_surface
out, stats = smooth_surface(tangled_sphere(3))
h = hashlib.sha1(out.vertices.tobytes() + out.faces.tobytes()).hexdigest()
print(jit.threads(), h, stats["folded_faces"])
"""

# the parallel kernels of the projection and the angles, compiled serial when pymeshlab came first: a lighter
# job than SCRIPT (whose serial build would compile every smoothing kernel a second time, over a minute)
LIGHT_SCRIPT = """
import hashlib
import meshlab_smooth
from meshlab_smooth import jit
from meshlab_smooth.samples.generators import tangled_sphere
from meshlab_smooth.surface.geometry import sin_min_angle
from meshlab_smooth.surface.projection import InputSurface
s = tangled_sphere(3)
d = InputSurface(s.vertices, s.faces).distances(s.vertices[::-1] * 1.01)
q = sin_min_angle(s.vertices, s.faces)
h = hashlib.sha1(d.tobytes() + q.tobytes()).hexdigest()
print(jit.threads(), h, len(d))
"""


def _run(threads: int, first: str = "", script: str = SCRIPT) -> list[str]:
    env = dict(os.environ, **{jit.THREADS_ENV: str(threads)})
    proc = subprocess.run([sys.executable, "-c", first + script], capture_output=True, text=True, env=env,
                          timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    return proc.stdout.split() + ([proc.stderr] if first else [])


def _has_tbb_wheel() -> bool:
    import importlib.metadata

    try:
        importlib.metadata.distribution("tbb")
        return True
    except importlib.metadata.PackageNotFoundError:
        return False


def test_tbb_layer_runs_where_the_wheel_is_installed():
    if not _has_tbb_wheel():
        pytest.skip("the tbb wheel is not installed here: the kernels run serially")
    # conftest imports meshlab_smooth before anything imports pymeshlab
    assert jit.PARALLEL
    assert jit.threads() >= 1


def test_one_thread_and_all_threads_give_the_same_mesh():
    one = _run(1)
    many = _run(max(2, os.cpu_count() or 2))
    assert one[0] == "1"
    if jit.PARALLEL:
        assert int(many[0]) >= 2 or (os.cpu_count() or 1) < 2
    assert one[1] == many[1]
    assert one[2:] == many[2:]


def test_pymeshlab_imported_first_runs_serially_says_so_and_gives_the_same_numbers():
    if not _has_tbb_wheel():
        pytest.skip("without the tbb wheel the kernels are always serial")
    late = _run(2, first="import pymeshlab\n", script=LIGHT_SCRIPT)
    assert late[0] == "1"
    assert "import meshlab_smooth before pymeshlab" in late[-1]
    assert late[1:3] == _run(2, script=LIGHT_SCRIPT)[1:3]
