"""The dynamic presets, as the issue states them, and their reduced forms.

* ``dynamic-unknown``: random 128x128 and 256x256 grids at densities 0.1, 0.2, 0.25
  and 0.35 (start-goal distance 0.7 of the side) and the MovingAI sample maps (one
  scenario per map, the one whose optimal length is nearest 0.4 of the map's
  side), each with sensor radius 1, 3 and 7.
* ``dynamic-changes``: the same maps, known, with k in {1, 5, 20} cells toggled
  every 5 moves (sensor radius 3 is unused: changes are told to the agent).

Three instances per random setting (seeds 0, 1, 2). The *reduced* form keeps the
settings the targets name (random 256x256 at density 0.25, three of the 512x512
MovingAI maps: :data:`REDUCED_MAPS`) plus the density extremes on 128x128, with two
seeds: the full form does not fit the 20 minutes on the shared machine, where a
sweep process got a third of a core (see ``docs/dynamic/README.md``).
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from gridpilot.benchmarks.generators import GenerationFailure, random_instance
from gridpilot.plugins.contract import Problem
from gridpilot.plugins.dynamic import EpisodeSpec
from gridpilot.plugins.formats import read_movingai_map, read_scenarios

__all__ = ["PRESETS", "EpisodeCase", "cases"]

PRESETS = ("dynamic-unknown", "dynamic-changes")
RADII = (1, 3, 7)
CHANGE_CELLS = (1, 5, 20)
CHANGE_EVERY = 5
#: The 512x512 maps of the reduced presets: one game map, one random, one rooms map.
REDUCED_MAPS = ("AR0011SR", "random512-10-0", "8room_000")


@dataclass(frozen=True)
class EpisodeCase:
    """One navigation case: a true map, start, goal and episode settings."""

    group: str  #: map name or ``random<size>``
    problem: Problem
    spec: EpisodeSpec
    setting: dict[str, Any]  #: what the summary groups by (kind, size, density, radius, k)
    key: str = field(init=False)

    def __post_init__(self) -> None:
        blob = json.dumps(
            {
                "grid": self.problem.grid.content_hash,
                "start": self.problem.start,
                "goal": self.problem.goal,
                "spec": self.spec.model_dump(mode="json"),
            },
            sort_keys=True,
        )
        object.__setattr__(self, "key", hashlib.sha256(blob.encode()).hexdigest()[:32])


def _random(reduced: bool) -> Iterator[tuple[str, Problem, dict[str, Any]]]:
    settings = (
        [(256, 0.25), (128, 0.1), (128, 0.35)]
        if reduced
        else [(size, d) for size in (128, 256) for d in (0.1, 0.2, 0.25, 0.35)]
    )
    for size, density in settings:
        for seed in range(2 if reduced else 3):
            inst = random_instance(size, density, 0.7 * size, seed)
            if isinstance(inst, GenerationFailure):
                continue
            yield (
                f"random{size}",
                Problem(inst.grid, inst.start, inst.goal),
                {"size": size, "density": density, "seed": seed},
            )


def _movingai(root: Path | None, reduced: bool) -> Iterator[tuple[str, Problem, dict[str, Any]]]:
    if root is None or not root.is_dir():
        return
    for path in sorted(root.rglob("*.map")):
        scen = path.with_name(path.name + ".scen")
        if not scen.exists():
            continue
        grid = read_movingai_map(path)
        if grid.width > 512 or grid.height > 512 or (reduced and path.stem not in REDUCED_MAPS):
            continue
        rows = read_scenarios(scen, grid)
        row = min(rows, key=lambda s: abs(s.optimal_length - 0.4 * grid.width))
        yield (
            path.stem,
            Problem(grid, row.start, row.goal),
            {"size": grid.width, "density": round(grid.density, 3), "map": path.stem},
        )


def cases(preset: str, *, movingai: Path | None, reduced: bool = False) -> list[EpisodeCase]:
    """Every case of ``preset`` (``dynamic-unknown`` or ``dynamic-changes``), seeded."""
    if preset not in PRESETS:
        raise ValueError(f"unknown dynamic preset {preset!r}; choose one of {', '.join(PRESETS)}")
    out = []
    maps = [*_random(reduced), *_movingai(movingai, reduced)]
    for group, problem, base in maps:
        if preset == "dynamic-unknown":
            for r in RADII:
                spec = EpisodeSpec(kind="unknown", sensor_radius=r, max_moves=20_000)
                out.append(
                    EpisodeCase(group, problem, spec, {**base, "kind": "unknown", "radius": r})
                )
        else:
            for k in CHANGE_CELLS:
                spec = EpisodeSpec(
                    kind="changes",
                    changes={"cells": k, "every": CHANGE_EVERY},
                    seed=k,
                    wait_moves=10,
                    max_moves=20_000,
                )
                out.append(EpisodeCase(group, problem, spec, {**base, "kind": "changes", "k": k}))
    return out
