"""The simulated bench's kernel: one compilation takes the record rows in every layout; a child
that cannot compile it is logged (the cold-cache test: tests/test_kernels.py)."""

import logging
import sys

import numpy as np

import edtest.bench.sim as sim
from edtest.bench.sim import SimBench, compiled_kernel
from edtest.control.system import make_control
from edtest.cycles import load_cycle
from edtest.kernels import compile_in_child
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




def test_a_child_that_cannot_compile_is_logged_and_the_run_compiles_itself(monkeypatch, caplog):
    caplog.set_level(logging.INFO, logger="edtest.kernels")
    child = ["edtest.kernels", "edtest.bench.sim", "KERNEL"]  # what KERNEL.compile runs
    assert compile_in_child(child, ("not", "argument types")) is False  # the child exits 1
    assert "the child exited 1" in caplog.text
    monkeypatch.setattr(sys, "executable", "/nonexistent/python")
    assert compile_in_child(child, ()) is False
    assert "the child failed" in caplog.text
