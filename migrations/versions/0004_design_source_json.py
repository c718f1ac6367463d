"""A design's source becomes JSON: the position it was read at (a string, as
before), or the provenance a library reader gives (ParRobLib's robots:
``{"library": "parroblib", "robot", "actuation", "leg", "motion_folder",
"rank_loss", "position"}``).

The strings stored before this revision are kept as JSON strings.

Revision ID: 0004
Revises: 0003
Create Date: 2026-12-15 08:45:00
"""

from __future__ import annotations

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = "0004"
down_revision: str | Sequence[str] | None = "0003"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None


def upgrade() -> None:
    if op.get_bind().dialect.name == "postgresql":
        op.execute("ALTER TABLE designs ALTER COLUMN source TYPE jsonb USING to_jsonb(source)")
        return
    op.execute("UPDATE designs SET source = json_quote(source) WHERE source IS NOT NULL")
    with op.batch_alter_table("designs", schema=None) as batch_op:
        batch_op.alter_column("source", type_=sa.JSON(), existing_nullable=True)


def downgrade() -> None:
    """Back to text: a string source as it was, a provenance as its JSON text."""
    if op.get_bind().dialect.name == "postgresql":
        op.execute(
            "ALTER TABLE designs ALTER COLUMN source TYPE text USING "
            "CASE WHEN jsonb_typeof(source) = 'string' THEN source #>> '{}' "
            "ELSE source::text END"
        )
        return
    with op.batch_alter_table("designs", schema=None) as batch_op:
        batch_op.alter_column("source", type_=sa.Text(), existing_nullable=True)
    op.execute(
        "UPDATE designs SET source = json_extract(source, '$') "
        "WHERE source IS NOT NULL AND json_type(source) = 'text'"
    )

