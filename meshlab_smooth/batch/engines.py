"""Where the meshes of a batch run: this process, a local process pool, or a Dask cluster.

Every engine calls ``on_result(task, result_dict)`` in the calling process as
meshes finish, in completion order, and raises KeyboardInterrupt after
stopping its workers when interrupted.

* :func:`run_inline`: one mesh after the other in this process (``workers=0``;
  for debugging and profiling).
* :func:`run_local`: ``concurrent.futures.ProcessPoolExecutor``. Worker
  processes ignore SIGINT, so a Ctrl-C reaches only this process, which kills
  the workers itself (no half-finished worker keeps writing after the batch
  has cleaned up). A worker that dies (a crash in native code, the OOM killer)
  breaks the pool: the meshes that were in flight are retried, each alone in a
  new pool, and a mesh that kills its worker again is recorded as failed, so a
  poison mesh neither stops the batch nor takes innocent meshes with it.
* :func:`run_dask`: ``dask.distributed.Client`` on an existing scheduler (the
  cluster users already run). Dask retries a task whose worker died and gives
  up with ``KilledWorker``, which is recorded as a failure. Workers must see
  the input and output paths (a shared file system) and have meshlab_smooth
  installed. dask is imported only here.
"""

from __future__ import annotations

import collections
import concurrent.futures as cf
import multiprocessing
import signal
from concurrent.futures.process import BrokenProcessPool
from typing import Any, Callable, Sequence

from ..errors import MeshLabSmoothError
from .worker import MeshTask, one_line, process_one

OnResult = Callable[[MeshTask, dict], None]


def failed_result(task: MeshTask, message: str) -> dict:
    """A failed result for a mesh whose worker gave no result."""
    return {"input": task.source, "output": task.output, "status": "failed", "error": message,
            "seconds": 0.0, "before": None, "after": None}


def run_inline(tasks: Sequence[MeshTask], script_text: str, script_name: str, on_result: OnResult) -> None:
    """Process ``tasks`` one by one in this process."""
    for task in tasks:
        on_result(task, process_one(task, script_text, script_name))


def _ignore_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _kill_pool(pool: cf.ProcessPoolExecutor) -> None:
    """Stop a pool now: cancel queued work and kill the worker processes, waiting for them."""
    kill = getattr(pool, "kill_workers", None)  # Python >= 3.14
    # older versions have no public way to reach the processes
    processes = list((getattr(pool, "_processes", None) or {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    if kill is not None:
        try:
            kill()
        except Exception:  # already shut down: fall back to the processes we hold
            pass
    for proc in processes:
        if proc.is_alive():
            proc.kill()
    for proc in processes:
        proc.join(timeout=10)


def run_local(tasks: Sequence[MeshTask], script_text: str, script_name: str, on_result: OnResult,
              workers: int, mp_context: str | None = None) -> None:
    """Process ``tasks`` in a pool of ``workers`` processes.

    Parameters
    ----------
    tasks : sequence of MeshTask
        The meshes.
    script_text, script_name : str
        The checked script and its path.
    on_result : callable
        Called with (task, result dict) for every mesh.
    workers : int
        Number of worker processes (>= 1).
    mp_context : str or None
        multiprocessing start method ("fork", "spawn", "forkserver"). Default None:
        Python's default for the platform.
    """
    context = multiprocessing.get_context(mp_context)
    pending = collections.deque(tasks)
    suspects: collections.deque[MeshTask] = collections.deque()  # in flight when a worker died
    in_flight: dict[cf.Future, MeshTask] = {}
    # a few queued tasks per worker keep workers busy between results
    window = 2 * workers
    pool: cf.ProcessPoolExecutor | None = None
    alone: MeshTask | None = None  # suspect running by itself
    try:
        while pending or suspects or in_flight:
            if pool is None:
                pool = cf.ProcessPoolExecutor(max_workers=workers, mp_context=context,
                                              initializer=_ignore_sigint)
            if suspects:
                if not in_flight:
                    alone = suspects.popleft()
                    in_flight[pool.submit(process_one, alone, script_text, script_name)] = alone
            else:
                while pending and len(in_flight) < window:
                    task = pending.popleft()
                    in_flight[pool.submit(process_one, task, script_text, script_name)] = task
            done, _ = cf.wait(in_flight, return_when=cf.FIRST_COMPLETED)
            broken = False
            for future in done:
                task = in_flight.pop(future)
                try:
                    result = future.result()
                except BrokenProcessPool:
                    broken = True
                    if task is alone:
                        result = failed_result(task, "the worker process died while processing this "
                                               "mesh (crashed or killed), twice")
                    else:
                        suspects.append(task)
                        continue
                except Exception as exc:  # e.g. a result that cannot be pickled
                    result = failed_result(task, f"worker error: {one_line(exc)}")
                on_result(task, result)
            if broken:
                # the pool is unusable: every other future fails too; finish them, then renew
                for future, task in list(in_flight.items()):
                    try:
                        on_result(task, future.result())
                    except Exception:
                        suspects.append(task)
                in_flight.clear()
                alone = None
                _kill_pool(pool)
                pool = None
    except BaseException:
        if pool is not None:
            _kill_pool(pool)
            pool = None
        raise
    finally:
        if pool is not None:
            pool.shutdown(wait=True)


def _dask():
    try:
        import dask.distributed as distributed
    except ImportError:
        raise MeshLabSmoothError(
            "running on a Dask cluster needs dask.distributed, which is not installed: "
            "pip install 'meshlab_smooth[dask]'") from None
    return distributed


def connect_dask(scheduler: Any, connect_timeout: float = 10.0):
    """A ``dask.distributed.Client`` for ``scheduler``; return (client, whether we own it).

    Parameters
    ----------
    scheduler : str, dask.distributed.Client or cluster object
        Scheduler address (``tcp://host:8786``), a Client to use as it is (it is
        not closed), or a cluster object such as ``LocalCluster``.
    connect_timeout : float
        Seconds to wait for the scheduler. Default 10.
    """
    distributed = _dask()
    if isinstance(scheduler, distributed.Client):
        return scheduler, False
    try:
        return distributed.Client(scheduler, timeout=connect_timeout, set_as_default=False), True
    except (OSError, TimeoutError, ValueError, TypeError) as exc:
        raise MeshLabSmoothError(
            f"cannot connect to the Dask scheduler at {scheduler}: {one_line(exc)}") from None


def run_dask(tasks: Sequence[MeshTask], script_text: str, script_name: str, on_result: OnResult,
             client: Any) -> None:
    """Process ``tasks`` on the Dask cluster of ``client`` (from :func:`connect_dask`).

    Parameters
    ----------
    tasks, script_text, script_name, on_result
        As for :func:`run_local`.
    client : dask.distributed.Client
        Connected client; it is left open.
    """
    distributed = _dask()
    futures = {}
    try:
        for task in tasks:
            # pure=False: the same file may change between runs; the key names the run and mesh
            future = client.submit(process_one, task, script_text, script_name, pure=False,
                                   key=f"meshlab-smooth-batch-{task.token}-{task.index}")
            futures[future.key] = (future, task)
        for future in distributed.as_completed([f for f, _ in futures.values()], loop=client.loop):
            _, task = futures.pop(future.key)
            try:
                result = future.result()
            except Exception as exc:  # KilledWorker, lost connection, unpicklable result
                result = failed_result(task, f"dask: {one_line(exc)}")
            on_result(task, result)
            future.release()
    except BaseException:
        remaining = [f for f, _ in futures.values()]
        if remaining:
            try:
                client.cancel(remaining)
            except Exception:  # the connection may be what failed; nothing more to cancel
                pass
        raise
