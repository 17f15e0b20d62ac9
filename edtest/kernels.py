"""Compiled numba kernels, cached on disk and compiled in a child process the first time.

numba's compiler keeps tens of MB alive in the process that compiled a function (measured on the
main job: the simulated bench's kernel, 58 MB; the report's three small kernels, about 20 MB),
and a run would carry them to its end. So a kernel the disk cache does not hold yet for the
argument types of a call is compiled in a child process, which writes the cache and exits, and
this process loads the compilation from the cache. A marker file beside the cache
(:func:`marker_path`) says which types a child compiled, for which sources and numba; if the
child cannot run, the kernel is compiled here (the results are the same).

- :func:`cached_kernel` declares such a kernel (``@cached_kernel()`` instead of
  ``@numba.njit(cache=True)``).
- :func:`load_or_compile` is the step both it and the simulated bench's kernel
  (:mod:`edtest.bench.sim`) take for a new set of types; the child is
  ``python -m edtest.kernels MODULE NAME``, NAME an object of MODULE with
  ``compile(types, in_child=False)``.
"""

from __future__ import annotations

import functools
import hashlib
import importlib
import logging
import pickle
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numba

#: Longest wait for a child compiling a kernel, s (about 10 s for the simulated bench's).
CHILD_TIMEOUT_S = 600.0

_log = logging.getLogger(__name__)


def marker_path(dispatcher: Any, parts: tuple[Any, ...]) -> Path | None:
    """The marker file saying the disk cache of ``dispatcher`` holds the compilation that
    ``parts`` identify (with numba's and Python's versions), or None when the cache has no
    folder of its own."""
    path = getattr(getattr(dispatcher, "_cache", None), "cache_path", None)
    if not path:
        return None
    name = getattr(getattr(dispatcher, "py_func", None), "__name__", "kernel")
    key = "\0".join(str(p) for p in (numba.__version__, sys.version, *parts)).encode()
    return Path(path) / f"edtest_{name}.{hashlib.sha256(key).hexdigest()[:16]}.compiled"


def touch(marker: Path | None) -> None:
    """Create ``marker`` (nothing when it cannot be written: the next run compiles again)."""
    if marker is not None:
        try:
            marker.touch()
        except OSError:
            pass


def compile_in_child(module_args: list[str], types: tuple[Any, ...]) -> bool:
    """Run ``python -m MODULE_ARGS...`` with the pickled argument ``types`` on its standard
    input, to compile a kernel into its disk cache; False (logged) when the child could not
    (the caller then compiles in this process)."""
    _log.info("compiling %s once, in a child process", " ".join(module_args[1:]) or module_args[0])
    try:
        done = subprocess.run([sys.executable, "-m", *module_args], input=pickle.dumps(types),
                              capture_output=True, timeout=CHILD_TIMEOUT_S, check=False)
    except (OSError, subprocess.SubprocessError) as error:
        _log.warning("the kernel is compiled in this process: the child failed (%s)", error)
        return False
    if done.returncode != 0:
        tail = done.stderr.decode(errors="replace").strip().splitlines()[-1:] or [""]
        _log.warning("the kernel is compiled in this process: the child exited %d (%s)",
                     done.returncode, tail[0])
        return False
    return True


def load_or_compile(dispatcher: Any, types: tuple[Any, ...], parts: tuple[Any, ...],
                    child: tuple[str, str], *, in_child: bool = True) -> None:
    """Compile ``dispatcher`` for ``types``, or load it from its disk cache: when the marker of
    ``parts`` (:func:`marker_path`) is missing, first in the child ``child`` (module, object
    name; ``in_child``), then here, from the cache that child wrote."""
    marker = marker_path(dispatcher, parts)
    if in_child and marker is not None and not marker.is_file():
        compile_in_child(["edtest.kernels", *child], types)
    dispatcher.compile(types)
    touch(marker)


class CachedKernel:
    """A numba kernel (``njit(cache=True)``) whose first compilation for a set of argument types
    happens in a child process (see the module docstring). Called like the function."""

    def __init__(self, func: Callable[..., Any], options: dict[str, Any]) -> None:
        self.dispatcher: Any = numba.njit(cache=True, **options)(func)
        self.module, self.name = func.__module__, func.__name__
        self._source = Path(func.__code__.co_filename)
        self._ready: set[tuple[Any, ...]] = set()
        functools.update_wrapper(self, func)

    def __call__(self, *args: Any) -> Any:
        types = tuple(numba.typeof(a) for a in args)
        if types not in self._ready:
            self.compile(types)
        return self.dispatcher(*args)

    def compile(self, types: tuple[Any, ...], *, in_child: bool = True) -> None:
        """Compile (or load from the cache) for ``types``; in a child first when the cache does
        not hold it (``in_child``)."""
        try:
            source = hashlib.sha256(self._source.read_bytes()).hexdigest()
        except OSError:
            source = ""
        load_or_compile(self.dispatcher, types, (source, self.module, self.name, types),
                        (self.module, self.name), in_child=in_child)
        self._ready.add(types)


def cached_kernel(**options: Any) -> Callable[[Callable[..., Any]], CachedKernel]:
    """Decorator: the function as a :class:`CachedKernel` (numba ``options`` beside
    ``cache=True``, e.g. ``nogil=True``)."""
    return lambda func: CachedKernel(func, options)


def main(argv: list[str] | None = None) -> int:
    """``python -m edtest.kernels MODULE NAME``: compile kernel NAME of MODULE (an object with
    ``compile(types, in_child=False)``) for the pickled argument types on standard input; exit 0
    when done."""
    module, name = (argv or sys.argv[1:])[:2]
    kernel = getattr(importlib.import_module(module), name)
    kernel.compile(pickle.loads(sys.stdin.buffer.read()), in_child=False)
    return 0


if __name__ == "__main__":
    sys.exit(main())
