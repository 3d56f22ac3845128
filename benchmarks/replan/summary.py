"""Summaries over sites, the target lines and the verdict on the replan target."""

from __future__ import annotations

import statistics
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from gridpilot.benchmarks.replan.sites import SiteResult, Skip

__all__ = [
    "TARGET_RATIO",
    "GroupKey",
    "Summary",
    "TargetLine",
    "summarise",
    "summary_rows",
    "target_lines",
    "verdict",
]


#: The issue's target: scratch expansions / replan expansions.
TARGET_RATIO = 10.0


@dataclass(frozen=True, slots=True)
class Summary:
    """Site results of one group (a grid or a size class; planner; placement; kind)."""

    sites: int
    skipped: int
    scratch: float  #: median scratch expansions
    astar: float  #: median A* expansions on the changed grid
    replan: float  #: median replan expansions
    ratio_median: float
    ratio_p10: float
    ratio_share: float  #: share of sites with ratio >= TARGET_RATIO
    relevant: float  #: median relevant cells
    band: float  #: median band cells among them
    cap_median: float
    cap_share: float  #: share of sites where the floor allows TARGET_RATIO
    reached: int  #: sites with ratio >= TARGET_RATIO among those where the floor allows it
    allowed: int  #: sites where the floor allows TARGET_RATIO
    at_floor: float  #: share of sites with replan expansions >= relevant cells
    two_pass: float  #: median LPA*/D* Lite floor (relevant + re-expanded)
    two_pass_cap: float  #: median of scratch / 2-pass floor
    at_two_pass: float  #: share of sites with replan expansions >= that floor
    time_ratio: float  #: median scratch / replan CPU time


def summarise(results: Sequence[SiteResult], skipped: int = 0) -> Summary:
    """Medians, the 10th percentile and shares over ``results`` (at least one)."""
    ratios = np.array([r.ratio for r in results])
    caps = np.array([r.cap for r in results])
    allowed = caps >= TARGET_RATIO
    return Summary(
        sites=len(results),
        skipped=skipped,
        scratch=statistics.median(r.scratch_expansions for r in results),
        astar=statistics.median(r.astar_expansions for r in results),
        replan=statistics.median(r.replan_expansions for r in results),
        ratio_median=float(np.median(ratios)),
        ratio_p10=float(np.percentile(ratios, 10)),
        ratio_share=float(np.mean(ratios >= TARGET_RATIO)),
        relevant=statistics.median(r.relevant for r in results),
        band=statistics.median(r.band for r in results),
        cap_median=float(np.median(caps)),
        cap_share=float(np.mean(allowed)),
        reached=int(np.sum(allowed & (ratios >= TARGET_RATIO))),
        allowed=int(np.sum(allowed)),
        at_floor=float(np.mean([r.replan_expansions >= r.relevant for r in results])),
        two_pass=statistics.median(r.two_pass for r in results),
        two_pass_cap=statistics.median(r.scratch_expansions / max(r.two_pass, 1) for r in results),
        at_two_pass=float(np.mean([r.replan_expansions >= r.two_pass for r in results])),
        time_ratio=statistics.median(r.scratch_ms / max(r.replan_ms, 1e-6) for r in results),
    )


GroupKey = tuple[str, str, str, str]


def _key(r: SiteResult | Skip, by_grid: bool) -> GroupKey:
    return (r.grid if by_grid else str(r.size_class), r.planner, r.placement, r.kind)


def _group(results: Iterable[SiteResult], by_grid: bool) -> dict[GroupKey, list[SiteResult]]:
    groups: dict[GroupKey, list[SiteResult]] = {}
    for r in results:
        groups.setdefault(_key(r, by_grid), []).append(r)
    return groups


def _skip_counts(skips: Iterable[Skip], by_grid: bool) -> dict[GroupKey, dict[str, int]]:
    counts: dict[GroupKey, dict[str, int]] = {}
    for k in skips:
        reasons = counts.setdefault(_key(k, by_grid), {})
        reasons[k.reason] = reasons.get(k.reason, 0) + 1
    return counts


@dataclass(frozen=True, slots=True)
class TargetLine:
    """One checked target: a (size class, planner, placement, kind) group."""

    passed: bool  #: median ratio >= TARGET_RATIO
    allows: bool  #: the median site's floor cap >= TARGET_RATIO
    every_site: bool  #: 10th percentile >= TARGET_RATIO (the claim at nine sites in ten)
    #: the planner stayed at or above the 2-pass floor at every site of the group, and
    #: that floor caps the median site below TARGET_RATIO
    two_pass_bound: bool
    text: str


