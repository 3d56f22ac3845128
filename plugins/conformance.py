"""The planner conformance suite: any planner checked against the contract with pytest.

A plugin author runs it in a few lines::

    from gridpilot.plugins.conformance import parametrize_with_checks
    from my_plugin import MyPlanner

    @parametrize_with_checks([MyPlanner])
    def test_conformance(planner, check):
        check(planner)

Each check is a separately reported test, ``test_conformance[<name>-<check>]``.
The decorator also works on a test class (every method gets the parameters).
pytest is imported only here and nothing in ``plugins`` imports this module, so
pytest is no runtime dependency of gridpilot.

Checks every planner gets
-------------------------
``metadata``
    ``name`` is a short lower-case id, ``version`` and ``description`` are set,
    ``family`` is a :class:`~gridpilot.plugins.contract.Family`.
``params_defaults``
    ``Params()`` validates, equals ``parse_params({})``, survives a JSON round trip.
``params_rejected``
    An unknown key and a wrongly typed value each raise ``BadParametersError``
    through ``parse_params``.
``result_types``
    ``plan`` returns a ``PlanResult`` with a ``Status``, a ``(k, 2)`` integer path
    and non-negative integer counters.
``legal_paths``
    Every returned path passes the harness validator
    (:func:`gridpilot.plugins.harness.validate_path`): in bounds, free cells, neighbour moves,
    the movement model's corner rule; a ``no_path`` claim is re-checked.
``endpoints``
    A path starts at the start and ends at the goal; ``found`` exactly when the
    suite's reference finds the goal reachable.
``start_is_goal``
    start == goal gives ``found`` with the one-cell path and cost 0.
``no_path_walled_off`` / ``no_path_closed_room``
    Unreachable goals (a wall across the grid; the goal, or the start, sealed in
    a room, including a room whose only leak is a diagonal the corner rule forbids)
    give ``no_path`` within ``call_timeout_s``.
``out_of_bounds_endpoints`` / ``blocked_endpoints``
    ``OutOfBoundsError`` / ``BlockedEndpointError`` (with ``which`` naming the
    endpoint), raised before any search: also with a zero expansion budget, and
    without polling ``Budget.cancelled``.
``budget_max_expansions``
    ``max_expansions=1`` on a big grid gives ``budget_exhausted`` (or a correct
    answer), and the reported expansions do not exceed the limit.
``budget_time_limit``
    A tiny ``time_limit_ms`` (2 ms) on a big grid returns within the limit plus
    ``time_slack_ms`` (the fastest of up to three attempts counts, as machine load
    only adds time) with ``budget_exhausted`` or a correct answer.
``concurrent_calls``
    One instance answers calls from several threads at once, each answer right for
    its own problem (no search state shared through the instance).

Family checks (capability flags from ``Planner.family``, overridable)
---------------------------------------------------------------------
``optimal_cost`` (optimal, incremental)
    The cost equals the reference optimum to 1e-9.
``bounded_cost`` (bounded-suboptimal)
    cost <= bound * optimum, ``bound`` from ``result.extras['bound']`` or else the
    parameter named by ``bound_param`` (default: the first of ``weight``,
    ``epsilon``, ``bound`` among the params).
``anytime_solutions`` (anytime)
    ``result.solutions`` is non-empty; each has cost <= epsilon * optimum; epsilons
    and costs do not increase; the path's cost is the last solution's; a last
    epsilon of 1.0 means an optimal last cost; ``extras['bound']``, if reported,
    holds (cost <= bound * optimum, bound >= 1).
``real_time_trajectory`` (real-time)
    The path is a legal executed trajectory from start to goal,
    ``lookahead_iterations >= 1``, and no iteration expanded more than the lookahead
    parameter (named by ``lookahead_param``; default the first of ``lookahead``,
    ``lookahead_expansions``, ``expansions_per_lookahead``), checked through
    ``extras['max_iteration_expansions']`` when reported and through
    ``expansions <= lookahead_iterations * lookahead`` always. Run with the default
    lookahead and with a small one that forces many iterations.
``incremental_sessions`` (incremental)
    ``open_session(problem, params)`` then ``replan(changes=[CellChange(...)],
    start=...)`` sequences: each cost equals a fresh reference on the changed grid,
    ``session.problem`` reflects the changes, replans after the first report
    ``replans >= 1``.

Extras keys the suite reads (part of the contract for their families)
---------------------------------------------------------------------
``bound``
    bounded-suboptimal and anytime planners: the proven suboptimality bound of the
    returned path (cost <= bound * optimum).
``max_iteration_expansions``
    real-time planners: the most states one lookahead iteration expanded.
``max_iteration_ms``
    real-time planners: the longest planning time of one iteration, in ms; the
    suite only checks that it is a non-negative number when present (timings are
    too noisy to assert on).

The reference optimum comes from the suite's own plain-Python Dijkstra over the
grid with the movement model's rules (never from gridpilot's kernels), on fixed
hand-made grids plus seeded random ones.
"""

from __future__ import annotations

import dataclasses
import heapq
import math
import re
import threading
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, NoReturn

import numpy as np
import pydantic
import pytest

from gridpilot.plugins.contract import (
    Budget,
    CellChange,
    Family,
    Planner,
    PlanResult,
    Problem,
    Status,
)
from gridpilot.plugins.errors import (
    BadParametersError,
    BlockedEndpointError,
    EndpointError,
    InputError,
    OutOfBoundsError,
)
from gridpilot.plugins.grid import SQRT2, Cell, Grid, Heuristic, Movement
from gridpilot.plugins.harness import validate_path

