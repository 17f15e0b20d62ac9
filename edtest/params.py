"""Plain parameter records, SI units, that the stages consume.

The plan (``edtest.plan``) validates YAML and builds these; every stage below it (cycles,
vehicle, control, bench, plant, run, metrics) takes only these plain, frozen dataclasses and never
sees YAML or pydantic. Field names carry their units.

The defaults are the reference 12 m city bus of the paper's Table 1 (masses, i0, r, C_D, A, f,
200 kWh) with the values Table 1 leaves out chosen for a typical 12 m battery-electric city bus;
each such choice names its source in a comment. The shipped plans restate every value explicitly.
Tests and benchmarks may rely on the defaults; a plan never does silently.

The realistic bench plant's parameters are :mod:`edtest.params_plant`; :func:`~edtest.plankey.plan_key`
declares a field that is also a plan key.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

from edtest.constants import G_STANDARD_MPS2
from edtest.params_plant import BenchPlantParams
from edtest.plankey import plan_key

RegenRule = Literal["paper", "physical"]
ControllerMode = Literal["preview", "none"]


@dataclass(frozen=True)
class GradeProfile:
    """Road grade over travelled distance, linear between points.

    Attributes
    ----------
    distance_m
        Increasing distances from the cycle start, m.
    grade_rad
        Road slope angle alpha at those distances, rad (positive uphill).
    """

    distance_m: tuple[float, ...] = (0.0,)
    grade_rad: tuple[float, ...] = (0.0,)


@dataclass(frozen=True)
class Coastdown:
    """Road-load coefficients from a coastdown test: F = F0 + F1*V + F2*V^2, V in km/h, F in N."""

    f0_n: float
    f1_n_per_kmh: float
    f2_n_per_kmh2: float


@dataclass(frozen=True)
class VehicleParams:
    """Longitudinal vehicle model (paper eq. for F and Table 1)."""

    name: str = "12 m city bus (paper Table 1)"
    curb_mass_kg: float = 12_000.0  # Table 1
    payload_kg: float = 5_000.0  # Table 1
    final_drive_ratio: float = 6.5  # Table 1, i0
    wheel_radius_m: float = 0.5  # Table 1, r
    drag_coefficient: float = 0.65  # Table 1, C_D
    frontal_area_m2: float = 7.5  # Table 1, A
    rolling_resistance: float = 0.008  # Table 1, f
    # eta_T: single-reduction axle + propshaft, 0.92-0.95 typical for e-buses (Ehsani et al.,
    # "Modern Electric, Hybrid Electric and Fuel Cell Vehicles", 3rd ed., ch. 2).
    driveline_efficiency: float = 0.93
    # delta: rotating-mass factor 1.04-1.1 for a direct-drive bus (Gillespie, "Fundamentals of
    # Vehicle Dynamics", 1992, sec. 2; Wong, "Theory of Ground Vehicles").
    rotating_mass_factor: float = 1.05
    gravity_mps2: float = G_STANDARD_MPS2
    grade: GradeProfile = field(default_factory=GradeProfile)
    coastdown: Coastdown | None = None  # replaces f and C_D*A when set

    @property
    def mass_kg(self) -> float:
        """Total mass m = curb + payload, kg."""
        return self.curb_mass_kg + self.payload_kg


@dataclass(frozen=True)
class ConversionParams:
    """Cycle-to-demand conversion rule."""

    regen_rule: RegenRule = "physical"
    # T_k for the paper's rule: a preset regen torque; ~25 % of the peak motor torque is a typical
    # mild-regen calibration for a city bus (our choice; the paper gives no value).
    regen_torque_nm: float = 600.0
    # Physical rule only: the regen torque limit fades linearly to 0 below this vehicle speed,
    # the friction brakes taking over. Needed because a negative torque at standstill would drive
    # the vehicle backwards, not regenerate; 2 km/h keeps the hand-over below walking pace, where
    # the kinetic energy left (< 3 kJ for the 17 t bus) is negligible (our choice; edtest.vehicle).
    regen_fade_speed_kmh: float = 2.0


@dataclass(frozen=True)
class EfficiencyMap:
    """EDS efficiency eta(N, T) on a grid, motoring and generating.

    Attributes
    ----------
    speed_rpm
        Increasing motor speeds, rpm (>= 0).
    torque_nm
        Increasing motor torques, N*m (negative = generating), covering both quadrants.
    efficiency
        eta[i_speed, j_torque] in (0, 1]: shaft/DC power when motoring, DC/shaft when generating.
    source
        Where the map came from (file path and its provenance note).
    """

    speed_rpm: tuple[float, ...]
    torque_nm: tuple[float, ...]
    efficiency: tuple[tuple[float, ...], ...]
    source: str = ""


@dataclass(frozen=True)
class EdsParams:
    """Electric drive system under test: motor controller + motor."""

    name: str = "bus PMSM 2500 N*m / 250 kW"
    # Envelope: a typical 12 m e-bus central PMSM (e.g. 2500-2800 N*m peak, 200-250 kW peak,
    # ~3000-3500 rpm max, as in published central-drive bus motor data sheets).
    max_torque_nm: float = 2_500.0
    max_power_w: float = 250_000.0
    max_speed_rpm: float = 3_500.0
    max_regen_torque_nm: float = 2_000.0
    max_regen_power_w: float = 200_000.0
    mass_kg: float = 230.0
    rotor_inertia_kgm2: float = 1.2
    # Torque response: t90 of a torque step, s (paper Table 3: 50-80 ms).
    torque_t90_s: float = 0.060
    efficiency_map_file: str = "data/eds/bus_pmsm_map.csv"  # relative to the edtest package
    # When set, the plant scales the map by peak_efficiency / max(map) so that its peak is this
    # value (0..1), e.g. the paper's Table 3 systems A/B/C (95.0 / 94.5 / 93.8 %). None: as read.
    peak_efficiency: float | None = None
    # Phase current model: I_ph,rms = |T| / torque_constant (N*m/A); winding R per phase.
    torque_constant_nm_per_a: float = 4.5
    winding_resistance_ohm: float = 0.012
    # Lumped thermal model (first-order each): heat capacity J/K, resistance to coolant K/W.
    winding_heat_capacity_j_per_k: float = 25_000.0
    winding_thermal_resistance_k_per_w: float = 0.012
    inverter_heat_capacity_j_per_k: float = 6_000.0
    inverter_thermal_resistance_k_per_w: float = 0.010
    inverter_loss_share: float = 0.35  # share of the map's losses dissipated in the inverter
    coolant_temp_c: float = 40.0
    initial_temp_c: float = 40.0


@dataclass(frozen=True)
class PackThermal:
    """Lumped thermal model of the pack: C dT/dt = losses - (T - T_ambient) / R."""

    heat_capacity_j_per_k: float
    thermal_resistance_k_per_w: float
    ambient_temp_c: float
    initial_temp_c: float


@dataclass(frozen=True)
class TheveninParams:
    """Thevenin battery model (edtest.plant.thevenin): tables over SOC (0..1) and temperature.

    Attributes
    ----------
    soc
        Increasing SOC grid, 0..1.
    temp_c
        Increasing temperature grid, degC (one value: no temperature dependence).
    r0_ohm
        R0[i_soc][j_temp], ohm.
    r_ohm, tau_s
        R_i[i_soc][pair] (ohm) and tau_i[i_soc][pair] (s), 1-3 pairs.
    ocv_v
        OCV[i_soc][j_temp], V; None: the battery's OCV(SOC) table.
    thermal
        Pack temperature model; None: the pack stays at ``temp_c[0]``.
    """

    soc: tuple[float, ...]
    temp_c: tuple[float, ...]
    r0_ohm: tuple[tuple[float, ...], ...]
    r_ohm: tuple[tuple[float, ...], ...]
    tau_s: tuple[tuple[float, ...], ...]
    ocv_v: tuple[tuple[float, ...], ...] | None = None
    thermal: PackThermal | None = None

    @property
    def pairs(self) -> int:
        """Number of RC pairs."""
        return len(self.r_ohm[0])


@dataclass(frozen=True)
class BatteryParams:
    """Traction battery emulated by the battery simulator (paper: SOC by energy, U = f(SOC))."""

    capacity_wh: float = 200_000.0  # Table 1, E_a
    # OCV(SOC) of an LFP pack: 200 kWh at ~614 V nominal = 192 cells in series (3.2 V nominal),
    # per-cell curve shape from published LFP OCV data (see data/battery/lfp_ocv.csv).
    ocv_soc: tuple[float, ...] = (0.0, 0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 0.95, 1.0)
    ocv_v: tuple[float, ...] = (
        537.6, 595.2, 614.4, 624.0, 628.8, 631.7, 633.6, 635.5, 637.4, 641.3, 645.1, 652.8, 672.0
    )
    resistance_ohm: float = 0.060  # pack DC resistance, ~0.3 mOhm/cell * 192 s (LFP, 25 degC)
    max_discharge_current_a: float = 600.0
    max_charge_current_a: float = 400.0
    # The battery model's charge (regen) limit tapers linearly from max_charge_current_a at this
    # SOC to 0 at SOC = 1: an LFP pack near full enters its constant-voltage phase and the BMS
    # refuses charge there (typical BMS practice; without it regen would push the SOC above 1).
    charge_taper_start_soc: float = 0.95
    initial_soc: float = 1.0
    min_voltage_v: float = 500.0
    max_voltage_v: float = 700.0
    # The battery model the control system runs (entry point group edtest.battery_models):
    # "rint" (OCV(SOC) and resistance_ohm) or "thevenin" (the tables of ``thevenin``).
    model: str = "rint"
    thevenin: TheveninParams | None = None
    # What SOC counts (edtest.plant.battery.SOC_BASES): "terminal" energy U*I (the paper),
    # "internal" energy OCV*I (the pack's I^2 R loss comes off the SOC) or "coulomb" charge I.
    soc_basis: str = "terminal"


@dataclass(frozen=True)
class DynoParams:
    """Dynamometer system: frequency converter + dynamometer + reduction gearbox."""

    gearbox_ratio: float = plan_key(1.0, gt=0, doc="dyno speed / motor speed")
    gearbox_efficiency: float = plan_key(0.97, gt=0, le=1)
    # dyno + gearbox + coupling, referred to the motor shaft
    inertia_kgm2: float = plan_key(2.5, gt=0, doc="referred to the motor shaft")
    # Closed speed-loop bandwidth (first-order equivalent). A few Hz is what a geared
    # road-load dyno's speed loop is tuned to (kept well below the shaft's torsional resonance).
    speed_bandwidth_hz: float = plan_key(4.0, gt=0)
    max_torque_nm: float = plan_key(4_000.0, gt=0)  # at the motor shaft
    max_speed_rpm: float = plan_key(4_500.0, gt=0)


@dataclass(frozen=True)
class BenchDelays:
    """The bench's own delays (true plant values, not the controller's estimate)."""

    # What a CAN bench with 10 ms frame cycles has (edtest.plant.delays): a command waits on
    # average half a cycle (5 ms) for the receiving device's next 10 ms task, plus frame
    # transmission (< 0.3 ms at 500 kbit/s) and the converter's/inverter's input processing and
    # set-point filtering (~10-15 ms): 20 ms. Feedback: the device's 10 ms send cycle (mean
    # age 5 ms) plus its signal filtering (~5 ms): 10 ms. Jitter: bus arbitration and the
    # non-real-time host's scheduling, 0..2 ms on each path.
    command_delay_s: float = plan_key(0.020, ge=0)  # computation + CAN transport + converter input
    measurement_delay_s: float = plan_key(0.010, ge=0)  # sensor filtering + CAN feedback cycle
    jitter_s: float = plan_key(0.002, ge=0)  # uniform extra delay 0..jitter on each path
    seed: int = plan_key(1, ge=0, optional=True, doc="seed of the jitter draws")


@dataclass(frozen=True)
class ControlParams:
    """The control system's controller (preview or none) and its own latency estimates."""

    mode: ControllerMode = "preview"
    dt_s: float = 0.010
    # The controller's estimate of the loop latency for the speed and torque paths, s. Separate
    # from BenchDelays so that a mismatch can be tested. Defaults: what the nominal plant
    # implies (edtest.control.preview.implied_latency_s): command 20 ms + measurement 10 ms +
    # mean jitter 2 x 1 ms, plus the dyno speed loop's 1/(2 pi 4 Hz) = 39.8 ms (speed), or the
    # EDS torque loop's t90/ln 10 = 26.1 ms (torque).
    speed_latency_s: float = 0.072
    torque_latency_s: float = 0.058
    speed_feedback_gain: float = 0.2
    torque_feedback_gain: float = 0.0
    # "given": use the two estimates above; "identify": measure them from the bench's own
    # response before the cycles (edtest.run.identify), over the cycle's first identify_s
    # seconds driven without preview (300 s: several starts, cruises and stops; our choice).
    latency: Literal["given", "identify"] = "given"
    identify_s: float = 300.0