def target_lines(results: Sequence[SiteResult], skips: Sequence[Skip] = ()) -> list[TargetLine]:
    """One line per (size class, planner, placement, kind), sorted as the results came.

    A group passes when its median ratio is at least :data:`TARGET_RATIO`; the floor
    allows the target when the median site's cap is at least that too.
    """
    out = []
    skipped = _skip_counts(skips, by_grid=False)
    for key, group in _group(results, by_grid=False).items():
        size, planner, placement, kind = key
        s = summarise(group, sum(skipped.get(key, {}).values()))
        passed = s.ratio_median >= TARGET_RATIO
        allows = s.cap_median >= TARGET_RATIO
        two_pass_bound = s.at_two_pass == 1.0 and s.two_pass_cap < TARGET_RATIO
        text = (
            f"[{'PASS' if passed else 'FAIL'}] {size}: {planner} {placement}, {kind}: "
            f"median {s.ratio_median:.1f}x, p10 {s.ratio_p10:.1f}x, "
            f">= {TARGET_RATIO:.0f}x at {s.ratio_share:.0%} of {s.sites} sites"
            + (f" (+{s.skipped} skipped)" if s.skipped else "")
            + "; floor cap "
            f"median {s.cap_median:.1f}x, {TARGET_RATIO:.0f}x attainable at "
            f"{s.cap_share:.0%} of sites, reached at {s.reached} of those {s.allowed}; "
            f"2-pass cap median {s.two_pass_cap:.1f}x"
        )
        if not passed and not allows:
            text += " (ruled out by the floor)"
        elif not passed and two_pass_bound:
            text += " (attainable, but not for a search that expands raised cells twice)"
        elif not passed:
            text += " (attainable, not reached)"
        line = TargetLine(passed, allows, s.ratio_p10 >= TARGET_RATIO, two_pass_bound, text)
        out.append(line)
    return out


def verdict(lines: Sequence[TargetLine]) -> str:
    """One line on the replan target, counted from the target lines."""
    passed = sum(t.passed for t in lines)
    floor_bound = sum(not t.passed and not t.allows for t in lines)
    open_ = len(lines) - passed - floor_bound
    robust = sum(t.every_site for t in lines)
    two_pass = sum(not t.passed and t.allows and t.two_pass_bound for t in lines)
    if passed == len(lines):
        head = "MET"
    elif open_ == 0:
        head = "NOT MET as stated, and not attainable for every local change"
    else:
        head = "NOT MET"
    return (
        f"Replan target (>= {TARGET_RATIO:.0f}x fewer expansions than from scratch after a "
        f"local change, 256 and 512): {head}: {passed} of {len(lines)} targets pass on the "
        f"median ({robust} also at the 10th percentile); {floor_bound} fail where the floor "
        f"caps the median site below {TARGET_RATIO:.0f}x; {open_} fail although the floor "
        f"allows {TARGET_RATIO:.0f}x, {two_pass} of them held below it by the planner's own "
        "2-pass floor."
    )


# -- printing ---------------------------------------------------------------------------


def summary_rows(results: Sequence[SiteResult], skips: Sequence[Skip]) -> list[list[str]]:
    """The replanning table's rows: one per (grid, planner, placement, kind)."""
    groups = _group(results, by_grid=True)
    skipped = _skip_counts(skips, by_grid=True)
    rows = []
    for key in dict.fromkeys([*groups, *skipped]):  # a group may hold skips only
        n_skipped = sum(skipped.get(key, {}).values())
        if key not in groups:
            why = ", ".join(f"{n} {reason}" for reason, n in sorted(skipped[key].items()))
            rows.append([*key, f"0+{n_skipped}", f"(no site measured: {why})"] + [""] * 14)
            continue
        s = summarise(groups[key], n_skipped)
        rows.append(
            [
                *key,
                f"{s.sites}" + (f"+{s.skipped}" if s.skipped else ""),
                f"{s.scratch:.0f}",
                f"{s.astar:.0f}",
                f"{s.replan:.0f}",
                f"{s.ratio_median:.1f}x",
                f"{s.ratio_p10:.1f}x",
                f"{s.ratio_share:.0%}",
                f"{s.relevant:.0f}",
                f"{s.band:.0f}",
                f"{s.cap_median:.1f}x",
                f"{s.cap_share:.0%}",
                f"{s.at_floor:.0%}",
                f"{s.two_pass:.0f}",
                f"{s.at_two_pass:.0%}",
                f"{s.time_ratio:.1f}x",
            ]
        )
    return rows
