"""Metrics computed from a finished :class:`~edtest.record.RunRecord`.

``compute_metrics(record) -> dict[str, Metric]`` is the entry point (``edtest.metrics.core``).
The helpers the checks call are re-exported here:

- :func:`speed_band` / :func:`band_following`, :func:`excursions_within` (``tracking``);
- :func:`region_efficiency_of` / :func:`region_efficiency` (``efficiency``);
- :func:`j2951_of` / :func:`j2951` (``j2951``);
- :func:`torque_step_response` / :func:`step_response`, :func:`torque_fluctuation_of`
  (``dynamics``);
- :func:`weighted_consumption_of` (``segments``); :func:`peaks` (``limits``).
"""

from __future__ import annotations

from edtest.metrics._arrays import Columns
from edtest.metrics.band import BandResult, band_following, speed_band
from edtest.metrics.core import compute_metrics
from edtest.metrics.dynamics import (
    StepResponse,
    TorqueFluctuation,
    step_response,
    torque_fluctuation,
    torque_fluctuation_of,
    torque_step_response,
)
from edtest.metrics.efficiency import (
    RegionEfficiency,
    region_columns,
    region_efficiency,
    region_efficiency_of,
)
from edtest.metrics.j2951 import J2951Result, j2951, j2951_of
from edtest.metrics.limits import Peaks, peaks
from edtest.metrics.metric import Metric
from edtest.metrics.segments import WeightedConsumption, weighted_consumption_of
from edtest.metrics.tracking import ExcursionVerdict, excursions_within
