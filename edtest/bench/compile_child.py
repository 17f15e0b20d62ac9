"""``python -m edtest.bench.compile_child``: compile the simulated bench's kernel into its disk cache.

Run by :func:`edtest.bench.sim.compile_kernel` when the cache does not hold the kernel for the
argument types yet: the types come pickled on standard input, this process compiles (numba's
compiler then holds its memory here, not in the run) and exits; the run loads the cache.
"""

from __future__ import annotations

import pickle
import sys


def main() -> int:
    """Compile for the pickled argument types on standard input; exit 0 when done."""
    from edtest.bench.sim import compile_kernel

    types = pickle.loads(sys.stdin.buffer.read())
    compile_kernel(types, in_child=False)
    return 0


if __name__ == "__main__":
    sys.exit(main())
