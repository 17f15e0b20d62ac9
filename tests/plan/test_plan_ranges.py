"""Every number of a plan and a vehicle file is finite and plausible (issue 9, item 2)."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from edtest.errors import PlanError
from edtest.plan import load_plan
from edtest.plan.ranges import PLAUSIBLE

PLANS = Path(__file__).resolve().parents[2] / "testplans"


@pytest.fixture
def plan_dir(tmp_path: Path) -> Path:
    shutil.copytree(PLANS / "vehicles", tmp_path / "vehicles")
    return tmp_path


def _plan(plan_dir: Path, old: str, new: str) -> Path:
    text = (PLANS / "ccbc_bus_quick.yaml").read_text(encoding="utf-8")
    assert old in text
    path = plan_dir / "p.yaml"
    path.write_text(text.replace(old, new), encoding="utf-8")
    return path


def _line(path: Path, needle: str) -> int:
    return next(i for i, s in enumerate(path.read_text().splitlines(), 1) if needle in s)


@pytest.mark.parametrize("old,new,field,expected", [
    ("max_winding_temp_c: 160", "max_winding_temp_c: .nan", "limits.max_winding_temp_c",
     "expected a finite number, got nan"),
    ("max_current_a: ", "max_current_a: .inf #", "limits.max_current_a",
     "expected a finite number, got inf"),
    ("step_s: 0.010", "step_s: 1.0e-7", "control.step_s",
     "expected a number from 0.0001 to 0.1 s (plausible range, docs/safety.md), got 1e-07"),
    ("max_time_s: 3600", "max_time_s: 1.0e+12", "termination.max_time_s",
     "expected a number from 1 to 1 000 000 s"),
    ("hold_s: ", "hold_s: 1.0e+12 #", "torque_step.hold_s", "expected a number from 0.01 to 3 600 s"),
    ("to_torque_nm: ", "to_torque_nm: .nan #", "torque_step.to_torque_nm",
     "expected a finite number"),
])
def test_non_finite_and_implausible_plan_values_are_refused(plan_dir: Path, old: str, new: str,
                                                            field: str, expected: str) -> None:
    path = _plan(plan_dir, old, new)
    with pytest.raises(PlanError) as info:
        load_plan(path)
    text = str(info.value)
    assert f"p.yaml:{_line(path, new.split(':')[0] + ':')} {field}: " in text
    assert expected in text, text


@pytest.mark.parametrize("key,value,expected", [
    ("curb_mass_kg", "1.0e+308", "expected a number from 100 to 100 000 kg"),
    ("capacity_kwh", ".inf", "expected a finite number, got inf"),
    ("coolant_temp_c", ".nan", "expected a finite number, got nan"),
])
def test_vehicle_file_values_are_refused(plan_dir: Path, key: str, value: str, expected: str) -> None:
    vehicle = plan_dir / "vehicles" / "ccbc_bus.yaml"
    lines = vehicle.read_text(encoding="utf-8").splitlines()
    i = next(i for i, s in enumerate(lines) if s.strip().startswith(f"{key}:"))
    indent = lines[i][: len(lines[i]) - len(lines[i].lstrip())]
    lines[i] = f"{indent}{key}: {value}"
    vehicle.write_text("\n".join(lines) + "\n", encoding="utf-8")
    with pytest.raises(PlanError) as info:
        load_plan(_plan(plan_dir, "max_cycles: 1", "max_cycles: 1"))
    text = str(info.value)
    assert f"ccbc_bus.yaml:{i + 1} " in text and key in text and expected in text, text


def test_every_shipped_plan_is_inside_the_ranges() -> None:
    for path in PLANS.glob("*.yaml"):
        load_plan(path)
    assert PLAUSIBLE["curb_mass_kg"] == (100.0, 100_000.0, "kg")
