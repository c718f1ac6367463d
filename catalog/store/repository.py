"""The catalogue's store: every SQL read and write of designs and import jobs.

A :class:`Repository` wraps an engine (:func:`catalog.store.database.make_engine`);
each call opens its own session, and each write is one transaction
(:meth:`Repository.writing`). It reads and writes rows, and knows nothing of
what they mean: the catalogue (:mod:`catalog.catalogue`) turns documents into
rows, searches and imports, and hands the store plain column values.

What it offers:

- rows: :meth:`~Repository.insert_rows` (a batch, with the duplicate look-up
  of ``dedup`` in one query), :meth:`~Repository.get`, :meth:`~Repository.delete`,
  :meth:`~Repository.update_rows`;
- pages: :meth:`~Repository.list`, :meth:`~Repository.list_summaries` (the
  summary columns only), :meth:`~Repository.count`, :meth:`~Repository.iter_all`,
  :meth:`~Repository.pages_by_id`;
- look-ups by key and hash: :meth:`~Repository.by_key`,
  :meth:`~Repository.candidates` (id, name and forms only),
  :meth:`~Repository.by_hash`, :meth:`~Repository.duplicate_of`;
- jobs: create, claim, count, finish, fail, sweep the orphans.

Deduplication (``dedup``):

- ``none``: every row is stored, even an exact copy;
- ``exact``: a row whose content hash (SHA-256 of the canonical JSON) is
  already stored, or earlier in the batch, is not stored again;
- ``topology``: a row whose topology key is already stored (or earlier in the
  batch) is not stored: the keys are exact, so an equal key is an isomorphic
  topology. A catalogue holding keys of another algorithm than the library's is
  refused until rekeyed (:meth:`Repository.require_current_keys`), as the
  searches by key are.

Deduplicating writers are serialised (SQLite ``BEGIN IMMEDIATE``; a PostgreSQL
advisory lock), so two concurrent imports of the same file store it once.

Writers: on SQLite the write transactions of one process take turns on one
queue per database file (:func:`catalog.store.database.serialised_writes`), and
those of other processes wait for the file's lock in SQLite's busy handler; a
write that does not get the lock within the engine's busy timeout raises
:class:`~catalog.errors.BusyError` (kind ``busy``), writing nothing. A job's
counts are written in the transaction that stores the rows they count
(:meth:`Repository.count_job`), so after a crash they are exact;
:meth:`Repository.fail_orphaned_jobs` marks the jobs a dead runner left queued
or running as failed.
"""

from __future__ import annotations

import base64
import binascii
import json
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import asdict, dataclass, fields
from datetime import datetime, timedelta
from functools import lru_cache
from typing import Any, Literal, NamedTuple, TypedDict, Unpack, get_args

from sqlalchemy import (
    ColumnElement,
    Engine,
    Insert,
    Select,
    Table,
    Text,
    and_,
    bindparam,
    cast,
    delete,
    func,
    insert,
    or_,
    select,
    update,
)
from sqlalchemy.exc import DBAPIError
from sqlalchemy.orm import InstrumentedAttribute, Session

from catalog.errors import NotMigratedError, Problem
from catalog.io.documents import load_design
from catalog.isomorphism import KEY_ALGORITHM
from catalog.limits import STORED_LIMITS
from catalog.model import Design
from catalog.store.database import (
    WRITE,
    busy_error,
    is_busy,
    is_read_only,
    lock_for_writing,
    read_only_error,
    serialised_writes,
)
from catalog.store.errors import ConflictError, InvalidQueryError, NotFoundError
from catalog.store.jobs import JOB_STALE_AFTER, owner_is_gone
from catalog.store.models import JOB_STATUSES, DesignRow, JobRow, new_id, utcnow

Dedup = Literal["none", "exact", "topology"]
Position = int | str
JobStatus = Literal["queued", "running", "done", "failed"]

DEDUP_MODES: tuple[str, ...] = get_args(Dedup)
FINISHED = ("done", "failed")
UNFINISHED = ("queued", "running")
MAX_PAGE = 1000

#: the level names of :meth:`Repository.by_key` and their key columns
KEY_COLUMNS: dict[str, InstrumentedAttribute[str]] = {
    "composition": DesignRow.composition_key,
    "composition_unactuated": DesignRow.composition_unactuated_key,
    "topology": DesignRow.topology_key,
}

#: the columns a row's values give (every column but ``id`` and ``created_at``)
ROW_COLUMNS = tuple(c.key for c in DesignRow.__table__.columns if c.key not in ("id", "created_at"))
#: the columns computed from the document (:meth:`Repository.update_rows` changes them)
DERIVED = tuple(c for c in ROW_COLUMNS if c not in ("document", "source"))

