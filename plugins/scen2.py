"""Version-2 scenario files: the Grid-Based Path Planning Competition's dynamic track.

A scenario file reads::

    version 2
    height H
    width W
    cost K NAME...          K cost models, one of them "octile"
    patch FILE              the patch file, a path relative to this file
    commands
    P SNAPSHOT ID X Y       paste patch ID with its top-left corner at (X, Y)
    Q SNAPSHOT SX SY GX GY COST...   a query on the map as it stands, one reference
                                     cost per model, -1 when there is no path

The map starts with every cell free. The patch file reads ``type patch``,
``patches N``, then per patch ``patch I``, ``height h``, ``width w``, ``map`` and h
rows of w cells (:mod:`gridpilot.plugins.patches` alphabet). :func:`read_scen2`
reads both files, every error naming its file and line; :func:`write_scen2` writes
the same format. The ``octile`` model is MovingAI's: 8-connected, no corner cutting.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from gridpilot.plugins.errors import GridFormatError
from gridpilot.plugins.grid import Cell
from gridpilot.plugins.patches import Patch, parse_patch_rows

__all__ = [
    "DynamicScenario",
    "Paste",
    "Query",
    "format_patch_file",
    "format_scen2",
    "is_scen2",
    "parse_patch_file",
    "parse_scen2",
    "queries",
    "read_scen2",
    "write_scen2",
]


@dataclass(frozen=True, slots=True)
class Paste:
    """``P SNAPSHOT ID X Y`` on line ``line``."""

    line: int
    snapshot: int
    patch: int
    x: int
    y: int


@dataclass(frozen=True, slots=True)
class Query:
    """``Q SNAPSHOT SX SY GX GY COST...``; ``costs`` per model, ``None`` for ``-1``.

    ``tolerances`` is half a unit of each cost's last printed digit.
    """

    line: int
    snapshot: int
    start: Cell
    goal: Cell
    costs: tuple[float | None, ...]
    tolerances: tuple[float, ...]


@dataclass(frozen=True, slots=True)
class DynamicScenario:
    """A parsed version-2 scenario and its patches (by their declared id)."""

    width: int
    height: int
    cost_models: tuple[str, ...]
    patch_file: str
    patches: dict[int, NDArray[np.bool_]]
    commands: tuple[Paste | Query, ...]

    def paste(self, command: Paste) -> Patch:
        """The :class:`Patch` a paste command applies."""
        return Patch(command.x, command.y, self.patches[command.patch])

    def reference(self, query: Query, model: str = "octile") -> tuple[float | None, float]:
        """The query's reference cost under ``model`` (``None``: no path) and its tolerance."""
        i = self.cost_models.index(model)
        return query.costs[i], query.tolerances[i]


def _fail(where: str, line: int, message: str) -> GridFormatError:
    return GridFormatError(f"{message} (in {where})", line=line)


def _int(text: str, what: str, where: str, line: int) -> int:
    try:
        return int(text)
    except ValueError:
        raise _fail(where, line, f"{what} must be an integer, got {text!r}") from None


def _ints(fields: list[str], names: str, where: str, line: int) -> list[int]:
    return [_int(f, n, where, line) for f, n in zip(fields, names.split(), strict=True)]


def _header(lines: list[str], i: int, word: str, where: str) -> tuple[list[str], int]:
    # Blank lines are skipped; the next line must start with ``word``.
    while i < len(lines) and not lines[i].strip():
        i += 1
    if i >= len(lines):
        raise _fail(where, i + 1, f"file ends before the {word!r} line")
    fields = lines[i].split()
    if fields[0] != word:
        raise _fail(where, i + 1, f"expected a {word!r} line, got {lines[i].strip()!r}")
    return fields[1:], i + 1


def _positive(fields: list[str], what: str, line: int, where: str) -> int:
    if len(fields) != 1:
        raise _fail(where, line, f"{what!r} takes one integer")
    value = _int(fields[0], what, where, line)
    if value <= 0:
        raise _fail(where, line, f"{what} must be positive, got {value}")
    return value


