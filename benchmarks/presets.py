"""Sweep presets: the paper's five variations, the MovingAI maps, and a smoke test.

A :class:`Preset` names its settings (one value of the varied parameter each), how
many instances each setting gets, the planners, the repeats and the paper's planner
settings. Where the paper is silent the preset says what it chose in ``rationale``.
:func:`estimate_seconds` sizes a preset against the machine it runs on.
"""

from __future__ import annotations

import os
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from gridpilot.benchmarks.errors import UnknownPresetError
from gridpilot.benchmarks.generators import (
    GenerationFailure,
    Instance,
    movingai_instances,
    personalised_instance,
    random_instance,
)
from gridpilot.benchmarks.map_folder import MAP_SUFFIXES, folder_instances, map_files
from gridpilot.plugins.errors import did_you_mean
from gridpilot.plugins.grid import Heuristic

__all__ = [
    "PAPER_PLANNERS",
    "PAPER_PRESETS",
    "PAPER_SETTINGS",
    "REFERENCE_PLANNERS",
    "Preset",
    "Setting",
    "estimate_seconds",
    "folder_preset",
    "get_preset",
    "movingai_root",
    "presets",
]

#: The six planners the paper studies, by their entry-point names.
PAPER_PLANNERS: tuple[str, ...] = (
    "dstar",
    "dstar_lite",
    "lpastar",
    "lrtastar",
    "rtaastar",
    "arastar",
)
#: References run alongside when installed (not part of the paper).
REFERENCE_PLANNERS: tuple[str, ...] = ("astar", "dijkstra", "jps")
#: The paper's planner settings (section 3), keyed by parameter role; the runner
#: finds the field each planner declares for the role (``param_roles``).
PAPER_SETTINGS: Mapping[str, Mapping[str, Any]] = {
    "lrtastar": {"lookahead": 250},
    "rtaastar": {"lookahead": 250},
    "arastar": {"initial_epsilon": 2.5},
}
#: Fixed values of the random-grid variations: the paper's own example (section 3).
PAPER_SIZE, PAPER_DENSITY, PAPER_DISTANCE = 300, 0.25, 140.0


@dataclass(frozen=True, slots=True)
class Setting:
    """One point of a sweep: the varied parameter's value and the generator inputs."""

    label: str
    value: float | str  #: the x-axis value in the figures
    generator: str
    params: Mapping[str, Any]


@dataclass(frozen=True, slots=True)
class Preset:
    """A named sweep: settings x instances x planners x repeats."""

    name: str
    description: str
    varied: str  #: feature on the figures' x-axis (``size``, ``sg_distance``, ...)
    settings: tuple[Setting, ...]
    instances_per_setting: int
    repeats: int = 100
    planners: tuple[str, ...] = PAPER_PLANNERS
    references: tuple[str, ...] = REFERENCE_PLANNERS
    planner_settings: Mapping[str, Mapping[str, Any]] = field(
        default_factory=lambda: dict(PAPER_SETTINGS)
    )
    heuristic: Heuristic = Heuristic.EUCLIDEAN
    time_limit_ms: float = 10_000.0  #: per plan() call, honoured by the planner (Budget)
    base_seed: int = 20240000
    rationale: str = ""

    def instances(
        self, per_setting: int | None = None
    ) -> Iterator[tuple[Setting, Instance | GenerationFailure]]:
        """Every instance of the preset in a fixed order (failures included)."""
        n = self.instances_per_setting if per_setting is None else per_setting
        for k, setting in enumerate(self.settings):
            p = dict(setting.params)
            if setting.generator == "random":
                for i in range(n):
                    yield (
                        setting,
                        random_instance(
                            p["size"], p["density"], p["distance"], self.base_seed + 1000 * k + i
                        ),
                    )
            elif setting.generator == "personalised":
                # The personalised grid is fully determined; copies would be identical.
                yield setting, personalised_instance(p["walls"], p["wall_length"])
            elif setting.generator == "movingai":
                root = movingai_root()
                path = root / p["map"]
                if not path.exists():
                    yield (
                        setting,
                        GenerationFailure(
                            "movingai",
                            p,
                            None,
                            f"map {p['map']} not found in {root} (GRIDPILOT_MOVINGAI_DIR)",
                        ),
                    )
                    continue
                for inst in movingai_instances(path, n, root=root):
                    yield setting, inst
            elif setting.generator == "folder":
                seed = self.base_seed + 1000 * k
                for inst in folder_instances(Path(p["root"]), p["map"], n, seed):
                    yield setting, inst
            else:  # pragma: no cover - presets are defined below
                raise ValueError(f"unknown generator {setting.generator!r}")

    def describe(self) -> dict[str, Any]:
        """JSON-ready parameters (what ``gridpilot bench presets`` prints)."""
        return {
            "name": self.name,
            "description": self.description,
            "varied": self.varied,
            "settings": [
                {"label": s.label, "value": s.value, **dict(s.params)} for s in self.settings
            ],
            "instances_per_setting": self.instances_per_setting,
            "repeats": self.repeats,
            "planners": list(self.planners),
            "references": list(self.references),
            "planner_settings": {k: dict(v) for k, v in self.planner_settings.items()},
            "heuristic": str(self.heuristic),
            "time_limit_ms": self.time_limit_ms,
            "base_seed": self.base_seed,
            "rationale": self.rationale,
        }

    def count_instances(self) -> int:
        per = (
            1
            if self.settings and self.settings[0].generator == "personalised"
            else self.instances_per_setting
        )
        return per * len(self.settings)


