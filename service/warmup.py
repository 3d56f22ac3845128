"""Kernel compilation at start, in the background, planner by planner.

The service accepts connections at once; :class:`Warmup` compiles (warms) the
planners behind it and records each one's state, which ``/readyz`` reports
("compiling 3 of 9 planners") and the plan path checks: a plan for a planner still
compiling is a 503 problem with ``Retry-After`` (:class:`PlannerCompilingError`),
never a request that stalls for a minute.

On a first run (numba's on-disk cache empty) and with more than one core, the
compiling is done by helper processes in parallel (numba compiles holding the
GIL, so threads would not help); each writes the on-disk cache, and the service
then loads the planner from it, which takes a fraction of a second. With a warm
cache the service warms the planners itself, one after the other.
"""

from __future__ import annotations

import logging
import multiprocessing
import threading
import time
from collections.abc import Sequence
from multiprocessing.process import BaseProcess
from multiprocessing.queues import Queue
from typing import Any

from gridpilot.plugins.registry import Registry
from gridpilot.service.compile_note import kernel_cache_is_cold
from gridpilot.service.problems import PlannerCompilingError
from gridpilot.service.worker import load_planners, warm_planner

__all__ = ["COMPILING", "READY", "Warmup"]

log = logging.getLogger("gridpilot.warmup")

READY = "ok"
COMPILING = "compiling"


def _compile_in_child(extra: Sequence[str], names: Sequence[str], out: Queue[Any]) -> None:
    registry = load_planners(extra)
    for name in names:
        info = registry.planners.get(name)
        out.put((name, warm_planner(info.planner) if info is not None else "not installed"))


def _first(name: str) -> tuple[bool, str]:
    # A* first: the reference planner, the one a new user tries first.
    return name != "astar", name


class Warmup:
    """The compile state of every planner of ``registry`` (see the module docstring)."""

    def __init__(
        self,
        registry: Registry,
        *,
        enabled: bool,
        processes: int,
        extra_planners: Sequence[str] = (),
    ) -> None:
        self.registry = registry
        self.enabled = enabled
        self.processes = processes
        self._extra = tuple(extra_planners)
        names = sorted(registry.planners, key=_first)
        self.state: dict[str, str] = {n: COMPILING if enabled else READY for n in names}
        self._done = threading.Event()
        self._children: list[BaseProcess] = []
        self._closed = False
        self.started_at = time.monotonic()
        self.finished_at: float | None = None
        if not enabled:
            self._done.set()
            self.finished_at = self.started_at

    # -- state -------------------------------------------------------------------

    @property
    def report(self) -> dict[str, str]:
        """``{planner: "ok" | "compiling" | error}``."""
        return dict(self.state)

    @property
    def pending(self) -> list[str]:
        return [n for n, s in self.state.items() if s == COMPILING]

    @property
    def done(self) -> bool:
        return self._done.is_set()

    def wait(self, timeout: float | None = None) -> bool:
        """Block until every planner is warm (or failed); ``False`` on timeout."""
        return self._done.wait(timeout)

    def check(self, name: str) -> None:
        """Raise :class:`PlannerCompilingError` if ``name`` is still compiling."""
        if self.state.get(name) == COMPILING:
            left = len(self.pending)
            raise PlannerCompilingError(name, left, len(self.state), self.retry_after_s())

    def retry_after_s(self) -> int:
        """A guess of the seconds until the next planner is ready (at least 1)."""
        return max(1, min(10, len(self.pending)))

    def summary(self) -> str:
        pending = self.pending
        if not pending:
            return f"all {len(self.state)} planners warm"
        return f"compiling {len(pending)} of {len(self.state)} planners"

    # -- work --------------------------------------------------------------------

    def start(self) -> None:
        """Start compiling in the background (returns at once)."""
        if self.enabled and not self._done.is_set():
            threading.Thread(target=self._run, name="gridpilot-warmup", daemon=True).start()

    def _mark(self, name: str, result: str) -> None:
        self.state[name] = result
        done = len(self.state) - len(self.pending)
        if result == READY:
            log.info("planner %s ready (%d of %d)", name, done, len(self.state))
        else:
            log.warning("planner %s failed to warm up: %s", name, result)

    def _warm_here(self, name: str) -> None:
        self._mark(name, warm_planner(self.registry.planners[name].planner))

    def _run(self) -> None:
        names = list(self.state)
        try:
            if self.processes > 1 and len(names) > 1 and kernel_cache_is_cold():
                self._run_parallel(names)
            for name in names:  # a warm cache loads fast; compiles what children missed
                if self._closed:
                    return
                if self.state[name] == COMPILING:
                    self._warm_here(name)
        except Exception:
            log.exception("warm-up failed")
            for name in self.pending:
                self.state[name] = "warm-up failed; see the service log"
        finally:
            self.finished_at = time.monotonic()
            log.info("%s after %.1f s", self.summary(), self.finished_at - self.started_at)
            self._done.set()

    def _run_parallel(self, names: list[str]) -> None:
        ctx = multiprocessing.get_context("spawn")
        out: Queue[Any] = ctx.Queue()
        count = min(self.processes, len(names))
        groups = [names[i::count] for i in range(count)]
        log.info("compiling %d planners in %d processes", len(names), count)
        for group in groups:
            child = ctx.Process(
                target=_compile_in_child,
                args=(self._extra, group, out),
                name="gridpilot-compile",
                daemon=True,
            )
            child.start()
            self._children.append(child)
        for _ in names:
            try:
                name, result = out.get(timeout=900)
            except Exception:
                break  # a child died: what is left is warmed here
            if self._closed:
                return
            if result == READY:
                self._warm_here(name)  # loads from the cache the child wrote
        for done in self._children:
            done.join(timeout=5)

    def close(self) -> None:
        """Stop compiling (helper processes are killed)."""
        self._closed = True
        for child in self._children:
            if child.is_alive():
                child.kill()
            child.join(timeout=5)
