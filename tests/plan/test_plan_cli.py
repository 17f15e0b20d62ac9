"""``edtest plan validate`` and ``edtest plan schema`` (the functions edtest.cli calls)."""

from __future__ import annotations

import io
import json
from pathlib import Path

from edtest.checks.registry import check_types
from edtest.plan.cli import plan_schema, schema_command, validate_command

PLANS = Path(__file__).resolve().parents[2] / "testplans"


def test_validate_a_good_plan_prints_what_it_runs() -> None:
    out, err = io.StringIO(), io.StringIO()
    assert validate_command(PLANS / "ccbc_bus_quick.yaml", out=out, err=err) == 0
    text = out.getvalue()
    assert err.getvalue() == ""
    assert "valid plan 'ccbc_bus_quick'" in text
    assert "17000 kg" in text and "battery 200 kWh" in text
    assert "stop at SOC <= 20 % or 1 cycle(s) or 3600 s" in text
    assert "11 check(s):" in text and "torque_response" in text and "demand_fulfilment" in text


def test_validate_a_bad_plan_prints_one_line_per_error_and_returns_4(tmp_path: Path) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text("title: x\nvehicel: {}\n")
    out, err = io.StringIO(), io.StringIO()
    assert validate_command(bad, out=out, err=err) == 4
    lines = err.getvalue().splitlines()
    assert f"{bad}:2 vehicel: unknown key; did you mean 'vehicle'?" in lines
    assert all(line.startswith(str(bad)) for line in lines)
    assert "Traceback" not in err.getvalue() and out.getvalue() == ""


def test_schema_is_json_with_every_check_type() -> None:
    out = io.StringIO()
    assert schema_command(out=out) == 0
    schema = json.loads(out.getvalue())
    assert schema["title"] == "edtest test plan"
    assert {"vehicle", "eds", "battery", "cycle", "checks", "road_test"} <= set(schema["properties"])
    text = json.dumps(plan_schema())
    for name in check_types():
        assert f'"const": "{name}"' in text, name
    assert schema["$defs"]["VehicleModel"]["additionalProperties"] is False
