"""Every scalar metric of a run record, as one flat ``dict[str, Metric]``.

``compute_metrics(record)`` is what the checks, the pytest summary and the report read. Keys are
stable snake_case names that end in their unit. A figure that cannot be computed (an empty or
early-stopped record, a run without regeneration, ...) is NaN and its description says why; it
never raises. The module that defines each figure is named in brackets.

==================================  ==========  ==================================================
key                                 unit        definition
==================================  ==========  ==================================================
duration_s                          s           recorded duration, n_steps * dt_s
speed_rms_kmh                       km/h        RMS of meas_speed_kmh - demand_speed_kmh [tracking]
speed_max_error_kmh                 km/h        max abs(meas_speed_kmh - demand_speed_kmh)
speed_mean_error_kmh                km/h        mean of meas - demand (positive = faster)
band_share_pct                      %           time inside the band, +/-2 km/h, +/-1 s [tracking]
band_excursions                     1           number of excursions out of the band
band_longest_excursion_s            s           longest excursion (0 when none)
band_time_outside_s                 s           total time outside the band
torque_rms_nm                       N*m         RMS of meas_torque_nm - demand_torque_nm
torque_max_error_nm                 N*m         max abs(meas_torque_nm - demand_torque_nm)
dc_energy_out_kwh                   kWh         integral of max(0, U*I) dt [energy]
dc_energy_in_kwh                    kWh         integral of max(0, -U*I) dt (regenerated)
dc_energy_net_kwh                   kWh         out - in
brake_energy_kwh                    kWh         friction-brake energy of the vehicle model
distance_km                         km          distance at the measured speed
trace_distance_km                   km          distance of the cycle trace over the driven time
consumption_kwh_per_100km           kWh/100 km  DC side: net DC energy / trace distance * 100
regen_share_pct                     %           energy back in / energy out * 100
weighted_consumption_kwh_per_100km  kWh/100 km  DC side, sum of w_i * EC_i [segments] (2)
cycles_completed                    1           whole cycles driven (the record's count)
soc_initial                         1           SOC at the first sample
soc_final                           1           SOC at the last sample
soc_drop_per_cycle_pct              %           mean SOC drop per whole cycle, percentage points
range_km                            km          distance to the SOC threshold; extrapolated
                                                linearly in SOC when the run stopped before it
cycles_to_threshold                 1           (SOC_0 - threshold) / mean SOC drop per cycle
peak_winding_temp_c                 degC        highest winding temperature [limits]
peak_inverter_temp_c                degC        highest inverter temperature
peak_discharge_current_a            A           highest DC discharge current
peak_charge_current_a               A           highest DC charge current (magnitude)
min_dc_voltage_v                    V           lowest DC-link voltage
max_dc_voltage_v                    V           highest DC-link voltage
peak_dc_power_kw                    kW          highest DC power out
peak_regen_power_kw                 kW          highest DC power back in (magnitude)
peak_mech_power_kw                  kW          highest motor shaft power (motoring)
max_speed_rpm                       rpm         highest measured motor speed
max_torque_nm                       N*m         highest measured motor torque
min_torque_nm                       N*m         lowest measured motor torque
j2951_er_pct                        %           SAE J2951 energy rating [j2951]
j2951_dr_pct                        %           SAE J2951 distance rating
j2951_eer_pct                       %           SAE J2951 energy-economy rating
j2951_ascr_pct                      %           SAE J2951 absolute-speed-change rating
j2951_iwr_pct                       %           SAE J2951 inertial-work rating
j2951_rmsse_kmh                     km/h        SAE J2951 RMS speed error (10 Hz, smoothed)
torque_fluctuation_rms_nm           N*m         RMS torque ripple where the command is steady
                                                [dynamics]
torque_fluctuation_pp_nm            N*m         peak-to-peak of that ripple
demand_unfulfilled_s                s           time the EDS did not deliver the demand [fulfilment]
demand_unfulfilled_pct              %           that time's share of the run
demand_unfulfilled_energy_pct       %           share of the demanded energy in those samples
identified_speed_latency_s          s           speed-path latency identified before the run
                                                (control.latency: identify) [run.identify]
identified_torque_latency_s         s           torque-path latency identified before the run
torque_t10_ms                       ms          torque step: command step to 10 % (1)
torque_t90_ms                       ms          torque step: command step to 90 % (1)
torque_rise_ms                      ms          torque step: t90 - t10 (1)
eds_torque_t90_ms                   ms          the EDS's own t90, the bench's dead time taken out
                                                ((t90 - t10) ln 10 / ln 9) (1)
torque_dead_time_ms                 ms          the dead time before the EDS responds (1)
torque_overshoot_pct                %           torque step: overshoot, % of the step (1)
==================================  ==========  ==================================================

(1) only when the record has a torque step (``record.extras["torque_step"]``).
(2) only when ``segments`` and ``segment_weights`` are given (C-WTVC, GB/T 27840).

Efficiency in an operating region needs the plan's regions: call
:func:`edtest.metrics.efficiency.region_efficiency_of` for each.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

from edtest.metrics._arrays import Columns
from edtest.metrics.band import BAND_KMH, WINDOW_S, speed_band
from edtest.metrics.dynamics import torque_fluctuation_of, torque_step_response
from edtest.metrics.energy import (
    brake_energy_kwh,
    consumption_kwh_per_100km,
    dc_energy,
    distance_km,
    range_to_threshold,
    soc_per_cycle,
)
from edtest.metrics.fulfilment import fulfilment_of
from edtest.metrics.j2951 import j2951_of
from edtest.metrics.limits import peaks
from edtest.metrics.metric import Metric
from edtest.metrics.segments import weighted_consumption
from edtest.metrics.tracking import tracking_error
from edtest.record import RunRecord
from edtest.signals import (
    COL_CMD_TORQUE_NM,
    COL_CYCLE_INDEX,
    COL_CYCLE_TIME_S,
    COL_DC_CURRENT_A,
    COL_DC_POWER_W,
    COL_DC_VOLTAGE_V,
    COL_DEMAND_BRAKE_POWER_W,
    COL_DEMAND_SPEED_KMH,
    COL_DEMAND_SPEED_RPM,
    COL_DEMAND_TORQUE_NM,
    COL_INVERTER_TEMP_C,
    COL_MEAS_SPEED_KMH,
    COL_MEAS_SPEED_RPM,
    COL_MEAS_TORQUE_NM,
    COL_SOC,
    COL_STATUS_BITS,
    COL_TIME_S,
    COL_WINDING_TEMP_C,
)

#: Every channel compute_metrics reads (gathered in one pass).
USED_COLUMNS = (
    COL_TIME_S, COL_CYCLE_INDEX, COL_CYCLE_TIME_S, COL_DEMAND_SPEED_KMH, COL_DEMAND_TORQUE_NM,
    COL_DEMAND_BRAKE_POWER_W, COL_CMD_TORQUE_NM, COL_MEAS_SPEED_RPM, COL_MEAS_SPEED_KMH,
    COL_MEAS_TORQUE_NM, COL_DC_VOLTAGE_V, COL_DC_CURRENT_A, COL_DC_POWER_W, COL_SOC,
    COL_WINDING_TEMP_C, COL_INVERTER_TEMP_C, COL_DEMAND_SPEED_RPM, COL_STATUS_BITS,
)


def _put(
    out: dict[str, Metric], key: str, value: float, unit: str, description: str, why: str = ""
) -> None:
    """Store one metric; a NaN value carries the reason in its description."""
    value = float(value)
    if math.isnan(value):
        description = f"{description} (not available: {why or 'not defined for this record'})"
    out[key] = Metric(value, unit, description)


def compute_metrics(
    record: RunRecord,
    *,
    band_kmh: float = BAND_KMH,
    window_s: float = WINDOW_S,
    segments: Sequence[Any] | None = None,
    segment_weights: Mapping[str, float] | None = None,
) -> dict[str, Metric]:
    """Every scalar metric of a record (keys and definitions in the module docstring).

    Parameters
    ----------
    record
        A finished or early-stopped run (any number of rows, including none).
    band_kmh, window_s
        Tolerance band for ``band_*``: speed (km/h) and time (s) tolerance.
    segments, segment_weights
        Cycle segments ``(name, start_s, end_s)`` and name -> weight; when both are given,
        ``weighted_consumption_kwh_per_100km`` is added (see :mod:`edtest.metrics.segments`).

    Returns
    -------
    dict[str, Metric]
        Key -> metric, in the order of the module docstring table.
    """
    cols = Columns(record, USED_COLUMNS)  # one pass over the record
    m: dict[str, Metric] = {}
    _put(m, "duration_s", record.duration_s, "s", "recorded duration")
    _tracking(m, record, cols, band_kmh, window_s)
    _energy(m, record, cols, segments, segment_weights)
    _limits(m, record, cols)
    _drive_quality(m, record, cols)
    _dynamics(m, record, cols)
    _fulfilment(m, record, cols)
    _identification(m, record)
    return m


def _empty(record: RunRecord, channels: tuple[str, ...] | None = None) -> str:
    """Why a record's metrics may be NaN: no samples, or a quantity among ``channels`` (None:
    any) the bench never sent (``extras["unmeasured"]``)."""
    if record.n_steps == 0:
        return "no samples recorded"
    unmeasured = record.extras.get("unmeasured") or {}
    never = [f"{name} (no {' or '.join(msgs)} frame received)" for name, msgs in unmeasured.items()
             if channels is None or name in channels]
    return f"the bench never sent {', '.join(never)}" if never else ""


def _tracking(
    m: dict[str, Metric], record: RunRecord, cols: Columns, band_kmh: float, window_s: float
) -> None:
    why = _empty(record)
    speed = tracking_error(cols[COL_MEAS_SPEED_KMH], cols[COL_DEMAND_SPEED_KMH])
    _put(m, "speed_rms_kmh", speed.rms, "km/h", "RMS vehicle speed error, measured - trace", why)
    _put(m, "speed_max_error_kmh", speed.max_abs, "km/h", "largest |measured - trace| speed", why)
    _put(m, "speed_mean_error_kmh", speed.mean, "km/h", "mean speed error, measured - trace", why)
    band = speed_band(record, band_kmh, window_s, cols)  # a block of rows at a time
    tol = f"+/-{band_kmh:g} km/h, +/-{window_s:g} s"
    _put(m, "band_share_pct", band.share_pct, "%", f"time inside the tolerance band ({tol})", why)
    _put(m, "band_excursions", band.count, "1", f"excursions out of the band ({tol})")
    _put(m, "band_longest_excursion_s", band.longest_s, "s", f"longest excursion ({tol})")
    _put(m, "band_time_outside_s", band.time_outside_s, "s", f"time outside the band ({tol})")
    torque = tracking_error(cols[COL_MEAS_TORQUE_NM], cols[COL_DEMAND_TORQUE_NM])
    _put(m, "torque_rms_nm", torque.rms, "N*m", "RMS motor torque error, measured - demand", why)
    _put(m, "torque_max_error_nm", torque.max_abs, "N*m", "largest |measured - demand| torque", why)


def _energy(
    m: dict[str, Metric],
    record: RunRecord,
    cols: Columns,
    segments: Sequence[Any] | None,
    segment_weights: Mapping[str, float] | None,
) -> None:
    why, dt = _empty(record), record.dt_s
    dc = dc_energy(cols[COL_DC_POWER_W], dt)  # a channel at a time (a streamed run's record)
    dist = distance_km(cols[COL_MEAS_SPEED_KMH], dt)
    trace_dist = distance_km(cols[COL_DEMAND_SPEED_KMH], dt)
    _put(m, "dc_energy_out_kwh", dc.out_kwh, "kWh",
         "DC energy out of the battery, integral of max(0, U*I)")
    _put(m, "dc_energy_in_kwh", dc.in_kwh, "kWh",
         "DC energy back in (regeneration), integral of max(0, -U*I)")
    _put(m, "dc_energy_net_kwh", dc.net_kwh, "kWh", "net DC energy, out - in")
    _put(m, "brake_energy_kwh", brake_energy_kwh(record, cols), "kWh",
         "friction-brake energy of the vehicle model")
    _put(m, "distance_km", dist, "km", "distance driven at the measured speed")
    _put(m, "trace_distance_km", trace_dist, "km",
         "distance of the cycle trace over the driven time")
    _put(m, "consumption_kwh_per_100km", consumption_kwh_per_100km(dc.net_kwh, trace_dist),
         "kWh/100 km", "energy consumption, DC side: net DC energy / cycle-trace distance of "
         "the driven time * 100", why or "the trace covered no distance")
    _put(m, "regen_share_pct", dc.regen_share_pct, "%",
         "regenerated share: DC energy back in / out", why or "no DC energy went out")
    if segments is not None and segment_weights is not None:
        wc = weighted_consumption(cols[COL_CYCLE_TIME_S], cols[COL_DC_POWER_W],
                                  cols[COL_DEMAND_SPEED_KMH], dt, segments, segment_weights)
        parts = ", ".join(f"{s.weight:g} {s.name}" for s in wc.segments)
        _put(m, "weighted_consumption_kwh_per_100km", wc.value_kwh_per_100km, "kWh/100 km",
             f"segment-weighted consumption, DC side: sum of w_i * EC_i ({parts})", wc.reason)
    _put(m, "cycles_completed", record.cycles_completed, "1", "whole cycles driven")

    soc = soc_per_cycle(cols[COL_SOC], cols[COL_CYCLE_INDEX], record.cycles_completed)
    threshold = record.setup.termination.soc_threshold
    rng = range_to_threshold(dist, soc, threshold, record.stop.code)
    _put(m, "soc_initial", soc.soc_start, "1", "SOC at the first sample", why)
    _put(m, "soc_final", soc.soc_final, "1", "SOC at the last sample", why)
    _put(m, "soc_drop_per_cycle_pct", soc.mean_drop_pct, "%",
         "mean SOC drop per whole cycle, percentage points", soc.reason)
    how = "driven to" if rng.reached else "extrapolated in SOC to"
    _put(m, "range_km", rng.range_km, "km", f"distance {how} SOC {threshold:g}", rng.reason)
    _put(m, "cycles_to_threshold", rng.cycles_to_threshold, "1",
         f"(SOC_0 - {threshold:g}) / mean SOC drop per cycle", rng.reason)


def _limits(m: dict[str, Metric], record: RunRecord, cols: Columns) -> None:
    p = peaks(record, cols)
    temp_w, temp_i, current, voltage = ("winding_temp_c",), ("inverter_temp_c",), \
        ("dc_current_a",), ("dc_voltage_v",)
    shaft, speed, torque = ("meas_torque_nm", "meas_speed_rpm"), ("meas_speed_rpm",), \
        ("meas_torque_nm",)
    for key, value, unit, text, channels in (
        ("peak_winding_temp_c", p.winding_temp_c, "degC", "highest winding temperature", temp_w),
        ("peak_inverter_temp_c", p.inverter_temp_c, "degC", "highest inverter temperature",
         temp_i),
        ("peak_discharge_current_a", p.discharge_current_a, "A", "highest DC discharge current",
         current),
        ("peak_charge_current_a", p.charge_current_a, "A", "highest DC charge current", current),
        ("min_dc_voltage_v", p.min_dc_voltage_v, "V", "lowest DC-link voltage", voltage),
        ("max_dc_voltage_v", p.max_dc_voltage_v, "V", "highest DC-link voltage", voltage),
        ("peak_dc_power_kw", p.discharge_power_kw, "kW", "highest DC power out", current + voltage),
        ("peak_regen_power_kw", p.regen_power_kw, "kW", "highest DC power back in",
         current + voltage),
        ("peak_mech_power_kw", p.mech_power_kw, "kW", "highest motor shaft power", shaft),
        ("max_speed_rpm", p.max_speed_rpm, "rpm", "highest measured motor speed", speed),
        ("max_torque_nm", p.max_torque_nm, "N*m", "highest measured motor torque", torque),
        ("min_torque_nm", p.min_torque_nm, "N*m", "lowest measured motor torque", torque),
    ):
        _put(m, key, value, unit, text, _empty(record, channels))


def _drive_quality(m: dict[str, Metric], record: RunRecord, cols: Columns) -> None:
    jr = j2951_of(record, cols)  # a speed channel at a time
    for key, value, text in (
        ("j2951_er_pct", jr.er_pct, "energy rating ER"),
        ("j2951_dr_pct", jr.dr_pct, "distance rating DR"),
        ("j2951_eer_pct", jr.eer_pct, "energy economy rating EER"),
        ("j2951_ascr_pct", jr.ascr_pct, "absolute speed change rating ASCR"),
        ("j2951_iwr_pct", jr.iwr_pct, "inertial work rating IWR"),
    ):
        _put(m, key, value, "%", f"SAE J2951 {text}", jr.reason)
    _put(m, "j2951_rmsse_kmh", jr.rmsse_kmh, "km/h",
         "SAE J2951 RMS speed error (10 Hz, smoothed)", jr.reason)


def _dynamics(m: dict[str, Metric], record: RunRecord, cols: Columns) -> None:
    fl = torque_fluctuation_of(record, cols)  # a block of rows at a time
    _put(m, "torque_fluctuation_rms_nm", fl.rms_nm, "N*m",
         "RMS torque ripple around a 0.5 s moving mean where the command is steady", fl.reason)
    _put(m, "torque_fluctuation_pp_nm", fl.peak_to_peak_nm, "N*m",
         "peak-to-peak torque ripple where the command is steady", fl.reason)
    step = torque_step_response(record)
    if step is None:
        return
    label = "torque step"
    if not math.isnan(step.from_nm):
        label += f" {step.from_nm:g} -> {step.to_nm:g} N*m"
    _put(m, "torque_t10_ms", step.t10_ms, "ms", f"{label}: command step to 10 %", step.reason)
    _put(m, "torque_t90_ms", step.t90_ms, "ms", f"{label}: command step to 90 %", step.reason)
    _put(m, "torque_rise_ms", step.rise_ms, "ms", f"{label}: rise time t90 - t10", step.reason)
    _put(m, "eds_torque_t90_ms", step.eds_t90_ms, "ms", f"{label}: the EDS's own t90, the "
         "bench's dead time taken out ((t90 - t10) ln 10 / ln 9)", step.reason)
    _put(m, "torque_dead_time_ms", step.dead_time_ms, "ms", f"{label}: dead time before the EDS "
         "responds (t90 - EDS t90)", step.reason)
    _put(m, "torque_overshoot_pct", step.overshoot_pct, "%", f"{label}: overshoot", step.reason)


def _fulfilment(m: dict[str, Metric], record: RunRecord, cols: Columns) -> None:
    f = fulfilment_of(record)
    _put(m, "demand_unfulfilled_s", f.unfulfilled_s, "s",
         "time the EDS did not deliver the demanded torque (limits, lasting deviation)", f.reason)
    _put(m, "demand_unfulfilled_pct", f.unfulfilled_pct, "%",
         "share of the run with an unfulfilled torque demand", f.reason)
    _put(m, "demand_unfulfilled_energy_pct", f.energy_pct, "%",
         "share of the demanded mechanical energy in unfulfilled samples", f.reason)


def _identification(m: dict[str, Metric], record: RunRecord) -> None:
    ident = record.extras.get("latency_identification")
    if not ident:
        return
    for path in ("speed", "torque"):
        fit = ident[path]
        _put(m, f"identified_{path}_latency_s", fit["latency_s"], "s",
             f"{path}-path latency identified before the run (controller 'none' over "
             f"{ident['excitation_s']:g} s of the cycle)")
        _put(m, f"identified_{path}_latency_uncertainty_s", fit["uncertainty_s"], "s",
             f"standard error of the identified {path}-path latency", "too few moving segments")
