"""The work on one mesh (or MeshLab project): load, measure, run the script, measure, save atomically.

:func:`process_one` runs in a worker process (local pool) or on a Dask worker,
so everything it takes and returns is plain picklable data. The script travels
as its text and is parsed again in the worker: its steps hold pymeshlab values
(``PureValue``, ``Color``) that cannot be pickled. The parent has already
checked the same text, so parsing cannot fail here for a reason the user has
not seen.

A mesh that cannot be read, a filter that fails, a mesh that cannot be saved:
every ``Exception`` becomes a ``failed`` result with a one-line message, so one
bad mesh never stops the batch. ``KeyboardInterrupt`` and ``SystemExit`` go
through, after the temporary output folder is removed.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

from ..errors import MeshLabSmoothError
from ..filters.meshset import MeshSet
from ..filters.script import parse_filter_script
from ..io.project import is_project
from ..quality.summary import triangle_quality_summary
from .atomic import save_atomically


@dataclass(frozen=True)
class MeshTask:
    """One mesh to process (plain data: it is pickled to the worker)."""

    index: int  #: position in the batch
    source: str  #: input path
    output: str  #: final output path
    token: str  #: id of the batch run (names the temporary output folder)


def one_line(exc: BaseException) -> str:
    """``exc`` as a one-line message; our errors as they are, others with their type."""
    text = " ".join(str(exc).split())
    if isinstance(exc, MeshLabSmoothError):
        return text
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


@lru_cache(maxsize=4)
def _steps(script_text: str, script_name: str):
    return parse_filter_script(script_text, source=script_name)


def process_one(task: MeshTask, script_text: str, script_name: str) -> dict:
    """Run the script on ``task.source`` and write ``task.output``; return the result as a dict.

    Parameters
    ----------
    task : MeshTask
        The mesh and where its output goes.
    script_text : str
        Text of the MeshLab script (already checked by the caller).
    script_name : str
        The script's path, for messages.

    Returns a dict with the fields of :class:`~meshlab_smooth.batch.report.MeshResult`.
    """

    start = time.perf_counter()
    result = {"input": task.source, "output": task.output, "status": "failed", "error": "",
              "seconds": 0.0, "before": None, "after": None}
    try:
        steps = _steps(script_text, script_name)
        ms = MeshSet()
        if is_project(task.source):
            ms.load_project(task.source)
        else:
            ms.load_new_mesh(task.source)
        result["before"] = triangle_quality_summary(ms.current_surface())
        ms.run_filter_steps(steps)
        after = triangle_quality_summary(ms.current_surface())
        save_atomically(ms, Path(task.output), task.token)
        result["after"] = after
        result["status"] = "ok"
    except Exception as exc:  # one mesh's failure is recorded, never raised
        result["error"] = one_line(exc)
    result["seconds"] = time.perf_counter() - start
    return result
