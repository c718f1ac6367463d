"""Imports prepared in a pool of processes, on both databases.

The pool must change nothing but the speed: the rows are those of an import in
the calling thread (same canonical JSON, keys, forms, analysis with the finite
check, classes), in the same order; the input is read a bounded number of
batches ahead; an invalid item, an unreadable one and an all-or-nothing
failure are handled as without the pool.
"""

from __future__ import annotations

import copy
import os
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
import yaml
from databases import engine, new_database, postgres_admin
from sqlalchemy import Engine, text

from catalog.catalogue import Catalogue, ImportInterruptedError
from catalog.catalogue.entry import Preparer
from catalog.errors import InputFormatError
from catalog.kinematics.motion import MobilityOptions
from catalog.parallel import ordered_map, pool_size, process_pool
from catalog.store import Repository
from catalog.store.repository import DERIVED

__all__ = ["engine", "new_database", "postgres_admin"]

SEEDS = Path(__file__).resolve().parents[1] / "seeds"


def seed_items() -> list[tuple[int, dict[str, Any]]]:
    docs = [yaml.safe_load(p.read_text(encoding="utf-8")) for p in sorted(SEEDS.glob("*.yaml"))]
    return list(enumerate(docs, start=1))


@pytest.fixture(scope="module")
def pooled() -> Iterator[Preparer]:
    """One pool of two processes for the module (its start is paid once)."""
    preparer = Preparer(2, ahead=2)
    yield preparer
    preparer.close()


def empty(engine: Engine) -> Repository:
    with engine.begin() as connection:
        connection.execute(text("DELETE FROM designs"))
        connection.execute(text("DELETE FROM jobs"))
    return Repository(engine)


def catalogue(store: Repository, preparer: Preparer | None, batch_size: int = 5) -> Catalogue:
    found = Catalogue(store, options=MobilityOptions(), batch_size=batch_size, workers=1)
    if preparer is not None:
        found.preparer = preparer
    return found


def derived_rows(store: Repository) -> list[dict[str, Any]]:
    """Every row's derived columns and source, in the order of storing."""
    out = []
    for record in store.iter_all():
        row = store.get(record.id)
        values = {k: getattr(row, k) for k in DERIVED if hasattr(row, k)}
        out.append({**values, "source": row.source})
    return out


def test_a_pooled_import_stores_what_an_import_in_the_thread_stores(
    engine: Engine, pooled: Preparer
) -> None:
    """The 33 seeds with the finite check, in 7 batches: row for row the same."""
    store = empty(engine)
    alone = catalogue(store, None).import_items(seed_items(), mode="per-item", source="seeds")
    expected = derived_rows(store)
    store = empty(engine)
    report = catalogue(store, pooled).import_items(seed_items(), mode="per-item", source="seeds")
    assert (report.total, report.stored, report.failed) == (33, 33, 0)
    assert [i["position"] for i in report.stored_items] == list(range(1, 34))
    assert alone.stored == 33
    rows = derived_rows(store)
    assert len(rows) == 33
    assert [r["name"] for r in rows] == [r["name"] for r in expected]
    for got, want in zip(rows, expected, strict=True):
        assert got == want
    motions = {r["name"]: (r["dof"], r["dom"], r["motion"]) for r in rows}
    assert motions["Gough-Stewart platform (6-UPS, 6-6)"] == (6, 6, "3T3R")
    assert motions["Delta robot (Clavel)"][1:] == (3, "3T0R")
    assert motions["Bennett linkage"][0] == 1


def test_a_pooled_import_reads_a_bounded_number_of_batches_ahead(
    engine: Engine, pooled: Preparer
) -> None:
    store = empty(engine)
    read: list[int] = []

    def items() -> Iterator[tuple[int, dict[str, Any]]]:
        for position, doc in seed_items():
            read.append(position)
            yield position, doc

    seen: list[tuple[int, int]] = []
    catalogue(store, pooled).import_items(
        items(), mode="per-item", progress=lambda r: seen.append((r.total, len(read)))
    )
    # batches of 5; at most ``ahead`` (2) batches beyond the two first ones are sent
    assert [total for total, _ in seen] == [5, 10, 15, 20, 25, 30, 33]
    for total, reads in seen:
        assert total <= reads <= total + 5 * (2 + 2)
    assert store.count() == 33


