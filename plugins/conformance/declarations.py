"""The declaration checks: a planner does what its class declares, and nothing else.

Each declaration on the class (``capabilities`` and the roles on ``Params``) has a
check here that fails when the planner lacks a declared capability, or uses one it
does not declare: it handles an undeclared movement model or heuristic, opens
sessions while declaring none, accepts a moved start while declaring a fixed one (or
refuses it while declaring a moving one), names roles badly, or runs in a thread
while holding the GIL.
"""

from __future__ import annotations

import pickle
import sys
import threading
import time
from typing import Any

from gridpilot.plugins.capabilities import ParamRole, SessionKind, param_roles
from gridpilot.plugins.conformance.cases import BIG, Case, big_grid, make_case
from gridpilot.plugins.conformance.runner import (
    SuiteOptions,
    call,
    fail,
    params,
    validated_cost,
)
from gridpilot.plugins.contract import Budget, Family, Planner, Problem, Status
from gridpilot.plugins.errors import (
    UnsupportedChangeError,
    UnsupportedHeuristicError,
    UnsupportedMovementError,
)
from gridpilot.plugins.grid import Grid, Heuristic, Movement

__all__ = [
    "check_declared_heuristics",
    "check_declared_movements",
    "check_declared_param_roles",
    "check_declared_sessions",
    "check_execution_process",
    "check_execution_thread",
]

#: Roles a family's guarantee is checked through, so its planners must declare them.
_REQUIRED_ROLES = {
    Family.REAL_TIME: ParamRole.LOOKAHEAD,
    Family.BOUNDED_SUBOPTIMAL: ParamRole.WEIGHT,
}
#: Python's switch interval during the thread check: a planner holding the GIL keeps
#: the main thread waiting about this long each time; one that releases it does not.
_SWITCH_INTERVAL_S = 0.25
#: Half the 200 ms limit: far above the scheduling delays of a loaded machine, far
#: below the whole run a GIL-holding planner makes this thread wait.
_MAX_STALL_MS = 100.0


def _open_case(movement: Movement, heuristic: Heuristic) -> Case:
    return make_case("open5x5", Grid.empty(5, 5), (0, 0), (4, 4), movement, heuristic)


def check_declared_movements(planner: Planner, opts: SuiteOptions) -> None:
    """Declared movement models are solved; any other raises ``UnsupportedMovementError``."""
    declared = planner.capabilities.movements
    if Movement.OCTILE not in declared:
        fail("capabilities.movements must include the default model 'octile'")
    values = params(planner, opts)
    for movement in Movement:
        case = _open_case(movement, Heuristic.OCTILE)
        _answer(planner, opts, case, values, movement in declared, UnsupportedMovementError)


def check_declared_heuristics(planner: Planner, opts: SuiteOptions) -> None:
    """Declared heuristics are solved; any other raises ``UnsupportedHeuristicError``."""
    declared = planner.capabilities.heuristics
    if not declared:
        fail("capabilities.heuristics is empty: declare the heuristics plan() handles")
    values = params(planner, opts)
    for heuristic in Heuristic:
        case = _open_case(Movement.OCTILE, heuristic)
        _answer(planner, opts, case, values, heuristic in declared, UnsupportedHeuristicError)


def _answer(
    planner: Planner,
    opts: SuiteOptions,
    case: Case,
    values: Any,
    declared: bool,
    refusal: type[Exception],
) -> None:
    try:
        result = call(planner, case.problem, values, Budget(), opts, case.name)
    except refusal:
        if declared:
            fail(f"{case.name}: declared in capabilities, but plan() refused it")
        return
    if not declared:
        fail(f"{case.name}: not declared in capabilities, but plan() handled it (got "
             f"{result.status}); declare it or raise {refusal.__name__}")  # fmt: skip
    if result.status is not Status.FOUND:
        fail(f"{case.name}: declared, but an open grid gave {result.status}")
    validated_cost(case, result, planner)


def check_declared_sessions(planner: Planner, opts: SuiteOptions) -> None:
    """``capabilities.session`` holds: none opens no session, fixed/moving start as said."""
    kind = planner.capabilities.session
    if planner.family is Family.INCREMENTAL and kind is SessionKind.NONE:
        fail("family 'incremental' promises replanning, but capabilities.session is 'none'")
    values = params(planner, opts)
    problem = Problem(Grid.empty(4, 4), (0, 0), (3, 3))
    if kind is SessionKind.NONE:
        try:
            planner.open_session(problem, values)
        except UnsupportedChangeError:
            return
        fail("open_session() returned a session, but capabilities.session is 'none'")
    session = planner.open_session(problem, values)
    first = session.replan()
    if first.status is not Status.FOUND:
        fail(f"a session on an open 4x4 grid gave {first.status}")
    try:
        moved = session.replan(start=(1, 1))
    except UnsupportedChangeError as exc:
        if kind is SessionKind.MOVING_START:
            fail(f"capabilities.session is 'moving-start', but replan(start=...) refused: {exc}")
        after = session.replan()  # the refused request changed nothing
        if after.status is not Status.FOUND or tuple(session.problem.start) != (0, 0):
            fail("after a refused start move the session no longer plans from its start")
        return
    if kind is SessionKind.FIXED_START:
        fail("capabilities.session is 'fixed-start', but replan(start=...) moved the start; "
             "raise UnsupportedChangeError or declare 'moving-start'")  # fmt: skip
    case = make_case("moved-start", problem.grid, (1, 1), (3, 3), problem.movement)
    if moved.status is not Status.FOUND or tuple(moved.path[0]) != (1, 1):
        fail(f"replan(start=(1, 1)) gave {moved.status}, path from {moved.path[:1].tolist()}")
    validated_cost(case, moved, planner)


