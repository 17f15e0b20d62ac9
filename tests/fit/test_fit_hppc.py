"""edtest fit-battery: an HPPC record generated from known parameters, and the parameters back."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from edtest.fit.hppc import Hppc, fit_hppc, read_hppc_csv
from edtest.errors import InputError
from edtest.plant.thevenin import rc_step

CAPACITY_AH = 100.0
DT_S = 0.5
OCV_SOC = np.array([0.0, 0.1, 0.2, 0.5, 0.8, 0.9, 1.0])
OCV_V = np.array([300.0, 320.0, 326.0, 332.0, 338.0, 344.0, 358.0])


def true_params(soc: float) -> tuple[float, tuple[float, float], tuple[float, float]]:
    """R0, (R1, R2), (tau1, tau2) of the generating pack at a SOC (0..1)."""
    r0 = 0.050 + 0.030 * (1.0 - soc) ** 2
    return r0, (0.012 + 0.008 * (1.0 - soc), 0.020), (4.0 + 2.0 * soc, 90.0 - 20.0 * soc)


def hppc_profile() -> list[tuple[float, float]]:
    """(duration s, current A) segments: per 10 % SOC a 1C 18 s pulse, rests, a 0.75C charge.

    Each block removes exactly 10 % SOC: 18 s x 1C - 10 s x 0.75C + 699 s x 0.5C = 360 s of 1C.
    """
    c = CAPACITY_AH
    seg = [(1800.0, 0.0)]
    for _ in range(8):
        seg += [(18.0, 1.0 * c), (300.0, 0.0), (10.0, -0.75 * c), (300.0, 0.0),
                (699.0, 0.5 * c), (1800.0, 0.0)]
    return seg


def generate(noise_v: float, seed: int = 3) -> tuple[Hppc, list[float]]:
    """The record of the Thevenin pack above through the profile (the fit's own convention)."""
    current = np.concatenate([np.full(int(round(d / DT_S)), i) for d, i in hppc_profile()])
    current = np.concatenate([[0.0], current])
    t = np.arange(current.size) * DT_S
    v = np.empty(current.size)
    soc = 1.0
    rc = [0.0, 0.0]
    pulse_socs = []
    for k in range(current.size):
        if k > 0:
            soc -= current[k] * DT_S / (CAPACITY_AH * 3600.0)
        r0, r, tau = true_params(soc)
        if k > 0:
            rc = [rc_step(rc[p], current[k], r[p], tau[p], DT_S) for p in range(2)]
            if current[k] > 0 and current[k - 1] == 0 and current[k] == CAPACITY_AH:
                pulse_socs.append(soc)
        v[k] = np.interp(soc, OCV_SOC, OCV_V) - current[k] * r0 - sum(rc)
    v += np.random.default_rng(seed).normal(0.0, noise_v, v.size)
    return Hppc(t, current, v), pulse_socs


@pytest.mark.slow
def test_round_trip_recovers_r0_and_two_rc_pairs():
    """Known R0, R1, tau1, R2, tau2 at 8 SOCs, 1 mV voltage noise: recovered within tolerance.

    Tolerances: R0 within 1 %, R1 and R2 within 2 %, tau1 and tau2 within 3 % (the generating
    parameters vary with SOC during the pulse; the fit holds them constant over its window, as
    every per-SOC HPPC fit does; seen: 0.3 %, 0.5 %, 0.6 %), fit error below 1.5 mV RMS (the
    noise is 1 mV).
    """
    data, _ = generate(noise_v=0.001)
    fits = fit_hppc(data, CAPACITY_AH, pairs=2)
    assert len(fits) == 8
    assert [round(f.soc_pct) for f in fits] == [100, 90, 80, 70, 60, 50, 40, 30]
    for f in fits:
        r0, r, tau = true_params(f.soc_pct / 100.0)
        assert f.r0_ohm == pytest.approx(r0, rel=0.01)
        assert f.r_ohm == pytest.approx(r, rel=0.02)
        assert f.tau_s == pytest.approx(tau, rel=0.03)
        assert f.rms_mv < 1.5


@pytest.mark.slow
def test_one_pair_cannot_fit_two_time_constants_as_well():
    data, _ = generate(noise_v=0.001)
    one = fit_hppc(data, CAPACITY_AH, pairs=1)
    two = fit_hppc(data, CAPACITY_AH, pairs=2)
    assert min(f.rms_mv for f in one) > 3 * max(f.rms_mv for f in two)


def write_csv(data: Hppc, path):
    rows = np.column_stack([data.time_s, data.current_a, data.voltage_v])
    np.savetxt(path, rows, delimiter=",", header="time_s,current_a,voltage_v", comments="", fmt="%.6f")


@pytest.mark.slow
def test_cli_json_and_plan_block(tmp_path):
    data, _ = generate(noise_v=0.001)
    csv = tmp_path / "hppc.csv"
    write_csv(data, csv)
    out = subprocess.run([sys.executable, "-m", "edtest", "fit-battery", str(csv), "--pairs", "2",
                          "--capacity-ah", "100", "--json"], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    doc = json.loads(out.stdout)
    assert set(doc) >= {"soc_pct", "r0_ohm", "r_ohm", "tau_s", "rms_mv"}
    assert len(doc["soc_pct"]) == len(doc["r0_ohm"]) == len(doc["r_ohm"]) == 8
    assert all(len(r) == 2 and len(t) == 2 for r, t in zip(doc["r_ohm"], doc["tau_s"]))
    r0, _, _ = true_params(doc["soc_pct"][3] / 100.0)
    assert doc["r0_ohm"][3] == pytest.approx(r0, rel=0.01)
    text = subprocess.run([sys.executable, "-m", "edtest", "fit-battery", str(csv), "--pairs", "2",
                           "--capacity-ah", "100"], capture_output=True, text=True, timeout=300)
    assert text.returncode == 0, text.stderr
    assert "fit error" in text.stdout and "model: thevenin" in text.stdout


@pytest.mark.slow
def test_bad_csv_names_file_line_and_column(tmp_path):
    csv = tmp_path / "bad.csv"
    csv.write_text("time_s,current_a,voltage_v\n0,0,350\n1,x,350\n2,0,350\n")
    with pytest.raises(InputError) as err:
        read_hppc_csv(csv)
    assert str(err.value).startswith(f"{csv}:3 current_a: expected a finite number, got 'x'")
    csv.write_text("time_s,current_a,voltage_v\n0,0,350\n1,nan,350\n2,0,350\n")
    with pytest.raises(InputError, match=r"current_a: expected a finite number, got 'nan'$"):
        read_hppc_csv(csv)  # the value as written, not numpy's repr np.float64(nan)
    out = subprocess.run([sys.executable, "-m", "edtest", "fit-battery", str(csv), "--pairs", "2",
                          "--capacity-ah", "100"], capture_output=True, text=True, timeout=300)
    assert out.returncode == 4 and "bad.csv:3 current_a" in out.stderr and "Traceback" not in out.stderr
