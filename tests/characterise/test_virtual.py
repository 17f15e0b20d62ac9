"""A characterisation through CAN frames to the bench emulator (``--bench virtual``)."""

from __future__ import annotations

import pytest

from pathlib import Path

import numpy as np

from char_synth import write_plan


@pytest.mark.slow
def test_a_small_sweep_runs_over_can_and_agrees_with_the_map_within_its_uncertainty(
        tmp_path: Path) -> None:
    from edtest.bench.factory import open_bench
    from edtest.characterise.analysis import analyse
    from edtest.characterise.run import run_characterisation
    from edtest.plan import load_plan

    plan = load_plan(write_plan(tmp_path, **{
        "characterisation.map.speeds_rpm": [1000, 2000],
        "characterisation.map.torque": {"fractions": [-0.5, 0.5]},
        "characterisation.map.settle.timeout_s": 6.0,
        "characterisation.external": None, "characterisation.continuous": None}))
    with open_bench("virtual", plan.to_setup(), log_dir=tmp_path) as bench:
        assert bench.identity.kind != "sim"
        rec = run_characterisation(plan, bench, meta=plan.meta())
    assert not rec.stop.aborted, rec.stop.message
    a = analyse(rec)
    v = a.nominal
    assert len(v.points) == 4
    u = np.array([p.measured.u_efficiency_pct for p in v.points])
    # the CAN signals' resolution is a real bench's error: small, and inside the uncertainty
    assert np.all(np.abs(v.declared_diff_pts) <= u)
