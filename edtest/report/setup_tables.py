"""The set-up tables: vehicle (the paper's Table 1 form), regen rule, EDS, battery, dynamometer,
controller with its latency estimates against the plant's delays, limits and termination.

Each table is a list of rows ``{"parameter", "symbol", "value", "unit"}``; values stay numbers
(the template formats them), symbols are trusted markup written here (never plan text).
"""

from __future__ import annotations

import math
from typing import Any

from markupsafe import Markup

from edtest.constants import J_PER_KWH, J_PER_WH, MS_PER_S, PCT_PER_UNIT, W_PER_KW
from edtest.params import TestSetup
from edtest.report.effmap import map_display_name

Row = dict[str, Any]


def _row(parameter: str, symbol: str, value: Any, unit: str, note: str | Markup = "") -> Row:
    return {"parameter": parameter, "symbol": Markup(symbol), "value": value, "unit": unit,
            "note": note}


def _kwh(wh: float) -> float:
    return wh * J_PER_WH / J_PER_KWH


def _ms(s: float | None) -> float | None:
    return None if s is None else s * MS_PER_S


def vehicle_table(setup: TestSetup) -> list[Row]:
    """The vehicle parameters in the form of the paper's Table 1, then the values it leaves out."""
    v = setup.vehicle
    rows = [
        _row("Curb mass", "m<sub>a</sub>", v.curb_mass_kg, "kg"),
        _row("Payload mass", "m<sub>z</sub>", v.payload_kg, "kg"),
        _row("Total mass", "m = m<sub>a</sub> + m<sub>z</sub>", v.mass_kg, "kg"),
        _row("Transmission ratio", "i<sub>0</sub>", v.final_drive_ratio, "1"),
        _row("Tire rolling radius", "r", v.wheel_radius_m, "m"),
        _row("Aerodynamic drag coefficient", "C<sub>D</sub>", v.drag_coefficient, "1"),
        _row("Frontal area", "A", v.frontal_area_m2, "m²"),
        _row("Rolling resistance coefficient", "f", v.rolling_resistance, "1"),
        _row("Battery capacity", "E<sub>a</sub>", _kwh(setup.battery.capacity_wh), "kWh"),
        _row("Transmission efficiency", "η<sub>T</sub>", v.driveline_efficiency, "1",
             "not in the paper's Table 1"),
        _row("Rotational mass conversion factor", "δ", v.rotating_mass_factor, "1",
             "not in the paper's Table 1"),
        _row("Gravitational acceleration", "g", v.gravity_mps2, "m/s²"),
    ]
    grade = v.grade
    if len(grade.grade_rad) <= 1:
        alpha = grade.grade_rad[0] if grade.grade_rad else 0.0
        rows.append(_row("Road slope angle", "α", alpha, "rad",
                         "level road" if alpha == 0.0 else f"{math.tan(alpha) * 100:.2f} % grade"))
    else:
        lo, hi = min(grade.grade_rad), max(grade.grade_rad)
        rows.append(_row("Road slope angle", "α(s)", f"profile, {len(grade.grade_rad)} points, "
                         f"{lo:.4g} to {hi:.4g}", "rad",
                         f"over {grade.distance_m[-1]:.0f} m of travel"))
    if v.coastdown is not None:
        c = v.coastdown
        note = Markup("replaces f and C<sub>D</sub>·A")
        rows += [
            _row("Coastdown coefficient", "F<sub>0</sub>", c.f0_n, "N", note),
            _row("Coastdown coefficient", "F<sub>1</sub>", c.f1_n_per_kmh, "N/(km/h)", note),
            _row("Coastdown coefficient", "F<sub>2</sub>", c.f2_n_per_kmh2, "N/(km/h)²", note),
        ]
    return rows


def regen_table(setup: TestSetup) -> list[Row]:
    """The cycle-to-demand conversion rule the run used."""
    c = setup.conversion
    if c.regen_rule == "paper":
        rows = [_row("Regeneration rule", "", "paper", "",
                     Markup("T<sub>t</sub> = −T<sub>k</sub> whenever V<sub>t+1</sub> &lt; "
                            "V<sub>t</sub> (every deceleration regenerates)")),
                _row("Preset regenerative torque", "T<sub>k</sub>", c.regen_torque_nm, "N*m")]
    else:
        rows = [_row("Regeneration rule", "", "physical", "",
                     Markup("torque follows the sign of the road-load force; negative torque = "
                            "F·r·η<sub>T</sub>/i<sub>0</sub> within the regen envelope, the rest "
                            "to the friction brakes"))]
        fade = getattr(c, "regen_fade_speed_kmh", None)
        if fade is not None:
            rows.append(_row("Regen fade-out speed", "", fade, "km/h",
                             "regen limit falls linearly to 0 below this speed"))
    return rows


