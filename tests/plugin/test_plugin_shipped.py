"""The shipped plans through the plugin on the simulated bench (the CI regression run)."""

from __future__ import annotations

from pathlib import Path

import pytest

import edtest.bench.sim  # noqa: F401  (import once: pytester's in-process runs drop modules
import edtest.metrics.core  # noqa: F401   first imported inside them)
import edtest.plan  # noqa: F401
import edtest.run.runner  # noqa: F401

PLANS = Path(__file__).resolve().parents[2] / "testplans"
FAST = ("-p", "no:hypothesispytest", "-p", "no:benchmark", "--no-report")


def run_plan(pytester: pytest.Pytester, name: str) -> pytest.RunResult:
    return pytester.runpytest_inprocess(*FAST, "--testplan", str(PLANS / f"{name}.yaml"),
                                        "--bench", "sim")


@pytest.mark.slow
def test_quick_bus_plan_passes_on_sim(pytester: pytest.Pytester) -> None:
    result = run_plan(pytester, "ccbc_bus_quick")
    assert result.ret == 0, result.stdout.str()
    result.assert_outcomes(passed=11)
    result.stdout.fnmatch_lines(["  stop: cycle count reached *; 1 whole cycle, 5.9 km, 1313 s",
                                 "  checks: 11 passed, 0 failed"])


@pytest.mark.slow
def test_bus_depletion_plan_on_sim(pytester: pytest.Pytester) -> None:
    """The whole depletion run: every check passes but the Table 2 comparison.

    The simulated EDS's map is a documented stand-in (edtest/data/eds/README.md), not the
    paper's machine, so its efficiency in the Table 2 regions differs from the paper's road test
    by more than the 5 % agreement the paper claims; the check says so. Neither the regions nor
    the tolerance are adjusted to the simulated figures.
    """
    result = run_plan(pytester, "ccbc_bus")
    assert result.ret == 1
    result.assert_outcomes(passed=12, failed=1)
    result.stdout.fnmatch_lines([
        "efficiency_vs_road_test: largest |bench - road test| efficiency deviation * (limit <= 5 %)"
        ": FAIL; *",
        "  operating point  * bench %   road %   dev. %  verdict",
        "  stop: SOC threshold reached: SOC 20.00 % <= 20.00 % *; * whole cycles, stopped * s into cycle *, * km, * s",
        "  checks: 12 passed, 1 failed (efficiency_vs_road_test)",
        "FAILED */ccbc_bus.yaml::efficiency_vs_road_test*",
    ])


@pytest.mark.slow
def test_truck_plan_passes_on_sim(pytester: pytest.Pytester) -> None:
    result = run_plan(pytester, "cwtvc_truck")
    assert result.ret == 0, result.stdout.str()
    result.assert_outcomes(passed=10)
    result.stdout.fnmatch_lines(["  checks: 10 passed, 0 failed"])


def test_bench_fixture_opens_the_plans_bench(pytester: pytest.Pytester) -> None:
    pytester.makepyfile(test_mine="""
        def test_bench(plan, bench):
            assert bench.identity.kind == "sim"
            assert plan.name == "ccbc_bus_quick"
    """)
    result = pytester.runpytest_inprocess(*FAST, "--testplan", str(PLANS / "ccbc_bus_quick.yaml"),
                                          "test_mine.py", "-k", "test_bench")
    assert result.ret == 0, result.stdout.str()
    result.assert_outcomes(passed=1, deselected=11)


@pytest.mark.slow
def test_comparison_plan_on_sim(pytester: pytest.Pytester) -> None:
    result = run_plan(pytester, "compare_eds")
    assert result.ret == 0, result.stdout.str()
    result.assert_outcomes(passed=21)  # 7 checks x systems A, B, C
    result.stdout.fnmatch_lines(["compare_eds [[]A]: *", "compare_eds [[]B]: *", "compare_eds [[]C]: *"])
