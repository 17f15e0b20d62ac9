"""The process's heap: freed channel-sized arrays go back to the system at once (glibc).

A depletion run's post-run passes (metrics, checks, figures, data files) read channels of 5 M
rows and make arrays of 1–44 MB, one after another. glibc serves an allocation above its mmap
threshold with its own mapping and unmaps it when freed; but the threshold is dynamic: each
freed mapping raises it to that size (up to 32 MiB), after which arrays of a few MB to 32 MB
come from the heap, where freed memory stays resident while anything above it is alive. Over
the passes the resident set then grows by the arrays freed, not by those in use (measured on the
main job: about 70 MB more at the peak). A fixed threshold (``mallopt(M_MMAP_THRESHOLD)``) turns
the adjustment off.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import sys

#: ``M_MMAP_THRESHOLD`` of glibc's ``mallopt`` (malloc.h).
_M_MMAP_THRESHOLD = -3
#: Allocations from this size on get their own mapping, returned to the system when freed.
MMAP_THRESHOLD_BYTES = 1 << 20

_done = False


def return_large_frees(threshold_bytes: int = MMAP_THRESHOLD_BYTES) -> bool:
    """Fix glibc's mmap threshold at ``threshold_bytes`` for this process (once).

    Parameters
    ----------
    threshold_bytes
        Size from which an allocation is mapped on its own, bytes.

    Returns
    -------
    bool
        True when it was set (Linux with glibc), False elsewhere (nothing changes).
    """
    global _done
    if _done:
        return True
    if not sys.platform.startswith("linux"):
        return False
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
        mallopt = libc.mallopt
    except (OSError, AttributeError):  # musl and others have no mallopt
        return False
    mallopt.argtypes = [ctypes.c_int, ctypes.c_int]
    mallopt.restype = ctypes.c_int
    _done = mallopt(_M_MMAP_THRESHOLD, int(threshold_bytes)) == 1
    return _done
