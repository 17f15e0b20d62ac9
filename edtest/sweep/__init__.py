"""Design-space sweeps: one plan's keys varied over a grid or a Latin hypercube, run on Dask.

>>> from edtest.sweep import run_sweep
>>> outcome = run_sweep("testplans/sweeps/bus_payload_ratio.yaml", report_dir=Path("reports"))
>>> outcome.table          # reports/bus_payload_ratio/results.parquet, a row per variant

Modules, in pipeline order: ``model`` (the sweep file, strict, file:line errors), ``variants``
(the design, each variant validated as a plan, its key), ``execute`` (Dask LocalCluster, a
``distributed`` scheduler, or a plain loop), ``worker`` (one variant on the simulated bench, as
a row), ``table`` (journal and Parquet), ``progress``, ``analysis`` (pass map, Pareto front,
sensitivity), ``report`` (HTML/PDF), ``cli`` (``edtest sweep``).
"""

from edtest.sweep.model import Sweep, load_sweep
from edtest.sweep.run import SweepOutcome, run_sweep
from edtest.sweep.variants import Variant, build_variants

__all__ = ["Sweep", "SweepOutcome", "Variant", "build_variants", "load_sweep", "run_sweep"]
