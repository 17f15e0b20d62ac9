"""The characterisation on the realistic plant: the EDS is no longer exactly its declared map.

The realistic simulated EDS (edtest.plant.eds_losses) has no-load losses, torque ripple, a winding
resistance that follows the winding temperature and noisy, quantised sensors; the declared map
knows none of that. The measured map must show it (a procedure that returns the declared map
whatever the plant does would pass every test run on the ideal plant).
"""

from __future__ import annotations

import pytest

from pathlib import Path

from char_synth import run_plan, write_plan


@pytest.mark.slow
def test_the_measured_map_departs_from_the_declared_one_on_the_realistic_plant(tmp_path: Path) -> None:
    _, _, ideal = run_plan(write_plan(tmp_path, "ideal.yaml"))
    _, _, real = run_plan(write_plan(tmp_path, "real.yaml", realistic=True))
    assert ideal.metrics["map_vs_declared_max_abs_pts"].value < 1e-9
    mean = real.metrics["map_vs_declared_mean_abs_pts"].value
    largest = real.metrics["map_vs_declared_max_abs_pts"].value
    # a bench EDS differs from its data sheet by tenths of a point, a few at light load
    assert 0.05 < mean < 2.0 and mean < largest < 5.0
    # and by more than the instruments' uncertainty at some points: the comparison can fail
    assert real.metrics["map_vs_declared_beyond_uncertainty"].value >= 1
