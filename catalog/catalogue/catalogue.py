"""The :class:`Catalogue`: a store with the catalogue's work on top of it."""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator, Mapping
from pathlib import Path
from typing import Any, NamedTuple

from catalog.catalogue.entry import (
    Position,
    Preparer,
    analysed,
    keyed_entry,
    rekeyed_row,
    row_values,
)
from catalog.catalogue.imports import (
    ImportMode,
    ImportProgress,
    ImportReport,
    ImportRun,
    run_import,
)
from catalog.catalogue.search import find_isomorphic
from catalog.errors import DesignError, ManipcatError, Problem
from catalog.io.documents import read_documents
from catalog.isomorphism import Mapping_
from catalog.kinematics.motion import MobilityOptions
from catalog.limits import DEFAULT_LIMITS, Limits
from catalog.model import Design
from catalog.parallel import Executor, LocalExecutor
from catalog.settings import Settings
from catalog.store.repository import DERIVED, Candidate, Dedup, Repository


class Added(NamedTuple):
    """What :meth:`Catalogue.add` did: ``(id, None)`` when it stored a new design,
    ``(existing id, existing id)`` when deduplication found it already stored."""

    id: str
    duplicate_of: str | None


class Catalogue:
    """The catalogue's work on a store (:class:`~catalog.store.Repository`): storing a
    document as an entry, bulk imports, rekeying, seeding and the isomorphism search.

    ``options`` and ``limits`` are the defaults for analysis and document size;
    ``time_budget`` bounds each search (seconds); ``batch_size`` is the number of
    items per batch of an import or rekey; ``workers`` the processes that
    prepare the batches of an import (None: one a core; 1: none, in the calling
    thread). Reads go to :attr:`store`. :meth:`close` stops the workers.
    """

    def __init__(
        self,
        store: Repository,
        *,
        options: MobilityOptions | None = None,
        limits: Limits = DEFAULT_LIMITS,
        time_budget: float = 5.0,
        batch_size: int = 100,
        workers: int | None = None,
    ) -> None:
        if batch_size < 1:
            raise ValueError("batch_size must be at least 1")
        self.store = store
        self.options = options if options is not None else MobilityOptions()
        self.limits = limits
        self.time_budget = time_budget
        self.batch_size = batch_size
        self.preparer = Preparer(workers)

    @classmethod
    def of_settings(cls, store: Repository, settings: Settings) -> Catalogue:
        """The catalogue with the settings' analysis options, limits, search budget,
        import batch and workers (the CLI's and the service's)."""
        return cls(
            store,
            options=settings.mobility_options,
            limits=settings.limits,
            time_budget=settings.search_time_budget,
            batch_size=settings.import_batch,
            workers=settings.import_workers,
        )

    def close(self) -> None:
        """Stop the import workers (a later import starts them again)."""
        self.preparer.close()

    def __enter__(self) -> Catalogue:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # one design

    def add(
        self,
        document: Mapping[str, Any],
        *,
        source: str | None = None,
        options: MobilityOptions | None = None,
        limits: Limits | None = None,
        dedup: Dedup = "none",
    ) -> Added:
        """Validate, analyse and store one document.

        Returns ``(id, None)``, or ``(existing, existing)`` when ``dedup`` finds the
        design already stored (nothing is written then; the analysis is not paid
        for). Raises ``DesignError`` or ``LimitExceededError`` for an invalid
        document, writing nothing.
        """
        store = self.store
        store.writable()
        store.check_dedup(dedup)
        entry = keyed_entry(document, source=source, limits=limits or self.limits)
        if dedup != "none":
            probe = {"content_hash": entry.content_hash, "topology_key": entry.keys["topology"]}
            existing = store.duplicate_of(probe, dedup)
            if existing is not None:
                return Added(existing, existing)
        values = row_values(analysed(entry, options or self.options))
        with store.writing(lock=dedup != "none") as session:
            stored, duplicates = store.insert_rows(session, [(0, values)], dedup)
        if duplicates:
            return Added(duplicates[0][1], duplicates[0][1])
        return Added(stored[0][1], None)

    # bulk import

    def import_items(
        self,
        items: Iterable[tuple[Position, Mapping[str, Any]]],
        *,
        mode: ImportMode = "all-or-nothing",
        dedup: Dedup = "exact",
        source: str | None = None,
        options: MobilityOptions | None = None,
        limits: Limits | None = None,
        job_id: str | None = None,
        progress: ImportProgress | None = None,
    ) -> ImportReport:
        """Import ``(position, document)`` pairs, streaming, in batches
        (:mod:`catalog.catalogue.imports`).

        Each stored row's ``source`` is ``source#position`` (or the position alone).
        With ``dedup`` ``exact`` or ``topology``, importing the same items again
        stores nothing. ``job_id`` (from ``store.create_job``) gets the counts
        after each batch, in the transaction that stores the batch, and the
        report at the end; ``progress`` is called with the report after each
        batch (it must not write to the database: an all-or-nothing import holds
        the write lock while it inserts).

        An error after the import started raises
        :class:`~catalog.catalogue.imports.ImportInterruptedError` with the report
        up to then, saying what was committed; the job is marked failed with it.
        """
        run = ImportRun(
            store=self.store,
            preparer=self.preparer,
            source=source,
            options=options or self.options,
            limits=limits or self.limits,
            batch_size=self.batch_size,
            job_id=job_id,
            progress=progress,
        )
        return run_import(run, items, mode, dedup)

    def seed(self, folder: str | Path, *, only_if_empty: bool = False) -> int:
        """Load ``folder/*.yaml`` (all or nothing, exact deduplication); returns the
        number of designs stored. Seeding again stores nothing; with
        ``only_if_empty`` a catalogue that holds any design is left alone.
        Raises ``DesignError`` naming every invalid seed."""
        self.store.writable()
        if only_if_empty and self.store.count() > 0:
            return 0
        paths = sorted(Path(folder).glob("*.yaml"))

        def items() -> Iterator[tuple[Position, Any]]:
            for path in paths:
                for where, data in read_documents(path):
                    yield f"seeds/{Path(where).name}", data

        report = self.import_items(items(), mode="all-or-nothing", dedup="exact")
        if report.failed:
            problems: list[Problem] = []
            for error in report.errors:
                where = str(error["position"])
                for p in error["problems"] or [{"field": "", "message": error["message"]}]:
                    name = f"{where}:{p['field']}" if p["field"] else where
                    problems.append(Problem(name, p["message"]))
            raise DesignError(problems, str(folder))
        return report.stored

    # after a library upgrade

    def rekey(
        self,
        progress: Callable[[int, int], None] | None = None,
        *,
        options: MobilityOptions | None = None,
        limits: Limits | None = None,
        on_error: Callable[[str, ManipcatError], None] | None = None,
        reanalyse: bool = True,
        executor: Executor | None = None,
    ) -> int:
        """Recompute every row's canonical JSON, content hash, keys, forms, analysis
        and classification from its document (after a library upgrade); returns
        the number of rows that changed. ``reanalyse=False`` keeps each row's
        stored analysis (a change of the keys alone); the classes are derived
        from it again.

        Each page of rows is worked out by ``executor`` (this process when none:
        :mod:`catalog.parallel`; the machine's process pool or a Dask cluster),
        and committed one by one (re-running is harmless). A document the library
        now rejects is passed to ``on_error(id, error)`` and left as it is; without
        ``on_error`` the error is raised. ``progress(done, total)`` is called after
        each page.
        """
        store = self.store
        store.writable()
        opts = options or self.options
        lim = limits or self.limits
        work = executor or LocalExecutor(1)
        total = store.count()
        changed = done = 0
        for rows in store.pages_by_id(self.batch_size):
            tasks = [
                (row["id"], row["document"], opts, lim, None if reanalyse else row["analysis"])
                for row in rows
            ]
            updates = []
            for row, (ident, fresh, error) in zip(rows, work.map(rekeyed_row, tasks), strict=True):
                if error is not None:
                    if on_error is None:
                        raise error
                    on_error(ident, error)
                    continue
                assert fresh is not None
                differing = {k: fresh[k] for k in DERIVED if row[k] != fresh[k]}
                if differing:
                    updates.append((ident, differing))
            if updates:
                changed += store.update_rows(updates)
            done += len(rows)
            if progress is not None:
                progress(done, total)
        return changed

    # search

    def find(
        self,
        design: Design,
        level: str = "topology",
        *,
        actuation: bool = True,
        time_budget: float | None = None,
    ) -> list[tuple[Candidate, Mapping_]]:
        """Stored designs isomorphic to ``design`` at ``level`` (``composition`` or
        ``topology``, with or without actuation), oldest first, with the mappings
        (query -> stored); ``time_budget`` defaults to the catalogue's
        (:func:`catalog.catalogue.search.find_isomorphic`)."""
        budget = self.time_budget if time_budget is None else time_budget
        return find_isomorphic(self.store, design, level, actuation=actuation, time_budget=budget)