def test_a_pooled_import_reports_invalid_items_and_keeps_the_valid_ones(
    engine: Engine, pooled: Preparer
) -> None:
    items = seed_items()
    broken = copy.deepcopy(items[19][1])  # the planar 2R arm
    assert broken["name"] == "Planar 2R arm"
    broken["joints"][0]["axis"]["direction"] = [0, 0, 0]
    items[11] = (12, broken)
    store = empty(engine)
    report = catalogue(store, pooled).import_items(items, mode="per-item")
    assert (report.total, report.stored, report.failed) == (33, 32, 1)
    assert report.errors[0]["position"] == 12
    assert report.errors[0]["field"] == "joints[0].axis.direction"
    assert store.count() == 32

    store = empty(engine)
    report = catalogue(store, pooled).import_items(items, mode="all-or-nothing")
    assert (report.total, report.stored, report.failed, report.committed) == (33, 0, 1, False)
    assert report.errors[0]["position"] == 12
    assert store.count() == 0


def test_a_pooled_import_commits_the_batches_read_before_an_unreadable_item(
    engine: Engine, pooled: Preparer
) -> None:
    def items() -> Iterator[tuple[int, dict[str, Any]]]:
        for position, doc in seed_items():
            if position == 23:
                raise InputFormatError("item 23 is not JSON")
            yield position, doc

    store = empty(engine)
    with pytest.raises(ImportInterruptedError, match="item 23 is not JSON") as caught:
        catalogue(store, pooled).import_items(items(), mode="per-item")
    report = caught.value.report
    assert caught.value.kind == "invalid-input"
    assert (report.total, report.stored, report.committed) == (20, 20, True)
    assert store.count() == 20

    store = empty(engine)
    with pytest.raises(ImportInterruptedError):
        catalogue(store, pooled).import_items(items(), mode="all-or-nothing")
    assert store.count() == 0


def test_a_small_import_starts_no_pool(engine: Engine) -> None:
    preparer = Preparer(2)
    store = empty(engine)
    report = catalogue(store, preparer, batch_size=100).import_items(seed_items()[:3])
    assert report.stored == 3
    assert preparer._pool is None


def test_the_pool_size_is_one_process_a_core_unless_given() -> None:
    assert pool_size(3) == 3
    assert pool_size(None) >= 1
    with pytest.raises(ValueError, match="at least 1"):
        pool_size(0)


def test_a_worker_runs_one_blas_thread_unless_told_and_maps_in_order(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.delenv("OPENBLAS_NUM_THREADS", raising=False)
    monkeypatch.setenv("OMP_NUM_THREADS", "3")  # the environment's own choice is kept
    with process_pool(2) as pool:
        assert pool.submit(os.getenv, "OPENBLAS_NUM_THREADS").result() == "1"
        assert pool.submit(os.getenv, "OMP_NUM_THREADS").result() == "3"
        assert list(ordered_map(pool, abs, range(-5, 5), ahead=3)) == [5, 4, 3, 2, 1, 0, 1, 2, 3, 4]
        stopped = ordered_map(pool, abs, range(-5, 5), ahead=3)
        assert next(stopped) == 5
        stopped.close()  # a consumer that stops early: the rest is cancelled, nothing raised

        def unreadable() -> Iterator[int]:
            yield -1
            yield -2
            raise OSError("the third item cannot be read")

        results = ordered_map(pool, abs, unreadable(), ahead=3)
        assert [next(results), next(results)] == [1, 2]  # what was read before the error
        with pytest.raises(OSError, match="third item"):
            next(results)
    with pytest.raises(ValueError, match="ahead must be at least 1"):
        list(ordered_map(pool, abs, [1], ahead=0))


KEEP_A_POOL = """
import sys, time
from catalog.catalogue.entry import Preparer

preparer = Preparer(2)
pool = preparer._executor()
futures = [pool.submit(time.sleep, 0.5) for _ in range(4)]
for future in futures:
    future.result()
print(" ".join(str(pid) for pid in pool._processes), flush=True)
time.sleep(600)
"""


def test_the_workers_of_a_killed_process_exit() -> None:
    """A server killed with SIGKILL leaves no worker process behind."""
    import os
    import signal
    import subprocess
    import sys
    import time

    with subprocess.Popen(
        [sys.executable, "-c", KEEP_A_POOL], stdout=subprocess.PIPE, text=True
    ) as parent:
        try:
            assert parent.stdout is not None
            workers = [int(pid) for pid in parent.stdout.readline().split()]
            assert len(workers) == 2
            parent.send_signal(signal.SIGKILL)
            parent.wait(10)
        finally:
            parent.kill()

    def alive(pid: int) -> bool:
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            return False
        with open(f"/proc/{pid}/stat", encoding="ascii") as stat:  # a zombie is gone
            return stat.read().split()[2] != "Z"

    waited = 0.0
    while any(alive(pid) for pid in workers) and waited < 20:
        time.sleep(0.1)
        waited += 0.1
    assert not [pid for pid in workers if alive(pid)]
