"""The fixed-step run loop: the cycle repeated in chunks on any bench, streamed into a recording.

``drive_cycles`` calls ``run_block(bench, ...)`` (edtest.run.block) once per chunk (``chunk_steps`` control steps, never
across a cycle's end) so that between chunks it can report progress and take Ctrl-C; each chunk
writes straight into a preallocated recording (grown, rarely, when the run outlasts the estimate
from the first cycle's SOC drop). Whatever stops the run, every recorded row is kept.

Two recordings, chosen when the run is built:

- :class:`StreamedRecording`, for a run that streams to its folder (every plan run with a report):
  only the chunk being driven is in memory; the sink copies it to the stream, and the record is
  read back from the folder afterwards (:mod:`edtest.table`). A 15-hour run costs one chunk.
- :class:`Recording`, for a run without a stream (``run_test`` in unit tests): every row in one
  float64 array, column-major (each channel contiguous), so that every later reader takes a
  channel as a view. A whole CCBC depletion (5.5 M steps of 10 ms) is 0.88 GB that way; float64
  keeps the time column exact (float32 would round 30 000 s to 2 ms).
"""

from __future__ import annotations

import math
import mmap
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from edtest.bench.base import Bench
from edtest.control.monitor import stop_message
from edtest.control.system import CP, CS, ControlSystem
from edtest.errors import BenchError
from edtest.params import Termination
from edtest.record import STOP_TEXT, StopCode, StopReason
from edtest.run.block import run_block
from edtest.signals import N_CHANNELS

#: Wall time a chunk may take before the loop stops lengthening chunks, s (fast benches only).
CHUNK_WALL_S = 0.25

#: progress(cycle_index, soc, elapsed_s, eta_s): called between chunks; eta_s may be NaN.
Progress = Callable[[int, float, float, float], None]


class LoopSink(Protocol):
    """Where the loop hands its rows as it goes (``edtest.run.recorder.StreamSink``)."""

    def rows(self, rows: np.ndarray) -> None:
        """Rows just recorded (a view; copy what you keep)."""

    def cycle_end(self, next_cycle: int, control: ControlSystem) -> None:
        """A cycle was driven to its end; ``next_cycle`` is the index of the next one."""

    def failure(self) -> str:
        """"" while the rows reach the disk, else what went wrong (a full disk)."""


def _alloc_rows(n_rows: int, *, populate_pages: bool = True) -> np.ndarray:
    """An uninitialised float64[n_rows, N_CHANNELS], column-major (Fortran order), its pages
    mapped up front where possible.

    On Linux an anonymous mapping with MAP_POPULATE maps all pages in one system call, about
    twice as fast on this machine as faulting them in one by one while the kernel writes rows.
    That call holds the interpreter (0.2 s for a depletion run's 850 MB, seconds under load), so
    it is only for the allocation before the run's first step; ``populate_pages=False`` gives
    lazily mapped pages, for growing the recording while a real-time bench is running.
    """
    n_bytes = n_rows * N_CHANNELS * np.dtype(np.float64).itemsize
    populate = getattr(mmap, "MAP_POPULATE", 0) if populate_pages else 0
    if populate and n_bytes >= 1 << 24:
        try:
            buf = mmap.mmap(-1, n_bytes, flags=mmap.MAP_PRIVATE | mmap.MAP_ANONYMOUS | populate)
            return np.frombuffer(buf, dtype=np.float64).reshape(N_CHANNELS, n_rows).T
        except (OSError, ValueError):
            pass
    return np.empty((n_rows, N_CHANNELS), dtype=np.float64, order="F")


