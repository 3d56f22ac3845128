"""What the lifespan builds and the routes use: one :class:`ServiceState` per app."""

from __future__ import annotations

import threading
from collections import OrderedDict
from dataclasses import dataclass, field

from sqlalchemy.engine import Engine
from sqlalchemy.orm import Session, sessionmaker

from gridpilot.plugins.grid import Grid
from gridpilot.plugins.registry import Registry
from gridpilot.selector import PaperSelector, Selector
from gridpilot.service.pool import WorkerPool
from gridpilot.service.sessions import InProcessSessionStore, SessionStore
from gridpilot.service.settings import Settings
from gridpilot.service.telemetry import Telemetry

__all__ = ["MapCache", "ServiceState"]


class MapCache:
    """Decoded stored maps by id. Ids are content hashes, so an entry is never stale;
    a deleted map is evicted."""

    def __init__(self, size: int) -> None:
        self.size = size
        self._items: OrderedDict[str, tuple[Grid, bytes]] = OrderedDict()
        self._lock = threading.Lock()

    def get(self, map_id: str) -> tuple[Grid, bytes] | None:
        with self._lock:
            item = self._items.get(map_id)
            if item is not None:
                self._items.move_to_end(map_id)
            return item

    def put(self, map_id: str, grid: Grid, packed: bytes) -> None:
        if self.size == 0:
            return
        with self._lock:
            self._items[map_id] = (grid, packed)
            self._items.move_to_end(map_id)
            while len(self._items) > self.size:
                self._items.popitem(last=False)

    def evict(self, map_id: str) -> None:
        with self._lock:
            self._items.pop(map_id, None)


@dataclass
class ServiceState:
    """The registry, database, worker pool, selector and metrics of a running app."""

    settings: Settings
    registry: Registry
    engine: Engine
    sessions: sessionmaker[Session]
    pool: WorkerPool
    telemetry: Telemetry
    selector: Selector = field(default_factory=PaperSelector)
    maps: MapCache = field(default_factory=lambda: MapCache(32))
    warm_report: dict[str, str] = field(default_factory=dict)
    #: Replanning sessions (``/v1/sessions``), kept where their planners run.
    replanning: SessionStore = field(default_factory=lambda: InProcessSessionStore(64, 600.0))
