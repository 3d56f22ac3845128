"""One measured site: plan, change, replan, plan from scratch, count the floor."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

from gridpilot.benchmarks.replan.cases import (
    BESIDE,
    MOVE_SENSE,
    SENSE_AHEAD,
    GridCase,
    SiteSpec,
    cell_of,
    change_cells,
    placement_label,
)
from gridpilot.benchmarks.replan.floor import (
    DistanceMaps,
    band_cells,
    heuristic_map,
    reexpanded_cells,
    relevant_cells,
    settled_cells,
)
from gridpilot.plugins.capabilities import SessionKind
from gridpilot.plugins.contract import Budget, CellChange, Planner, PlanResult, Problem, Status
from gridpilot.plugins.grid import Cell
from gridpilot.plugins.harness import validate_path

__all__ = [
    "CUT_OFF",
    "NO_CELLS",
    "NO_LIMITS",
    "SiteResult",
    "Skip",
    "cpu_ms",
    "moves_start",
    "run_site",
]


NO_LIMITS = Budget()


@dataclass(frozen=True, slots=True)
class SiteResult:
    """The measurements of one planner at one site with one change kind."""

    grid: str
    size_class: int
    planner: str
    placement: str
    kind: str
    cells: int  #: cells blocked
    scratch_expansions: int
    replan_expansions: int
    astar_expansions: int
    #: the floor: cells whose root distance changed with a key below C_new (settled-aware,
    #: see :func:`relevant_cells`) plus the band (:func:`band_cells`)
    relevant: int
    band: int  #: of those, unchanged cells first reached now (the optimum rose)
    two_pass: int  #: the LPA*/D* Lite floor: relevant cells plus their second expansions
    scratch_ms: float
    replan_ms: float

    @property
    def ratio(self) -> float:
        """Scratch expansions over replan expansions."""
        return self.scratch_expansions / max(self.replan_expansions, 1)

    @property
    def cap(self) -> float:
        """The best ratio the floor allows: scratch over relevant cells."""
        return self.scratch_expansions / max(self.relevant, 1)


@dataclass(frozen=True, slots=True)
class Skip:
    """A site that was not measured, and why."""

    grid: str
    size_class: int
    planner: str
    placement: str
    kind: str
    reason: str  #: NO_CELLS or CUT_OFF


#: Skip reasons: no free cell fits the change; the change cuts the goal off (both
#: searches agree there is no path; the floor needs a finite new cost).
NO_CELLS, CUT_OFF = "no cell fits", "cuts the goal off"


def cpu_ms(t0: int) -> float:
    """CPU milliseconds since ``t0`` (``time.process_time_ns``): steadier than wall time
    on a shared machine."""
    return (time.process_time_ns() - t0) / 1e6


def _check_same_cost(problem: Problem, replanned: PlanResult, scratch: PlanResult) -> float:
    a = validate_path(problem, replanned)
    b = validate_path(problem, scratch)
    if replanned.status is not scratch.status or not (
        (math.isnan(a) and math.isnan(b)) or math.isclose(a, b, rel_tol=1e-9)
    ):
        raise AssertionError(
            f"replan gave {replanned.status} {a}, from scratch {scratch.status} {b}"
        )
    return a


def run_site(
    planner: Planner,
    case: GridCase,
    site: SiteSpec,
    kind: str,
    *,
    root_is_goal: bool,
    oracle: DistanceMaps,
    astar: Planner,
) -> SiteResult | Skip:
    """Plan, change at ``site``, replan and plan from scratch; a :class:`Skip` if no
    change fits there or it cuts the goal off (after checking that the replan, the
    scratch plan and A* all say so).

    Raises ``AssertionError`` when the replan, the scratch plan and the oracle disagree.
    """
    problem = case.problems[site.problem]
    params = planner.Params()
    session = planner.open_session(problem, params)
    first = session.replan()
    if first.status is not Status.FOUND:
        raise AssertionError(f"{planner.name}: no initial path on {case.label}")
    path = first.path
    last = len(path) - 1
    start: Cell | None = None
    if site.placement == MOVE_SENSE:
        at = int(site.fraction * last)
        start = cell_of(path[at])
        index = at + SENSE_AHEAD
    else:
        from_target = site.fraction if root_is_goal else 1.0 - site.fraction
        index = int(from_target * last)
    cells = change_cells(problem, path, index, kind, site.side)
    if start is not None:
        cells = [c for c in cells if c != start]
    label = placement_label(site.placement, root_is_goal)

    def skip(reason: str) -> Skip:
        return Skip(case.label, case.size_class, planner.name, label, kind, reason)

    if not cells:
        return skip(NO_CELLS)
    t0 = time.process_time_ns()
    replanned = session.replan([CellChange(c, True) for c in cells], start=start)
    replan_ms = cpu_ms(t0)
    changed = session.problem
    t0 = time.process_time_ns()
    scratch = planner.plan(changed, params, NO_LIMITS)
    scratch_ms = cpu_ms(t0)
    cost = _check_same_cost(changed, replanned, scratch)
    reference = astar.plan(changed, astar.Params(), NO_LIMITS)
    if math.isnan(cost):
        if reference.status is not Status.NO_PATH:
            raise AssertionError(f"{planner.name} found no path, A* says {reference.status}")
        return skip(CUT_OFF)
    root, target = (changed.goal, changed.start) if root_is_goal else (changed.start, changed.goal)
    d_old = oracle.old(root)
    d_new = oracle.new(root, cells, limit=cost * (1 + 1e-9) + 2.0)
    oracle_cost = float(d_new[target[1], target[0]])
    if not math.isclose(oracle_cost, cost, rel_tol=1e-9):
        raise AssertionError(f"{planner.name}: replanned cost {cost}, oracle {oracle_cost}")
    if kind == BESIDE and start is None:
        old_cost = float(d_old[target[1], target[0]])
        if not math.isclose(old_cost, cost, rel_tol=1e-9):  # the path stayed legal
            raise AssertionError(f"a beside change moved the optimum {old_cost} -> {cost}")
    shape = changed.grid.blocked.shape
    h = heuristic_map(shape, target, changed.heuristic)
    # The previous search ran toward the old target (D* Lite's start before a move).
    old_target = problem.start if root_is_goal else problem.goal
    h_old = heuristic_map(shape, old_target, problem.heuristic)
    c_old = float(d_old[old_target[1], old_target[0]])
    settled = settled_cells(d_old, h_old, c_old, old_target)
    relevant = int(relevant_cells(d_old, d_new, h, cost, target, settled).sum())
    band = int(band_cells(d_old, d_new, h, cost, h_old, c_old).sum())
    twice = int(reexpanded_cells(d_old, d_new, h, cost, target, settled).sum())
    return SiteResult(
        grid=case.label,
        size_class=case.size_class,
        planner=planner.name,
        placement=label,
        kind=kind,
        cells=len(cells),
        scratch_expansions=scratch.expansions,
        replan_expansions=replanned.expansions,
        astar_expansions=reference.expansions,
        relevant=relevant + band,
        band=band,
        two_pass=relevant + band + twice,
        scratch_ms=scratch_ms,
        replan_ms=replan_ms,
    )


def moves_start(planner: Planner) -> bool:
    """Whether the planner's sessions take a moved start, as its class declares."""
    return planner.capabilities.session is SessionKind.MOVING_START