__all__ = [
    "Capabilities",
    "Case",
    "Check",
    "capabilities_for",
    "check_names",
    "checks_for",
    "parametrize_with_checks",
    "reference_cost",
]

TOLERANCE = 1e-9
_COUNTERS = ("expansions", "generated", "touched", "peak_open", "lookahead_iterations", "replans")
_LOOKAHEAD_NAMES = ("lookahead", "lookahead_expansions", "expansions_per_lookahead")
_BOUND_NAMES = ("weight", "epsilon", "bound")


@dataclass(frozen=True)
class Capabilities:
    """Which checks apply to a planner and how they run.

    Derived from the planner's family by :func:`capabilities_for`; every field can
    be overridden there (or through :func:`parametrize_with_checks`).

    Parameters
    ----------
    family
        The family whose guarantee is checked.
    optimal, bounded, anytime, real_time, sessions
        Which family checks run (see the module docstring).
    movements
        Movement models to test; ``None`` probes each: a planner may refuse a
        non-default model with a typed :class:`~gridpilot.plugins.errors.InputError`, which
        then drops that model. The default 8-connected model is always required.
    moves_start
        Whether sessions accept ``replan(start=...)``; ``None`` probes: a
        ``NotImplementedError`` or a typed ``InputError`` on a start move means no
        (LPA*'s search is rooted at the start), and the sequences change cells only.
    params
        Raw parameters (through ``parse_params``) for every run.
    lookahead_param, bound_param
        Names of the real-time lookahead and the bounded-suboptimal bound
        parameters; ``None`` looks for the usual names.
    random_cases
        Seeded random grids per movement model, on top of the hand-made ones.
    seed
        Seed of the random grids.
    call_timeout_s
        A single ``plan`` call that takes longer fails its check.
    time_slack_ms
        Allowance over a tiny ``time_limit_ms`` before a planner is "not prompt".
    """

    family: Family
    optimal: bool = False
    bounded: bool = False
    anytime: bool = False
    real_time: bool = False
    sessions: bool = False
    movements: tuple[Movement, ...] | None = None
    moves_start: bool | None = None
    params: Mapping[str, Any] = field(default_factory=dict)
    lookahead_param: str | None = None
    bound_param: str | None = None
    random_cases: int = 16
    seed: int = 1968
    call_timeout_s: float = 60.0
    time_slack_ms: float = 200.0


_FAMILY_FLAGS: dict[Family, dict[str, Any]] = {
    Family.OPTIMAL: {"optimal": True},
    Family.INCREMENTAL: {"optimal": True, "sessions": True},
    Family.BOUNDED_SUBOPTIMAL: {"bounded": True},
    Family.ANYTIME: {"anytime": True},
    Family.REAL_TIME: {"real_time": True},
}


def capabilities_for(planner: Planner | type[Planner], **overrides: Any) -> Capabilities:
    """Capability flags from ``planner.family``, then ``overrides`` on top."""
    family = Family(overrides.pop("family", planner.family))
    caps = Capabilities(family=family, **_FAMILY_FLAGS[family])
    return dataclasses.replace(caps, **overrides)


# --- the reference: an independent Dijkstra in plain Python -------------------------


def _moves(movement: Movement) -> list[tuple[int, int, float]]:
    moves = [(1, 0, 1.0), (-1, 0, 1.0), (0, 1, 1.0), (0, -1, 1.0)]
    if movement is not Movement.FOUR:
        moves += [(1, 1, SQRT2), (1, -1, SQRT2), (-1, 1, SQRT2), (-1, -1, SQRT2)]
    return moves


def reference_cost(grid: Grid, start: Cell, goal: Cell, movement: Movement) -> float:
    """Optimal cost from ``start`` to ``goal`` (``inf`` if unreachable), by heapq Dijkstra.

    Diagonal moves without corner cutting need both side cells free; with corner
    cutting only the target cell.
    """
    blocked: list[list[bool]] = grid.blocked.tolist()
    w, h = grid.width, grid.height
    if blocked[start[1]][start[0]] or blocked[goal[1]][goal[0]]:
        return math.inf
    strict = movement is Movement.OCTILE
    moves = _moves(movement)
    dist: dict[Cell, float] = {start: 0.0}
    heap: list[tuple[float, Cell]] = [(0.0, start)]
    while heap:
        d, cell = heapq.heappop(heap)
        if cell == goal:
            return d
        if d > dist[cell]:
            continue
        x, y = cell
        for dx, dy, c in moves:
            nx, ny = x + dx, y + dy
            if not (0 <= nx < w and 0 <= ny < h) or blocked[ny][nx]:
                continue
            if strict and dx and dy and (blocked[y][nx] or blocked[ny][x]):
                continue
            nd = d + c
            if nd < dist.get((nx, ny), math.inf):
                dist[(nx, ny)] = nd
                heapq.heappush(heap, (nd, (nx, ny)))
    return math.inf


# --- the problems -------------------------------------------------------------------


@dataclass(frozen=True)
class Case:
    """A named problem and its reference optimum (``inf`` when unreachable)."""

    name: str
    problem: Problem
    optimum: float


def _grid(rows: Sequence[str]) -> Grid:
    return Grid(np.array([[ch == "#" for ch in row] for row in rows], dtype=np.bool_))


