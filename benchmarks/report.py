"""Reports: the paper's figures, a Table-1-style table, and its claims checked.

For each sweep the varied parameter (``size``, ``sg_distance``, ``density``, ``walls``,
``wall_length``) is the x-axis; each figure shows one metric (solving time, memory,
path cost) as the mean over a setting's instances with a band of one standard
deviation, one line per planner. Five paper sweeps give the paper's fifteen
figures. Every claim the paper's sections 4 and 6 make about the planners is a
predicate over the same aggregates (:data:`CLAIMS`), printed as holds / does not
hold with the numbers that decided it.
"""

from __future__ import annotations

import math
import statistics
from collections import defaultdict
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from sqlalchemy.orm import Session

from gridpilot.benchmarks.errors import SweepNotFoundError
from gridpilot.benchmarks.presets import PAPER_PLANNERS, get_preset
from gridpilot.benchmarks.queries import get_sweep, result_rows

__all__ = ["CLAIMS", "METRICS", "Aggregates", "Claim", "aggregate", "check_claims", "write_report"]

METRICS = (
    ("solving_time_ms", "Solving time (ms)"),
    ("memory_kb", "Memory allocation (KB)"),
    ("path_cost", "Path cost"),
)
_PAPER = frozenset(PAPER_PLANNERS)
#: The paper's Table 1 column order.
TABLE_METRICS = ("path_cost", "memory_kb", "solving_time_ms")
X_LABELS = {
    "size": "Grid size N (N x N)",
    "sg_distance": "Start-goal distance",
    "density": "Obstacle density",
    "walls": "Number of walls",
    "wall_length": "Wall length",
}
NAMES = {
    "dstar": "D*",
    "dstar_lite": "D* Lite",
    "lpastar": "LPA*",
    "lrtastar": "LRTA*",
    "rtaastar": "RTAA*",
    "arastar": "ARA*",
    "astar": "A*",
    "dijkstra": "Dijkstra",
    "jps": "JPS",
}


@dataclass
class Aggregates:
    """Per sweep: ``data[metric][planner][x] = (mean, std, n)`` over a setting's instances."""

    sweep_id: int
    preset: str
    varied: str
    xs: list[Any]
    planners: list[str]
    data: dict[str, dict[str, dict[Any, tuple[float, float, int]]]]
    failures: dict[str, int]  #: planner -> rows that are not ``found``
    per_setting: dict[Any, dict[str, Any]]  #: x -> features of that setting (for tables)

    def mean(self, metric: str, planner: str, x: Any) -> float | None:
        v = self.data.get(metric, {}).get(planner, {}).get(x)
        return None if v is None else v[0]


def aggregate(session: Session, sweep_id: int) -> Aggregates:
    """Aggregate one sweep's rows by setting and planner."""
    sweep = get_sweep(session, sweep_id=sweep_id)
    if sweep is None:
        raise SweepNotFoundError(sweep_id)
    preset_name = sweep["preset"]
    varied = sweep["config"].get("varied", "setting")
    value_of: dict[str, Any] = dict(sweep["config"].get("settings") or {})
    if not value_of:
        try:
            value_of = {s.label: s.value for s in get_preset(preset_name).settings}
        except KeyError:
            value_of = {}
    cols = (
        "setting",
        "planner",
        "status",
        "solving_time_ms",
        "memory_kb",
        "path_cost",
        "width",
        "height",
        "density",
        "sg_euclidean",
        "walls",
        "wall_length",
    )
    rows = result_rows(session, sweeps=[sweep_id], columns=cols, limit=None)
    raw: dict[str, dict[str, dict[Any, list[float]]]] = defaultdict(
        lambda: defaultdict(lambda: defaultdict(list))
    )
    failures: dict[str, int] = defaultdict(int)
    feats: dict[Any, dict[str, list[float]]] = defaultdict(lambda: defaultdict(list))
    planners: set[str] = set()
    for r in rows:
        x = value_of.get(r["setting"], r["setting"])
        planners.add(r["planner"])
        if r["status"] != "found":
            failures[r["planner"]] += 1
        for m, _ in METRICS:
            v = r[m]
            # Only solved runs enter the means: a failed run has no path cost, and its
            # time measures the failure, not the search. Failures are counted apart.
            if v is not None and r["status"] == "found" and not math.isnan(v):
                raw[m][r["planner"]][x].append(float(v))
        for f in ("width", "height", "density", "sg_euclidean", "walls", "wall_length"):
            if r[f] is not None:
                feats[x][f].append(float(r[f]))
    data = {
        m: {
            p: {
                x: (statistics.fmean(v), statistics.pstdev(v) if len(v) > 1 else 0.0, len(v))
                for x, v in xs.items()
            }
            for p, xs in by_p.items()
        }
        for m, by_p in raw.items()
    }
    xs = sorted(feats, key=lambda v: (isinstance(v, str), v))
    per_setting = {x: {f: statistics.fmean(v) for f, v in fs.items()} for x, fs in feats.items()}
    order = [p for p in NAMES if p in planners] + sorted(planners - set(NAMES))
    return Aggregates(sweep_id, preset_name, varied, xs, order, data, dict(failures), per_setting)


