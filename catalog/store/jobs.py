"""Running import jobs: a bounded pool of worker threads, heartbeats, orphans.

:class:`JobRunner` runs the work of jobs (rows of the ``jobs`` table made by
:meth:`~catalog.store.repository.Repository.create_job`) on at most
``max_workers`` threads, with at most ``max_queued`` more waiting; past that
:meth:`JobRunner.submit` refuses with :class:`~catalog.errors.BusyError` (kind
``busy``) and marks the job failed. A job whose work raises, or ends without
finishing the job, is marked failed with the error; :meth:`JobRunner.shutdown`
marks the jobs still waiting failed.

Each runner has an *owner* name, ``host/pid-namespace/pid/token``, written on
the jobs it holds. Its heartbeat thread renews their ``heartbeat_at`` every
``heartbeat`` seconds (each batch of an import does too) and sweeps the orphans
of the database
(:meth:`~catalog.store.repository.Repository.fail_orphaned_jobs`): jobs whose
heartbeat is older than ``stale_after`` seconds, or whose owner
:func:`owner_is_gone`.
"""

from __future__ import annotations

import contextlib
import os
import secrets
import socket
import threading
from collections import deque
from collections.abc import Callable
from typing import TYPE_CHECKING

from catalog.errors import BusyError, Problem

if TYPE_CHECKING:
    from catalog.store.repository import Repository

#: seconds after which a queued or running job whose heartbeat was not renewed is
#: an orphan (a live runner renews it every HEARTBEAT seconds)
JOB_STALE_AFTER = 120.0
#: seconds between two heartbeats of a runner
HEARTBEAT = 10.0

#: the owner names of the runners of this process that are running
_live_owners: set[str] = set()
_live_owners_lock = threading.Lock()


def _pid_namespace() -> str:
    """The pid namespace of this process (Linux), so that two containers that share
    a host name never judge each other's pids; "" elsewhere."""
    try:
        return os.readlink("/proc/self/ns/pid")
    except OSError:
        return ""


def new_owner() -> str:
    """A fresh owner name for a runner of this process: ``host/pid-namespace/pid/token``."""
    host = socket.gethostname().replace("/", "_")
    return f"{host}/{_pid_namespace()}/{os.getpid()}/{secrets.token_hex(6)}"


def owner_is_gone(owner: str | None) -> bool:
    """Whether the runner ``owner`` is known to have stopped.

    True for a runner of this host and pid namespace whose process is not
    running, and for a runner of this process that is not running any more. A
    runner elsewhere (or an unknown owner) is never judged here: its jobs become
    orphans by their stale heartbeat.
    """
    if not owner or os.name != "posix":
        return False
    parts = owner.split("/")
    if len(parts) != 4 or not parts[2].isdigit():
        return False
    host, namespace, pid_text, _token = parts
    if host != socket.gethostname().replace("/", "_") or namespace != _pid_namespace():
        return False
    pid = int(pid_text)
    if pid == os.getpid():
        with _live_owners_lock:
            return owner not in _live_owners
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return True
    except PermissionError:  # a process of another user has that pid
        return False
    return False


JobWork = Callable[[], object]


