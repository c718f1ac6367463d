"""The machine's processes for work that outgrows one core.

One pool policy for the catalogue: :func:`pool_size` (one process a core unless
told), :func:`process_pool` (``spawn``-started, so a server's threads are not
copied, each worker with one BLAS thread and leaving as soon as its parent is
gone), and
:func:`ordered_map`, the results of a function over a stream in the stream's
order with a bounded number of items in flight. The import's preparation
(:class:`catalog.catalogue.entry.Preparer`) and ParRobLib's assembly use them.
"""

from __future__ import annotations

import multiprocessing
import multiprocessing.connection
import os
import threading
from collections import deque
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import Future, ProcessPoolExecutor
from typing import TypeVar

__all__ = ["leave_with_parent", "ordered_map", "pool_size", "process_pool", "start_worker"]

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