def _plot(agg: Aggregates, metric: str, label: str, out: Path, name: str) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    categorical = any(isinstance(x, str) for x in agg.xs)
    pos = {x: (i if categorical else x) for i, x in enumerate(agg.xs)}
    for p in agg.planners:
        series = agg.data.get(metric, {}).get(p, {})
        xs = [x for x in agg.xs if x in series]
        if not xs:
            continue
        mean = [series[x][0] for x in xs]
        std = [series[x][1] for x in xs]
        px = [pos[x] for x in xs]
        # References (A*, Dijkstra, JPS) are dashed: they are not among the paper's six.
        style = "-" if p in _PAPER else "--"
        (line,) = ax.plot(px, mean, style, marker="o", ms=3, label=NAMES.get(p, p))
        lo = [m - s for m, s in zip(mean, std, strict=True)]
        hi = [m + s for m, s in zip(mean, std, strict=True)]
        ax.fill_between(px, lo, hi, color=line.get_color(), alpha=0.15, linewidth=0)
    if categorical:
        ax.set_xticks(list(range(len(agg.xs))), [str(x) for x in agg.xs], rotation=30, ha="right")
    ax.set_xlabel(X_LABELS.get(agg.varied, agg.varied))
    ax.set_ylabel(label)
    ax.set_title(
        f"{label.split(' (')[0]} vs. {X_LABELS.get(agg.varied, agg.varied).split(' (')[0]}"
    )
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    stem = out / f"{name}-{metric}"
    paths = [stem.with_suffix(".png"), stem.with_suffix(".svg")]
    fig.savefig(paths[0], dpi=120)
    # A fixed hash salt keeps the SVG byte-identical between runs on the same data.
    plt.rcParams["svg.hashsalt"] = "gridpilot"
    fig.savefig(paths[1], metadata={"Date": None})
    plt.close(fig)
    return paths


def paper_pick(priority: str, sg_distance: float, threshold: float = 140.0) -> str:
    """The paper's Algorithm 1 (to mark its pick in the table)."""
    if priority in {"memory_kb", "path_cost"}:
        return "dstar_lite"
    return "rtaastar" if sg_distance >= threshold else "arastar"


def _fmt(v: float | None, digits: int = 3) -> str:
    return "-" if v is None else f"{v:.{digits}f}"


