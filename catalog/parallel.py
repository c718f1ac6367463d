"""The machine's processes for work that outgrows one core.

One pool policy for the catalogue: :func:`pool_size` (one process a core unless
told), :func:`process_pool` (``spawn``-started, so a server's threads are not
copied, each worker with one BLAS thread and leaving as soon as its parent is
gone), and
:func:`ordered_map`, the results of a function over a stream in the stream's
order with a bounded number of items in flight. The import's preparation
(:class:`catalog.catalogue.entry.Preparer`) and ParRobLib's assembly use them.

Work that may outgrow the machine (a synthesis's evaluations) goes through an
:class:`Executor`, made by :func:`open_executor`: the local process pool by
default (:class:`LocalExecutor`; one process, no pool, with one worker), or a
Dask distributed cluster when a scheduler's address is given
(:class:`DaskExecutor`, needing the ``dask`` extra). Both hand the results back
in the order of the items, so the caller's code, and what it computes, are the
same on either.
"""

from __future__ import annotations

import multiprocessing
import multiprocessing.connection
import os
import threading
from collections import deque
from collections.abc import Callable, Iterable, Iterator, Sequence
from concurrent.futures import Future, ProcessPoolExecutor
from types import TracebackType
from typing import Any, Protocol, TypeVar

from catalog.errors import ManipcatError, Problem

__all__ = [
    "DaskExecutor",
    "Executor",
    "LocalExecutor",
    "SchedulerError",
    "leave_with_parent",
    "open_executor",
    "ordered_map",
    "pool_size",
    "process_pool",
    "start_worker",
]

T = TypeVar("T")
R = TypeVar("R")


#: the thread pools of the numeric libraries a worker would otherwise start, one a
#: core in every worker: a pool of processes already uses the cores
_ONE_THREAD = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")


def start_worker() -> None:
    """In a new worker, before it imports numpy: one BLAS thread (unless the
    environment says otherwise), and :func:`leave_with_parent`."""
    for name in _ONE_THREAD:
        os.environ.setdefault(name, "1")
    leave_with_parent()


def leave_with_parent() -> None:
    """In a worker: exit as soon as the process that started the pool is gone (a
    server killed with SIGKILL leaves no idle workers behind)."""
    parent = multiprocessing.parent_process()
    if parent is None:
        return

    def watch() -> None:
        multiprocessing.connection.wait([parent.sentinel])
        os._exit(0)

    threading.Thread(target=watch, name="manipcat-parent-watch", daemon=True).start()


def pool_size(workers: int | None) -> int:
    """The processes of a pool: ``workers``, or one a core (at least 1)."""
    if workers is None:
        try:
            return max(1, len(os.sched_getaffinity(0)))
        except AttributeError:  # not on Linux
            return max(1, os.cpu_count() or 1)
    if workers < 1:
        raise ValueError("workers must be at least 1")
    return workers


def process_pool(workers: int) -> ProcessPoolExecutor:
    """A pool of ``workers`` processes, ``spawn``-started, each with one BLAS thread
    and leaving with its parent (:func:`start_worker`)."""
    context = multiprocessing.get_context("spawn")
    return ProcessPoolExecutor(workers, mp_context=context, initializer=start_worker)


def ordered_map(
    pool: ProcessPoolExecutor, function: Callable[[T], R], items: Iterable[T], ahead: int
) -> Iterator[R]:
    """``function(item)`` for each of ``items``, in their order, computed in ``pool``
    with at most ``ahead`` items submitted beyond the one handed out. When reading
    ``items`` raises, the results of the items read before are handed out first,
    then the error is raised; results not handed out are cancelled."""
    if ahead < 1:
        raise ValueError("ahead must be at least 1")
    queue: deque[Future[R]] = deque()
    try:
        try:
            for item in items:
                while len(queue) >= ahead:
                    yield queue.popleft().result()
                queue.append(pool.submit(function, item))
        except GeneratorExit:  # the consumer stopped: nothing more is handed out
            raise
        except BaseException:  # reading the items failed: what was read first, then the error
            while queue:
                yield queue.popleft().result()
            raise
        while queue:
            yield queue.popleft().result()
    finally:
        for future in queue:
            future.cancel()