RowValues = dict[str, Any]

#: the JSON columns of a design row, each with the parameter its text is bound to
_JSON_PARAMS = {
    column.key: f"{column.key}_text"
    for column in DesignRow.__table__.columns
    if column.key in ("document", "analysis", "classification", "forms")
}


@lru_cache(maxsize=4)
def _json_text_insert(dialect: str) -> Insert:
    """The insert of design rows whose JSON columns are bound as their JSON text
    (``<column>_text``): stored as given on SQLite, cast to the column's ``json`` or
    ``jsonb`` on PostgreSQL (what the JSON type's own serialiser, ``json.dumps``,
    would have sent)."""
    table = DesignRow.__table__
    assert isinstance(table, Table)
    values: dict[str, Any] = {}
    for column in table.columns:
        param = _JSON_PARAMS.get(column.key)
        if param is not None:
            text = bindparam(param, type_=Text())
            values[column.key] = cast(text, column.type) if dialect == "postgresql" else text
    return insert(table).values(values)


# --- records handed out ---


@dataclass(frozen=True)
class DesignRecord:
    """A stored design as plain data (no session attached)."""

    id: str
    name: str
    document: dict[str, Any]
    canonical: str
    content_hash: str
    composition_key: str
    composition_unactuated_key: str
    topology_key: str
    key_algorithm: str
    analysis: dict[str, Any]
    classification: dict[str, Any] | None
    architecture: str
    notation: str | None
    legs: int
    dof: int | None
    dom: int | None
    motion: str | None
    overconstrained: bool | None
    has_geometry: bool
    #: the position the design was read at, or a library's provenance (an object)
    source: str | dict[str, Any] | None
    created_at: datetime
    #: the canonical forms of the level graphs (None for a row stored before them)
    forms: dict[str, Any] | None = None

    @property
    def keys(self) -> dict[str, str]:
        """The keys in the form of :func:`catalog.isomorphism.design_keys`."""
        return {
            "composition": self.composition_key,
            "composition_unactuated": self.composition_unactuated_key,
            "topology": self.topology_key,
            "algorithm": self.key_algorithm,
        }

    def design(self) -> Design:
        """The design, rebuilt from its canonical JSON."""
        return load_design(json.loads(self.canonical), limits=STORED_LIMITS, source=self.id)

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready: every field, ``created_at`` in ISO 8601, the keys grouped."""
        return {
            "id": self.id,
            "name": self.name,
            "document": self.document,
            "content_hash": self.content_hash,
            "keys": self.keys,
            "analysis": self.analysis,
            "classification": self.classification,
            "architecture": self.architecture,
            "notation": self.notation,
            "legs": self.legs,
            "dof": self.dof,
            "dom": self.dom,
            "motion": self.motion,
            "overconstrained": self.overconstrained,
            "has_geometry": self.has_geometry,
            "source": self.source,
            "created_at": self.created_at.isoformat(),
        }


def _record(row: DesignRow) -> DesignRecord:
    return DesignRecord(**{f.name: getattr(row, f.name) for f in fields(DesignRecord)})


@dataclass(frozen=True)
class Candidate:
    """A design a search by key selects: its id, name and canonical forms (None
    for a row stored before the forms were kept; :meth:`design` rebuilds it)."""

    id: str
    name: str
    forms: dict[str, Any] | None
    repository: Repository

    def design(self) -> Design:
        return self.repository.get(self.id).design()


@dataclass(frozen=True)
class DesignSummary:
    """A stored design as a listing shows it: its figures, not its document, keys or
    analysis (which a listing never reads from the database)."""

    id: str
    name: str
    notation: str | None
    architecture: str
    legs: int
    dof: int | None
    dom: int | None
    motion: str | None
    overconstrained: bool | None
    has_geometry: bool
    created_at: datetime

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready: every field, ``created_at`` in ISO 8601."""
        return {**asdict(self), "created_at": self.created_at.isoformat()}


#: the columns of :class:`DesignSummary`, in the order of its fields
_SUMMARY_COLUMNS = tuple(getattr(DesignRow, f.name) for f in fields(DesignSummary))

Summaries = list[DesignSummary]


