"""The selector a running service uses: the active calibration, else the default one.

The active calibration lives in the database, so a ``gridpilot calibrate --activate``
run by another process, an activation over HTTP, and a restart all take effect: the
selector re-reads which calibration is active at most every ``ttl_s`` seconds (and
at once after :meth:`ActiveSelector.invalidate`), and rebuilds its rule only when the
active id changes.
"""

from __future__ import annotations

import threading
import time

from sqlalchemy.orm import Session, sessionmaker

from gridpilot.benchmarks.calibration_store import get_active_calibration, selector_for
from gridpilot.plugins.contract import Problem
from gridpilot.selector import Decision, Priority, Selector
from gridpilot.selector.planning import default_selector

__all__ = ["ActiveSelector"]


class ActiveSelector:
    """A :class:`gridpilot.selector.Selector` that follows the active calibration."""

    def __init__(self, sessions: sessionmaker[Session], *, ttl_s: float = 1.0) -> None:
        self._sessions = sessions
        self._ttl_s = ttl_s
        self._lock = threading.Lock()
        self._checked = -float("inf")
        self._active_id: int | None = None
        self._current: Selector = default_selector()

    @property
    def name(self) -> str:
        return self.current().name

    @property
    def active_id(self) -> int | None:
        """Id of the calibration in use (``None``: the default selector)."""
        self.current()
        return self._active_id

    def invalidate(self) -> None:
        """Re-read the active calibration on the next decision."""
        with self._lock:
            self._checked = -float("inf")

    def current(self) -> Selector:
        """The selector for the calibration active now."""
        with self._lock:
            now = time.monotonic()
            if now - self._checked < self._ttl_s:
                return self._current
            with self._sessions() as session:
                record = get_active_calibration(session)
                active_id = None if record is None else record.id
                if active_id != self._active_id or self._checked == -float("inf"):
                    self._current = default_selector() if record is None else selector_for(record)
                    self._active_id = active_id
            self._checked = now
            return self._current

    def select(self, problem: Problem, priority: Priority) -> Decision:
        return self.current().select(problem, priority)
