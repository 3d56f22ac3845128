"""The sweep runner: preset -> instances -> tasks -> executor -> one writer -> database.

:func:`run_sweep` is the orchestrator: it settles the configuration (a new one from
a :class:`SweepRequest`, or the stored one of a sweep it resumes), makes the
instances, opens the sweep record, runs what is not done yet and closes the record.
Each step is a helper below. The caller brings a migrated engine (the CLI and the
service migrate at start-up), so a sweep never changes the schema under a reader.

Crash safety comes from three things: every result row is keyed by
``(sweep, instance, planner, params_hash)`` (a unique constraint); the runner process
is the only writer and commits each result in its own transaction as it arrives;
and resuming recomputes the preset's task list (instances are deterministic by
seed) and skips every key already stored. A sweep killed with SIGKILL loses at most
the runs in flight, which the resume redoes. A preset that makes no instance at all
raises :class:`~gridpilot.benchmarks.errors.NoInstancesError` before anything is
recorded.
"""

from __future__ import annotations

import hashlib
import json
import logging
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from datetime import UTC, datetime
from pathlib import Path
from typing import Any, TextIO

from sqlalchemy import select
from sqlalchemy.engine import Engine
from sqlalchemy.orm import Session, sessionmaker

from gridpilot.benchmarks.db.base import make_session_factory
from gridpilot.benchmarks.db.results import (
    RESULT_METRICS,
    SweepRecord,
    done_keys,
    insert_result,
    put_instance,
)
from gridpilot.benchmarks.errors import NoInstancesError, SweepNotFoundError
from gridpilot.benchmarks.executors import DaskExecutor, Executor, LocalExecutor, Outcome, Task
from gridpilot.benchmarks.generators import GenerationFailure, Instance
from gridpilot.benchmarks.preset_files import preset_from_dict, preset_to_dict
from gridpilot.benchmarks.presets import PAPER_PRESETS, Preset, folder_preset, get_preset
from gridpilot.benchmarks.provenance import Progress, provenance
from gridpilot.plugins.capabilities import param_roles
from gridpilot.plugins.errors import UnknownPlannerError
from gridpilot.plugins.registry import Registry, default_registry

__all__ = [
    "SweepRequest",
    "SweepSummary",
    "make_executor",
    "prepare_sweep",
    "resolve_params",
    "run_preset",
    "run_sweep",
]

log = logging.getLogger(__name__)


@dataclass(frozen=True, slots=True)
class SweepRequest:
    """What to run: a preset with optional overrides, or a sweep to resume.

    Without ``resume``, an unfinished sweep with the same configuration is resumed
    (``new=True`` starts a fresh one instead); ``resume`` names the sweep to continue,
    whose stored configuration wins over the other fields. ``maps`` names a folder
    whose every map becomes a setting (:func:`~gridpilot.benchmarks.presets.folder_preset`).
    """

    preset: str | None = None
    maps: str | None = None  #: a folder of maps instead of a preset
    preset_spec: Mapping[str, Any] | None = None  #: a preset file's content, instead
    per_map: int | None = None  #: instances per map, with ``maps``
    planners: Sequence[str] | None = None
    instances: int | None = None
    repeats: int | None = None
    resume: int | None = None
    new: bool = False
    origin: str | None = None  #: who started it (``http`` for a background job)


@dataclass
class SweepSummary:
    """What one ``run_sweep`` did."""

    sweep_id: int
    preset: str
    planned: int
    already_done: int
    written: int = 0
    statuses: dict[str, int] = field(default_factory=dict)
    failures: list[dict[str, Any]] = field(default_factory=list)
    seconds: float = 0.0


def _hash(obj: Any) -> str:
    return hashlib.sha256(json.dumps(obj, sort_keys=True, default=str).encode()).hexdigest()


