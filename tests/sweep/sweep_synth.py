"""Small sweep files for the tests, over the shipped one-cycle CCBC plan."""

from __future__ import annotations

from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
QUICK_PLAN = REPO / "testplans" / "ccbc_bus_quick.yaml"
SHIPPED_SWEEP = REPO / "testplans" / "sweeps" / "bus_payload_ratio.yaml"

#: Columns that differ between two runs of the same variant (who ran it, how long, where).
RUN_COLUMNS = ["wall_s", "cpu_s", "worker", "run_folder"]


def write_sweep(folder: Path, body: str, name: str = "sweep.yaml", plan: Path = QUICK_PLAN) -> Path:
    """A sweep file in ``folder`` over ``plan``; ``body`` is the YAML after ``plan:``."""
    path = folder / name
    path.write_text(f"title: test sweep\nplan: {plan}\n{body}", encoding="utf-8")
    return path


GRID_2X2 = """\
design: grid
parameters:
  vehicle.payload_kg: [0, 7500]
  vehicle.final_drive_ratio: [5.5, 7.5]
report:
  pdf: false
"""