def parse_patch_file(text: str, *, where: str = "patch file") -> dict[int, NDArray[np.bool_]]:
    """The patches of a patch file, by their ``patch I`` id."""
    lines = text.splitlines()
    fields, i = _header(lines, 0, "type", where)
    if fields != ["patch"]:
        raise _fail(where, i, "a patch file starts with 'type patch'")
    fields, i = _header(lines, i, "patches", where)
    count = _positive(fields, "patches", i, where)
    patches: dict[int, NDArray[np.bool_]] = {}
    for _ in range(count):
        fields, i = _header(lines, i, "patch", where)
        if len(fields) != 1:
            raise _fail(where, i, "'patch' takes one integer id")
        pid = _int(fields[0], "patch id", where, i)
        if pid in patches:
            raise _fail(where, i, f"patch {pid} is defined twice")
        fields, i = _header(lines, i, "height", where)
        h = _positive(fields, "height", i, where)
        fields, i = _header(lines, i, "width", where)
        w = _positive(fields, "width", i, where)
        _, i = _header(lines, i, "map", where)
        rows = lines[i : i + h]
        if len(rows) < h:
            raise _fail(where, i + len(rows) + 1, f"patch {pid} needs {h} rows, file ends first")
        try:
            patches[pid] = parse_patch_rows(rows, first_line=i + 1, width=w)
        except GridFormatError as exc:
            raise GridFormatError(f"{exc} (in {where})") from None
        i += h
    rest = [n for n in range(i, len(lines)) if lines[n].strip()]
    if rest:
        raise _fail(where, rest[0] + 1, f"the header says {count} patches; more text follows")
    return patches


def _cost(text: str, where: str, line: int) -> tuple[float | None, float]:
    try:
        value = float(text)
    except ValueError:
        raise _fail(where, line, f"a cost must be a number, got {text!r}") from None
    if value == -1:
        return None, 0.0
    if not value >= 0 or value == float("inf"):
        raise _fail(where, line, f"a cost is a non-negative number or -1, got {text!r}")
    digits = len(text.partition(".")[2]) if "." in text and "e" not in text.lower() else None
    return value, (0.5 * 10.0**-digits if digits is not None else 1e-9) + 1e-9


def _command(fields: list[str], line: int, sc: dict[str, int], where: str) -> Paste | Query:
    kind, rest = fields[0], fields[1:]
    if kind == "P":
        if len(rest) != 4:
            raise _fail(where, line, f"'P SNAPSHOT ID X Y' has 4 fields, got {len(rest)}")
        snap, pid, x, y = _ints(rest, "SNAPSHOT ID X Y", where, line)
        return Paste(line, snap, pid, x, y)
    if kind == "Q":
        models = sc["models"]
        if len(rest) != 5 + models:
            raise _fail(
                where, line, f"'Q SNAPSHOT SX SY GX GY' and {models} costs make "
                f"{5 + models} fields, got {len(rest)}",
            )  # fmt: skip
        snap, sx, sy, gx, gy = _ints(rest[:5], "SNAPSHOT SX SY GX GY", where, line)
        for name, (x, y) in (("start", (sx, sy)), ("goal", (gx, gy))):
            if not (0 <= x < sc["width"] and 0 <= y < sc["height"]):
                raise _fail(
                    where, line, f"query {name} ({x}, {y}) is outside the "
                    f"{sc['width']}x{sc['height']} map",
                )  # fmt: skip
        parsed = [_cost(f, where, line) for f in rest[5:]]
        return Query(
            line,
            snap,
            (sx, sy),
            (gx, gy),
            tuple(c for c, _ in parsed),
            tuple(t for _, t in parsed),
        )
    raise _fail(where, line, f"unknown command {kind!r}; commands are P (paste) and Q (query)")