# (name, rows, start, goal): small grids that each exercise one thing.
_HAND_MADE: tuple[tuple[str, tuple[str, ...], Cell, Cell], ...] = (
    ("open", ("........",) * 6, (0, 0), (7, 5)),
    ("row", ("..........",), (9, 0), (0, 0)),
    ("column", (".",) * 7, (0, 0), (0, 6)),
    ("two_cells", ("..",), (0, 0), (1, 0)),
    ("corner_squeeze", (".#", "#."), (0, 0), (1, 1)),
    (
        "wall_gap",
        ("....#.....", "....#.....", "....#.....", "....#.....", ".........."),
        (0, 0),
        (9, 0),
    ),
    (
        "diagonal_leak",
        ("...#....", "...#....", "...#....", "....#...", "....#...", "....#..."),
        (0, 0),
        (7, 5),
    ),
    (
        "u_trap",
        (
            "............",
            "..#######...",
            "........#...",
            "........#...",
            "..#######...",
            "............",
        ),
        (4, 2),
        (11, 3),
    ),
    (
        "maze",
        (
            ".#.......",
            ".#.#####.",
            ".#.#...#.",
            ".#.#.#.#.",
            "...#.#...",
            "####.####",
            ".....#...",
        ),
        (0, 0),
        (8, 6),
    ),
    (
        "rooms",
        (
            "...#......#...",
            "...#......#...",
            "..........#...",
            "...#......#...",
            "####.####.##.#",
            "...#......#...",
            "...#..........",
            "...#......#...",
        ),
        (0, 0),
        (13, 7),
    ),
)

_REFERENCE_CACHE: dict[tuple[str, Cell, Cell, Movement], float] = {}
_CACHE_LOCK = threading.Lock()


def _case(name: str, grid: Grid, start: Cell, goal: Cell, movement: Movement, hkind: int) -> Case:
    key = (grid.content_hash, start, goal, movement)
    with _CACHE_LOCK:
        optimum = _REFERENCE_CACHE.get(key)
    if optimum is None:
        optimum = reference_cost(grid, start, goal, movement)
        with _CACHE_LOCK:
            _REFERENCE_CACHE[key] = optimum
    heuristic = (Heuristic.OCTILE, Heuristic.EUCLIDEAN)[hkind % 2]
    problem = Problem(grid, start, goal, movement=movement, heuristic=heuristic)
    return Case(f"{name}/{movement.value}/{heuristic.value}", problem, optimum)


def _random_grid(rng: np.random.Generator, max_side: int) -> tuple[Grid, Cell, Cell] | None:
    w, h = int(rng.integers(1, max_side + 1)), int(rng.integers(1, max_side + 1))
    density = float(rng.choice([0.0, 0.1, 0.2, 0.3, 0.4]))
    blocked = rng.random((h, w)) < density
    free = np.argwhere(~blocked)
    if len(free) == 0:
        return None
    (sy, sx), (gy, gx) = free[rng.integers(len(free))], free[rng.integers(len(free))]
    return Grid(blocked), (int(sx), int(sy)), (int(gx), int(gy))


def _cases(movements: Iterable[Movement], caps: Capabilities) -> list[Case]:
    cases = []
    for movement in movements:
        for i, (name, rows, start, goal) in enumerate(_HAND_MADE):
            cases.append(_case(name, _grid(rows), start, goal, movement, i))
        rng = np.random.default_rng([caps.seed, list(Movement).index(movement)])
        made = 0
        while made < caps.random_cases:
            drawn = _random_grid(rng, 32 if made % 4 == 3 else 16)
            if drawn is not None:
                cases.append(_case(f"random{made}", *drawn, movement, made))
                made += 1
    return cases


def _room_grid(width: int, height: int, room: tuple[int, int, int, int], leak: bool) -> Grid:
    """Open grid with a sealed rectangular ring of walls (x0, y0, x1, y1 inclusive).

    With ``leak`` the ring's top-left corner cell is freed: the inside is then
    joined to the outside only by the diagonal from that corner to the first inside
    cell, a move the corner rule forbids (both its side cells are wall).
    """
    blocked = np.zeros((height, width), dtype=np.bool_)
    x0, y0, x1, y1 = room
    blocked[y0, x0 : x1 + 1] = blocked[y1, x0 : x1 + 1] = True
    blocked[y0 : y1 + 1, x0] = blocked[y0 : y1 + 1, x1] = True
    if leak:
        blocked[y0, x0] = False
    return Grid(blocked)


def _unreachable(kind: str, movements: Sequence[Movement]) -> list[Case]:
    cases = []
    for i, movement in enumerate(movements):
        if kind == "walled_off":
            for width, height, wall_x in ((7, 5, 3), (30, 20, 12), (64, 48, 50)):
                blocked = np.zeros((height, width), dtype=np.bool_)
                blocked[:, wall_x] = True
                grid = Grid(blocked)
                cases.append(
                    _case(
                        f"wall{width}x{height}", grid, (0, 0), (width - 1, height - 1), movement, i
                    )
                )
                cases.append(
                    _case(
                        f"wall{width}x{height}-back",
                        grid,
                        (width - 1, 0),
                        (0, height - 1),
                        movement,
                        i,
                    )
                )
        else:
            for width, height, room in ((12, 10, (3, 3, 8, 7)), (64, 64, (40, 30, 50, 40))):
                grid = _room_grid(width, height, room, leak=False)
                inside = (room[0] + 2, room[1] + 2)
                cases.append(
                    _case(f"room{width}x{height}-goal", grid, (0, 0), inside, movement, i)
                )
                cases.append(
                    _case(f"room{width}x{height}-start", grid, inside, (0, 0), movement, i)
                )
                if movement is not Movement.OCTILE_CORNER_CUTTING:
                    leaky = _room_grid(width, height, room, leak=True)
                    cases.append(
                        _case(f"leaky{width}x{height}", leaky, (0, 0), inside, movement, i)
                    )
    return cases


