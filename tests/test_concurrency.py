"""The store under concurrent writers, crashes and read-only opens, on both databases.

Every test that takes ``url`` runs on a new SQLite file and on a new PostgreSQL
database (tests/databases.py), migrated to the newest revision. The designs are
planar serial chains whose link lengths differ, so each one is distinct; the
finite-mobility check is off, as it is not what these tests are about.
Processes are real: ``manipcat import`` runs in subprocesses, and crashes are
``SIGKILL``.
"""

from __future__ import annotations

import contextlib
import json
import os
import signal
import sqlite3
import subprocess
import sys
import textwrap
import threading
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest
from databases import DatabaseFactory, new_database, postgres_admin
from sqlalchemy import Engine, create_engine, inspect, make_url, select, text, update
from sqlalchemy.exc import DBAPIError

from catalog.catalogue import Catalogue, ImportInterruptedError
from catalog.errors import BusyError, InputFormatError, NotMigratedError, ReadOnlyError
from catalog.kinematics.motion import MobilityOptions
from catalog.store import (
    ConflictError,
    JobRunner,
    Repository,
    make_engine,
    require_migrated,
    upgrade,
)
from catalog.store.database import ADVISORY_LOCK_KEY, _writer_queue, serialised_writes
from catalog.store.jobs import new_owner, owner_is_gone
from catalog.store.models import DesignRow, JobRow, utcnow

FAST = MobilityOptions(finite=False)
ENV = {**os.environ, "MANIPCAT_FINITE_CHECK": "false"}
__all__ = ["new_database", "postgres_admin"]  # fixtures from tests/databases.py


# --- designs and databases -------------------------------------------------------------


def planar_chain(series: int, index: int) -> dict[str, Any]:
    """A planar 3R arm; (series, index) sets its first two link lengths, so every
    pair gives a distinct design."""
    lengths = [0.2 + 0.001 * series, 0.1 + 0.0005 * index]
    points = [0.0, lengths[0], lengths[0] + lengths[1]]
    links = ["L0", "L1", "L2", "L3"]
    return {
        "format": "manipcat/1",
        "name": f"Planar chain {series}-{index}",
        "base": "L0",
        "end_effector": "L3",
        "links": links,
        "joints": [
            {
                "id": f"J{k + 1}",
                "type": "R",
                "links": [links[k], links[k + 1]],
                "actuated": True,
                "axis": {"direction": [0, 0, 1], "point": [round(points[k], 6), 0, 0]},
            }
            for k in range(3)
        ],
    }


def chains(series: int, count: int) -> Iterator[tuple[int, dict[str, Any]]]:
    for index in range(count):
        yield index + 1, planar_chain(series, index)


def write_jsonl(path: Path, series: int, count: int) -> Path:
    with path.open("w", encoding="utf-8") as out:
        for _, doc in chains(series, count):
            out.write(json.dumps(doc) + "\n")
    return path


def backend(url: str) -> str:
    return make_url(url).get_backend_name()


@pytest.fixture
def url(new_database: DatabaseFactory) -> str:
    """A new, migrated database."""
    made = new_database()
    upgrade(made)
    return made


@pytest.fixture
def engine(url: str) -> Iterator[Engine]:
    made = make_engine(url)
    yield made
    made.dispose()


def stored_rows(url: str) -> tuple[int, int]:
    """(rows, distinct content hashes) of the designs table."""
    made = create_engine(url)
    try:
        with made.connect() as connection:
            rows = connection.execute(text("SELECT count(*) FROM designs")).scalar_one()
            hashes = connection.execute(
                text("SELECT count(DISTINCT content_hash) FROM designs")
            ).scalar_one()
            return int(rows), int(hashes)
    finally:
        made.dispose()


def stored_ids(engine: Engine) -> set[str]:
    with engine.connect() as connection:
        return set(connection.scalars(select(DesignRow.id)))


def cli(*args: str | Path) -> list[str]:
    return [sys.executable, "-m", "catalog.cli", *(str(a) for a in args)]


def wait_for(condition: Callable[[], bool], what: str, limit: float = 120.0) -> None:
    """Poll ``condition`` until it holds (``limit`` only guards against a hang)."""
    deadline = time.monotonic() + limit
    while not condition():
        if time.monotonic() > deadline:
            pytest.fail(f"gave up waiting for {what}")
        time.sleep(0.01)


# --- fault 1: concurrent writers, partial commits ------------------------------------------


