"""Reading and writing grids: text rows, MovingAI ``.map`` files and ``.scen`` files.

Text rows use ``.`` for free and ``#`` or ``@`` for blocked. MovingAI maps treat
``.``, ``G`` and ``S`` as passable and ``@``, ``O``, ``T``, ``W`` as blocked. Every
parse error names the line and column (1-based) of the first offending character.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from gridpilot.plugins.errors import GridFormatError, GridTooLargeError
from gridpilot.plugins.grid import DEFAULT_MAX_CELLS, Cell, Grid

__all__ = [
    "MOVINGAI_BLOCKED",
    "MOVINGAI_PASSABLE",
    "Scenario",
    "grid_from_rows",
    "grid_to_movingai",
    "load_grid_file",
    "parse_movingai_map",
    "parse_scenarios",
    "read_movingai_map",
    "read_scenarios",
]

TEXT_FREE = frozenset(".")
TEXT_BLOCKED = frozenset("#@")
MOVINGAI_PASSABLE = frozenset(".GS")
MOVINGAI_BLOCKED = frozenset("@OTW")


def _rows_to_array(
    rows: Sequence[str],
    free: frozenset[str],
    blocked: frozenset[str],
    *,
    first_line: int,
    width: int | None,
    max_cells: int | None,
) -> np.ndarray:
    if not rows:
        raise GridFormatError("grid has no rows", line=first_line)
    expected = len(rows[0]) if width is None else width
    if expected == 0:
        raise GridFormatError("grid rows are empty", line=first_line)
    if max_cells is not None and expected * len(rows) > max_cells:
        raise GridTooLargeError(expected * len(rows), max_cells)
    allowed = free | blocked
    for i, row in enumerate(rows):
        if len(row) != expected:
            what = "the header's width" if width is not None else "the first row"
            raise GridFormatError(
                f"row has {len(row)} cells but {what} has {expected}; every row must be as wide",
                line=first_line + i,
                column=min(len(row), expected) + 1,
            )
        bad = set(row) - allowed
        if bad:
            column = min(row.index(c) for c in bad) + 1
            raise GridFormatError(
                f"unknown cell character {row[column - 1]!r}; use one of "
                f"{''.join(sorted(free))} (free) or {''.join(sorted(blocked))} (blocked)",
                line=first_line + i,
                column=column,
            )
    chars = np.frombuffer("".join(rows).encode("ascii"), dtype=np.uint8)
    mask = np.zeros(256, dtype=np.bool_)
    for c in blocked:
        mask[ord(c)] = True
    return mask[chars].reshape(len(rows), expected)


def grid_from_rows(rows: Sequence[str], *, max_cells: int | None = DEFAULT_MAX_CELLS) -> Grid:
    """Parse text rows (``.`` free, ``#``/``@`` blocked); trailing ``\\r`` is ignored."""
    rows = [r.rstrip("\r") for r in rows]
    array = _rows_to_array(
        rows, TEXT_FREE, TEXT_BLOCKED, first_line=1, width=None, max_cells=max_cells
    )
    return Grid(array)


def parse_movingai_map(text: str, *, max_cells: int | None = DEFAULT_MAX_CELLS) -> Grid:
    """Parse the text of a MovingAI ``.map`` file (LF or CRLF line ends)."""
    lines = text.splitlines()
    header: dict[str, str] = {}
    body_start = None
    for number, line in enumerate(lines[:5], start=1):
        word, _, value = line.strip().partition(" ")
        if word == "map":
            body_start = number
            break
        if word not in {"type", "height", "width"}:
            raise GridFormatError(
                f"unexpected header line {line.strip()!r}; a MovingAI map starts with "
                "'type octile', 'height H', 'width W', 'map'",
                line=number,
                column=1,
            )
        header[word] = value.strip()
    if body_start is None or "height" not in header or "width" not in header:
        raise GridFormatError(
            "missing MovingAI header; expected 'type octile', 'height H', 'width W', 'map'",
            line=1,
        )
    try:
        height, width = int(header["height"]), int(header["width"])
    except ValueError:
        raise GridFormatError("height and width in the header must be integers", line=2) from None
    if height <= 0 or width <= 0:
        raise GridFormatError(f"header gives a {width}x{height} grid; both must be positive")
    if max_cells is not None and width * height > max_cells:
        raise GridTooLargeError(width * height, max_cells)
    body = lines[body_start:]
    while body and body[-1].strip() == "":
        body.pop()
    if len(body) != height:
        raise GridFormatError(
            f"header says height {height} but the map has {len(body)} rows",
            line=body_start + min(len(body), height) + 1,
        )
    array = _rows_to_array(
        body,
        MOVINGAI_PASSABLE,
        MOVINGAI_BLOCKED,
        first_line=body_start + 1,
        width=width,
        max_cells=max_cells,
    )
    return Grid(array)


def _read_map_text(path: str | Path) -> str:
    # A missing, unreadable or non-ASCII file is a bad map file, named in the message.
    try:
        return Path(path).read_text(encoding="ascii")
    except FileNotFoundError:
        raise GridFormatError(f"map file {str(path)!r} does not exist") from None
    except IsADirectoryError:
        raise GridFormatError(f"map file {str(path)!r} is a directory") from None
    except UnicodeDecodeError as exc:
        raise GridFormatError(
            f"map file {str(path)!r} is not ASCII text (byte {exc.start})"
        ) from None


def read_movingai_map(path: str | Path, *, max_cells: int | None = DEFAULT_MAX_CELLS) -> Grid:
    """Read a MovingAI ``.map`` file."""
    return parse_movingai_map(_read_map_text(path), max_cells=max_cells)


def load_grid_file(path: str | Path, *, max_cells: int | None = DEFAULT_MAX_CELLS) -> Grid:
    """Read a MovingAI ``.map`` or a text-rows file, told apart by the first line."""
    text = _read_map_text(path)
    if text.lstrip().startswith(("type ", "height ", "width ")):
        return parse_movingai_map(text, max_cells=max_cells)
    rows = [line for line in text.splitlines() if line.strip()]
    return grid_from_rows(rows, max_cells=max_cells)


def grid_to_movingai(grid: Grid) -> str:
    """MovingAI ``.map`` text (``.`` free, ``@`` blocked)."""
    rows = ["".join("@" if b else "." for b in row) for row in grid.blocked]
    return f"type octile\nheight {grid.height}\nwidth {grid.width}\nmap\n" + "\n".join(rows) + "\n"


@dataclass(frozen=True, slots=True)
class Scenario:
    """One row of a MovingAI ``.scen`` file."""

    line: int
    bucket: int
    start: Cell
    goal: Cell
    optimal_length: float
    #: ``"1"`` or ``"1.0"``; 1.0 files round lengths to two decimals.
    version: str

    def agrees(self, cost: float) -> bool:
        """Whether ``cost`` matches the file's length within its printed precision."""
        if self.version == "1.0":
            return abs(cost - self.optimal_length) <= 0.005 + 1e-9
        return math.isclose(cost, self.optimal_length, rel_tol=1e-4, abs_tol=1e-9)


def parse_scenarios(text: str, *, width: int, height: int) -> list[Scenario]:
    """Parse a ``.scen`` text; ``width``/``height`` are the map's, checked on every row."""
    lines = text.splitlines()
    if not lines or not lines[0].strip().startswith("version"):
        raise GridFormatError("a .scen file starts with 'version 1' or 'version 1.0'", line=1)
    version = lines[0].split()[1] if len(lines[0].split()) > 1 else ""
    if version not in {"1", "1.0"}:
        raise GridFormatError(f"unsupported scenario version {version!r}", line=1)
    scenarios = []
    for number, line in enumerate(lines[1:], start=2):
        if not line.strip():
            continue
        fields = line.split()
        if len(fields) != 9:
            raise GridFormatError(
                f"scenario row has {len(fields)} fields, expected 9", line=number
            )
        try:
            bucket, w, h, sx, sy, gx, gy = (int(f) for f in (fields[0], *fields[2:8]))
            length = float(fields[8])
        except ValueError:
            raise GridFormatError("scenario fields must be numbers", line=number) from None
        if (w, h) != (width, height):
            raise GridFormatError(
                f"scenario is for a {w}x{h} map but the map is {width}x{height}", line=number
            )
        scenarios.append(Scenario(number, bucket, (sx, sy), (gx, gy), length, version))
    return scenarios


def read_scenarios(path: str | Path, grid: Grid) -> list[Scenario]:
    """Read a ``.scen`` file for ``grid``."""
    return parse_scenarios(
        Path(path).read_text(encoding="ascii"), width=grid.width, height=grid.height
    )


def spread_over_buckets(scenarios: Iterable[Scenario], limit: int | None) -> list[Scenario]:
    """At most ``limit`` scenarios, taken evenly across the file (so every bucket appears)."""
    items = list(scenarios)
    if limit is None or limit >= len(items):
        return items
    step = len(items) / limit
    return [items[int(i * step)] for i in range(limit)]


__all__ += ["spread_over_buckets"]
