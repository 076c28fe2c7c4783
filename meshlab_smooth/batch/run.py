"""``run_batch``: one MeshLab script over many meshes, locally or on a Dask cluster.

The order of work: check the script (a bad script stops the batch before
anything runs), collect the inputs, plan the outputs (layout, ``out_format``,
names that would clash or overwrite an input are refused), create the output
folder, skip meshes whose output is newer than both the input and the script
(unless ``force``), then process the rest on the chosen engine (see
:mod:`meshlab_smooth.batch.engines`) with a progress bar, and write
``summary.csv`` and ``summary.json``. Temporary output folders of this run are
removed at the end whatever happened (interrupt, killed workers).
"""

from __future__ import annotations

import os
import time
import uuid
from pathlib import Path, PurePath
from typing import Any, Sequence

from ..errors import MeshInputError, MeshLabSmoothError
from ..filters.script import parse_filter_script, read_filter_script
from ..io.surface import WRITE_EXTENSIONS
from .atomic import remove_stale_temp_dirs, remove_temp_dir
from .engines import connect_dask, run_dask, run_inline, run_local
from .inputs import InputFile, collect_inputs
from .report import SUMMARY_CSV, SUMMARY_JSON, BatchReport, MeshResult, previous_results, write_summaries
from .worker import MeshTask


def _read_script(script: str | os.PathLike) -> tuple[Path, str]:
    path = Path(script)
    read_filter_script(path)  # existence, XML, filters and parameters, with its messages
    text = path.read_text(encoding="utf-8")
    parse_filter_script(text, source=str(path))  # the very text the workers get
    return path, text


def _plan_outputs(files: list[InputFile], out_dir: Path, out_format: str | None) -> list[Path]:
    outputs: list[Path] = []
    claimed: dict[str, Path] = {}
    reserved = {SUMMARY_CSV, SUMMARY_JSON}
    for f in files:
        rel: PurePath = f.rel.with_suffix("." + out_format) if out_format else f.rel
        out = out_dir / rel
        key = os.path.normcase(os.path.abspath(out))
        if str(rel) in reserved:
            raise MeshInputError(f"input '{f.source}': its output '{out}' would replace the batch's {rel}")
        if key in claimed:
            raise MeshInputError(
                f"inputs '{claimed[key]}' and '{f.source}' would both be written to '{out}'")
        if os.path.exists(f.source) and os.path.exists(out) and os.path.samefile(out, f.source):
            raise MeshInputError(f"input '{f.source}': the output would overwrite it; choose another --out")
        claimed[key] = f.source
        outputs.append(out)
    return outputs


def _make_out_dir(out_dir: Path) -> Path:
    if out_dir.exists() and not out_dir.is_dir():
        raise MeshInputError(f"output folder '{out_dir}' is a file")
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise MeshInputError(f"output folder '{out_dir}' cannot be created: {exc.strerror or exc}") from None
    if not os.access(out_dir, os.W_OK | os.X_OK):
        raise MeshInputError(f"output folder '{out_dir}' is not writable")
    return out_dir


def _up_to_date(source: Path, output: Path, script_mtime: int) -> bool:
    try:
        out_mtime = output.stat().st_mtime_ns
        return out_mtime > source.stat().st_mtime_ns and out_mtime > script_mtime
    except OSError:  # no output yet, or the input is missing (then it fails when run)
        return False


