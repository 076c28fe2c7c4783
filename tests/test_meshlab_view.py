"""What MeshLab shows: the files we write open coloured by quality in the real MeshLab.

Each file is opened in MeshLab (Debian's ``meshlab`` package) on a virtual screen (Xvfb) and
the screen is photographed (ImageMagick's ``import``): the bad elements must show red to yellow, where
the same mesh written as plain pymeshlab writes it (white vertex colours, which MeshLab shows
first) shows none. Skipped, saying why, where MeshLab, Xvfb or ImageMagick is absent
(``apt-get install meshlab xvfb xdotool imagemagick``).
"""

from __future__ import annotations

import os
import shutil
import subprocess
import time
from pathlib import Path

import numpy as np
import pymeshlab
import pytest

import meshlab_smooth as mls

ROOT = Path(__file__).resolve().parents[1]
TORUS = ROOT / "sample_meshes" / "bumpy_torus.ply"
TOOLS = ("meshlab", "Xvfb", "import", "xdotool")
missing = [t for t in TOOLS if shutil.which(t) is None]
pytestmark = pytest.mark.skipif(bool(missing), reason=f"needs MeshLab on a virtual screen: {', '.join(missing)} not "
                                "installed (apt-get install meshlab xvfb xdotool imagemagick)")


def render(path: Path, out_png: Path, display: int = 93) -> np.ndarray:
    """Open ``path`` in MeshLab on a virtual screen; return the screenshot as (h, w, 3) floats."""
    from matplotlib.image import imread

    env = dict(os.environ, DISPLAY=f":{display}", QT_QPA_PLATFORM="xcb", LIBGL_ALWAYS_SOFTWARE="1",
               XDG_RUNTIME_DIR=str(out_png.parent))
    xvfb = subprocess.Popen(["Xvfb", f":{display}", "-screen", "0", "1280x900x24", "-nolisten", "tcp"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    viewer = None
    try:
        time.sleep(1.0)
        viewer = subprocess.Popen(["meshlab", str(path)], env=env, stdin=subprocess.DEVNULL,
                                  stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        subprocess.run(["xdotool", "search", "--sync", "--onlyvisible", "--name", "MeshLab"], env=env,
                       timeout=60, stdout=subprocess.DEVNULL, check=True)
        time.sleep(4.0)  # the first frames
        subprocess.run(["import", "-window", "root", str(out_png)], env=env, timeout=60, check=True)
    finally:
        if viewer is not None:
            viewer.kill()
            viewer.wait()
        xvfb.kill()
        xvfb.wait()
    return imread(str(out_png))[..., :3]


def warm_pixels(img: np.ndarray) -> int:
    """Pixels of the 3D view (left part of MeshLab's window) painted red to yellow: the bad end of
    the quality ramp (the background is blue, a white or grey mesh has blue in it too)."""
    view = img[80:600, 0:430]
    return int(np.count_nonzero((view[..., 0] > 0.6) & (view[..., 2] < 0.35)))


@pytest.mark.slow
def test_triangle_quality_shows_when_the_file_is_opened(tmp_path):
    ms = mls.MeshSet()
    ms.load_new_mesh(str(TORUS))  # the raw marching-cubes torus: many needles and caps
    ms.compute_scalar_by_triangle_quality_per_face(metric="min_angle")
    ours = tmp_path / "ours.ply"
    ms.save_current_mesh(str(ours))
    plain = tmp_path / "plain.ply"  # the same, written as plain pymeshlab writes it
    pymeshlab.MeshSet.save_current_mesh(ms, str(plain))
    shot = render(ours, tmp_path / "ours.png")
    control = render(plain, tmp_path / "plain.png")
    # here: ~7500 red to yellow pixels (the needles and caps of the raw torus) against none
    assert warm_pixels(shot) > 2000 and warm_pixels(control) < 100
    assert shot[80:600, 0:430].std() > 0.05


@pytest.mark.slow
def test_tet_companion_files_show_the_worst_tets(tmp_path):
    from meshlab_smooth.cli.main import main

    prefix = tmp_path / "torus"
    assert main(["tet", str(TORUS), "--mlp", str(prefix), "-q"]) == 0
    for name in ("torus_boundary.ply", "torus_worst.ply", "torus.mlp"):
        shot = render(tmp_path / name, tmp_path / (name + ".png"))
        assert warm_pixels(shot) > 1000, name
