"""SimBench: the compiled kernel and the Python path give identical records."""

from dataclasses import replace

import numpy as np
import pytest

from edtest.run.block import python_block
from edtest.vectors import CMD_ENABLE, MEAS_DC_VOLTAGE_V, N_MEAS
from edtest.bench.sim import SimBench, build_kernel
from edtest.control.system import make_control
from edtest.cycles import load_cycle
from edtest.params import REALISTIC_PLANT, TestSetup
from edtest.run.runner import demand_block
from edtest.signals import COL_MEAS_SPEED_RPM, N_CHANNELS
from edtest.vehicle import compute_demand

N = 3000  # 30 s of CCBC: the bus starts, accelerates and brakes


def ccbc_block(setup):
    d = compute_demand(load_cycle("CCBC").resample(setup.control.dt_s), setup.vehicle,
                       setup.conversion, setup.eds)
    return demand_block(d)[1500:1500 + N + 20].copy()


def run(setup, path, prepare=None):
    bench, control = SimBench(setup), make_control(setup)
    if prepare is not None:
        prepare(bench)
    control.meas[:] = bench.exchange(control.prepared_command())
    out = np.zeros((N, N_CHANNELS))
    block = ccbc_block(setup)
    if path == "compiled":
        result = bench.run_block(block, N, control, out)
    elif path == "python":
        result = python_block(bench, block, N, control, out)  # the generic loop, exchange()
    else:  # the kernel's own code, uncompiled
        from edtest.plant.delays import PATH_COMMAND, PATH_MEASUREMENT, jitter_units
        u_c = jitter_units(setup.delays.seed, PATH_COMMAND, bench.tick, N)
        u_m = jitter_units(setup.delays.seed, PATH_MEASUREMENT, bench.tick, N)
        result = build_kernel(lambda f: f)(block, N, control.model, control.state, control.meas,
                                           control.cmd, out, bench.model, bench.state, u_c, u_m,
                                           setup.control.dt_s)
    return result, out


@pytest.mark.parametrize("plant", ["ideal", "realistic"])
@pytest.mark.parametrize("mode", ["preview", "none"])
def test_compiled_kernel_and_python_path_identical(mode, plant):
    setup = replace(TestSetup(), control=replace(TestSetup().control, mode=mode),
                    bench_plant=replace(REALISTIC_PLANT, model=plant))
    (r1, a), (r2, b), (r3, c) = run(setup, "compiled"), run(setup, "python"), run(setup, "plain")
    assert r1 == r2 == r3 == (N, 0)
    assert np.array_equal(a, b) and np.array_equal(a, c)
    assert a[:, COL_MEAS_SPEED_RPM].max() > 500.0  # it really drove


def test_compiled_kernel_and_python_path_identical_with_thevenin_battery():
    """The Thevenin battery (RC pairs, pack temperature) in all three paths, bit for bit."""
    from edtest.params import PackThermal, TheveninParams

    th = TheveninParams(soc=(0.0, 0.5, 1.0), temp_c=(10.0, 40.0),
                        r0_ohm=((0.07, 0.05), (0.06, 0.045), (0.055, 0.04)),
                        r_ohm=((0.02, 0.03),) * 3, tau_s=((4.0, 70.0),) * 3,
                        thermal=PackThermal(2.0e5, 0.01, 25.0, 25.0))
    base = TestSetup()
    setup = replace(base, battery=replace(base.battery, model="thevenin", thevenin=th))
    (r1, a), (r2, b), (r3, c) = run(setup, "compiled"), run(setup, "python"), run(setup, "plain")
    assert r1 == r2 == r3 == (N, 0)
    assert np.array_equal(a, b) and np.array_equal(a, c)
    rint = run(TestSetup(), "compiled")[1]
    assert not np.array_equal(a, rint)  # the model made a difference


def test_seed_changes_the_jitter_only():
    a = run(TestSetup(), "compiled")[1]
    s2 = replace(TestSetup(), delays=replace(TestSetup().delays, seed=2))
    b = run(s2, "compiled")[1]
    assert not np.array_equal(a, b)
    assert np.abs(a - b).max(axis=0)[COL_MEAS_SPEED_RPM] < 5.0  # by a few rpm at most


def test_exchange_returns_a_copy_and_identity():
    bench = SimBench(TestSetup())
    cmd = make_control(TestSetup()).prepared_command()
    m1 = bench.exchange(cmd)
    m2 = bench.exchange(cmd)
    assert m1 is not m2 and m1.shape == (N_MEAS,)
    assert m1[MEAS_DC_VOLTAGE_V] == pytest.approx(672.0)
    assert bench.identity.kind == "sim" and bench.tick == 2


def test_safe_stop_disables():
    bench = SimBench(TestSetup())
    bench.safe_stop("test")
    assert bench.stop_reason == "test"
    buf = bench.state.cmd_buf
    assert buf[(bench.tick - 1) & (buf.shape[0] - 1), CMD_ENABLE] == 0.0


