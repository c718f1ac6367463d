"""Bulk imports: the pipeline from documents to committed rows, and its report.

Items stream in batches of ``batch_size``. Each batch is prepared (validated,
keyed, analysed, made rows: :func:`catalog.catalogue.entry.prepare_rows`) by the
catalogue's :class:`~catalog.catalogue.entry.Preparer`, in a pool of processes
for an import of more than one batch, which prepares the next batches while
the store writes one; the store writes a batch in three statements (one
duplicate look-up, one id check, one multi-row insert).

- ``all-or-nothing``: every item is prepared first (the rows go to a temporary
  file, not to memory); when none failed, all rows are inserted in one
  transaction and committed once, so no reader ever sees part of the import.
  One invalid item stores nothing (the items after it are only validated).
- ``per-item``: each batch is committed on its own; invalid items are reported
  and skipped. Each row is written by a single statement, so no item is ever
  half-written.

A duplicate (``dedup``) is found when its batch is written, after its analysis:
the analysis of the next batches runs meanwhile. An error after the import
started (an unreadable item, a busy database, a job marked failed meanwhile)
raises :class:`ImportInterruptedError` with the report up to then, saying what
was committed (the batches read before an unreadable item are imported).
"""

from __future__ import annotations

import itertools
import json
import tempfile
from collections.abc import Callable, Iterable, Iterator, Mapping
from dataclasses import dataclass, field
from typing import IO, Any, Literal, get_args

from sqlalchemy.exc import DBAPIError
from sqlalchemy.orm import Session

from catalog.catalogue.entry import Failure, Position, Preparer
from catalog.errors import ManipcatError, NotMigratedError, Problem
from catalog.kinematics.motion import MobilityOptions
from catalog.limits import Limits
from catalog.store.database import busy_error, is_busy
from catalog.store.errors import InvalidQueryError
from catalog.store.repository import Dedup, JobCounts, JobStatus, Pairs, Repository, RowValues

ImportMode = Literal["all-or-nothing", "per-item"]
IMPORT_MODES: tuple[str, ...] = get_args(ImportMode)


@dataclass
class ImportReport:
    """The outcome of a bulk import, filled in as it runs.

    ``total`` counts the items read; ``stored``, ``duplicates`` and ``failed``
    what became of them. ``errors`` lists each invalid item (``position``, the
    first failing ``field``, ``kind``, ``message`` and every ``problem``);
    ``duplicate_items`` each item not stored because it matches ``duplicate_of``;
    ``stored_items`` the ``id`` given to each stored item. ``committed`` says
    whether the import's writes were committed (an all-or-nothing import with a
    failing item commits nothing).
    """

    mode: ImportMode
    dedup: Dedup
    total: int = 0
    stored: int = 0
    duplicates: int = 0
    failed: int = 0
    committed: bool = False
    stored_items: list[dict[str, Any]] = field(default_factory=list)
    duplicate_items: list[dict[str, Any]] = field(default_factory=list)
    errors: list[dict[str, Any]] = field(default_factory=list)

    def fail(self, position: Position, failure: Failure | ManipcatError) -> None:
        """Count an item that failed, with why."""
        if isinstance(failure, ManipcatError):
            failure = Failure.of(failure)
        self.failed += 1
        self.errors.append(
            {
                "position": position,
                "field": failure.problems[0]["field"] if failure.problems else "",
                "kind": failure.kind,
                "message": failure.message,
                "problems": failure.problems,
            }
        )

    def duplicate(self, position: Position, of: str) -> None:
        """Count an item not stored because the design ``of`` is that design."""
        self.duplicates += 1
        self.duplicate_items.append({"position": position, "duplicate_of": of})

    def store(self, position: Position, ident: str) -> None:
        """Count an item stored as ``ident``."""
        self.stored += 1
        self.stored_items.append({"position": position, "id": ident})

    def roll_back(self) -> None:
        """Forget the stored items of a transaction that was rolled back, and the
        duplicates that matched them."""
        rolled_back = {item["id"] for item in self.stored_items}
        self.duplicate_items[:] = [
            d for d in self.duplicate_items if d["duplicate_of"] not in rolled_back
        ]
        self.duplicates = len(self.duplicate_items)
        self.stored = 0
        self.stored_items.clear()
        self.committed = False

    def counts(self, *, stored: int = 0, duplicates: int = 0, failed: int = 0) -> JobCounts:
        """The job counts of the report, with the items of a batch being written."""
        return JobCounts(
            self.total, self.stored + stored, self.duplicates + duplicates, self.failed + failed
        )

    def job_report(self) -> dict[str, Any]:
        """What a job keeps: the mode, the errors and the duplicates."""
        return {
            "mode": self.mode,
            "dedup": self.dedup,
            "committed": self.committed,
            "errors": self.errors,
            "duplicates": self.duplicate_items,
        }

    def as_dict(self) -> dict[str, Any]:
        return {
            "mode": self.mode,
            "dedup": self.dedup,
            "committed": self.committed,
            "total": self.total,
            "stored": self.stored,
            "duplicates": self.duplicates,
            "failed": self.failed,
            "stored_items": self.stored_items,
            "duplicate_items": self.duplicate_items,
            "errors": self.errors,
        }