def resolve_params(
    registry: Registry, planner: str, wanted: dict[str, Any]
) -> tuple[dict[str, Any], list[str]]:
    """The planner's full parameter dict with the preset's wishes applied.

    A wish names a :class:`~gridpilot.plugins.capabilities.ParamRole` (``lookahead``,
    ``initial_epsilon``, ...), which reaches the field the planner declares for that
    role, or a field by its own name. Returns the parameters (validated, defaults
    filled in) and notes about wishes that matched nothing (so provenance says when
    a paper setting could not apply).
    """
    p = registry.get(planner)
    roles = {str(r): name for r, name in param_roles(p.Params).items()}
    fields = set(p.Params.model_fields)
    raw: dict[str, Any] = {}
    notes = []
    for wish, value in wanted.items():
        name = roles.get(wish, wish if wish in fields else None)
        if name is None:
            notes.append(
                f"{planner}: no parameter for {wish}={value!r} (roles: {sorted(roles)}, "
                f"fields: {sorted(fields)})"
            )
            continue
        raw[name] = value
    return p.parse_params(raw).model_dump(mode="json"), notes


def make_executor(
    kind: str, *, workers: int | None = None, scheduler: str | None = None
) -> Executor:
    """``local`` or ``dask``."""
    if kind == "local":
        return LocalExecutor(workers)
    if kind == "dask":
        return DaskExecutor(scheduler, workers)
    raise ValueError(f"unknown executor {kind!r}; choose local or dask")


def _preset_of(config: dict[str, Any]) -> Preset:
    """The preset a configuration runs: a named one, a preset file's, or a map folder's."""
    if "preset_spec" in config:
        return preset_from_dict(config["preset_spec"], source=config["preset"])
    if "maps" in config:
        return folder_preset(Path(config["maps"]["root"]), config["maps"]["per_map"])
    return get_preset(config["preset"])


def _new_config(
    preset: Preset, registry: Registry, request: SweepRequest
) -> tuple[dict[str, Any], list[str]]:
    if request.planners:
        missing = [p for p in request.planners if p not in registry.planners]
        if missing:
            raise UnknownPlannerError(missing[0], registry.names())
        chosen = list(request.planners)
    else:
        chosen = [p for p in (*preset.planners, *preset.references) if p in registry.planners]
    notes = [
        f"{p}: not installed, skipped"
        for p in preset.planners
        if p not in chosen and not request.planners
    ]
    params: dict[str, dict[str, Any]] = {}
    for name in chosen:
        wanted = dict(preset.planner_settings.get(name, {}))
        params[name], more = resolve_params(registry, name, wanted)
        notes.extend(more)
    config: dict[str, Any] = {
        "preset": preset.name,
        "planners": chosen,
        "params": params,
        "instances_per_setting": (
            preset.instances_per_setting if request.instances is None else request.instances
        ),
        "repeats": preset.repeats if request.repeats is None else request.repeats,
        "heuristic": str(preset.heuristic),
        "time_limit_ms": preset.time_limit_ms,
        "varied": preset.varied,
        # x-axis value of each setting, so reports need not consult the (changeable) preset
        "settings": {s.label: s.value for s in preset.settings},
    }
    if request.preset_spec is not None:
        config["preset_spec"] = preset_to_dict(preset)
    elif request.maps is not None:
        root = preset.settings[0].params["root"]
        config["maps"] = {"root": root, "per_map": preset.instances_per_setting}
    return config, notes


def _settle_config(
    session: Session, request: SweepRequest, registry: Registry
) -> tuple[SweepRecord | None, dict[str, Any], list[str]]:
    """The sweep to continue (if any) and the configuration to run."""
    if request.resume is not None:
        found = session.get(SweepRecord, request.resume)
        if found is None:
            raise SweepNotFoundError(request.resume)
        return found, dict(found.config), []
    if request.preset_spec is not None:
        preset = preset_from_dict(request.preset_spec)
    elif request.maps is not None:
        preset = folder_preset(Path(request.maps), request.per_map or 10)
    elif request.preset is not None:
        preset = get_preset(request.preset)
    else:
        raise ValueError("name a preset, a map folder or a sweep to resume")
    config, notes = _new_config(preset, registry, request)
    if not request.new:
        stmt = (
            select(SweepRecord)
            .where(SweepRecord.config_hash == _hash(config), SweepRecord.status != "finished")
            .order_by(SweepRecord.id.desc())
        )
        existing = session.scalars(stmt).first()
        if existing is not None:
            log.info("resuming unfinished sweep %s with the same configuration", existing.id)
            return existing, dict(existing.config), []
    return None, config, notes


