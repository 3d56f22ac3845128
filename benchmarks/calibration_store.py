"""Calibrations in the benchmark database: fit from sweeps, store, activate, look up.

The selector layer (:mod:`gridpilot.selector`) knows no SQL; this module turns result rows into
:class:`gridpilot.selector.rows.Observation` values, fits and evaluates with the selector's
functions, and stores a :class:`gridpilot.selector.calibrated.CalibrationModel` as JSON in the
``calibrations`` table with its provenance (method, sweeps, planner versions, when,
evaluation scores). Exactly one calibration is active at a time, or none (then the
service uses the paper's rule).

Store functions take the session and keyword arguments; they flush, never commit.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from sqlalchemy import inspect, select
from sqlalchemy.engine import make_url
from sqlalchemy.orm import Session

from gridpilot.benchmarks.db import results
from gridpilot.benchmarks.db.base import default_database_url, make_engine, make_session_factory
from gridpilot.benchmarks.db.grids import get_grid, to_grid
from gridpilot.benchmarks.db.results import CalibrationRecord, InstanceRecord, ResultRecord
from gridpilot.benchmarks.errors import CalibrationNotFoundError
from gridpilot.plugins.contract import Problem
from gridpilot.plugins.grid import Grid, Movement
from gridpilot.selector.calibrated import CalibratedSelector, CalibrationModel, fit
from gridpilot.selector.errors import CalibrationInputError
from gridpilot.selector.evaluation import cross_validate
from gridpilot.selector.features import compute_features
from gridpilot.selector.paper import Selector
from gridpilot.selector.planning import default_selector
from gridpilot.selector.rows import Observation

__all__ = [
    "CalibrationNotFoundError",
    "Fitted",
    "activate_calibration",
    "active_selector",
    "calibrate",
    "calibration_summary",
    "get_active_calibration",
    "get_calibration",
    "instance_labels",
    "list_calibrations",
    "load_observations",
    "save_calibration",
    "selector_for",
    "stale_planners",
]


def load_observations(
    session: Session, *, sweep_ids: Sequence[int] | None = None
) -> list[Observation]:
    """Every result row of the sweeps (all sweeps when ``None``) as observations.

    Features are recomputed from the stored grid with :func:`compute_features`, the
    same function the selector runs on a live request, so training and prediction
    see identical numbers.
    """
    stmt = select(ResultRecord, InstanceRecord).join(
        InstanceRecord, ResultRecord.instance_id == InstanceRecord.id
    )
    if sweep_ids is not None:
        stmt = stmt.where(ResultRecord.sweep_id.in_(list(sweep_ids)))
    stmt = stmt.order_by(ResultRecord.id)
    grids: dict[str, Grid] = {}
    features: dict[str, dict[str, float]] = {}
    out: list[Observation] = []
    for result, instance in session.execute(stmt):
        if instance.id not in features:
            grid = grids.get(instance.grid_id)
            if grid is None:
                record = get_grid(session, grid_id=instance.grid_id)
                if record is None:  # pragma: no cover - foreign key keeps it
                    raise LookupError(f"instance {instance.id} has no stored grid")
                grid = grids[instance.grid_id] = to_grid(record)
            problem = Problem(
                grid,
                (instance.start_x, instance.start_y),
                (instance.goal_x, instance.goal_y),
                Movement(instance.movement),
            )
            features[instance.id] = compute_features(problem).as_dict()
        out.append(
            Observation(
                instance_id=instance.id,
                group=instance.group_key,
                features=features[instance.id],
                planner=result.planner,
                planner_version=result.planner_version,
                status=result.status,
                path_cost=result.path_cost,
                memory_kb=result.memory_kb,
                solving_time_ms=result.solving_time_ms,
            )
        )
    return out


def instance_labels(session: Session, *, instance_ids: Sequence[str]) -> dict[str, dict[str, Any]]:
    """Walls and wall length of these instances (what the paper's Table 1 shows beside
    the features the selector computes)."""
    rows = session.execute(
        select(InstanceRecord.id, InstanceRecord.walls, InstanceRecord.wall_length).where(
            InstanceRecord.id.in_(list(instance_ids))
        )
    )
    return {r[0]: {"walls": r[1], "wall_length": r[2]} for r in rows}


def save_calibration(
    session: Session,
    *,
    model: CalibrationModel,
    sweep_ids: Sequence[int],
    scores: Sequence[Mapping[str, Any]] | None = None,
    note: str | None = None,
    activate: bool = False,
) -> CalibrationRecord:
    """Store ``model`` with its provenance; optionally make it the active one."""
    return results.put_calibration(
        session,
        method=model.method,
        model=model.to_json(),
        sweeps=sorted(int(s) for s in sweep_ids),
        planner_versions=dict(model.planner_versions),
        scores={"cross_validation": [dict(s) for s in scores]} if scores is not None else None,
        note=note,
        activate=activate,
    )


def get_calibration(session: Session, *, calibration_id: int) -> CalibrationRecord:
    """The calibration with this id (:class:`CalibrationNotFoundError` if none)."""
    record = session.get(CalibrationRecord, calibration_id)
    if record is None:
        raise CalibrationNotFoundError(calibration_id)
    return record


def activate_calibration(session: Session, *, calibration_id: int) -> CalibrationRecord:
    """Make this calibration the only active one (:class:`CalibrationNotFoundError` if none)."""
    get_calibration(session, calibration_id=calibration_id)
    return results.activate_calibration(session, calibration_id=calibration_id)


def get_active_calibration(session: Session) -> CalibrationRecord | None:
    """The active calibration, or ``None`` (the paper's rule applies)."""
    return results.active_calibration(session)


def list_calibrations(session: Session) -> list[CalibrationRecord]:
    """Every calibration, newest first."""
    return results.list_calibrations(session)[::-1]


def selector_for(record: CalibrationRecord) -> CalibratedSelector:
    """The selector a stored calibration describes (named ``calibration:<id>``)."""
    return CalibratedSelector(CalibrationModel.from_json(record.model), f"calibration:{record.id}")


def active_selector(*, url: str | None = None) -> Selector:
    """The selector the service would use on this database: its active calibration,
    else the paper's rule. Never creates or migrates a database (a missing SQLite
    file or a database without calibrations means the paper's rule)."""
    url = url or default_database_url()
    parsed = make_url(url)
    on_disk = parsed.get_backend_name() == "sqlite" and parsed.database not in (
        None,
        "",
        ":memory:",
    )
    if on_disk and not Path(str(parsed.database)).exists():
        return default_selector()
    engine = make_engine(url)
    try:
        if not inspect(engine).has_table(CalibrationRecord.__tablename__):
            return default_selector()
        with make_session_factory(engine)() as session:
            record = get_active_calibration(session)
            return default_selector() if record is None else selector_for(record)
    finally:
        engine.dispose()


def stale_planners(
    record: CalibrationRecord, *, installed: Mapping[str, str]
) -> dict[str, dict[str, str | None]]:
    """Planners whose version changed (or that are gone) since the calibration was fitted."""
    out: dict[str, dict[str, str | None]] = {}
    for planner, version in sorted(record.planner_versions.items()):
        now = installed.get(planner)
        if now != version:
            out[planner] = {"fitted": version, "installed": now}
    return out


def calibration_summary(
    record: CalibrationRecord, *, installed: Mapping[str, str] | None = None
) -> dict[str, Any]:
    """A JSON-ready description of a stored calibration (what CLI and API show)."""
    out: dict[str, Any] = {
        "id": record.id,
        "method": record.method,
        "active": record.active,
        "sweeps": list(record.sweeps),
        "planner_versions": dict(record.planner_versions),
        "created_at": record.created_at.isoformat(),
        "note": record.note,
        "scores": record.scores,
        "model": record.model,
    }
    if installed is not None:
        stale = stale_planners(record, installed=installed)
        out["stale"] = bool(stale)
        out["stale_planners"] = stale
    return out


@dataclass(frozen=True, slots=True)
class Fitted:
    """What :func:`calibrate` produced: the stored record, its model, and the scores."""

    record: CalibrationRecord
    model: CalibrationModel
    scores: list[dict[str, Any]]
    observations: int


def calibrate(
    session: Session,
    *,
    sweep_ids: Sequence[int] | None = None,
    method: str = "threshold",
    evaluate: bool = True,
    activate: bool = False,
    folds: int = 5,
    note: str | None = None,
) -> Fitted:
    """Fit ``method`` on the sweeps' rows (all sweeps when ``None``) and store it.

    With ``evaluate`` the cross-validated scores of the paper rule, the threshold and
    the tree methods (and the SBS/VBS baselines) are stored with the calibration.
    """
    observations = load_observations(session, sweep_ids=sweep_ids)
    if not observations:
        which = "any sweep" if sweep_ids is None else f"sweeps {list(sweep_ids)}"
        raise CalibrationInputError(f"no benchmark results in {which} to calibrate from")
    model = fit(observations, method)
    scores = [s.as_dict() for s in cross_validate(observations, folds=folds)] if evaluate else []
    used = sorted({int(s) for (s,) in session.execute(_sweeps_of(sweep_ids))})
    record = save_calibration(
        session,
        model=model,
        sweep_ids=used,
        scores=scores if evaluate else None,
        note=note,
        activate=activate,
    )
    return Fitted(record=record, model=model, scores=scores, observations=len(observations))


def _sweeps_of(sweep_ids: Sequence[int] | None) -> Any:
    stmt = select(ResultRecord.sweep_id).distinct()
    if sweep_ids is not None:
        stmt = stmt.where(ResultRecord.sweep_id.in_(list(sweep_ids)))
    return stmt
