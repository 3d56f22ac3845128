"""``Annotated`` dependency aliases: what a route can ask for."""

from __future__ import annotations

from collections.abc import Iterator
from typing import Annotated

from fastapi import Depends, Request
from sqlalchemy.orm import Session

from gridpilot.plugins.registry import Registry
from gridpilot.service.problems import ServiceUnavailableError
from gridpilot.service.settings import Settings
from gridpilot.service.state import ServiceState

__all__ = ["RegistryDep", "SessionDep", "SettingsDep", "StateDep", "request_state"]


def request_state(request: Request) -> ServiceState:
    """The service state of the request's app (a 503 problem while it starts).

    :data:`StateDep` as a plain call, for the plan route: its key check has already
    resolved the state, and declaring it again cost a second dependency to solve,
    about 10 µs of a 1x4 plan's request.
    """
    state: ServiceState | None = getattr(request.app.state, "gridpilot", None)
    if state is None:
        raise ServiceUnavailableError("the service is starting; retry shortly")
    return state


async def get_state(request: Request) -> ServiceState:
    return request_state(request)


# Async on purpose: FastAPI runs a plain ``def`` dependency in a thread, a hop the
# hot path does not need for reading app state.
StateDep = Annotated[ServiceState, Depends(get_state)]


async def get_settings(state: StateDep) -> Settings:
    return state.settings


async def get_registry(state: StateDep) -> Registry:
    return state.registry


def get_session(state: StateDep) -> Iterator[Session]:
    with state.sessions() as session:
        yield session


SettingsDep = Annotated[Settings, Depends(get_settings)]
RegistryDep = Annotated[Registry, Depends(get_registry)]
SessionDep = Annotated[Session, Depends(get_session)]
