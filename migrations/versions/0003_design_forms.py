"""Designs keep the canonical forms of their level graphs (keys and canonical orders).

A search maps a stored design onto the query by the canonical order kept here,
without rebuilding the stored design's graphs. Rows written before this revision
have none (null) until ``manipcat db rekey`` computes them; a search derives them
from the design meanwhile.

Revision ID: 0003
Revises: 0002
Create Date: 2026-12-15 00:00:00
"""

from __future__ import annotations

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op
from sqlalchemy.dialects import postgresql

revision: str = "0003"
down_revision: str | Sequence[str] | None = "0002"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None


def upgrade() -> None:
    json_type = sa.JSON().with_variant(postgresql.JSONB(), "postgresql")
    with op.batch_alter_table("designs", schema=None) as batch_op:
        batch_op.add_column(sa.Column("forms", json_type, nullable=True))


def downgrade() -> None:
    with op.batch_alter_table("designs", schema=None) as batch_op:
        batch_op.drop_column("forms")
