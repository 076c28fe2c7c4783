"""Write the sample meshes: ``python -m meshlab_smooth.samples [FOLDER]`` (default sample_meshes/)."""

import sys

from .generators import write_samples

for path in write_samples(sys.argv[1] if len(sys.argv) > 1 else "sample_meshes"):
    print(path)