@dataclass(frozen=True)
class JobRecord:
    """A bulk-import job as plain data."""

    id: str
    kind: str
    status: str
    total: int | None
    done: int
    stored: int
    duplicates: int
    failed: int
    report: dict[str, Any] | None
    created_at: datetime
    finished_at: datetime | None
    owner: str | None = None
    heartbeat_at: datetime | None = None

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready, without ``owner`` and ``heartbeat_at`` (they name a host and
        a process of the server)."""
        return {
            "id": self.id,
            "kind": self.kind,
            "status": self.status,
            "total": self.total,
            "done": self.done,
            "stored": self.stored,
            "duplicates": self.duplicates,
            "failed": self.failed,
            "report": self.report,
            "created_at": self.created_at.isoformat(),
            "finished_at": self.finished_at.isoformat() if self.finished_at else None,
        }


def _job_record(row: JobRow) -> JobRecord:
    return JobRecord(**{f.name: getattr(row, f.name) for f in fields(JobRecord)})


# --- cursors -----------------------------------------------------------------------


def _encode_cursor(created_at: datetime, ident: str) -> str:
    raw = json.dumps([created_at.isoformat(), ident], separators=(",", ":")).encode()
    return base64.urlsafe_b64encode(raw).decode().rstrip("=")


def _decode_cursor(cursor: str) -> tuple[datetime, str]:
    try:
        raw = base64.urlsafe_b64decode(cursor + "=" * (-len(cursor) % 4))
        stamp, ident = json.loads(raw)
        created_at = datetime.fromisoformat(stamp)
        if created_at.tzinfo is None or not isinstance(ident, str):
            raise ValueError("not a cursor")
    except (binascii.Error, ValueError, TypeError, UnicodeDecodeError):
        raise InvalidQueryError(
            "invalid cursor", [Problem("cursor", "not a cursor returned by a listing")]
        ) from None
    return created_at, ident


class DesignFilters(TypedDict, total=False):
    """The filters of :meth:`Repository.list` and :meth:`Repository.count`: each one
    given (not None) must match; ``text`` is a substring of name or references;
    ``ids`` the designs' ids (an empty sequence matches nothing)."""

    ids: Sequence[str] | None
    architecture: str | None
    legs: int | None
    notation: str | None
    dof: int | None
    dom: int | None
    motion: str | None
    overconstrained: bool | None
    has_geometry: bool | None
    text: str | None


Records = list[DesignRecord]
Candidates = list[Candidate]
JobIds = list[str]
Pairs = list[tuple[Position, str]]


class JobCounts(NamedTuple):
    """The counts of an import job: items read, stored, duplicates, failed."""

    done: int
    stored: int
    duplicates: int
    failed: int


#: the filter columns of :class:`DesignFilters` (``text`` searches ``search_text``)
FILTER_COLUMNS: dict[str, InstrumentedAttribute[Any]] = {
    "architecture": DesignRow.architecture,
    "legs": DesignRow.legs,
    "notation": DesignRow.notation,
    "dof": DesignRow.dof,
    "dom": DesignRow.dom,
    "motion": DesignRow.motion,
    "overconstrained": DesignRow.overconstrained,
    "has_geometry": DesignRow.has_geometry,
}
#: the column whose equal values a deduplication mode calls duplicates
_DEDUP_COLUMN = {"exact": "content_hash", "topology": "topology_key"}


# --- the repository ------------------------------------------------------------------


