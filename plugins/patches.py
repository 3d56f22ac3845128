"""Map patches: a rectangle of cells pasted onto a grid, every cell replacing the map's.

This is the one code path for changing a map by patches: the version-2 scenario
replay (:mod:`gridpilot.plugins.scen2`) and the service's ``POST
/v1/maps/{id}/patches`` both call :func:`apply_patches`. Grids are immutable, so a
patch yields a new grid, and the cells whose state actually changed come back as
:class:`~gridpilot.plugins.contract.CellChange` values, ready for a planner session.

Patch rows use the MovingAI alphabet (``.``, ``G``, ``S`` passable; ``@``, ``O``,
``T``, ``W`` blocked) and also ``#``, the text-rows blocked character.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from gridpilot.plugins.contract import CellChange
from gridpilot.plugins.errors import GridFormatError, PatchOutOfBoundsError
from gridpilot.plugins.formats import MOVINGAI_BLOCKED, MOVINGAI_PASSABLE, _rows_to_array
from gridpilot.plugins.grid import Grid

__all__ = ["PATCH_BLOCKED", "PATCH_FREE", "Patch", "Patched", "apply_patches", "parse_patch_rows"]

PATCH_FREE = MOVINGAI_PASSABLE
PATCH_BLOCKED = MOVINGAI_BLOCKED | frozenset("#")


def parse_patch_rows(
    rows: Sequence[str], *, first_line: int = 1, width: int | None = None
) -> NDArray[np.bool_]:
    """The ``(h, w)`` blocked array of patch rows; errors name the line and column."""
    rows = [r.rstrip("\r") for r in rows]
    if not rows:
        raise GridFormatError("a patch needs at least one row", line=first_line)
    array = _rows_to_array(
        rows, PATCH_FREE, PATCH_BLOCKED, first_line=first_line, width=width, max_cells=None
    )
    array.flags.writeable = False
    return array


@dataclass(frozen=True, slots=True)
class Patch:
    """Cells ``blocked`` (shape ``(h, w)``) pasted with their top-left corner at ``(x, y)``."""

    x: int
    y: int
    blocked: NDArray[np.bool_]

    @property
    def size(self) -> tuple[int, int]:
        """``(width, height)`` of the patch."""
        return int(self.blocked.shape[1]), int(self.blocked.shape[0])


@dataclass(frozen=True, slots=True)
class Patched:
    """The grid after the patches, and the cells that changed, in row-major order.

    ``cells`` is a ``(k, 2)`` array of ``(x, y)`` and ``blocked`` their new states;
    :attr:`changes` builds the :class:`CellChange` values only when asked (a whole
    map pasted at once changes tens of thousands of cells).
    """

    grid: Grid
    cells: NDArray[np.int64]
    blocked: NDArray[np.bool_]

    @property
    def changes(self) -> tuple[CellChange, ...]:
        return tuple(
            CellChange((int(x), int(y)), bool(b))
            for (x, y), b in zip(self.cells.tolist(), self.blocked.tolist(), strict=True)
        )

    def to_json(self) -> list[list[int | bool]]:
        """``[[x, y, blocked], ...]``."""
        return [
            [x, y, b] for (x, y), b in zip(self.cells.tolist(), self.blocked.tolist(), strict=True)
        ]


def apply_patches(grid: Grid, patches: Sequence[Patch]) -> Patched:
    """Paste ``patches`` in order onto ``grid``.

    Raises :class:`PatchOutOfBoundsError` before anything is applied when a patch
    does not fit. A cell that two patches flip back and forth is not a change.
    """
    for patch in patches:
        w, h = patch.size
        if not (0 <= patch.x <= grid.width - w and 0 <= patch.y <= grid.height - h):
            raise PatchOutOfBoundsError((patch.x, patch.y), (w, h), grid.width, grid.height)
    array = grid.blocked.copy()
    for patch in patches:
        w, h = patch.size
        array[patch.y : patch.y + h, patch.x : patch.x + w] = patch.blocked
    ys, xs = np.nonzero(array != grid.blocked)
    cells = np.stack([xs, ys], axis=1).astype(np.int64)
    if len(xs) == 0:
        return Patched(grid, cells, np.zeros(0, dtype=np.bool_))
    return Patched(Grid(array), cells, array[ys, xs])
