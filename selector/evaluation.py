"""Evaluating selectors the way the algorithm-selection field does (ASlib).

For each priority, instances are split into cross-validation folds **by group**
(instance family or map), so near-identical grids never sit in both the training and
the test part. Each selector is fitted on the training folds and scored on the
held-out fold; scores pool every held-out instance (each is tested exactly once):

``accuracy``
    fraction of picks equal to the per-instance best planner (the virtual best
    solver, VBS; ties on the metric broken by solving time);
``best_metric_rate``
    fraction of picks whose metric equals the best (a tie counts: for ``path_cost``
    every optimal planner is right);
``mean_regret``, ``worst_regret``
    selected metric / best metric (1 is perfect; an unsolved or unmeasured pick
    counts as worst, see :mod:`gridpilot.selector.rows`);
``gap_closed``
    ``(SBS - selector) / (SBS - VBS)`` on mean regret, where the single best solver
    (SBS) is the one planner with the least mean regret on each training part
    (regret rather than raw metric, since instance sizes differ by orders of
    magnitude). 1 matches the VBS, 0 the SBS, negative is worse than the SBS;
    undefined (``None``) when the SBS already is the VBS on every held-out instance.
"""

from __future__ import annotations

import hashlib
import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from gridpilot.selector.calibrated import CalibratedSelector, fit_threshold, fit_tree
from gridpilot.selector.errors import CalibrationInputError
from gridpilot.selector.paper import FeatureSelector, PaperSelector, Priority
from gridpilot.selector.rows import (
    FAILURE_PENALTY,
    Observation,
    PerformanceTable,
    performance_table,
)

__all__ = [
    "DEFAULT_FITTERS",
    "Fitter",
    "Scores",
    "cross_validate",
    "gap_closed",
    "group_folds",
    "pick_regret",
    "render_scores",
]

#: Builds a selector from training observations.
Fitter = Callable[[Sequence[Observation]], FeatureSelector]
_RTOL = 1e-9


def _paper(_: Sequence[Observation]) -> FeatureSelector:
    return PaperSelector()


def _threshold(train: Sequence[Observation]) -> FeatureSelector:
    return CalibratedSelector(fit_threshold(train))


def _tree(train: Sequence[Observation]) -> FeatureSelector:
    return CalibratedSelector(fit_tree(train))


#: The three selectors compared side by side.
DEFAULT_FITTERS: Mapping[str, Fitter] = {"paper": _paper, "threshold": _threshold, "tree": _tree}


@dataclass(frozen=True, slots=True)
class Scores:
    """One selector's held-out scores for one priority (see the module docstring)."""

    selector: str
    priority: Priority
    instances: int
    folds: int
    accuracy: float
    best_metric_rate: float
    mean_regret: float
    worst_regret: float
    sbs_mean_regret: float
    gap_closed: float | None
    sbs: tuple[str, ...]

    def as_dict(self) -> dict[str, object]:
        """JSON-able form (stored with a calibration)."""
        return {
            "selector": self.selector,
            "priority": str(self.priority),
            "instances": self.instances,
            "folds": self.folds,
            "accuracy": self.accuracy,
            "best_metric_rate": self.best_metric_rate,
            "mean_regret": self.mean_regret,
            "worst_regret": self.worst_regret,
            "sbs_mean_regret": self.sbs_mean_regret,
            "gap_closed": self.gap_closed,
            "sbs": list(self.sbs),
        }


def gap_closed(selector: float, sbs: float, vbs: float = 1.0) -> float | None:
    """Fraction of the SBS-VBS gap (in mean regret) the selector closes."""
    gap = sbs - vbs
    if gap <= _RTOL * max(1.0, abs(sbs)):
        return None
    return (sbs - selector) / gap


def group_folds(groups: Iterable[str], folds: int) -> list[frozenset[str]]:
    """Split groups into at most ``folds`` parts of similar size, deterministically.

    Biggest groups first, each to the part with the fewest instances so far (ties by a
    hash of the name, so the split does not follow the alphabet).
    """
    sizes: dict[str, int] = {}
    for g in groups:
        sizes[g] = sizes.get(g, 0) + 1
    k = min(folds, len(sizes))
    if k < 2:
        raise CalibrationInputError(
            f"cross-validation by group needs at least 2 groups, got {len(sizes)}"
        )
    parts: list[set[str]] = [set() for _ in range(k)]
    load = [0] * k

    def digest(name: str) -> str:
        return hashlib.sha256(name.encode()).hexdigest()

    for g in sorted(sizes, key=lambda g: (-sizes[g], digest(g))):
        i = min(range(k), key=lambda i: (load[i], i))
        parts[i].add(g)
        load[i] += sizes[g]
    return [frozenset(p) for p in parts]


def pick_regret(table: PerformanceTable, row: int, planner: str) -> float:
    """Regret of picking ``planner`` on instance ``row`` (worst when unmeasured there)."""
    best = max(float(table.best_value[row]), 1e-9)
    col = table.column(planner)
    if col is not None:
        return max(float(table.values[row, col]), 1e-9) / best
    solved = table.values[row][table.solved[row]]
    worst = float(solved.max()) if solved.size else best
    return FAILURE_PENALTY * max(worst, 1e-9) / best


