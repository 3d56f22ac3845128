"""Write a report folder: figures, ``table.md``, ``leaderboard.md``, ``claims.md`` and a
``README.md`` index."""

from __future__ import annotations

from collections.abc import Sequence
from datetime import datetime
from pathlib import Path
from typing import Any

from sqlalchemy.orm import Session

from gridpilot.benchmarks.queries import get_sweep
from gridpilot.benchmarks.report.aggregate import METRICS, Aggregates, aggregate
from gridpilot.benchmarks.report.claims import check_claims, claims_markdown
from gridpilot.benchmarks.report.figures import plot_metric
from gridpilot.benchmarks.report.leaderboard import leaderboard_markdown
from gridpilot.benchmarks.report.paper_claims import CLAIMS
from gridpilot.benchmarks.report.table import table_markdown

__all__ = ["write_report"]


def _duration_s(prov: dict[str, Any]) -> float | None:
    try:
        start = datetime.fromisoformat(str(prov["started_at"]))
        end = datetime.fromisoformat(str(prov["finished_at"]))
    except (KeyError, ValueError):
        return None
    return (end - start).total_seconds()


def _sweep_line(s: dict[str, Any]) -> tuple[str, float]:
    prov = s["provenance"]
    took = _duration_s(prov)
    line = (
        f"- sweep {s['id']} `{s['preset']}`: {s['done']}/{s['planned']} runs, {s['status']}, "
        f"repeats {s['repeats']}, planners {', '.join(s['planners'])}; "
        f"{prov.get('cpu_model', '?')} x{prov.get('cpu_count', '?')}, gridpilot "
        f"{prov.get('gridpilot_version', '?')}, numpy {prov.get('numpy', '?')}, "
        f"numba {prov.get('numba', '?')}; "
        f"{prov.get('started_at', '?')} .. {prov.get('finished_at', '?')}"
    )
    if took:
        line += f" ({took:.0f} s" + (", resumed" if prov.get("resumes") else "") + ")"
    return line, took or 0.0


def _file_names(aggs: Sequence[Aggregates]) -> dict[int, str]:
    # File names are the preset's; a preset seen twice gets its sweep id appended.
    presets = [a.preset for a in aggs]
    return {
        a.sweep_id: a.preset if presets.count(a.preset) == 1 else f"{a.preset}-s{a.sweep_id}"
        for a in aggs
    }


def write_report(session: Session, sweep_ids: Sequence[int], out: Path) -> dict[str, Any]:
    """Figures (PNG + SVG), ``table.md``, ``claims.md`` and ``README.md`` into ``out``.

    Raises
    ------
    SweepNotFoundError, EmptySweepError
        A sweep does not exist, or has no results
        (:class:`~gridpilot.benchmarks.report.aggregate.EmptySweepError`); nothing is
        written then.
    """
    aggs = [aggregate(session, s) for s in sweep_ids]
    out.mkdir(parents=True, exist_ok=True)
    names = _file_names(aggs)
    figures: list[str] = []
    for agg in aggs:
        for metric, label in METRICS:
            paths = plot_metric(agg, metric, label, out, names[agg.sweep_id])
            figures.extend(p.name for p in paths)
    table = table_markdown(aggs)
    checked = check_claims(aggs, CLAIMS)
    claims = claims_markdown(checked)
    (out / "table.md").write_text(table + "\n", encoding="utf-8")
    (out / "claims.md").write_text(claims + "\n", encoding="utf-8")
    board = "\n\n".join(leaderboard_markdown(a, "solving_time_ms") for a in aggs)
    (out / "leaderboard.md").write_text(board + "\n", encoding="utf-8")
    lines = ["# Benchmark report", ""]
    total_s = 0.0
    for sweep_id in sweep_ids:
        sweep = get_sweep(session, sweep_id=sweep_id)
        assert sweep is not None  # aggregate() found it above
        line, took = _sweep_line(sweep)
        lines.append(line)
        total_s += took
    lines += ["", f"Total wall time of these sweeps: {total_s:.0f} s ({total_s / 60:.1f} min)."]
    lines += ["", "## Figures", ""]
    for agg in aggs:
        for metric, label in METRICS:
            lines.append(f"![{label} vs {agg.varied}]({names[agg.sweep_id]}-{metric}.svg)")
    lines += ["", "## Table (paper's Table 1 layout)", "", table, ""]
    lines += ["## Leaderboard by solving time", "", board, ""]
    lines += ["## The paper's claims", "", claims, ""]
    (out / "README.md").write_text("\n".join(lines), encoding="utf-8")
    return {"figures": figures, "claims": checked, "out": str(out)}