def parse_scen2(
    text: str, patches: dict[int, NDArray[np.bool_]] | None, *, where: str = "scenario"
) -> DynamicScenario:
    """Parse a version-2 scenario's text; ``patches`` are its patch file's (``None``:
    read nothing, check no paste, for a first look at the header)."""
    lines = text.splitlines()
    fields, i = _header(lines, 0, "version", where)
    if fields != ["2"]:
        raise _fail(where, i, f"expected 'version 2', got {lines[i - 1].strip()!r}")
    fields, i = _header(lines, i, "height", where)
    height = _positive(fields, "height", i, where)
    fields, i = _header(lines, i, "width", where)
    width = _positive(fields, "width", i, where)
    fields, i = _header(lines, i, "cost", where)
    if not fields or _int(fields[0], "cost K", where, i) != len(fields) - 1:
        raise _fail(where, i, "'cost K NAME...' names exactly K cost models")
    models = tuple(fields[1:])
    if "octile" not in models:
        raise _fail(where, i, f"no 'octile' cost model among {', '.join(models) or 'none'}")
    fields, i = _header(lines, i, "patch", where)
    if len(fields) != 1:
        raise _fail(where, i, "'patch FILE' names one file (a path relative to the scenario)")
    patch_file = fields[0]
    _, i = _header(lines, i, "commands", where)
    sc = {"width": width, "height": height, "models": len(models)}
    commands: list[Paste | Query] = []
    for n in range(i, len(lines)):
        fields = lines[n].split()
        if not fields:
            continue
        command = _command(fields, n + 1, sc, where)
        if isinstance(command, Paste) and patches is not None:
            if command.patch not in patches:
                raise _fail(where, n + 1, f"patch {command.patch} is not in {patch_file}")
            h, w = patches[command.patch].shape
            if not (0 <= command.x <= width - w and 0 <= command.y <= height - h):
                raise _fail(
                    where, n + 1, f"patch {command.patch} ({w}x{h}) at ({command.x}, "
                    f"{command.y}) does not fit the {width}x{height} map",
                )  # fmt: skip
        commands.append(command)
    return DynamicScenario(width, height, models, patch_file, dict(patches or {}), tuple(commands))


def _read_text(path: Path, what: str) -> str:
    try:
        return path.read_text(encoding="ascii")
    except FileNotFoundError:
        raise GridFormatError(f"{what} {str(path)!r} does not exist") from None
    except (IsADirectoryError, UnicodeDecodeError):
        raise GridFormatError(f"{what} {str(path)!r} is not an ASCII text file") from None


def is_scen2(path: str | Path) -> bool:
    """Whether the file's first line is ``version 2``."""
    try:
        with Path(path).open("rb") as fh:
            return fh.readline().split() == [b"version", b"2"]
    except OSError:
        return False


def read_scen2(path: str | Path) -> DynamicScenario:
    """Read a version-2 scenario and the patch file it names."""
    path = Path(path)
    text = _read_text(path, "scenario file")
    header = parse_scen2(text, None, where=path.name)
    patch_path = path.parent / header.patch_file
    patches = parse_patch_file(_read_text(patch_path, "patch file"), where=patch_path.name)
    return parse_scen2(text, patches, where=path.name)


def _cost_text(cost: float | None) -> str:
    return "-1" if cost is None else f"{cost:.6f}"


def format_scen2(scenario: DynamicScenario) -> str:
    """The scenario file's text (costs printed with six decimals)."""
    lines = [
        "version 2",
        f"height {scenario.height}",
        f"width {scenario.width}",
        f"cost {len(scenario.cost_models)} {' '.join(scenario.cost_models)}",
        f"patch {scenario.patch_file}",
        "commands",
    ]
    for c in scenario.commands:
        if isinstance(c, Paste):
            lines.append(f"P {c.snapshot} {c.patch} {c.x} {c.y}")
        else:
            costs = " ".join(_cost_text(v) for v in c.costs)
            lines.append(
                f"Q {c.snapshot} {c.start[0]} {c.start[1]} {c.goal[0]} {c.goal[1]} {costs}"
            )
    return "\n".join(lines) + "\n"


def format_patch_file(patches: dict[int, NDArray[np.bool_]]) -> str:
    """The patch file's text (``.`` free, ``@`` blocked)."""
    lines = ["type patch", f"patches {len(patches)}"]
    for pid, cells in patches.items():
        lines += [f"patch {pid}", f"height {cells.shape[0]}", f"width {cells.shape[1]}", "map"]
        lines += ["".join("@" if b else "." for b in row) for row in cells]
    return "\n".join(lines) + "\n"


def write_scen2(path: str | Path, scenario: DynamicScenario) -> None:
    """Write the scenario to ``path`` and its patches to ``scenario.patch_file`` beside it."""
    path = Path(path)
    (path.parent / scenario.patch_file).write_text(format_patch_file(scenario.patches), "ascii")
    path.write_text(format_scen2(scenario), "ascii")


def queries(scenario: DynamicScenario) -> Sequence[Query]:
    """The scenario's queries, in file order."""
    return [c for c in scenario.commands if isinstance(c, Query)]
