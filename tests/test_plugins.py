"""Plug-ins through entry points: a third-party bench and check package, installed for real.

The lab package is written to a temporary directory as an installed distribution would be: its
module and a ``.dist-info`` with ``METADATA`` and ``entry_points.txt``, on ``sys.path`` (or
``PYTHONPATH`` for a subprocess), so that edtest finds it only through
``importlib.metadata.entry_points``, as it would find an AVL or HORIBA adapter installed by pip.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
import yaml

from edtest.errors import BenchConnectionError
from edtest.plugins import benches, check_modules, describe, resolve_bench

REPO = Path(__file__).resolve().parents[1]

LAB_MODULE = '''
"""A lab's own bench adapter and check type (the test's third-party package)."""
from typing import Literal

from edtest.bench.base import Bench, BenchIdentity
from edtest.bench.sim import SimBench
from edtest.checks.registry import CheckParams, register, result


class RigBench(Bench):
    """Stands in for a lab's rig: talks to its own 'hardware' (here the simulated plant)."""

    def __init__(self, rig, setup):
        self.rig = SimBench(setup)
        self.exchanges = 0
        self.identity = BenchIdentity(f"labrig:{rig}", f"Lab rig {rig} (third-party plug-in)",
                                      {"rig": rig})

    def exchange(self, cmd):
        self.exchanges += 1
        return self.rig.exchange(cmd)

    def extras(self):
        return {"labrig_exchanges": self.exchanges}


def open_rig(args, setup, request):
    return RigBench(args or "default", setup)


class ExchangeParams(CheckParams):
    type: Literal["labrig_exchanges"]
    min_count: int


@register("labrig_exchanges", ExchangeParams, needs_completed_run=False)
def exchanges(p, ctx):
    """The rig answered at least min_count command vectors."""
    n = ctx.record.extras.get("labrig_exchanges", 0)
    return result(p, n >= p.min_count, n, f">= {p.min_count}", "1", "exchanges with the rig")