class JobRunner:
    """Runs job work on ``max_workers`` threads, with ``max_queued`` more waiting.

    ``submit(job_id, work)`` queues ``work()`` (for example an
    ``import_items(..., job_id=job_id)``) for the queued job ``job_id``. The
    threads start when work comes; they are daemon threads, so a server that
    stops without :meth:`shutdown` leaves its jobs to the orphan sweep of the
    next start. A runner on a read-only repository refuses every job and writes
    nothing.
    """

    def __init__(
        self,
        repository: Repository,
        *,
        max_workers: int = 2,
        max_queued: int = 16,
        heartbeat: float = HEARTBEAT,
        stale_after: float = JOB_STALE_AFTER,
    ) -> None:
        if max_workers < 1:
            raise ValueError("max_workers must be at least 1")
        if max_queued < 0:
            raise ValueError("max_queued must not be negative")
        if heartbeat <= 0 or stale_after <= heartbeat:
            raise ValueError("heartbeat must be positive and shorter than stale_after")
        self.repository = repository
        self.max_workers = max_workers
        self.max_queued = max_queued
        self.heartbeat = heartbeat
        self.stale_after = stale_after
        self.owner = new_owner()
        self._cond = threading.Condition()
        self._queue: deque[tuple[str, JobWork]] = deque()
        self._running: set[str] = set()
        self._reserved = 0
        self._closed = False
        self._workers: list[threading.Thread] = []
        self._beating: threading.Thread | None = None
        with _live_owners_lock:
            _live_owners.add(self.owner)
        if not repository.read_only:
            self._beating = threading.Thread(
                target=self._beat, name="manipcat-job-heartbeat", daemon=True
            )
            self._beating.start()

    # state

    @property
    def running(self) -> list[str]:
        """The ids of the jobs being run now."""
        with self._cond:
            return sorted(self._running)

    @property
    def queued(self) -> list[str]:
        """The ids of the jobs waiting for a worker, first to run first."""
        with self._cond:
            return [job_id for job_id, _ in self._queue]

    # submitting

    def submit(self, job_id: str, work: JobWork) -> None:
        """Queue ``work`` for the queued job ``job_id``.

        Raises :class:`~catalog.errors.BusyError` (kind ``busy``, with
        ``retry_after``) when ``max_workers`` jobs run and ``max_queued`` wait, or
        when the runner is shut down; the job is then marked failed with the
        reason. Raises ``ConflictError`` when the job is not queued,
        ``NotFoundError`` when there is none.
        """
        with self._cond:
            if self._closed:
                refusal = "the server is stopping"
            elif self._outstanding() >= self.max_workers + self.max_queued:
                refusal = (
                    f"the job queue is full ({len(self._running)} jobs running, "
                    f"{len(self._queue)} waiting)"
                )
            else:
                refusal = ""
                self._reserved += 1
        if refusal:
            self._refuse(job_id, refusal)
        try:
            self.repository.claim_job(job_id, self.owner)
        except BaseException:
            with self._cond:
                self._reserved -= 1
            raise
        with self._cond:
            self._reserved -= 1
            if not self._closed:
                self._queue.append((job_id, work))
                if len(self._workers) < min(self.max_workers, self._outstanding()):
                    self._start_worker()
                self._cond.notify()
                return
        self._refuse(job_id, "the server is stopping")

    def _outstanding(self) -> int:
        return len(self._running) + len(self._queue) + self._reserved

    def _refuse(self, job_id: str, reason: str) -> None:
        error = BusyError(
            f"job {job_id} was not accepted: {reason}; try again later",
            [Problem("async", reason)],
            retry_after=5.0,
        )
        try:
            self.repository.fail_job(job_id, f"refused: {reason}")
        except Exception as exc:  # the orphan sweep fails it later
            error.add_note(f"job {job_id} could not be marked failed: {exc}")
        raise error

    # working

    def _start_worker(self) -> None:
        worker = threading.Thread(
            target=self._work, name=f"manipcat-job-{len(self._workers) + 1}", daemon=True
        )
        self._workers.append(worker)
        worker.start()

    def _work(self) -> None:
        while True:
            with self._cond:
                while not self._queue and not self._closed:
                    self._cond.wait()
                if not self._queue:
                    return
                job_id, work = self._queue.popleft()
                self._running.add(job_id)
            outcome = "the job's work ended without finishing the job"
            try:
                work()
            except Exception as exc:
                outcome = f"{type(exc).__name__}: {exc}"
            finally:
                self._settle(job_id, outcome)
                with self._cond:
                    self._running.discard(job_id)
                    self._cond.notify_all()

    def _settle(self, job_id: str, reason: str) -> None:
        """Mark the job failed with ``reason`` when its work left it unfinished."""
        # when the database cannot be reached, no heartbeat renews the job: the
        # orphan sweep fails it
        with contextlib.suppress(Exception):
            self.repository.fail_job(job_id, reason)

    # heartbeat

    def _done(self) -> bool:
        return self._closed and not self._running and not self._queue

    def _beat(self) -> None:
        """Renew the heartbeat of the jobs held and sweep the orphans, every
        ``heartbeat`` seconds, until the runner is shut down and idle."""
        while True:
            with self._cond:
                held = [*self._running, *(job_id for job_id, _ in self._queue)]
            with contextlib.suppress(Exception):  # a busy or unreachable database: next beat
                self.repository.touch_jobs(self.owner, held)
                self.repository.fail_orphaned_jobs(stale_after=self.stale_after)
            with self._cond:
                if self._cond.wait_for(self._done, timeout=self.heartbeat):
                    break
        with _live_owners_lock:
            _live_owners.discard(self.owner)

    # stopping

    def shutdown(self, wait: bool = True, *, timeout: float | None = None) -> list[str]:
        """Stop taking jobs; mark the jobs still waiting failed (``interrupted: the
        server stopped before the job started``) and return their ids. With
        ``wait`` the running jobs are waited for (at most ``timeout`` seconds);
        without, they go on in their threads while the process lives."""
        with self._cond:
            self._closed = True
            dropped = [job_id for job_id, _ in self._queue]
            self._queue.clear()
            self._cond.notify_all()
        for job_id in dropped:
            self._settle(job_id, "interrupted: the server stopped before the job started")
        if wait:
            for worker in list(self._workers):
                worker.join(timeout)
            if self._beating is not None:
                self._beating.join(timeout)
        if self._beating is None:
            with _live_owners_lock:
                _live_owners.discard(self.owner)
        return dropped

    def __enter__(self) -> JobRunner:
        return self

    def __exit__(self, *exc: object) -> None:
        self.shutdown(wait=True)