@pytest.mark.slow
def test_eight_concurrent_per_item_imports_all_succeed_and_report_every_row(url: str) -> None:
    """Eight imports at once into one catalogue, each through its own engine and
    repository (as separate requests do): none fails, and the rows stored are
    exactly those the reports name."""
    sizes = [250 + 20 * k for k in range(8)]
    reports: dict[int, Any] = {}
    errors: list[BaseException] = []

    def run(series: int) -> None:
        engine = make_engine(url)
        try:
            repo = Catalogue(Repository(engine), workers=1, options=FAST)
            reports[series] = repo.import_items(
                chains(series, sizes[series]), mode="per-item", dedup="exact"
            )
        except BaseException as exc:  # asserted below
            errors.append(exc)
        finally:
            engine.dispose()

    threads = [threading.Thread(target=run, args=(series,)) for series in range(8)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert errors == []
    assert [reports[s].stored for s in range(8)] == sizes
    assert all(reports[s].failed == 0 and reports[s].committed for s in range(8))
    assert stored_rows(url) == (sum(sizes), sum(sizes))
    engine = make_engine(url)
    try:
        named = {item["id"] for r in reports.values() for item in r.stored_items}
        assert stored_ids(engine) == named
    finally:
        engine.dispose()


@pytest.mark.slow
def test_concurrent_cli_imports_in_separate_processes(url: str, tmp_path: Path) -> None:
    sizes = [300, 260, 280]
    files = [write_jsonl(tmp_path / f"part{k}.jsonl", k, n) for k, n in enumerate(sizes)]
    processes = [
        subprocess.Popen(
            cli("import", path, "--mode", "per-item", "--json", "--database-url", url),
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            env=ENV,
        )
        for path in files
    ]
    outputs = [process.communicate(timeout=600) for process in processes]
    for process, (_, err) in zip(processes, outputs, strict=True):
        assert process.returncode == 0, err
    reports = [json.loads(out) for out, _ in outputs]
    assert [r["stored"] for r in reports] == sizes
    assert stored_rows(url) == (sum(sizes), sum(sizes))


def unreadable_after(count: int) -> Iterator[tuple[int, dict[str, Any]]]:
    """``count`` designs, then an input error, as a stream that cannot be read on."""
    yield from chains(0, count)
    raise InputFormatError("body:251: not valid JSON", [])


def test_an_import_stopped_midway_reports_what_it_committed(engine: Engine) -> None:
    repo = Catalogue(Repository(engine), workers=1, options=FAST, batch_size=100)
    with pytest.raises(ImportInterruptedError) as caught:
        repo.import_items(unreadable_after(250), mode="per-item", dedup="exact")
    error = caught.value
    assert error.kind == "invalid-input"
    assert isinstance(error.cause, InputFormatError)
    assert "body:251: not valid JSON" in str(error)
    assert "200 designs stored and committed" in str(error)
    report = error.report
    assert (report.total, report.stored, report.committed) == (200, 200, True)
    assert stored_ids(engine) == {item["id"] for item in report.stored_items}
    assert [item["position"] for item in report.stored_items] == list(range(1, 201))
    assert error.as_dict()["report"] == report.as_dict()

    # all or nothing, the same stream commits nothing and says so
    with pytest.raises(ImportInterruptedError) as caught:
        repo.import_items(unreadable_after(250), mode="all-or-nothing", dedup="none")
    assert caught.value.report.committed is False
    assert caught.value.report.stored == 0
    assert "nothing committed" in str(caught.value)
    assert repo.store.count() == 200


class WriteLockHolder:
    """Takes the database's write lock from another connection, as another process
    would: SQLite's lock (``BEGIN IMMEDIATE``), PostgreSQL's advisory lock."""

    def __init__(self, url: str) -> None:
        self.url = url
        self.release: Callable[[], None] = lambda: None

    def take(self) -> None:
        if backend(self.url) == "sqlite":
            raw = sqlite3.connect(str(make_url(self.url).database), isolation_level=None)
            raw.execute("BEGIN IMMEDIATE")

            def release_sqlite() -> None:
                raw.execute("ROLLBACK")
                raw.close()

            self.release = release_sqlite
            return
        other = create_engine(self.url)
        connection = other.connect()
        connection.begin()
        connection.execute(text("SELECT pg_advisory_xact_lock(:key)"), {"key": ADVISORY_LOCK_KEY})

        def release_postgres() -> None:
            connection.rollback()
            connection.close()
            other.dispose()

        self.release = release_postgres


def test_a_busy_database_stops_the_import_with_what_it_committed(url: str) -> None:
    """Another writer keeps the write lock past the busy timeout: the import stops
    with ``busy`` and says that its first batch is committed."""
    holder = WriteLockHolder(url)

    def items() -> Iterator[tuple[int, dict[str, Any]]]:
        for position, doc in chains(1, 300):
            if position == 150:
                holder.take()
            yield position, doc

    engine = make_engine(url, busy_timeout=0.2)
    try:
        repo = Catalogue(Repository(engine), workers=1, options=FAST, batch_size=100)
        try:
            with pytest.raises(ImportInterruptedError) as caught:
                repo.import_items(items(), mode="per-item", dedup="exact")
        finally:
            holder.release()
        error = caught.value
        assert error.kind == "busy"
        assert isinstance(error.cause, BusyError)
        assert error.retry_after is not None
        assert error.retry_after > 0
        assert "busy timeout of 0.2 s" in str(error)
        assert (error.report.stored, error.report.committed) == (100, True)
        assert stored_ids(engine) == {item["id"] for item in error.report.stored_items}
        # and a single write that cannot have the lock is a BusyError, writing nothing
        holder.take()
        try:
            with pytest.raises(BusyError):
                repo.add(planar_chain(2, 0), dedup="exact")
        finally:
            holder.release()
        assert repo.store.count() == 100
    finally:
        engine.dispose()


def test_sqlite_writers_of_one_process_take_turns_in_order(tmp_path: Path) -> None:
    """The writers of one process on one file (each with its own engine) queue for
    the write turn and get it in the order they asked; one that waits past its
    busy timeout gets ``busy``."""
    url = f"sqlite:///{tmp_path / 'turns.db'}"
    upgrade(url)
    engines = [make_engine(url) for _ in range(3)]
    hasty = make_engine(url, busy_timeout=0.2)
    queue = _writer_queue(engines[0])
    assert queue is not None
    assert _writer_queue(hasty) is queue  # one queue per file, whatever the engine
    order: list[int] = []

    def write(k: int) -> None:
        with serialised_writes(engines[k]):
            order.append(k)

    def queued(n: int) -> Callable[[], bool]:
        return lambda: len(queue._waiters) == n

    try:
        with serialised_writes(engines[0]):
            threads = [threading.Thread(target=write, args=(k,)) for k in (2, 1)]
            for waiting, thread in enumerate(threads, start=1):  # asking in this order
                thread.start()
                wait_for(queued(waiting), "the writer to queue")
            with pytest.raises(BusyError), serialised_writes(hasty):
                pass
            order.append(0)
        for thread in threads:
            thread.join()
        assert order == [0, 2, 1]
    finally:
        for engine in [*engines, hasty]:
            engine.dispose()


def test_a_job_counts_what_its_import_committed(engine: Engine) -> None:
    repo = Catalogue(Repository(engine), workers=1, options=FAST, batch_size=100)
    job = repo.store.create_job("import")
    with pytest.raises(ImportInterruptedError):
        repo.import_items(unreadable_after(250), mode="per-item", dedup="none", job_id=job)
    record = repo.store.get_job(job)
    assert record.status == "failed"
    assert (record.done, record.stored) == (200, 200) == (repo.store.count(), repo.store.count())
    assert record.report is not None
    assert record.report["committed"] is True
    assert "body:251: not valid JSON" in record.report["error"]


def test_an_import_stops_when_its_job_was_failed_meanwhile(engine: Engine) -> None:
    """A job that the orphan sweep (or anyone) marked failed stops its import at
    the next batch, which is rolled back: the job's counts stay what is stored."""
    repo = Catalogue(Repository(engine), workers=1, options=FAST, batch_size=100)
    job = repo.store.create_job("import")

    def items() -> Iterator[tuple[int, dict[str, Any]]]:
        for position, doc in chains(3, 300):
            if position == 150:
                repo.store.fail_job(job, "interrupted: the server stopped before the job finished")
            yield position, doc

    with pytest.raises(ImportInterruptedError) as caught:
        repo.import_items(items(), mode="per-item", dedup="none", job_id=job)
    assert isinstance(caught.value.cause, ConflictError)
    assert caught.value.report.stored == 100
    record = repo.store.get_job(job)
    assert (record.status, record.stored) == ("failed", 100)
    assert repo.store.count() == 100


# --- crashes: kill -9 of CLI imports ----------------------------------------------------


class Probe:
    """Looks at a database from outside while another process writes it, on one
    connection kept open (a new one per look would slow the writer down)."""

    def __init__(self, url: str) -> None:
        self.url = url
        self.sqlite: sqlite3.Connection | None = None
        self.engine: Engine | None = None
        if backend(url) == "sqlite":
            self.sqlite = sqlite3.connect(
                str(make_url(url).database), timeout=0, isolation_level=None
            )
        else:
            self.engine = create_engine(url, isolation_level="AUTOCOMMIT")

    def rows(self) -> int:
        if self.sqlite is not None:
            return int(self.sqlite.execute("SELECT count(*) FROM designs").fetchone()[0])
        assert self.engine is not None
        with self.engine.connect() as connection:
            return int(connection.execute(text("SELECT count(*) FROM designs")).scalar_one())

    def writing(self) -> bool:
        """Whether a write transaction is open (SQLite: the write lock is taken;
        PostgreSQL: a session holds a transaction id)."""
        if self.sqlite is not None:
            try:
                self.sqlite.execute("BEGIN IMMEDIATE")
            except sqlite3.OperationalError:
                return True
            self.sqlite.execute("ROLLBACK")
            return False
        assert self.engine is not None
        with self.engine.connect() as connection:
            writers = connection.execute(
                text(
                    "SELECT count(*) FROM pg_stat_activity WHERE datname = current_database() "
                    "AND pid <> pg_backend_pid() AND backend_xid IS NOT NULL"
                )
            ).scalar_one()
            return int(writers) > 0

    def inserting(self) -> bool:
        """Whether a write transaction that has written rows is open: on SQLite its
        pages reach the write-ahead log before it commits (a migration check that
        writes nothing leaves the log empty)."""
        if self.sqlite is not None:
            wal = Path(f"{make_url(self.url).database}-wal")
            if not wal.is_file() or wal.stat().st_size == 0:
                return False
        return self.writing()

    def close(self) -> None:
        if self.sqlite is not None:
            self.sqlite.close()
        if self.engine is not None:
            self.engine.dispose()


def integrity(url: str) -> str:
    if backend(url) != "sqlite":
        return "ok"
    raw = sqlite3.connect(str(make_url(url).database))
    try:
        return ", ".join(row[0] for row in raw.execute("PRAGMA integrity_check"))
    finally:
        raw.close()


@pytest.mark.slow
@pytest.mark.parametrize("mode", ["per-item", "all-or-nothing"])
def test_a_killed_cli_import_loses_nothing_committed(url: str, tmp_path: Path, mode: str) -> None:
    """``manipcat import`` killed with SIGKILL while it writes: the catalogue is
    intact, holds whole batches (per item) or nothing (all or nothing), and running
    the import again reaches every design exactly once."""
    total = 1000
    path = write_jsonl(tmp_path / "designs.jsonl", 7, total)
    args = cli("import", path, "--mode", mode, "--json", "--database-url", url)
    probe = Probe(url)
    process = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=ENV)
    try:
        if mode == "per-item":
            wait_for(
                lambda: process.poll() is not None or probe.rows() >= 200,
                "the first batches to be committed",
            )
            for _ in range(200):  # a moment when a batch is being written, if one comes
                if probe.writing():
                    break
        else:
            wait_for(
                lambda: process.poll() is not None or probe.inserting(),
                "the insert transaction",
            )
        still_running = process.poll() is None
        process.send_signal(signal.SIGKILL)
    finally:
        process.kill()
        process.wait()
        probe.close()
    assert still_running, "the import finished before it could be killed"
    assert integrity(url) == "ok"
    rows, distinct = stored_rows(url)
    assert rows == distinct
    if mode == "per-item":
        assert 200 <= rows < total
        assert rows % 100 == 0  # whole batches, never part of one
    else:
        assert rows in (0, total)

    again = subprocess.run(args, capture_output=True, text=True, env=ENV, timeout=600)
    assert again.returncode == 0, again.stderr
    report = json.loads(again.stdout)
    assert (report["stored"], report["duplicates"]) == (total - rows, rows)
    assert stored_rows(url) == (total, total)


