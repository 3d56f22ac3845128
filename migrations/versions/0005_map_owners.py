"""map_owners: who uploaded a map, apart from the benchmark's references to its grid

Existing uploads (grids with source 'upload') become owned by 'anonymous'.

Revision ID: 0005_map_owners
Revises: 0004_episodes
Create Date: 2026-12-17
"""

from __future__ import annotations

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = "0005_map_owners"
down_revision: str | None = "0004_episodes"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None


def upgrade() -> None:
    op.create_table(
        "map_owners",
        sa.Column("grid_id", sa.String(length=64), nullable=False),
        sa.Column("owner", sa.String(length=64), nullable=False),
        sa.Column("bytes", sa.Integer(), nullable=False),
        sa.Column("created_at", sa.DateTime(timezone=True), nullable=False),
        sa.ForeignKeyConstraint(
            ["grid_id"],
            ["grids.id"],
            name=op.f("fk_map_owners_grid_id_grids"),
            ondelete="CASCADE",
        ),
        sa.PrimaryKeyConstraint("grid_id", name=op.f("pk_map_owners")),
    )
    with op.batch_alter_table("map_owners", schema=None) as batch_op:
        batch_op.create_index(batch_op.f("ix_map_owners_owner"), ["owner"], unique=False)
    op.execute(
        "INSERT INTO map_owners (grid_id, owner, bytes, created_at) "
        "SELECT id, 'anonymous', length(data), created_at FROM grids WHERE source = 'upload'"
    )


def downgrade() -> None:
    with op.batch_alter_table("map_owners", schema=None) as batch_op:
        batch_op.drop_index(batch_op.f("ix_map_owners_owner"))
    op.drop_table("map_owners")
