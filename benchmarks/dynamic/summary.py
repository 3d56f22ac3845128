"""Tables and the issue's targets from episode rows, and the measurements the rows
cannot give: AD*'s first solution against D* Lite's optimal plan, the fixed cost of
one incremental replan call (the floor of the total-time target), and the clock's
own noise (the floor of every "maximum move time" figure).
"""

from __future__ import annotations

import statistics
import time
from collections import defaultdict
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np

from gridpilot.plugins.contract import Budget, Problem
from gridpilot.plugins.registry import Registry

__all__ = [
    "adstar_first_solution",
    "clock_noise",
    "replan_call_floor",
    "setting_table",
    "table_cells",
    "targets",
]


def _label(setting: Mapping[str, Any]) -> str:
    size, dens = setting.get("size"), setting.get("density")
    where = setting.get("map") or f"random {size}² d={dens}"
    if setting["kind"] == "unknown":
        return f"{where} r={setting['radius']}"
    return f"{where} k={setting['k']}/5"


def setting_table(rows: Iterable[Mapping[str, Any]], by: Sequence[str]) -> list[dict[str, Any]]:
    """Per planner and setting (the ``by`` keys of ``setting``): medians and worst."""
    groups: dict[tuple[Any, ...], list[Mapping[str, Any]]] = defaultdict(list)
    for row in rows:
        groups[(row["planner"], *(row["setting"].get(k) for k in by))].append(row)
    table = []
    for key, members in sorted(groups.items(), key=lambda kv: tuple(str(x) for x in kv[0])):
        reached = [r for r in members if r["status"] == "reached"]
        ratios = [r["cost_ratio"] for r in reached if r["cost_ratio"] is not None]
        table.append(
            {
                "planner": key[0],
                **dict(zip(by, key[1:], strict=True)),
                "episodes": len(members),
                "reached": len(reached),
                "total_ms": statistics.median(r["total_planning_ms"] for r in members),
                "max_move_ms": statistics.median(r["max_move_planning_ms"] for r in members),
                "worst_max_move_ms": max(r["max_move_planning_ms"] for r in members),
                "max_later_move_ms": statistics.median(r["max_later_move_ms"] for r in members),
                "cost_ratio": statistics.median(ratios) if ratios else None,
            }
        )
    return table


def _paired(rows: Iterable[Mapping[str, Any]], a: str, b: str, metric: str) -> list[float]:
    by_case: dict[str, dict[str, float]] = defaultdict(dict)
    for row in rows:
        by_case[row["case_key"]][row["planner"]] = float(row[metric])
    return [v[a] / v[b] for v in by_case.values() if a in v and b in v and v[b] > 0 and v[a] > 0]


def _target_rows(rows: Iterable[Mapping[str, Any]]) -> list[Mapping[str, Any]]:
    out = []
    for row in rows:
        s = row["setting"]
        if s["kind"] != "unknown":
            continue
        if (s.get("map") is None and s["size"] == 256 and s["density"] == 0.25) or (
            s.get("map") is not None and s["size"] == 512
        ):
            out.append(row)
    return out


def _floor_bounds(rows: Iterable[Mapping[str, Any]], planner: str, floor_ms: float) -> list[float]:
    """Per case, repeated A*'s total over the least ``planner`` could have taken: its
    own first move (the initial search) plus every later replan at the call floor."""
    by_case: dict[str, dict[str, Mapping[str, Any]]] = defaultdict(dict)
    for row in rows:
        by_case[row["case_key"]][row["planner"]] = row
    out = []
    for case in by_case.values():
        mine, astar = case.get(planner), case.get("astar")
        if mine is None or astar is None or mine.get("first_move_ms") is None:
            continue
        least = float(mine["first_move_ms"]) + max(0, int(mine["replans"]) - 1) * floor_ms
        if least > 0:
            out.append(float(astar["total_planning_ms"]) / least)
    return out