def folder_preset(root: Path, per_map: int = 10) -> Preset:
    """A preset over every map file in ``root`` (:mod:`gridpilot.benchmarks.map_folder`).

    Raises
    ------
    NoInstancesError
        ``root`` is not a folder or holds no map file; the message names it.
    """
    from gridpilot.benchmarks.errors import NoInstancesError

    root = root.resolve()
    maps = map_files(root) if root.is_dir() else []
    if not maps:
        what = "is not a folder" if not root.is_dir() else "holds no map file"
        suffixes = ", ".join(MAP_SUFFIXES)
        raise NoInstancesError(f"maps:{root.name}", [f"{root} {what} ({suffixes})"])
    return Preset(
        name=f"maps:{root.name}",
        description=f"every map in the folder {root.name}",
        varied="map",
        settings=tuple(
            Setting(rel, rel, "folder", {"map": rel, "root": str(root)}) for rel in maps
        ),
        instances_per_setting=per_map,
        repeats=10,
        heuristic=Heuristic.OCTILE,
        rationale="scenarios from .map.scen files where present, else seeded random pairs",
    )


def movingai_root() -> Path:
    """Where the MovingAI maps live (``GRIDPILOT_MOVINGAI_DIR``)."""
    default = Path(__file__).resolve().parent.parent.parent / "shared" / "data" / "movingai"
    return Path(os.environ.get("GRIDPILOT_MOVINGAI_DIR", default))


def _random(label: str, value: float, size: int, density: float, distance: float) -> Setting:
    return Setting(
        label, value, "random", {"size": size, "density": density, "distance": distance}
    )


def _walls(label: str, value: int, walls: int, length: int) -> Setting:
    return Setting(label, value, "personalised", {"walls": walls, "wall_length": length})


_GRID_SIZES = (50, 100, 150, 200, 250, 300)
_DISTANCES = (20.0, 60.0, 100.0, 140.0, 180.0, 220.0, 260.0)
_DENSITIES = (0.05, 0.10, 0.15, 0.20, 0.25, 0.30, 0.35)
#: MovingAI maps of the shipped sample, one per family (the 1024x1024 sc1 map and the
#: maze are left out of the default preset: real-time planners wander for minutes there).
_MOVINGAI_MAPS = (
    "bg512/AR0011SR.map",
    "cities/Berlin_0_256.map",
    "da2/ht_chantry.map",
    "dao/arena.map",
    "dao/den520d.map",
    "random/random512-10-0.map",
    "rooms/8room_000.map",
    "sc1/Aftershock.map",
    "wc3maps512/dustwallowkeys.map",
)