def free_port() -> int:
    import socket

    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        port: int = probe.getsockname()[1]
        return port


def start_server(url: str) -> tuple[subprocess.Popen[bytes], str]:
    """``manipcat serve`` on ``url`` in a process of its own; its base URL once it answers."""
    import httpx

    port = free_port()
    env = {**ENV, "MANIPCAT_SEED_ON_START": "false"}
    process = subprocess.Popen(
        cli("serve", "--port", str(port), "--database-url", url),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        env=env,
    )
    base = f"http://127.0.0.1:{port}"

    def answers() -> bool:
        if process.poll() is not None:
            pytest.fail("the server stopped on start")
        try:
            return httpx.get(f"{base}/health", timeout=2).status_code == 200
        except httpx.HTTPError:
            return False

    wait_for(answers, "the server to start")
    return process, base


@pytest.mark.slow
def test_a_server_killed_mid_import_loses_nothing_committed(url: str, tmp_path: Path) -> None:
    """The server killed with SIGKILL while a per-item import writes: the catalogue is
    intact and holds whole batches; the same import again reaches every design once."""
    import httpx

    total = 1000
    body = write_jsonl(tmp_path / "designs.jsonl", 8, total).read_bytes()
    headers = {"content-type": "application/x-ndjson"}
    params = {"mode": "per-item"}
    process, base = start_server(url)
    probe = Probe(url)
    try:

        def post() -> None:
            with contextlib.suppress(httpx.HTTPError):  # the server is killed under it
                httpx.post(
                    f"{base}/designs/import",
                    content=body,
                    headers=headers,
                    params=params,
                    timeout=600,
                )

        poster = threading.Thread(target=post)
        poster.start()
        wait_for(lambda: probe.rows() >= 200, "the first batches to be committed")
        still_running = poster.is_alive()
        process.send_signal(signal.SIGKILL)
        process.wait()
        poster.join(60)
    finally:
        process.kill()
        process.wait()
        probe.close()
    assert still_running, "the import finished before the server could be killed"
    assert integrity(url) == "ok"
    rows, distinct = stored_rows(url)
    assert rows == distinct
    assert 200 <= rows < total
    assert rows % 100 == 0  # whole batches, never part of one

    process, base = start_server(url)
    try:
        again = httpx.post(
            f"{base}/designs/import", content=body, headers=headers, params=params, timeout=600
        )
    finally:
        process.kill()
        process.wait()
    assert again.status_code == 200, again.text[:300]
    report = again.json()
    assert (report["stored"], report["duplicates"]) == (total - rows, rows)
    assert stored_rows(url) == (total, total)


