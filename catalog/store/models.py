"""The catalogue's tables: SQLAlchemy 2 declarative models on one ``MetaData``.

Every index and constraint is named by :data:`NAMING_CONVENTION`, so that the
names are the same on SQLite and PostgreSQL and Alembic can address them (the
migrations in ``migrations/versions`` use the same convention).

Ids are 12 lowercase hexadecimal characters (48 random bits from
``secrets.token_hex``); the repository checks that a fresh id is unused before
it writes it.
"""

from __future__ import annotations

import secrets
from datetime import UTC, datetime
from typing import Any

from sqlalchemy import (
    JSON,
    Boolean,
    CheckConstraint,
    DateTime,
    Dialect,
    Index,
    Integer,
    MetaData,
    String,
    Text,
)
from sqlalchemy.dialects.postgresql import JSONB
from sqlalchemy.orm import DeclarativeBase, Mapped, mapped_column
from sqlalchemy.types import TypeDecorator, TypeEngine

NAMING_CONVENTION: dict[str, str] = {
    "ix": "ix_%(table_name)s_%(column_0_N_name)s",
    "uq": "uq_%(table_name)s_%(column_0_N_name)s",
    "ck": "ck_%(table_name)s_%(constraint_name)s",
    "fk": "fk_%(table_name)s_%(column_0_name)s_%(referred_table_name)s",
    "pk": "pk_%(table_name)s",
}

metadata = MetaData(naming_convention=NAMING_CONVENTION)

ID_LENGTH = 12
JOB_STATUSES = ("queued", "running", "done", "failed")

#: JSON that is queried or recomputed: JSONB on PostgreSQL, JSON text elsewhere
JSONData: TypeEngine[Any] = JSON().with_variant(JSONB(), "postgresql")
#: JSON kept as given (PostgreSQL ``json`` keeps the text, key order included)
JSONDocument: TypeEngine[Any] = JSON()


def new_id() -> str:
    """A fresh id: 12 hexadecimal characters (48 random bits)."""
    return secrets.token_hex(ID_LENGTH // 2)


def utcnow() -> datetime:
    return datetime.now(UTC)


class UTCDateTime(TypeDecorator[datetime]):
    """A timezone-aware UTC timestamp on both databases.

    PostgreSQL stores ``timestamp with time zone``; SQLite has no time zones, so
    the value is written as naive UTC text and read back as aware UTC.
    """

    impl = DateTime(timezone=True)
    cache_ok = True

    def process_bind_param(self, value: datetime | None, dialect: Dialect) -> datetime | None:
        if value is None:
            return None
        if value.tzinfo is None:
            raise ValueError("timestamps must be timezone-aware")
        value = value.astimezone(UTC)
        return value.replace(tzinfo=None) if dialect.name == "sqlite" else value

    def process_result_value(self, value: datetime | None, dialect: Dialect) -> datetime | None:
        if value is None:
            return None
        if value.tzinfo is None:
            return value.replace(tzinfo=UTC)
        return value.astimezone(UTC)


class Base(DeclarativeBase):
    metadata = metadata


class DesignRow(Base):
    """One stored design: the document as given, its canonical form, keys and analysis."""

    __tablename__ = "designs"

    id: Mapped[str] = mapped_column(String(32), primary_key=True)
    name: Mapped[str] = mapped_column(Text)
    document: Mapped[dict[str, Any]] = mapped_column(JSONDocument)
    canonical: Mapped[str] = mapped_column(Text)
    content_hash: Mapped[str] = mapped_column(String(64), index=True)
    composition_key: Mapped[str] = mapped_column(String(200), index=True)
    composition_unactuated_key: Mapped[str] = mapped_column(String(200), index=True)
    topology_key: Mapped[str] = mapped_column(String(200), index=True)
    key_algorithm: Mapped[str] = mapped_column(String(32))
    analysis: Mapped[dict[str, Any]] = mapped_column(JSONData)
    classification: Mapped[dict[str, Any] | None] = mapped_column(JSONData, nullable=True)
    architecture: Mapped[str] = mapped_column(String(32), index=True)
    notation: Mapped[str | None] = mapped_column(Text, nullable=True, index=True)
    legs: Mapped[int] = mapped_column(Integer, index=True)
    dof: Mapped[int | None] = mapped_column(Integer, nullable=True, index=True)
    dom: Mapped[int | None] = mapped_column(Integer, nullable=True, index=True)
    motion: Mapped[str | None] = mapped_column(String(16), nullable=True, index=True)
    overconstrained: Mapped[bool | None] = mapped_column(Boolean, nullable=True)
    has_geometry: Mapped[bool] = mapped_column(Boolean)
    #: the canonical form of each level graph: {name: {"key", "order"}} (None before 0003)
    forms: Mapped[dict[str, Any] | None] = mapped_column(JSONData, nullable=True)
    search_text: Mapped[str] = mapped_column(Text)
    #: where the design came from: the position it was read at, or a library's
    #: provenance (an object; revision 0004)
    source: Mapped[str | dict[str, Any] | None] = mapped_column(JSONData, nullable=True)
    created_at: Mapped[datetime] = mapped_column(UTCDateTime)

    __table_args__ = (Index("ix_designs_created_at_id", "created_at", "id"),)


class JobRow(Base):
    """A bulk import: its progress counts and, when finished, its report.

    ``owner`` names the job runner that holds a queued or running job (host, pid
    namespace, pid and a token of the runner); ``heartbeat_at`` is the last time
    that runner said it was alive. A job whose heartbeat is stale, or whose owner
    is known to be gone, is an orphan (``Repository.fail_orphaned_jobs``).
    """

    __tablename__ = "jobs"

    id: Mapped[str] = mapped_column(String(32), primary_key=True)
    kind: Mapped[str] = mapped_column(String(32))
    status: Mapped[str] = mapped_column(String(16), index=True)
    total: Mapped[int | None] = mapped_column(Integer, nullable=True)
    done: Mapped[int] = mapped_column(Integer)
    stored: Mapped[int] = mapped_column(Integer)
    duplicates: Mapped[int] = mapped_column(Integer)
    failed: Mapped[int] = mapped_column(Integer)
    report: Mapped[dict[str, Any] | None] = mapped_column(JSONData, nullable=True)
    created_at: Mapped[datetime] = mapped_column(UTCDateTime)
    finished_at: Mapped[datetime | None] = mapped_column(UTCDateTime, nullable=True)
    owner: Mapped[str | None] = mapped_column(String(200), nullable=True)
    heartbeat_at: Mapped[datetime | None] = mapped_column(UTCDateTime, nullable=True)

    __table_args__ = (
        CheckConstraint(
            "status IN ('queued', 'running', 'done', 'failed')",
            name="status",
        ),
    )