class Repository:
    """Designs and jobs in a catalogue database (migrated with ``upgrade``).

    ``page_size`` is the number of rows :meth:`iter_all` reads a page.
    """

    def __init__(self, engine: Engine, *, page_size: int = 500) -> None:
        if page_size < 1:
            raise ValueError("page_size must be at least 1")
        self.engine = engine
        self._write_engine = engine.execution_options(**{WRITE: True})
        #: whether the engine was opened read-only (every write raises ReadOnlyError)
        self.read_only = is_read_only(engine)
        self.page_size = page_size
        #: set once every stored key was found of the library's algorithm
        self._keys_current = False

    # sessions

    def _read(self) -> Session:
        return Session(self.engine, expire_on_commit=False)

    def writable(self) -> None:
        """Refuse a write on a read-only engine before any work (``ReadOnlyError``)."""
        if self.read_only:
            raise read_only_error(self.engine)

    @contextmanager
    def writing(self, *, lock: bool = False) -> Iterator[Session]:
        """One write transaction (committed on leaving, rolled back on an exception).

        ``lock``: also take the catalogue's deduplication lock (a writer that looks
        for duplicates before it inserts). It waits for this process's write turn
        and the database's write lock, each at most the busy timeout: then
        ``BusyError``, nothing written. A read-only engine raises
        ``ReadOnlyError`` (from ``serialised_writes``).
        """
        with serialised_writes(self.engine):
            try:
                with (
                    Session(self._write_engine, expire_on_commit=False) as session,
                    session.begin(),
                ):
                    if lock:
                        lock_for_writing(session.connection())
                    yield session
            except DBAPIError as exc:
                if is_busy(exc):
                    raise busy_error(self.engine, exc.orig) from exc
                raise

    # keys and duplicates

    def require_current_keys(self, session: Session | None = None) -> None:
        """Check that every stored key is of the library's algorithm
        (:data:`~catalog.isomorphism.KEY_ALGORITHM`): a search by key would miss
        the designs keyed otherwise. Raises
        :class:`~catalog.errors.NotMigratedError` naming the algorithms found and
        the remedy (``manipcat db rekey``). Once the keys are found current the
        repository does not look again (what the library writes is keyed by it).
        ``session``: the one to read with (inside a transaction).
        """
        if self._keys_current:
            return
        stmt = (
            select(DesignRow.key_algorithm, func.count())
            .where(DesignRow.key_algorithm != KEY_ALGORITHM)
            .group_by(DesignRow.key_algorithm)
            .order_by(DesignRow.key_algorithm)
        )
        if session is None:
            with self._read() as own:
                stale = own.execute(stmt).all()
        else:
            stale = session.execute(stmt).all()
        if stale:
            total = sum(int(count) for _, count in stale)
            found = ", ".join(f"{algorithm} ({count})" for algorithm, count in stale)
            raise NotMigratedError(
                f"{total} stored design{'s are' if total != 1 else ' is'} keyed with another "
                f"algorithm than the library's {KEY_ALGORITHM}: {found}; "
                "run `manipcat db rekey` before searching by key",
                [Problem("key_algorithm", f"keys of {found}, expected {KEY_ALGORITHM}")],
            )
        self._keys_current = True

    @staticmethod
    def check_dedup(dedup: str) -> None:
        """``InvalidQueryError`` naming ``dedup`` unless it is a mode of :data:`Dedup`."""
        if dedup not in DEDUP_MODES:
            raise InvalidQueryError(
                f"unknown dedup mode {dedup!r}",
                [Problem("dedup", f"expected one of {', '.join(DEDUP_MODES)}")],
            )

    def _stored_matches(
        self, session: Session, dedup: Dedup, values: Iterable[str]
    ) -> dict[str, str]:
        """The oldest stored id for each of ``values`` (content hashes for ``exact``,
        topology keys for ``topology``) that is stored: one query."""
        self.check_dedup(dedup)
        wanted = set(values)
        if dedup == "none" or not wanted:
            return {}
        if dedup == "topology":
            self.require_current_keys(session)
            column = DesignRow.topology_key
        else:
            column = DesignRow.content_hash
        known: dict[str, str] = {}
        for value, ident in session.execute(
            select(column, DesignRow.id)
            .where(column.in_(wanted))
            .order_by(DesignRow.created_at, DesignRow.id)
        ):
            known.setdefault(value, ident)
        return known

    def duplicate_of(
        self, values: RowValues, dedup: Dedup, session: Session | None = None
    ) -> str | None:
        """The id of the oldest stored design the row ``values`` duplicates under
        ``dedup``, if any (``session``: the transaction to read in)."""
        column = _DEDUP_COLUMN.get(dedup)
        if column is None:
            self.check_dedup(dedup)
            return None
        if session is None:
            with self._read() as own:
                return self._stored_matches(own, dedup, [values[column]]).get(values[column])
        return self._stored_matches(session, dedup, [values[column]]).get(values[column])

    # rows

    def insert_rows(
        self, session: Session, rows: Sequence[tuple[Position, RowValues]], dedup: Dedup
    ) -> tuple[Pairs, Pairs]:
        """Store a batch of rows in ``session``'s transaction (:meth:`writing`): returns
        the (position, id) of each stored row and the (position, id matched) of each
        duplicate under ``dedup``. A row duplicating one earlier in the batch
        matches that one.

        The batch costs three statements whatever its size (one duplicate look-up,
        one id check, one multi-row insert), so the write lock is held briefly.
        A JSON column's value (``document``, ``analysis``, ``classification``,
        ``forms``) is given either as itself or as its JSON text (a ``str``, which
        none of them is otherwise: ``json.dumps`` of the value, stored as is),
        so that rows prepared elsewhere are not decoded to be encoded again.
        Raises ``NotMigratedError`` for ``topology`` on a catalogue keyed by another
        algorithm, writing nothing.
        """
        column = _DEDUP_COLUMN.get(dedup)
        known = (
            self._stored_matches(session, dedup, (values[column] for _, values in rows))
            if column is not None
            else {}
        )
        stored: Pairs = []
        duplicates: Pairs = []
        fresh: list[dict[str, Any]] = []
        positions: list[Position] = []
        for position, values in rows:
            if column is not None and values[column] in known:
                duplicates.append((position, known[values[column]]))
                continue
            row = {"id": new_id(), "created_at": utcnow(), **values}
            fresh.append(row)
            positions.append(position)
            if column is not None:
                known[values[column]] = row["id"]
        if not fresh:
            return stored, duplicates
        ids = self._fresh_ids(session, [row["id"] for row in fresh])
        renamed = {old["id"]: new for old, new in zip(fresh, ids, strict=True) if old["id"] != new}
        for row, ident in zip(fresh, ids, strict=True):
            row["id"] = ident
        duplicates = [(position, renamed.get(ident, ident)) for position, ident in duplicates]
        for row in fresh:
            for column, param in _JSON_PARAMS.items():
                value = row.pop(column)
                row[param] = value if isinstance(value, str) else json.dumps(value)
        session.execute(_json_text_insert(session.get_bind().dialect.name), fresh)
        return list(zip(positions, ids, strict=True)), duplicates

    @staticmethod
    def _fresh_ids(session: Session, ids: list[str]) -> list[str]:
        """``ids`` with each one already stored (or repeated) drawn again."""
        taken = set(session.scalars(select(DesignRow.id).where(DesignRow.id.in_(ids))))
        out: list[str] = []
        for ident in ids:
            while ident in taken:
                ident = new_id()
                if session.get(DesignRow, ident) is not None:
                    taken.add(ident)
            taken.add(ident)
            out.append(ident)
        return out

    def get(self, ident: str) -> DesignRecord:
        """The stored design ``ident``; raises ``NotFoundError``."""
        with self._read() as session:
            row = session.get(DesignRow, ident)
            if row is None:
                raise _not_found("design", ident)
            return _record(row)

    def delete(self, ident: str) -> None:
        """Delete the design ``ident``; raises ``NotFoundError`` when there is none."""
        with self.writing() as session:
            deleted = session.execute(
                delete(DesignRow).where(DesignRow.id == ident).returning(DesignRow.id)
            ).first()
            if deleted is None:
                raise _not_found("design", ident)

    def pages_by_id(self, size: int) -> Iterator[list[RowValues]]:
        """Every stored row as its column values (``id`` included), a page of ``size``
        at a time in id order (a page read after the previous one was handled, so
        rows may change between pages)."""
        columns = [column.key for column in DesignRow.__table__.columns]
        after: str | None = None
        while True:
            stmt = select(DesignRow).order_by(DesignRow.id).limit(size)
            if after is not None:
                stmt = stmt.where(DesignRow.id > after)
            with self._read() as session:
                rows = [{c: getattr(r, c) for c in columns} for r in session.scalars(stmt)]
            if not rows:
                return
            after = rows[-1]["id"]
            yield rows

    def update_rows(self, updates: Sequence[tuple[str, RowValues]]) -> int:
        """Write new values of derived columns (:data:`DERIVED`) into the rows named,
        in one transaction; returns the number of rows changed."""
        changed = 0
        with self.writing() as session:
            for ident, values in updates:
                wrong = set(values) - set(DERIVED)
                if wrong:
                    raise ValueError(f"not derived columns: {', '.join(sorted(wrong))}")
                result = session.execute(
                    update(DesignRow).where(DesignRow.id == ident).values(**values)
                )
                changed += 1 if getattr(result, "rowcount", 0) else 0
        return changed

    # queries

    @staticmethod
    def _filters(filters: DesignFilters) -> list[ColumnElement[bool]]:
        conditions: list[ColumnElement[bool]] = []
        for name, column in FILTER_COLUMNS.items():
            value = filters.get(name)
            if value is not None:
                conditions.append(column == value)
        text = filters.get("text")
        if text:
            conditions.append(DesignRow.search_text.contains(text.lower(), autoescape=True))
        ids = filters.get("ids")
        if ids is not None:
            conditions.append(DesignRow.id.in_(list(ids)))
        return conditions

    def _page_conditions(
        self, cursor: str | None, limit: int, filters: DesignFilters
    ) -> list[ColumnElement[bool]]:
        """The conditions of a page: the filters, and after ``cursor`` in (created_at,
        id) order; raises ``InvalidQueryError`` for a bad limit or cursor."""
        if not 1 <= limit <= MAX_PAGE:
            raise InvalidQueryError(
                f"limit must be between 1 and {MAX_PAGE}",
                [Problem("limit", f"must be between 1 and {MAX_PAGE}")],
            )
        conditions = self._filters(filters)
        if cursor is not None:
            after, ident = _decode_cursor(cursor)
            conditions.append(
                or_(
                    DesignRow.created_at > after,
                    and_(DesignRow.created_at == after, DesignRow.id > ident),
                )
            )
        return conditions

    def list(
        self,
        *,
        cursor: str | None = None,
        limit: int = 50,
        **filters: Unpack[DesignFilters],
    ) -> tuple[Records, str | None]:
        """One page of designs matching every filter given (:class:`DesignFilters`),
        oldest first.

        ``text`` is a case-insensitive substring of the name or a reference.
        ``cursor`` is the ``next_cursor`` of the previous page; the order is
        (created_at, id), so a page sequence visits each row once even while
        designs are added. Returns ``(rows, next_cursor)``, ``next_cursor`` None
        on the last page.
        """
        stmt = (
            select(DesignRow)
            .where(*self._page_conditions(cursor, limit, filters))
            .order_by(DesignRow.created_at, DesignRow.id)
            .limit(limit + 1)
        )
        with self._read() as session:
            rows = [_record(r) for r in session.scalars(stmt)]
        if len(rows) > limit:
            del rows[limit:]
            return rows, _encode_cursor(rows[-1].created_at, rows[-1].id)
        return rows, None

    def list_summaries(
        self,
        *,
        cursor: str | None = None,
        limit: int = 50,
        **filters: Unpack[DesignFilters],
    ) -> tuple[Summaries, str | None]:
        """The page of :meth:`list` (same filters, order and cursors) as summaries:
        only the summary columns are read, never the document, keys or analysis."""
        stmt = (
            select(*_SUMMARY_COLUMNS)
            .where(*self._page_conditions(cursor, limit, filters))
            .order_by(DesignRow.created_at, DesignRow.id)
            .limit(limit + 1)
        )
        with self._read() as session:
            rows = [DesignSummary(*r) for r in session.execute(stmt)]
        if len(rows) > limit:
            del rows[limit:]
            return rows, _encode_cursor(rows[-1].created_at, rows[-1].id)
        return rows, None

    def count(self, **filters: Unpack[DesignFilters]) -> int:
        """The number of designs matching the filters of :meth:`list`."""
        conditions = self._filters(filters)
        with self._read() as session:
            return int(
                session.scalar(select(func.count()).select_from(DesignRow).where(*conditions)) or 0
            )

    def topology_members(
        self, **filters: Unpack[DesignFilters]
    ) -> Iterator[tuple[str, str, str, str | None]]:
        """``(topology key, id, name, notation)`` of every design matching ``filters``,
        by topology key, then oldest first: the members of each topology class, read
        from the index columns alone (no document is parsed)."""
        conditions = self._filters(filters)
        stmt = (
            select(DesignRow.topology_key, DesignRow.id, DesignRow.name, DesignRow.notation)
            .where(*conditions)
            .order_by(DesignRow.topology_key, DesignRow.created_at, DesignRow.id)
        )
        with self._read() as session:
            rows = [
                (key, ident, name, notation) for key, ident, name, notation in session.execute(stmt)
            ]
        yield from rows

    def iter_all(
        self, batch_size: int | None = None, **filters: Unpack[DesignFilters]
    ) -> Iterator[DesignRecord]:
        """Every stored design matching ``filters`` (all without), oldest first, read
        page by page (``batch_size`` a page, by default ``page_size``)."""
        cursor: str | None = None
        while True:
            rows, cursor = self.list(**filters, cursor=cursor, limit=batch_size or self.page_size)
            yield from rows
            if cursor is None:
                return

    def by_key(self, level: str, key: str) -> Records:
        """The designs whose key at ``level`` is ``key``: the candidates an isomorphism
        query confirms. ``level`` is ``composition``, ``composition_unactuated`` or
        ``topology`` (or the column name, ``topology_key``, ...)."""
        column = _key_column(level)
        stmt = select(DesignRow).where(column == key).order_by(DesignRow.created_at, DesignRow.id)
        with self._read() as session:
            return [_record(r) for r in session.scalars(stmt)]

    def by_hash(self, digest: str) -> Records:
        """The designs with content hash ``digest`` (exact copies)."""
        stmt = (
            select(DesignRow)
            .where(DesignRow.content_hash == digest)
            .order_by(DesignRow.created_at, DesignRow.id)
        )
        with self._read() as session:
            return [_record(r) for r in session.scalars(stmt)]

    def candidates(self, level: str, key: str) -> Candidates:
        """The designs whose key at ``level`` (as :meth:`by_key`) is ``key``, as a search
        reads them: id, name and canonical forms, oldest first."""
        stmt = _candidates_select(level)
        with self.engine.connect() as connection:  # a plain read: no session to set up
            return [Candidate(i, n, f, self) for i, n, f in connection.execute(stmt, {"key": key})]

    # jobs

    def create_job(
        self, kind: str = "import", *, total: int | None = None, owner: str | None = None
    ) -> str:
        """A new queued job; returns its id. Its heartbeat starts now; ``owner`` is
        the runner that holds it (:meth:`claim_job` sets it later)."""
        now = utcnow()
        row = JobRow(
            id=new_id(),
            kind=kind,
            status="queued",
            total=total,
            done=0,
            stored=0,
            duplicates=0,
            failed=0,
            report=None,
            created_at=now,
            finished_at=None,
            owner=owner,
            heartbeat_at=now,
        )
        with self.writing() as session:
            while session.get(JobRow, row.id) is not None:
                row.id = new_id()
            session.add(row)
        return row.id

    def get_job(self, job_id: str) -> JobRecord:
        """The job ``job_id``; raises ``NotFoundError``."""
        with self._read() as session:
            row = session.get(JobRow, job_id)
            if row is None:
                raise _not_found("job", job_id)
            return _job_record(row)

    def update_job(
        self,
        job_id: str,
        *,
        status: JobStatus | None = None,
        total: int | None = None,
        done: int | None = None,
        stored: int | None = None,
        duplicates: int | None = None,
        failed: int | None = None,
        report: dict[str, Any] | None = None,
    ) -> JobRecord:
        """Change a job's fields; a job moving to ``done`` or ``failed`` gets
        ``finished_at``. Raises ``NotFoundError``, or ``ConflictError`` for a
        finished job."""
        if status is not None and status not in JOB_STATUSES:
            raise ValueError(f"unknown job status {status!r}")
        changes: dict[str, Any] = {
            "status": status,
            "total": total,
            "done": done,
            "stored": stored,
            "duplicates": duplicates,
            "failed": failed,
            "report": report,
        }
        with self.writing() as session:
            return self._update_job_in(session, job_id, changes)

    def _update_job_in(
        self, session: Session, job_id: str, changes: Mapping[str, Any]
    ) -> JobRecord:
        row = session.get(JobRow, job_id, with_for_update=True)
        if row is None:
            raise _not_found("job", job_id)
        if row.status in FINISHED:
            raise ConflictError(
                f"job {job_id} is {row.status} and can no longer change",
                [Problem("status", f"the job is already {row.status}")],
            )
        for name, value in changes.items():
            if value is not None:
                setattr(row, name, value)
        now = utcnow()
        row.heartbeat_at = now
        if changes.get("status") in FINISHED:
            row.finished_at = now
        session.flush()
        return _job_record(row)

    def claim_job(self, job_id: str, owner: str) -> None:
        """Give the queued job ``job_id`` to the runner ``owner`` (its heartbeat
        starts now). Raises ``NotFoundError``, or ``ConflictError`` when the job is
        not queued."""
        with self.writing() as session:
            row = _queued_job(session, job_id)
            row.owner = owner
            row.heartbeat_at = utcnow()

    def touch_jobs(self, owner: str, job_ids: Iterable[str]) -> int:
        """The heartbeat of the unfinished jobs ``job_ids`` held by ``owner``: now.
        Returns the number of jobs touched."""
        ids = list(job_ids)
        if not ids:
            return 0
        with self.writing() as session:
            result = session.execute(
                update(JobRow)
                .where(JobRow.id.in_(ids), JobRow.owner == owner, JobRow.status.in_(UNFINISHED))
                .values(heartbeat_at=utcnow())
            )
            return int(getattr(result, "rowcount", 0) or 0)

    def fail_job(self, job_id: str, reason: str) -> bool:
        """Mark the job failed with ``reason`` unless it is finished; returns whether
        it changed. Its ``total`` becomes the items counted when it was unknown, and
        its report keeps what it had, with ``error`` and ``committed``."""
        self.writable()
        if self.get_job(job_id).status in FINISHED:
            return False
        with self.writing() as session:
            row = session.get(JobRow, job_id, with_for_update=True)
            if row is None or row.status in FINISHED:
                return False
            _fail_row(row, reason, utcnow())
            return True

    def fail_orphaned_jobs(
        self,
        *,
        stale_after: float = JOB_STALE_AFTER,
        is_gone: Callable[[str | None], bool] = owner_is_gone,
    ) -> JobIds:
        """Mark failed the jobs left queued or running by a runner that is gone;
        returns their ids.

        A job is orphaned when its heartbeat is older than ``stale_after`` seconds
        (a live runner renews it every few seconds, and each batch of an import
        does), or when ``is_gone(owner)`` says its runner stopped: by default, a
        runner of this host and pid namespace whose process is not running, or
        one of this process that is not running any more. The safe rule for
        several servers on one database is the heartbeat; the owner rule makes a
        restarted server fail its own dead jobs at once. Each orphan gets the
        reason ``interrupted: the server stopped before the job finished`` (or
        ``started``, for a queued one), ``total`` the items counted, and its
        counts as they were committed. Safe to call from several processes.
        """
        self.writable()
        now = utcnow()
        limit = now - timedelta(seconds=stale_after)

        def orphans(session: Session, lock: bool) -> list[JobRow]:
            stmt = (
                select(JobRow)
                .where(JobRow.status.in_(UNFINISHED))
                .order_by(JobRow.created_at, JobRow.id)
            )
            if lock:  # another sweeper's rows are its own
                stmt = stmt.with_for_update(skip_locked=True)
            rows = session.scalars(stmt)
            return [
                row
                for row in rows
                if row.heartbeat_at is None or row.heartbeat_at < limit or is_gone(row.owner)
            ]

        with self._read() as session:
            if not orphans(session, lock=False):
                return []
        with self.writing() as session:
            failed = orphans(session, lock=True)
            for row in failed:
                when = "started" if row.status == "queued" else "finished"
                _fail_row(row, f"interrupted: the server stopped before the job {when}", now)
            return [row.id for row in failed]

    def start_job(self, job_id: str, report: dict[str, Any]) -> None:
        """Move the queued job to running, with the start of its ``report``; raises
        ``NotFoundError``, or ``ConflictError`` when the job is not queued."""
        with self.writing() as session:
            row = _queued_job(session, job_id)
            row.status = "running"
            row.report = report
            row.heartbeat_at = utcnow()

    @staticmethod
    def count_job(session: Session, job_id: str, counts: JobCounts) -> None:
        """Write a running job's counts (and heartbeat) in ``session``'s transaction;
        raises ``ConflictError`` when the job is no longer running (marked failed
        meanwhile), which rolls that transaction back."""
        result = session.execute(
            update(JobRow)
            .where(JobRow.id == job_id, JobRow.status == "running")
            .values(**counts._asdict(), heartbeat_at=utcnow())
        )
        if not getattr(result, "rowcount", 0):
            status = session.scalar(select(JobRow.status).where(JobRow.id == job_id))
            raise ConflictError(
                f"job {job_id} is {status or 'gone'}, no longer running: the import stops",
                [Problem("status", f"the job is {status or 'gone'}")],
            )

    def finish_job(
        self,
        job_id: str,
        status: JobStatus,
        counts: JobCounts,
        report: dict[str, Any],
        session: Session | None = None,
    ) -> None:
        """Finish the job with ``status``, its counts and its report (in
        ``session``'s transaction when given, else in one of its own)."""
        changes = {"status": status, **counts._asdict(), "report": report}
        if session is not None:
            self._update_job_in(session, job_id, changes)
            return
        with self.writing() as own:
            self._update_job_in(own, job_id, changes)


