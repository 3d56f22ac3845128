"""What the lifespan builds and the routes use: one :class:`ServiceState` per app."""

from __future__ import annotations

import threading
import time
from collections import OrderedDict
from dataclasses import dataclass, field

from sqlalchemy.engine import Engine
from sqlalchemy.orm import Session, sessionmaker

from gridpilot.plugins.grid import Grid
from gridpilot.plugins.registry import Registry
from gridpilot.selector import Selector
from gridpilot.selector.planning import default_selector
from gridpilot.service.admission import Admission
from gridpilot.service.executor import PlanExecutor
from gridpilot.service.keys import KeyRing
from gridpilot.service.pool import WorkerPool
from gridpilot.service.sessions import InProcessSessionStore, SessionStore
from gridpilot.service.settings import Settings
from gridpilot.service.telemetry import Telemetry
from gridpilot.service.warmup import Warmup

__all__ = ["MapCache", "ServiceState"]


class MapCache:
    """Decoded stored maps by id. Ids are content hashes, so cells never go stale, but
    another instance may delete the map: an entry serves for ``fresh_s`` seconds, then
    the database is asked again (a map deleted anywhere is refused here within that)."""

    def __init__(self, size: int, *, fresh_s: float = 0.5) -> None:
        self.size = size
        self.fresh_s = fresh_s
        self._items: OrderedDict[str, tuple[Grid, bytes, float]] = OrderedDict()
        self._lock = threading.Lock()

    def get(self, map_id: str) -> tuple[Grid, bytes] | None:
        with self._lock:
            item = self._items.get(map_id)
            if item is None:
                return None
            if time.monotonic() - item[2] > self.fresh_s:
                del self._items[map_id]
                return None
            self._items.move_to_end(map_id)
            return item[0], item[1]

    def put(self, map_id: str, grid: Grid, packed: bytes) -> None:
        if self.size == 0:
            return
        with self._lock:
            self._items[map_id] = (grid, packed, time.monotonic())
            self._items.move_to_end(map_id)
            while len(self._items) > self.size:
                self._items.popitem(last=False)

    def evict(self, map_id: str) -> None:
        with self._lock:
            self._items.pop(map_id, None)


@dataclass
class ServiceState:
    """The registry, database, executor (threads and worker pool), compile state,
    selector and metrics of a running app."""

    settings: Settings
    registry: Registry
    engine: Engine
    sessions: sessionmaker[Session]
    pool: WorkerPool
    telemetry: Telemetry
    warmup: Warmup
    executor: PlanExecutor
    selector: Selector = field(default_factory=default_selector)
    maps: MapCache = field(default_factory=lambda: MapCache(32))
    keys: KeyRing = field(default_factory=KeyRing)
    admission: Admission = field(default_factory=lambda: Admission(1, 2.0))
    #: Replanning sessions (``/v1/sessions``), kept where their planners run.
    replanning: SessionStore = field(default_factory=lambda: InProcessSessionStore(64, 600.0))

    @property
    def warm_report(self) -> dict[str, str]:
        """``{planner: "ok" | "compiling" | error}``."""
        return self.warmup.report