def run_batch(inputs: str | os.PathLike | Sequence[str | os.PathLike],
              script: str | os.PathLike,
              out_dir: str | os.PathLike,
              workers: int | None = None,
              scheduler: Any = None,
              force: bool = False,
              progress: bool = True,
              pattern: str | None = None,
              out_format: str | None = None,
              mp_context: str | None = None,
              connect_timeout: float = 10.0) -> BatchReport:
    """Run the MeshLab script ``script`` on every mesh named by ``inputs``; write into ``out_dir``.

    Parameters
    ----------
    inputs : path or sequence of paths
        Mesh files, directories (scanned recursively), globs and list files
        (``@list.txt`` or ``*.txt``, one input per line); see
        :mod:`meshlab_smooth.batch.inputs`.
    script : path
        MeshLab filter script (.mlx), native filters and ours mixed.
    out_dir : path
        Output folder (created). Outputs keep the inputs' relative layout and
        names; ``summary.csv`` and ``summary.json`` go there too.
    workers : int or None
        Local worker processes. Default None: ``os.cpu_count()``. 0 runs every
        mesh in this process, one after the other.
    scheduler : str, dask.distributed.Client, cluster object or None
        Run on this Dask cluster instead of local processes (an address such as
        ``"tcp://host:8786"``). Default None (local). Not with ``workers``.
    force : bool
        Process meshes whose output is newer than the input and the script too.
        Default False (they are skipped).
    progress : bool
        Show a progress bar over meshes on stderr. Default True.
    pattern : str or None
        File-name glob selecting files when scanning directories and globs
        (e.g. ``"*.ply"``). Default None: every readable mesh extension.
    out_format : str or None
        Output extension (e.g. ``"ply"``). Default None: the input's extension.
    mp_context : str or None
        Start method of the local worker processes ("fork", "spawn",
        "forkserver"). Default None: Python's default.
    connect_timeout : float
        Seconds to wait for the Dask scheduler. Default 10.

    Returns a :class:`~meshlab_smooth.batch.report.BatchReport` (``exit_code``
    is 0 when every mesh is ok or skipped, 1 when some failed). A user mistake
    (bad script, no inputs, output folder not creatable, clashing outputs) is a
    :class:`~meshlab_smooth.errors.MeshLabSmoothError` raised before any mesh
    is processed. KeyboardInterrupt stops the workers, removes temporary
    files, writes the summaries (unfinished meshes as "interrupted") and is
    raised again.
    """
    start = time.perf_counter()
    script_path, script_text = _read_script(script)
    if workers is not None and scheduler is not None:
        raise MeshLabSmoothError("give either workers (local processes) or a Dask scheduler, not both")
    if workers is not None and (not isinstance(workers, int) or isinstance(workers, bool) or workers < 0):
        raise MeshLabSmoothError(f"workers must be a whole number >= 0, got {workers!r}")
    if out_format is not None:
        out_format = out_format.lower().lstrip(".")
        if out_format not in WRITE_EXTENSIONS:
            raise MeshInputError(
                f"output format '{out_format}' cannot be written (writable: {', '.join(sorted(WRITE_EXTENSIONS))})")
    out_dir = Path(os.path.abspath(out_dir))
    files = collect_inputs(inputs, pattern=pattern, exclude=out_dir)
    if not files:
        shown = [os.fspath(inputs)] if isinstance(inputs, (str, os.PathLike)) else [os.fspath(i) for i in inputs]
        raise MeshInputError(f"no mesh files found in the inputs: {' '.join(shown) or '(none given)'}")
    outputs = _plan_outputs(files, out_dir, out_format)
    _make_out_dir(out_dir)

    token = uuid.uuid4().hex[:12]
    script_mtime = script_path.stat().st_mtime_ns
    previous = previous_results(out_dir)
    results: list[MeshResult | None] = [None] * len(files)
    tasks: list[MeshTask] = []
    for i, (f, out) in enumerate(zip(files, outputs)):
        if not force and _up_to_date(f.source, out, script_mtime):
            old = previous.get(str(out), {})
            results[i] = MeshResult(str(f.source), str(out), "skipped",
                                    before=old.get("before"), after=old.get("after"))
        else:
            tasks.append(MeshTask(i, str(f.source), str(out), token))
    remove_stale_temp_dirs(Path(t.output) for t in tasks)

    client, own_client = None, False
    if scheduler is not None and tasks:
        client, own_client = connect_dask(scheduler, connect_timeout)
        address = getattr(client.scheduler, "address", None) or scheduler
        engine = f"dask: {address}"
    elif scheduler is not None:
        engine = f"dask: {scheduler}"
    elif workers == 0:
        engine = "this process"
    else:
        n = workers or os.cpu_count() or 1
        engine = f"local: {n} worker process{'es' if n > 1 else ''}"
    report = BatchReport([], out_dir, script_path, engine)

    from tqdm import tqdm

    bar = tqdm(total=len(files), initial=len(files) - len(tasks), unit="mesh", desc="batch",
               disable=not progress, dynamic_ncols=True)
    n_failed = 0

    def on_result(task: MeshTask, result: dict) -> None:
        nonlocal n_failed
        results[task.index] = MeshResult(**result)
        if result["status"] == "failed":
            n_failed += 1
            bar.set_postfix(failed=n_failed, refresh=False)
        bar.update(1)

    try:
        if not tasks:
            pass
        elif scheduler is not None:
            run_dask(tasks, script_text, str(script_path), on_result, client)
        elif workers == 0:
            run_inline(tasks, script_text, str(script_path), on_result)
        else:
            run_local(tasks, script_text, str(script_path), on_result,
                      workers=min(workers or os.cpu_count() or 1, len(tasks)), mp_context=mp_context)
    finally:
        bar.close()
        if own_client:
            client.close()
        for t in tasks:  # what killed or interrupted workers left behind
            remove_temp_dir(Path(t.output), token)
        report.results = [r if r is not None else MeshResult(str(f.source), str(o), "interrupted",
                                                             error="the batch was interrupted before this mesh finished")
                          for r, f, o in zip(results, files, outputs)]
        report.seconds = time.perf_counter() - start
        write_summaries(report)
    return report