class Recording:
    """Rows of a run in one growing column-major float64 array; chunks write into views of it."""

    def __init__(self, capacity: int) -> None:
        self._data = _alloc_rows(max(capacity, 1))
        self.n = 0

    @property
    def capacity(self) -> int:
        return int(self._data.shape[0])

    def ensure(self, capacity: int, *, populate_pages: bool = False) -> None:
        """Make room for at least ``capacity`` rows (one copy of the rows so far when it grows).

        Growing happens between two control steps of a running bench, so its pages are mapped
        lazily (see :func:`_alloc_rows`): the pause is the copy alone, milliseconds after the
        first cycle, not the mapping of the whole run. ``populate_pages=True`` is for a bench
        measured to run far faster than real time, where nobody waits on the next step.
        """
        if capacity > self.capacity:
            grown = _alloc_rows(capacity, populate_pages=populate_pages)
            grown[: self.n] = self._data[: self.n]
            self._data = grown

    def reserve(self, n: int) -> np.ndarray:
        """A view of the next ``n`` rows to write into."""
        if self.n + n > self.capacity:
            self.ensure(max(self.n + n, int(self.capacity * 1.5)))
        return self._data[self.n:self.n + n]

    def commit(self, n: int) -> None:
        """Count ``n`` rows of the last reservation as recorded."""
        self.n += n

    #: True: every recorded row is kept here (False: only the last chunk, see StreamedRecording).
    kept = True

    def data(self) -> np.ndarray:
        """The recorded rows (a view)."""
        return self._data[: self.n]

    def last(self, n: int) -> np.ndarray:
        """The last ``n`` recorded rows (a view)."""
        return self._data[self.n - n:self.n]


class StreamedRecording(Recording):
    """The rows of a run that streams to its folder: only the chunk being driven is in memory.

    Each chunk is written into the same buffer (grown to the longest chunk) and handed to the
    loop's sink, which copies it to the stream; ``n`` counts every row recorded. The run's
    record is read back from its folder afterwards (:func:`edtest.run.stream.unpack_recording`),
    so a 15-hour run costs the memory of one chunk (at most a cycle: 21 MB for CCBC), not 0.9 GB.
    """

    def __init__(self, chunk_rows: int, n_before: int = 0) -> None:
        super().__init__(chunk_rows)  # before the first step (see initial_recording)
        self.n = n_before
        self._first = 0  # rows of the buffer recorded but not reserved again

    @property
    def capacity(self) -> int:
        return self.n + int(self._data.shape[0]) - self._first

    def ensure(self, capacity: int, *, populate_pages: bool = False) -> None:
        """Nothing to grow: the buffer holds one chunk."""

    def reserve(self, n: int) -> np.ndarray:
        if n > self._data.shape[0]:
            self._data = _alloc_rows(n, populate_pages=False)
        self._first = 0
        return self._data[:n]

    def commit(self, n: int) -> None:
        self.n += n
        self._first += n

    kept = False

    def data(self) -> np.ndarray:
        """The last chunk's rows only (the others are in the stream)."""
        return self._data[: self._first]

    def last(self, n: int) -> np.ndarray:
        return self._data[self._first - n:self._first]


@dataclass
class LoopResult:
    """What the loop hands back to the runner."""

    data: np.ndarray | None  # None: the rows went to the stream only (StreamedRecording)
    stop: StopReason
    cycles_completed: int
    wall_s: float


def _interrupted(interrupt: KeyboardInterrupt, t_s: float) -> str:
    """The stop line of a run stopped by a signal: which one (SIGINT, SIGTERM, SIGHUP)."""
    name = getattr(interrupt, "name", "SIGINT")
    return f"interrupted by the operator ({name}) at t = {t_s:.2f} s"


def _eta_s(soc0: float, soc: float, elapsed_s: float, sim_s: float, done_cycles: float,
           term: Termination) -> float:
    """Wall time still needed, from the SOC rate and the cycle/time limits (NaN if unknown)."""
    if elapsed_s <= 0.0 or sim_s <= 0.0:
        return math.nan
    etas = []
    drop = soc0 - soc
    if drop > 0.0:
        etas.append(elapsed_s * (soc - term.soc_threshold) / drop)
    if term.max_time_s is not None:
        etas.append(elapsed_s * (term.max_time_s - sim_s) / sim_s)
    if term.max_cycles is not None and done_cycles > 0.0:
        etas.append(elapsed_s * (term.max_cycles - done_cycles) / done_cycles)
    return max(0.0, min(etas)) if etas else math.nan