def targets(
    rows: Iterable[Mapping[str, Any]], floor_ms: Mapping[str, float] | None = None
) -> list[dict[str, Any]]:
    """The issue's targets on unknown terrain (random 256² d=0.25 and 512² maps, r 1-7).

    With ``floor_ms`` (a replan call's fixed cost per planner, see
    :func:`replan_call_floor`), the total-time targets also say how far the ratio
    could go if every repair cost nothing beyond that floor.
    """
    chosen = _target_rows(rows)
    out = []
    for planner in ("dstar_lite", "dstar"):
        ratios = _paired(chosen, "astar", planner, "total_planning_ms")
        med = statistics.median(ratios) if ratios else float("nan")
        measured = f"median A*/{planner} = {med:.2f}x over {len(ratios)} cases"
        if floor_ms is not None and planner in floor_ms:
            bounds = _floor_bounds(chosen, planner, floor_ms[planner])
            if bounds:
                measured += (
                    f"; at most {statistics.median(bounds):.1f}x (median; "
                    f"{sum(b >= 10.0 for b in bounds)} of {len(bounds)} cases reach 10x) even "
                    f"if every replan after the first cost only the call floor of "
                    f"{floor_ms[planner] * 1000:.1f} µs"
                )
        out.append(
            {
                "target": f"{planner} total planning time >= 10x less than repeated A*",
                "measured": measured,
                "met": bool(ratios) and med >= 10.0,
            }
        )
    for metric, what in (
        ("max_move_planning_ms", "every move"),
        ("max_later_move_ms", "moves after the first"),
    ):
        ratios = _paired(chosen, "astar", "dstar_lite", metric)
        med = statistics.median(ratios) if ratios else float("nan")
        out.append(
            {
                "target": f"dstar_lite max move time <= 1/5 of repeated A*'s ({what})",
                "measured": f"median A*/dstar_lite = {med:.2f}x over {len(ratios)} cases",
                "met": bool(ratios) and med >= 5.0,
            }
        )
    for planner in ("rtaastar", "lrtastar"):
        mine = [r for r in chosen if r["planner"] == planner]
        if not mine:
            continue
        worst_all = max(r["max_move_planning_ms"] for r in mine)
        worst_later = max(r["max_later_move_ms"] for r in mine)
        med_later = statistics.median(r["max_later_move_ms"] for r in mine)
        measured = (
            f"moves after the first: median over episodes {med_later:.3f} ms, worst "
            f"{worst_later:.3f} ms; with the first (agent set-up): worst {worst_all:.3f} ms"
        )
        out.append(
            {
                "target": f"{planner} (lookahead 250) max move time <= 0.2 ms, median episode",
                "measured": measured,
                "met": med_later <= 0.2,
            }
        )
        out.append(
            {
                "target": f"{planner} (lookahead 250) max move time <= 0.2 ms, every episode",
                "measured": measured,
                "met": worst_later <= 0.2,
            }
        )
    return out


def _cpu_ms(fn: Any) -> tuple[float, Any]:
    t0 = time.thread_time_ns()
    out = fn()
    return (time.thread_time_ns() - t0) / 1e6, out


def adstar_first_solution(
    registry: Registry,
    problems: Sequence[Problem],
    repeats: int = 3,
    names: Sequence[str] | None = None,
) -> dict[str, Any]:
    """AD*'s first solution against D* Lite's (optimal) plan, interleaved runs.

    The first solution is timed as a user gets it: a ``plan()`` call whose schedule
    stops after its first pass (``final_epsilon = initial_epsilon``), set-up
    included, in CPU time like D* Lite's call. The full schedule runs beside it
    to check that its last solution is optimal.
    """
    ad, lite = registry.get("adstar"), registry.get("dstar_lite")
    ad_p, lite_p = ad.parse_params({}), lite.parse_params({})
    first_p = ad.parse_params({"final_epsilon": ad_p.initial_epsilon})
    ratios, optimal = [], True
    per = []
    for problem in problems:
        for warm in (first_p, ad_p):
            ad.plan(problem, warm, Budget())
        lite.plan(problem, lite_p, Budget())
        firsts, lites = [], []
        for _ in range(repeats):
            t_first, res_first = _cpu_ms(lambda p=problem: ad.plan(p, first_p, Budget()))
            firsts.append(t_first)
            t_lite, ref = _cpu_ms(lambda p=problem: lite.plan(p, lite_p, Budget()))
            lites.append(t_lite)
            res = ad.plan(problem, ad_p, Budget())
            final_cost = res.solutions[-1].cost
            d = np.abs(np.diff(ref.path, axis=0))
            ref_cost = float(len(d) - np.count_nonzero(d[:, 0] & d[:, 1])) + 2**0.5 * float(
                np.count_nonzero(d[:, 0] & d[:, 1])
            )
            optimal &= abs(final_cost - ref_cost) <= 1e-6 * max(1.0, ref_cost)
        f, lt = statistics.median(firsts), statistics.median(lites)
        ratios.append(lt / f if f > 0 else float("inf"))
        per.append((f, lt, res_first.expansions, ref.expansions))
    labels = list(names) if names is not None else [f"#{i}" for i in range(len(per))]
    target = (
        "adstar first solution >= 3x sooner than dstar_lite's optimal one (512² maps), "
        "final solution optimal"
    )
    if not ratios:
        return {
            "target": target,
            "measured": "not measured: no 512x512 MovingAI map (set GRIDPILOT_MOVINGAI_DIR)",
            "met": False,
        }
    med = statistics.median(ratios)
    return {
        "target": target,
        "measured": f"median dstar_lite/adstar-first = {med:.2f}x over {len(ratios)} maps; "
        f"final solutions optimal: {optimal}; per map (first ms, dstar_lite ms, first "
        "pass expansions, dstar_lite expansions): "
        + ", ".join(
            f"{name} ({a:.2f}, {b:.2f}, {ea}, {eb})"
            for name, (a, b, ea, eb) in zip(labels, per, strict=True)
        ),
        "met": bool(ratios) and med >= 3.0 and optimal,
    }


