"""Paths seen from the command line: ``--render ascii`` prints the map with the paths,
start and goal marked; ``--render FILE.png`` writes an image with a legend.

``gridpilot plan`` calls :func:`emit` with one path per planner; any other command
that has a grid, endpoints and paths (``gridpilot navigate``'s trajectory) can call
it the same way after :func:`add_render_option`.
"""

from __future__ import annotations

import argparse
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from gridpilot.plugins.errors import InputError
from gridpilot.plugins.grid import Cell, Grid

__all__ = ["add_render_option", "ascii_map", "emit", "png_map"]

#: Larger maps are cropped to the paths' bounding box plus ``margin`` cells.
CROP_WIDTH, CROP_HEIGHT = 100, 60
#: Symbols of the first paths; a cell on several paths shows ``+``.
SYMBOLS = "*o%x=~"
#: Tableau 10, as on the web page.
COLOURS = ("#4e79a7", "#f28e2b", "#e15759", "#76b7b2", "#59a14f", "#edc948", "#b07aa1",
           "#ff9da7", "#9c755f", "#bab0ac")  # fmt: skip


def add_render_option(parser: argparse.ArgumentParser) -> None:
    """Add ``--render ascii|FILE.png`` to a command."""
    parser.add_argument(
        "--render",
        metavar="ascii|FILE.png",
        default=None,
        help="print the map with the path(s) (ascii), or write an image with a legend (.png)",
    )


def _cells(path: ArrayLike) -> np.ndarray:
    cells = np.asarray(path, dtype=np.int64)
    return cells.reshape(-1, 2)


def _window(
    grid: Grid, paths: Sequence[np.ndarray], marks: Sequence[Cell], margin: int
) -> tuple[int, int, int, int]:
    if grid.width <= CROP_WIDTH and grid.height <= CROP_HEIGHT:
        return 0, 0, grid.width, grid.height
    points = np.concatenate([*paths, np.asarray(marks, dtype=np.int64).reshape(-1, 2)])
    x0, y0 = points.min(axis=0) - margin
    x1, y1 = points.max(axis=0) + margin + 1
    return max(int(x0), 0), max(int(y0), 0), min(int(x1), grid.width), min(int(y1), grid.height)


def ascii_map(
    grid: Grid,
    paths: Mapping[str, ArrayLike],
    start: Cell,
    goal: Cell,
    *,
    margin: int = 3,
) -> str:
    """The map as text, with the paths and endpoints marked and a legend line.

    Parameters
    ----------
    grid
        The map.
    paths
        Name -> ``(k, 2)`` cells ``(x, y)``, start first (empty: no path).
    start, goal
        Marked ``S`` and ``G``.
    margin
        Cells kept around the paths when the map is cropped.

    Returns
    -------
    str
        ``#`` blocked, ``.`` free, each path in its symbol (``+`` where paths share a
        cell), then the legend. Maps larger than ``CROP_WIDTH x CROP_HEIGHT`` are
        cropped to the paths and endpoints plus ``margin``, under a header line that
        names the window.
    """
    cells = {name: _cells(p) for name, p in paths.items()}
    x0, y0, x1, y1 = _window(grid, list(cells.values()), [start, goal], margin)
    canvas = np.where(grid.blocked[y0:y1, x0:x1], "#", ".").astype("<U1")
    for i, path in enumerate(cells.values()):
        symbol = SYMBOLS[i % len(SYMBOLS)]
        inside = (path[:, 0] >= x0) & (path[:, 0] < x1) & (path[:, 1] >= y0) & (path[:, 1] < y1)
        for x, y in path[inside]:
            here = canvas[y - y0, x - x0]
            canvas[y - y0, x - x0] = symbol if here in ".#" or here == symbol else "+"
    for (x, y), mark in ((start, "S"), (goal, "G")):
        if x0 <= x < x1 and y0 <= y < y1:
            canvas[y - y0, x - x0] = mark
    lines = ["".join(row) for row in canvas]
    if (x0, y0, x1, y1) != (0, 0, grid.width, grid.height):
        lines.insert(
            0, f"(x {x0}..{x1 - 1}, y {y0}..{y1 - 1} of the {grid.width}x{grid.height} map)"
        )
    legend = [f"S start {start}", f"G goal {goal}"]
    for i, (name, path) in enumerate(cells.items()):
        legend.append(f"{SYMBOLS[i % len(SYMBOLS)]} {name} ({len(path)} cells)")
    if len(cells) > 1:
        legend.append("+ on several paths")
    lines.append("  ".join(legend))
    return "\n".join(lines)


def png_map(
    grid: Grid,
    paths: Mapping[str, ArrayLike],
    start: Cell,
    goal: Cell,
    out: Path,
    *,
    title: str | None = None,
) -> Path:
    """Write the whole map with every path in its colour, the endpoints and a legend.

    Parameters
    ----------
    grid, paths, start, goal
        As for :func:`ascii_map`.
    out
        The PNG file to write.
    title
        Optional title above the map.

    Returns
    -------
    Path
        ``out``.
    """
    from matplotlib.figure import Figure  # no pyplot: no GUI backend, no global state

    aspect = grid.height / grid.width
    fig = Figure(figsize=(8, max(3.0, min(8 * aspect, 14))), dpi=110)
    ax = fig.add_subplot()
    ax.imshow(grid.blocked, cmap="Greys", vmin=0, vmax=1.4, interpolation="nearest")
    width = max(0.8, min(2.5, 400 / max(grid.width, grid.height)))
    for i, (name, path) in enumerate(paths.items()):
        cells = _cells(path)
        label = f"{name} ({len(cells)} cells)" if len(cells) else f"{name} (no path)"
        ax.plot(cells[:, 0], cells[:, 1], color=COLOURS[i % len(COLOURS)], lw=width, label=label)
    ax.plot(*start, "o", color="#2f9e44", ms=7, mec="white", label=f"start {start}")
    ax.plot(*goal, "s", color="#c92a2a", ms=7, mec="white", label=f"goal {goal}")
    ax.set_xlim(-0.5, grid.width - 0.5)
    ax.set_ylim(grid.height - 0.5, -0.5)
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    if title:
        ax.set_title(title)
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1), fontsize=8, frameon=False)
    fig.tight_layout()
    fig.savefig(out, bbox_inches="tight")
    return out


def emit(
    target: str | None,
    grid: Grid,
    paths: Mapping[str, ArrayLike],
    start: Cell,
    goal: Cell,
    *,
    title: str | None = None,
) -> None:
    """Do what ``--render`` asked: nothing (``None``), print ``ascii``, or write a PNG.

    Parameters
    ----------
    target
        ``None``, ``"ascii"`` or a file name ending in ``.png``.
    grid, paths, start, goal
        As for :func:`ascii_map`.
    title
        Title of the image.

    Raises
    ------
    InputError
        For another file type, or a folder that does not exist.
    """
    if target is None:
        return
    if target == "ascii":
        print(ascii_map(grid, paths, start, goal))
        return
    out = Path(target)
    if out.suffix.lower() != ".png":
        raise InputError(f"--render takes 'ascii' or a file name ending in .png, got {target!r}")
    if not out.parent.is_dir():
        raise InputError(f"--render: folder {str(out.parent)!r} does not exist")
    png_map(grid, paths, start, goal, out, title=title)
    print(f"wrote {out}")
