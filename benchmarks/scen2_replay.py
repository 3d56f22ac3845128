"""Replaying a version-2 scenario (:mod:`gridpilot.plugins.scen2`) with one planner.

The map starts free; every paste goes through :func:`~gridpilot.plugins.patches.apply_patches`,
the code path of the service's map patches. Every query is planned on the map as it
stands and checked against the file's ``octile`` reference (a path is never
included in the file, only its cost). Planners whose declared session kind keeps
search state are *told* of each patch: the session of the last query absorbs the
changed cells, and the next query reuses it when its family allows (D*/D* Lite: same
goal; LPA*: same start and goal), through :class:`~gridpilot.plugins.replanner.Replanner`.

The competition's figures, per query and in summary:

* ``query_ms``: wall time of the query's planning call;
* ``absorb_ms``: per paste, applying the patch and the kept session's repair;
* ``first20_ms``: time until the first 20 units of path are known; gridpilot's
  planners hand back the whole path in one call, so it equals ``query_ms``;
* ``max_step_ms``: the longest single call; one call per query, so ``query_ms``.
"""

from __future__ import annotations

import math
import statistics
import time
from dataclasses import dataclass, field
from typing import Any

from gridpilot.plugins.capabilities import SessionKind
from gridpilot.plugins.contract import Budget, Planner, Problem, Status
from gridpilot.plugins.errors import EndpointChangeError, GridpilotError, PlannerFault
from gridpilot.plugins.grid import Grid
from gridpilot.plugins.harness import plan_many
from gridpilot.plugins.patches import apply_patches
from gridpilot.plugins.replanner import Replan, Replanner
from gridpilot.plugins.scen2 import DynamicScenario, Paste, Query

__all__ = ["Replay", "replay"]


@dataclass
class Replay:
    """Rows of a replay: one per query, one per paste, and the summary."""

    queries: list[dict[str, Any]] = field(default_factory=list)
    pastes: list[dict[str, Any]] = field(default_factory=list)

    def summary(self) -> dict[str, Any]:
        """``run``, ``agree``, ``disagree`` and the competition's figures."""
        q = [r["query_ms"] for r in self.queries]
        a = [r["absorb_ms"] for r in self.pastes]
        return {
            "run": len(self.queries),
            "agree": sum(r["outcome"] == "agree" for r in self.queries),
            "disagree": sum(r["outcome"] == "disagree" for r in self.queries),
            "reused_state": sum(bool(r.get("reused_state")) for r in self.queries),
            "pastes": len(self.pastes),
            "changed_cells": sum(r["changed"] for r in self.pastes),
            "told_session": sum(r["told_session"] for r in self.pastes),
            "total_query_ms": sum(q),
            "median_query_ms": statistics.median(q) if q else None,
            "max_query_ms": max(q, default=None),
            "total_absorb_ms": sum(a),
            "median_absorb_ms": statistics.median(a) if a else None,
            "max_absorb_ms": max(a, default=None),
            "median_first20_ms": statistics.median(q) if q else None,
            "max_step_ms": max(q, default=None),
        }


def _can_reuse(keeper: Replanner | None, problem: Problem) -> bool:
    if keeper is None or keeper.lost or keeper.problem.goal != problem.goal:
        return False
    if keeper.problem.grid != problem.grid:
        return False  # a patch it could not absorb (it fell on its start or goal)
    return keeper.kind is SessionKind.MOVING_START or keeper.problem.start == problem.start


