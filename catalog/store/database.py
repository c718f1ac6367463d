"""Engines and migrations.

The library reads no environment: callers pass a database URL (the CLI and the
service take it from their settings; :func:`default_url` is the documented
default, a SQLite file in the working directory).

- SQLite: every connection gets a busy timeout, WAL journal mode and foreign
  keys, set by a ``connect`` listener. The driver's own transaction handling is
  switched off and the engine emits ``BEGIN`` itself, ``BEGIN IMMEDIATE`` on
  connections marked for writing (:data:`WRITE`), so that a read-then-write
  transaction (look for a duplicate, then insert) holds the write lock from its
  first statement. ``BEGIN IMMEDIATE`` and ``COMMIT`` answered "database is
  locked" before the busy timeout ran out are tried again with backoff until it
  does; then :class:`~catalog.errors.BusyError` is raised.
- Writers of one process are queued on one lock per SQLite file
  (:func:`serialised_writes`, first come first served), so that the threads of
  a process never race each other for the file's lock; writers of other
  processes wait in SQLite's busy handler.
- PostgreSQL: ``postgresql://`` URLs are served through psycopg 3
  (``postgresql+psycopg://``). Writers run concurrently; the deduplicating ones
  and migrations take an advisory lock, waited for at most the busy timeout.
- Read-only engines (``read_only=True``) never write: SQLite files are opened
  with ``mode=ro`` (a missing file is not created), PostgreSQL sessions with
  ``default_transaction_read_only``. :func:`require_migrated` checks such a
  catalogue without writing.

:func:`upgrade` applies the Alembic migrations of ``migrations/`` (located from
the package, so it works from any working directory of a checkout or an editable
install); :func:`check` compares the models with the migrated database, as
``alembic check`` does.
"""

from __future__ import annotations

import os
import random
import sqlite3
import threading
import time
from collections import deque
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any
from urllib.parse import quote

from alembic import command
from alembic.autogenerate import compare_metadata
from alembic.config import Config
from alembic.runtime.migration import MigrationContext
from alembic.script import ScriptDirectory
from sqlalchemy import Connection, Engine, create_engine, event, inspect, make_url, text
from sqlalchemy.engine import URL
from sqlalchemy.exc import DBAPIError

from catalog.errors import BusyError, NotMigratedError, Problem, ReadOnlyError
from catalog.store.models import metadata

DEFAULT_SQLITE_FILE = "manipcat.db"
#: seconds a write waits for the database's write lock (and, on SQLite, as long
#: again for the writers of its own process) before it fails with BusyError
DEFAULT_BUSY_TIMEOUT = 30.0

#: execution option marking a connection whose transactions write
WRITE = "manipcat_write"
#: engine execution options: the busy timeout (seconds) and read-only mode
BUSY_TIMEOUT = "manipcat_busy_timeout"
READ_ONLY = "manipcat_read_only"

#: the key of the PostgreSQL advisory lock that serialises migrations and
#: deduplicating writes
ADVISORY_LOCK_KEY = 0x6D616E6970  # "manip"

#: SQLite's primary result codes for a lock held elsewhere
_SQLITE_BUSY_CODES = (5, 6)  # SQLITE_BUSY, SQLITE_LOCKED
#: PostgreSQL SQLSTATEs of a lock not had in time, a serialisation failure, a deadlock
_POSTGRES_BUSY_STATES = ("55P03", "40001", "40P01")


def default_url() -> str:
    """``sqlite:///manipcat.db``: a SQLite file in the working directory."""
    return f"sqlite:///{DEFAULT_SQLITE_FILE}"


def normalise_url(url: str | URL) -> URL:
    """The URL with PostgreSQL mapped to the psycopg 3 driver."""
    u = make_url(url)
    if u.drivername in ("postgresql", "postgres"):
        u = u.set(drivername="postgresql+psycopg")
    return u


def sqlite_file(url: str | URL) -> Path | None:
    """The file of a SQLite URL (None for another database or an in-memory one)."""
    u = make_url(url)
    if u.get_backend_name() != "sqlite" or u.database in (None, "", ":memory:"):
        return None
    database = str(u.database)
    if database.startswith("file:"):
        return None  # a SQLite URI names its own options
    return Path(database)


