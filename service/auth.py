"""API keys with scopes, sent as ``Authorization: Bearer KEY``.

Keys come from ``GRIDPILOT_API_KEYS="KEY:admin,KEY2:write,KEY3:read"`` and/or a
keys file in the same format (one or more entries a line, ``#`` comments). Scopes
nest: ``admin`` > ``write`` > ``read``. Keys are compared in constant time and
known afterwards only by a fingerprint (:mod:`gridpilot.service.keys`): that is
what a map records as its owner and what rate limits count.

With no key configured every route is open (the server then binds loopback only,
see ``gridpilot serve``). With keys, writes need ``write``; planning and reads are
open or need ``read`` by the ``open_planning`` and ``open_reads`` settings. Routes
ask for a :class:`Caller` through the ``Annotated`` aliases :data:`PlanKey`,
:data:`ReadKey`, :data:`WriteKey` and :data:`AdminKey`.
"""

from __future__ import annotations

from collections.abc import Callable, Coroutine
from typing import Annotated, Any

from fastapi import Depends, Request

from gridpilot.service.deps import StateDep
from gridpilot.service.keys import Caller, KeyRing, KeyScope, bearer_token, key_id
from gridpilot.service.problems import (
    InsufficientScopeError,
    InvalidKeyError,
    MissingKeyError,
)

__all__ = [
    "AdminKey",
    "Caller",
    "PlanKey",
    "ReadKey",
    "WriteKey",
    "identify",
    "plan_access",
    "read_access",
    "write_access",
]


def identify(request: Request, ring: KeyRing) -> Caller:
    """The caller of ``request`` (:class:`InvalidKeyError` for an unknown key)."""
    address = request.client.host if request.client is not None else "unknown"
    token = bearer_token(request.scope.get("headers", ()))
    if not ring.enabled:
        return Caller(None, KeyScope.ADMIN, address)
    if token is None:
        return Caller(None, None, address)
    scope = ring.scope_of(token)
    if scope is None:
        raise InvalidKeyError("the bearer token is not a valid API key for this server")
    return Caller(key_id(token), scope, address)


def _require(
    needed: KeyScope, *, open_setting: str | None = None
) -> Callable[[Request, Any], Coroutine[Any, Any, Caller]]:
    async def dependency(request: Request, state: StateDep) -> Caller:
        caller = identify(request, state.keys)
        if open_setting is not None and getattr(state.settings, open_setting):
            return caller
        if caller.scope is None:
            raise MissingKeyError(
                f"this route needs an API key with {needed.name.lower()} scope; "
                "send it as 'Authorization: Bearer KEY'"
            )
        if caller.scope < needed:
            raise InsufficientScopeError(
                f"this route needs {needed.name.lower()} scope; the key has "
                f"{caller.scope.name.lower()}"
            )
        return caller

    return dependency


#: The dependency behind :data:`PlanKey`.
plan_access = _require(KeyScope.READ, open_setting="open_planning")
#: The dependency behind :data:`WriteKey`.
write_access = _require(KeyScope.WRITE)
#: Planning (``/v1/plan``, ``/v1/select``): open unless ``open_planning`` is off.
PlanKey = Annotated[Caller, Depends(plan_access)]
#: The dependency behind :data:`ReadKey`, for ``include_router(dependencies=...)``.
read_access = _require(KeyScope.READ, open_setting="open_reads")
#: Reading stored things: open unless ``open_reads`` is off.
ReadKey = Annotated[Caller, Depends(read_access)]
#: Anything that changes stored state.
WriteKey = Annotated[Caller, Depends(write_access)]
#: Operator actions.
AdminKey = Annotated[Caller, Depends(_require(KeyScope.ADMIN))]