def replan_call_floor(registry: Registry, problem: Problem, calls: int = 300) -> dict[str, float]:
    """CPU time of one D* Lite / D* replan with nothing to repair (the per-move floor)."""
    out = {}
    for name in ("dstar_lite", "dstar"):
        planner = registry.get(name)
        session = planner.open_session(problem, planner.parse_params({}))
        session.replan()
        times = []
        for _ in range(calls):
            t, _res = _cpu_ms(lambda session=session: session.replan())
            times.append(t)
        out[name] = statistics.median(times)
    return out


def claims(rows: Iterable[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """The literature's claims, checked on every unknown-terrain case of the sweep."""
    unknown = [r for r in rows if r["setting"]["kind"] == "unknown"]
    out = []
    dstar = _paired(unknown, "astar", "dstar", "total_planning_ms")
    med = statistics.median(dstar) if dstar else float("nan")
    low = min(dstar, default=float("nan"))
    out.append(
        {
            "claim": "Stentz (1995): Focussed D* is one to two orders of magnitude faster than "
            "repeated A* in unknown terrain",
            "measured": f"A*/D* total planning time: median {med:.1f}x, smallest {low:.1f}x, "
            f"over {len(dstar)} cases",
            "holds": bool(dstar) and med >= 10.0,
        }
    )
    for metric, what in (
        ("total_planning_ms", "total planning time"),
        ("expansions", "expansions"),
    ):
        ratios = _paired(unknown, "dstar", "dstar_lite", metric)
        med = statistics.median(ratios) if ratios else float("nan")
        share = sum(r >= 1.0 for r in ratios) / len(ratios) if ratios else float("nan")
        out.append(
            {
                "claim": f"Koenig and Likhachev (2002): D* Lite is at least as efficient as "
                f"Focussed D* ({what})",
                "measured": f"D*/D* Lite {what}: median {med:.2f}x; D* Lite at least as good in "
                f"{share:.0%} of {len(ratios)} cases",
                "holds": bool(ratios) and med >= 1.0,
            }
        )
    for planner in ("rtaastar", "lrtastar"):
        mine = [r for r in unknown if r["planner"] == planner]
        if not mine:
            continue
        worst = max(r["max_later_move_ms"] for r in mine)
        lite = [r["max_later_move_ms"] for r in unknown if r["planner"] == "astar"]
        out.append(
            {
                "claim": "Real-time search bounds the time per move by its lookahead "
                f"({planner}, 250)",
                "measured": f"worst move after the first over {len(mine)} episodes of every size: "
                f"{worst:.3f} ms (repeated A*'s worst: {max(lite, default=float('nan')):.3f} ms)",
                "holds": worst <= 0.2,
            }
        )
    return out


def table_cells(row: Mapping[str, Any], by: Sequence[str]) -> list[str]:
    """One :func:`setting_table` row as the printed and the Markdown tables show it."""
    ratio = "-" if row["cost_ratio"] is None else f"{row['cost_ratio']:.3f}"
    return [
        str(row["planner"]),
        *(str(row[b]) for b in by),
        f"{row['reached']}/{row['episodes']}",
        f"{row['total_ms']:.2f}",
        f"{row['max_move_ms']:.3f}",
        f"{row['worst_max_move_ms']:.3f}",
        f"{row['max_later_move_ms']:.3f}",
        ratio,
    ]


def clock_noise(samples: int = 3000, size: int = 8192) -> dict[str, float]:
    """The same fixed piece of work (sorting a copy of ``size`` random floats, about
    0.1 ms) timed ``samples`` times with the moves' clock (this thread's CPU time).

    The work never changes, so its spread is the machine's: on a virtual machine the
    host's interruptions are counted as the guest thread's CPU time. The maximum of
    ``samples`` timings is what a "maximum move time" over as many moves carries
    even when every move does the same work.
    """
    data = np.random.default_rng(0).random(size)
    np.sort(data.copy())
    times = []
    for _ in range(samples):
        t, _out = _cpu_ms(lambda: np.sort(data.copy()))
        times.append(t)
    arr = np.asarray(times)
    return {
        "median_ms": float(np.median(arr)),
        "p99_ms": float(np.percentile(arr, 99)),
        "p999_ms": float(np.percentile(arr, 99.9)),
        "max_ms": float(arr.max()),
        "max_over_median": float(arr.max() / np.median(arr)),
    }