# --- executors ------------------------------------------------------------------------


class SchedulerError(ManipcatError):
    """A Dask scheduler cannot be reached, or Dask is not installed."""

    kind = "scheduler-unavailable"


class Executor(Protocol):
    """Where a batch of independent calls runs. :meth:`map` gives ``function(item)``
    for each item in the items' order, lazily: a caller that stops reading leaves
    the rest cancelled. ``function`` and the items must pickle (a module-level
    function and plain data)."""

    #: where the work runs, for a report: ``local (2 processes)``, ``dask tcp://...``
    where: str

    def map(self, function: Callable[[T], R], items: Sequence[T]) -> Iterator[R]: ...

    def close(self) -> None: ...


class LocalExecutor:
    """This machine: ``workers`` processes of :func:`process_pool` (started at the
    first :meth:`map` of more than one item), or this process alone for one worker."""

    def __init__(self, workers: int | None = None) -> None:
        self.workers = pool_size(workers)
        self._pool: ProcessPoolExecutor | None = None
        plural = "es" if self.workers > 1 else ""
        self.where = f"local ({self.workers} process{plural})"

    def map(self, function: Callable[[T], R], items: Sequence[T]) -> Iterator[R]:
        if self.workers == 1 or len(items) < 2:
            return (function(item) for item in items)
        if self._pool is None:
            self._pool = process_pool(self.workers)
        return ordered_map(self._pool, function, items, ahead=2 * self.workers)

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None

    def __enter__(self) -> LocalExecutor:
        return self

    def __exit__(
        self, kind: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        self.close()


class DaskExecutor:
    """A Dask distributed cluster: ``client`` is a ``distributed.Client`` (its
    scheduler's workers need this package installed). Every item is a task
    (``pure=False``: the same item twice is computed twice); the results are
    gathered in the items' order as they come back."""

    def __init__(self, client: Any, *, own: bool = False) -> None:
        self.client = client
        self._own = own
        self.where = f"dask {client.scheduler.address}"

    @classmethod
    def connect(cls, address: str, timeout: float = 5.0) -> DaskExecutor:
        """A client of the scheduler at ``address`` (``tcp://host:8786``); raises
        :class:`SchedulerError` naming ``scheduler`` when Dask is not installed or
        the scheduler does not answer within ``timeout`` seconds."""
        try:
            from distributed import Client
        except ImportError:
            raise SchedulerError(
                "Dask distributed is not installed",
                [Problem("scheduler", "install manipcat[dask] to run on a Dask cluster")],
            ) from None
        try:
            client = Client(address, timeout=timeout, set_as_default=False)  # type: ignore[no-untyped-call]
        except (OSError, TimeoutError, ValueError) as exc:
            raise SchedulerError(
                f"cannot reach the Dask scheduler at {address}: {exc}",
                [Problem("scheduler", f"no Dask scheduler answers at {address}")],
            ) from None
        return cls(client, own=True)

    def map(self, function: Callable[[T], R], items: Sequence[T]) -> Iterator[R]:
        futures = self.client.map(function, list(items), pure=False)
        return _gathered(futures)

    def close(self) -> None:
        if self._own:
            self.client.close()

    def __enter__(self) -> DaskExecutor:
        return self

    def __exit__(
        self, kind: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        self.close()


def _gathered(futures: list[Any]) -> Iterator[Any]:
    """The results of Dask ``futures`` in their order; those not read are cancelled."""
    try:
        for future in futures:
            yield future.result()
    finally:
        for future in futures:
            if not future.done():
                future.cancel()


def open_executor(
    scheduler: str | None = None, workers: int | None = None
) -> LocalExecutor | DaskExecutor:
    """The executor of a job: a :class:`DaskExecutor` on ``scheduler`` when given,
    else a :class:`LocalExecutor` of ``workers`` processes (one a core by default).
    Close it when done (both are context managers)."""
    if scheduler is not None:
        return DaskExecutor.connect(scheduler)
    return LocalExecutor(workers)