# --- running a planner --------------------------------------------------------------


def _fail(message: str) -> NoReturn:
    raise AssertionError(message)


def _params(planner: Planner, caps: Capabilities, **extra: Any) -> Any:
    return planner.parse_params({**caps.params, **extra})


def _call(
    planner: Planner, problem: Problem, params: Any, budget: Budget, caps: Capabilities, what: str
) -> PlanResult:
    """``plan()`` in a daemon thread, so a planner that never returns fails instead of hanging."""
    box: list[Any] = []

    def run() -> None:
        try:
            box.append(planner.plan(problem, params, budget))
        except BaseException as exc:  # re-raised in the caller's thread
            box.append(exc)

    thread = threading.Thread(target=run, daemon=True, name=f"conformance-{planner.name}")
    thread.start()
    thread.join(caps.call_timeout_s)
    if thread.is_alive():
        _fail(f"{what}: plan() did not return within {caps.call_timeout_s:g} s")
    outcome: object = box[0]
    if isinstance(outcome, BaseException):
        raise outcome
    if not isinstance(outcome, PlanResult):
        raise AssertionError(f"{what}: plan() returned {type(outcome).__name__}, not a PlanResult")
    return outcome


_MOVEMENT_SUPPORT: dict[tuple[type, Movement], bool] = {}


def _movements(planner: Planner, caps: Capabilities) -> tuple[Movement, ...]:
    if caps.movements is not None:
        return caps.movements
    supported = [Movement.OCTILE]
    for movement in (Movement.OCTILE_CORNER_CUTTING, Movement.FOUR):
        key = (type(planner), movement)
        if key not in _MOVEMENT_SUPPORT:
            probe = Problem(Grid.empty(3, 3), (0, 0), (2, 2), movement=movement)
            try:
                _call(planner, probe, _params(planner, caps), Budget(), caps, "probe")
                _MOVEMENT_SUPPORT[key] = True
            except EndpointError:
                raise
            except InputError:
                _MOVEMENT_SUPPORT[key] = False
        if _MOVEMENT_SUPPORT[key]:
            supported.append(movement)
    return tuple(supported)


def _cost(case: Case, result: PlanResult, planner: Planner) -> float:
    """Validated cost; AssertionError naming the case when the path is illegal."""
    try:
        return validate_path(case.problem, result, planner=planner.name)
    except Exception as exc:
        raise AssertionError(f"{case.name}: {exc}") from exc


def _close(a: float, b: float) -> bool:
    return abs(a - b) <= TOLERANCE * max(1.0, abs(b))


def _param_value(params: Any, names: Sequence[str], explicit: str | None) -> float | None:
    fields = type(params).model_fields
    for name in (explicit,) if explicit else names:
        if name in fields:
            return float(getattr(params, name))
    return None


def _check_guarantee(
    planner: Planner, caps: Capabilities, case: Case, result: PlanResult, params: Any
) -> None:
    """The family's promise for one answered case (reachability already agreed)."""
    cost = _cost(case, result, planner)
    if result.status is not Status.FOUND:
        return
    opt = case.optimum
    if caps.optimal and not _close(cost, opt):
        _fail(f"{case.name}: cost {cost!r} but the optimum is {opt!r}")
    if cost < opt - TOLERANCE * max(1.0, opt):
        _fail(f"{case.name}: cost {cost!r} is below the optimum {opt!r}: reference disagrees")
    if caps.bounded:
        bound = result.extras.get("bound")
        if bound is None:
            bound = _param_value(params, _BOUND_NAMES, caps.bound_param)
        if bound is None:
            _fail(
                f"{case.name}: no bound: report extras['bound'] or name the bound "
                "parameter with bound_param="
            )
        if cost > bound * opt + TOLERANCE * max(1.0, opt):
            _fail(f"{case.name}: cost {cost!r} exceeds bound {bound!r} * optimum {opt!r}")
    if caps.anytime:
        _check_anytime(case, result, cost)
    if caps.real_time:
        _check_real_time(case, result, params, caps)


def _check_anytime(case: Case, result: PlanResult, cost: float) -> None:
    opt, slack = case.optimum, TOLERANCE * max(1.0, case.optimum)
    solutions = result.solutions
    if not solutions:
        _fail(f"{case.name}: status found but result.solutions is empty")
    for i, s in enumerate(solutions):
        if s.cost > s.epsilon * opt + slack:
            _fail(f"{case.name}: solution {i} cost {s.cost!r} > {s.epsilon!r} * optimum {opt!r}")
        if i and s.epsilon > solutions[i - 1].epsilon:
            _fail(f"{case.name}: epsilon rises from {solutions[i - 1].epsilon!r} to {s.epsilon!r}")
        if i and s.cost > solutions[i - 1].cost + slack:
            _fail(f"{case.name}: solution cost rises from {solutions[i - 1].cost!r} to {s.cost!r}")
    last = solutions[-1]
    if not _close(cost, last.cost):
        _fail(f"{case.name}: the path costs {cost!r} but the last solution claims {last.cost!r}")
    if last.epsilon == 1.0 and not _close(last.cost, opt):
        _fail(f"{case.name}: last epsilon is 1.0 but cost {last.cost!r} != optimum {opt!r}")
    bound = result.extras.get("bound")
    if bound is not None:
        if bound < 1.0 - TOLERANCE:
            _fail(f"{case.name}: extras['bound'] {bound!r} is below 1")
        if cost > bound * opt + slack:
            _fail(f"{case.name}: cost {cost!r} > extras['bound'] {bound!r} * optimum {opt!r}")


