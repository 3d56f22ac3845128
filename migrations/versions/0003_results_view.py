"""results_view: each result row with its instance's features and its sweep

Revision ID: 0003_results_view
Revises: 0002
Create Date: 2026-12-17

For people writing their own SQL (docs/database.md): one row per planner run, the
metric columns named with their statistic and unit, the instance's features and
the sweep's preset beside them. Plain SQL that SQLite and PostgreSQL both read.
"""

from __future__ import annotations

from collections.abc import Sequence

from alembic import op

revision: str = "0003_results_view"
down_revision: str | None = "0002"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None

VIEW = """
CREATE VIEW results_view AS
SELECT
    r.id AS result_id,
    r.sweep_id,
    s.preset,
    s.status AS sweep_status,
    r.setting,
    r.instance_id,
    i.grid_id,
    i.generator,
    i.group_key,
    r.planner,
    r.planner_version,
    r.params_hash,
    r.heuristic,
    r.status,
    r.error,
    r.repeats,
    r.solving_time_ms AS solving_time_ms_median,
    r.solving_time_ms_mean,
    r.solving_time_ms_std,
    r.solving_time_ms_min,
    r.solving_time_ms_max,
    r.memory_kb,
    r.path_cost,
    r.path_length,
    r.optimal_cost,
    r.suboptimality,
    r.expansions,
    r.generated,
    r.touched,
    r.peak_open,
    r.lookahead_iterations,
    r.replans,
    r.wall_time_s,
    i.width,
    i.height,
    i.density,
    i.sg_euclidean,
    i.sg_octile,
    i.walls,
    i.wall_length,
    i.seed,
    i.start_x,
    i.start_y,
    i.goal_x,
    i.goal_y,
    i.movement,
    r.created_at
FROM results AS r
JOIN instances AS i ON i.id = r.instance_id
JOIN sweeps AS s ON s.id = r.sweep_id
"""


def upgrade() -> None:
    op.execute(VIEW)


def downgrade() -> None:
    op.execute("DROP VIEW IF EXISTS results_view")