def _make_instances(
    preset: Preset, per_setting: int
) -> tuple[list[tuple[str, Instance]], list[dict[str, Any]]]:
    made: list[tuple[str, Instance]] = []
    failures: list[dict[str, Any]] = []
    for setting, inst in preset.instances(per_setting):
        if isinstance(inst, GenerationFailure):
            failures.append(
                {
                    "setting": setting.label,
                    "generator": inst.generator,
                    "params": inst.params,
                    "seed": inst.seed,
                    "reason": inst.reason,
                }
            )
            log.warning("instance not made: %s (%s)", inst.reason, setting.label)
            continue
        made.append((setting.label, inst))
    return made, failures


def _tasks(instances: list[tuple[str, Instance]], config: dict[str, Any]) -> list[Task]:
    out = []
    for setting, inst in instances:
        bits = inst.grid.to_bits()
        for planner in config["planners"]:
            params = config["params"][planner]
            out.append(
                Task(
                    instance_id=inst.key,
                    setting=setting,
                    planner=planner,
                    params=params,
                    params_hash=_hash({"params": params, "heuristic": config["heuristic"]}),
                    width=inst.grid.width,
                    height=inst.grid.height,
                    bits=bits,
                    start=inst.start,
                    goal=inst.goal,
                    movement=str(inst.movement),
                    heuristic=config["heuristic"],
                    repeats=config["repeats"],
                    time_limit_ms=config["time_limit_ms"],
                    optimal_cost=inst.optimal_cost,
                )
            )
    return out


def _open_record(
    session: Session,
    existing: SweepRecord | None,
    config: dict[str, Any],
    notes: list[str],
    registry: Registry,
) -> SweepRecord:
    if existing is not None:
        record = session.get(SweepRecord, existing.id)
        assert record is not None
        return record
    preset = _preset_of(config)
    prov = provenance(registry, config["planners"])
    prov.update(
        {"started_at": datetime.now(UTC).isoformat(), "preset": preset.describe(), "notes": notes}
    )
    record = SweepRecord(
        preset=preset.name,
        config=config,
        config_hash=_hash(config),
        provenance=prov,
        status="running",
    )
    session.add(record)
    session.flush()
    return record


def _start(
    session: Session,
    record: SweepRecord,
    made: list[tuple[str, Instance]],
    tasks: list[Task],
    failures: list[dict[str, Any]],
    executor: Executor,
) -> set[Any]:
    """Store the instances and mark the sweep running; the keys already done."""
    for _, inst in made:
        put_instance(session, instance=inst)
    prov = dict(record.provenance)
    prov["generation_failures"] = failures
    prov.setdefault("resumes", [])
    record.planned = len(tasks)
    done = done_keys(session, sweep_id=record.id)
    if done:
        prov["resumes"] = [*prov["resumes"], datetime.now(UTC).isoformat()]
    prov["executor"] = executor.describe()
    record.provenance = prov
    record.status = "running"
    return done


def _row(sweep_id: int, task: Task, outcome: Outcome) -> dict[str, Any]:
    keep = ("status", "error", "repeats", *RESULT_METRICS, "solutions", "extras", "wall_time_s")
    row = {k: outcome.get(k) for k in keep}
    row.update(
        sweep_id=sweep_id,
        instance_id=task.instance_id,
        setting=task.setting,
        planner=task.planner,
        planner_version=str(outcome.get("planner_version", "?")),
        params=task.params,
        params_hash=task.params_hash,
        heuristic=task.heuristic,
        optimal_cost=task.optimal_cost,
    )
    return row