# --- fault 2: jobs left running by a dead process ------------------------------------------

RUN_A_JOB = textwrap.dedent(
    """
    import sys, time
    from pathlib import Path
    from catalog.io.bulk import iter_paths
    from catalog.kinematics.motion import MobilityOptions
    from catalog.catalogue import Catalogue
    from catalog.store import JobRunner, Repository, make_engine

    url, path = sys.argv[1], Path(sys.argv[2])
    repo = Catalogue(Repository(make_engine(url)), workers=1, options=MobilityOptions(finite=False))
    runner = JobRunner(repo.store, max_workers=1, max_queued=1)
    job, waiting = repo.store.create_job("import"), repo.store.create_job("import")
    runner.submit(job, lambda: repo.import_items(
        iter_paths([path]), mode="per-item", dedup="exact", job_id=job))
    runner.submit(waiting, lambda: None)
    print(job, waiting, flush=True)
    time.sleep(600)
    """
)


def test_jobs_of_a_killed_server_are_failed_with_their_counts(
    url: str, engine: Engine, tmp_path: Path
) -> None:
    path = write_jsonl(tmp_path / "designs.jsonl", 4, 3000)
    repo = Catalogue(Repository(engine), workers=1, options=FAST)
    with subprocess.Popen(
        [sys.executable, "-c", RUN_A_JOB, url, str(path)],
        stdout=subprocess.PIPE,
        text=True,
        env=ENV,
    ) as process:
        try:
            assert process.stdout is not None
            job, waiting = process.stdout.readline().split()
            wait_for(lambda: repo.store.get_job(job).stored >= 200, "the job to store two batches")
            process.send_signal(signal.SIGKILL)
        finally:
            process.kill()
            process.wait()
    assert repo.store.get_job(job).status == "running"
    assert repo.store.get_job(waiting).status == "queued"

    assert sorted(repo.store.fail_orphaned_jobs()) == sorted([job, waiting])
    record = repo.store.get_job(job)
    assert record.status == "failed"
    assert record.finished_at is not None
    assert record.report is not None
    assert record.report["error"] == "interrupted: the server stopped before the job finished"
    assert record.report["committed"] is True
    assert record.report["mode"] == "per-item"
    assert record.total == record.done
    assert record.stored == repo.store.count()  # counted in the transactions that stored them
    assert record.stored % 100 == 0
    queued = repo.store.get_job(waiting)
    assert queued.status == "failed"
    assert queued.report is not None
    assert queued.report["error"] == "interrupted: the server stopped before the job started"
    assert (queued.total, queued.stored, queued.report["committed"]) == (0, 0, False)
    assert repo.store.fail_orphaned_jobs() == []


