"""The C allocator held in one state, so a planner's time does not depend on what ran
before it.

glibc serves an allocation above its mmap threshold (128 KiB at first) with fresh
pages from ``mmap``, each faulted in on first touch, and returns them on ``free``.
Once such a block is freed it raises the threshold (to at most 32 MiB on 64-bit),
and later allocations of that size come from heap pages already faulted in. A
planner that allocates map-sized arrays on each call (ARA*, AD*, D*, D* Lite,
LPA*) therefore timed 2 to 8 times faster on random512-10-0 after another planner
had run than alone (``scripts/measure_allocator_state.py``).

:func:`hold_steady` sets both thresholds to the state a long-running process
reaches anyway (large blocks from the heap, freed memory kept for reuse), which
also switches glibc's adjustment off: every call then sees the same allocator. It
is a per-process setting, called by the measuring harness, the benchmark runner
and the service at start; elsewhere (musl, macOS, Windows) it does nothing. The
cost: up to :data:`TRIM_THRESHOLD` bytes of freed heap stay with the process
instead of going back to the OS.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import sys

__all__ = ["MMAP_THRESHOLD", "TRIM_THRESHOLD", "hold_steady", "is_steady"]

#: Allocations up to this size come from the heap (glibc's ceiling for the setting).
MMAP_THRESHOLD = 32 * 1024 * 1024
#: Free heap kept before glibc trims it back to the OS.
TRIM_THRESHOLD = 256 * 1024 * 1024

# mallopt's parameter numbers (malloc.h).
_M_TRIM_THRESHOLD, _M_MMAP_THRESHOLD = -1, -3

_steady = False


def hold_steady() -> bool:
    """Fix the allocator's thresholds (module docstring); ``True`` if they are set."""
    global _steady
    if _steady:
        return True
    if not sys.platform.startswith("linux"):
        return False
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
        mallopt = libc.mallopt
    except (OSError, AttributeError):  # not glibc (musl has no mallopt)
        return False
    mallopt.argtypes = [ctypes.c_int, ctypes.c_int]
    mallopt.restype = ctypes.c_int
    _steady = bool(mallopt(_M_MMAP_THRESHOLD, MMAP_THRESHOLD)) and bool(
        mallopt(_M_TRIM_THRESHOLD, TRIM_THRESHOLD)
    )
    return _steady


def is_steady() -> bool:
    """Whether :func:`hold_steady` has set the thresholds in this process."""
    return _steady