def _size_for_rest(rec: Recording, n_cycle: int, cycles_done: int, soc0: float, soc: float,
                   term: Termination, *, populate_pages: bool = False) -> None:
    """Grow the recording, when needed, to what the SOC drop so far says the run still needs.

    The margin (15 % + 2 cycles) covers the later cycles' smaller drop (more regen once the pack
    is below the charge taper), so the array is normally sized once, after the first cycle.
    """
    drop_per_cycle = (soc0 - soc) / cycles_done
    if drop_per_cycle <= 0.0:
        return
    left = max((soc - term.soc_threshold) / drop_per_cycle, 0.0)
    if term.max_cycles is not None:
        left = min(left, term.max_cycles - cycles_done)
    if rec.n + int(math.ceil(left)) * n_cycle > rec.capacity:
        rec.ensure(rec.n + int(math.ceil(left * 1.15) + 2) * n_cycle, populate_pages=populate_pages)


def initial_recording(n_cycle: int, termination: Termination) -> Recording:
    """The recording of a run, sized for its first cycles (grown later from the SOC drop).

    Allocate it before the bench's first exchange: mapping the pages holds the process for a
    while, which a real-time bench must not see between two control steps.
    """
    guess = termination.max_cycles if termination.max_cycles is not None else 2
    return Recording(n_cycle * max(1, min(guess, 50)))


