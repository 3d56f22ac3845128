"""One figure per sweep and metric: the varied parameter across, the metric up.

Each planner's median over a setting's solved runs, with its spread drawn as the
interquartile range (p25 to p75), which lies inside the data and so never below
zero. Numeric settings are joined by lines over a band; named settings (maps)
are categories, so each planner gets a dot with an error bar per map, side by
side, and nothing joins them. When the medians span more than :data:`LOG_SPAN`
the axis is logarithmic, so one slow planner does not flatten the others.
"""

from __future__ import annotations

from pathlib import Path

from gridpilot.benchmarks.presets import PAPER_PLANNERS
from gridpilot.benchmarks.report.aggregate import NAMES, Aggregates

__all__ = ["LOG_SPAN", "X_LABELS", "plot_metric"]

X_LABELS = {
    "size": "Grid size N (N x N)",
    "sg_distance": "Start-goal distance",
    "density": "Obstacle density",
    "walls": "Number of walls",
    "wall_length": "Wall length",
    "map": "Map",
    "setting": "Setting",
}
#: Ratio of the largest to the smallest median above which the y-axis is logarithmic.
LOG_SPAN = 30.0
_PAPER = frozenset(PAPER_PLANNERS)


def _x_label(agg: Aggregates) -> str:
    if agg.categorical and agg.varied not in ("map", "setting"):
        return X_LABELS["map"]
    return X_LABELS.get(agg.varied, agg.varied)


def plot_metric(agg: Aggregates, metric: str, label: str, out: Path, name: str) -> list[Path]:
    """Draw ``metric`` of ``agg`` into ``out/<name>-<metric>.png`` and ``.svg``."""
    from matplotlib import rc_context
    from matplotlib.figure import Figure

    fig = Figure(figsize=(6.4, 4.2))
    ax = fig.add_subplot()
    series_of = {p: agg.data.get(metric, {}).get(p, {}) for p in agg.planners}
    drawn = [p for p in agg.planners if series_of[p]]
    width = 0.8 / max(len(drawn), 1)
    medians: list[float] = []
    for k, p in enumerate(drawn):
        series = series_of[p]
        xs = [x for x in agg.xs if x in series]
        med = [series[x].median for x in xs]
        lo = [series[x].p25 for x in xs]
        hi = [series[x].p75 for x in xs]
        medians.extend(med)
        label_p = NAMES.get(p, p)
        if agg.categorical:
            # Dodge the planners within each category so their bars do not overlap.
            px = [agg.xs.index(x) - 0.4 + width * (k + 0.5) for x in xs]
            yerr = [
                [m - a for m, a in zip(med, lo, strict=True)],
                [b - m for m, b in zip(med, hi, strict=True)],
            ]
            ax.errorbar(px, med, yerr=yerr, fmt="o", ms=4, capsize=2, label=label_p)
            continue
        # References (A*, Dijkstra, JPS) are dashed: they are not among the paper's six.
        style = "-" if p in _PAPER else "--"
        (line,) = ax.plot(xs, med, style, marker="o", ms=3, label=label_p)
        ax.fill_between(xs, lo, hi, color=line.get_color(), alpha=0.15, linewidth=0)
    positive = [m for m in medians if m > 0]
    log = (
        bool(positive)
        and len(positive) == len(medians)
        and max(positive) > LOG_SPAN * min(positive)
    )
    if log:
        ax.set_yscale("log")
    if agg.categorical:
        ax.set_xticks(range(len(agg.xs)))
        ax.set_xticklabels([str(x) for x in agg.xs], rotation=30, ha="right", fontsize=7)
        ax.set_xlim(-0.6, len(agg.xs) - 0.4)
    x_label = _x_label(agg)
    ax.set_xlabel(x_label)
    ax.set_ylabel(label + (", log scale" if log else ""))
    ax.set_title(f"{label.split(' (')[0]} vs. {x_label.split(' (')[0]}")
    ax.grid(alpha=0.3, which="both" if log else "major")
    if drawn:
        ax.legend(fontsize=7, ncol=2)
    fig.text(0.99, 0.005, "median; bars/band: p25-p75", ha="right", va="bottom", fontsize=6)
    fig.tight_layout()
    stem = out / f"{name}-{metric}"
    paths = [stem.with_suffix(".png"), stem.with_suffix(".svg")]
    # A fixed hash salt keeps the SVG byte-identical between runs on the same data.
    with rc_context({"svg.hashsalt": "gridpilot"}):
        fig.savefig(paths[0], dpi=120)
        fig.savefig(paths[1], metadata={"Date": None})
    return paths
