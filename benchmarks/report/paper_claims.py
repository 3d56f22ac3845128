"""The paper's statements about the planners (sections 4 and 6), as checkable claims.

Data only: each :class:`Claim` names its section, its words, the preset whose sweep
decides it, and a predicate built from :mod:`gridpilot.benchmarks.report.claims`.
"""

from __future__ import annotations

from typing import Any

from gridpilot.benchmarks.report.claims import (
    Claim,
    always,
    compare,
    crossover,
    extreme_everywhere,
    increases,
    stable,
)
from gridpilot.selector.paper import PAPER_THRESHOLD

__all__ = ["CLAIMS"]


def _at_50(x: Any) -> bool:
    return bool(x == 50)


def _above_100(x: Any) -> bool:
    return float(x) > 100


def _up_to_100(x: Any) -> bool:
    return float(x) <= 100


CLAIMS: tuple[Claim, ...] = (
    Claim(
        "4, grid size",
        "RTAA* is the fastest planner at grid size 50",
        "paper-grid-size",
        extreme_everywhere("rtaastar", "solving_time_ms", xs=_at_50),
    ),
    Claim(
        "4, grid size",
        "ARA*'s solving time is stable across grid sizes",
        "paper-grid-size",
        stable("arastar", "solving_time_ms", 2.0),
    ),
    Claim(
        "4, grid size",
        "LRTA* has the highest solving time at every size (vs ARA*, RTAA*, D* Lite, LPA*)",
        "paper-grid-size",
        extreme_everywhere("lrtastar", "solving_time_ms", worst=True, exclude=("dstar",)),
    ),
    Claim(
        "4, grid size",
        "D* Lite is faster than LPA* at every grid size",
        "paper-grid-size",
        compare("dstar_lite", "lpastar", "solving_time_ms", always),
    ),
    Claim(
        "4, grid size",
        "D* Lite gives the lowest path cost at every grid size",
        "paper-grid-size",
        extreme_everywhere("dstar_lite", "path_cost"),
    ),
    Claim(
        "4, grid size",
        "D* Lite (with LPA*) needs the least memory at every grid size",
        "paper-grid-size",
        extreme_everywhere("dstar_lite", "memory_kb", tie_rel=0.05),
    ),
    Claim(
        "4, distance",
        "ARA* is fastest below distance 140, RTAA* from 140 on",
        "paper-distance",
        crossover("arastar", "rtaastar", PAPER_THRESHOLD),
    ),
    Claim(
        "4, distance",
        "Solving time grows with the start-goal distance for every planner",
        "paper-distance",
        increases("solving_time_ms"),
    ),
    Claim(
        "4, distance",
        "Path cost grows with the start-goal distance for every planner",
        "paper-distance",
        increases("path_cost"),
    ),
    Claim(
        "4, distance",
        "D* Lite gives the lowest path cost at every distance",
        "paper-distance",
        extreme_everywhere("dstar_lite", "path_cost"),
    ),
    Claim(
        "4, distance",
        "D* Lite allocates the least memory at every distance",
        "paper-distance",
        extreme_everywhere("dstar_lite", "memory_kb"),
    ),
    Claim(
        "4, distance",
        "D* allocates the most memory at every distance",
        "paper-distance",
        extreme_everywhere("dstar", "memory_kb", worst=True),
    ),
    Claim(
        "4, density",
        "RTAA* is the fastest planner at every obstacle density",
        "paper-density",
        extreme_everywhere("rtaastar", "solving_time_ms"),
    ),
    Claim(
        "4, density",
        "Path cost grows with obstacle density for every planner",
        "paper-density",
        increases("path_cost"),
    ),
    Claim(
        "4, density",
        "D* Lite gives the lowest path cost at every density",
        "paper-density",
        extreme_everywhere("dstar_lite", "path_cost"),
    ),
    Claim(
        "4, density",
        "D* Lite allocates the least memory at every density",
        "paper-density",
        extreme_everywhere("dstar_lite", "memory_kb"),
    ),
    Claim(
        "4, density",
        "D* allocates the most memory at every density",
        "paper-density",
        extreme_everywhere("dstar", "memory_kb", worst=True),
    ),
    Claim(
        "4, walls",
        "Path cost grows as walls are added, for every planner",
        "paper-walls",
        increases("path_cost"),
    ),
    Claim(
        "4, walls",
        "LRTA* has the highest solving time with walls",
        "paper-walls",
        extreme_everywhere("lrtastar", "solving_time_ms", worst=True),
    ),
    Claim(
        "4, walls",
        "D* Lite gives the lowest path cost with walls",
        "paper-walls",
        extreme_everywhere("dstar_lite", "path_cost"),
    ),
    Claim(
        "4, walls",
        "D* allocates the most memory with walls",
        "paper-walls",
        extreme_everywhere("dstar", "memory_kb", worst=True),
    ),
    Claim(
        "4, walls",
        "LPA* allocates the least memory with walls",
        "paper-walls",
        extreme_everywhere("lpastar", "memory_kb"),
    ),
    Claim(
        "4, wall length",
        "ARA* has the lowest solving time at every wall length",
        "paper-wall-length",
        extreme_everywhere("arastar", "solving_time_ms"),
    ),
    Claim(
        "4, wall length",
        "LRTA* has the highest solving time at every wall length",
        "paper-wall-length",
        extreme_everywhere("lrtastar", "solving_time_ms", worst=True),
    ),
    Claim(
        "4, wall length",
        "Solving time grows with wall length for every planner",
        "paper-wall-length",
        increases("solving_time_ms"),
    ),
    Claim(
        "4, wall length",
        "Path cost grows with wall length for every planner",
        "paper-wall-length",
        increases("path_cost"),
    ),
    Claim(
        "4, wall length",
        "D* allocates the most memory at every wall length",
        "paper-wall-length",
        extreme_everywhere("dstar", "memory_kb", worst=True),
    ),
    Claim(
        "4, wall length",
        "D* Lite gives the lowest path cost at every wall length",
        "paper-wall-length",
        extreme_everywhere("dstar_lite", "path_cost"),
    ),
    Claim(
        "6, conclusion",
        "ARA* is faster than RTAA* on grids larger than 100",
        "paper-grid-size",
        compare("arastar", "rtaastar", "solving_time_ms", _above_100),
    ),
    Claim(
        "6, conclusion",
        "RTAA* is faster than ARA* on small grids (<= 100)",
        "paper-grid-size",
        compare("rtaastar", "arastar", "solving_time_ms", _up_to_100),
    ),
)
