"""Planner discovery through the ``gridpilot.planners`` entry-point group.

Loading is explicit (:func:`load_registry`) and survives a bad plugin: one that
fails to import, raises when constructed, is not a :class:`Planner`, breaks the
contract or clashes with another's name is recorded as :class:`BrokenPlugin`
(with its distribution, version and error) and the rest load. ``strict=True``
raises :class:`PluginLoadError` instead, for plugin developers.
"""

from __future__ import annotations

import functools
import traceback
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from importlib.metadata import EntryPoint, entry_points
from typing import Any

import pydantic

from gridpilot.plugins.capabilities import Capabilities, param_roles
from gridpilot.plugins.contract import ENTRY_POINT_GROUP, Family, Planner
from gridpilot.plugins.errors import PluginLoadError, UnknownPlannerError

__all__ = ["BrokenPlugin", "PlannerInfo", "Registry", "default_registry", "load_registry"]


@dataclass(frozen=True, slots=True)
class PlannerInfo:
    """A loaded planner and where it came from."""

    name: str
    planner: Planner
    distribution: str
    distribution_version: str
    entry_point: str

    def describe(self) -> dict[str, Any]:
        """JSON-ready description: metadata, parameter schema and defaults."""
        planner = self.planner
        return {
            "name": self.name,
            "version": planner.version,
            "family": str(planner.family),
            "description": planner.description,
            "distribution": self.distribution,
            "distribution_version": self.distribution_version,
            "entry_point": self.entry_point,
            "params_schema": planner.Params.model_json_schema(),
            "params_defaults": planner.Params().model_dump(mode="json"),
            "capabilities": planner.capabilities.to_json(),
            "param_roles": {str(r): f for r, f in param_roles(planner.Params).items()},
        }


@dataclass(frozen=True, slots=True)
class BrokenPlugin:
    """A plugin that could not be loaded, and why."""

    name: str
    distribution: str
    distribution_version: str
    entry_point: str
    error: str

    def describe(self) -> dict[str, str]:
        return {
            "name": self.name,
            "distribution": self.distribution,
            "distribution_version": self.distribution_version,
            "entry_point": self.entry_point,
            "error": self.error,
        }


@dataclass(frozen=True, slots=True)
class Registry:
    """The planners that loaded and the plugins that did not."""

    planners: Mapping[str, PlannerInfo]
    broken: tuple[BrokenPlugin, ...] = ()

    def get(self, name: str) -> Planner:
        """The planner called ``name``; :class:`UnknownPlannerError` lists the others."""
        try:
            return self.planners[name].planner
        except KeyError:
            raise UnknownPlannerError(name, list(self.planners)) from None

    def names(self) -> list[str]:
        return sorted(self.planners)

    def __iter__(self) -> Iterator[PlannerInfo]:
        return iter(self.planners[n] for n in self.names())


def _check_contract(name: str, obj: object) -> Planner:
    if not (isinstance(obj, type) and issubclass(obj, Planner)):
        raise TypeError(f"{obj!r} is not a subclass of gridpilot.plugins.contract.Planner")
    cls = obj
    declared = getattr(cls, "name", None)
    if declared != name:
        raise TypeError(f"Planner.name is {declared!r} but the entry point is named {name!r}")
    if not isinstance(getattr(cls, "family", None), Family):
        raise TypeError(
            f"Planner.family must be a plugins.contract.Family, got {cls.__dict__.get('family')!r}"
        )
    if not (isinstance(cls.Params, type) and issubclass(cls.Params, pydantic.BaseModel)):
        raise TypeError("Planner.Params must be a pydantic model")
    if not isinstance(cls.capabilities, Capabilities):
        raise TypeError("Planner.capabilities must be a plugins.capabilities.Capabilities")
    param_roles(cls.Params)  # ValueError names an unknown or doubly claimed role
    cls.Params()  # defaults must validate
    return cls()  # TypeError names an abstract plan() left unimplemented


def _load_one(ep: EntryPoint) -> Planner:
    try:
        obj = ep.load()
    except Exception as exc:
        raise PluginLoadError(f"import failed: {type(exc).__name__}: {exc}") from exc
    try:
        return _check_contract(ep.name, obj)
    except Exception as exc:
        raise PluginLoadError(f"breaks the planner contract: {type(exc).__name__}: {exc}") from exc


def _load_order(ep: EntryPoint) -> tuple[bool, str, str]:
    # gridpilot's own entry points load first, so a plugin that claims a built-in's
    # name is the one recorded as clashing, whatever the two names sort to.
    own = ep.dist is not None and ep.dist.metadata["Name"] == "gridpilot"
    return (not own, ep.name, ep.value)


def load_registry(*, strict: bool = False, group: str = ENTRY_POINT_GROUP) -> Registry:
    """Discover, import and check every planner registered under ``group``."""
    planners: dict[str, PlannerInfo] = {}
    broken: list[BrokenPlugin] = []
    for ep in sorted(entry_points(group=group), key=_load_order):
        dist = ep.dist
        dist_name = dist.metadata["Name"] if dist is not None else "?"
        dist_version = dist.version if dist is not None else "?"
        try:
            if ep.name in planners:
                other = planners[ep.name]
                raise PluginLoadError(
                    f"name clash: {ep.name!r} is already provided by {other.entry_point} "
                    f"({other.distribution}); rename one of them"
                )
            planner = _load_one(ep)
        except PluginLoadError as exc:
            if strict:
                raise PluginLoadError(
                    f"plugin {ep.name!r} ({ep.value}, {dist_name}): {exc}"
                ) from exc
            detail = str(exc)
            if exc.__cause__ is not None and not isinstance(exc.__cause__, PluginLoadError):
                detail += "\n" + "".join(traceback.format_exception(exc.__cause__)[-3:])
            broken.append(BrokenPlugin(ep.name, dist_name, dist_version, ep.value, detail.strip()))
            continue
        planners[ep.name] = PlannerInfo(ep.name, planner, dist_name, dist_version, ep.value)
    return Registry(planners, tuple(broken))


@functools.cache
def default_registry() -> Registry:
    """The process-wide registry, loaded on first use."""
    return load_registry()
