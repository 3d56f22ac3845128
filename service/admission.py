"""Per-key admission to planning: each key (or, without a key, each client address)
runs at most ``limit`` plans at once.

A plan over the limit waits, at most ``wait_s``, for one of its own key's plans
to finish, then gets 429 ``too_many_plans`` with ``Retry-After``. One client's
long plans therefore hold at most ``limit`` workers. On a shared server (keys
configured, or ``insecure`` on a public address) the default limit is all workers
but one, so others always find one free; a private loopback server has one
tenant, and its default is every worker. Plans of different keys never wait for
each other here (the worker pool's queue is the shared wait).
"""

from __future__ import annotations

import asyncio
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager

from gridpilot.service.keys import Caller
from gridpilot.service.problems import TooManyPlansError

__all__ = ["Admission", "default_limit"]


def default_limit(configured: int, workers: int, *, shared: bool) -> int:
    """The per-key limit: the setting, else all workers but one when ``shared``."""
    if configured > 0:
        return configured
    return max(1, workers - 1) if shared else workers


class Admission:
    """Bounded concurrent plans per caller, with a bounded wait for a turn."""

    def __init__(self, limit: int, wait_s: float) -> None:
        self.limit = limit
        self.wait_s = wait_s
        self._slots: dict[str, asyncio.Semaphore] = {}
        self._users: dict[str, int] = {}

    @staticmethod
    def identity(caller: Caller) -> str:
        return caller.key_id or f"address {caller.address}"

    @asynccontextmanager
    async def admit(self, caller: Caller) -> AsyncIterator[None]:
        """Hold one of the caller's plan slots for the ``async with`` body."""
        who = self.identity(caller)
        slot = self._slots.setdefault(who, asyncio.Semaphore(self.limit))
        self._users[who] = self._users.get(who, 0) + 1
        try:
            try:
                if slot.locked():  # wait_for wraps the wait in a task: only when waiting
                    await asyncio.wait_for(slot.acquire(), self.wait_s)
                else:
                    await slot.acquire()  # free: returns at once
            except TimeoutError:
                raise TooManyPlansError(
                    f"this client already runs {self.limit} plan(s) at once and none finished "
                    f"within {self.wait_s:g} s; wait for a reply before sending more",
                    max(1.0, self.wait_s),
                ) from None
            try:
                yield
            finally:
                slot.release()
        finally:
            self._users[who] -= 1
            if self._users[who] == 0:  # forget idle callers: the table stays small
                del self._users[who]
                del self._slots[who]