class ImportInterruptedError(ManipcatError):
    """An import stopped by an error after it started.

    ``report`` is the :class:`ImportReport` up to the error: when
    ``report.committed`` is true the items of ``report.stored_items`` are stored
    (a per-item import commits batch by batch), else nothing of the import is.
    ``cause`` is the error. The kind is the cause's for a domain error (``busy``
    when the database's write lock was not had in time, ``invalid-input`` for an
    unreadable item, ...), else ``import-interrupted``; ``retry_after`` is the
    cause's suggested wait (seconds) or None. :meth:`as_dict` adds the report.
    """

    kind = "import-interrupted"

    def __init__(self, report: ImportReport, cause: BaseException) -> None:
        if report.committed and report.stored:
            done = f"{report.stored} designs stored and committed"
        else:
            done = "nothing committed"
        if isinstance(cause, ManipcatError):
            reason, problems = str(cause), list(cause.problems)
        else:
            reason, problems = f"{type(cause).__name__}: {cause}", []
        super().__init__(
            f"the import stopped after reading {report.total} items ({done}): {reason}", problems
        )
        self.report = report
        self.cause = cause
        if isinstance(cause, ManipcatError):
            self.kind = cause.kind
        retry_after = getattr(cause, "retry_after", None)
        self.retry_after: float | None = (
            float(retry_after) if isinstance(retry_after, int | float) else None
        )

    def as_dict(self) -> dict[str, object]:
        return {**super().as_dict(), "report": self.report.as_dict()}


# --- the import -------------------------------------------------------------------------


def _chunks(items: Iterable[Any], size: int) -> Iterator[list[Any]]:
    iterator = iter(items)
    while chunk := list(itertools.islice(iterator, size)):
        yield chunk


class _AbortError(Exception):
    """Rolls back an all-or-nothing import's transaction."""


ImportProgress = Callable[[ImportReport], None]


@dataclass(frozen=True)
class ImportRun:
    """How one import runs: where it writes, how it prepares, what it reports to."""

    store: Repository
    preparer: Preparer
    source: str | None
    options: MobilityOptions
    limits: Limits
    batch_size: int
    job_id: str | None
    progress: ImportProgress | None


def run_import(
    run: ImportRun,
    items: Iterable[tuple[Position, Mapping[str, Any]]],
    mode: ImportMode,
    dedup: Dedup,
) -> ImportReport:
    """Import ``(position, document)`` pairs (:meth:`catalog.catalogue.Catalogue.import_items`)."""
    if mode not in IMPORT_MODES:
        raise InvalidQueryError(
            f"unknown import mode {mode!r}",
            [Problem("mode", f"expected one of {', '.join(IMPORT_MODES)}")],
        )
    store, job_id = run.store, run.job_id
    store.writable()
    store.check_dedup(dedup)
    report = ImportReport(mode=mode, dedup=dedup)
    if job_id is not None:
        store.start_job(job_id, report.job_report())
    try:
        if mode == "per-item":
            _per_item(run, items, report)
            finished = False
        else:
            finished = _all_or_nothing(run, items, report)
    except Exception as exc:
        cause: BaseException = exc
        if isinstance(exc, DBAPIError) and is_busy(exc):
            cause = busy_error(store.engine, exc.orig)
        interrupted = ImportInterruptedError(report, cause)
        if job_id is not None:
            failure = report.job_report() | {"error": str(interrupted)}
            try:
                store.finish_job(job_id, "failed", report.counts(), failure)
            except Exception as finishing:  # the job is then left to the orphan sweep
                interrupted.add_note(f"job {job_id} could not be marked failed: {finishing}")
        raise interrupted from exc
    except BaseException as exc:
        if job_id is not None:
            failure = report.job_report() | {"error": f"{type(exc).__name__}: {exc}"}
            store.finish_job(job_id, "failed", report.counts(), failure)
        raise
    if job_id is not None and not finished:
        status: JobStatus = "failed" if mode == "all-or-nothing" and report.failed else "done"
        store.finish_job(job_id, status, report.counts(), report.job_report())
    return report