def map_note(eds: Any) -> str:
    """Where the EDS's map comes from: the characterisation run that measured it, if one did."""
    from edtest.characterise.mapfile import provenance_text
    from edtest.plant.eds import resolve_map_path

    return provenance_text(resolve_map_path(eds.efficiency_map_file)) or (
        "shipped with edtest (path inside the package)"
        if map_display_name(eds).startswith("edtest/") else "the plan's map file")


def eds_table(setup: TestSetup) -> list[Row]:
    """The EDS under test: envelope, mass, response, efficiency map, loss and thermal model."""
    e = setup.eds
    return [
        _row("Name", "", e.name, ""),
        _row("Peak torque", "T<sub>max</sub>", e.max_torque_nm, "N*m"),
        _row("Peak power", "P<sub>max</sub>", e.max_power_w / W_PER_KW, "kW"),
        _row("Maximum speed", "N<sub>max</sub>", e.max_speed_rpm, "rpm"),
        _row("Peak regenerative torque", "", e.max_regen_torque_nm, "N*m"),
        _row("Peak regenerative power", "", e.max_regen_power_w / W_PER_KW, "kW"),
        _row("Mass", "", e.mass_kg, "kg"),
        _row("Torque density (peak torque / mass)", "", e.max_torque_nm / e.mass_kg, "N*m/kg"),
        _row("Rotor inertia", "J", e.rotor_inertia_kgm2, "kg*m2"),
        _row("Torque step response time (model)", "t<sub>90</sub>", _ms(e.torque_t90_s), "ms"),
        _row("Efficiency map file", "η(N, T)", map_display_name(e), "", map_note(e)),
        _row("Torque constant", "k<sub>T</sub>", e.torque_constant_nm_per_a, "N*m/A"),
        _row("Winding resistance per phase", "R", e.winding_resistance_ohm, "Ω"),
        _row("Winding heat capacity", "", e.winding_heat_capacity_j_per_k, "J/K"),
        _row("Winding thermal resistance to coolant", "", e.winding_thermal_resistance_k_per_w,
             "K/W"),
        _row("Inverter heat capacity", "", e.inverter_heat_capacity_j_per_k, "J/K"),
        _row("Inverter thermal resistance to coolant", "", e.inverter_thermal_resistance_k_per_w,
             "K/W"),
        _row("Share of losses in the inverter", "", e.inverter_loss_share * PCT_PER_UNIT, "%"),
        _row("Coolant temperature", "", e.coolant_temp_c, "degC"),
        _row("Initial temperature", "", e.initial_temp_c, "degC"),
    ]


def battery_table(setup: TestSetup) -> list[Row]:
    """The traction battery the battery simulator emulates."""
    b = setup.battery
    return [
        _row("Energy capacity", "E<sub>a</sub>", _kwh(b.capacity_wh), "kWh"),
        _row("Open-circuit voltage at SOC 0 … 100 %", "OCV",
             f"{min(b.ocv_v):.1f} … {max(b.ocv_v):.1f}", "V", "table below"),
        _row("Internal resistance", "R", b.resistance_ohm, "Ω", "U = OCV − I·R"),
        _row("Maximum discharge current", "I<sub>max</sub>", b.max_discharge_current_a, "A"),
        _row("Maximum charge current", "", b.max_charge_current_a, "A"),
        _row("Initial SOC", "SOC<sub>0</sub>", b.initial_soc * PCT_PER_UNIT, "%"),
        _row("SOC basis", "", b.soc_basis, "", SOC_BASIS_TEXT.get(b.soc_basis, "")),
        _row("Voltage window", "", f"{b.min_voltage_v:.0f} … {b.max_voltage_v:.0f}", "V"),
    ]


#: What each SOC basis counts (``battery.soc_basis``; edtest.plant.battery.soc_step_basis).
SOC_BASIS_TEXT = {
    "terminal": Markup("SOC −= U·I·dt / E<sub>a</sub>: terminal energy (the paper)"),
    "internal": Markup("SOC −= OCV·I·dt / E<sub>a</sub>: cell energy, the I²R loss counts"),
    "coulomb": Markup("SOC −= I·dt / Q, Q = E<sub>a</sub> / mean OCV: charge, as a BMS counts"),
}


def ocv_rows(setup: TestSetup) -> list[tuple[float, float]]:
    """OCV(SOC) table as (SOC %, V) pairs."""
    b = setup.battery
    return [(s * PCT_PER_UNIT, v) for s, v in zip(b.ocv_soc, b.ocv_v, strict=False)]