def _check_real_time(case: Case, result: PlanResult, params: Any, caps: Capabilities) -> None:
    if case.problem.start != case.problem.goal and result.lookahead_iterations < 1:
        _fail(f"{case.name}: lookahead_iterations is {result.lookahead_iterations}, expected >= 1")
    lookahead = _param_value(params, _LOOKAHEAD_NAMES, caps.lookahead_param)
    if lookahead is None:
        _fail("no lookahead parameter found: name it with lookahead_param=")
    most = result.extras.get("max_iteration_expansions")
    if most is not None and most > lookahead:
        _fail(f"{case.name}: an iteration expanded {most:g} states, lookahead is {lookahead:g}")
    if result.expansions > result.lookahead_iterations * lookahead:
        _fail(
            f"{case.name}: {result.expansions} expansions in {result.lookahead_iterations} "
            f"iterations exceed the lookahead {lookahead:g} per iteration"
        )
    ms = result.extras.get("max_iteration_ms")
    if ms is not None and not (ms >= 0.0 and math.isfinite(ms)):
        _fail(f"{case.name}: extras['max_iteration_ms'] is {ms!r}")


def _solve_all(
    planner: Planner, caps: Capabilities, params: Any | None = None
) -> list[tuple[Case, PlanResult]]:
    params = _params(planner, caps) if params is None else params
    out = []
    for case in _cases(_movements(planner, caps), caps):
        out.append((case, _call(planner, case.problem, params, Budget(), caps, case.name)))
    return out


# --- the checks ---------------------------------------------------------------------


def check_metadata(planner: Planner, caps: Capabilities) -> None:
    name = getattr(planner, "name", None)
    if not isinstance(name, str) or not re.fullmatch(r"[a-z][a-z0-9_]*", name):
        _fail(f"name {name!r} must be a short lower-case id ([a-z][a-z0-9_]*)")
    if not isinstance(planner.version, str) or not planner.version:
        _fail(f"version must be a non-empty string, got {planner.version!r}")
    if not isinstance(planner.description, str) or not planner.description.strip():
        _fail("description must be a one-line summary, got an empty one")
    if "\n" in planner.description:
        _fail("description must fit on one line")
    if not isinstance(planner.family, Family):
        _fail(f"family must be a plugins.contract.Family, got {planner.family!r}")


def check_params_defaults(planner: Planner, caps: Capabilities) -> None:
    if not (isinstance(planner.Params, type) and issubclass(planner.Params, pydantic.BaseModel)):
        _fail("Params must be a pydantic model")
    defaults = planner.Params()
    parsed = planner.parse_params({})
    if parsed != defaults:
        _fail(f"parse_params({{}}) gives {parsed!r}, not the defaults {defaults!r}")
    dumped = defaults.model_dump(mode="json")
    if planner.parse_params(dumped) != defaults:
        _fail(f"the defaults do not survive a JSON round trip: {dumped!r}")
    _params(planner, caps)  # the suite's own overrides must validate too


def check_params_rejected(planner: Planner, caps: Capabilities) -> None:
    attempts: list[dict[str, Any]] = [{"no_such_parameter_xyz": 1}]
    for name, info in planner.Params.model_fields.items():
        if info.annotation in (int, float, bool):
            attempts.append({name: "not a number"})
    for raw in attempts:
        try:
            planner.parse_params(raw)
        except BadParametersError as exc:
            if exc.planner != planner.name or not exc.errors:
                _fail(f"BadParametersError for {raw!r} lacks the planner name or field errors")
            continue
        _fail(f"parse_params({raw!r}) was accepted; expected BadParametersError")


def check_result_types(planner: Planner, caps: Capabilities) -> None:
    for case, result in _solve_all(planner, caps):
        if not isinstance(result.status, Status):
            _fail(f"{case.name}: status {result.status!r} is not a Status")
        path = result.path
        if not isinstance(path, np.ndarray) or path.ndim != 2 or path.shape[1] != 2:
            _fail(f"{case.name}: path must be a (k, 2) numpy array, got {type(path).__name__}")
        if not np.issubdtype(path.dtype, np.integer):
            _fail(f"{case.name}: path dtype is {path.dtype}, expected an integer type")
        for counter in _COUNTERS:
            value = getattr(result, counter)
            if not isinstance(value, int | np.integer) or value < 0:
                _fail(f"{case.name}: {counter} = {value!r}, expected a non-negative int")


def check_legal_paths(planner: Planner, caps: Capabilities) -> None:
    for case, result in _solve_all(planner, caps):
        _cost(case, result, planner)


def check_endpoints(planner: Planner, caps: Capabilities) -> None:
    for case, result in _solve_all(planner, caps):
        reachable = math.isfinite(case.optimum)
        if result.status is Status.BUDGET_EXHAUSTED:
            _fail(f"{case.name}: budget_exhausted without any budget")
        if reachable and result.status is not Status.FOUND:
            _fail(f"{case.name}: goal reachable (cost {case.optimum:.6g}), status {result.status}")
        if not reachable and result.status is not Status.NO_PATH:
            _fail(f"{case.name}: the goal is unreachable but status is {result.status}")
        if result.status is Status.FOUND:
            first, last = tuple(result.path[0]), tuple(result.path[-1])
            if first != case.problem.start or last != case.problem.goal:
                want = (case.problem.start, case.problem.goal)
                _fail(f"{case.name}: path runs {first} -> {last}, expected {want[0]} -> {want[1]}")


