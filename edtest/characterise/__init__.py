"""edtest.characterise: the steady-state characterisation of a drive system (GB/T 18488, ECE R85).

The ``kind: characterisation`` plans' pipeline, between the bench and the report:

- :mod:`~edtest.characterise.grid`: the operating points (envelope skipping, serpentine order);
- :mod:`~edtest.characterise.driver`: set-points through the Bench interface (ramps, holds);
- :mod:`~edtest.characterise.measure`: settle criterion, measuring window, uncertainty;
- :mod:`~edtest.characterise.sweep`: the sequence (preconditioning, cool-down, map sweep,
  external characteristic, continuous-power search);
- :mod:`~edtest.characterise.run`: one characterisation on an open bench -> ``CharRecord``;
- :mod:`~edtest.characterise.zone`: the measured field, the high-efficiency zone;
- :mod:`~edtest.characterise.analysis`: per-voltage results and the summary metrics;
- :mod:`~edtest.characterise.mapfile`: the measured map as an ``eds.efficiency_map_file`` CSV.
"""