def dyno_table(setup: TestSetup) -> list[Row]:
    """The dynamometer system (frequency converter + dynamometer + reduction gearbox)."""
    d = setup.dyno
    return [
        _row("Gearbox ratio (dyno / motor speed)", "", d.gearbox_ratio, "1"),
        _row("Gearbox efficiency", "", d.gearbox_efficiency, "1"),
        _row("Inertia at the motor shaft", "J<sub>dyn</sub>", d.inertia_kgm2, "kg*m2"),
        _row("Speed-loop bandwidth", "f<sub>bw</sub>", d.speed_bandwidth_hz, "Hz"),
        _row("Maximum torque at the motor shaft", "", d.max_torque_nm, "N*m"),
        _row("Maximum speed", "", d.max_speed_rpm, "rpm"),
    ]


def controller_table(setup: TestSetup) -> list[Row]:
    """The controller used and its settings."""
    c = setup.control
    text = ("preview: demand averaged over the next control step, taken ahead by the estimated "
            "loop latency, corrected with the measured speed and torque"
            if c.mode == "preview" else "none: the demand of the current instant, no look-ahead")
    return [
        _row("Controller", "", c.mode, "", text),
        _row("Control step", "Δt", _ms(c.dt_s), "ms"),
        _row("Speed feedback gain", "", c.speed_feedback_gain, "1"),
        _row("Torque feedback gain", "", c.torque_feedback_gain, "1"),
    ]


def latency_rows(setup: TestSetup) -> list[dict[str, Any]]:
    """Controller latency estimates against the plant's true delays, per path, ms.

    The plant's transport delay is command + measurement delay (plus 0..jitter on each path);
    the response is the dynamometer speed loop's time constant 1/(2π f_bw) for speed and the
    EDS torque t90 for torque.
    """
    c, d = setup.control, setup.delays
    transport_ms = (d.command_delay_s + d.measurement_delay_s) * MS_PER_S
    jitter_ms = 2.0 * d.jitter_s * MS_PER_S
    bw = setup.dyno.speed_bandwidth_hz
    speed_tau_ms = MS_PER_S / (2.0 * math.pi * bw) if bw > 0 else math.nan
    return [
        {"path": "speed (dynamometer)", "estimate_ms": c.speed_latency_s * MS_PER_S,
         "transport_ms": transport_ms, "jitter_ms": jitter_ms, "response_ms": speed_tau_ms,
         "response": Markup("speed-loop time constant 1/(2π f<sub>bw</sub>)")},
        {"path": "torque (motor controller)", "estimate_ms": c.torque_latency_s * MS_PER_S,
         "transport_ms": transport_ms, "jitter_ms": jitter_ms,
         "response_ms": setup.eds.torque_t90_s * MS_PER_S, "response": "EDS torque t90"},
    ]


def delay_table(setup: TestSetup) -> list[Row]:
    """The plant's delay settings themselves."""
    d = setup.delays
    return [
        _row("Command delay", "", _ms(d.command_delay_s), "ms", "computation + CAN + converter"),
        _row("Measurement delay", "", _ms(d.measurement_delay_s), "ms", "filters + feedback"),
        _row("Jitter (uniform, each path)", "", _ms(d.jitter_s), "ms", f"seed {d.seed}"),
    ]


def limits_table(setup: TestSetup) -> list[Row]:
    """The limit monitor's limits and the termination rule."""
    lim, term = setup.limits, setup.termination
    rows = [
        _row("SOC threshold (test ends at or below)", "", term.soc_threshold * PCT_PER_UNIT, "%"),
        _row("Maximum number of cycles", "", term.max_cycles if term.max_cycles else "none", ""),
        _row("Maximum test time", "", term.max_time_s if term.max_time_s else "none",
             "s" if term.max_time_s else ""),
        _row("Over-speed limit", "", lim.max_speed_rpm, "rpm"),
        _row("Over-torque limit", "", lim.max_torque_nm, "N*m"),
        _row("Over-current limit", "", lim.max_current_a, "A"),
        _row("DC under-voltage limit", "", lim.min_voltage_v, "V"),
        _row("Winding temperature limit", "", lim.max_winding_temp_c, "degC"),
        _row("Inverter temperature limit", "", lim.max_inverter_temp_c, "degC"),
        _row("Feedback timeout", "", _ms(lim.feedback_timeout_s), "ms"),
    ]
    if setup.torque_step is not None:
        s = setup.torque_step
        rows += [
            _row("Torque step: speed", "", s.speed_rpm, "rpm"),
            _row("Torque step: from → to", "", f"{s.from_torque_nm:g} → {s.to_torque_nm:g}",
                 "N*m"),
            _row("Torque step: hold", "", s.hold_s, "s"),
        ]
    return rows
