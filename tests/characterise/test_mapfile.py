"""The measured map CSV: the map loader reads it unchanged, a cycle plan runs on it, and the cycle
report cites the characterisation run that measured it."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
from char_synth import ROOT, run_plan, write_plan

from edtest.characterise.mapfile import read_provenance, write_map_csv
from edtest.characterise.zone import field_at
from edtest.plant.eds import load_efficiency_map, map_efficiency


@pytest.fixture(scope="module")
def measured(tmp_path_factory: pytest.TempPathFactory):
    tmp = tmp_path_factory.mktemp("char")
    plan, rec, a = run_plan(write_plan(tmp, **{"characterisation.continuous": None,
                                               "characterisation.external": None}))
    return tmp, plan, rec, a


def test_the_csv_is_read_by_the_map_loader_and_holds_the_measured_field(measured) -> None:
    tmp, plan, rec, a = measured
    v = a.nominal
    torques = [-2000.0, -1000.0, -100.0, 100.0, 1000.0, 2500.0]
    path = write_map_csv(tmp / "map.csv", v.lines, torques,
                         {"plan": plan.name, "plan_sha256": plan.sha256, "started_utc": "2026-01-01"
                          "T00:00:00+00:00", "bench": "sim", "dc_voltage_v": "614"}, ["a note"])
    emap = load_efficiency_map(path)
    assert emap.speed_rpm == (0.0, 500.0, 1500.0, 2500.0, 3500.0)
    assert emap.torque_nm == (-2000.0, -1000.0, -100.0, 0.0, 100.0, 1000.0, 2500.0)
    eta = np.array(emap.efficiency)
    for i, n in enumerate(emap.speed_rpm[1:], start=1):
        for j, t in enumerate(emap.torque_nm):
            if t == 0.0:
                continue
            q = "motoring" if t > 0 else "generating"
            assert eta[i, j] == pytest.approx(field_at(v.lines, q, np.array([n]),
                                                       np.array([t]))[0], abs=1e-5)
    assert np.array_equal(eta[0], eta[1])  # N = 0 repeats the lowest speed line
    assert read_provenance(path) == {"plan": plan.name, "plan_sha256": plan.sha256,
                                     "started_utc": "2026-01-01T00:00:00+00:00", "bench": "sim",
                                     "dc_voltage_v": "614"}


def test_at_a_measured_grid_point_the_map_gives_the_measured_efficiency(measured) -> None:
    tmp, plan, rec, a = measured
    v = a.nominal
    pts = [p for p in v.points if p.point.speed_rpm == 1500.0]
    torques = sorted(p.measured.torque_nm for p in pts)
    path = write_map_csv(tmp / "at_points.csv", v.lines, torques, {"plan": "x"}, [])
    emap = load_efficiency_map(path)
    arrays = (np.array(emap.speed_rpm), np.array(emap.torque_nm), np.array(emap.efficiency))
    for p in pts:
        assert map_efficiency(1500.0, p.measured.torque_nm, *arrays) == pytest.approx(
            p.measured.efficiency, abs=1e-5)


@pytest.mark.slow
def test_a_cycle_plan_runs_on_the_measured_map_and_its_report_cites_the_run(
        measured, tmp_path: Path) -> None:
    from edtest.plan import load_plan
    from edtest.report.characterisation import write_characterisation_folder
    from edtest.session import BenchOptions, execute_plan

    _, plan, rec, a = measured
    folder = write_characterisation_folder(rec, a, [], plan_path=plan.path, plan_text=plan.text,
                                           out_root=tmp_path / "reports", pdf=False)
    csv = folder / "efficiency_map.csv"
    assert csv.is_file() and (folder / "efficiency_map_614V.csv").is_file()
    quick = (ROOT / "testplans" / "ccbc_bus_quick.yaml").read_text()
    quick = quick.replace("vehicle: vehicles/ccbc_bus.yaml",
                          f"vehicle: {ROOT / 'testplans' / 'vehicles' / 'ccbc_bus.yaml'}\n"
                          f"eds:\n  efficiency_map_file: {csv}")
    quick = re.sub(r"max_time_s: \d+", "max_time_s: 60", quick)
    cycle_plan = tmp_path / "cycle_on_measured_map.yaml"
    cycle_plan.write_text(quick)
    loaded = load_plan(cycle_plan)
    assert loaded.to_setup().eds.efficiency_map_file == str(csv)
    run = execute_plan(loaded, None, bench=BenchOptions("sim"), report_root=tmp_path / "cycle",
                       pdf=False)
    assert run.error is None and run.record.stop.code.name == "MAX_TIME"
    html = (run.report / "report.html").read_text()
    assert f"measured by characterisation {plan.name} (plan SHA-256 {plan.sha256[:16]}" in html
    assert rec.meta["started_utc"] in html
