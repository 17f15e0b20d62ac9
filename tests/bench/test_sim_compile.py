"""The simulated bench's kernel: one compilation takes the record rows in every layout, and a
kernel the disk cache does not hold is compiled in a child process, then loaded from the cache."""

import json
import logging
import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest

import edtest.bench.sim as sim
from edtest.bench.sim import SimBench, compiled_kernel
from edtest.control.system import make_control
from edtest.cycles import load_cycle
from edtest.params import TestSetup
from edtest.run.runner import demand_block
from edtest.signals import N_CHANNELS
from edtest.vehicle import compute_demand

N = 400


def _rows(layout: str) -> np.ndarray:
    if layout == "C":  # the rows of a phase
        return np.zeros((N, N_CHANNELS))
    if layout == "F":  # a whole chunk of the streamed (column-major) buffer
        return np.zeros((N, N_CHANNELS), order="F")
    return np.zeros((N + 7, N_CHANNELS), order="F")[:N]  # a shorter chunk: a strided view


def test_rows_in_every_layout_share_one_compilation_and_give_the_same_record():
    setup = TestSetup()
    d = compute_demand(load_cycle("CCBC").resample(setup.control.dt_s), setup.vehicle,
                       setup.conversion, setup.eds)
    block = demand_block(d)[1500:1500 + N + 20].copy()
    records = []
    for layout in ("C", "F", "strided"):
        bench, control = SimBench(setup), make_control(setup)
        control.meas[:] = bench.exchange(control.prepared_command())
        out = _rows(layout)
        assert out.flags.c_contiguous == (layout == "C")
        assert bench.run_block(block, N, control, out) == (N, 0)
        records.append(np.array(out))
    assert np.array_equal(records[0], records[1]) and np.array_equal(records[0], records[2])
    assert records[0][:, 0].max() > 0.0  # it ran
    signatures = [sig for d in compiled_kernel().dispatchers() for sig in d.signatures]
    # every compilation types the rows as any layout; the default setup's types: one of them
    assert all(str(sig[sim._OUT_ARG]) == "array(float64, 2d, A)" for sig in signatures)
    assert len(signatures) == len(compiled_kernel().dispatchers()) >= 1


_COLD_RUN = textwrap.dedent("""
    import json, numpy as np
    from edtest.bench.sim import SimBench, compiled_kernel
    from edtest.control.system import make_control
    from edtest.params import TestSetup
    from edtest.signals import N_CHANNELS
    from edtest.control.system import N_DEMAND
    setup = TestSetup()
    bench, control = SimBench(setup), make_control(setup)
    block = np.zeros((60, N_DEMAND))
    steps, code = bench.run_block(block, 50, control, np.zeros((50, N_CHANNELS)))
    (kernel,) = compiled_kernel().dispatchers()
    print(json.dumps({"steps": steps, "hits": sum(kernel.stats.cache_hits.values()),
                      "misses": sum(kernel.stats.cache_misses.values())}))
""")


@pytest.mark.slow
def test_a_cold_cache_is_filled_by_a_child_and_the_run_loads_it(tmp_path):
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path)}  # an empty cache of its own
    done = subprocess.run([sys.executable, "-c", _COLD_RUN], env=env, capture_output=True,
                          text=True, timeout=900, check=False)
    assert done.returncode == 0, done.stderr[-2000:]
    result = json.loads(done.stdout.strip().splitlines()[-1])
    # the run's process compiled nothing: it loaded what the child wrote
    assert result["steps"] >= 1 and (result["hits"], result["misses"]) == (1, 0)
    assert len(list(tmp_path.rglob("edtest__sim_loop.*.compiled"))) == 1
    assert list(tmp_path.rglob("sim._sim_loop-*.nbi"))


def test_a_child_that_cannot_compile_is_logged_and_the_run_compiles_itself(monkeypatch, caplog):
    caplog.set_level(logging.INFO, logger="edtest.bench.sim")
    assert sim._compile_in_child(("not", "argument types")) is False  # the child exits 1
    assert "the child exited 1" in caplog.text
    monkeypatch.setattr(sys, "executable", "/nonexistent/python")
    assert sim._compile_in_child(()) is False
    assert "the child failed" in caplog.text
