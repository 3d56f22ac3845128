"""The registry survives broken plugins: a real test distribution, built at test time.

``tests/fixtures/broken_dist`` holds real modules and the distribution's metadata;
the ``fixture_dist`` fixture copies them into a temporary ``site`` folder with a
``gridpilot_fixture_plugins-0.0.1.dist-info`` and puts it on ``sys.path``, so
``importlib.metadata`` finds it exactly as it finds an installed package.
"""

from __future__ import annotations

import contextlib
import importlib
import shutil
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

from gridpilot.plugins.contract import Budget, Problem, Status
from gridpilot.plugins.errors import PluginLoadError, UnknownPlannerError
from gridpilot.plugins.grid import Grid, Movement
from gridpilot.plugins.registry import BrokenPlugin, Registry, load_registry

FIXTURE = Path(__file__).resolve().parent.parent / "fixtures" / "broken_dist"
PACKAGE = "gridpilot_fixture_plugins"
DIST = "gridpilot-fixture-plugins"

#: Broken entry point -> words its error must contain (what is wrong, and where).
EXPECTED_ERRORS = {
    "fixture_import_fails": ["import failed", "ModuleNotFoundError", "gridpilot_fixture_missing"],
    "fixture_raises_init": ["RuntimeError", "licence server unreachable"],
    "fixture_not_planner": ["not a subclass of gridpilot.plugins.contract.Planner", "NotAPlanner"],
    "fixture_wrong_name": ["'fixture_renamed'", "'fixture_wrong_name'"],
    "astar": ["name clash", "gridpilot.plugins.builtin.astar:AStarPlanner", "gridpilot"],
}


def _forget_fixture_modules() -> None:
    for name in [m for m in sys.modules if m == PACKAGE or m.startswith(PACKAGE + ".")]:
        del sys.modules[name]


@contextlib.contextmanager
def installed_fixture_dist(tmp_path: Path) -> Iterator[Path]:
    """The broken test distribution, installed into a temporary ``sys.path`` entry."""
    site = tmp_path / "site"
    shutil.copytree(FIXTURE / PACKAGE, site / PACKAGE)
    shutil.copytree(FIXTURE / "dist-info", site / f"{PACKAGE}-0.0.1.dist-info")
    _forget_fixture_modules()
    with pytest.MonkeyPatch.context() as mp:
        # syspath_prepend also calls importlib.invalidate_caches(), which drops
        # importlib.metadata's cached directory listings; the context restores sys.path.
        mp.syspath_prepend(str(site))
        try:
            yield site
        finally:
            _forget_fixture_modules()
    importlib.invalidate_caches()


@pytest.fixture
def fixture_dist(tmp_path: Path) -> Iterator[Path]:
    with installed_fixture_dist(tmp_path) as site:
        yield site


def _broken(registry: Registry) -> dict[str, BrokenPlugin]:
    return {b.name: b for b in registry.broken if b.distribution == DIST}


def test_without_the_fixture_nothing_is_broken() -> None:
    registry = load_registry(strict=True)
    assert {"astar", "dijkstra"} <= set(registry.names())
    assert registry.broken == ()
    assert not any(name.startswith("fixture_") for name in registry.names())


def test_good_plugin_and_builtins_load(fixture_dist: Path) -> None:
    registry = load_registry()
    assert {"astar", "dijkstra", "fixture_good"} <= set(registry.names())
    good = registry.planners["fixture_good"]
    assert (good.distribution, good.distribution_version) == (DIST, "0.0.1")
    assert good.entry_point == f"{PACKAGE}.good:GoodPlanner"
    # The built-in keeps its name: the clashing plugin did not replace it.
    astar = registry.planners["astar"]
    assert (astar.distribution, astar.entry_point) == (
        "gridpilot",
        "gridpilot.plugins.builtin.astar:AStarPlanner",
    )
    # The good plugin works through the registry.
    planner = registry.get("fixture_good")
    problem = Problem(Grid.empty(5, 4), (0, 0), (4, 3), movement=Movement.FOUR)
    result = planner.plan(problem, planner.Params(), Budget())
    assert result.status is Status.FOUND
    assert len(result.path) == 8
    assert registry.planners["fixture_good"].describe()["distribution"] == DIST


def test_each_broken_plugin_is_listed_with_what_is_wrong(fixture_dist: Path) -> None:
    broken = _broken(load_registry())
    assert set(broken) == set(EXPECTED_ERRORS)
    for name, words in EXPECTED_ERRORS.items():
        entry = broken[name]
        assert (entry.distribution, entry.distribution_version) == (DIST, "0.0.1")
        assert entry.entry_point.startswith(f"{PACKAGE}.")
        for word in words:
            assert word in entry.error, (name, word, entry.error)
        described = entry.describe()
        assert described["error"] == entry.error and described["name"] == name


def test_broken_plugins_cannot_be_used(fixture_dist: Path) -> None:
    registry = load_registry()
    for name in ("fixture_import_fails", "fixture_raises_init", "fixture_not_planner"):
        with pytest.raises(UnknownPlannerError, match=name):
            registry.get(name)
    with pytest.raises(UnknownPlannerError, match="fixture_good"):  # lists what exists
        registry.get("fixture_wrong_name")


def test_strict_raises_plugin_load_error(fixture_dist: Path) -> None:
    with pytest.raises(PluginLoadError, match=DIST):
        load_registry(strict=True)


def test_the_fixture_cleans_up(tmp_path: Path) -> None:
    with installed_fixture_dist(tmp_path) as site:
        assert str(site) in sys.path
        assert "fixture_good" in load_registry().names()
        assert PACKAGE in sys.modules
    assert not any(PACKAGE in p or str(tmp_path) in p for p in sys.path)
    assert PACKAGE not in sys.modules
    registry = load_registry(strict=True)
    assert registry.broken == () and "fixture_good" not in registry.names()