'''


def install_lab_package(root: Path) -> Path:
    """Write the lab package as an installed distribution under ``root``; returns ``root``."""
    (root / "labrig").mkdir(parents=True)
    (root / "labrig" / "__init__.py").write_text(LAB_MODULE)
    info = root / "labrig_edtest-0.3.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: labrig-edtest\nVersion: 0.3\n")
    (info / "entry_points.txt").write_text(textwrap.dedent("""\
        [edtest.benches]
        labrig = labrig:open_rig

        [edtest.checks]
        labrig = labrig
        """))
    (info / "RECORD").write_text("")
    return root


@pytest.fixture
def lab(tmp_path, monkeypatch):
    root = install_lab_package(tmp_path / "site")
    monkeypatch.syspath_prepend(str(root))
    yield root
    for name in [m for m in sys.modules if m == "labrig" or m.startswith("labrig.")]:
        del sys.modules[name]


def short_plan(tmp_path: Path, min_count: int) -> Path:
    """ccbc_bus_quick.yaml cut to 20 s of bench time, with the lab's check and a shipped one."""
    plan = yaml.safe_load((REPO / "testplans" / "ccbc_bus_quick.yaml").read_text())
    plan["vehicle"] = str(REPO / "testplans" / plan["vehicle"])
    plan["termination"]["max_time_s"] = 20
    plan["checks"] = [
        {"name": "rig_answered", "type": "labrig_exchanges", "min_count": min_count},
        {"name": "winding_temperature", "type": "temperature", "part": "winding", "max_c": 150.0},
    ]
    plan["control"]["compare_without_preview"] = False
    # latencies given (as `edtest identify` printed them on sim): no identification run
    plan["control"].update(latency="given", speed_latency_s=0.047, torque_latency_s=0.060)
    plan["control"].pop("identify_s")
    plan.pop("torque_step", None)
    path = tmp_path / "rig_plan.yaml"
    path.write_text(yaml.safe_dump(plan, sort_keys=False))
    return path


def test_shipped_benches_and_checks_are_entry_points():
    assert {"sim", "virtual", "socketcan", "can"} <= set(benches())
    assert {"tracking", "energy", "efficiency", "dynamics", "limits"} <= set(check_modules())
    assert all(ep.dist is not None and ep.dist.name == "edtest"
               for ep in [*benches().values(), *check_modules().values()] if ep.name != "labrig")


@pytest.mark.parametrize("spec, bench, args", [
    ("sim", "sim", ""),
    ("virtual", "virtual", ""),
    ("virtual:lab", "virtual", "lab"),
    ("can0", "socketcan", "can0"),
    ("socketcan:can1", "socketcan", "can1"),
    ("pcan:PCAN_USBBUS1", "can", "pcan:PCAN_USBBUS1"),
    ("can:kvaser:0", "can", "kvaser:0"),
])
def test_bench_specs_dispatch_through_the_registry(spec, bench, args):
    ep, got = resolve_bench(spec)
    assert (ep.name, got) == (bench, args)


def test_unknown_bench_names_the_installed_ones():
    with pytest.raises(BenchConnectionError) as err:
        resolve_bench("avl:10.0.0.1")
    text = str(err.value)
    assert text.startswith("bench avl:10.0.0.1: python-can has no interface 'avl'")
    assert "no installed edtest bench is called 'avl' (installed: can, sim, socketcan, virtual" in text


def test_lab_package_is_found_only_through_importlib_metadata(lab):
    assert "labrig" not in sys.modules
    ep, args = resolve_bench("labrig:rig7")
    assert (ep.name, ep.value, args) == ("labrig", "labrig:open_rig", "rig7")
    assert ep.dist is not None and (ep.dist.name, ep.dist.version) == ("labrig-edtest", "0.3")
    rows = describe()
    assert ("edtest.benches", "labrig", "labrig:open_rig", "labrig-edtest 0.3") in rows
    assert ("edtest.checks", "labrig", "labrig", "labrig-edtest 0.3") in rows


def run_cli(args: list[str], lab_root: Path, cwd: Path) -> subprocess.CompletedProcess[str]:
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(lab_root), os.environ.get("PYTHONPATH", "")]))
    return subprocess.run([sys.executable, "-m", "edtest", *args], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=600)


@pytest.mark.slow
def test_edtest_plugins_lists_the_lab_package(lab, tmp_path):
    out = run_cli(["plugins"], lab, tmp_path)
    assert out.returncode == 0, out.stderr
    assert "edtest.benches:" in out.stdout and "edtest.checks:" in out.stdout
    assert "labrig     labrig:open_rig  [labrig-edtest 0.3]" in out.stdout
    assert "sim        edtest.bench.factory:sim_bench  [edtest " in out.stdout


@pytest.mark.slow
def test_a_plan_runs_on_the_third_party_bench(lab, tmp_path):
    """``edtest run --bench labrig:rig7``: the lab's bench drives the plan, its check judges it."""
    plan = short_plan(tmp_path, min_count=2000)
    out = run_cli(["run", str(plan), "--bench", "labrig:rig7", "--no-pdf", "--report-dir",
                   str(tmp_path / "reports")], lab, tmp_path)
    assert out.returncode == 0, out.stdout + out.stderr
    assert "on bench labrig:rig7" in out.stdout
    summary = json.loads(next((tmp_path / "reports").glob("*/summary.json")).read_text())
    text = json.dumps(summary)
    assert "Lab rig rig7 (third-party plug-in)" in text
    checks = {c["name"]: c for c in summary["checks"]}
    # 20 s of 10 ms steps = 2000 control steps: the first measurement before step 0, then one
    # exchange after each step but the last (the time limit stops it before it sends)
    assert checks["rig_answered"]["measured"] == 2000 and checks["rig_answered"]["passed"]
    assert checks["winding_temperature"]["passed"]
    assert summary["stop"]["code"] in ("MAX_TIME", 3) or "time limit" in json.dumps(summary["stop"])


@pytest.mark.slow
def test_the_lab_check_fails_for_the_right_reason(lab, tmp_path):
    plan = short_plan(tmp_path, min_count=5000)
    out = run_cli(["run", str(plan), "--bench", "labrig:rig7", "--no-pdf", "--report-dir",
                   str(tmp_path / "reports")], lab, tmp_path)
    assert out.returncode == 1
    assert "rig_answered: exchanges with the rig 2000 (limit >= 5000): FAIL" in out.stdout + out.stderr
