"""Benchmark: peak memory and run-folder size of the main job, the comparison and the test suite.

    python benchmarks/memory.py [--suite] [--keep DIR]

Each job runs in its own process under ``/usr/bin/time -v``, as a user types it. Two figures:
its "Maximum resident set size" (the largest process of the job's tree: what ``time`` reports)
and the peak of the tree's summed proportional set size (PSS, sampled every 50 ms from
``/proc/<pid>/smaps_rollup``): the memory the whole job holds, a forked child included (the
data-file writer, ``edtest/report/datajob.py``; a page shared by two processes counts half for
each, so the sum counts it once). The targets are read against the larger of the two.

- ``main``: ``pytest --testplan testplans/ccbc_bus.yaml --bench sim`` (the README's main job: the
  CCBC depletion run on the realistic simulated bench, its report with the PDF);
- ``comparison``: ``pytest --testplan testplans/compare_eds.yaml --bench sim`` (three drive
  systems, each its own run folder);
- ``suite`` (with ``--suite``, about 10 minutes): ``pytest`` (the README's test command).

Targets (issue 11): main <= 600 MB and its folder <= 150 MB, comparison <= 1 GB, suite <= 2 GB.
Prints one line per job; the last line is one JSON object with ``<job>_peak_rss_mb``,
``<job>_peak_tree_pss_mb``, ``<job>_wall_s`` and, for the runs, ``<job>_folder_mb`` (every file
of its run folders).
"""

from __future__ import annotations

import argparse
import json
import re
import shutil
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
TIME = "/usr/bin/time"


def timed(cmd: list[str], cwd: Path) -> tuple[float, float, int, float]:
    """(peak RSS MB, wall s, exit code, peak summed PSS of the process tree MB) of ``cmd`` under
    ``/usr/bin/time -v``."""
    proc = subprocess.Popen([TIME, "-v", *cmd], cwd=cwd, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    sampler = TreeSampler(proc.pid)
    sampler.start()
    _, stderr = proc.communicate()
    sampler.stop.set()
    sampler.join()
    rss = re.search(r"Maximum resident set size \(kbytes\): (\d+)", stderr)
    wall = re.search(r"Elapsed \(wall clock\) time \(h:mm:ss or m:ss\): ([\d:.]+)", stderr)
    if rss is None or wall is None:
        sys.exit(f"{TIME} gave no figures for {' '.join(cmd)}:\n{stderr[-2000:]}")
    parts = [float(p) for p in wall.group(1).split(":")]
    seconds = sum(p * 60.0 ** i for i, p in enumerate(reversed(parts)))
    return int(rss.group(1)) / 1024.0, seconds, proc.returncode, sampler.peak_kb / 1024.0


class TreeSampler(threading.Thread):
    """Samples the summed PSS of a process and all its descendants every ``every_s``."""

    def __init__(self, root: int, every_s: float = 0.05) -> None:
        super().__init__(daemon=True)
        self.root, self.every_s = root, every_s
        self.stop = threading.Event()
        self.peak_kb = 0

    def run(self) -> None:
        while not self.stop.is_set():
            self.peak_kb = max(self.peak_kb, sum(_pss_kb(p) for p in _tree(self.root)))
            time.sleep(self.every_s)


def _tree(root: int) -> list[int]:
    """``root`` and its descendants (Linux /proc)."""
    children: dict[int, list[int]] = {}
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                ppid = int((entry / "stat").read_text().rsplit(")", 1)[1].split()[1])
            except (OSError, IndexError, ValueError):
                continue
            children.setdefault(ppid, []).append(int(entry.name))
    out, todo = [], [root]
    while todo:
        pid = todo.pop()
        out.append(pid)
        todo.extend(children.get(pid, []))
    return out


def _pss_kb(pid: int) -> int:
    try:
        for line in Path(f"/proc/{pid}/smaps_rollup").read_text().splitlines():
            if line.startswith("Pss:"):
                return int(line.split()[1])
    except (OSError, ValueError):
        pass
    return 0


def folder_mb(root: Path) -> tuple[float, dict[str, float]]:
    """Total size of every file under ``root``, MB, and the size of each data file kind."""
    total, kinds = 0, {}
    for path in root.rglob("*"):
        if path.is_file():
            size = path.stat().st_size
            total += size
            if path.suffix in (".parquet", ".mf4", ".pdf", ".html"):
                kinds[path.suffix] = kinds.get(path.suffix, 0.0) + size / 1e6
    return total / 1e6, kinds


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--suite", action="store_true", help="also the whole test suite (~10 min)")
    parser.add_argument("--keep", type=Path, help="keep the run folders here")
    args = parser.parse_args(argv)
    if not Path(TIME).is_file():
        sys.exit(f"{TIME} is missing (Debian: apt-get install time)")
    tmp = Path(tempfile.mkdtemp(prefix="edtest-memory-"))
    jobs = {
        "main": [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
                 "--testplan", "testplans/ccbc_bus.yaml", "--bench", "sim"],
        "comparison": [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
                       "--testplan", "testplans/compare_eds.yaml", "--bench", "sim"],
    }
    if args.suite:
        jobs["suite"] = [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider"]
    out: dict[str, float] = {}
    try:
        for name, cmd in jobs.items():
            report_dir = tmp / name
            extra = ["--report-dir", str(report_dir)] if name != "suite" else []
            rss_mb, wall_s, code, pss_mb = timed(cmd + extra, REPO)
            out[f"{name}_peak_rss_mb"] = round(rss_mb, 1)
            out[f"{name}_peak_tree_pss_mb"] = round(pss_mb, 1)
            out[f"{name}_wall_s"] = round(wall_s, 1)
            line = (f"{name}: peak RSS {rss_mb:.0f} MB (largest process), peak PSS of the "
                    f"process tree {pss_mb:.0f} MB, {wall_s:.1f} s wall, exit {code}")
            if name != "suite":
                size, kinds = folder_mb(report_dir)
                out[f"{name}_folder_mb"] = round(size, 1)
                line += f", folder {size:.0f} MB (" + ", ".join(
                    f"{k[1:]} {v:.0f}" for k, v in sorted(kinds.items())) + ")"
            print(line, flush=True)
        if args.keep:
            shutil.copytree(tmp, args.keep, dirs_exist_ok=True)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