def make_engine(
    url: str | URL | None = None,
    *,
    busy_timeout: float = DEFAULT_BUSY_TIMEOUT,
    read_only: bool = False,
) -> Engine:
    """An engine for ``url`` (default :func:`default_url`), set up for the store.

    ``busy_timeout`` (seconds) bounds how long a write waits for the database's
    write lock. With ``read_only`` nothing is ever written: a SQLite file is
    opened with ``mode=ro`` (so a missing file is not created and the file's
    bytes never change; for a WAL database SQLite keeps its index in the
    ``-shm``/``-wal`` files beside it), a PostgreSQL session starts with
    ``default_transaction_read_only=on``, and the repository refuses every
    write with :class:`~catalog.errors.ReadOnlyError`.
    """
    if busy_timeout <= 0:
        raise ValueError("busy_timeout must be positive (seconds)")
    u = normalise_url(url if url is not None else default_url())
    options = {BUSY_TIMEOUT: float(busy_timeout), READ_ONLY: read_only}
    if u.get_backend_name() == "sqlite":
        path = sqlite_file(u)
        if read_only and path is not None:
            uri = f"file:{quote(str(path.resolve()))}?mode=ro"

            def connect() -> sqlite3.Connection:
                return sqlite3.connect(uri, uri=True, check_same_thread=False)

            engine = create_engine(u, creator=connect, execution_options=options)
        else:
            engine = create_engine(u, execution_options=options)
        _sqlite_events(engine, busy_timeout, read_only)
        return engine
    connect_args: dict[str, Any] = {}
    if read_only:
        connect_args["options"] = "-c default_transaction_read_only=on"
    return create_engine(
        u, pool_pre_ping=True, connect_args=connect_args, execution_options=options
    )


def busy_timeout_of(engine: Engine | Connection) -> float:
    """The engine's busy timeout in seconds (the default for an engine made elsewhere)."""
    value = engine.get_execution_options().get(BUSY_TIMEOUT, DEFAULT_BUSY_TIMEOUT)
    return float(value)


def is_read_only(engine: Engine | Connection) -> bool:
    """Whether the engine was made with ``read_only=True``."""
    return bool(engine.get_execution_options().get(READ_ONLY, False))


def is_busy(exc: BaseException) -> bool:
    """Whether a database error says that a lock is held elsewhere: SQLite's
    SQLITE_BUSY or SQLITE_LOCKED, PostgreSQL's lock timeout, serialisation failure
    or deadlock."""
    orig = exc.orig if isinstance(exc, DBAPIError) else exc
    if isinstance(orig, sqlite3.OperationalError):
        code = getattr(orig, "sqlite_errorcode", None)
        if code is not None:
            return code & 0xFF in _SQLITE_BUSY_CODES
        return "locked" in str(orig) or "busy" in str(orig)
    return getattr(orig, "sqlstate", None) in _POSTGRES_BUSY_STATES


def busy_error(engine: Engine | Connection, cause: BaseException | None = None) -> BusyError:
    """The error of a write that did not get the database's write lock in time."""
    timeout = busy_timeout_of(engine)
    detail = f": {cause}".rstrip() if cause is not None else ""
    message = (
        f"the catalogue database is busy: another writer held its write lock for "
        f"more than the busy timeout of {timeout:g} s{detail}"
    )
    return BusyError(message, [Problem("database", "busy")], retry_after=min(timeout, 5.0))


def _retrying(
    connection: Connection, statement: str, timeout: float, pause: Callable[[float], None]
) -> None:
    """Execute ``statement``; while the answer is SQLITE_BUSY and the timeout has not
    run out, wait (exponential backoff with jitter) and try again."""
    deadline = time.monotonic() + timeout
    delay = 0.005
    jitter = random.Random()  # backoff jitter, not a secret
    while True:
        try:
            connection.exec_driver_sql(statement)
            return
        except DBAPIError as exc:
            if not is_busy(exc):
                raise
            left = deadline - time.monotonic()
            if left <= 0:
                raise busy_error(connection, exc.orig) from exc
            pause(min(left, delay * (0.5 + jitter.random())))
            delay = min(delay * 2, 0.25)


def _sqlite_events(engine: Engine, busy_timeout: float, read_only: bool) -> None:
    timeout_ms = max(1, round(busy_timeout * 1000))

    @event.listens_for(engine, "connect")
    def _on_connect(dbapi_connection: sqlite3.Connection, _record: Any) -> None:
        dbapi_connection.isolation_level = None  # the engine emits BEGIN itself
        cursor = dbapi_connection.cursor()
        try:
            # first the timeout: switching a new file to WAL takes its lock
            cursor.execute(f"PRAGMA busy_timeout={timeout_ms}")
            if read_only:
                cursor.execute("PRAGMA query_only=ON")
            else:
                cursor.execute("PRAGMA journal_mode=WAL")
            cursor.execute("PRAGMA foreign_keys=ON")
        finally:
            cursor.close()

    @event.listens_for(engine, "begin")
    def _on_begin(connection: Connection) -> None:
        writes = connection.get_execution_options().get(WRITE, False)
        if writes and not read_only:
            _retrying(connection, "BEGIN IMMEDIATE", busy_timeout, time.sleep)
        else:
            connection.exec_driver_sql("BEGIN")

    @event.listens_for(engine, "commit")
    def _on_commit(connection: Connection) -> None:
        # COMMIT here, so that a busy answer can be retried: the transaction stays
        # open then. The driver's own commit() that follows finds none and does nothing.
        raw = connection.connection.dbapi_connection
        if getattr(raw, "in_transaction", False):
            _retrying(connection, "COMMIT", busy_timeout, time.sleep)