def _score(
    name: str,
    table: PerformanceTable,
    picks: Sequence[str],
    sbs_regret: NDArray[np.float64],
    sbs_names: Sequence[str],
    folds: int,
) -> Scores:
    vbs = table.best_planner()
    regret = np.array([pick_regret(table, r, p) for r, p in enumerate(picks)], dtype=np.float64)
    correct = [p == table.planners[vbs[r]] for r, p in enumerate(picks)]
    mean = float(regret.mean())
    sbs_mean = float(sbs_regret.mean())
    return Scores(
        selector=name,
        priority=table.priority,
        instances=len(picks),
        folds=folds,
        accuracy=float(np.mean(correct)),
        best_metric_rate=float(np.mean(regret <= 1.0 + _RTOL)),
        mean_regret=mean,
        worst_regret=float(regret.max()),
        sbs_mean_regret=sbs_mean,
        gap_closed=gap_closed(mean, sbs_mean),
        sbs=tuple(dict.fromkeys(sbs_names)),
    )


def cross_validate(
    observations: Iterable[Observation],
    *,
    fitters: Mapping[str, Fitter] = DEFAULT_FITTERS,
    folds: int = 5,
    priorities: Sequence[Priority] = tuple(Priority),
    baselines: bool = True,
) -> list[Scores]:
    """Held-out scores of each selector for each priority (group-wise folds).

    With ``baselines`` the SBS and the VBS are scored as selectors too (rows ``sbs``
    and ``vbs``), as ASlib tables do.
    """
    observations = list(observations)
    out: list[Scores] = []
    for priority in priorities:
        table = performance_table(observations, priority)
        if not table.instances:
            continue
        if len(set(table.groups)) < 2:
            raise CalibrationInputError(
                f"cross-validation by group needs at least 2 groups with a solved instance "
                f"for {priority}, got {len(set(table.groups))}"
            )
        parts = group_folds(table.groups, folds)
        picks: dict[str, list[str]] = {name: [""] * len(table.instances) for name in fitters}
        sbs_picks = [""] * len(table.instances)
        sbs_names: list[str] = []
        for part in parts:
            test_rows = [r for r, g in enumerate(table.groups) if g in part]
            train_rows = [r for r, g in enumerate(table.groups) if g not in part]
            train = [o for o in observations if o.group not in part]
            train_regret = table.subset(train_rows).regret()
            # A planner never measured in training cannot be the SBS.
            measured = table.subset(train_rows).solved.any(axis=0)
            means = np.where(measured, train_regret.mean(axis=0), np.inf)
            sbs = table.planners[int(np.argmin(means))]
            sbs_names.append(sbs)
            for r in test_rows:
                sbs_picks[r] = sbs
            for name, fitter in fitters.items():
                selector = fitter(train)
                for r in test_rows:
                    picks[name][r] = selector.decide(table.features[r], priority).planner
        sbs_regret = np.array(
            [pick_regret(table, r, p) for r, p in enumerate(sbs_picks)], dtype=np.float64
        )
        for name in fitters:
            out.append(_score(name, table, picks[name], sbs_regret, sbs_names, len(parts)))
        if baselines:
            vbs_picks = [table.planners[c] for c in table.best_planner()]
            out.append(_score("sbs", table, sbs_picks, sbs_regret, sbs_names, len(parts)))
            out.append(_score("vbs", table, vbs_picks, sbs_regret, sbs_names, len(parts)))
    return out


def _fmt(x: float | None, digits: int = 3) -> str:
    if x is None:
        return "n/a"
    if math.isinf(x):
        return "inf"
    return f"{x:.{digits}f}"


def render_scores(scores: Sequence[Scores], *, fmt: str = "markdown") -> str:
    """The scores as a Markdown (``markdown``) or aligned plain-text (``text``) table."""
    header = [
        "priority",
        "selector",
        "instances",
        "accuracy",
        "best metric",
        "mean regret",
        "worst regret",
        "SBS",
        "SBS regret",
        "gap closed",
    ]
    rows = [
        [
            str(s.priority),
            s.selector,
            str(s.instances),
            _fmt(s.accuracy),
            _fmt(s.best_metric_rate),
            _fmt(s.mean_regret),
            _fmt(s.worst_regret),
            "/".join(s.sbs),
            _fmt(s.sbs_mean_regret),
            _fmt(s.gap_closed),
        ]
        for s in scores
    ]
    if fmt == "markdown":
        lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
        lines += ["| " + " | ".join(r) + " |" for r in rows]
        return "\n".join(lines)
    if fmt == "text":
        widths = [max(len(c) for c in col) for col in zip(header, *rows, strict=False)]
        return "\n".join(
            "  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)) for r in [header, *rows]
        )
    raise ValueError(f"unknown format {fmt!r}; choose markdown or text")
