"""Rate limits per API key and per client address: 429 ``rate_limited`` with
``Retry-After``.

Counting is the ``limits`` library's moving window over in-memory storage (one
window per instance; each replica limits its own share). Both limits apply to a
request with a bearer token: its key's and its address's, so many keys from one
address and one key from many addresses are both bounded. The token is only
hashed here (its ``key_id``); whether it is valid is the routes' business.
Liveness, readiness and metrics are never limited.
"""

from __future__ import annotations

import math
import time

from limits import RateLimitItem, parse
from limits.storage import MemoryStorage
from limits.strategies import MovingWindowRateLimiter
from starlette.types import ASGIApp, Receive, Scope, Send

from gridpilot.service.keys import bearer_token, key_id
from gridpilot.service.problems import RateLimitedError, error_response

__all__ = ["RateLimitMiddleware", "parse_limit"]

_EXEMPT = frozenset({"/healthz", "/readyz", "/metrics"})


def parse_limit(text: str, *, setting: str) -> RateLimitItem | None:
    """``'300/second'`` as a limit, ``None`` for an empty setting."""
    if not text.strip():
        return None
    try:
        return parse(text)
    except ValueError:
        raise ValueError(
            f"{setting} {text!r} is not a rate like '300/second' or '1000/minute'"
        ) from None


class RateLimitMiddleware:
    """Counts each request against its key's and its address's limit."""

    def __init__(
        self, app: ASGIApp, *, per_key: RateLimitItem | None, per_address: RateLimitItem | None
    ) -> None:
        self.app = app
        self.per_key = per_key
        self.per_address = per_address
        self.limiter = MovingWindowRateLimiter(MemoryStorage())

    def _refusal(self, scope: Scope) -> RateLimitedError | None:
        checks: list[tuple[RateLimitItem, str, str]] = []
        token = bearer_token(scope.get("headers", ()))
        if self.per_key is not None and token:
            checks.append((self.per_key, "key", key_id(token)))
        client = scope.get("client")
        if self.per_address is not None:
            checks.append((self.per_address, "address", client[0] if client else "unknown"))
        for item, kind, who in checks:
            if not self.limiter.hit(item, kind, who):
                reset = self.limiter.get_window_stats(item, kind, who).reset_time
                wait = max(1.0, math.ceil(reset - time.time()))
                return RateLimitedError(
                    f"too many requests from this {kind} (limit {item}); retry in {wait:g} s",
                    wait,
                )
        return None

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] == "http" and scope.get("path") not in _EXEMPT:
            refused = self._refusal(scope)
            if refused is not None:
                await error_response(refused)(scope, receive, send)
                return
        await self.app(scope, receive, send)
