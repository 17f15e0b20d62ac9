"""Latency identification: how late the bench shows a command, measured from its own response.

The excitation is the plan's own driving cycle, driven without preview (controller ``none``)
for ``identify_s`` seconds (``edtest.run.identify``): real accelerations, cruising, braking and
standstill, at the operating points the test will use, on any bench (sim, virtual, CAN), with
no extra hardware and nothing the bench does not already do.

Fit (the same for the speed and the torque path): with the commands u_k and the measurements
y_k of each control step (the measurement read at the start of step k), find the delay D that
minimises the residual of

    y_k = a u(t_k - D) + b

(u linearly interpolated between steps; gain a and offset b fitted for each D by least squares,
so a static gain error or an offset does not bias D). D is searched on a grid of dt / 20 from 0
to ``max_delay_s`` and refined by a parabola through the three best points. A command held
for a step (zero-order hold) appears on average dt / 2 later than its sample, and the preview
controller's window mean already takes that half-step into account (``edtest.control.preview``),
so the latency it needs is L = D - dt / 2.

For a first-order actuator behind a pure delay this is, for the slow content of a driving cycle,
the delay plus the time constant (what ``implied_latency_s`` gives for the ideal plant; a test
checks that). For the realistic plant it is whatever the dyno's PI loop, the shaft, the encoder's
gate and the filters add up to, the number nobody knows to the millisecond.

Uncertainty: the record is cut into ``segments`` equal parts; D is fitted in each part that moves
(the command's spread above 2 % of its full range). The reported uncertainty is the standard error
of the mean of those estimates, std / sqrt(n), together with the grid resolution (dt / 20 / sqrt 12)
in quadrature; fewer than three moving parts make it NaN (the excitation was too poor to say).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

GRID_PER_STEP = 20
SEGMENTS = 8
MIN_SPREAD = 0.02


@dataclass(frozen=True)
class LatencyFit:
    """One path's identified latency.

    Attributes
    ----------
    latency_s
        L = D - dt/2, the latency estimate the preview controller takes, s.
    uncertainty_s
        Standard error of L (segment spread and grid resolution), s; NaN when it cannot be said.
    delay_s
        D, the fitted delay of the measurement behind the sampled command, s.
    gain, offset
        Fitted a and b (measurement = a * delayed command + b).
    residual_rms
        RMS of the fit's residual at D (unit of the signal).
    segment_delays_s
        D fitted in each moving segment, s.
    grid_s, grid_rms
        The delays searched and the residual RMS at each (for the report's figure).
    """

    latency_s: float
    uncertainty_s: float
    delay_s: float
    gain: float
    offset: float
    residual_rms: float
    segment_delays_s: tuple[float, ...] = ()
    grid_s: tuple[float, ...] = field(default=(), repr=False)
    grid_rms: tuple[float, ...] = field(default=(), repr=False)


def _dot(a: np.ndarray, b: np.ndarray) -> float:
    """a . b without BLAS: its threads, spinning on a loaded 2-core host, cost 25x the sum."""
    return float(np.einsum("i,i->", a, b))


def _residuals(u: np.ndarray, y: np.ndarray, n_delays: int, keep: np.ndarray
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Residual RMS, gain and offset of the least-squares fit at each grid delay (rows ``keep``).

    The samples are uniform in time and the grid is ``GRID_PER_STEP`` points per step, so the
    command delayed by D = (q + f) dt, linearly interpolated, is
    ``u[k - q] + f (u[k - q - 1] - u[k - q])`` (held at ``u[0]`` before the first sample, as
    ``np.interp`` holds it): one pair of shifted copies per whole step q, and the sums of the
    fit are quadratic in f, so all fractions of that step come from five dot products.
    """
    rms = np.full(n_delays, np.inf)
    gains = np.zeros(n_delays)
    offs = np.zeros(n_delays)
    y = y[keep]
    if y.size < 2:
        return rms, gains, offs
    ym = y.mean()
    yc = y - ym
    syy = _dot(yc, yc)
    k = np.flatnonzero(keep)
    for q in range(0, (n_delays - 1) // GRID_PER_STEP + 1):
        m = np.arange(q * GRID_PER_STEP, min((q + 1) * GRID_PER_STEP, n_delays))
        f = (m - q * GRID_PER_STEP) / GRID_PER_STEP
        a_now = u[np.maximum(k - q, 0)]
        step = u[np.maximum(k - q - 1, 0)] - a_now
        a_mean, s_mean = a_now.mean(), step.mean()
        ac, sc = a_now - a_mean, step - s_mean
        # the delayed command ud = a_now + f step; its centred sums are quadratic in f
        var = _dot(ac, ac) + 2.0 * f * _dot(ac, sc) + f * f * _dot(sc, sc)
        cov = _dot(ac, yc) + f * _dot(sc, yc)
        ok = var > 0.0
        a = np.where(ok, cov / np.where(ok, var, 1.0), 0.0)
        rss = np.maximum(syy - a * cov, 0.0)  # sum of (yc - a du)^2 at the least-squares a
        rms[m] = np.sqrt(rss / y.size)
        gains[m], offs[m] = a, ym - a * (a_mean + f * s_mean)
    return rms, gains, offs


def _refine(delays: np.ndarray, rms: np.ndarray) -> tuple[float, int]:
    """The delay at the parabola's vertex through the best grid point and its neighbours."""
    j = int(np.argmin(rms))
    if 0 < j < delays.size - 1:
        r0, r1, r2 = rms[j - 1], rms[j], rms[j + 1]
        den = r0 - 2.0 * r1 + r2
        if den > 0.0:
            step = delays[1] - delays[0]
            return float(delays[j] + 0.5 * step * (r0 - r2) / den), j
    return float(delays[j]), j


def fit_delay(time_s: np.ndarray, command: np.ndarray, measured: np.ndarray, dt_s: float,
              max_delay_s: float = 0.4, segments: int = SEGMENTS,
              valid: np.ndarray | None = None) -> LatencyFit:
    """Identify the delay of ``measured`` behind ``command`` (see the module's docstring).

    Parameters
    ----------
    time_s
        Sample times, s: uniform, step ``dt_s`` (the fit shifts by whole and fractional steps).
    command, measured
        The command sent at each step and the measurement read at its start (same unit).
    dt_s
        Control step, s.
    max_delay_s
        Largest delay searched, s.
    segments
        Parts the record is cut into for the uncertainty.
    valid
        Rows the fit may use (e.g. no limit active: a battery that refuses regen at full charge
        is not a delay); all rows when None.
    """
    t = np.asarray(time_s, dtype=np.float64)
    u = np.asarray(command, dtype=np.float64)
    y = np.asarray(measured, dtype=np.float64)
    step = dt_s / GRID_PER_STEP
    delays = np.arange(0.0, max_delay_s + 0.5 * step, step)
    keep = np.ones(t.size, dtype=bool) if valid is None else np.asarray(valid, dtype=bool)
    rms, gains, offs = _residuals(u, y, delays.size, keep)
    d, j = _refine(delays, rms)
    full = float(np.ptp(u)) if u.size else 0.0
    seg_d: list[float] = []
    n = t.size // segments
    for s in range(segments):
        sl = slice(s * n, (s + 1) * n)
        if n < 10 or full <= 0.0 or float(np.std(u[sl])) < MIN_SPREAD * full:
            continue
        r, _, _ = _residuals(u[sl], y[sl], delays.size, keep[sl])
        seg_d.append(_refine(delays, r)[0])
    resolution = step / math.sqrt(12.0)
    if len(seg_d) >= 3:
        sem = float(np.std(seg_d, ddof=1)) / math.sqrt(len(seg_d))
        unc = math.hypot(sem, resolution)
    else:
        unc = math.nan
    return LatencyFit(latency_s=max(d - 0.5 * dt_s, 0.0), uncertainty_s=unc, delay_s=d,
                      gain=float(gains[j]), offset=float(offs[j]), residual_rms=float(rms[j]),
                      segment_delays_s=tuple(seg_d), grid_s=tuple(delays.tolist()),
                      grid_rms=tuple(rms.tolist()))


def yaml_lines(speed: LatencyFit, torque: LatencyFit) -> list[str]:
    """The plan lines to paste (``control:`` keys), with the identification as a comment."""
    def line(key: str, fit: LatencyFit) -> str:
        unc = "n/a" if math.isnan(fit.uncertainty_s) else f"{fit.uncertainty_s * 1e3:.1f}"
        return (f"  {key}: {fit.latency_s:.4f}   # identified: {fit.latency_s * 1e3:.1f} "
                f"+/- {unc} ms (1 sigma), fit residual {fit.residual_rms:.3g}")
    return ["control:", line("speed_latency_s", speed), line("torque_latency_s", torque)]
