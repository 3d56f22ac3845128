"""A plan reply, encoded within its bounds: at most ``max_solutions`` anytime
solutions (the latest, the best), at most ``max_reply_bytes``, and the search plus
the serialisation within the request's time limit plus the kill grace (the worker
pool already stops a search at that bound; this adds the encoding to it). Time
spent waiting for a turn or a worker is bounded by its own settings."""

from __future__ import annotations

import time
from typing import Any

from starlette.concurrency import run_in_threadpool

from gridpilot.plugins.errors import BudgetExceededError
from gridpilot.service.encoding import dumps
from gridpilot.service.problems import ReplyTooLargeError
from gridpilot.service.settings import Settings

__all__ = ["encode_reply", "trim_solutions"]

# Replies with longer paths are encoded off the event loop.
_OFFLOAD_CELLS = 20_000


def trim_solutions(reply: dict[str, Any], keep: int) -> None:
    """Keep the last ``keep`` solutions; ``extras.solutions_omitted`` counts the rest."""
    metrics = reply.get("metrics") or {}
    solutions = metrics.get("solutions") or []
    if len(solutions) > keep:
        metrics["solutions"] = solutions[-keep:]
        metrics.setdefault("extras", {})["solutions_omitted"] = float(len(solutions) - keep)


def _encode(reply: dict[str, Any]) -> bytes:
    return dumps(reply)  # orjson: numpy paths written directly


async def encode_reply(reply: dict[str, Any], *, settings: Settings, limit_ms: float) -> bytes:
    """The reply's JSON bytes, or the typed error for a bound it breaks."""
    started = time.perf_counter()
    trim_solutions(reply, settings.max_solutions)
    path = reply.get("path")
    if path is not None and len(path) > _OFFLOAD_CELLS:
        body = await run_in_threadpool(_encode, reply)
    else:
        body = _encode(reply)
    if len(body) > settings.max_reply_bytes:
        raise ReplyTooLargeError(len(body), settings.max_reply_bytes)
    searched_ms = float((reply.get("metrics") or {}).get("solving_time_ms") or 0.0)
    elapsed_ms = searched_ms + (time.perf_counter() - started) * 1000.0
    if elapsed_ms > limit_ms + settings.kill_grace_ms:
        raise BudgetExceededError(
            f"searching and encoding the reply took {elapsed_ms:.0f} ms, over the time "
            f"limit of {limit_ms:g} ms plus the grace; ask for a smaller search "
            "(time_limit_ms, max_expansions) or a smaller grid"
        )
    return body
