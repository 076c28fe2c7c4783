"""The comparison study : the thesis's chapter 4 experiments, re-run in numbers.

:func:`run_study` smooths every input with every method, without and with
immediate flipping (and for tet meshes naive vs guarded flipping), and writes
``report.md`` (tables like the thesis's Tables 4.1-4.4, findings re-checked),
``results.json`` and figures like its Figures 4.1-4.4. Command line:
``meshlab-smooth study [MESH...] [--methods ...] [--out DIR] [--seed N]``.

Reference: "A Comparative Study of Mesh Smoothing Methods with Flipping in 2D and
3D" (thesis, ch. 4); solid-angle view from "On Measuring the Quality of 3-D
Triangulation" (the solid-angle paper).
"""

from meshlab_smooth.study.inputs import StudyInput, default_inputs, load_input
from meshlab_smooth.study.run import StudyResult, run_study

__all__ = ["StudyInput", "StudyResult", "default_inputs", "load_input", "run_study"]