def _fail_row(row: JobRow, reason: str, now: datetime) -> None:
    """Mark a job row failed with ``reason`` (its counts kept as committed)."""
    row.status = "failed"
    row.finished_at = now
    if row.total is None:
        row.total = row.done
    row.report = {**(row.report or {}), "committed": row.stored > 0, "error": reason}


def _queued_job(session: Session, job_id: str) -> JobRow:
    """The queued job ``job_id``, locked for update; ``NotFoundError`` when there is
    none, ``ConflictError`` when it is not queued."""
    row = session.get(JobRow, job_id, with_for_update=True)
    if row is None:
        raise _not_found("job", job_id)
    if row.status != "queued":
        raise ConflictError(
            f"job {job_id} is {row.status}, not queued",
            [Problem("status", f"the job is {row.status}, not queued")],
        )
    return row


@lru_cache(maxsize=16)
def _candidates_select(level: str) -> Select[tuple[str, str, dict[str, Any] | None]]:
    """The read of :meth:`Repository.candidates` on the key column of ``level`` (as
    :func:`_key_column` names it), the key bound as ``key``: built once a level, not
    at every search."""
    return (
        select(DesignRow.id, DesignRow.name, DesignRow.forms)
        .where(_key_column(level) == bindparam("key"))
        .order_by(DesignRow.created_at, DesignRow.id)
    )


def _key_column(level: str) -> InstrumentedAttribute[str]:
    """The key column of a level name of :data:`KEY_COLUMNS` (or of the column's
    own name, ``topology_key``, ...); ``InvalidQueryError`` naming ``level``."""
    column = KEY_COLUMNS.get(level.removesuffix("_key"))
    if column is None:
        raise InvalidQueryError(
            f"unknown key level {level!r}",
            [Problem("level", f"expected one of {', '.join(KEY_COLUMNS)}")],
        )
    return column


def _not_found(what: str, ident: str) -> NotFoundError:
    return NotFoundError(f"no {what} with id {ident!r}", [Problem("id", f"no {what} {ident!r}")])
