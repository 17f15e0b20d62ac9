"""Dask worker preload of a LocalCluster: Ctrl-C belongs to the sweep, not to its workers.

A terminal's Ctrl-C reaches every process of the foreground group; a worker killed by it mid-task
prints a traceback and looks like a crash. The workers ignore SIGINT; the sweep's own process
catches it, cancels what is left, keeps what finished and closes the cluster.
"""

from __future__ import annotations

import signal
from typing import Any


def dask_setup(worker: Any) -> None:
    """Ignore SIGINT in this worker process (when on its main thread; threads cannot)."""
    try:
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    except ValueError:  # not the main thread (a threads-only LocalCluster): nothing to do
        pass
