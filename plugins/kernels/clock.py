"""A monotonic clock compiled code can read, where the platform has one.

numba code cannot call ``time.perf_counter_ns``, so single searches run in slices
and Python reads the clock between them. A batch of many short queries would pay
that round trip per query; instead its kernel reads ``clock_gettime`` itself
(:func:`now_ns`, through numba's external-function support: the C library is in
the process already). On Linux ``CLOCK_MONOTONIC`` is the clock behind
``time.perf_counter_ns``, so the kernel's readings and Python's compare directly.
Elsewhere :data:`HAVE_CLOCK` is false and callers keep to the sliced path.
"""

from __future__ import annotations

import sys

import numpy as np
from numba import njit, types
from numpy.typing import NDArray

__all__ = ["HAVE_CLOCK", "now_ns"]

#: ``CLOCK_MONOTONIC`` is 1 on Linux; other systems number their clocks otherwise.
#: 64-bit only: the timespec is read as two int64 fields.
HAVE_CLOCK = sys.platform == "linux" and sys.maxsize > 2**32
_CLOCK_MONOTONIC = 1

_clock_gettime = types.ExternalFunction("clock_gettime", types.int32(types.int32, types.voidptr))


@njit(cache=True, nogil=True)
def now_ns(scratch: NDArray[np.int64]) -> int:
    """``CLOCK_MONOTONIC`` in ns (``scratch``: two int64 slots for the timespec)."""
    _clock_gettime(_CLOCK_MONOTONIC, scratch.ctypes)  # type: ignore[call-overload]  # numba-typed
    ns: int = scratch[0] * 1_000_000_000 + scratch[1]
    return ns
