"""Small example meshes the project makes itself (no downloads), and the pymeshlab wheel's own.

``python -m meshlab_smooth.samples`` (or ``sample_meshes/make_samples.py``) writes
them to ``sample_meshes/``; tests and benchmarks call the functions directly.
Every generator is deterministic for a given seed.
"""

from .generators import (  # noqa: F401
    SAMPLES,
    bumpy_torus_isosurface,
    jittered_patch,
    pymeshlab_sample_path,
    square_delaunay,
    write_samples,
)
