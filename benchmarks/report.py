"""Benchmark: write the whole run folder of a depletion run (target: <= 5 s wall, <= 600 MB).

    python benchmarks/report.py [--plan testplans/ccbc_bus.yaml] [--synthetic] [--keep DIR]
                                [--data-files-in-report]

With the real pipeline it runs the plan as the main job does (``edtest.session.execute_plan``:
the depletion run to its SOC threshold on the simulated bench, about 5 M control steps x 20
channels for the CCBC bus), then, as the session does, starts the data files when the run has
ended (``edtest.report.folder.start_run_data_files``: signals.parquet and signals.mf4, in a
child process), computes the metrics and checks (with the comparison cycle without preview) and
times ``edtest.report.write_run_folder``; ``--data-files-in-report`` starts the data files
inside ``write_run_folder`` instead (as for a caller that hands no job in), ``--synthetic`` builds
a record of the same size from the CCBC trace instead of running. Prints the page count, the
time of each step (summary.json ``report.timing_s``) and when each data file was done (the
HTML and the PDF show their hashes, so they follow the last one), the render time (wall and
CPU, the data-file child's included), the time from the run's end to the complete folder, the
peak memory, the size of every file; the last line is one JSON object with ``render_wall_s``,
``after_run_wall_s`` and ``peak_rss_mb``.

Memory: ``peak_rss_mb`` is the process's peak resident set from the run's end to the complete
folder (the high-water mark is reset at the run's end, via ``/proc/self/clear_refs``); the
data-file child's own memory (what it added to the pages it shares with this process,
``child_added_mb``) comes on top: ``peak_total_mb`` is their sum (an upper bound: the two
peaks need not coincide). The real run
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
    """(run, setup, plan, folder) of the plan run as the main job runs it, streamed into
    its run folder under ``root`` (the record then reads its channels from there,
    edtest.table), without its metrics, checks and report."""
    from edtest import livefolder
    from edtest.plan import load_plan
    from edtest.run.stream import close_stream
    from edtest.session import BenchOptions, PlanRun, run_on_bench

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
    return run, setup, plan, folder


def _cpu_s() -> float:
    """CPU time of this process and of its reaped children (the data-file child), s."""
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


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
    parser.add_argument("--data-files-in-report", action="store_true",
                        help="start the data files in write_run_folder, not at the run's end")
    args = parser.parse_args(argv)

    from edtest.report import write_run_folder
    from edtest.report.folder import start_run_data_files
    from edtest.session import check_and_measure

    source = "synthetic"
    out_root = Path(args.keep) if args.keep else Path(tempfile.mkdtemp(prefix="edtest-bench-"))
    out_root.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    name, run = None, None
    if not args.synthetic:
        run, setup, plan, run_folder = real_run(Path(args.plan), out_root)
        record = run.record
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
        c_end, w_end = _cpu_s(), time.perf_counter()  # the run's end
        plan_path = plan.path if plan else None
        plan_text = plan.text if plan else "title: synthetic benchmark\n"
        job = None
        if run is not None:  # as the session: data files from the run's end, then metrics
            if not args.data_files_in_report:
                job = start_run_data_files(record, out_root / name, plan_path=plan_path,
                                           plan_text=plan_text)
            check_and_measure(run, setup)
            metrics, results = run.metrics, run.results
        measure_s = time.perf_counter() - w_end
        c0, w0 = time.process_time(), time.perf_counter()
        folder = write_run_folder(record, metrics, results, plan_path=plan_path,
                                  plan_text=plan_text, out_root=out_root, name=name,
                                  data_files=job)
        wall_s, cpu_s = time.perf_counter() - w0, time.process_time() - c0
        after_s, after_cpu_s = time.perf_counter() - w_end, _cpu_s() - c_end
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
        writer = summary["report"].get("data_files", {})
        print("steps (s): " + ", ".join(f"{k} {v:.2f}" for k, v in steps.items()))
        started = "the run's end" if job is not None else "the start of write_run_folder"
        print(f"data files: {writer.get('mode')}, started at {started}; " + ", ".join(
            f"{k} {v}" for k, v in writer.items() if k != "mode"))
        done = {k.removesuffix("_done"): v for k, v in writer.items() if k.endswith("_done")}
        after = steps.get("html", 0.0) + steps.get("pdf", 0.0)
        before = sum(steps.get(k, 0.0) for k in ("reduce", "figures", "interactive", "pdf_warm_up"))
        if done:  # the HTML and the PDF show the data files' hashes: they follow the last one
            print("data files done at (s after they started): " + ", ".join(
                f"{k} {v:.2f}" for k, v in done.items()) + f"; HTML and PDF {after:.2f} s; the "
                f"report's steps before them: {before:.2f} s")
        load = os.getloadavg()[0]
        print(f"metrics and checks (with the comparison cycle): {measure_s:.2f} s wall")
        print(f"write_run_folder: {wall_s:.2f} s wall, {cpu_s:.2f} s CPU (this process, all its "
              f"threads); target <= {TARGET_S:g} s wall; machine load average {load:.2f} "
              f"on {os.cpu_count()} cores")
        print(f"run end to complete folder: {after_s:.2f} s wall, {after_cpu_s:.2f} s CPU (with "
              f"the data-file child)")
        child_mb = float(writer.get("child_added_mb") or 0.0)
        print(f"memory: peak {peak:.0f} MB resident from the run's end to the complete folder "
              f"(at the run's end: {rss0:.0f} MB); the data-file child added {child_mb:.0f} MB; "
              f"together at most {peak + child_mb:.0f} MB; target <= {TARGET_MB:g} MB"
              + ("" if reset else " (peak not reset: whole-process peak)"))
        result = {
            "source": source, "n_steps": record.n_steps, "n_channels": int(record.data.shape[1]),
            "record_mb": round(record_mb, 1), "record_in_memory": in_memory,
            "pdf_pages": pages, "render_wall_s": round(wall_s, 3), "render_cpu_s": round(cpu_s, 3),
            "metrics_checks_wall_s": round(measure_s, 3), "after_run_wall_s": round(after_s, 3),
            "after_run_cpu_s": round(after_cpu_s, 3),
            "data_files_started": "run_end" if job is not None else "write_run_folder",
            "data_files": writer, "steps_s": steps, "peak_rss_mb": round(peak, 1),
            "rss_before_mb": round(rss0, 1), "report_added_mb": round(peak - rss0, 1),
            "child_added_mb": child_mb, "peak_total_mb": round(peak + child_mb, 1),
            "target_s": TARGET_S, "target_mb": TARGET_MB, "within_time_target": wall_s <= TARGET_S,
            "within_memory_target": peak + child_mb <= TARGET_MB, "loadavg_1min": round(load, 2),
            "sizes_bytes": sizes, "total_bytes": sum(sizes.values()),
        }
    finally:
        if not args.keep:
            shutil.rmtree(out_root, ignore_errors=True)
    print(json.dumps(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
