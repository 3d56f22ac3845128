"""benchmarks: instances, sweeps, results, calibrations

Revision ID: 0002
Revises: 0001
Create Date: 2026-12-13
"""

from __future__ import annotations

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = "0002"
down_revision: str | None = "0001"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None


def upgrade() -> None:
    op.create_table(
        "instances",
        sa.Column("id", sa.String(length=32), nullable=False),
        sa.Column("grid_id", sa.String(length=64), nullable=False),
        sa.Column("generator", sa.String(length=32), nullable=False),
        sa.Column("params", sa.JSON(), nullable=False),
        sa.Column("seed", sa.BigInteger(), nullable=True),
        sa.Column("start_x", sa.Integer(), nullable=False),
        sa.Column("start_y", sa.Integer(), nullable=False),
        sa.Column("goal_x", sa.Integer(), nullable=False),
        sa.Column("goal_y", sa.Integer(), nullable=False),
        sa.Column("movement", sa.String(length=32), nullable=False),
        sa.Column("width", sa.Integer(), nullable=False),
        sa.Column("height", sa.Integer(), nullable=False),
        sa.Column("density", sa.Float(), nullable=False),
        sa.Column("sg_euclidean", sa.Float(), nullable=False),
        sa.Column("sg_octile", sa.Float(), nullable=False),
        sa.Column("walls", sa.Integer(), nullable=True),
        sa.Column("wall_length", sa.Integer(), nullable=True),
        sa.Column("optimal_cost", sa.Float(), nullable=True),
        sa.Column("group_key", sa.String(length=255), nullable=False),
        sa.Column("features", sa.JSON(), nullable=False),
        sa.Column("created_at", sa.DateTime(timezone=True), nullable=False),
        sa.ForeignKeyConstraint(
            ["grid_id"], ["grids.id"], name=op.f("fk_instances_grid_id_grids")
        ),
        sa.PrimaryKeyConstraint("id", name=op.f("pk_instances")),
    )
    with op.batch_alter_table("instances", schema=None) as batch_op:
        batch_op.create_index(batch_op.f("ix_instances_grid_id"), ["grid_id"], unique=False)
        batch_op.create_index(batch_op.f("ix_instances_group_key"), ["group_key"], unique=False)

    op.create_table(
        "sweeps",
        sa.Column("id", sa.Integer(), autoincrement=True, nullable=False),
        sa.Column("preset", sa.String(length=64), nullable=False),
        sa.Column("config", sa.JSON(), nullable=False),
        sa.Column("config_hash", sa.String(length=64), nullable=False),
        sa.Column("provenance", sa.JSON(), nullable=False),
        sa.Column("status", sa.String(length=16), nullable=False),
        sa.Column("planned", sa.Integer(), nullable=False),
        sa.Column("started_at", sa.DateTime(timezone=True), nullable=False),
        sa.Column("finished_at", sa.DateTime(timezone=True), nullable=True),
        sa.PrimaryKeyConstraint("id", name=op.f("pk_sweeps")),
    )
    with op.batch_alter_table("sweeps", schema=None) as batch_op:
        batch_op.create_index(batch_op.f("ix_sweeps_config_hash"), ["config_hash"], unique=False)
        batch_op.create_index(batch_op.f("ix_sweeps_preset"), ["preset"], unique=False)

    op.create_table(
        "results",
        sa.Column("id", sa.Integer(), autoincrement=True, nullable=False),
        sa.Column("sweep_id", sa.Integer(), nullable=False),
        sa.Column("instance_id", sa.String(length=32), nullable=False),
        sa.Column("setting", sa.String(length=64), nullable=False),
        sa.Column("planner", sa.String(length=64), nullable=False),
        sa.Column("planner_version", sa.String(length=64), nullable=False),
        sa.Column("params", sa.JSON(), nullable=False),
        sa.Column("params_hash", sa.String(length=64), nullable=False),
        sa.Column("heuristic", sa.String(length=32), nullable=False),
        sa.Column("status", sa.String(length=32), nullable=False),
        sa.Column("error", sa.Text(), nullable=True),
        sa.Column("repeats", sa.Integer(), nullable=False),
        sa.Column("solving_time_ms", sa.Float(), nullable=True),
        sa.Column("solving_time_ms_mean", sa.Float(), nullable=True),
        sa.Column("solving_time_ms_std", sa.Float(), nullable=True),
        sa.Column("solving_time_ms_min", sa.Float(), nullable=True),
        sa.Column("solving_time_ms_max", sa.Float(), nullable=True),
        sa.Column("memory_kb", sa.Float(), nullable=True),
        sa.Column("path_cost", sa.Float(), nullable=True),
        sa.Column("path_length", sa.Integer(), nullable=True),
        sa.Column("optimal_cost", sa.Float(), nullable=True),
        sa.Column("suboptimality", sa.Float(), nullable=True),
        sa.Column("expansions", sa.BigInteger(), nullable=True),
        sa.Column("generated", sa.BigInteger(), nullable=True),
        sa.Column("touched", sa.BigInteger(), nullable=True),
        sa.Column("peak_open", sa.BigInteger(), nullable=True),
        sa.Column("lookahead_iterations", sa.BigInteger(), nullable=True),
        sa.Column("replans", sa.BigInteger(), nullable=True),
        sa.Column("solutions", sa.JSON(), nullable=True),
        sa.Column("extras", sa.JSON(), nullable=True),
        sa.Column("wall_time_s", sa.Float(), nullable=True),
        sa.Column("created_at", sa.DateTime(timezone=True), nullable=False),
        sa.ForeignKeyConstraint(
            ["instance_id"], ["instances.id"], name=op.f("fk_results_instance_id_instances")
        ),
        sa.ForeignKeyConstraint(
            ["sweep_id"],
            ["sweeps.id"],
            name=op.f("fk_results_sweep_id_sweeps"),
            ondelete="CASCADE",
        ),
        sa.PrimaryKeyConstraint("id", name=op.f("pk_results")),
        sa.UniqueConstraint(
            "sweep_id", "instance_id", "planner", "params_hash", name=op.f("uq_results_sweep_id")
        ),
    )
    with op.batch_alter_table("results", schema=None) as batch_op:
        batch_op.create_index(batch_op.f("ix_results_instance_id"), ["instance_id"], unique=False)
        batch_op.create_index(batch_op.f("ix_results_planner"), ["planner"], unique=False)
        batch_op.create_index(batch_op.f("ix_results_status"), ["status"], unique=False)
        batch_op.create_index(batch_op.f("ix_results_sweep_id"), ["sweep_id"], unique=False)

    op.create_table(
        "calibrations",
        sa.Column("id", sa.Integer(), autoincrement=True, nullable=False),
        sa.Column("method", sa.String(length=64), nullable=False),
        sa.Column("model", sa.JSON(), nullable=False),
        sa.Column("sweeps", sa.JSON(), nullable=False),
        sa.Column("planner_versions", sa.JSON(), nullable=False),
        sa.Column("scores", sa.JSON(), nullable=True),
        sa.Column("active", sa.Boolean(), nullable=False),
        sa.Column("note", sa.Text(), nullable=True),
        sa.Column("created_at", sa.DateTime(timezone=True), nullable=False),
        sa.PrimaryKeyConstraint("id", name=op.f("pk_calibrations")),
    )
    with op.batch_alter_table("calibrations", schema=None) as batch_op:
        batch_op.create_index(batch_op.f("ix_calibrations_active"), ["active"], unique=False)


def downgrade() -> None:
    with op.batch_alter_table("calibrations", schema=None) as batch_op:
        batch_op.drop_index(batch_op.f("ix_calibrations_active"))
    op.drop_table("calibrations")
    with op.batch_alter_table("results", schema=None) as batch_op:
        batch_op.drop_index(batch_op.f("ix_results_sweep_id"))
        batch_op.drop_index(batch_op.f("ix_results_status"))
        batch_op.drop_index(batch_op.f("ix_results_planner"))
        batch_op.drop_index(batch_op.f("ix_results_instance_id"))
    op.drop_table("results")
    with op.batch_alter_table("sweeps", schema=None) as batch_op:
        batch_op.drop_index(batch_op.f("ix_sweeps_preset"))
        batch_op.drop_index(batch_op.f("ix_sweeps_config_hash"))
    op.drop_table("sweeps")
    with op.batch_alter_table("instances", schema=None) as batch_op:
        batch_op.drop_index(batch_op.f("ix_instances_group_key"))
        batch_op.drop_index(batch_op.f("ix_instances_grid_id"))
    op.drop_table("instances")
