"""Replanning benchmark for the incremental planners: ``python -m gridpilot.benchmarks.replan``.

The claim under test (the replan target): after a local change (a few cells near the
path) a replan costs at least 10x fewer expansions than planning from scratch, on
256x256 and 512x512 maps.

For every installed planner that declares a session kind (its capabilities, read
through the registry), on seeded random 256x256 and 512x512 grids (density 0.25) and on
MovingAI maps of those sizes (long ``.scen`` scenarios as start and goal), for
several problems per grid and several seeded change *sites* per placement:

1. open a session and plan (the initial search);
2. block a few cells at the site: ``across`` the path (the path cell and the cells
   beside it, perpendicular to travel: the path is cut, a detour is forced) or
   ``beside`` it (up to three free cells next to the path, none the path uses or
   whose blocking forbids one of its diagonal moves: the old path stays legal, so
   the optimum is unchanged, but the planner must prove that);
3. replan in the session, then plan from scratch with the same planner (and A*, for
   reference) on the changed grid; both costs are checked against each other and
   against an independent oracle (:mod:`gridpilot.benchmarks.oracle`, scipy csgraph).

Placements are named by what they are for each planner. The search *root* is the
goal for D* and D* Lite (backward searches) and the start for LPA*; the search
*target* is the other end. "Near robot" (D*, D* Lite) and "near goal" (LPA*) are
near the target, "near goal" (D*, D* Lite) and "near start" (LPA*) near the root.
For planners whose start may move there is also ``move+sense``: the robot advances
along the path and the cells 5 steps ahead of it are changed, the use D* Lite was
made for.

The floor. A change alters the true root distance ``d`` of some cells. An
incremental search that maintains ``g`` toward the root (LPA*, D* Lite) must expand
every such cell whose key lies below the target's new key, that is every cell ``s``
other than the target with ``d_old(s) != d_new(s)`` and ``min(d_old(s), d_new(s)) +
h(target, s) <= C_new`` (``C_new`` the new optimal cost), except a cell whose
distance rose past that key and which the previous search never settled (it holds
no stale ``g`` to undo; this matters after a start move). When the optimum rose,
the cells with an unchanged distance whose new key is below ``C_new`` but whose old
key was above ``C_old`` (never reached before: the *band*) must be expanded too.
Those are the *relevant* cells, counted with distance maps from the oracle;
``scratch / relevant`` caps the expansion ratio any such planner can reach at that
site: where the cap is below 10x, the 10x target is out of reach for this family of
algorithms. LPA* and D* Lite expand a settled cell whose distance rose twice (``g :=
inf``, then ``d_new``) when its new key stays below ``C_new``: the *2-pass* floor
adds those. D* keeps the same distances as ``h`` but need not correct every one
(the table shows how often it stays above the floor).

Modules: :mod:`~gridpilot.benchmarks.replan.cases` (grids, problems, sites, the changed
cells), :mod:`~gridpilot.benchmarks.replan.floor` (distance maps and the floor),
:mod:`~gridpilot.benchmarks.replan.sites` (one measured site),
:mod:`~gridpilot.benchmarks.replan.summary` (medians, targets, the verdict) and
:mod:`~gridpilot.benchmarks.replan.cli` (the command).
"""

from __future__ import annotations

from gridpilot.benchmarks.replan.cases import (
    ACROSS,
    BESIDE,
    DEFAULT_MAPS,
    EXTRA_MAPS,
    MID,
    MOVE_SENSE,
    NEAR_ROOT,
    NEAR_TARGET,
    WINDOWS,
    GridCase,
    SiteSpec,
    change_cells,
    grid_cases,
    incremental_planners,
    placement_label,
    sample_sites,
)
from gridpilot.benchmarks.replan.cli import main
from gridpilot.benchmarks.replan.floor import (
    DistanceMaps,
    band_cells,
    heuristic_map,
    reexpanded_cells,
    relevant_cells,
    settled_cells,
)
from gridpilot.benchmarks.replan.sites import CUT_OFF, NO_CELLS, SiteResult, Skip, run_site
from gridpilot.benchmarks.replan.summary import (
    TARGET_RATIO,
    Summary,
    TargetLine,
    summarise,
    summary_rows,
    target_lines,
    verdict,
)

__all__ = [
    "ACROSS",
    "BESIDE",
    "CUT_OFF",
    "DEFAULT_MAPS",
    "EXTRA_MAPS",
    "MID",
    "MOVE_SENSE",
    "NEAR_ROOT",
    "NEAR_TARGET",
    "NO_CELLS",
    "TARGET_RATIO",
    "WINDOWS",
    "DistanceMaps",
    "GridCase",
    "SiteResult",
    "SiteSpec",
    "Skip",
    "Summary",
    "TargetLine",
    "band_cells",
    "change_cells",
    "grid_cases",
    "heuristic_map",
    "incremental_planners",
    "main",
    "placement_label",
    "reexpanded_cells",
    "relevant_cells",
    "run_site",
    "sample_sites",
    "settled_cells",
    "summarise",
    "summary_rows",
    "target_lines",
    "verdict",
]