@dataclass(frozen=True)
class Limits:
    """Limit monitor: any violation stops the run safely."""

    max_speed_rpm: float = 3_600.0
    max_torque_nm: float = 2_700.0
    max_current_a: float = 650.0
    min_voltage_v: float = 480.0
    max_winding_temp_c: float = 160.0
    max_inverter_temp_c: float = 105.0
    feedback_timeout_s: float = 0.1
    standstill_rpm: float = 20.0  # the safe stop ends when |measured speed| is at most this
    # CAN benches: each feedback message's mean period over 1 s within this much of its
    # cycle time, % (docs/can.md E5)
    feedback_period_tolerance_pct: float = 20.0


@dataclass(frozen=True)
class Termination:
    """When the test ends, whichever comes first: the SOC threshold (the paper's criterion), a
    cycle count, a time, or the standard break-off criteria: the vehicle off the trace's
    tolerance band (``trace_tolerance_kmh``) for ``trace_lost_after_s`` in a row, a distance,
    a stop request of the battery simulator or the EDS (status bit ``STATUS_STOP_REQUEST``)."""

    soc_threshold: float = 0.20
    max_cycles: int | None = None
    max_time_s: float | None = None
    trace_tolerance_kmh: float = 2.0
    trace_lost_after_s: float | None = None
    max_distance_km: float | None = None
    stop_on_request: bool = True