def check_start_is_goal(planner: Planner, caps: Capabilities) -> None:
    params = _params(planner, caps)
    grids = [("1x1", Grid.empty(1, 1), (0, 0)), ("open", _grid(_HAND_MADE[0][1]), (3, 2))]
    grids.append(("maze", _grid(_HAND_MADE[8][1]), (4, 4)))
    for movement in _movements(planner, caps):
        for name, grid, cell in grids:
            case = _case(f"{name}-start-is-goal", grid, cell, cell, movement, 0)
            result = _call(planner, case.problem, params, Budget(), caps, case.name)
            if result.status is not Status.FOUND:
                _fail(f"{case.name}: status {result.status}, expected found")
            if result.path.tolist() != [list(cell)]:
                _fail(f"{case.name}: path {result.path.tolist()}, expected [{list(cell)}]")
            if _cost(case, result, planner) != 0.0:
                _fail(f"{case.name}: cost is not 0")


def _check_no_path(planner: Planner, caps: Capabilities, kind: str) -> None:
    params = _params(planner, caps)
    for case in _unreachable(kind, _movements(planner, caps)):
        assert math.isinf(case.optimum), case.name  # the suite's own grids must be sealed
        result = _call(planner, case.problem, params, Budget(), caps, case.name)
        if result.status is not Status.NO_PATH:
            _fail(f"{case.name}: goal is unreachable but status is {result.status}")
        _cost(case, result, planner)


def check_no_path_walled_off(planner: Planner, caps: Capabilities) -> None:
    _check_no_path(planner, caps, "walled_off")


def check_no_path_closed_room(planner: Planner, caps: Capabilities) -> None:
    _check_no_path(planner, caps, "closed_room")


class _Tripwire:
    """A ``Budget.cancelled`` that records whether a search polled it."""

    def __init__(self) -> None:
        self.polled = False

    def __call__(self) -> bool:
        self.polled = True
        return False


def _expect_endpoint_error(
    planner: Planner, caps: Capabilities, problem: Problem, error: type[EndpointError], which: str
) -> None:
    params = _params(planner, caps)
    what = f"{which} {problem.start if which == 'start' else problem.goal} on {problem.grid!r}"
    for budget_kind in ("unlimited", "zero expansions"):
        tripwire = _Tripwire()
        budget = Budget(
            max_expansions=0 if budget_kind != "unlimited" else None, cancelled=tripwire
        )
        try:
            result = _call(planner, problem, params, budget, caps, what)
        except error as exc:
            if exc.which != which:
                _fail(f"{what}: {error.__name__} names {exc.which!r}, expected {which!r}")
        except Exception as exc:
            got = f"{type(exc).__name__}: {exc}"
            _fail(f"{what} ({budget_kind} budget): raised {got}; expected {error.__name__}")
        else:
            _fail(f"{what} ({budget_kind} budget): got {result.status}; expected {error.__name__}")
        if tripwire.polled:
            _fail(f"{what}: the planner polled Budget.cancelled before checking its endpoints")


def check_out_of_bounds_endpoints(planner: Planner, caps: Capabilities) -> None:
    grid = _grid(_HAND_MADE[0][1])  # 8 x 6
    outside = [(-1, 0), (0, -1), (8, 0), (0, 6), (8, 6), (-5, 100)]
    for cell in outside:
        _expect_endpoint_error(
            planner, caps, Problem(grid, cell, (1, 1)), OutOfBoundsError, "start"
        )
        _expect_endpoint_error(
            planner, caps, Problem(grid, (1, 1), cell), OutOfBoundsError, "goal"
        )


def check_blocked_endpoints(planner: Planner, caps: Capabilities) -> None:
    grid = _grid(_HAND_MADE[5][1])  # wall_gap: (4, 0) is blocked
    _expect_endpoint_error(
        planner, caps, Problem(grid, (4, 0), (0, 0)), BlockedEndpointError, "start"
    )
    _expect_endpoint_error(
        planner, caps, Problem(grid, (0, 0), (4, 1)), BlockedEndpointError, "goal"
    )
    _expect_endpoint_error(
        planner, caps, Problem(grid, (4, 2), (4, 2)), BlockedEndpointError, "start"
    )


_BIG = 1000


def _big_grid() -> Grid:
    """1000 x 1000 with long walls to wind around: a full search expands most cells."""
    blocked = np.zeros((_BIG, _BIG), dtype=np.bool_)
    for i, y in enumerate(range(20, _BIG, 40)):
        if i % 2:
            blocked[y, 30:] = True
        else:
            blocked[y, :-30] = True
    return Grid(blocked)


def check_budget_max_expansions(planner: Planner, caps: Capabilities) -> None:
    params = _params(planner, caps)
    problem = Problem(_big_grid(), (0, 0), (_BIG - 1, _BIG - 1))
    case = Case("big-grid/max_expansions=1", problem, math.nan)
    result = _call(planner, problem, params, Budget(max_expansions=1), caps, case.name)
    if result.status is Status.NO_PATH:
        _fail(f"{case.name}: no_path claimed after at most one expansion; the goal is reachable")
    _cost(case, result, planner)  # a found path must be legal; a partial trajectory too
    if result.expansions > 1:
        _fail(f"{case.name}: reported {result.expansions} expansions, over the limit of 1")


