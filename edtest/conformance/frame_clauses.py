"""The frame clauses (F1-F5 of ``docs/can.md``): what each feedback message looks like on the bus."""

from __future__ import annotations

import itertools
import math

import numpy as np

from edtest.conformance.judging import Judge


def judge_frames(j: Judge) -> None:
    """F1-F5 for each feedback message: identifier and length, period and jitter, sent without
    commands, checksum, alive counter."""
    sp = j.spec
    listen = j.frames("listen")
    for codec in j.profile.feedback:
        mine = [f for f in j.trace.frames if f.codec is codec]
        heard = sum(1 for f in listen if f.codec is codec)
        j.add(
            "F3",
            "sent from power-up without any command",
            codec.name,
            heard > 0,
            f"{heard} frames in the first {sp.listen_s:g} s",
            ">= 1 frame",
        )
        wrong = [f for f in j.trace.frames if f.codec is None and f.arbitration_id == codec.frame_id]
        bad_len = [f for f in mine if f.dlc != codec.message.length]
        j.add(
            "F1",
            "identifier type and length as in the DBC",
            codec.name,
            not wrong and not bad_len,
            f"{len(wrong)} frames with the other identifier type, {len(bad_len)} of another length",
            f"{'29' if codec.is_extended_id else '11'}-bit, {codec.message.length} bytes, every frame",
        )
        stamped = [f for f in mine if f.stamp_s > 0]
        timed = stamped or mine  # the frames the gaps are taken between
        stamps = np.array([f.stamp_s for f in stamped] or [f.t_s for f in mine])
        gaps = np.diff(stamps) if stamps.size > 2 else np.array([math.nan])
        cycle = codec.cycle_time_s
        p99, mx = float(np.percentile(gaps, 99)), float(np.max(gaps))
        # the period is the send rate: an interval above the max-gap limit is a dropout, judged
        # by the jitter clause (and not judged when the host itself stalled), not a slow rate
        longest = sp.period_max_factor * cycle
        regular = gaps[gaps <= longest]
        mean = float(np.mean(regular)) if regular.size else math.nan
        dropouts = int(gaps.size - regular.size)
        j.add(
            "F2",
            "period",
            codec.name,
            abs(mean - cycle) <= sp.period_mean_tol * cycle,
            f"mean {mean * 1e3:.2f} ms over {regular.size} intervals"
            + (f" ({dropouts} longer than {longest * 1e3:g} ms: the jitter clause's)" if dropouts
               else ""),
            f"{cycle * 1e3:g} ms ± {sp.period_mean_tol * 100:g} %",
        )
        host = j.trace.host_lateness_p99_s()
        judged = host <= sp.host_lateness_p99_s
        why = "" if judged else f" (host overloaded: the tester itself woke up {host * 1e3:.1f} ms late, p99)"
        p99_ok = p99 <= sp.period_p99_factor * cycle
        stall = _host_stall(j, timed, gaps, sp.period_max_factor * cycle, cycle)
        if judged and p99_ok and stall is not None:  # every dropout fell in a stall of the host
            judged = False
            why = (f" (host overloaded: {stall[1]} woke up {stall[0] * 1e3:.0f} ms late within each gap "
                   "above the limit, and the devices run on this host)")
        j.add(
            "F2",
            "jitter",
            codec.name,
            p99_ok and mx <= sp.period_max_factor * cycle,
            f"p99 {p99 * 1e3:.1f} ms, max {mx * 1e3:.1f} ms" + why,
            f"p99 <= {sp.period_p99_factor * cycle * 1e3:g} ms, max <= {sp.period_max_factor * cycle * 1e3:g} ms",
            judged,
        )
        if codec.checksum_signal is not None:
            bad = [f for f in mine if f.decoded is not None and f.decoded.checksum_ok is False]
            example = f" (first: {bad[0].data.hex(' ')})" if bad else ""
            j.add(
                "F5",
                f"checksum {codec.checksum_algorithm}",
                codec.name,
                not bad,
                f"{len(bad)} bad of {len(mine)}{example}",
                "0 bad",
            )
        if codec.alive_signal is not None:
            counters = [f.decoded.counter for f in mine if f.decoded is not None and f.decoded.counter is not None]
            bad_steps = sum(1 for a, b in itertools.pairwise(counters) if b != (a + 1) % codec.alive_modulo)
            j.add(
                "F4",
                f"alive counter +1 modulo {codec.alive_modulo}",
                codec.name,
                bad_steps == 0 and bool(counters),
                f"{bad_steps} steps other than +1 in {len(counters)} frames",
                "0",
            )


def _host_stall(j: Judge, timed: list, gaps: np.ndarray, limit_s: float,
                cycle_s: float) -> tuple[float, str] | None:
    """For devices on the tester's host: the longest stall of a thread of this host (s, and
    whose) if each gap between the frames ``timed`` longer than ``limit_s`` holds a late wake-up
    of the tester or of the devices' own thread of at least half its excess over a period (the
    host did not run them), else None (also when the devices are elsewhere: their frames'
    timing is theirs, whatever the tester's host did)."""
    if not j.trace.devices_on_host or len(timed) != gaps.size + 1:
        return None
    over = np.flatnonzero(gaps > limit_s)
    if over.size == 0:
        return None
    stalls = []
    for i in over:
        stall = j.trace.stall_within(timed[i].t_s, timed[i + 1].t_s)
        if stall[0] < 0.5 * (gaps[i] - cycle_s):
            return None
        stalls.append(stall)
    return max(stalls)