def table_markdown(aggs: Sequence[Aggregates]) -> str:
    """Table 1 layout: each planner on each setting; best per column in bold, the
    paper rule's pick marked with a dagger."""
    head = (
        "| Algorithm | Number of walls | Wall length | Obstacle density | Grid size "
        "| s/g distance | Path cost | Memory allocation (KB) | Solving time (ms) | failed |"
    )
    lines = [head, "|" + "---|" * 10]
    for agg in aggs:
        lines.append(f"| **{agg.preset}** (sweep {agg.sweep_id}) |||||||||| ")
        for x in agg.xs:
            f = agg.per_setting.get(x, {})
            best: dict[str, float | None] = {}
            for m in TABLE_METRICS:
                vals = [agg.mean(m, p, x) for p in agg.planners]
                present = [v for v in vals if v is not None]
                best[m] = min(present) if present else None
            sg = f.get("sg_euclidean", 0.0)
            for p in agg.planners:
                cells = []
                for m in TABLE_METRICS:
                    v = agg.mean(m, p, x)
                    s = _fmt(v)
                    b = best[m]
                    if v is not None and b is not None and v <= b * (1 + 1e-9):
                        s = f"**{s}**"
                    if paper_pick(m, sg) == p:
                        s += " †"
                    cells.append(s)
                walls = f.get("walls")
                length = f.get("wall_length")
                size = f"{int(f.get('width', 0))}x{int(f.get('height', 0))}"
                dens = "-" if walls is not None else _fmt(f.get("density"), 2)
                n_fail = agg.failures.get(p, 0)
                lines.append(
                    f"| {NAMES.get(p, p)} | {'-' if walls is None else int(walls)} | "
                    f"{'-' if length is None else int(length)} | {dens} | {size} | {sg:.3f} | "
                    + " | ".join(cells)
                    + f" | {n_fail if n_fail else ''} |"
                )
    lines.append("")
    lines.append(
        "Means over each setting's instances of the per-instance medians (time) "
        "or single values (memory, cost); **bold**: best in the setting; †: the "
        "paper's Algorithm 1 pick for that metric (D = 140)."
    )
    return "\n".join(lines)


@dataclass(frozen=True, slots=True)
class Claim:
    """A statement of the paper, the sweep it is about, and a predicate over the data."""

    where: str
    text: str
    preset: str
    check: Callable[[Aggregates], tuple[bool | None, str]]


def _need(agg: Aggregates, metric: str, planners: Sequence[str]) -> str | None:
    missing = [p for p in planners if p not in agg.data.get(metric, {})]
    return f"no {metric} data for {', '.join(missing)}" if missing else None


def _paper_planners(agg: Aggregates) -> list[str]:
    from gridpilot.benchmarks.presets import PAPER_PLANNERS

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


def _extreme_everywhere(
    planner: str,
    metric: str,
    *,
    worst: bool = False,
    tie_rel: float = 1e-6,
    xs: Callable[[Any], bool] = lambda x: True,
    exclude: Sequence[str] = (),
) -> Callable[[Aggregates], tuple[bool | None, str]]:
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


def _crossover(
    before: str, after: str, threshold: float
) -> Callable[[Aggregates], tuple[bool | None, str]]:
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


def _compare(
    a: str, b: str, metric: str, xs: Callable[[Any], bool]
) -> Callable[[Aggregates], tuple[bool | None, str]]:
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


def _increases(metric: str) -> Callable[[Aggregates], tuple[bool | None, str]]:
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


def _stable(
    planner: str, metric: str, ratio: float
) -> Callable[[Aggregates], tuple[bool | None, str]]:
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


def _always(x: Any) -> bool:
    return True


