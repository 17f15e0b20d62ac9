"""The sweep file and its variants: designs, strict validation with file:line, variant keys."""

from __future__ import annotations

import numpy as np
import pytest
from sweep_synth import GRID_2X2, QUICK_PLAN, SHIPPED_SWEEP, write_sweep

from edtest.cli import main
from edtest.errors import PlanError
from edtest.sweep import build_variants, execute, load_sweep
from edtest.sweep.variants import design_points


@pytest.mark.slow
def test_shipped_sweep_is_payload_by_ratio_grid():
    sweep = load_sweep(SHIPPED_SWEEP)
    variants = build_variants(sweep)
    payloads = sorted({v.values["vehicle.payload_kg"] for v in variants})
    ratios = sorted({v.values["vehicle.final_drive_ratio"] for v in variants})
    assert payloads == [0, 2500, 5000, 7500]
    assert ratios == [5.5, 6.5, 7.5]
    assert len(variants) == 12
    # every variant's plan carries its values (over the vehicle file's), the rest is the base plan
    for v in variants:
        assert v.plan.vehicle.payload_kg == v.values["vehicle.payload_kg"]
        assert v.plan.vehicle.final_drive_ratio == v.values["vehicle.final_drive_ratio"]
        assert v.plan.vehicle.curb_mass_kg == 12000
        assert v.plan.termination.max_cycles == 1
    assert len({v.key for v in variants}) == 12


def test_ranges_by_num_and_by_step(tmp_path):
    path = write_sweep(tmp_path, """\
parameters:
  vehicle.final_drive_ratio: {start: 5.0, stop: 6.0, step: 0.25}
  battery.capacity_kwh: {start: 150, stop: 250, num: 3}
  eds.max_power_kw: {start: 200, stop: 300, num: 2, integer: true}
""")
    sweep = load_sweep(path)
    assert sweep.parameters[0].values == (5.0, 5.25, 5.5, 5.75, 6.0)
    assert sweep.parameters[1].values == (150.0, 200.0, 250.0)
    assert sweep.parameters[2].values == (200, 300)
    points = design_points(sweep)
    assert len(points) == 5 * 3 * 2
    assert points[0][0] == {"vehicle.final_drive_ratio": 5.0, "battery.capacity_kwh": 150.0,
                            "eds.max_power_kw": 200}
    assert points[1][0]["eds.max_power_kw"] == 300  # the last parameter varies fastest


