"""Sweeps described in TOML: a preset without code, and every built-in one printed so.

A preset file holds the fields of :class:`~gridpilot.benchmarks.presets.Preset`
(``name``, ``varied``, ``instances_per_setting``, ``repeats``, ``planners``,
``heuristic``, ...), a table ``[planner_settings.<planner>]`` of parameter wishes by
role or field name, and either ``[[settings]]`` entries (``label``, ``value``,
``generator`` and the generator's inputs: ``random`` takes ``size``, ``density``,
``distance``; ``personalised`` takes ``walls``, ``wall_length``; ``movingai`` takes
``map`` under ``GRIDPILOT_MOVINGAI_DIR``) or ``maps = "DIR"`` for every map of a
folder (relative to the file). ``gridpilot bench presets --show NAME`` prints a
built-in preset in this form, so any of them is a starting point.
"""

from __future__ import annotations

import tomllib
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import tomli_w

from gridpilot.benchmarks.presets import Preset, Setting, folder_preset
from gridpilot.plugins.errors import InputError
from gridpilot.plugins.grid import Heuristic

__all__ = [
    "PresetFileError",
    "preset_from_dict",
    "preset_to_dict",
    "preset_to_toml",
    "read_preset_file",
]

_INPUTS = {
    "random": ("size", "density", "distance"),
    "personalised": ("walls", "wall_length"),
    "movingai": ("map",),
    "folder": ("map", "root"),
}
_FIELDS = {
    "name", "description", "varied", "settings", "maps", "per_map", "instances_per_setting",
    "repeats", "planners", "references", "planner_settings", "heuristic", "time_limit_ms",
    "base_seed", "rationale",
}  # fmt: skip


class PresetFileError(InputError):
    """A preset file does not describe a sweep; the message names the file and key."""


def preset_to_dict(preset: Preset) -> dict[str, Any]:
    """The preset as plain data (the TOML file's content)."""
    return {
        "name": preset.name,
        "description": preset.description,
        "varied": preset.varied,
        "instances_per_setting": preset.instances_per_setting,
        "repeats": preset.repeats,
        "planners": list(preset.planners),
        "references": list(preset.references),
        "heuristic": str(preset.heuristic),
        "time_limit_ms": preset.time_limit_ms,
        "base_seed": preset.base_seed,
        "rationale": preset.rationale,
        "planner_settings": {k: dict(v) for k, v in preset.planner_settings.items()},
        "settings": [
            {"label": s.label, "value": s.value, "generator": s.generator, **dict(s.params)}
            for s in preset.settings
        ],
    }


def preset_to_toml(preset: Preset) -> str:
    """The preset as a TOML preset file."""
    return tomli_w.dumps(preset_to_dict(preset))


def _setting(where: str, raw: Any) -> Setting:
    if not isinstance(raw, Mapping):
        raise PresetFileError(f"{where}: each [[settings]] entry is a table")
    generator = raw.get("generator")
    if generator not in _INPUTS:
        raise PresetFileError(
            f"{where}: generator {generator!r} is not one of {', '.join(_INPUTS)}"
        )
    missing = [k for k in ("label", "value", *_INPUTS[generator]) if k not in raw]
    extra = sorted(set(raw) - {"label", "value", "generator", *_INPUTS[generator]})
    if missing or extra:
        problem = f"missing {', '.join(missing)}" if missing else f"unknown {', '.join(extra)}"
        raise PresetFileError(f"{where}: {problem} (a {generator} setting takes "
                              f"label, value, {', '.join(_INPUTS[generator])})")  # fmt: skip
    params = {k: raw[k] for k in _INPUTS[generator]}
    return Setting(str(raw["label"]), raw["value"], generator, params)


def preset_from_dict(
    data: Mapping[str, Any], *, source: str = "preset", base: Path | None = None
) -> Preset:
    """A :class:`Preset` from preset-file data; ``base`` resolves a relative ``maps``.

    Raises
    ------
    PresetFileError
        A key is unknown, missing or of the wrong kind.
    """
    unknown = sorted(set(data) - _FIELDS)
    if unknown:
        raise PresetFileError(
            f"{source}: unknown key {unknown[0]!r}; keys: {', '.join(sorted(_FIELDS))}"
        )
    if "maps" in data:
        root = Path(str(data["maps"]))
        folder = folder_preset(root if root.is_absolute() or base is None else base / root,
                               int(data.get("per_map", 10)))  # fmt: skip
        settings = folder.settings
    elif "settings" in data:
        settings = tuple(
            _setting(f"{source}: settings[{i}]", s) for i, s in enumerate(data["settings"])
        )
    else:
        raise PresetFileError(f'{source}: give [[settings]] entries or maps = "DIR"')
    if not settings:
        raise PresetFileError(f"{source}: no settings")
    try:
        kwargs: dict[str, Any] = {
            k: data[k]
            for k in ("description", "repeats", "time_limit_ms", "base_seed", "rationale")
            if k in data
        }
        if "planners" in data:
            kwargs["planners"] = tuple(str(p) for p in data["planners"])
        if "references" in data:
            kwargs["references"] = tuple(str(p) for p in data["references"])
        if "planner_settings" in data:
            kwargs["planner_settings"] = {
                str(k): dict(v) for k, v in data["planner_settings"].items()
            }
        if "heuristic" in data:
            kwargs["heuristic"] = Heuristic(data["heuristic"])
        return Preset(
            name=str(data.get("name", Path(source).stem)),
            varied=str(data.get("varied", "map" if "maps" in data else "setting")),
            settings=settings,
            instances_per_setting=int(data.get("instances_per_setting", data.get("per_map", 10))),
            **{"description": "", **kwargs},
        )
    except (TypeError, ValueError, AttributeError) as exc:
        raise PresetFileError(f"{source}: {exc}") from None


def read_preset_file(path: str | Path) -> Preset:
    """Read a TOML preset file (see the module docstring)."""
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise PresetFileError(f"preset file {str(path)!r} does not exist") from None
    except tomllib.TOMLDecodeError as exc:
        raise PresetFileError(f"preset file {str(path)!r} is not TOML: {exc}") from None
    return preset_from_dict(data, source=str(path), base=path.parent)