CLAIMS: tuple[Claim, ...] = (
    Claim(
        "4, grid size",
        "RTAA* is the fastest planner at grid size 50",
        "paper-grid-size",
        _extreme_everywhere("rtaastar", "solving_time_ms", xs=lambda x: x == 50),
    ),
    Claim(
        "4, grid size",
        "ARA*'s solving time is stable across grid sizes",
        "paper-grid-size",
        _stable("arastar", "solving_time_ms", 2.0),
    ),
    Claim(
        "4, grid size",
        "LRTA* has the highest solving time at every size (vs ARA*, RTAA*, D* Lite, LPA*)",
        "paper-grid-size",
        _extreme_everywhere("lrtastar", "solving_time_ms", worst=True, exclude=("dstar",)),
    ),
    Claim(
        "4, grid size",
        "D* Lite is faster than LPA* at every grid size",
        "paper-grid-size",
        _compare("dstar_lite", "lpastar", "solving_time_ms", _always),
    ),
    Claim(
        "4, grid size",
        "D* Lite gives the lowest path cost at every grid size",
        "paper-grid-size",
        _extreme_everywhere("dstar_lite", "path_cost"),
    ),
    Claim(
        "4, grid size",
        "D* Lite (with LPA*) needs the least memory at every grid size",
        "paper-grid-size",
        _extreme_everywhere("dstar_lite", "memory_kb", tie_rel=0.05),
    ),
    Claim(
        "4, distance",
        "ARA* is fastest below distance 140, RTAA* from 140 on",
        "paper-distance",
        _crossover("arastar", "rtaastar", 140.0),
    ),
    Claim(
        "4, distance",
        "Solving time grows with the start-goal distance for every planner",
        "paper-distance",
        _increases("solving_time_ms"),
    ),
    Claim(
        "4, distance",
        "Path cost grows with the start-goal distance for every planner",
        "paper-distance",
        _increases("path_cost"),
    ),
    Claim(
        "4, distance",
        "D* Lite gives the lowest path cost at every distance",
        "paper-distance",
        _extreme_everywhere("dstar_lite", "path_cost"),
    ),
    Claim(
        "4, distance",
        "D* Lite allocates the least memory at every distance",
        "paper-distance",
        _extreme_everywhere("dstar_lite", "memory_kb"),
    ),
    Claim(
        "4, distance",
        "D* allocates the most memory at every distance",
        "paper-distance",
        _extreme_everywhere("dstar", "memory_kb", worst=True),
    ),
    Claim(
        "4, density",
        "RTAA* is the fastest planner at every obstacle density",
        "paper-density",
        _extreme_everywhere("rtaastar", "solving_time_ms"),
    ),
    Claim(
        "4, density",
        "Path cost grows with obstacle density for every planner",
        "paper-density",
        _increases("path_cost"),
    ),
    Claim(
        "4, density",
        "D* Lite gives the lowest path cost at every density",
        "paper-density",
        _extreme_everywhere("dstar_lite", "path_cost"),
    ),
    Claim(
        "4, density",
        "D* Lite allocates the least memory at every density",
        "paper-density",
        _extreme_everywhere("dstar_lite", "memory_kb"),
    ),
    Claim(
        "4, density",
        "D* allocates the most memory at every density",
        "paper-density",
        _extreme_everywhere("dstar", "memory_kb", worst=True),
    ),
    Claim(
        "4, walls",
        "Path cost grows as walls are added, for every planner",
        "paper-walls",
        _increases("path_cost"),
    ),
    Claim(
        "4, walls",
        "LRTA* has the highest solving time with walls",
        "paper-walls",
        _extreme_everywhere("lrtastar", "solving_time_ms", worst=True),
    ),
    Claim(
        "4, walls",
        "D* Lite gives the lowest path cost with walls",
        "paper-walls",
        _extreme_everywhere("dstar_lite", "path_cost"),
    ),
    Claim(
        "4, walls",
        "D* allocates the most memory with walls",
        "paper-walls",
        _extreme_everywhere("dstar", "memory_kb", worst=True),
    ),
    Claim(
        "4, walls",
        "LPA* allocates the least memory with walls",
        "paper-walls",
        _extreme_everywhere("lpastar", "memory_kb"),
    ),
    Claim(
        "4, wall length",
        "ARA* has the lowest solving time at every wall length",
        "paper-wall-length",
        _extreme_everywhere("arastar", "solving_time_ms"),
    ),
    Claim(
        "4, wall length",
        "LRTA* has the highest solving time at every wall length",
        "paper-wall-length",
        _extreme_everywhere("lrtastar", "solving_time_ms", worst=True),
    ),
    Claim(
        "4, wall length",
        "Solving time grows with wall length for every planner",
        "paper-wall-length",
        _increases("solving_time_ms"),
    ),
    Claim(
        "4, wall length",
        "Path cost grows with wall length for every planner",
        "paper-wall-length",
        _increases("path_cost"),
    ),
    Claim(
        "4, wall length",
        "D* allocates the most memory at every wall length",
        "paper-wall-length",
        _extreme_everywhere("dstar", "memory_kb", worst=True),
    ),
    Claim(
        "4, wall length",
        "D* Lite gives the lowest path cost at every wall length",
        "paper-wall-length",
        _extreme_everywhere("dstar_lite", "path_cost"),
    ),
    Claim(
        "6, conclusion",
        "ARA* is faster than RTAA* on grids larger than 100",
        "paper-grid-size",
        _compare("arastar", "rtaastar", "solving_time_ms", lambda x: float(x) > 100),
    ),
    Claim(
        "6, conclusion",
        "RTAA* is faster than ARA* on small grids (<= 100)",
        "paper-grid-size",
        _compare("rtaastar", "arastar", "solving_time_ms", lambda x: float(x) <= 100),
    ),
)


