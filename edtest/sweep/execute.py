"""Where a sweep's variants run: a Dask cluster (local or remote), or a plain loop in this process.

Chosen once, when the sweep starts (:func:`open_executor`):

- :class:`DaskExecutor` on a ``distributed.LocalCluster`` bound to 127.0.0.1, one single-threaded
  worker process per core by default; or on an existing ``distributed`` scheduler (``--scheduler
  tcp://host:8786``, ``EDTEST_SCHEDULER``, or the sweep file's ``scheduler:``), whose workers
  need edtest installed and the plan's files at the same paths (a shared file system).
- :class:`LoopExecutor`: every variant in this process, one after the other (``--workers 0``):
  no Dask at all, for a debugger, and the baseline of the benchmark's Dask overhead.

Both yield ``(task, row)`` as variants finish; a task whose worker died yields an ``error`` row
(the sweep goes on).
"""

from __future__ import annotations

import contextlib
import logging
import os
from collections.abc import Iterator, Sequence
from typing import Any

from edtest.errors import InputError
from edtest.sweep.worker import STATUS_ERROR, run_variant

#: The environment variable naming a distributed scheduler to run sweeps on.
SCHEDULER_ENV = "EDTEST_SCHEDULER"
#: Attempts per variant on a LocalCluster before a crashing one is recorded as failed.
LOCAL_ALLOWED_FAILURES = 1
#: How long a scheduler given by address may take to answer before the sweep is refused, s.
SCHEDULER_TIMEOUT_S = 10.0

Task = tuple[Any, str]  # (the variant's plan, its key)


def cores() -> int:
    """The cores this process may run on."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


class LoopExecutor:
    """Each variant in this process, in order (no Dask)."""

    workers = 1
    dashboard_link: str | None = None
    description = "this process, one variant after another (no Dask)"

    def run(self, tasks: Sequence[Task], runs_dir: str | None, pdf: bool
            ) -> Iterator[tuple[int, dict[str, Any]]]:
        for i, (plan, key) in enumerate(tasks):
            yield i, run_variant(plan, key, runs_dir, pdf)

    def close(self) -> None:
        pass


class DaskExecutor:
    """Variants as Dask tasks on a ``distributed`` cluster: our own LocalCluster or a scheduler's.

    Parameters
    ----------
    scheduler
        Address of a running scheduler (``tcp://10.0.0.5:8786``); None: start a LocalCluster.
    workers
        LocalCluster: worker processes (default: one per core).
    processes
        LocalCluster: worker processes (True) or threads in this process (False; tests only).
    dashboard
        LocalCluster: serve Dask's dashboard on 127.0.0.1 (when bokeh is installed).
    """

    def __init__(self, scheduler: str | None = None, workers: int | None = None, *,
                 processes: bool = True, dashboard: bool = True) -> None:
        import dask
        from distributed import Client, LocalCluster

        self.cluster = None
        if scheduler:
            try:
                self.client = Client(scheduler, timeout=f"{SCHEDULER_TIMEOUT_S:g}s")
            except (OSError, TimeoutError, ValueError) as error:
                raise InputError(f"cannot reach the Dask scheduler {scheduler!r}: {error}",
                                 field="--scheduler") from None
            self.description = f"Dask scheduler {scheduler}"
        else:
            n = workers or cores()
            with dask.config.set({"distributed.scheduler.allowed-failures":
                                  LOCAL_ALLOWED_FAILURES}):
                # TCP on loopback only (scheduler, workers, nannies and their HTTP servers)
                self.cluster = LocalCluster(
                    n_workers=n, threads_per_worker=1, processes=processes, host="127.0.0.1",
                    protocol="tcp://",
                    dashboard_address="127.0.0.1:0" if dashboard and _has_bokeh() else None,
                    # the scheduler's HTTP routes (health, metrics) on a free port, not 8787
                    scheduler_kwargs={"dashboard_address": "127.0.0.1:0"},
                    silence_logs=logging.ERROR,
                    **({"preload": ["edtest.sweep.preload"]} if processes else {}))
                self.client = Client(self.cluster)
            kind = "process" if processes else "thread"
            plural = ("es" if processes else "s") if n > 1 else ""
            self.description = (f"Dask LocalCluster, {n} worker {kind}{plural} "
                                + ("on 127.0.0.1" if processes else "in this process, on 127.0.0.1"))
        info = self.client.scheduler_info()
        self.workers = max(1, len(info.get("workers", {})))
        if self.cluster is None:  # the cluster's own dashboard, when its scheduler serves one
            served = "dashboard" in info.get("services", {})
        else:
            served = dashboard and _has_bokeh()
        self.dashboard_link: str | None = self.client.dashboard_link if served else None

    def run(self, tasks: Sequence[Task], runs_dir: str | None, pdf: bool
            ) -> Iterator[tuple[int, dict[str, Any]]]:
        from distributed import as_completed

        futures: dict[Any, tuple[int, str]] = {}
        submitted = []
        for i, (plan, key) in enumerate(tasks):
            fut = self.client.submit(run_variant, plan, key, runs_dir, pdf,
                                     key=f"edtest-variant-{key[:24]}-{i}", pure=False)
            futures[fut.key] = (i, key)
            submitted.append(fut)
        try:
            for fut in as_completed(submitted):
                yield self._outcome(fut, futures)
        finally:  # interrupted (Ctrl-C) or done: nothing left running on the cluster
            left = [f for f in submitted if not f.done()]
            if left:
                with contextlib.suppress(Exception):  # closing the client cancels them too
                    self.client.cancel(left)

    def _outcome(self, fut: Any, futures: dict[Any, tuple[int, str]]) -> tuple[int, dict[str, Any]]:
        i, key = futures[fut.key]
        if fut.status == "finished":
            return i, fut.result()
        error = fut.exception()
        return i, {"key": key, "status": STATUS_ERROR, "passed": False,
                   "error": f"worker lost: {type(error).__name__}: {' '.join(str(error).split())}"}

    def close(self) -> None:
        self.client.close()
        if self.cluster is not None:
            self.cluster.close()


def _has_bokeh() -> bool:
    try:
        import bokeh  # noqa: F401
    except ImportError:
        return False
    return True


def open_executor(scheduler: str | None, workers: int | None, *, processes: bool = True,
                  dashboard: bool = True) -> LoopExecutor | DaskExecutor:
    """The executor for ``--scheduler`` / ``--workers`` (``0``: :class:`LoopExecutor`)."""
    if workers == 0 and not scheduler:
        return LoopExecutor()
    return DaskExecutor(scheduler, workers, processes=processes, dashboard=dashboard)


def scheduler_address(cli: str | None, file: str | None) -> str | None:
    """``--scheduler``, else ``$EDTEST_SCHEDULER``, else the sweep file's ``scheduler:``."""
    return cli or os.environ.get(SCHEDULER_ENV) or file or None

