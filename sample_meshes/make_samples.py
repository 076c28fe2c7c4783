"""Regenerate the example meshes in this folder: ``python sample_meshes/make_samples.py``."""

from pathlib import Path

from meshlab_smooth.samples import write_samples

for path in write_samples(Path(__file__).parent):
    print(path)
