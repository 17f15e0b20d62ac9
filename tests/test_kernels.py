"""Compiled kernels (edtest.kernels): a kernel the disk cache does not hold is compiled in a child
process, then loaded from the cache; the results are those of the plain function."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from edtest.report import effmap

#: The simulated bench's kernel (edtest.bench.sim): one block of steps.
_SIM_BLOCK = """
    import numpy as np
    from edtest.bench.sim import SimBench, compiled_kernel
    from edtest.control.system import N_DEMAND, make_control
    from edtest.params import TestSetup
    from edtest.signals import N_CHANNELS
    setup = TestSetup()
    bench, control = SimBench(setup), make_control(setup)
    steps, code = bench.run_block(np.zeros((60, N_DEMAND)), 50, control, np.zeros((50, N_CHANNELS)))
    assert steps >= 1
    (kernel,) = compiled_kernel().dispatchers()
"""
#: A report kernel (edtest.report.effmap): three operating points binned.
_BIN_KERNEL = """
    import numpy as np
    from edtest.report.effmap import _bin_kernel
    n, t = np.array([100.0, 900.0, 1500.0]), np.array([50.0, 400.0, -300.0])
    acc = np.zeros((3, 4, 4))
    _bin_kernel(n, t, n * t, 0.0, 1.0 / 500.0, -500.0, 1.0 / 250.0, acc)
    assert acc[0].sum() == 3.0
    kernel = _bin_kernel.dispatcher
"""
_COUNT = """
    import json
    print(json.dumps([sum(kernel.stats.cache_hits.values()),
                      sum(kernel.stats.cache_misses.values())]))
"""


def _cold_call(script: str, cache: Path) -> tuple[int, int]:
    """(cache hits, cache misses) of the kernel ``script`` calls, in a process of its own whose
    numba cache is the empty folder ``cache``."""
    env = {**os.environ, "NUMBA_CACHE_DIR": str(cache)}
    done = subprocess.run([sys.executable, "-c", textwrap.dedent(script + _COUNT)], env=env,
                          capture_output=True, text=True, timeout=900, check=False)
    assert done.returncode == 0, done.stderr[-2000:]
    hits, misses = json.loads(done.stdout.strip().splitlines()[-1])
    return hits, misses


@pytest.mark.slow
@pytest.mark.parametrize("script, name", [(_SIM_BLOCK, "_sim_loop"), (_BIN_KERNEL, "_bin_kernel")])
def test_a_kernel_the_cache_lacks_is_compiled_in_a_child_and_loaded(script, name, tmp_path):
    # the calling process compiled nothing: it loaded what the child wrote, once
    assert _cold_call(script, tmp_path) == (1, 0)
    assert len(list(tmp_path.rglob(f"edtest_{name}.*.compiled"))) == 1
    assert list(tmp_path.rglob(f"*.{name}-*.nbi"))


def test_the_kernel_gives_what_the_plain_function_gives():
    rng = np.random.default_rng(7)
    n, t = rng.uniform(0, 3000, 500), rng.uniform(-1500, 1500, 500)
    p = n * t
    a, b = np.zeros((3, 8, 8)), np.zeros((3, 8, 8))
    effmap._bin_kernel(n, t, p, 0.0, 8 / 3000.0, -1500.0, 8 / 3000.0, a)
    effmap._bin_kernel.dispatcher.py_func(n, t, p, 0.0, 8 / 3000.0, -1500.0, 8 / 3000.0, b)
    assert np.array_equal(a, b) and a[0].sum() == 500
