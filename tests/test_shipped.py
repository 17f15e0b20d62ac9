"""Shipped plans and cycles: bare plan names, `edtest plans`, the installed copy's layout."""

from pathlib import Path

import pytest

import edtest.shipped as shipped
from edtest.cli import main

REPO = Path(__file__).resolve().parents[1]


def test_a_bare_plan_name_resolves_to_testplans(tmp_path):
    assert shipped.resolve_plan_path("ccbc_bus.yaml", REPO) == REPO / "testplans" / "ccbc_bus.yaml"
    # elsewhere: the shipped plan of that name
    assert shipped.resolve_plan_path("ccbc_bus.yaml", tmp_path) == shipped.plans_dir() / "ccbc_bus.yaml"
    # a file in the working directory wins; a missing one stays as given (reported missing)
    (tmp_path / "ccbc_bus.yaml").write_text("x")
    assert shipped.resolve_plan_path("ccbc_bus.yaml", tmp_path) == tmp_path / "ccbc_bus.yaml"
    assert shipped.resolve_plan_path("nope.yaml", tmp_path) == tmp_path / "nope.yaml"


def test_an_installed_copy_is_preferred(tmp_path, monkeypatch):
    (tmp_path / "_shipped" / "testplans").mkdir(parents=True)
    (tmp_path / "_shipped" / "testplans" / "a.yaml").write_text("x")
    monkeypatch.setattr(shipped, "_PACKAGE", tmp_path)
    assert shipped.plans_dir() == tmp_path / "_shipped" / "testplans"
    assert shipped.shipped_plans() == [tmp_path / "_shipped" / "testplans" / "a.yaml"]
    assert shipped.shipped_dir("cycles") == tmp_path.parent / "cycles"  # not installed: the clone's


def test_edtest_plans_lists_every_shipped_plan(capsys):
    assert main(["plans"]) == 0
    out = capsys.readouterr().out
    for name in ("ccbc_bus.yaml", "ccbc_bus_quick.yaml", "compare_eds.yaml", "cwtvc_truck.yaml"):
        assert name in out
    assert "12 m city bus" in out


@pytest.mark.slow
def test_the_plugin_finds_a_bare_plan_name(pytester):
    pytester.chdir()
    (pytester.path / "testplans").symlink_to(REPO / "testplans")
    result = pytester.runpytest_subprocess("--testplan", "ccbc_bus_quick.yaml", "--bench", "sim",
                                           "--collect-only", "-q")
    assert result.ret == 0, result.stdout.str()
    result.stdout.fnmatch_lines(["*::energy_consumption*", "*11 tests collected*"])  # its checks