def check_budget_time_limit(planner: Planner, caps: Capabilities) -> None:
    params = _params(planner, caps)
    grid = _big_grid()
    limit_ms = 2.0
    warm = Problem(Grid.empty(4, 4), (0, 0), (3, 3))
    _call(planner, warm, params, Budget(), caps, "warm-up")  # compilation stays out
    for goal in ((_BIG - 1, _BIG - 1), (_BIG // 2, _BIG - 10)):
        problem = Problem(grid, (0, 0), goal)
        case = Case(f"big-grid/time_limit_ms={limit_ms:g}/goal={goal}", problem, math.nan)
        # Load on the machine only ever adds time, so the fastest of a few attempts
        # is the fair figure; a planner that ignores the limit is slow every time.
        times: list[float] = []
        for _ in range(3):
            t0 = time.perf_counter()
            budget = Budget(time_limit_ms=limit_ms)
            result = _call(planner, problem, params, budget, caps, case.name)
            times.append((time.perf_counter() - t0) * 1e3)
            if result.status is Status.NO_PATH:
                _fail(f"{case.name}: no_path claimed but the goal is reachable")
            _cost(case, result, planner)
            if times[-1] <= limit_ms + caps.time_slack_ms:
                break
        else:
            shown = ", ".join(f"{t:.1f}" for t in times)
            _fail(f"{case.name}: returned after {shown} ms (slack {caps.time_slack_ms:g} ms)")


def check_concurrent_calls(planner: Planner, caps: Capabilities) -> None:
    params = _params(planner, caps)
    cases = [c for c in _cases(_movements(planner, caps), caps) if "random" in c.name][:12]
    cases += _unreachable("closed_room", (Movement.OCTILE,))[:2]
    threads = 4
    barrier = threading.Barrier(threads)
    failures: list[str] = []
    results: dict[tuple[int, int], PlanResult] = {}

    def worker(t: int) -> None:
        try:
            barrier.wait(timeout=caps.call_timeout_s)
            # Each thread walks the cases in its own order so different problems overlap.
            order = cases[t:] + cases[:t]
            for round_ in range(2):
                for case in order:
                    idx = cases.index(case)
                    results[(t * 2 + round_, idx)] = planner.plan(case.problem, params, Budget())
        except BaseException as exc:
            failures.append(f"thread {t}: {type(exc).__name__}: {exc}")

    pool = [threading.Thread(target=worker, args=(t,), daemon=True) for t in range(threads)]
    for th in pool:
        th.start()
    for th in pool:
        th.join(caps.call_timeout_s * len(cases))
        if th.is_alive():
            _fail("a thread did not finish its plan() calls in time")
    if failures:
        _fail("; ".join(failures))
    for (_, idx), result in sorted(results.items()):
        case = cases[idx]
        if result.status is not (Status.FOUND if math.isfinite(case.optimum) else Status.NO_PATH):
            _fail(f"{case.name} (concurrent): status {result.status}")
        try:
            _check_guarantee(planner, caps, case, result, params)
        except AssertionError as exc:
            raise AssertionError(f"under concurrent calls: {exc}") from None


def check_optimal_cost(planner: Planner, caps: Capabilities) -> None:
    params = _params(planner, caps)
    for case, result in _solve_all(planner, caps, params):
        _check_guarantee(planner, caps, case, result, params)


check_bounded_cost = check_optimal_cost  # the same walk; the flags decide what is asserted
check_anytime_solutions = check_optimal_cost


def check_real_time_trajectory(planner: Planner, caps: Capabilities) -> None:
    default = _params(planner, caps)
    lookahead_field = caps.lookahead_param or next(
        (n for n in _LOOKAHEAD_NAMES if n in type(default).model_fields), None
    )
    if lookahead_field is None:
        _fail("no lookahead parameter found: name it with lookahead_param=")
    small = _params(planner, caps, **{lookahead_field: 4})
    for params in (default, small):
        for case, result in _solve_all(planner, caps, params):
            if math.isfinite(case.optimum) and result.status is not Status.FOUND:
                setting = f"{lookahead_field}={getattr(params, lookahead_field)}"
                _fail(f"{case.name} ({setting}): status {result.status}")
            _check_guarantee(planner, caps, case, result, params)


def _session_step(
    rng: np.random.Generator, grid: Grid, start: Cell, goal: Cell, path: list[list[int]]
) -> tuple[list[CellChange], Cell | None]:
    """A few random cell toggles (never the endpoints) and maybe a start moved along the path."""
    new_start: Cell | None = None
    if len(path) > 2 and rng.random() < 0.6:
        step = int(rng.integers(1, min(4, len(path) - 1)))
        new_start = (int(path[step][0]), int(path[step][1]))
    keep = {start, goal} | ({new_start} if new_start else set())
    changes: list[CellChange] = []
    seen: set[Cell] = set()
    for _ in range(int(rng.integers(1, 5))):
        cell = (int(rng.integers(grid.width)), int(rng.integers(grid.height)))
        if path and rng.random() < 0.5:
            px, py = path[int(rng.integers(len(path)))]
            cell = (int(px), int(py))  # on the current path: forces real replanning
        if cell in keep or cell in seen:
            continue
        seen.add(cell)
        changes.append(CellChange(cell, not bool(grid.blocked[cell[1], cell[0]])))
    return changes, new_start


def _moves_start(planner: Planner, caps: Capabilities, params: Any) -> bool:
    if caps.moves_start is not None:
        return caps.moves_start
    session = planner.open_session(Problem(Grid.empty(4, 4), (0, 0), (3, 3)), params)
    session.replan()
    try:
        session.replan(start=(1, 1))
    except EndpointError:
        raise  # (1, 1) is a free cell inside the grid: this is a bug, not a refusal
    except (NotImplementedError, InputError):
        return False
    return True


def check_incremental_sessions(planner: Planner, caps: Capabilities) -> None:
    params = _params(planner, caps)
    moves_start = _moves_start(planner, caps, params)
    movements = _movements(planner, caps)
    for seed in range(6):
        rng = np.random.default_rng([caps.seed, 7, seed])
        movement = movements[seed % len(movements)]
        side = 12 + 4 * seed
        blocked = rng.random((side, side)) < 0.2
        blocked[0, 0] = blocked[-1, -1] = False
        grid, start, goal = Grid(blocked), (0, 0), (side - 1, side - 1)
        session = planner.open_session(Problem(grid, start, goal, movement=movement), params)
        result = session.replan()
        label = f"session{seed}/initial"
        _check_session_result(planner, caps, _case(label, grid, start, goal, movement, 0), result)
        for step in range(8):
            changes, new_start = _session_step(rng, grid, start, goal, result.path.tolist())
            if not moves_start:
                new_start = None
            grid = grid.with_cells({c.cell: c.blocked for c in changes})
            start = new_start or start
            label = f"session{seed}/step{step}"
            try:
                result = session.replan(changes=changes, start=new_start)
            except Exception as exc:
                what = f"{len(changes)} cell changes" + (
                    f", start -> {new_start}" if new_start else ""
                )
                raise AssertionError(
                    f"{label} ({side}x{side}, {movement.value}, {what}): replan raised "
                    f"{type(exc).__name__}: {exc}"
                ) from exc
            case = _case(label, grid, start, goal, movement, 0)
            if session.problem.grid != grid or tuple(session.problem.start) != start:
                _fail(f"{label}: session.problem does not reflect the changes and start applied")
            if result.replans < 1:
                _fail(f"{label}: replan() reports replans = {result.replans}, expected >= 1")
            _check_session_result(planner, caps, case, result)


def _check_session_result(
    planner: Planner, caps: Capabilities, case: Case, result: PlanResult
) -> None:
    want = Status.FOUND if math.isfinite(case.optimum) else Status.NO_PATH
    if result.status is not want:
        _fail(f"{case.name}: status {result.status}, the fresh reference says {want}")
    cost = _cost(case, result, planner)
    if want is Status.FOUND and not _close(cost, case.optimum):
        _fail(f"{case.name}: replanned cost {cost!r}, a fresh reference gives {case.optimum!r}")


# --- assembling the checks ----------------------------------------------------------

_COMMON: tuple[tuple[str, Callable[[Planner, Capabilities], None]], ...] = (
    ("metadata", check_metadata),
    ("params_defaults", check_params_defaults),
    ("params_rejected", check_params_rejected),
    ("result_types", check_result_types),
    ("legal_paths", check_legal_paths),
    ("endpoints", check_endpoints),
    ("start_is_goal", check_start_is_goal),
    ("no_path_walled_off", check_no_path_walled_off),
    ("no_path_closed_room", check_no_path_closed_room),
    ("out_of_bounds_endpoints", check_out_of_bounds_endpoints),
    ("blocked_endpoints", check_blocked_endpoints),
    ("budget_max_expansions", check_budget_max_expansions),
    ("budget_time_limit", check_budget_time_limit),
    ("concurrent_calls", check_concurrent_calls),
)
_FAMILY: tuple[tuple[str, str, Callable[[Planner, Capabilities], None]], ...] = (
    ("optimal", "optimal_cost", check_optimal_cost),
    ("bounded", "bounded_cost", check_bounded_cost),
    ("anytime", "anytime_solutions", check_anytime_solutions),
    ("real_time", "real_time_trajectory", check_real_time_trajectory),
    ("sessions", "incremental_sessions", check_incremental_sessions),
)


@dataclass(frozen=True)
class Check:
    """One named conformance check, bound to its capability flags; call it with a planner."""

    name: str
    capabilities: Capabilities
    function: Callable[[Planner, Capabilities], None] = field(repr=False)

    def __call__(self, planner: Planner) -> None:
        self.function(planner, self.capabilities)


def checks_for(planner: Planner | type[Planner], **overrides: Any) -> list[Check]:
    """The checks that apply to ``planner`` (see :class:`Capabilities` for ``overrides``)."""
    caps = capabilities_for(planner, **overrides)
    checks = [Check(name, caps, fn) for name, fn in _COMMON]
    checks += [Check(name, caps, fn) for flag, name, fn in _FAMILY if getattr(caps, flag)]
    return checks


def check_names(planner: Planner | type[Planner], **overrides: Any) -> list[str]:
    """Names of the checks :func:`checks_for` would run."""
    return [c.name for c in checks_for(planner, **overrides)]


def parametrize_with_checks(
    planners: Sequence[Planner | type[Planner]], **overrides: Any
) -> pytest.MarkDecorator:
    """A ``pytest.mark.parametrize`` over ``(planner, check)`` for every planner and check.

    Parameters
    ----------
    planners
        Planner instances or classes (a class is instantiated once).
    **overrides
        :class:`Capabilities` fields, e.g. ``family=``, ``movements=``, ``params=``.

    Test ids read ``<planner name>-<check name>``.
    """
    cases = []
    for entry in planners:
        planner = entry() if isinstance(entry, type) else entry
        for check in checks_for(planner, **overrides):
            cases.append(pytest.param(planner, check, id=f"{planner.name}-{check.name}"))
    return pytest.mark.parametrize(("planner", "check"), cases)