def lock_for_writing(connection: Connection) -> None:
    """Serialise this transaction with the other locking writers.

    SQLite already holds its write lock (``BEGIN IMMEDIATE``); on PostgreSQL a
    transaction-level advisory lock is taken, released at commit or rollback,
    waited for at most the busy timeout (then ``lock_timeout`` raises, which the
    repository reports as :class:`~catalog.errors.BusyError`).
    """
    if connection.dialect.name == "postgresql":
        timeout_ms = max(1, round(busy_timeout_of(connection) * 1000))
        connection.execute(
            text("SELECT set_config('lock_timeout', :timeout, true)"),
            {"timeout": f"{timeout_ms}ms"},
        )
        connection.execute(text("SELECT pg_advisory_xact_lock(:key)"), {"key": ADVISORY_LOCK_KEY})


# --- the writers of this process ----------------------------------------------------


class _WriterQueue:
    """A lock handed to its waiters first come first served, with a timeout."""

    def __init__(self) -> None:
        self._mutex = threading.Lock()
        self._held = False
        self._waiters: deque[threading.Event] = deque()

    def acquire(self, timeout: float) -> bool:
        with self._mutex:
            if not self._held and not self._waiters:
                self._held = True
                return True
            turn = threading.Event()
            self._waiters.append(turn)
        if turn.wait(timeout):
            return True
        with self._mutex:
            if turn.is_set():  # handed over just as the wait ran out
                return True
            self._waiters.remove(turn)
            return False

    def release(self) -> None:
        with self._mutex:
            if self._waiters:
                self._waiters.popleft().set()  # the lock passes on, still held
            else:
                self._held = False


_writer_queues: dict[str, _WriterQueue] = {}
_writer_queues_lock = threading.Lock()
_fork_hook: list[bool] = []


def _forget_writer_queues() -> None:
    """In a forked child: the parent's writers are not there (their locks would
    stay taken for ever)."""
    global _writer_queues_lock
    _writer_queues.clear()
    _writer_queues_lock = threading.Lock()


def _writer_queue(engine: Engine) -> _WriterQueue | None:
    path = sqlite_file(engine.url) if engine.dialect.name == "sqlite" else None
    if path is None:
        return None
    key = os.path.realpath(path)
    with _writer_queues_lock:
        if not _fork_hook:
            os.register_at_fork(after_in_child=_forget_writer_queues)
            _fork_hook.append(True)
        queue = _writer_queues.get(key)
        if queue is None:
            queue = _writer_queues[key] = _WriterQueue()
        return queue


@contextmanager
def serialised_writes(engine: Engine) -> Iterator[None]:
    """Hold this process's write turn for the engine's database while the block runs.

    On SQLite the writers of one process (every engine and repository on the same
    file) take turns, first come first served, each waiting at most the busy
    timeout (then :class:`~catalog.errors.BusyError`). On PostgreSQL writers run
    concurrently and this does nothing. Raises
    :class:`~catalog.errors.ReadOnlyError` on a read-only engine.
    """
    if is_read_only(engine):
        raise read_only_error(engine)
    queue = _writer_queue(engine)
    if queue is None:
        yield
        return
    if not queue.acquire(busy_timeout_of(engine)):
        raise busy_error(engine)
    try:
        yield
    finally:
        queue.release()


def read_only_error(engine: Engine) -> ReadOnlyError:
    where = engine.url.render_as_string(hide_password=True)
    return ReadOnlyError(
        f"the catalogue at {where} is open read-only", [Problem("database", "read-only")]
    )


def require_migrated(engine: Engine) -> None:
    """Check, writing nothing, that the catalogue exists and is at the newest
    revision; raises :class:`~catalog.errors.NotMigratedError` otherwise (a missing
    SQLite file, an empty database, an older or unknown revision)."""
    where = engine.url.render_as_string(hide_password=True)
    path = sqlite_file(engine.url) if engine.dialect.name == "sqlite" else None
    if path is not None and not path.is_file():
        raise NotMigratedError(
            f"no catalogue at {where}: run `manipcat db upgrade`",
            [Problem("database_url", "no such database file")],
        )
    with engine.connect() as connection:
        migrated = inspect(connection).has_table("alembic_version")
        context = MigrationContext.configure(connection)
        current = context.get_current_revision() if migrated else None
    head = head_revision()
    if current != head:
        at = f"at revision {current}" if current else "not migrated"
        raise NotMigratedError(
            f"the catalogue at {where} is {at}, the migrations are at {head}: "
            "run `manipcat db upgrade`",
            [Problem("database_url", f"the database is {at}, not at {head}")],
        )