def check_declared_param_roles(planner: Planner, opts: SuiteOptions) -> None:
    """Roles are known, one field each, numeric; the family's required role is there."""
    try:
        roles = param_roles(planner.Params)
    except ValueError as exc:
        fail(f"Params roles: {exc}")
    defaults = planner.Params()
    for kind, name in roles.items():
        value = getattr(defaults, name)
        if isinstance(value, bool) or not isinstance(value, int | float):
            fail(f"role {str(kind)!r} is on field {name!r}, whose default {value!r} is no number")
    required = _REQUIRED_ROLES.get(planner.family)
    if required is not None and required not in roles:
        fail(f"family {str(planner.family)!r} needs a field with role(ParamRole.{required.name})")
    params(planner, opts)


def check_execution_process(planner: Planner, opts: SuiteOptions) -> None:
    """``Execution.PROCESS``: planner, parameters and results survive the trip to a worker."""
    values = params(planner, opts)
    case = _open_case(Movement.OCTILE, Heuristic.OCTILE)
    result = call(planner, case.problem, values, Budget(), opts, case.name)
    for what, obj in (("the planner", planner), ("its Params", values), ("a PlanResult", result)):
        try:
            back = pickle.loads(pickle.dumps(obj))
        except Exception as exc:
            fail(f"{what} cannot be pickled for a worker process: {type(exc).__name__}: {exc} "
                 "(define the class at module level)")  # fmt: skip
        if type(back) is not type(obj):
            fail(f"{what} comes back from pickling as {type(back).__name__}")
    if pickle.loads(pickle.dumps(values)) != values:
        fail("the Params do not compare equal after a trip to a worker process")


def check_execution_thread(planner: Planner, opts: SuiteOptions) -> None:
    """``Execution.THREAD``: ``plan()`` lets other threads run Python and stops near its limit.

    ``plan()`` runs in a thread on a big grid with a 200 ms limit while this thread
    wakes every half millisecond and records its longest wait. With a long switch
    interval, a planner that holds the GIL keeps it for about that interval at a
    time; one that releases it in its long work lets this thread in at once. The
    best of three attempts counts (load on a shared machine only adds waiting).
    """
    values = params(planner, opts)
    problem = Problem(big_grid(), (0, 0), (BIG - 1, BIG - 1))
    # Warm up on the same problem, so compilation of what it runs stays out.
    call(planner, problem, values, Budget(time_limit_ms=1.0), opts, "warm-up")
    limit_ms = 200.0
    attempts: list[tuple[float, float]] = []
    old = sys.getswitchinterval()
    sys.setswitchinterval(_SWITCH_INTERVAL_S)
    try:
        for _ in range(3):
            stall_ms, took_ms = _watch(planner, problem, values, limit_ms, opts)
            attempts.append((stall_ms, took_ms))
            if stall_ms <= _MAX_STALL_MS and took_ms <= limit_ms + opts.time_slack_ms:
                return
    finally:
        sys.setswitchinterval(old)
    shown = "; ".join(f"longest wait {s:.0f} ms, returned after {t:.0f} ms" for s, t in attempts)
    fail(f"declared Execution.THREAD, but with a {limit_ms:g} ms limit: {shown} (allowed: "
         f"{_MAX_STALL_MS:g} ms wait, {limit_ms + opts.time_slack_ms:g} ms); release the GIL "
         "in long work (numba nogil=True) and poll the budget, or declare PROCESS")  # fmt: skip


def _watch(
    planner: Planner, problem: Problem, values: Any, limit_ms: float, opts: SuiteOptions
) -> tuple[float, float]:
    box: list[BaseException] = []

    def run() -> None:
        try:
            planner.plan(problem, values, Budget(time_limit_ms=limit_ms))
        except BaseException as exc:  # re-raised below
            box.append(exc)

    thread = threading.Thread(target=run, daemon=True, name=f"conformance-{planner.name}")
    t0 = last = time.perf_counter()
    thread.start()
    stall = 0.0
    while thread.is_alive():
        time.sleep(0.0005)
        now = time.perf_counter()
        stall = max(stall, now - last)
        last = now
        if now - t0 > opts.call_timeout_s:
            fail(f"plan() did not return within {opts.call_timeout_s:g} s")
    # The wait that ended with the thread (all of the run, if this thread got the
    # GIL back only then) counts too.
    now = time.perf_counter()
    stall, took = max(stall, now - last), now - t0
    if box:
        raise box[0]
    return stall * 1e3, took * 1e3
