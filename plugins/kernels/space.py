"""The padded flat grid every kernel searches, its neighbour table and heuristics.

A ``W x H`` grid becomes a flat ``uint8`` array of ``(W + 2) * (H + 2)`` cells with a
blocked border, so a neighbour is ``p + offset`` with no bounds check. Cell
``(x, y)`` has index ``(y + 1) * wp + x + 1`` where ``wp = W + 2``.

Neighbour ``k`` of ``p`` is legal when ``free[p + offsets[k]]``,
``free[p + side_a[k]]`` and ``free[p + side_b[k]]`` all hold. For a diagonal without
corner cutting the two side offsets are the straight moves it passes between;
otherwise they are 0 (``p`` itself, always free). The graph is symmetric, so the
same table serves forward and backward searches.

Kernels that want each cell read once specialise on the movement model instead:
:func:`movement_mode` names the standard table a space uses (``MODE_FOUR``,
``MODE_OCTILE``, ``MODE_CUTTING``) and :data:`STEP_DX`, :data:`STEP_DY`,
:data:`STRAIGHT_SIDES` describe its directions, so a kernel can keep the four
straight neighbours' freeness as bits and test a diagonal's sides from them.

Padding a grid costs O(cells) (about a millisecond at 512 x 512), far more than a
short query's search. :meth:`SearchSpace.shared` therefore takes the padded grid
and neighbour table from a small cache keyed by the grid's content hash (a small
grid's cells themselves) and the movement model (bounded, thread-safe;
:func:`layout_cache_info`), so the queries of one map pad it once. A shared space
is read-only by contract: sessions, which change cells, build their own with
:meth:`SearchSpace.from_problem`.
"""

from __future__ import annotations

import math
import threading
from collections import OrderedDict
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numba import njit
from numpy.typing import NDArray

from gridpilot.plugins.contract import Problem
from gridpilot.plugins.grid import Cell, Heuristic, Movement
from gridpilot.plugins.kernels import workspace

__all__ = [
    "COST_EPS",
    "H_EUCLIDEAN",
    "H_OCTILE",
    "H_ZERO",
    "MODE_CUTTING",
    "MODE_FOUR",
    "MODE_OCTILE",
    "STEP_DX",
    "STEP_DY",
    "STRAIGHT_SIDES",
    "SearchSpace",
    "costs_differ",
    "count_path",
    "endpoint_cells",
    "fill_path",
    "heuristic",
    "heuristic_xy",
    "layout_cache_info",
    "movement_mode",
    "neighbour_table",
    "usable_endpoints",
]

H_ZERO, H_OCTILE, H_EUCLIDEAN = 0, 1, 2
_H_KIND = {Heuristic.OCTILE: H_OCTILE, Heuristic.EUCLIDEAN: H_EUCLIDEAN}
SQRT2 = math.sqrt(2.0)
#: Tolerance for comparing path costs. A path cost is ``a + b * sqrt(2)`` (a straight
#: and b diagonal moves); two different such sums differ by at least about
#: ``1 / (3 * b)`` (sqrt(2) is badly approximable), over 1e-7 for any path a 4-million
#: cell grid holds, while the same sum added up in another order differs only by
#: rounding, far below it on grids of that size. Comparing costs within ``COST_EPS``
#: therefore decides as exact arithmetic would: equal costs reached along different
#: routes do not start waves of ulp-sized "changes" through the incremental searches.
COST_EPS = 1e-7
MODE_FOUR, MODE_OCTILE, MODE_CUTTING = 0, 1, 2
_MODE_OF = {Movement.FOUR: MODE_FOUR, Movement.OCTILE: MODE_OCTILE,
            Movement.OCTILE_CORNER_CUTTING: MODE_CUTTING}  # fmt: skip
# Direction k of neighbour_table's order: E, W, S, N, then SE, NE, SW, NW.
STEP_DX = np.array([1, -1, 0, 0, 1, 1, -1, -1], dtype=np.int64)
STEP_DY = np.array([0, 0, 1, -1, 1, -1, 1, -1], dtype=np.int64)
#: Straight neighbours (bit k for direction k < 4) a diagonal passes between.
STRAIGHT_SIDES = np.array([0, 0, 0, 0, 0b0101, 0b1001, 0b0110, 0b1010], dtype=np.int64)


