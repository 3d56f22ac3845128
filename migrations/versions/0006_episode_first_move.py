"""episodes.first_move_ms: the planning time of an episode's first move

The first move holds the initial search; with the replans and the per-call floor it
bounds how much an incremental planner can save over replanning from scratch (the
floor analysis of the dynamic report). Rows stored before this column have none.

Revision ID: 0006_episode_first_move
Revises: 0005_map_owners
Create Date: 2026-12-17
"""

from __future__ import annotations

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = "0006_episode_first_move"
down_revision: str | None = "0005_map_owners"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None


def upgrade() -> None:
    with op.batch_alter_table("episodes", schema=None) as batch_op:
        batch_op.add_column(sa.Column("first_move_ms", sa.Float(), nullable=True))


def downgrade() -> None:
    with op.batch_alter_table("episodes", schema=None) as batch_op:
        batch_op.drop_column("first_move_ms")
