"""episodes: navigation episodes of the dynamic sweeps

Revision ID: 0003_episodes
Revises: 0002
Create Date: 2026-12-17
"""

from __future__ import annotations

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = "0003_episodes"
down_revision: str | None = "0002"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None


def upgrade() -> None:
    op.create_table(
        "episodes",
        sa.Column("id", sa.Integer(), autoincrement=True, nullable=False),
        sa.Column("preset", sa.String(length=64), nullable=False),
        sa.Column("case_key", sa.String(length=64), nullable=False),
        sa.Column("group", sa.String(length=128), nullable=False),
        sa.Column("setting", sa.JSON(), nullable=False),
        sa.Column("planner", sa.String(length=64), nullable=False),
        sa.Column("status", sa.String(length=32), nullable=False),
        sa.Column("moves", sa.Integer(), nullable=False),
        sa.Column("traversed_cost", sa.Float(), nullable=False),
        sa.Column("optimal_cost", sa.Float(), nullable=True),
        sa.Column("cost_ratio", sa.Float(), nullable=True),
        sa.Column("total_planning_ms", sa.Float(), nullable=False),
        sa.Column("max_move_planning_ms", sa.Float(), nullable=False),
        sa.Column("max_later_move_ms", sa.Float(), nullable=False),
        sa.Column("p95_move_planning_ms", sa.Float(), nullable=False),
        sa.Column("replans", sa.Integer(), nullable=False),
        sa.Column("expansions", sa.BigInteger(), nullable=False),
        sa.Column("wall_time_s", sa.Float(), nullable=False),
        sa.Column("created_at", sa.DateTime(timezone=True), nullable=False),
        sa.PrimaryKeyConstraint("id", name=op.f("pk_episodes")),
        sa.UniqueConstraint("preset", "case_key", "planner", name=op.f("uq_episodes_preset")),
    )
    with op.batch_alter_table("episodes", schema=None) as batch_op:
        batch_op.create_index(batch_op.f("ix_episodes_planner"), ["planner"], unique=False)
        batch_op.create_index(batch_op.f("ix_episodes_preset"), ["preset"], unique=False)


def downgrade() -> None:
    with op.batch_alter_table("episodes", schema=None) as batch_op:
        batch_op.drop_index(batch_op.f("ix_episodes_preset"))
        batch_op.drop_index(batch_op.f("ix_episodes_planner"))
    op.drop_table("episodes")