@dataclass(frozen=True)
class TorqueStep:
    """An optional torque-step test run before the cycles (for response-time checks)."""

    speed_rpm: float = 1_000.0
    from_torque_nm: float = 0.0
    to_torque_nm: float = 1_000.0
    hold_s: float = 1.0


@dataclass(frozen=True)
class TestSetup:
    """Everything a run needs, built by the plan (or directly, in tests and benchmarks)."""

    __test__ = False  # not a pytest test class

    cycle: str = "CCBC"  # built-in cycle name or CSV path
    cycle_speed_unit: Literal["kmh", "mps"] = "kmh"
    vehicle: VehicleParams = field(default_factory=VehicleParams)
    conversion: ConversionParams = field(default_factory=ConversionParams)
    eds: EdsParams = field(default_factory=EdsParams)
    battery: BatteryParams = field(default_factory=BatteryParams)
    dyno: DynoParams = field(default_factory=DynoParams)
    delays: BenchDelays = field(default_factory=BenchDelays)
    control: ControlParams = field(default_factory=ControlParams)
    limits: Limits = field(default_factory=Limits)
    termination: Termination = field(default_factory=Termination)
    torque_step: TorqueStep | None = None
    bench_plant: BenchPlantParams = field(default_factory=lambda: BenchPlantParams())


REALISTIC_PLANT = BenchPlantParams(model="realistic")