def _execute(
    factory: sessionmaker[Session],
    summary: SweepSummary,
    todo: list[Task],
    executor: Executor,
    progress: Progress,
    on_written: Callable[[int], None] | None,
) -> None:
    def write(task: Task, outcome: Outcome) -> None:
        values = _row(summary.sweep_id, task, outcome)
        with factory.begin() as s:
            written = insert_result(s, values=values)
        summary.written += int(written)
        summary.statuses[values["status"]] = summary.statuses.get(values["status"], 0) + 1
        progress.update(values["status"])
        if on_written is not None:
            on_written(summary.written)

    try:
        executor.run(todo, write)
    finally:
        progress.close()


def _finish(session: Session, sweep_id: int, planned: int) -> None:
    record = session.get(SweepRecord, sweep_id)
    assert record is not None
    complete = len(done_keys(session, sweep_id=sweep_id)) >= planned
    record.status = "finished" if complete else "incomplete"
    record.finished_at = datetime.now(UTC)
    prov = dict(record.provenance)
    prov["finished_at"] = record.finished_at.isoformat()
    record.provenance = prov


def _prepare(
    factory: sessionmaker[Session],
    request: SweepRequest,
    registry: Registry,
    executor: Executor,
) -> tuple[int, Preset, list[Task], set[Any], list[dict[str, Any]]]:
    """Settle the configuration, make the instances, open the record: what is to run."""
    with factory() as session:
        existing, config, notes = _settle_config(session, request, registry)
    preset = _preset_of(config)
    made, failures = _make_instances(preset, config["instances_per_setting"])
    if not made:
        raise NoInstancesError(preset.name, [f["reason"] for f in failures] or ["no settings"])
    tasks = _tasks(made, config)
    with factory.begin() as session:
        record = _open_record(session, existing, config, notes, registry)
        if request.origin is not None:
            record.provenance = {**record.provenance, "origin": request.origin}
        done = _start(session, record, made, tasks, failures, executor)
        sweep_id = record.id
    return sweep_id, preset, tasks, done, failures


def prepare_sweep(
    request: SweepRequest, *, engine: Engine, registry: Registry | None = None
) -> int:
    """Record a sweep and its instances without running anything; its id.

    A background job then runs it with ``SweepRequest(resume=id)``.
    """
    factory = make_session_factory(engine)
    executor = LocalExecutor(1)
    return _prepare(factory, request, registry or default_registry(), executor)[0]


def run_sweep(
    request: SweepRequest,
    *,
    engine: Engine,
    executor: Executor | None = None,
    registry: Registry | None = None,
    stream: TextIO = sys.stderr,
    on_written: Callable[[int], None] | None = None,
) -> SweepSummary:
    """Run (or resume) one sweep and return what it did.

    ``engine`` must point at a migrated database. ``on_written`` sees the count of
    rows written so far after each row (for progress reports).

    Raises
    ------
    NoInstancesError
        The preset made no instance; no sweep is recorded.
    LookupError
        ``request.resume`` names no sweep.
    """
    registry = registry or default_registry()
    executor = executor or LocalExecutor()
    factory = make_session_factory(engine)
    t0 = time.monotonic()
    sweep_id, preset, tasks, done, failures = _prepare(factory, request, registry, executor)
    todo = [t for t in tasks if t.key not in done]
    summary = SweepSummary(
        sweep_id, preset.name, len(tasks), len(tasks) - len(todo), failures=failures
    )
    progress = Progress(
        len(tasks), summary.already_done, f"sweep {sweep_id} {preset.name}", stream
    )
    _execute(factory, summary, todo, executor, progress, on_written)
    with factory.begin() as session:
        _finish(session, sweep_id, len(tasks))
    summary.seconds = time.monotonic() - t0
    return summary


def run_preset(
    name: str, request: SweepRequest, *, engine: Engine, **kwargs: Any
) -> list[SweepSummary]:
    """Run ``request`` for each preset in ``name`` (comma-separated; ``paper`` is all
    five paper presets), one sweep each; ``kwargs`` go to :func:`run_sweep`."""
    names = (
        PAPER_PRESETS
        if name == "paper"
        else tuple(n.strip() for n in name.split(",") if n.strip())
    )
    return [run_sweep(replace(request, preset=n), engine=engine, **kwargs) for n in names]
