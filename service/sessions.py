"""Where replanning sessions live: one small interface, :class:`SessionStore`.

A session holds a :class:`~gridpilot.plugins.replanner.Replanner` (its planner's
search state), so it must live where that planner runs. Today the planners of a
session run in threads of the service process, so :class:`InProcessSessionStore`
keeps them in a dict; a store pinned to a worker process would implement the same
four methods and answer :class:`SessionLostError` once its process died.

Limits: at most ``max_sessions`` open at once, each closed after ``ttl_s`` idle
seconds (checked lazily on every call). A session whose planner failed mid-replan
stays listed as lost (410) until deleted or expired, so a client never gets a path
from a search in an unknown state.
"""

from __future__ import annotations

import secrets
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from datetime import UTC, datetime
from typing import Protocol

from gridpilot.plugins.replanner import Replanner
from gridpilot.selector import Decision
from gridpilot.service.problems import SessionLimitError, SessionLostError, SessionNotFoundError
from gridpilot.service.schemas import MapRef

__all__ = ["InProcessSessionStore", "OpenSession", "SessionStore"]


@dataclass
class OpenSession:
    """One replanning session; ``lock`` serialises its replans."""

    replanner: Replanner
    decision: Decision | None
    map_ref: MapRef | None
    max_expansions: int | None = None  #: the expansion limit of each replan
    id: str = field(default_factory=lambda: secrets.token_urlsafe(16))
    created_at: datetime = field(default_factory=lambda: datetime.now(UTC))
    last_used: float = field(default_factory=time.monotonic)
    lock: threading.Lock = field(default_factory=threading.Lock)


class SessionStore(Protocol):
    """Keeps sessions by id."""

    def add(self, session: OpenSession) -> None:
        """Keep ``session``; :class:`SessionLimitError` when every slot is taken."""
        ...

    def get(self, session_id: str, *, touch: bool = True) -> OpenSession:
        """The live session (with ``touch``, its idle clock restarted);
        :class:`SessionNotFoundError` for an unknown or expired id,
        :class:`SessionLostError` for a lost one."""
        ...

    def remove(self, session_id: str) -> None:
        """Forget the session (lost ones too); :class:`SessionNotFoundError` if unknown."""
        ...

    def idle_s(self, session: OpenSession) -> float:
        """Seconds since ``session`` was last used."""
        ...

    def __len__(self) -> int: ...


class InProcessSessionStore:
    """Sessions in a dict of this process (see the module docstring)."""

    def __init__(
        self, max_sessions: int, ttl_s: float, clock: Callable[[], float] = time.monotonic
    ) -> None:
        self.max_sessions = max_sessions
        self.ttl_s = ttl_s
        self._clock = clock
        self._items: dict[str, OpenSession] = {}
        self._lock = threading.Lock()

    def _expire(self) -> None:
        # A session whose replan is running is in use, whatever its clock says.
        now = self._clock()
        for sid, s in list(self._items.items()):
            if now - s.last_used > self.ttl_s and not s.lock.locked():
                del self._items[sid]

    def add(self, session: OpenSession) -> None:
        with self._lock:
            self._expire()
            if len(self._items) >= self.max_sessions:
                raise SessionLimitError(self.max_sessions)
            session.last_used = self._clock()
            self._items[session.id] = session

    def get(self, session_id: str, *, touch: bool = True) -> OpenSession:
        with self._lock:
            self._expire()
            session = self._items.get(session_id)
            if session is None:
                raise SessionNotFoundError(session_id)
            if session.replanner.lost:
                raise SessionLostError(session_id, "its planner failed during a replan")
            if touch:
                session.last_used = self._clock()
            return session

    def remove(self, session_id: str) -> None:
        with self._lock:
            self._expire()
            if self._items.pop(session_id, None) is None:
                raise SessionNotFoundError(session_id)

    def __len__(self) -> int:
        with self._lock:
            self._expire()
            return len(self._items)

    def idle_s(self, session: OpenSession) -> float:
        """Seconds since ``session`` was last used."""
        return max(0.0, self._clock() - session.last_used)