def check_claims(aggs: Sequence[Aggregates]) -> list[dict[str, Any]]:
    """Each claim against the sweep of its preset (the newest, if several)."""
    by_preset = {a.preset: a for a in sorted(aggs, key=lambda a: a.sweep_id)}
    out: list[dict[str, Any]] = []
    for c in CLAIMS:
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


def _duration_s(prov: dict[str, Any]) -> float | None:
    from datetime import datetime

    try:
        start = datetime.fromisoformat(str(prov["started_at"]))
        end = datetime.fromisoformat(str(prov["finished_at"]))
    except (KeyError, ValueError):
        return None
    return (end - start).total_seconds()


def write_report(session: Session, sweep_ids: Sequence[int], out: Path) -> dict[str, Any]:
    """Figures (PNG + SVG), ``table.md``, ``claims.md`` and ``README.md`` into ``out``."""
    out.mkdir(parents=True, exist_ok=True)
    aggs = [aggregate(session, s) for s in sweep_ids]
    presets = [a.preset for a in aggs]
    # File names are the preset's; a preset seen twice gets its sweep id appended.
    names = {
        a.sweep_id: a.preset if presets.count(a.preset) == 1 else f"{a.preset}-s{a.sweep_id}"
        for a in aggs
    }
    figures: list[str] = []
    for agg in aggs:
        for metric, label in METRICS:
            figures.extend(p.name for p in _plot(agg, metric, label, out, names[agg.sweep_id]))
    table = table_markdown(aggs)
    checked = check_claims(aggs)
    claims = claims_markdown(checked)
    (out / "table.md").write_text(table + "\n", encoding="utf-8")
    (out / "claims.md").write_text(claims + "\n", encoding="utf-8")
    sweeps = [get_sweep(session, sweep_id=s) for s in sweep_ids]
    lines = ["# Benchmark report", ""]
    total_s = 0.0
    for s in sweeps:
        assert s is not None
        prov = s["provenance"]
        took = _duration_s(prov)
        total_s += took or 0.0
        lines.append(
            f"- sweep {s['id']} `{s['preset']}`: {s['done']}/{s['planned']} runs, {s['status']}, "
            f"repeats {s['repeats']}, planners {', '.join(s['planners'])}; "
            f"{prov.get('cpu_model', '?')} x{prov.get('cpu_count', '?')}, gridpilot "
            f"{prov.get('gridpilot_version', '?')}, numpy {prov.get('numpy', '?')}, "
            f"numba {prov.get('numba', '?')}; "
            f"{prov.get('started_at', '?')} .. {prov.get('finished_at', '?')}"
            + (
                f" ({took:.0f} s" + (", resumed" if prov.get("resumes") else "") + ")"
                if took
                else ""
            )
        )
    lines += ["", f"Total wall time of these sweeps: {total_s:.0f} s ({total_s / 60:.1f} min)."]
    lines += ["", "## Figures", ""]
    for agg in aggs:
        for metric, label in METRICS:
            lines.append(f"![{label} vs {agg.varied}]({names[agg.sweep_id]}-{metric}.svg)")
    lines += [
        "",
        "## Table (paper's Table 1 layout)",
        "",
        table,
        "",
        "## The paper's claims",
        "",
        claims,
        "",
    ]
    (out / "README.md").write_text("\n".join(lines), encoding="utf-8")
    return {"figures": figures, "claims": checked, "out": str(out)}
