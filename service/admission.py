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

    def admit(self, caller: Caller) -> _Turn:
        """Hold one of the caller's plan slots for the ``async with`` body."""
        return _Turn(self, self.identity(caller))

    def _leave(self, who: str) -> None:
        self._users[who] -= 1
        if self._users[who] == 0:  # forget idle callers: the table stays small
            del self._users[who]
            del self._slots[who]


class _Turn:
    """One plan's hold on a slot of its caller (a class rather than a generator-based
    context manager: it runs on every plan request)."""

    __slots__ = ("_admission", "_slot", "_who")

    def __init__(self, admission: Admission, who: str) -> None:
        self._admission = admission
        self._who = who
        self._slot: asyncio.Semaphore | None = None

    async def __aenter__(self) -> None:
        admission, who = self._admission, self._who
        slot = admission._slots.get(who)
        if slot is None:
            slot = admission._slots[who] = asyncio.Semaphore(admission.limit)
        admission._users[who] = admission._users.get(who, 0) + 1
        try:
            if slot.locked():  # wait_for wraps the wait in a task: only when waiting
                await asyncio.wait_for(slot.acquire(), admission.wait_s)
            else:
                await slot.acquire()  # free: returns at once
        except TimeoutError:
            admission._leave(who)
            raise TooManyPlansError(
                f"this client already runs {admission.limit} plan(s) at once and none "
                f"finished within {admission.wait_s:g} s; wait for a reply before sending more",
                max(1.0, admission.wait_s),
            ) from None
        except BaseException:
            admission._leave(who)
            raise
        self._slot = slot

    async def __aexit__(self, *exc_info: object) -> None:
        assert self._slot is not None
        self._slot.release()
        self._admission._leave(self._who)