class _Replayer:
    def __init__(self, sc: DynamicScenario, planner: Planner, params: Any, budget: Budget):
        self.sc, self.planner, self.params, self.budget = sc, planner, params, budget
        self.grid = Grid.empty(sc.width, sc.height)
        self.keeper: Replanner | None = None  # the last query's session, if it keeps one
        self.out = Replay()

    def paste(self, c: Paste) -> None:
        t0 = time.perf_counter_ns()
        patched = apply_patches(self.grid, [self.sc.paste(c)])
        self.grid = patched.grid
        told = False
        if self.keeper is not None and len(patched.cells):
            try:
                self.keeper.replan(patched.changes, budget=self.budget)
                told = True
            except (EndpointChangeError, PlannerFault):
                self.keeper = None  # its start or goal was pasted over: no state to keep
        ms = (time.perf_counter_ns() - t0) / 1e6
        self.out.pastes.append(
            {"line": c.line, "snapshot": c.snapshot, "patch": c.patch, "x": c.x, "y": c.y,
             "changed": len(patched.cells), "told_session": told, "absorb_ms": ms}
        )  # fmt: skip

    def query(self, c: Query) -> None:
        ref, tol = self.sc.reference(c)
        row: dict[str, Any] = {
            "line": c.line, "snapshot": c.snapshot, "start": list(c.start),
            "goal": list(c.goal), "reference": ref,
        }  # fmt: skip
        if not (self.grid.is_free(c.start) and self.grid.is_free(c.goal)):
            # A blocked endpoint has no path; the file must say -1.
            row.update(status="no_path", cost=None, query_ms=0.0, reused_state=False)
            row["outcome"] = "agree" if ref is None else "disagree"
            self.out.queries.append(row)
            return
        problem = Problem(self.grid, c.start, c.goal)
        try:
            if _can_reuse(self.keeper, problem):
                assert self.keeper is not None
                answer: Replan = self.keeper.replan(start=c.start, budget=self.budget)
            else:
                keeper = Replanner(self.planner, problem, self.params)
                answer = keeper.replan(budget=self.budget)
                self.keeper = keeper if keeper.kind is not SessionKind.NONE else None
        except PlannerFault as exc:
            self.keeper = None
            row.update(status="fault", cost=None, query_ms=0.0, reason=str(exc))
            row["outcome"] = "disagree"
            self.out.queries.append(row)
            return
        status = answer.result.status
        cost = None if math.isnan(answer.path_cost) else answer.path_cost
        if status is Status.FOUND:
            ok = ref is not None and cost is not None and abs(cost - ref) <= tol
        else:
            ok = status is Status.NO_PATH and ref is None
        row.update(
            status=str(status), cost=cost, query_ms=answer.solving_time_ms,
            first20_ms=answer.solving_time_ms, expansions=answer.result.expansions,
            reused_state=answer.reused_state, outcome="agree" if ok else "disagree",
        )  # fmt: skip
        self.out.queries.append(row)

    def queries(self, commands: list[Query]) -> None:
        """Queries with no paste between them, for a planner that keeps no session: one
        batch through :func:`~gridpilot.plugins.harness.plan_many` (the path of the
        service's batch route), each query checked and measured as one."""
        rows: list[dict[str, Any]] = []
        runnable: list[tuple[dict[str, Any], Query, float | None, float]] = []
        for c in commands:
            ref, tol = self.sc.reference(c)
            row: dict[str, Any] = {
                "line": c.line, "snapshot": c.snapshot, "start": list(c.start),
                "goal": list(c.goal), "reference": ref,
            }  # fmt: skip
            rows.append(row)
            if not (self.grid.is_free(c.start) and self.grid.is_free(c.goal)):
                row.update(status="no_path", cost=None, query_ms=0.0, reused_state=False)
                row["outcome"] = "agree" if ref is None else "disagree"
            else:
                runnable.append((row, c, ref, tol))
        problems = [Problem(self.grid, c.start, c.goal) for _, c, _, _ in runnable]
        answers = plan_many(self.planner, problems, self.params, self.budget)
        for (row, _, ref, tol), answer in zip(runnable, answers, strict=True):
            if isinstance(answer, GridpilotError):
                fault = "fault" if isinstance(answer, PlannerFault) else "error"
                row.update(status=fault, cost=None, query_ms=0.0, reason=str(answer))
                row["outcome"] = "disagree"
                continue
            status = answer.status
            cost = answer.metrics["path_cost"]
            if status is Status.FOUND:
                ok = ref is not None and cost is not None and abs(cost - ref) <= tol
            else:
                ok = status is Status.NO_PATH and ref is None
            ms = answer.metrics["solving_time_ms"]
            row.update(
                status=str(status), cost=cost, query_ms=ms, first20_ms=ms,
                expansions=answer.metrics["expansions"], reused_state=False,
                outcome="agree" if ok else "disagree",
            )  # fmt: skip
        self.out.queries.extend(rows)


def replay(scenario: DynamicScenario, planner: Planner, params: Any, budget: Budget) -> Replay:
    """Replay ``scenario`` with ``planner``; every query is run once, none is skipped.

    A planner that keeps no session runs each stretch of queries between two pastes
    as one batch (:meth:`_Replayer.queries`); the others go query by query, so that
    a kept session can absorb each paste.
    """
    r = _Replayer(scenario, planner, params, budget)
    batch = planner.capabilities.session is SessionKind.NONE
    pending: list[Query] = []
    for command in scenario.commands:
        if isinstance(command, Paste):
            if pending:
                r.queries(pending)
                pending = []
            r.paste(command)
        elif batch:
            pending.append(command)
        else:
            r.query(command)
    if pending:
        r.queries(pending)
    return r.out
