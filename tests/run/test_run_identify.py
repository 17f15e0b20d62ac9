"""The identification run: as part of a run (control.latency: identify) and alone (edtest identify)."""

import io
from pathlib import Path

from edtest.cli import main
from edtest.identify_cli import identify_command

PLANS = Path(__file__).resolve().parents[2] / "testplans"


def test_edtest_identify_prints_the_plan_lines():
    out = io.StringIO()
    assert identify_command(PLANS / "ccbc_bus_quick.yaml", "sim", out=out) == 0
    lines = out.getvalue().splitlines()
    speed = [ln for ln in lines if ln.startswith("  speed_latency_s: ")]
    torque = [ln for ln in lines if ln.startswith("  torque_latency_s: ")]
    assert "control:" in lines and len(speed) == 1 and len(torque) == 1
    value = float(speed[0].split(":")[1].split("#")[0])
    assert 0.02 < value < 0.15
    assert "+/-" in speed[0]


def test_edtest_identify_refuses_a_missing_plan(capsys):
    assert main(["identify", "no/such/plan.yaml", "--bench", "sim"]) == 4
    assert "no/such/plan.yaml" in capsys.readouterr().err
