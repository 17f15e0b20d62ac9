"""SimBench: the simulated plant behind the ``Bench`` interface, far faster than real time.

``exchange`` steps the plant (``edtest.plant.plant.plant_step``) once, in Python: the path the
generic loop (``edtest.run.block.python_block``) uses, and what a test can compare against. ``run_block`` runs
the same control step and the same plant step for a whole block of steps in ONE compiled numba
kernel (``_sim_loop``: no per-step Python), which is where the simulated bench gets its speed.
Both paths draw the same jitter for the same tick, so they give identical records.

The kernel is compiled on first use and cached on disk (``cache=True``). numba checks only the
kernel's own file for changes, not the plant and control modules it inlines, so a hash of those
sources (:func:`kernel_sources`: this module and the ``edtest`` modules it imports, transitively)
is kept beside the cache and a changed source flushes it (``_guard_cache``).

When the cache does not hold the kernel yet (the first run after an install or a change of its
sources), it is compiled in a child process that writes the cache, and this process loads it
from there (:func:`edtest.kernels.load_or_compile`): numba's compiler keeps about 60 MB alive in
the process that compiled (measured on the main job: the run's peak 574 -> 516 MB), which the
run then carried to its end. If the child cannot run, the kernel is compiled here.

Speed: the kernel and the compiled plant tick are compiled without numba's reference counting
(``JIT_OPTIONS``: ``_nrt=False``). The loop allocates nothing (every array comes from the caller,
who holds it for the call), so reference counting is pure overhead, and it was most of the
kernel's time: every array of the namedtuple arguments (``ControlConstants``, ``PlantConstants``,
``PlantState``: 22 arrays) was incref'd and decref'd, with atomic instructions, at every call of
a step function, several times per step. Without it the results are the same bits (only memory
bookkeeping is left out); code that allocates inside the kernel fails to compile, loudly.
"""

from __future__ import annotations

import ast
import hashlib
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numba
import numpy as np

from edtest.bench.base import Bench, BenchIdentity
from edtest.control.system import ControlSystem, control_step, make_control
from edtest.kernels import load_or_compile
from edtest.params import TestSetup
from edtest.plant.delays import PATH_COMMAND, PATH_MEASUREMENT, JitterSource
from edtest.plant.plant import X, make_plant, plant_step
from edtest.vectors import CMD_ENABLE, CMD_SPEED_RPM, CMD_TORQUE_NM, MEAS_SPEED_RPM, N_MEAS

_PACKAGE = Path(__file__).resolve().parent.parent
#: The kernel's own module (relative to the package): the sources walk starts here.
_KERNEL_MODULE = "bench/sim.py"


def _sim_loop(demand: np.ndarray, n_steps: int, cm, cs: np.ndarray, meas: np.ndarray,
              cmd: np.ndarray, out: np.ndarray, pm, ps, u_cmd: np.ndarray, u_meas: np.ndarray,
              dt_s: float) -> tuple[int, int]:
    """The closed loop for a block: control step, then one plant tick, ``n_steps`` times.

    Plain Python; ``build_kernel(numba.njit)`` compiles it, ``build_kernel(lambda f: f)`` runs it
    uncompiled (the same code, for the speed comparison).
    """
    for k in range(n_steps):
        code = control_step(k, demand, cm, cs, meas, cmd, out[k])
        if code != 0:
            return k + 1, code
        plant_step(pm, ps, cmd, u_cmd[k], u_meas[k], dt_s, meas)
    return n_steps, 0


def _plant_tick(pm, ps, cmd: np.ndarray, u_cmd: float, u_meas: float, dt_s: float,
                meas: np.ndarray) -> None:
    """One plant tick (``plant_step``), as its own function for ``compiled_plant_step``."""
    plant_step(pm, ps, cmd, u_cmd, u_meas, dt_s, meas)


def build_kernel(jit: Callable[[Callable], Callable]) -> Callable:
    """The block loop wrapped by ``jit`` (``numba.njit(cache=True)`` or the identity)."""
    return jit(_sim_loop)


