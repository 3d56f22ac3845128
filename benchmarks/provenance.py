"""What a sweep is recorded with: versions, the machine, and its progress on screen."""

from __future__ import annotations

import os
import platform
import sys
import time
from collections.abc import Sequence
from importlib import metadata
from typing import Any, TextIO

from gridpilot.plugins.registry import Registry

__all__ = ["Progress", "provenance"]


def _cpu_model() -> str:
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as fh:
            for line in fh:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def _version(dist: str) -> str:
    try:
        return metadata.version(dist)
    except metadata.PackageNotFoundError:
        return "?"


def provenance(registry: Registry, planners: Sequence[str]) -> dict[str, Any]:
    """Versions and machine facts a sweep is recorded with."""
    import numba
    import numpy

    return {
        "gridpilot_version": _version("gridpilot"),
        "python": sys.version.split()[0],
        "numpy": numpy.__version__,
        "numba": numba.__version__,
        "platform": platform.platform(),
        "cpu_model": _cpu_model(),
        "cpu_count": os.cpu_count(),
        "planners": {
            n: {
                "version": registry.planners[n].planner.version,
                "distribution": registry.planners[n].distribution,
                "distribution_version": registry.planners[n].distribution_version,
            }
            for n in planners
        },
    }


class Progress:
    """tqdm on a terminal, a plain line every few seconds otherwise."""

    def __init__(self, total: int, initial: int, label: str, stream: TextIO) -> None:
        self.total, self.done, self.label, self.stream = total, initial, label, stream
        self.initial = initial
        self.t0 = time.monotonic()
        self.last = 0.0
        self.bar: Any = None
        if stream.isatty():
            from tqdm import tqdm

            self.bar = tqdm(total=total, initial=initial, desc=label, unit="run", file=stream)

    def update(self, status: str) -> None:
        self.done += 1
        if self.bar is not None:
            self.bar.update(1)
            self.bar.set_postfix_str(status, refresh=False)
            return
        now = time.monotonic()
        if now - self.last >= 5.0 or self.done == self.total:
            self.last = now
            elapsed = now - self.t0
            new = self.done - self.initial
            left = self.total - self.done
            eta = f", ETA {elapsed / new * left:.0f} s" if new and left else ""
            print(
                f"[{self.label}] {self.done}/{self.total} runs ({elapsed:.0f} s{eta})",
                file=self.stream,
                flush=True,
            )

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