# --- migrations --------------------------------------------------------------------


def migrations_dir() -> Path:
    """The Alembic migrations: ``migrations/`` of a checkout (and an editable install),
    carried inside the package as ``catalog/_migrations`` by a wheel."""
    from catalog.resources import package_folder

    folder = package_folder("_migrations", "migrations")
    if not (folder / "env.py").is_file():
        raise FileNotFoundError(f"the Alembic migrations at {folder} have no env.py")
    return folder


def seeds_dir() -> Path:
    """The seed catalogue: ``seeds/`` of a checkout (and an editable install), carried
    inside the package as ``catalog/_seeds`` by a wheel."""
    from catalog.resources import package_folder

    return package_folder("_seeds", "seeds")


def alembic_config(url: str | URL | None = None) -> Config:
    """An Alembic configuration for the project's migrations, built without an ini file."""
    config = Config()
    config.set_main_option("script_location", str(migrations_dir()))
    config.set_main_option("path_separator", "os")
    if url is not None:
        rendered = normalise_url(url).render_as_string(hide_password=False)
        config.set_main_option("sqlalchemy.url", rendered.replace("%", "%%"))
    return config


def _engine_for(target: str | URL | Engine | None) -> tuple[Engine, bool]:
    if isinstance(target, Engine):
        return target, False
    return make_engine(target), True


def _migrate(
    target: str | URL | Engine | None, step: Callable[[Config, str], None], revision: str
) -> None:
    engine, owned = _engine_for(target)
    try:
        with serialised_writes(engine), engine.connect() as plain:
            connection = plain.execution_options(**{WRITE: True})
            with connection.begin():
                lock_for_writing(connection)
                config = alembic_config()
                config.attributes["connection"] = connection
                step(config, revision)
    except DBAPIError as exc:
        if is_busy(exc):
            raise busy_error(engine, exc.orig) from exc
        raise
    finally:
        if owned:
            engine.dispose()


def upgrade(target: str | URL | Engine | None = None, revision: str = "head") -> None:
    """Apply the migrations up to ``revision`` (an empty database gets every table).

    Concurrent upgrades of one database are serialised (write lock, advisory lock).
    Raises :class:`~catalog.errors.ReadOnlyError` on a read-only engine.
    """
    _migrate(target, command.upgrade, revision)


def downgrade(target: str | URL | Engine | None = None, revision: str = "base") -> None:
    """Undo the migrations down to ``revision`` (``base``: no tables left)."""
    _migrate(target, command.downgrade, revision)


def head_revision() -> str | None:
    """The newest revision of the migrations."""
    return ScriptDirectory.from_config(alembic_config()).get_current_head()


def current_revision(target: str | URL | Engine | None = None) -> str | None:
    """The revision the database is at (None for an empty database)."""
    engine, owned = _engine_for(target)
    try:
        with engine.connect() as connection:
            return MigrationContext.configure(connection).get_current_revision()
    finally:
        if owned:
            engine.dispose()


def _describe(diff: Any) -> str:
    """One autogenerate difference as a line of text."""
    if isinstance(diff, list):
        return "; ".join(_describe(d) for d in diff)
    op, *rest = diff
    if op.startswith("modify_") and len(rest) == 6:
        _schema, table, column, _info, database, model = rest
        return f"{op}: {table}.{column}: database {database!r}, models {model!r}"
    return f"{op}: " + ", ".join(str(r) for r in rest)


def check(target: str | URL | Engine | None = None) -> list[str]:
    """The differences between the models and the database's migrated schema.

    Empty when they agree. A database not at the newest revision is a difference
    too (its tables are then not what the migrations make).
    """
    engine, owned = _engine_for(target)
    try:
        with engine.connect() as connection:
            context = MigrationContext.configure(
                connection, opts={"compare_type": True, "render_as_batch": True}
            )
            differences: list[str] = []
            current = set(context.get_current_heads())
            heads = set(ScriptDirectory.from_config(alembic_config()).get_heads())
            if current != heads:
                differences.append(
                    f"revision: the database is at {sorted(current) or 'no revision'}, "
                    f"the migrations at {sorted(heads)}"
                )
            differences.extend(_describe(d) for d in compare_metadata(context, metadata))
            return differences
    finally:
        if owned:
            engine.dispose()