def test_which_jobs_are_orphans(url: str, engine: Engine) -> None:
    """The heartbeat rule (stale after ``stale_after``) holds everywhere; the owner
    rule fails at once the jobs of a dead process of this host, and of a runner of
    this process that stopped."""
    repo = Catalogue(Repository(engine), workers=1, options=FAST)
    # a live runner of this process; on a read-only engine it sweeps nothing itself
    viewer = make_engine(url, read_only=True)
    runner = JobRunner(Repository(viewer))
    try:
        dead_pid = subprocess.Popen([sys.executable, "-c", "pass"])
        dead_pid.wait()
        parts = new_owner().split("/")
        parts[2] = str(dead_pid.pid)
        dead_owner = "/".join(parts)
        elsewhere_owner = "another-host/pid:[4026531836]/4242/0123456789ab"

        live = repo.store.create_job()
        repo.store.claim_job(live, runner.owner)
        stale = repo.store.create_job()
        repo.store.claim_job(stale, runner.owner)
        elsewhere = repo.store.create_job(owner=elsewhere_owner)
        dead = repo.store.create_job(owner=dead_owner)
        stopped = repo.store.create_job(owner=new_owner())  # a runner of this process, not live
        unclaimed = repo.store.create_job()
        with engine.begin() as connection:
            connection.execute(
                update(JobRow)
                .where(JobRow.id == stale)
                .values(heartbeat_at=utcnow().replace(year=2000))
            )
            connection.execute(
                update(JobRow).where(JobRow.id == dead).values(status="running", done=7, stored=5)
            )

        assert owner_is_gone(dead_owner)
        assert owner_is_gone(new_owner())
        assert not owner_is_gone(runner.owner)
        assert not owner_is_gone(elsewhere_owner)
        assert not owner_is_gone(None)

        assert sorted(repo.store.fail_orphaned_jobs()) == sorted([stale, dead, stopped])
        for kept in (live, elsewhere, unclaimed):
            assert repo.store.get_job(kept).status == "queued"
        record = repo.store.get_job(dead)
        assert record.report is not None
        assert (record.status, record.total, record.stored) == ("failed", 7, 5)
        assert record.report == {
            "committed": True,
            "error": "interrupted: the server stopped before the job finished",
        }
        # a heartbeat older than stale_after catches the jobs of other hosts too
        assert sorted(repo.store.fail_orphaned_jobs(stale_after=0)) == sorted(
            [live, elsewhere, unclaimed]
        )
    finally:
        runner.shutdown()
        viewer.dispose()
    assert owner_is_gone(runner.owner)  # once shut down, its jobs are orphans at once