def drive_cycles(bench: Bench, control: ControlSystem, cycle_block: np.ndarray, lookahead: int,
                 termination: Termination, *, chunk_steps: int,
                 progress: Progress | None = None,
                 recording: Recording | None = None, sink: LoopSink | None = None,
                 first_cycle: int = 0) -> LoopResult:
    """Repeat one cycle's demand block on ``bench`` until a stop.

    Parameters
    ----------
    bench
        The bench; ``control.meas`` must hold its newest measurement.
    control
        The control system (its state carries SOC, step count and the stop it reports).
    cycle_block
        Demand rows of one cycle, float64[n_cycle, N_DEMAND] (one row per control step).
    lookahead
        Rows of look-ahead the controller needs past a chunk's last step (taken from the start of
        the next repetition).
    termination
        The test's ends; every stop rule (limits, SOC threshold, time, cycle count) is decided
        in the control step by :func:`edtest.control.monitor.stop_rule`; this loop sets the
        step at which the cycle count is driven.
    chunk_steps
        Control steps per ``run_block`` call at least; on a bench faster than real time the
        chunks grow (up to a whole cycle) while one takes less than ``CHUNK_WALL_S`` of wall time,
        so that progress and Ctrl-C stay responsive without a call per few milliseconds.
    progress
        Called between chunks as ``progress(cycle_index, soc, elapsed_s, eta_s)``.
    recording
        Where the rows go (see :func:`initial_recording`); a new one when not given. A resumed
        run's recording holds the rows up to ``first_cycle`` already.
    sink
        Also given every row as it is recorded, and told of each cycle's end (the stream to the
        run folder, :mod:`edtest.run.recorder`).
    first_cycle
        Index of the first cycle to drive (a resumed run: the cycle after the last completed).
    """
    n_cycle = int(cycle_block.shape[0])
    reps = 1 + (lookahead + n_cycle - 1) // n_cycle
    ext = np.ascontiguousarray(np.concatenate([cycle_block] * (reps + 1))[: n_cycle + lookahead])
    dt = float(control.model.p[CP.DT_S])
    soc0 = control.soc
    rec = recording if recording is not None else initial_recording(n_cycle, termination)
    t0 = time.perf_counter()
    step0 = control.step
    n0 = streamed = rec.n
    cycle = first_cycle
    code = 0
    k0 = 0
    chunk = max(1, chunk_steps)
    stop_value = stop_limit = 0.0
    message = ""
    # the cycle count is one of the stop rules the control step decides (control.monitor.stop_rule)
    control.state[CS.CYCLES_END_STEP] = (math.inf if termination.max_cycles is None else
                                         step0 + (termination.max_cycles - first_cycle) * n_cycle)
    try:
        while code == 0:
            control.cycle_index = cycle
            k0 = 0
            while k0 < n_cycle and code == 0:
                n = min(chunk, n_cycle - k0)
                out = rec.reserve(n)
                before = control.step
                t_chunk = time.perf_counter()
                try:
                    steps, code = run_block(bench, ext[k0:], n, control, out)
                except KeyboardInterrupt as interrupt:
                    steps, code = control.step - before, int(StopCode.INTERRUPTED)
                    message = _interrupted(interrupt, max(control.step - 1, 0) * dt)
                except BenchError as error:
                    steps, code = control.step - before, int(StopCode.ERROR)
                    message = f"{STOP_TEXT[StopCode.ERROR]}: {error}"
                except Exception as error:  # noqa: BLE001 - any bug: keep the rows, stop safely
                    steps, code = control.step - before, int(StopCode.ERROR)
                    message = f"{STOP_TEXT[StopCode.ERROR]}: {type(error).__name__}: {error}"
                rec.commit(steps)
                if sink is not None:
                    sink.rows(out[:steps])
                    streamed = rec.n
                    failure = "" if rec.kept else sink.failure()
                    if failure and code == 0:  # the rows are nowhere else: stop, safely
                        code = int(StopCode.ERROR)
                        message = (f"{STOP_TEXT[StopCode.ERROR]}: the recording to disk failed "
                                   f"({failure}) at t = {control.time_s:.2f} s; the rows up to "
                                   "the failure are kept")
                k0 += steps
                wall_per_step = (time.perf_counter() - t_chunk) / max(steps, 1)
                if wall_per_step * chunk < CHUNK_WALL_S:  # a fast bench: longer chunks
                    chunk = min(n_cycle, max(chunk, int(CHUNK_WALL_S / max(wall_per_step, 1e-9))))
                if progress is not None and (code == 0 or StopCode(code).completed):
                    elapsed = time.perf_counter() - t0
                    done = cycle + k0 / n_cycle
                    progress(cycle, control.soc, elapsed,
                             _eta_s(soc0, control.soc, elapsed, control.time_s, done, termination))
            if code != 0:
                stop_value = float(control.state[CS.STOP_VALUE])
                stop_limit = float(control.state[CS.STOP_LIMIT])
                break
            cycle += 1
            if sink is not None:
                sink.cycle_end(cycle, control)
            faster_than_real_time = wall_per_step < 0.1 * dt  # measured: the bench waits on no one
            _size_for_rest(rec, n_cycle, cycle - first_cycle, soc0, control.soc, termination,
                           populate_pages=faster_than_real_time)
    except KeyboardInterrupt as interrupt:
        code = int(StopCode.INTERRUPTED)
        written = min(n0 + control.step - step0, rec.capacity)  # every row written counted a step
        if written > rec.n:
            rec.commit(written - rec.n)
        message = _interrupted(interrupt, max(control.step - 1, 0) * dt)
        if sink is not None and rec.n > streamed:
            sink.rows(rec.last(rec.n - streamed))
    stop_time = max(control.step - 1, 0) * dt
    if int(control.state[CS.STOP_CODE]) == code and code != 0 and not message:
        message = stop_message(code, stop_value, stop_limit, stop_time)
    elif not message:
        message = f"{STOP_TEXT[StopCode(code)]} at t = {stop_time:.2f} s"
    stop = StopReason(StopCode(code), message, stop_time, cycle)
    completed = cycle + 1 if k0 >= n_cycle else cycle
    return LoopResult(rec.data() if rec.kept else None, stop, completed,
                      time.perf_counter() - t0)
