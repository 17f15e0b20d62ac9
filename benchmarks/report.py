"""Benchmark: write the whole run folder of a depletion run (target: <= 5 s wall, <= 600 MB).

    python benchmarks/report.py [--plan testplans/ccbc_bus.yaml] [--synthetic] [--keep DIR]

With the real pipeline it runs the plan as the main job does (``edtest.session.execute_plan``:
the depletion run to its SOC threshold on the simulated bench, about 5 M control steps x 20
channels for the CCBC bus, the comparison cycle without preview, metrics, checks) and times
``edtest.report.write_run_folder`` on that record; ``--synthetic`` builds a record of the same
size from the CCBC trace instead. Prints the page count, the time of each step (summary.json
``report.timing_s``) and when each data file was done (the HTML and the PDF show their hashes,
so they follow the last one), the render time (wall and CPU), the peak memory, the size of
every file; the last line is one JSON object with ``render_wall_s`` and ``peak_rss_mb``.

Memory: ``peak_rss_mb`` is the process's peak resident set while ``write_run_folder`` runs
(the high-water mark is reset just before it, via ``/proc/self/clear_refs``). The real run
streams into its run folder as the main job's does, so its record is on disk (edtest.table)
and the report goes into that folder; a ``--synthetic`` record is in memory (0.88 GB);
``report_added_mb`` is that peak minus the resident set before the call: what writing the
folder itself costs.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
TARGET_S = 5.0  # write_run_folder of the depletion run, wall, this machine
TARGET_MB = 600.0  # peak resident memory


def real_run(plan_path: Path, root: Path):
    """(record, metrics, results, plan) of the plan run as the main job runs it, streamed into
    its run folder under ``root`` (the record then reads its channels from there,
    edtest.table), without the report."""
    from edtest import livefolder
    from edtest.plan import load_plan
    from edtest.run.stream import close_stream
    from edtest.session import BenchOptions, PlanRun, check_and_measure, run_on_bench

    plan = load_plan(plan_path)
    bench = BenchOptions("sim")
    folder, stream = livefolder.start(plan, None, bench, root)
    setup = plan.to_setup(None)
    run = PlanRun(plan, None, bench)
    try:
        run.record = run_on_bench(bench, setup, meta=plan.meta(None), progress=None,
                                  stream=stream)
    finally:
        close_stream(stream)
    check_and_measure(run, setup)
    return run.record, run.metrics, run.results, plan, folder


def _rss_mb() -> tuple[float, float]:
    """(current, peak) resident set of this process, MB (Linux /proc)."""
    status = Path("/proc/self/status").read_text()
    kb = {line.split(":")[0]: float(line.split()[1]) for line in status.splitlines()
          if line.startswith(("VmRSS", "VmHWM"))}
    return kb["VmRSS"] / 1024.0, kb["VmHWM"] / 1024.0


def _reset_peak() -> bool:
    """Reset the peak resident set to the current one (Linux); False if not possible."""
    try:
        Path("/proc/self/clear_refs").write_text("5")
        return True
    except OSError:
        return False


def synthetic_run(n_cycles: int):
    """A synthetic depletion-size record (tests/report/report_synth.py) and its figures."""
    sys.path.insert(0, str(REPO / "tests" / "report"))
    from report_synth import synthetic_metrics, synthetic_record, synthetic_results

    return synthetic_record(n_cycles, 0.01), synthetic_metrics(), synthetic_results(), None


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--plan", default=str(REPO / "testplans" / "ccbc_bus.yaml"))
    parser.add_argument("--synthetic", action="store_true", help="do not use the real runner")
    parser.add_argument("--cycles", type=int, default=39, help="synthetic cycles (default 39)")
    parser.add_argument("--keep", default=None, help="write the folder here and keep it")
    args = parser.parse_args(argv)

    from edtest.report import write_run_folder

    source = "synthetic"
    out_root = Path(args.keep) if args.keep else Path(tempfile.mkdtemp(prefix="edtest-bench-"))
    out_root.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    name = None
    if not args.synthetic:
        record, metrics, results, plan, run_folder = real_run(Path(args.plan), out_root)
        name = run_folder.name  # the report goes into the run's own folder, as the main job's
        source = f"real run of {Path(args.plan).name} on the simulated bench, streamed"
    else:
        record, metrics, results, plan = synthetic_run(args.cycles)
    prep_s = time.perf_counter() - t0
    in_memory = isinstance(record.data, np.ndarray)
    record_mb = record.n_steps * record.data.shape[1] * 8 / 1e6
    print(f"record: {source}: {record.n_steps} steps x {record.data.shape[1]} channels "
          f"({record_mb:.0f} MB as float64, {'in memory' if in_memory else 'on disk'}), "
          f"{record.cycles_completed} cycles, stop: {record.stop.message} "
          f"(prepared in {prep_s:.1f} s)")

    try:
        reset = _reset_peak()
        rss0, _ = _rss_mb()
        c0, w0 = time.process_time(), time.perf_counter()
        folder = write_run_folder(
            record, metrics, results, plan_path=plan.path if plan else None,
            plan_text=plan.text if plan else "title: synthetic benchmark\n", out_root=out_root,
            name=name)
        wall_s, cpu_s = time.perf_counter() - w0, time.process_time() - c0
        _, peak = _rss_mb()
        summary = json.loads((folder / "summary.json").read_text(encoding="utf-8"))
        pages = summary["report"]["pdf_pages"]
        sizes = {p.relative_to(folder).as_posix(): p.stat().st_size
                 for p in sorted(folder.rglob("*")) if p.is_file()}
        print(f"folder: {folder}")
        for name, size in sizes.items():
            print(f"  {name:32s} {size / 1e6:10.3f} MB")
        print(f"report.pdf: {pages} pages (A4)")
        steps = summary["report"].get("timing_s", {})
        print("steps (s): " + ", ".join(f"{k} {v:.2f}" for k, v in steps.items()))
        done = {k.removesuffix("_done"): v for k, v in steps.items() if k.endswith("_done")}
        after = steps.get("html", 0.0) + steps.get("pdf", 0.0)
        before = sum(steps.get(k, 0.0) for k in ("reduce", "figures", "interactive", "pdf_warm_up"))
        if done:  # the HTML and the PDF show the data files' hashes: they follow the last one
            print("data files done at (s): " + ", ".join(f"{k} {v:.2f}" for k, v in done.items())
                  + f"; then HTML and PDF {after:.2f} s; the report's steps before: {before:.2f} s")
        load = os.getloadavg()[0]
        print(f"write_run_folder: {wall_s:.2f} s wall, {cpu_s:.2f} s CPU (all threads); "
              f"target <= {TARGET_S:g} s wall; machine load average {load:.2f} on "
              f"{os.cpu_count()} cores")
        print(f"memory: peak {peak:.0f} MB resident during write_run_folder (before: {rss0:.0f} MB"
              f" holding the record); added by writing the folder: {peak - rss0:.0f} MB; target "
              f"<= {TARGET_MB:g} MB" + ("" if reset else " (peak not reset: whole-process peak)"))
        result = {
            "source": source, "n_steps": record.n_steps, "n_channels": int(record.data.shape[1]),
            "record_mb": round(record_mb, 1), "record_in_memory": in_memory,
            "pdf_pages": pages, "render_wall_s": round(wall_s, 3), "render_cpu_s": round(cpu_s, 3),
            "steps_s": steps, "peak_rss_mb": round(peak, 1), "rss_before_mb": round(rss0, 1),
            "report_added_mb": round(peak - rss0, 1), "target_s": TARGET_S,
            "target_mb": TARGET_MB, "within_time_target": wall_s <= TARGET_S,
            "within_memory_target": peak <= TARGET_MB, "loadavg_1min": round(load, 2),
            "sizes_bytes": sizes, "total_bytes": sum(sizes.values()),
            "data_files_done_s": {k.removesuffix("_done"): v for k, v in steps.items()
                                  if k.endswith("_done")},
        }
    finally:
        if not args.keep:
            shutil.rmtree(out_root, ignore_errors=True)
    print(json.dumps(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