@njit(cache=True, nogil=True, inline="always")
def heuristic_xy(dx: int, dy: int, kind: int) -> float:
    """Distance estimate for a coordinate difference ``(dx, dy)`` (either sign).

    Kernels that know a neighbour's coordinates call this directly, saving the
    integer divisions of :func:`heuristic`; both give the same bits.
    """
    if kind == 0:
        return 0.0
    ax = float(abs(dx))
    ay = float(abs(dy))
    if kind == 1:
        if ax > ay:
            return ax + (SQRT2 - 1.0) * ay
        return ay + (SQRT2 - 1.0) * ax
    return math.sqrt(ax * ax + ay * ay)


@njit(cache=True, nogil=True, inline="always")
def heuristic(p: int, q: int, wp: int, kind: int) -> float:
    """Distance estimate between flat indices ``p`` and ``q``."""
    return heuristic_xy(p % wp - q % wp, p // wp - q // wp, kind)


@njit(cache=True, nogil=True, inline="always")
def costs_differ(a: float, b: float) -> bool:
    """``a`` and ``b`` are different path costs: not equal within :data:`COST_EPS`.

    ``inf`` equals ``inf`` (``abs(inf - inf)`` is nan, and nan compares false) and
    differs from every finite cost.
    """
    return abs(a - b) > COST_EPS


@njit(cache=True, nogil=True)
def count_path(parent: NDArray[np.int32], goal: int) -> int:
    """Cells on the parent chain from ``goal`` back to the root (``parent == -1``)."""
    n = 0
    p = goal
    while p >= 0:
        n += 1
        p = parent[p]
    return n


@njit(cache=True, nogil=True)
def _path_array(parent: NDArray[np.int32], goal: int, wp: int) -> NDArray[np.int64]:
    # One compiled call for SearchSpace.path (counting and filling were two).
    out = np.empty((count_path(parent, goal), 2), dtype=np.int64)
    fill_path(parent, goal, wp, out)
    return out


@njit(cache=True, nogil=True)
def _unflatten(flat: NDArray[np.int64], wp: int, out: NDArray[np.int64]) -> None:
    for i in range(flat.shape[0]):
        y = flat[i] // wp
        out[i, 0] = flat[i] - y * wp - 1
        out[i, 1] = y - 1


@njit(cache=True, nogil=True)
def fill_path(parent: NDArray[np.int32], goal: int, wp: int, out: NDArray[np.int64]) -> None:
    """Write the chain ending at ``goal`` into ``out`` as ``(x, y)``, root first."""
    p = goal
    i = out.shape[0] - 1
    while p >= 0:
        out[i, 0] = p % wp - 1
        out[i, 1] = p // wp - 1
        i -= 1
        p = parent[p]


def endpoint_cells(problems: Sequence[Problem]) -> NDArray[np.int64]:
    """``(count, 4)``: start x, y and goal x, y of each problem."""
    flat = [c for p in problems for c in (p.start[0], p.start[1], p.goal[0], p.goal[1])]
    return np.array(flat, dtype=np.int64).reshape(-1, 4)


def usable_endpoints(blocked: NDArray[np.bool_], cells: NDArray[np.int64]) -> NDArray[np.bool_]:
    """Whether both endpoints of each row of :func:`endpoint_cells` are in bounds and
    free: :meth:`Problem.check` for many queries of one grid at once (a row that
    fails it gets its typed error from ``Problem.check`` itself)."""
    h, w = blocked.shape
    xs, ys = cells[:, 0::2], cells[:, 1::2]
    inside = ((xs >= 0) & (xs < w) & (ys >= 0) & (ys < h)).all(axis=1)
    free = ~blocked[np.clip(ys, 0, h - 1), np.clip(xs, 0, w - 1)].any(axis=1)
    usable: NDArray[np.bool_] = inside & free
    return usable


def neighbour_table(
    wp: int, movement: Movement
) -> tuple[NDArray[np.int64], NDArray[np.float64], NDArray[np.int64], NDArray[np.int64]]:
    """``(offsets, costs, side_a, side_b)`` for padded width ``wp``: E, W, S, N, then
    (unless 4-connected) SE, NE, SW, NW."""
    straight = [(1, 0), (-1, 0), (0, 1), (0, -1)]
    diagonal = [(1, 1), (1, -1), (-1, 1), (-1, -1)]
    offsets: list[int] = []
    costs: list[float] = []
    side_a: list[int] = []
    side_b: list[int] = []
    for dx, dy in straight:
        offsets.append(dy * wp + dx)
        costs.append(1.0)
        side_a.append(0)
        side_b.append(0)
    if movement is not Movement.FOUR:
        cut = movement is Movement.OCTILE_CORNER_CUTTING
        for dx, dy in diagonal:
            offsets.append(dy * wp + dx)
            costs.append(SQRT2)
            side_a.append(0 if cut else dx)
            side_b.append(0 if cut else dy * wp)
    return (
        np.array(offsets, dtype=np.int64),
        np.array(costs, dtype=np.float64),
        np.array(side_a, dtype=np.int64),
        np.array(side_b, dtype=np.int64),
    )


@dataclass(frozen=True, slots=True, eq=False)
class SearchSpace:
    """A problem laid out for the kernels (see the module docstring)."""

    free: NDArray[np.uint8]
    width: int
    height: int
    wp: int
    offsets: NDArray[np.int64]
    costs: NDArray[np.float64]
    side_a: NDArray[np.int64]
    side_b: NDArray[np.int64]
    start: int
    goal: int
    hkind: int
    #: The padded grid and table come from the layout cache (:meth:`shared`): never
    #: change them (:meth:`set_blocked` refuses).
    is_shared: bool = False
    #: Where the padded grid and table came from (for :func:`movement_mode`'s fast path).
    layout: _Layout | None = None

    @classmethod
    def from_problem(cls, problem: Problem) -> SearchSpace:
        """Pad the grid and build the neighbour table; allocations count to the caller.

        The space is the caller's own (a session may change its cells).
        """
        return cls._of(_Layout.build(problem), problem, shared=False)

    @classmethod
    def shared(cls, problem: Problem) -> SearchSpace:
        """The problem's space on the padded grid of the layout cache (module docstring).

        The first query of a grid and movement model pads it; later ones reuse it.
        """
        key = _layout_key(problem)
        layout = _LAYOUTS.get(key)
        if layout is None:
            layout = _LAYOUTS.put(key, _Layout.build(problem))
        return cls._of(layout, problem, shared=True)

    @classmethod
    def for_plan(cls, problem: Problem) -> SearchSpace:
        """:meth:`shared`, or inside :func:`~gridpilot.plugins.kernels.workspace.fresh`
        (the harness's memory run) a new one, so tracemalloc sees the padded grid."""
        return cls.shared(problem) if workspace.reusing() else cls.from_problem(problem)

    @classmethod
    def _of(cls, layout: _Layout, problem: Problem, *, shared: bool) -> SearchSpace:
        wp = layout.wp
        return cls(
            free=layout.free,
            width=layout.width,
            height=layout.height,
            wp=wp,
            offsets=layout.offsets,
            costs=layout.costs,
            side_a=layout.side_a,
            side_b=layout.side_b,
            start=(problem.start[1] + 1) * wp + problem.start[0] + 1,
            goal=(problem.goal[1] + 1) * wp + problem.goal[0] + 1,
            hkind=_H_KIND[problem.heuristic],
            is_shared=shared,
            layout=layout,
        )

    @staticmethod
    def _index(cell: Cell, wp: int) -> int:
        return (cell[1] + 1) * wp + cell[0] + 1

    @property
    def size(self) -> int:
        """Number of flat (padded) cells."""
        return int(self.free.shape[0])

    def index(self, cell: Cell) -> int:
        return self._index(cell, self.wp)

    def cell(self, p: int) -> Cell:
        return (p % self.wp - 1, p // self.wp - 1)

    def path(self, parent: NDArray[np.int32], goal: int) -> NDArray[np.int64]:
        """The ``(k, 2)`` path along ``parent`` from its root to ``goal``."""
        return _path_array(parent, goal, self.wp)

    def cells(self, flat: NDArray[np.int64]) -> NDArray[np.int64]:
        """The ``(k, 2)`` array of ``(x, y)`` cells of padded flat indices ``flat``."""
        out = np.empty((len(flat), 2), dtype=np.int64)
        _unflatten(flat, self.wp, out)  # one compiled loop: six numpy passes took ~12 us
        return out

    def table(
        self,
    ) -> tuple[NDArray[np.int64], NDArray[np.float64], NDArray[np.int64], NDArray[np.int64]]:
        """The neighbour table ``(offsets, costs, side_a, side_b)``."""
        return self.offsets, self.costs, self.side_a, self.side_b

    def set_blocked(self, cell: Cell, blocked: bool) -> None:
        """Change one cell in place (sessions only: the space is theirs alone)."""
        if self.is_shared:
            raise ValueError(
                "a shared search space (SearchSpace.shared) is read-only; a session that "
                "changes cells needs its own (SearchSpace.from_problem)"
            )
        self.free[self.index(cell)] = 0 if blocked else 1

    @property
    def nbytes(self) -> int:
        """Bytes of the padded grid and the neighbour table (the memory accounting's share)."""
        return int(
            self.free.nbytes + self.offsets.nbytes + self.costs.nbytes
            + self.side_a.nbytes + self.side_b.nbytes
        )  # fmt: skip


#: Grids up to this many cells are keyed in the layout cache by their cells
#: themselves: a few hundred bytes hash faster than SHA-256 is set up.
_KEYED_BY_CELLS = 4096


def _layout_key(problem: Problem) -> tuple[object, ...]:
    grid = problem.grid
    if grid.cells <= _KEYED_BY_CELLS:
        return (grid.width, grid.blocked.tobytes(), problem.movement)
    return (grid.content_hash, problem.movement)


@dataclass(frozen=True, slots=True, eq=False)
class _Layout:
    """The per-grid part of a space: padded cells, neighbour table, movement mode."""

    free: NDArray[np.uint8]
    width: int
    height: int
    wp: int
    offsets: NDArray[np.int64]
    costs: NDArray[np.float64]
    side_a: NDArray[np.int64]
    side_b: NDArray[np.int64]
    mode: int  #: the movement model's MODE_* (its table is the standard one)

    @classmethod
    def build(cls, problem: Problem) -> _Layout:
        grid = problem.grid
        wp = grid.width + 2
        padded = np.zeros((grid.height + 2, wp), dtype=np.uint8)
        padded[1:-1, 1:-1] = ~grid.blocked
        offsets, costs, side_a, side_b = neighbour_table(wp, problem.movement)
        return cls(padded.reshape(-1), grid.width, grid.height, wp,
                   offsets, costs, side_a, side_b, _MODE_OF[problem.movement])  # fmt: skip


class _LayoutCache:
    """Least recently used layouts, at most ``max_layouts`` and ``max_bytes`` of cells."""

    def __init__(self, max_layouts: int, max_bytes: int) -> None:
        self.max_layouts = max_layouts
        self.max_bytes = max_bytes
        self._items: OrderedDict[tuple[object, ...], _Layout] = OrderedDict()
        self._lock = threading.Lock()
        self.hits = self.misses = 0

    def get(self, key: tuple[object, ...]) -> _Layout | None:
        with self._lock:
            layout = self._items.get(key)
            if layout is None:
                self.misses += 1
                return None
            self._items.move_to_end(key)
            self.hits += 1
            return layout

    def put(self, key: tuple[object, ...], layout: _Layout) -> _Layout:
        """Keep ``layout`` (or the one another thread put first); returns the one kept."""
        with self._lock:
            kept = self._items.setdefault(key, layout)
            self._items.move_to_end(key)
            while len(self._items) > 1 and (
                len(self._items) > self.max_layouts or self._bytes() > self.max_bytes
            ):
                self._items.popitem(last=False)
            return kept

    def _bytes(self) -> int:
        return sum(int(v.free.nbytes) for v in self._items.values())

    def clear(self) -> None:
        with self._lock:
            self._items.clear()
            self.hits = self.misses = 0


#: A service plans on a few stored maps: 16 layouts, 256 MiB of padded cells at most
#: (the largest grid accepted, 4 Mi cells, pads to about 4 MiB).
_LAYOUTS = _LayoutCache(max_layouts=16, max_bytes=256 * 1024 * 1024)


def layout_cache_info() -> dict[str, int]:
    """Layouts held, their bytes, hits and misses (for tests and diagnostics)."""
    with _LAYOUTS._lock:
        return {
            "layouts": len(_LAYOUTS._items),
            "bytes": _LAYOUTS._bytes(),
            "hits": _LAYOUTS.hits,
            "misses": _LAYOUTS.misses,
        }


def movement_mode(space: SearchSpace) -> int:
    """``MODE_FOUR``, ``MODE_OCTILE`` or ``MODE_CUTTING``: the standard table ``space`` uses.

    Raises
    ------
    ValueError
        The space's neighbour table is not one :func:`neighbour_table` builds (a
        kernel specialised on the standard order would search the wrong graph).
    """
    lay = space.layout
    if (  # the table it was built with: known, no comparison
        lay is not None
        and space.offsets is lay.offsets
        and space.costs is lay.costs
        and space.side_a is lay.side_a
        and space.side_b is lay.side_b
    ):
        return lay.mode
    for movement, mode in ((Movement.FOUR, MODE_FOUR), (Movement.OCTILE, MODE_OCTILE),
                           (Movement.OCTILE_CORNER_CUTTING, MODE_CUTTING)):  # fmt: skip
        table = neighbour_table(space.wp, movement)
        if all(np.array_equal(a, b) for a, b in zip(table, space.table(), strict=True)):
            return mode
    raise ValueError("the kernel needs the standard neighbour table of a movement model")