def _module_imports(body: list[ast.stmt]) -> Iterator[str]:
    """Dotted names an ``edtest`` module imports when it is loaded (not inside functions, not
    under ``if TYPE_CHECKING``): the modules whose code the kernel can inline."""
    for node in body:
        if isinstance(node, ast.Import):
            yield from (a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and not node.level:
            yield node.module
            yield from (f"{node.module}.{a.name}" for a in node.names)
        elif isinstance(node, ast.If) and "TYPE_CHECKING" not in ast.unparse(node.test):
            yield from _module_imports(node.body + node.orelse)
        elif isinstance(node, ast.Try):
            yield from _module_imports(node.body + node.orelse + node.finalbody
                                       + [s for h in node.handlers for s in h.body])


def kernel_sources(root: Path = _PACKAGE) -> tuple[str, ...]:
    """The package's source files the compiled kernel is built from, relative to ``root``, sorted.

    ``bench/sim.py`` and every ``edtest`` module it imports at load time, transitively (read with
    :mod:`ast`, nothing is imported): the plant and control step functions the kernel inlines and
    the constants they read. numba checks only the kernel's own file, so these are what
    :func:`_sources_hash` covers.

    Parameters
    ----------
    root
        The ``edtest`` package folder (the installed one by default).
    """
    found: set[str] = set()
    todo = [_KERNEL_MODULE]
    while todo:
        rel = todo.pop()
        if rel in found:
            continue
        found.add(rel)
        tree = ast.parse((root / rel).read_text(encoding="utf-8"), filename=rel)
        for name in _module_imports(tree.body):
            parts = name.split(".")
            if parts[0] != "edtest":
                continue
            stem = "/".join(parts[1:])
            for candidate in (f"{stem}.py", f"{stem}/__init__.py" if stem else "__init__.py"):
                if (root / candidate).is_file():
                    todo.append(candidate)
                    break
    return tuple(sorted(found))


def _sources_hash(root: Path = _PACKAGE) -> str:
    """SHA-256 over :func:`kernel_sources` (each file's relative path and bytes, in order), hex."""
    digest = hashlib.sha256()
    for rel in kernel_sources(root):
        digest.update(rel.encode())
        digest.update(b"\0")
        digest.update((root / rel).read_bytes())
    return digest.hexdigest()


def _guard_cache(kernel: Callable) -> None:
    """Flush the kernel's disk cache when any inlined source changed since it was written."""
    cache = getattr(kernel, "_cache", None)
    path = getattr(cache, "cache_path", None)
    if not path:
        return
    # one stamp per compiled function: the kernel and the plant tick share the cache folder,
    # and a stamp the one wrote must not pass the other's stale cache
    name = getattr(getattr(kernel, "py_func", None), "__name__", "kernel")
    stamp = Path(path) / f"edtest_{name}.sha256"
    current = _sources_hash()
    try:
        if not stamp.is_file() or stamp.read_text().strip() != current:
            cache.flush()
            for marker in stamp.parent.glob(f"edtest_{name}.*.compiled"):
                marker.unlink()
            stamp.parent.mkdir(parents=True, exist_ok=True)
            stamp.write_text(current)
    except OSError:  # a read-only install: numba then falls back to its own cache dir
        pass


#: numba options of the kernel and the plant tick (see the module docstring: no NRT).
JIT_OPTIONS: dict[str, Any] = {"cache": True, "error_model": "numpy", "_nrt": False}

#: Position of the record rows (``out``) among the kernel's arguments.
_OUT_ARG = 6


class _AnyLayoutKernel:
    """The compiled block loop, one compilation whatever the layout of the record rows.

    numba compiles a function once per set of argument types, and an array's type includes its
    layout: the rows of a phase (C order), a whole chunk of the streamed buffer (column-major,
    F) and the shorter last chunk of a cycle (a strided view, A) compiled the whole loop three
    times on the first run after an install. Here the rows are typed as any layout ('A',
    strided access, which a row of a column-major buffer needs anyway; the kernel's speed is
    the same): one compilation for each set of the other arguments' types takes them all.
    """

    def __init__(self) -> None:
        self._by_types: dict[tuple[Any, ...], Callable] = {}

    def __call__(self, *args: Any) -> tuple[int, int]:
        types = [numba.typeof(a) for a in args]
        types[_OUT_ARG] = types[_OUT_ARG].copy(layout="A")
        key = tuple(types)
        kernel = self._by_types.get(key)
        if kernel is None:
            kernel = self.compile(key)
        return kernel(*args)

    def compile(self, types: tuple[Any, ...], *, in_child: bool = True) -> Callable:
        """The block loop compiled for argument ``types`` only, or loaded from the disk cache
        (in a child process first when the cache does not hold it: ``in_child``)."""
        kernel: Any = build_kernel(numba.njit(**JIT_OPTIONS))  # a numba Dispatcher
        _guard_cache(kernel)
        load_or_compile(kernel, types, (_sources_hash(), types), (__name__, "KERNEL"),
                        in_child=in_child)
        kernel.disable_compile()  # C, F and strided rows all take this one compilation
        self._by_types[types] = kernel
        return kernel

    def dispatchers(self) -> list[Any]:
        """The numba dispatchers compiled so far, one per set of argument types."""
        return list(self._by_types.values())


#: The compiled block loop of this process (its child compiles through it too).
KERNEL = _AnyLayoutKernel()


def compiled_kernel() -> Callable:
    """The compiled block loop (compiled, or loaded from the cache, on first call;
    :class:`_AnyLayoutKernel`)."""
    return KERNEL


_PLANT_TICK: Callable | None = None


def compiled_plant_step() -> Callable:
    """``plant_step`` compiled on its own, for a caller that steps the plant one tick at a time
    from Python (the CAN bench emulator): the same code as the kernel's, far faster than
    running it uncompiled; cached on disk under the same source guard as the kernel."""
    global _PLANT_TICK
    if _PLANT_TICK is None:
        tick = numba.njit(**JIT_OPTIONS)(_plant_tick)
        _guard_cache(tick)
        _PLANT_TICK = tick
    return _PLANT_TICK


class SimBench(Bench):
    """The simulated bench: dyno system, EDS, battery simulator, thermal model and delays.

    Parameters
    ----------
    setup
        The test setup; the plant uses ``eds``, ``dyno``, ``delays`` (true values),
        ``control.dt_s`` (one plant tick per control step) and the battery's initial state.
    """

    def __init__(self, setup: TestSetup) -> None:
        self.setup = setup
        self.dt_s = setup.control.dt_s
        prepared = make_control(setup).prepared_command()
        self.model, self.state = make_plant(setup.eds, setup.dyno, setup.delays, self.dt_s,
                                            prepared, setup.bench_plant)
        self.seed = setup.delays.seed
        self.stop_reason: str | None = None
        self._meas = np.zeros(N_MEAS, dtype=np.float64)
        self._jitter = JitterSource(setup.delays.seed)
        d = setup.delays
        self.identity = BenchIdentity(
            kind="sim",
            description=f"simulated bench: {setup.eds.name}, dyno {setup.dyno.speed_bandwidth_hz:g} "
                        f"Hz speed loop, battery {setup.battery.capacity_wh / 1000:g} kWh",
            details={
                "command_delay_s": f"{d.command_delay_s:g}",
                "measurement_delay_s": f"{d.measurement_delay_s:g}",
                "jitter_s": f"{d.jitter_s:g}",
                "seed": str(d.seed),
                "torque_t90_s": f"{setup.eds.torque_t90_s:g}",
                "efficiency_map": setup.eds.efficiency_map_file,
            },
        )

    @property
    def tick(self) -> int:
        """Plant ticks run so far."""
        return int(self.state.x[X.TICK])

    def exchange(self, cmd: np.ndarray) -> np.ndarray:
        """Step the plant one tick with ``cmd``; the measurement at the tick's end (a copy)."""
        u_c = self._jitter.at(PATH_COMMAND, self.tick)
        u_m = self._jitter.at(PATH_MEASUREMENT, self.tick)
        plant_step(self.model, self.state, np.asarray(cmd, dtype=np.float64), u_c, u_m,
                   self.dt_s, self._meas)
        return self._meas.copy()

    def run_block(self, demand: np.ndarray, n_steps: int, control: ControlSystem,
                  out: np.ndarray) -> tuple[int, int]:
        """``Bench.run_block`` in one compiled kernel (same step functions, same results)."""
        tick0 = self.tick
        u_cmd = self._jitter.span(PATH_COMMAND, tick0, n_steps)
        u_meas = self._jitter.span(PATH_MEASUREMENT, tick0, n_steps)
        steps, code = compiled_kernel()(
            np.ascontiguousarray(demand, dtype=np.float64), n_steps, control.model,
            control.state, control.meas, control.cmd, out, self.model, self.state, u_cmd,
            u_meas, self.dt_s)
        return int(steps), int(code)

    def snapshot(self) -> dict[str, Any]:
        """The plant's state arrays (integrators, delay lines): a resumed run continues exactly."""
        return {name: arr.copy() for name, arr in zip(self.state._fields, self.state, strict=False)}

    def restore(self, state: dict[str, Any] | None) -> bool:
        """Load a :meth:`snapshot` into the plant (same plan: same array shapes)."""
        if not state:
            return False
        for name, arr in zip(self.state._fields, self.state, strict=False):
            arr[...] = np.asarray(state[name], dtype=np.float64).reshape(arr.shape)
        return True

    def safe_stop(self, reason: str) -> None:
        """Disable the EDS and the dyno (one tick with enable 0); keep the reason."""
        self.stop_reason = reason
        buf = self.state.cmd_buf
        cmd = buf[(self.tick - 1) & (buf.shape[0] - 1)].copy()  # the last command sent
        cmd[CMD_SPEED_RPM] = 0.0
        cmd[CMD_TORQUE_NM] = 0.0
        cmd[CMD_ENABLE] = 0.0
        self.exchange(cmd)

    def speed_rpm(self) -> float:
        """True (undelayed) motor speed, rpm: for tests."""
        return float(self.state.out_now[MEAS_SPEED_RPM])