# --- fault 3: a bounded job runner -------------------------------------------------------


class Gate:
    """Work for a job that waits for the gate to open, then imports ``count`` designs."""

    def __init__(self, repo: Catalogue) -> None:
        self.repo = repo
        self.open = threading.Event()
        self.lock = threading.Lock()
        self.active = 0
        self.peak = 0

    def work(self, job: str, series: int, count: int = 3) -> Callable[[], object]:
        def run() -> object:
            with self.lock:
                self.active += 1
                self.peak = max(self.peak, self.active)
            try:
                self.open.wait(60)
                return self.repo.import_items(
                    chains(series, count), mode="per-item", dedup="none", job_id=job
                )
            finally:
                with self.lock:
                    self.active -= 1

        return run


@pytest.fixture
def repo(engine: Engine) -> Catalogue:
    return Catalogue(Repository(engine), workers=1, options=FAST)


def finish(repo: Catalogue, jobs: list[str]) -> None:
    """Wait for the jobs to finish."""
    wait_for(
        lambda: all(repo.store.get_job(job).status in ("done", "failed") for job in jobs),
        "the jobs to finish",
    )


def test_the_job_runner_refuses_work_past_its_queue(repo: Catalogue) -> None:
    gate = Gate(repo)
    runner = JobRunner(repo.store, max_workers=1, max_queued=1)
    try:
        first, second, third = (
            repo.store.create_job(),
            repo.store.create_job(),
            repo.store.create_job(),
        )
        runner.submit(first, gate.work(first, 1))
        wait_for(lambda: runner.running == [first], "the first job to start")
        runner.submit(second, gate.work(second, 2))
        with pytest.raises(BusyError) as caught:
            runner.submit(third, gate.work(third, 3))
        assert caught.value.kind == "busy"
        assert caught.value.retry_after > 0
        assert "the job queue is full (1 jobs running, 1 waiting)" in str(caught.value)
        refused = repo.store.get_job(third)
        assert refused.status == "failed"
        assert refused.report is not None
        assert refused.report["error"].startswith("refused: the job queue is full")
        assert runner.queued == [second]
        assert repo.store.get_job(second).status == "queued"
        assert repo.store.get_job(second).owner == runner.owner
        gate.open.set()
        finish(repo, [first, second])
    finally:
        gate.open.set()
        runner.shutdown(wait=True)
    for job in (first, second):
        record = repo.store.get_job(job)
        assert (record.status, record.stored) == ("done", 3)


