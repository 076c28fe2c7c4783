"""Batch cleanup: one MeshLab script over many meshes, on local processes or a Dask cluster.

>>> from meshlab_smooth.batch import run_batch
>>> report = run_batch(["scans/"], "clean.mlx", "cleaned/", workers=4)  # doctest: +SKIP
>>> report.exit_code, report.counts  # doctest: +SKIP

The command line is ``meshlab-smooth batch INPUTS... -s SCRIPT.mlx --out DIR``.
See :func:`run_batch` for the behaviour (resume, atomic outputs, summaries).
"""

from .inputs import InputFile, collect_inputs
from .report import BatchReport, MeshResult
from .run import run_batch

__all__ = ["run_batch", "BatchReport", "MeshResult", "collect_inputs", "InputFile"]