def _prepared(
    run: ImportRun, items: Iterable[tuple[Position, Any]], report: ImportReport
) -> Iterator[list[tuple[Position, RowValues]]]:
    """The rows of each batch, its failures reported (an all-or-nothing import
    only validates once an item failed, and hands out no rows then)."""
    batches = run.preparer.map(
        _chunks(items, run.batch_size),
        run.source,
        run.options,
        run.limits,
        validate_only=lambda: report.mode == "all-or-nothing" and report.failed > 0,
    )
    for batch, prepared in batches:
        report.total += len(batch)
        rows: list[tuple[Position, RowValues]] = []
        for position, result in prepared:
            if isinstance(result, Failure):
                report.fail(position, result)
            else:
                rows.append((position, result))
        yield rows


def _insert(
    store: Repository,
    session: Session,
    rows: list[tuple[Position, RowValues]],
    dedup: Dedup,
) -> tuple[Pairs, Pairs, list[tuple[Position, ManipcatError]]]:
    """:meth:`Repository.insert_rows`, a catalogue keyed by another algorithm failing
    each row of a topology deduplication."""
    try:
        stored, duplicates = store.insert_rows(session, rows, dedup)
    except NotMigratedError as exc:
        return [], [], [(position, exc) for position, _ in rows]
    return stored, duplicates, []


def _per_item(run: ImportRun, items: Iterable[tuple[Position, Any]], report: ImportReport) -> None:
    """Each batch committed on its own, with the job's counts."""
    store = run.store
    for rows in _prepared(run, items, report):
        if rows:
            with store.writing(lock=report.dedup != "none") as session:
                stored, duplicates, failures = _insert(store, session, rows, report.dedup)
                if run.job_id is not None:
                    counts = report.counts(
                        stored=len(stored), duplicates=len(duplicates), failed=len(failures)
                    )
                    store.count_job(session, run.job_id, counts)
            for position, ident in stored:
                report.store(position, ident)
            for position, ident in duplicates:
                report.duplicate(position, ident)
            for position, error in failures:
                report.fail(position, error)
            report.committed = report.committed or bool(stored)
        else:
            _count_progress(run, report)
        if run.progress is not None:
            run.progress(report)


def _all_or_nothing(
    run: ImportRun, items: Iterable[tuple[Position, Any]], report: ImportReport
) -> bool:
    """Every item prepared first (the rows spooled to a temporary file, not kept in
    memory), then, when none failed, all inserted in one transaction; True when it
    finished the job (in the transaction that stored the rows)."""
    with tempfile.TemporaryFile("w+", encoding="utf-8") as spool:
        for rows in _prepared(run, items, report):
            if not report.failed:
                for position, values in rows:
                    spool.write(json.dumps([position, values]) + "\n")
            _count_progress(run, report)
            if run.progress is not None:
                run.progress(report)
        if report.failed:
            return False
        spool.seek(0)
        return _insert_spooled(run, spool, report)


def _insert_spooled(run: ImportRun, spool: IO[str], report: ImportReport) -> bool:
    """Insert the spooled rows in one transaction, which also finishes the job;
    roll back on a failing item (then False) or an error (raised)."""
    store = run.store
    try:
        with store.writing(lock=report.dedup != "none") as session:
            for lines in _chunks(spool, run.batch_size):
                rows = [(position, values) for position, values in map(json.loads, lines)]
                stored, duplicates, failures = _insert(store, session, rows, report.dedup)
                for position, ident in stored:
                    report.store(position, ident)
                for position, ident in duplicates:
                    report.duplicate(position, ident)
                if failures:
                    for position, error in failures:
                        report.fail(position, error)
                    raise _AbortError
                if run.progress is not None:
                    run.progress(report)
            report.committed = True
            if run.job_id is not None:
                store.finish_job(
                    run.job_id, "done", report.counts(), report.job_report(), session=session
                )
    except _AbortError:
        report.roll_back()
        return False
    except BaseException:
        report.roll_back()
        raise
    return run.job_id is not None


def _count_progress(run: ImportRun, report: ImportReport) -> None:
    """The report's counts to the job, in a transaction of their own."""
    if run.job_id is None:
        return
    with run.store.writing() as session:
        run.store.count_job(session, run.job_id, report.counts())
