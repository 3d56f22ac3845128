"""The claims language: a paper statement as a named predicate over :class:`Aggregates`.

A :class:`Claim` pairs the paper's words with the preset it is about and a check
that answers holds (``True``), does not hold (``False``) or cannot be decided
(``None``), with the numbers that decided it. The builders below (lowest or highest
everywhere, a crossover, a comparison, growth, stability) cover every statement the
paper's sections 4 and 6 make; the claims themselves are data in
:mod:`gridpilot.benchmarks.report.paper_claims`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from gridpilot.benchmarks.presets import PAPER_PLANNERS
from gridpilot.benchmarks.report.aggregate import NAMES, Aggregates

__all__ = [
    "Check",
    "Claim",
    "always",
    "check_claims",
    "claims_markdown",
    "compare",
    "crossover",
    "extreme_everywhere",
    "increases",
    "stable",
]

#: A claim's predicate: the verdict (``None``: undecided) and the numbers behind it.
Check = Callable[[Aggregates], tuple[bool | None, str]]


@dataclass(frozen=True, slots=True)
class Claim:
    """A statement of the paper, the sweep it is about, and a predicate over the data."""

    where: str
    text: str
    preset: str
    check: Check


def _need(agg: Aggregates, metric: str, planners: Sequence[str]) -> str | None:
    missing = [p for p in planners if p not in agg.data.get(metric, {})]
    return f"no {metric} data for {', '.join(missing)}" if missing else None


def _paper_planners(agg: Aggregates) -> list[str]:
    return [p for p in agg.planners if p in PAPER_PLANNERS]


def _best_at(
    agg: Aggregates, metric: str, x: Any, *, worst: bool = False, exclude: Sequence[str] = ()
) -> tuple[str, float] | None:
    vals = [(agg.mean(metric, p, x), p) for p in _paper_planners(agg) if p not in exclude]
    present = [(v, p) for v, p in vals if v is not None]
    if not present:
        return None
    v, p = (max if worst else min)(present)
    return p, v


def extreme_everywhere(
    planner: str,
    metric: str,
    *,
    worst: bool = False,
    tie_rel: float = 1e-6,
    xs: Callable[[Any], bool] = lambda x: True,
    exclude: Sequence[str] = (),
) -> Check:
    """``planner`` has the lowest (or highest) mean of ``metric`` at every setting;
    ties within ``tie_rel`` count as holding (several optimal planners tie on cost)."""

    def check(agg: Aggregates) -> tuple[bool | None, str]:
        if (msg := _need(agg, metric, [planner])) is not None:
            return None, msg
        bad = []
        parts = []
        for x in agg.xs:
            if not xs(x):
                continue
            mine = agg.mean(metric, planner, x)
            other = _best_at(agg, metric, x, worst=worst, exclude=exclude)
            if mine is None or other is None:
                continue
            op, ov = other
            ok = mine >= ov * (1 - tie_rel) if worst else mine <= ov * (1 + tie_rel)
            parts.append(
                f"{x}: {NAMES.get(planner, planner)} {mine:.3g} vs {'max' if worst else 'min'} "
                f"{NAMES.get(op, op)} {ov:.3g}"
            )
            if not ok:
                bad.append(str(x))
        if not parts:
            return None, "no settings to compare"
        verdict = not bad
        summary = "at every setting" if verdict else f"fails at {', '.join(bad)}"
        return verdict, summary + "; " + "; ".join(parts)

    return check


def crossover(before: str, after: str, threshold: float) -> Check:
    def check(agg: Aggregates) -> tuple[bool | None, str]:
        if (msg := _need(agg, "solving_time_ms", [before, after])) is not None:
            return None, msg
        bad, parts = [], []
        for x in agg.xs:
            want = before if float(x) < threshold else after
            best = _best_at(agg, "solving_time_ms", x)
            if best is None:
                continue
            parts.append(f"{x}: fastest {NAMES.get(best[0], best[0])} {best[1]:.3g} ms")
            if best[0] != want:
                bad.append(str(x))
        verdict = not bad
        return verdict, (
            "holds at every distance" if verdict else f"fails at {', '.join(bad)}"
        ) + "; " + "; ".join(parts)

    return check


def compare(a: str, b: str, metric: str, xs: Callable[[Any], bool]) -> Check:
    """``a`` below ``b`` on ``metric`` at every setting selected by ``xs``."""

    def check(agg: Aggregates) -> tuple[bool | None, str]:
        if (msg := _need(agg, metric, [a, b])) is not None:
            return None, msg
        bad, parts = [], []
        for x in agg.xs:
            if not xs(x):
                continue
            va, vb = agg.mean(metric, a, x), agg.mean(metric, b, x)
            if va is None or vb is None:
                continue
            parts.append(f"{x}: {va:.3g} vs {vb:.3g}")
            if not va < vb:
                bad.append(str(x))
        if not parts:
            return None, "no settings to compare"
        return not bad, (
            "at every setting" if not bad else f"fails at {', '.join(bad)}"
        ) + "; " + "; ".join(parts)

    return check


def increases(metric: str) -> Check:
    """Every paper planner's mean at the largest setting exceeds the smallest's."""

    def check(agg: Aggregates) -> tuple[bool | None, str]:
        if len(agg.xs) < 2:
            return None, "fewer than two settings"
        bad, parts = [], []
        for p in _paper_planners(agg):
            lo, hi = agg.mean(metric, p, agg.xs[0]), agg.mean(metric, p, agg.xs[-1])
            if lo is None or hi is None:
                continue
            parts.append(f"{NAMES.get(p, p)} {lo:.3g} -> {hi:.3g}")
            if not hi > lo:
                bad.append(NAMES.get(p, p))
        if not parts:
            return None, "no data"
        return not bad, (
            "for every planner" if not bad else f"not for {', '.join(bad)}"
        ) + "; " + "; ".join(parts)

    return check


def stable(planner: str, metric: str, ratio: float) -> Check:
    def check(agg: Aggregates) -> tuple[bool | None, str]:
        series = [agg.mean(metric, planner, x) for x in agg.xs]
        vals = [v for v in series if v is not None]
        if len(vals) < 2:
            return None, f"no {metric} data for {planner}"
        r = max(vals) / min(vals) if min(vals) > 0 else math.inf
        return (
            r <= ratio,
            f"max/min over sizes = {r:.2f} (stable means <= {ratio:g}); "
            + ", ".join(
                f"{x}: {v:.3g}" for x, v in zip(agg.xs, series, strict=True) if v is not None
            ),
        )

    return check


def always(x: Any) -> bool:
    return True


def check_claims(aggs: Sequence[Aggregates], claims: Sequence[Claim]) -> list[dict[str, Any]]:
    """Each claim against the sweep of its preset (the newest, if several)."""
    by_preset = {a.preset: a for a in sorted(aggs, key=lambda a: a.sweep_id)}
    out: list[dict[str, Any]] = []
    for c in claims:
        agg = by_preset.get(c.preset)
        if agg is None:
            out.append(
                {
                    "section": c.where,
                    "claim": c.text,
                    "preset": c.preset,
                    "holds": None,
                    "detail": "preset not in the report's sweeps",
                }
            )
            continue
        holds, detail = c.check(agg)
        out.append(
            {
                "section": c.where,
                "claim": c.text,
                "preset": c.preset,
                "sweep": agg.sweep_id,
                "holds": holds,
                "detail": detail,
            }
        )
    return out


def claims_markdown(checked: Sequence[dict[str, Any]]) -> str:
    """The verdicts as a markdown table, with a one-line count above it."""
    word = {True: "holds", False: "does not hold", None: "not checked"}
    n_true = sum(1 for c in checked if c["holds"] is True)
    n_false = sum(1 for c in checked if c["holds"] is False)
    lines = [
        f"{n_true} of the paper's claims hold on our data, {n_false} do not, "
        f"{len(checked) - n_true - n_false} could not be checked.",
        "",
        "| § | claim | verdict | numbers |",
        "|---|---|---|---|",
    ]
    for c in checked:
        detail = str(c["detail"]).replace("|", "/")
        lines.append(f"| {c['section']} | {c['claim']} | **{word[c['holds']]}** | {detail} |")
    return "\n".join(lines)
