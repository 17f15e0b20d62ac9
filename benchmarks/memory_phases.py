"""Benchmark: the peak memory of each phase of the main job (run, metrics, checks, report).

    python benchmarks/memory_phases.py [--plan testplans/ccbc_bus.yaml]

Runs ``pytest --testplan PLAN --bench sim`` in this process (the README's main job), with the
session's phases (``edtest.session._phase``: metrics, the comparison cycle without preview,
checks, report) wrapped so that each resets the process's high-water mark on entry
(``/proc/self/clear_refs``, Linux) and reads it on exit (``VmHWM``). The run's own peak is the
high-water mark before the first phase: start-up, imports, the compiled kernels, the latency
identification and the cycles. ``benchmarks/memory.py`` gives the whole job's peak under
``/usr/bin/time -v``; this one says which phase sets it.

Prints one line per phase; the last line is one JSON object with ``<phase>_peak_mb``.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import sys
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[1]


def _status() -> tuple[float, float]:
    """(resident set, high-water mark) of this process, MB."""
    fields = dict(line.split(":", 1) for line in
                  Path("/proc/self/status").read_text().splitlines() if ":" in line)
    return int(fields["VmRSS"].split()[0]) / 1024.0, int(fields["VmHWM"].split()[0]) / 1024.0


def _reset_high_water_mark() -> None:
    Path("/proc/self/clear_refs").write_text("5")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--plan", default=str(REPO / "testplans" / "ccbc_bus.yaml"))
    args = parser.parse_args()

    import pytest

    import edtest.session as session

    peaks: dict[str, float] = {}
    original = session._phase

    @contextlib.contextmanager
    def measured(progress: Any, name: str, done: str | None = None) -> Iterator[None]:
        if not peaks:  # the first phase: what came before it is the run
            peaks["run"] = _status()[1]
        _reset_high_water_mark()
        t0 = time.perf_counter()
        with original(progress, name, done):
            yield
        rss, hwm = _status()
        key = name.split()[0] if name.startswith("comparison") else name
        peaks[key] = hwm
        print(f"[phase] {name}: peak {hwm:.0f} MB, {rss:.0f} MB at its end, "
              f"{time.perf_counter() - t0:.1f} s", file=sys.stderr)
        _reset_high_water_mark()

    session._phase = measured
    with tempfile.TemporaryDirectory() as out:
        code = pytest.main(["-q", "-p", "no:cacheprovider", "--testplan", args.plan,
                            "--bench", "sim", "--report-dir", out])
    print(f"pytest exit {int(code)}; peak MB per phase: "
          + ", ".join(f"{k} {v:.0f}" for k, v in peaks.items()))
    print(json.dumps({f"{k}_peak_mb": round(v, 1) for k, v in peaks.items()}
                     | {"pytest_exit": int(code)}))


if __name__ == "__main__":
    main()