def _build() -> dict[str, Preset]:
    out = [
        Preset(
            name="paper-grid-size",
            description="Grid size varied, density 0.25, start-goal distance scaled with size",
            varied="size",
            settings=tuple(
                _random(f"N={n}", n, n, PAPER_DENSITY, round(PAPER_DISTANCE * n / PAPER_SIZE, 1))
                for n in _GRID_SIZES
            ),
            instances_per_setting=10,
            rationale=(
                "The paper names sizes 50, 100, 200 and 300 and fixes density 0.25; we sweep "
                "50..300 in steps of 50. A 50x50 grid cannot hold the fixed distance 140, so "
                "the distance is kept in proportion, 140 * N / 300 (46.7 at N=100, 140 at N=300)."
            ),
        ),
        Preset(
            name="paper-distance",
            description="Start-goal distance varied on 300x300 grids, density 0.25",
            varied="sg_distance",
            settings=tuple(
                _random(f"D={d:g}", d, PAPER_SIZE, PAPER_DENSITY, d) for d in _DISTANCES
            ),
            instances_per_setting=10,
            rationale=(
                "The paper fixes size 300 and density 0.25 and reports a crossover near 140 "
                "without stating its range; we sweep 20..260 in steps of 40, so 140 sits in "
                "the middle with three settings on either side (seven settings keep the full "
                "experiment inside its 15-minute budget on two cores)."
            ),
        ),
        Preset(
            name="paper-density",
            description="Obstacle density varied on 300x300 grids, start-goal distance 140",
            varied="density",
            settings=tuple(
                _random(f"p={p:g}", p, PAPER_SIZE, p, PAPER_DISTANCE) for p in _DENSITIES
            ),
            instances_per_setting=10,
            rationale=(
                "The paper discusses densities 0.20, 0.25 and 0.35 (Table 1) without a range; "
                "we sweep 0.05..0.35 in steps of 0.05, ending at the densest value it names. "
                "Much above 0.4 the free cells stop percolating under 4-connectivity (site "
                "threshold 0.593 free), so a distance of 140 inside one component gets rare."
            ),
        ),
        Preset(
            name="paper-walls",
            description="Personalised 31x71 grid, 1..6 horizontal walls of length 16",
            varied="walls",
            settings=tuple(_walls(f"walls={w}", w, w, 16) for w in range(1, 7)),
            instances_per_setting=1,
            rationale=(
                "The personalised grid is fully determined by walls and length (DESIGN.md 6), "
                "so one instance per setting: ten copies would be identical. Walls at y=10..60, "
                "alternately anchored left and right, length 16 = half the width."
            ),
        ),
        Preset(
            name="paper-wall-length",
            description="Personalised 31x71 grid, 6 walls, lengths 16..28 in steps of 2",
            varied="wall_length",
            settings=tuple(_walls(f"L={n}", n, 6, n) for n in range(16, 29, 2)),
            instances_per_setting=1,
            rationale=(
                "Seven steps of +2 from half the width (16) reach 28, which leaves a one-cell "
                "gap in the 29-cell interior; one instance per setting as for paper-walls."
            ),
        ),
        Preset(
            name="movingai",
            description="MovingAI sample maps, scenarios spread over buckets",
            varied="map",
            settings=tuple(
                Setting(m.split("/")[-1].removesuffix(".map"), m, "movingai", {"map": m})
                for m in _MOVINGAI_MAPS
            ),
            instances_per_setting=10,
            repeats=10,
            rationale=(
                "Ten scenarios per map taken evenly across each .scen file (so short and long "
                "buckets both appear) and 10 repeats keep the sweep to minutes; the maze and "
                "the 1024x1024 map are left out because real-time planners take minutes there."
            ),
        ),
        Preset(
            name="smoke",
            description="Tiny instances for tests: two random settings, two instances each",
            varied="size",
            settings=(
                _random("N=16", 16, 16, 0.2, 8.0),
                _random("N=24", 24, 24, 0.2, 12.0),
            ),
            instances_per_setting=2,
            repeats=3,
            planners=("astar", "dijkstra"),
            references=(),
            time_limit_ms=5_000.0,
            rationale="Runs in seconds; exercises random instances, repeats and the writer.",
        ),
    ]
    return {p.name: p for p in out}


_PRESETS = _build()
#: The five presets of the paper's experiment, in the paper's order.
PAPER_PRESETS: tuple[str, ...] = (
    "paper-grid-size",
    "paper-distance",
    "paper-density",
    "paper-walls",
    "paper-wall-length",
)


def presets() -> dict[str, Preset]:
    """Every preset by name."""
    return dict(_PRESETS)


def get_preset(name: str) -> Preset:
    """The preset called ``name`` (:class:`UnknownPresetError` names the others)."""
    try:
        return _PRESETS[name]
    except KeyError:
        raise UnknownPresetError(
            f"unknown preset {name!r}{did_you_mean(name, list(_PRESETS))}; "
            f"choose one of {', '.join(_PRESETS)}"
        ) from None


def estimate_seconds(
    names: Sequence[str],
    *,
    planners: int | None = None,
    ms_per_call: float = 1.0,
    workers: int = 2,
    overhead_ms_per_run: float = 30.0,
) -> float:
    """Rough wall time of the named presets.

    Each planner run is a warm-up, ``repeats`` timed calls and one memory call at
    ``ms_per_call`` each, plus ``overhead_ms_per_run`` (validation, tracemalloc's slower
    memory call, the transfer and the database write), spread over ``workers``.
    """
    total_ms = 0.0
    for name in names:
        p = get_preset(name)
        n_planners = planners if planners is not None else len(p.planners)
        runs = p.count_instances() * n_planners
        total_ms += runs * ((p.repeats + 2) * ms_per_call + overhead_ms_per_run)
    return total_ms / 1000.0 / max(workers, 1)
