"""Cross-validated ASlib scores: a hand-checked tiny case, and properties of the
virtual best (VBS) and single best (SBS) solvers on random tables."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from synthetic import distance_world

from gridpilot.selector import Observation, Priority
from gridpilot.selector.errors import CalibrationInputError
from gridpilot.selector.evaluation import (
    DEFAULT_FITTERS,
    cross_validate,
    gap_closed,
    group_folds,
    render_scores,
)
from gridpilot.selector.paper import Decision, FeatureSelector, PaperSelector


def obs(instance: str, group: str, d: float, planner: str, time: float | None) -> Observation:
    return Observation(
        instance_id=instance,
        group=group,
        features={"sg_distance_euclidean": d},
        planner=planner,
        planner_version="1",
        status="found" if time is not None else "fault",
        path_cost=1.0,
        memory_kb=1.0,
        solving_time_ms=time,
    )


TINY = [
    obs("i0", "g0", 10, "A", 1), obs("i0", "g0", 10, "B", 2),
    obs("i1", "g0", 20, "A", 1), obs("i1", "g0", 20, "B", 4),
    obs("i2", "g1", 200, "A", 4), obs("i2", "g1", 200, "B", 1),
    obs("i3", "g1", 300, "A", 3), obs("i3", "g1", 300, "B", 1),
]  # fmt: skip


class Always:
    def __init__(self, planner: str) -> None:
        self.planner = planner

    @property
    def name(self) -> str:
        return f"always-{self.planner}"

    def select(self, problem: object, priority: Priority) -> Decision:
        raise NotImplementedError

    def decide(self, features: Mapping[str, float], priority: Priority) -> Decision:
        return Decision(self.planner, priority, self.name, "always")


def always_a(_: Sequence[Observation]) -> FeatureSelector:
    return Always("A")


def paper(_: Sequence[Observation]) -> FeatureSelector:
    return PaperSelector()


def test_tiny_case_by_hand() -> None:
    scores = cross_validate(
        TINY,
        fitters={"A": always_a, "paper": paper},
        priorities=[Priority.SOLVING_TIME],
    )
    by = {s.selector: s for s in scores}
    # Holding out g0 trains on g1 where B is best: SBS = B, regrets 2 and 4 on g0;
    # holding out g1 gives SBS = A, regrets 4 and 3: SBS mean (2+4+4+3)/4 = 3.25.
    assert by["sbs"].sbs == ("B", "A") or by["sbs"].sbs == ("A", "B")
    assert by["sbs"].mean_regret == pytest.approx(3.25)
    assert by["sbs"].gap_closed == pytest.approx(0.0)
    # Always A: regrets 1, 1, 4, 3 -> mean 2.25, closes (3.25-2.25)/(3.25-1) of the gap.
    a = by["A"]
    assert (a.accuracy, a.mean_regret, a.worst_regret) == (0.5, 2.25, 4.0)
    assert a.gap_closed == pytest.approx(1.0 / 2.25)
    # The paper rule picks ARA* (distances < 140), unmeasured here: 10 x worst / best.
    p = by["paper"]
    assert p.accuracy == 0.0
    assert p.mean_regret == pytest.approx((20 + 40 + 40 + 30) / 4)
    assert p.gap_closed == pytest.approx((3.25 - 32.5) / 2.25)
    assert by["vbs"].mean_regret == 1.0 and by["vbs"].gap_closed == 1.0
    assert a.folds == 2 and a.instances == 4


def test_group_folds_never_split_a_group() -> None:
    groups = [f"g{i % 7}" for i in range(100)]
    parts = group_folds(groups, 5)
    assert len(parts) == 5
    assert sorted(g for p in parts for g in p) == sorted(set(groups))
    with pytest.raises(CalibrationInputError, match="2 groups"):
        group_folds(["only"] * 5, 5)


def test_gap_closed_undefined_without_a_gap() -> None:
    assert gap_closed(1.0, 1.0) is None
    assert gap_closed(1.5, 2.0) == 0.5


def test_calibrated_selectors_close_the_gap_on_a_learnable_world() -> None:
    scores = cross_validate(distance_world(n=200, seed=3), fitters=DEFAULT_FITTERS)
    by = {(s.selector, s.priority): s for s in scores}
    for method in ("threshold", "tree"):
        s = by[method, Priority.SOLVING_TIME]
        assert s.gap_closed is not None and s.gap_closed > 0.9
        assert s.accuracy > 0.9
    text = render_scores(scores, fmt="text")
    assert "gap closed" in text.splitlines()[0]
    md = render_scores(scores)
    assert md.count("\n") == len(scores) + 1 and md.startswith("| priority |")


@settings(max_examples=25, deadline=None)
@given(
    st.integers(4, 16),
    st.integers(2, 5),
    st.lists(st.sampled_from(["p", "q", "r"]), min_size=2, max_size=3, unique=True),
    st.data(),
)
def test_vbs_and_sbs_properties(
    n: int, n_groups: int, planners: list[str], data: st.DataObject
) -> None:
    rows = []
    for i in range(n):
        d = data.draw(st.floats(1, 500))
        for p in planners:
            t = data.draw(st.one_of(st.none(), st.floats(0.01, 100)))
            rows.append(obs(f"i{i}", f"g{i % n_groups}", d, p, t))
    solved_groups = {o.group for o in rows if o.status == "found"}
    if len(solved_groups) < 2:  # nothing to hold out: refused, not scored
        if solved_groups:
            with pytest.raises(CalibrationInputError, match="at least 2 groups"):
                cross_validate(rows, priorities=[Priority.SOLVING_TIME])
        else:
            assert cross_validate(rows, priorities=[Priority.SOLVING_TIME]) == []
        return
    scores = cross_validate(rows, priorities=[Priority.SOLVING_TIME])
    by = {s.selector: s for s in scores}
    vbs, sbs = by["vbs"], by["sbs"]
    assert vbs.accuracy == 1.0 and vbs.mean_regret == 1.0 and vbs.worst_regret == 1.0
    assert vbs.gap_closed in (1.0, None)
    assert sbs.gap_closed is None or sbs.gap_closed == pytest.approx(0.0)
    for s in scores:
        assert s.mean_regret >= 1.0 and s.worst_regret >= s.mean_regret
        assert 0.0 <= s.accuracy <= s.best_metric_rate <= 1.0
        if s.gap_closed is not None:
            assert s.gap_closed <= 1.0 + 1e-9