def test_latin_hypercube_is_seeded_and_stratified(tmp_path):
    body = """\
design: latin_hypercube
samples: 8
seed: {seed}
parameters:
  vehicle.payload_kg: {{low: 0, high: 8000}}
  cycle.name: [CCBC, C-WTVC]
"""
    a = design_points(load_sweep(write_sweep(tmp_path, body.format(seed=3), "a.yaml")))
    b = design_points(load_sweep(write_sweep(tmp_path, body.format(seed=3), "b.yaml")))
    c = design_points(load_sweep(write_sweep(tmp_path, body.format(seed=4), "c.yaml")))
    assert a == b and a != c
    payload = np.array([p[0]["vehicle.payload_kg"] for p in a])
    # one sample in each of the 8 strata of 1000 kg
    assert sorted((payload // 1000).astype(int).tolist()) == list(range(8))
    cycles = [p[0]["cycle.name"] for p in a]
    assert cycles.count("CCBC") == 4 and cycles.count("C-WTVC") == 4


def test_misspelt_sweep_key_names_line_and_suggests(tmp_path):
    path = write_sweep(tmp_path, "desing: grid\nparameters:\n  vehicle.payload_kg: [0]\n")
    with pytest.raises(PlanError) as info:
        load_sweep(path)
    assert str(info.value) == f"{path}:3 desing: unknown key; did you mean 'design'?"


def test_bad_range_names_its_line(tmp_path):
    path = write_sweep(tmp_path, "parameters:\n  vehicle.payload_kg:\n    start: 0\n"
                                 "    stop: 100\n    num: 2.5\n")
    with pytest.raises(PlanError) as info:
        load_sweep(path)
    assert str(info.value) == (f"{path}:7 parameters.vehicle.payload_kg.num: expected a whole "
                               "number, got 2.5")


def test_unknown_plan_key_suggests_the_right_one(tmp_path):
    path = write_sweep(tmp_path, "parameters:\n  vehicle.payload: [0, 100]\n")
    with pytest.raises(PlanError) as info:
        build_variants(load_sweep(path))
    assert str(info.value) == (f"{path}:4 parameters.vehicle.payload: not a plan key: "
                               "vehicle.payload; did you mean 'payload_kg'?")


def test_interval_needs_latin_hypercube(tmp_path):
    path = write_sweep(tmp_path, "parameters:\n  vehicle.payload_kg: {low: 0, high: 10}\n")
    with pytest.raises(PlanError, match=r"sweep.yaml:4 parameters.vehicle.payload_kg: an "
                                        r"interval \(low, high\) is for design latin_hypercube"):
        load_sweep(path)


def test_bad_variant_is_an_error_naming_line_field_and_values(tmp_path):
    path = write_sweep(tmp_path, """\
parameters:
  vehicle.payload_kg:
    - 1000
    - -5
  vehicle.final_drive_ratio: [6.5]
""")
    with pytest.raises(PlanError) as info:
        build_variants(load_sweep(path))
    assert str(info.value) == (
        f"{path}:6 vehicle.payload_kg: expected a number >= 0, got -5 (in variant 1: "
        "vehicle.payload_kg=-5, vehicle.final_drive_ratio=6.5)")


def test_bad_variant_stops_the_command_before_anything_runs(tmp_path, capsys):
    path = write_sweep(tmp_path, "parameters:\n  eds.efficiency_map_file: [no_such_map.csv]\n")
    code = main(["sweep", str(path), "--report-dir", str(tmp_path / "out")])
    err = capsys.readouterr().err.strip()
    assert code == 4
    assert err.startswith(f"edtest: {path}:4 eds.efficiency_map_file: efficiency map file not "
                          "found: 'no_such_map.csv' (looked for ")
    assert str(tmp_path / "no_such_map.csv") in err  # relative to the sweep file
    assert err.endswith("(in variant 0: eds.efficiency_map_file='no_such_map.csv')")
    assert len(err.splitlines()) == 1
    assert not (tmp_path / "out").exists()


def test_real_bench_is_refused_with_one_line(tmp_path, capsys):
    code = main(["sweep", str(SHIPPED_SWEEP), "--bench", "can0", "--report-dir", str(tmp_path)])
    err = capsys.readouterr().err.strip()
    assert code == 4
    assert err.startswith("edtest: --bench: a sweep runs on the simulated bench only (--bench "
                          "sim), got 'can0'")
    assert len(err.splitlines()) == 1 and not any(tmp_path.iterdir())


def test_comparison_plan_is_refused(tmp_path):
    path = write_sweep(tmp_path, "parameters:\n  vehicle.payload_kg: [0]\n",
                       plan=QUICK_PLAN.parent / "compare_eds.yaml")
    with pytest.raises(PlanError, match="sweep.yaml:2 plan: a sweep's base plan must be a plain "
                                        "plan, not a comparison"):
        build_variants(load_sweep(path))


@pytest.mark.slow
def test_variant_key_follows_the_plan_and_its_files(tmp_path):
    plan = tmp_path / "plan.yaml"
    plan.write_text(QUICK_PLAN.read_text().replace("vehicles/ccbc_bus.yaml",
                                                   str(QUICK_PLAN.parent / "vehicles/ccbc_bus.yaml")))
    path = write_sweep(tmp_path, GRID_2X2, plan=plan)
    keys = [v.key for v in build_variants(load_sweep(path))]
    assert keys == [v.key for v in build_variants(load_sweep(path))]  # stable
    plan.write_text(plan.read_text().replace("max_kwh_per_100km: 130", "max_kwh_per_100km: 120"))
    changed = [v.key for v in build_variants(load_sweep(path))]
    assert not set(keys) & set(changed)  # the base plan changed: no variant is the same


@pytest.mark.slow
def test_unreachable_scheduler_from_the_environment_is_one_line(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("EDTEST_SCHEDULER", "tcp://127.0.0.1:9")  # the discard port: nobody there
    monkeypatch.setattr(execute, "SCHEDULER_TIMEOUT_S", 1.0)  # refused at once; dask retries
    path = write_sweep(tmp_path, "parameters:\n  vehicle.payload_kg: [0]\n")
    code = main(["sweep", str(path), "--report-dir", str(tmp_path / "out")])
    err = capsys.readouterr().err.strip()
    assert code == 4
    assert err.startswith("edtest: --scheduler: cannot reach the Dask scheduler "
                          "'tcp://127.0.0.1:9': ")
    assert len(err.splitlines()) == 1


def test_a_plan_given_as_a_sweep_and_a_sweep_given_as_a_plan_are_one_line_each() -> None:
    from edtest.plan import load_plan

    with pytest.raises(PlanError) as err:
        load_sweep(QUICK_PLAN)
    assert str(err.value) == (f"{QUICK_PLAN}: a test plan, not a sweep file (a sweep file names "
                              "its base plan: and the parameters: it varies, docs/sweep.md); run "
                              "a plan with edtest run or pytest --testplan")
    with pytest.raises(PlanError) as err:
        load_plan(SHIPPED_SWEEP)
    assert str(err.value).endswith("a sweep file, not a test plan (it varies the parameters: of "
                                   "its base plan:); run it with edtest sweep, or run its base plan")
    assert "\n" not in str(err.value)