def test_realistic_plant_seed_changes_noise_and_jitter_only():
    base = replace(TestSetup(), bench_plant=REALISTIC_PLANT)
    a = run(base, "compiled")[1]
    again = run(base, "compiled")[1]
    b = run(replace(base, delays=replace(base.delays, seed=2)), "compiled")[1]
    assert np.array_equal(a, again)  # deterministic under the seed
    assert not np.array_equal(a, b)
    assert np.abs(a - b).max(axis=0)[COL_MEAS_SPEED_RPM] < 10.0


def test_compiled_plant_step_is_plant_step():
    from edtest.bench.sim import compiled_plant_step
    from edtest.plant.plant import make_plant, plant_step

    setup = replace(TestSetup(), bench_plant=REALISTIC_PLANT)
    cmd = make_control(setup).prepared_command()
    a = make_plant(setup.eds, setup.dyno, setup.delays, 0.01, cmd, setup.bench_plant)
    b = make_plant(setup.eds, setup.dyno, setup.delays, 0.01, cmd, setup.bench_plant)
    cmd = cmd.copy()
    cmd[CMD_ENABLE], cmd[0], cmd[1] = 1.0, 800.0, 600.0
    ma, mb = np.zeros(N_MEAS), np.zeros(N_MEAS)
    tick = compiled_plant_step()
    for k in range(300):
        plant_step(a[0], a[1], cmd, 0.3, 0.7, 0.01, ma)
        tick(b[0], b[1], cmd, 0.3, 0.7, 0.01, mb)
        assert np.array_equal(ma, mb), k
    assert np.array_equal(a[1].z, b[1].z)


def _far_turned(bench):
    """The rotor 6e6 rad on, as late in a depletion run: the ripple's angle is taken within a
    revolution from it, the encoder counts it whole."""
    from edtest.plant.realistic import Q_CPR, Z_COUNTS, Z_PHI
    from edtest.plant.sensors import encoder_counts

    bench.state.z[Z_PHI] = 6.0e6
    bench.state.z[Z_COUNTS] = encoder_counts(6.0e6, bench.model.q[Q_CPR])


@pytest.mark.slow
def test_realistic_plant_identical_with_a_far_turned_rotor():
    """Late in a depletion run the rotor angle is large: still bit for bit."""
    setup = replace(TestSetup(), bench_plant=REALISTIC_PLANT)
    runs = [run(setup, path, _far_turned) for path in ("compiled", "python", "plain")]
    assert all(r == (N, 0) for r, _ in runs)
    assert np.array_equal(runs[0][1], runs[1][1]) and np.array_equal(runs[0][1], runs[2][1])
    assert not np.array_equal(runs[0][1], run(setup, "compiled")[1])  # the angle mattered


def test_realistic_kernel_in_chunks_is_one_block():
    """Blocks of any size continue exactly (the sub-step loop's ring slots and sample phases are
    derived from the stored sub-step count at each tick)."""
    setup = replace(TestSetup(), bench_plant=REALISTIC_PLANT)
    (r1, whole) = run(setup, "compiled")
    bench, control = SimBench(setup), make_control(setup)
    control.meas[:] = bench.exchange(control.prepared_command())
    block = ccbc_block(setup)
    out = np.zeros((N, N_CHANNELS))
    k = 0
    for size in (1, 7, 13, 999, 2, 500):
        size = min(size, N - k)
        assert bench.run_block(block[k:], size, control, out[k:k + size]) == (size, 0)
        k += size
    assert python_block(bench, block[k:], N - k, control, out[k:]) == (N - k, 0)
    assert r1 == (N, 0) and np.array_equal(out, whole)


def test_each_compiled_function_guards_its_own_cache(tmp_path, monkeypatch):
    """The kernel and the plant tick share the cache folder: the stamp one of them wrote after a
    source change must not pass the other's stale cache (the plant tick of an older Q layout
    read garbage from the new parameter vector)."""
    import edtest.bench.sim as sim

    class Cache:
        cache_path = str(tmp_path)

        def __init__(self):
            self.flushed = 0

        def flush(self):
            self.flushed += 1

    def compiled(name):
        def py_func():
            pass
        py_func.__name__ = name
        return type("Dispatcher", (), {"py_func": py_func, "_cache": Cache()})()

    kernel, tick = compiled("_sim_loop"), compiled("_plant_tick")
    monkeypatch.setattr(sim, "_sources_hash", lambda: "old")
    sim._guard_cache(kernel)
    sim._guard_cache(tick)
    assert (kernel._cache.flushed, tick._cache.flushed) == (1, 1)
    monkeypatch.setattr(sim, "_sources_hash", lambda: "new")  # a source changed
    sim._guard_cache(kernel)
    sim._guard_cache(tick)
    assert (kernel._cache.flushed, tick._cache.flushed) == (2, 2)
    sim._guard_cache(tick)  # unchanged since: the cache is kept
    assert tick._cache.flushed == 2
