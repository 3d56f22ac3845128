"""The grid model: an immutable occupancy grid, movement models and heuristics.

Cells are ``(x, y)``: x is the column, y the row, origin top-left (MovingAI's
convention); the array is indexed ``blocked[y, x]`` and ``True`` means blocked.
"""

from __future__ import annotations

import base64
import binascii
import hashlib
import math
from dataclasses import dataclass, field
from enum import StrEnum

import numpy as np
from numpy.typing import NDArray

from gridpilot.plugins.errors import GridFormatError, GridTooLargeError

__all__ = [
    "DEFAULT_MAX_CELLS",
    "SQRT2",
    "Cell",
    "Grid",
    "Heuristic",
    "Movement",
    "moves_cost",
]

SQRT2 = math.sqrt(2.0)
DEFAULT_MAX_CELLS = 16 * 1024 * 1024
Cell = tuple[int, int]


def moves_cost(straight: int, diagonal: int) -> float:
    """Cost of ``straight`` unit moves and ``diagonal`` sqrt(2) moves: the one formula."""
    return float(straight) + SQRT2 * diagonal


class Movement(StrEnum):
    """How an agent may move between cells."""

    #: 8-connected, diagonal needs both side cells free (MovingAI's rule; default).
    OCTILE = "8-connected"
    #: 8-connected, a diagonal only needs its target cell free.
    OCTILE_CORNER_CUTTING = "8-connected-corner-cutting"
    #: 4-connected, unit cost.
    FOUR = "4-connected"


class Heuristic(StrEnum):
    """Admissible distance estimates (both are exact lower bounds of move cost)."""

    OCTILE = "octile"
    EUCLIDEAN = "euclidean"

    def distance(self, a: Cell, b: Cell) -> float:
        """Estimate from ``a`` to ``b``."""
        dx, dy = abs(a[0] - b[0]), abs(a[1] - b[1])
        if self is Heuristic.OCTILE:
            return max(dx, dy) + (SQRT2 - 1.0) * min(dx, dy)
        return math.hypot(dx, dy)


def _check_cells(width: int, height: int, max_cells: int | None) -> None:
    if width <= 0 or height <= 0:
        raise GridFormatError(f"grid must have at least one cell, got {width}x{height}")
    if max_cells is not None and width * height > max_cells:
        raise GridTooLargeError(width * height, max_cells)


@dataclass(frozen=True, eq=False, slots=True)
class Grid:
    """An immutable occupancy grid.

    Parameters
    ----------
    blocked
        C-contiguous ``bool`` array of shape ``(height, width)``; ``True`` is blocked.
        The grid keeps a read-only copy, so later changes to the caller's array do
        not leak in.
    """

    blocked: NDArray[np.bool_]
    #: The content hash, computed on first use: a plan on an inline grid never needs it.
    _hash: str = field(init=False, repr=False, default="")

    def __post_init__(self) -> None:
        array = np.ascontiguousarray(self.blocked, dtype=np.bool_)
        if array.ndim != 2:
            raise GridFormatError(f"grid array must be 2-D, got {array.ndim}-D")
        if array is self.blocked:
            array = array.copy()
        array.flags.writeable = False
        object.__setattr__(self, "blocked", array)

    @classmethod
    def from_array(
        cls, array: NDArray[np.generic], *, max_cells: int | None = DEFAULT_MAX_CELLS
    ) -> Grid:
        """Build from any 2-D array; non-zero cells are blocked."""
        array = np.asarray(array)
        if array.ndim != 2:
            raise GridFormatError(f"grid array must be 2-D, got shape {array.shape}")
        _check_cells(array.shape[1], array.shape[0], max_cells)
        return cls(array.astype(np.bool_))

    @classmethod
    def empty(cls, width: int, height: int) -> Grid:
        """A grid with every cell free."""
        _check_cells(width, height, None)
        return cls(np.zeros((height, width), dtype=np.bool_))

    @property
    def width(self) -> int:
        return int(self.blocked.shape[1])

    @property
    def height(self) -> int:
        return int(self.blocked.shape[0])

    @property
    def cells(self) -> int:
        return int(self.blocked.size)

    @property
    def density(self) -> float:
        """Fraction of blocked cells."""
        return float(self.blocked.mean())

    @property
    def content_hash(self) -> str:
        """SHA-256 over the size and the bit-packed cells: same content, same hash."""
        if not self._hash:
            array = self.blocked
            h = hashlib.sha256(f"{array.shape[1]}x{array.shape[0]}:".encode())
            h.update(np.packbits(array, axis=None).tobytes())
            object.__setattr__(self, "_hash", h.hexdigest())
        return self._hash

    def in_bounds(self, cell: Cell) -> bool:
        return 0 <= cell[0] < self.width and 0 <= cell[1] < self.height

    def is_free(self, cell: Cell) -> bool:
        """``True`` when the cell is inside the grid and not blocked."""
        return self.in_bounds(cell) and not bool(self.blocked[cell[1], cell[0]])

    def nearest_free(self, cell: Cell) -> Cell | None:
        """The free cell closest to ``cell`` (Euclidean; ties: lowest y, then x), if any."""
        ys, xs = np.nonzero(~self.blocked)
        if xs.size == 0:
            return None
        i = int(np.argmin((xs - cell[0]) ** 2 + (ys - cell[1]) ** 2))
        return int(xs[i]), int(ys[i])

    def with_cells(self, changes: dict[Cell, bool]) -> Grid:
        """A new grid with the given cells set to blocked (``True``) or free."""
        array = self.blocked.copy()
        for (x, y), value in changes.items():
            array[y, x] = value
        return Grid(array)

    def to_bits(self) -> str:
        """Bit-packed base64, row-major, most significant bit first, 1 = blocked."""
        return base64.b64encode(np.packbits(self.blocked, axis=None).tobytes()).decode("ascii")

    @classmethod
    def from_bits(
        cls, width: int, height: int, bits: str, *, max_cells: int | None = DEFAULT_MAX_CELLS
    ) -> Grid:
        """Inverse of :meth:`to_bits`."""
        _check_cells(width, height, max_cells)
        try:
            raw = base64.b64decode(bits, validate=True)
        except (binascii.Error, ValueError) as exc:
            raise GridFormatError(f"bits is not valid base64: {exc}") from None
        expected = (width * height + 7) // 8
        if len(raw) != expected:
            raise GridFormatError(
                f"bits holds {len(raw)} bytes but a {width}x{height} grid needs {expected}"
            )
        flat = np.unpackbits(np.frombuffer(raw, dtype=np.uint8), count=width * height)
        return cls(flat.reshape(height, width).astype(np.bool_))

    def to_rows(self) -> list[str]:
        """Text rows: ``.`` free, ``#`` blocked."""
        table = np.array([ord("."), ord("#")], dtype=np.uint8)
        chars = table[self.blocked.astype(np.uint8)]
        return [row.tobytes().decode("ascii") for row in chars]

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Grid) and other.content_hash == self.content_hash

    def __hash__(self) -> int:
        return hash(self.content_hash)

    def __repr__(self) -> str:
        size, short = f"{self.width}x{self.height}", self.content_hash[:12]
        return f"Grid({size}, density={self.density:.3f}, hash={short})"
