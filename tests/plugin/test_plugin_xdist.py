"""``pytest -n`` (pytest-xdist) on a folder of plans: each plan runs once, in its own folder."""

from __future__ import annotations

from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
QUICK = REPO / "testplans" / "ccbc_bus_quick.yaml"


def _plan(name: str) -> str:
    """The quick plan under another report name, its vehicle file by absolute path."""
    text = QUICK.read_text(encoding="utf-8")
    text = text.replace("vehicle: vehicles/ccbc_bus.yaml",
                        f"vehicle: {REPO / 'testplans' / 'vehicles' / 'ccbc_bus.yaml'}")
    return text.replace("name: ccbc_bus_quick", f"name: {name}").replace("pdf: true", "pdf: false")


@pytest.mark.slow
def test_folder_of_plans_on_two_workers(pytester: pytest.Pytester) -> None:
    plans = pytester.mkdir("plans")
    for name in ("bus_a", "bus_b"):
        (plans / f"{name}.yaml").write_text(_plan(name), encoding="utf-8")
    (plans / "notes.txt").write_text("not a plan", encoding="utf-8")
    result = pytester.runpytest_subprocess("-p", "xdist", "-n", "2", "--testplan", "plans",
                                           "--report-dir", "out", "--no-pdf", "-p",
                                           "no:cacheprovider")
    result.assert_outcomes(passed=22)  # 11 checks in each plan
    folders = sorted(p.name.rsplit("-", 2)[0] for p in (pytester.path / "out").iterdir())
    # one run (and one run folder) per plan: its checks went to one worker; no staging left
    assert folders == ["bus_a", "bus_b"]
    for folder in (pytester.path / "out").iterdir():
        assert (folder / "summary.json").is_file()