def test_the_job_runner_runs_at_most_max_workers_at_once(repo: Catalogue) -> None:
    gate = Gate(repo)
    runner = JobRunner(repo.store, max_workers=2, max_queued=8)
    jobs = [repo.store.create_job() for _ in range(5)]
    try:
        for series, job in enumerate(jobs):
            runner.submit(job, gate.work(job, series))
        wait_for(lambda: len(runner.running) == 2, "two jobs to start")
        assert runner.queued == jobs[2:]
        assert [repo.store.get_job(job).status for job in jobs[2:]] == ["queued"] * 3
        gate.open.set()
        finish(repo, jobs)
    finally:
        gate.open.set()
        runner.shutdown(wait=True)
    assert gate.peak == 2
    assert [repo.store.get_job(job).status for job in jobs] == ["done"] * 5
    assert repo.store.count() == 15


def test_the_job_runner_fails_a_job_whose_work_raises(repo: Catalogue) -> None:
    runner = JobRunner(repo.store, max_workers=1, max_queued=4)
    broken, silent, interrupted = (
        repo.store.create_job(),
        repo.store.create_job(),
        repo.store.create_job(),
    )

    def boom() -> None:
        raise RuntimeError("the disk is full")

    try:
        runner.submit(broken, boom)
        runner.submit(silent, lambda: None)
        runner.submit(
            interrupted,
            lambda: repo.import_items(
                unreadable_after(250), mode="per-item", dedup="none", job_id=interrupted
            ),
        )
        finish(repo, [broken, silent, interrupted])
    finally:
        runner.shutdown(wait=True)
    errors = {}
    for job in (broken, silent, interrupted):
        record = repo.store.get_job(job)
        assert record.status == "failed"
        assert record.report is not None
        errors[job] = record.report["error"]
    assert errors[broken] == "RuntimeError: the disk is full"
    assert errors[silent] == "the job's work ended without finishing the job"
    assert "body:251: not valid JSON" in errors[interrupted]
    assert repo.store.get_job(interrupted).stored == 100 * (250 // 100) == repo.store.count()


def test_shutting_the_job_runner_down_fails_the_waiting_jobs(repo: Catalogue) -> None:
    gate = Gate(repo)
    runner = JobRunner(repo.store, max_workers=1, max_queued=4)
    first, second, third, late = (repo.store.create_job() for _ in range(4))
    try:
        runner.submit(first, gate.work(first, 1))
        wait_for(lambda: runner.running == [first], "the first job to start")
        runner.submit(second, gate.work(second, 2))
        runner.submit(third, gate.work(third, 3))
        assert runner.shutdown(wait=False) == [second, third]
        for job in (second, third):
            record = repo.store.get_job(job)
            assert record.status == "failed"
            assert record.report is not None
            assert record.report["error"] == (
                "interrupted: the server stopped before the job started"
            )
        with pytest.raises(BusyError, match="the server is stopping"):
            runner.submit(late, gate.work(late, 4))
        assert repo.store.get_job(late).status == "failed"
    finally:
        gate.open.set()
        runner.shutdown(wait=True)
    assert repo.store.get_job(first).status == "done"
    assert repo.store.count() == 3


# --- fault 4: read-only opens write nothing ------------------------------------------------


def snapshot(folder: Path) -> dict[str, tuple[bytes, int]]:
    """Every file of ``folder``: its bytes and modification time."""
    return {p.name: (p.read_bytes(), p.stat().st_mtime_ns) for p in sorted(folder.iterdir())}


def refuses_writes(engine: Engine) -> None:
    repo = Catalogue(Repository(engine), workers=1, options=FAST)
    assert repo.store.read_only
    with pytest.raises(ReadOnlyError):
        repo.add(planar_chain(0, 0))
    with pytest.raises(ReadOnlyError):
        repo.store.create_job()
    with pytest.raises(ReadOnlyError):
        repo.store.fail_orphaned_jobs(stale_after=0)
    with pytest.raises(ReadOnlyError):
        upgrade(engine)
    JobRunner(repo.store).shutdown()  # no heartbeat, no sweep: nothing written


@pytest.mark.parametrize("start", ["missing", "empty"])
def test_a_read_only_open_of_a_new_sqlite_file_writes_nothing(tmp_path: Path, start: str) -> None:
    path = tmp_path / "catalog.db"
    if start == "empty":
        path.write_bytes(b"")
    before = snapshot(tmp_path)
    engine = make_engine(f"sqlite:///{path}", read_only=True)
    try:
        with pytest.raises(NotMigratedError) as caught:
            require_migrated(engine)
        assert caught.value.kind == "not-migrated"
        assert "run `manipcat db upgrade`" in str(caught.value)
        refuses_writes(engine)
    finally:
        engine.dispose()
    assert snapshot(tmp_path) == before


def test_a_read_only_open_of_a_sqlite_catalogue_reads_and_changes_no_byte(tmp_path: Path) -> None:
    url = f"sqlite:///{tmp_path / 'catalog.db'}"
    upgrade(url)
    writable = make_engine(url)
    Catalogue(Repository(writable), workers=1, options=FAST).import_items(
        chains(0, 5), mode="per-item"
    )
    writable.dispose()
    before = snapshot(tmp_path)["catalog.db"]
    engine = make_engine(url, read_only=True)
    try:
        require_migrated(engine)
        repo = Repository(engine)
        assert repo.count() == 5
        assert [r.name for r in repo.list()[0]] == [f"Planar chain 0-{i}" for i in range(5)]
        refuses_writes(engine)
        with pytest.raises(DBAPIError, match="readonly"), engine.begin() as connection:
            connection.execute(text("DELETE FROM designs"))
    finally:
        engine.dispose()
    assert snapshot(tmp_path)["catalog.db"] == before

    # a catalogue at an older revision is named as such
    old = tmp_path / "old.db"
    upgrade(f"sqlite:///{old}", "0001")
    engine = make_engine(f"sqlite:///{old}", read_only=True)
    try:
        with pytest.raises(NotMigratedError, match="is at revision 0001"):
            require_migrated(engine)
    finally:
        engine.dispose()


@pytest.fixture
def empty_postgres(postgres_admin: Engine) -> Iterator[str]:
    name = f"manipcat_test_{os.getpid()}_{time.monotonic_ns()}"
    with postgres_admin.connect() as connection:
        connection.execute(text(f'CREATE DATABASE "{name}"'))
    yield postgres_admin.url.set(database=name).render_as_string(hide_password=False)
    with postgres_admin.connect() as connection:
        connection.execute(text(f'DROP DATABASE IF EXISTS "{name}" WITH (FORCE)'))


def test_a_read_only_open_of_postgresql_writes_nothing(empty_postgres: str) -> None:
    engine = make_engine(empty_postgres, read_only=True)
    try:
        with pytest.raises(NotMigratedError, match="not migrated"):
            require_migrated(engine)
        refuses_writes(engine)
        with pytest.raises(DBAPIError, match="read-only transaction"), engine.begin() as c:
            c.execute(text("CREATE TABLE intruder (x integer)"))
    finally:
        engine.dispose()
    writable = make_engine(empty_postgres)
    try:
        assert inspect(writable).get_table_names() == []
        upgrade(writable)
        Catalogue(Repository(writable), workers=1, options=FAST).import_items(
            chains(0, 3), mode="per-item"
        )
    finally:
        writable.dispose()
    engine = make_engine(empty_postgres, read_only=True)
    try:
        require_migrated(engine)
        assert Repository(engine).count() == 3
        with pytest.raises(DBAPIError, match="read-only transaction"), engine.begin() as c:
            c.execute(text("DELETE FROM designs"))
    finally:
        engine.dispose()
