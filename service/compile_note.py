"""Whether this is a first run (numba's on-disk cache cold), and the one line the
CLI and the service say before they compile. Imports no web code."""

from __future__ import annotations

import os
import sys
from typing import Any, TextIO

__all__ = ["FIRST_COMPILE_S", "announce_compile", "kernel_cache_is_cold"]

#: Seconds a first compile of the nine built-ins took on two shared cores (measured
#: with an empty NUMBA_CACHE_DIR); the figure the first start announces.
FIRST_COMPILE_S = 120


def kernel_cache_is_cold() -> bool:
    """Whether numba's on-disk cache lacks the A* kernel (a first run on this machine)."""
    from gridpilot.plugins.kernels import best_first

    kernel: Any = best_first._best_first_kernel
    try:
        index = kernel._cache._cache_file._index_path
    except AttributeError:  # another numba layout: assume the cache may be cold
        return True
    return not os.path.exists(index)


def announce_compile(out: TextIO | None = None, seconds: int = FIRST_COMPILE_S) -> bool:
    """Print the first-run line if the cache is cold; whether it was printed."""
    if not kernel_cache_is_cold():
        return False
    print(
        f"compiling planner kernels, first run on this machine, about {seconds} s",
        file=out or sys.stderr,
        flush=True,
    )
    return True
