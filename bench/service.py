"""Benchmark of the catalogue service. Run: ``python bench/service.py [--count N ...]``.

Prints bulk-import throughput (designs per second, with analysis, canonical
forms and classes) on SQLite and PostgreSQL, with and without the finite check,
the peak resident memory of the importing process and of one import worker,
and the latency of ``POST /isomorphism`` through HTTP against the imported
catalogue: 100 of the imported designs and each seed 20 times (how many seeds
answer at a p95 of 10 ms or more, and the slowest seeds, are printed), on one
kept-alive connection of the standard library's ``http.client``, each body
encoded before its clock starts (before 2026-12-22 the client was httpx, whose
own work added about 1 ms a query).
``--workers`` sets the import's processes (default one a core); ``--count 1000
100000`` runs both sizes; ``--prepare --count 500`` times the preparation of one
design in one process instead. ``--keep DIR`` keeps each SQLite catalogue
imported (``DIR/designs-N.db``), and ``--query URL`` times ``POST /isomorphism``
alone against a catalogue kept so (the query designs are the first of the same
generated file), to compare two versions of the code on one catalogue. The
service answers from a process of its own (``manipcat serve``), as it is
deployed; ``--server thread`` runs it in a thread of the benchmark's interpreter
instead, the way figures before 2026-12-22 were taken.
Figures: docs/SERVICE.md, "Speed".

The designs are decoded from serial topology codes (distinct topologies with a
generic geometry), written to a JSON Lines file and imported from it after the
seeds, so that the import streams as it does for a user's file.

``python bench/service.py --list`` times the listing instead, on a SQLite
catalogue of the seeds and the SerRobLib tables (1 267 designs): a page of 1 000
read as whole rows (``Repository.list``) and as summaries
(``Repository.list_summaries``, the summary columns only), and ``GET
/designs?limit=1000`` through HTTP. On one machine (x86_64, two cores under some
other load, Python 3.11, SQLite), medians of 50 calls:

====================================  ==============  ================
1 000 designs a page                  whole rows      summary columns
====================================  ==============  ================
in-process (the repository)           180-220 ms      8-16 ms
``GET /designs?limit=1000``, HTTP     270-300 ms      15-20 ms
====================================  ==============  ================

The HTTP figure with whole rows is that of the endpoint reading them (the document
and analysis JSON decoded for every design) to return the same summaries.
"""

from __future__ import annotations

import argparse
import http.client
import itertools
import json
import os
import platform
import resource
import secrets
import socket
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import closing, contextmanager
from pathlib import Path
from typing import Any

import httpx
import uvicorn
from sqlalchemy import create_engine, text

from catalog.catalogue import Catalogue
from catalog.io.bulk import iter_paths, iter_stream
from catalog.io.documents import read_documents
from catalog.kinematics.motion import MobilityOptions
from catalog.model import design_dict
from catalog.resources import serroblib_dir
from catalog.settings import Settings
from catalog.store import Repository, make_engine, seeds_dir, upgrade
from catalog.topology.serial_code import decode, enumerate_codes

#: the timed queries of each seed (after an untimed one)
SEED_REPEAT = 20

POSTGRES = os.environ.get(
    "MANIPCAT_BENCH_POSTGRES", "postgresql+psycopg://postgres@127.0.0.1/postgres"
)


def write_documents(path: Path, count: int) -> None:
    codes = itertools.chain(enumerate_codes(5), enumerate_codes(6), enumerate_codes(7))
    with path.open("w", encoding="utf-8") as out:
        for code in itertools.islice(codes, count):
            out.write(json.dumps(design_dict(decode(code, verify=False))) + "\n")


def rss_mib() -> tuple[float, float]:
    """The peak resident set of this process and of its largest child (a worker), MiB."""
    own = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    return own, resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024


def seed_documents() -> list[dict[str, Any]]:
    return [doc for path in sorted(seeds_dir().glob("*.yaml")) for _, doc in read_documents(path)]


def import_file(url: str, path: Path, finite: bool, workers: int | None) -> tuple[float, int]:
    """The seeds, then the designs of ``path`` (per-item, no deduplication): the
    seconds the file took and the designs it stored."""
    upgrade(url)
    options = MobilityOptions(finite=finite)
    with Catalogue(Repository(make_engine(url)), options=options, workers=workers) as catalogue:
        catalogue.import_items(enumerate(seed_documents()), mode="per-item", dedup="none")
        start = time.perf_counter()
        with path.open("rb") as stream:
            report = catalogue.import_items(
                iter_stream(stream, "jsonl", str(path)), mode="per-item", dedup="none"
            )
        elapsed = time.perf_counter() - start
    assert report.failed == 0, report.errors[:3]
    return elapsed, report.stored


def postgres_database() -> str:
    name = f"manipcat_bench_{secrets.token_hex(4)}"
    admin = create_engine(POSTGRES, isolation_level="AUTOCOMMIT")
    with admin.connect() as c:
        c.execute(text(f'CREATE DATABASE "{name}"'))
    admin.dispose()
    return POSTGRES.rsplit("/", 1)[0] + f"/{name}"


def drop_postgres(url: str) -> None:
    name = url.rsplit("/", 1)[1]
    admin = create_engine(POSTGRES, isolation_level="AUTOCOMMIT")
    with admin.connect() as c:
        c.execute(text(f'DROP DATABASE IF EXISTS "{name}" WITH (FORCE)'))
    admin.dispose()


def create_app(settings: Settings) -> Any:
    """The service's app. This script's own folder, first on ``sys.path`` when it runs,
    holds a ``service.py`` that would hide the package: drop it before importing."""
    here = Path(__file__).resolve().parent
    sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != here]
    from service.app import create_app as make

    return make(settings)


@contextmanager
def serving(url: str, server: str = "process") -> Iterator[httpx.Client]:
    """The service on the catalogue ``url`` on a free loopback port, and a client of
    it once ``/health`` answers; the server stops on leaving. ``server="process"``:
    ``manipcat serve`` in a process of its own, as the service is deployed;
    ``"thread"``: uvicorn in a thread of this interpreter, where the client's own
    work competes with the server's for the interpreter."""
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    started = _server_thread if server == "thread" else _server_process
    with (
        started(url, port) as running,
        httpx.Client(base_url=f"http://127.0.0.1:{port}", timeout=60) as client,
    ):
        for _ in range(600):
            if not running():
                raise RuntimeError("the service stopped before it answered")
            try:
                if client.get("/health").status_code == 200:
                    break
            except httpx.TransportError:
                pass
            time.sleep(0.05)
        else:
            raise RuntimeError("the service did not answer within 30 s")
        yield client


@contextmanager
def _server_thread(url: str, port: int) -> Iterator[Callable[[], bool]]:
    """uvicorn serving the catalogue ``url`` on ``port`` in a thread; yields whether
    it still runs."""
    app = create_app(Settings(database_url=url, seed_on_start=False))
    uv = uvicorn.Server(uvicorn.Config(app, host="127.0.0.1", port=port, log_level="warning"))
    thread = threading.Thread(target=uv.run, daemon=True)
    thread.start()
    try:
        yield thread.is_alive
    finally:
        uv.should_exit = True
        thread.join()


@contextmanager
def _server_process(url: str, port: int) -> Iterator[Callable[[], bool]]:
    """``manipcat serve`` of the catalogue ``url`` on ``port``, its output dropped;
    yields whether it still runs."""
    command = [sys.executable, "-m", "catalog.cli", "serve", "--port", str(port)]
    env = {**os.environ, "MANIPCAT_DATABASE_URL": url, "MANIPCAT_SEED_ON_START": "false"}
    process = subprocess.Popen(
        command, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
    )
    try:
        yield lambda: process.poll() is None
    finally:
        process.terminate()
        process.wait(timeout=30)


JSON_HEADERS = {"Content-Type": "application/json"}


def query_latency(
    url: str, path: Path, queries: int, server: str
) -> tuple[list[float], dict[str, list[float]]]:
    """``POST /isomorphism`` (topology level) over HTTP: the seconds of each query
    of ``queries`` designs of ``path`` and of each seed ``SEED_REPEAT`` times (after
    one untimed), and the times of each seed."""
    with path.open(encoding="utf-8") as lines:
        docs = [json.loads(line) for line in itertools.islice(lines, queries)]
    samples = []
    per_seed: dict[str, list[float]] = {}
    with serving(url, server) as client:
        # the queries go on one kept-alive connection of the standard library's client,
        # each body encoded before its clock starts: the figures are the service's and
        # the loopback's, not a client library's own work (httpx adds about 1 ms)
        address = client.base_url
        with closing(http.client.HTTPConnection(address.host, address.port, timeout=60)) as link:

            def ask(doc: dict[str, Any]) -> float:
                body = json.dumps({"design": doc, "level": "topology"}).encode()
                start = time.perf_counter()
                link.request("POST", "/isomorphism", body, JSON_HEADERS)
                response = link.getresponse()
                answer = response.read()
                took = time.perf_counter() - start
                assert response.status == 200, answer
                assert json.loads(answer)["results"], doc["name"]
                return took

            for doc in docs:
                samples.append(ask(doc))
            seeds = list(seed_documents())
            for doc in seeds:
                ask(doc)
                per_seed[doc["name"]] = []
            # round by round, every seed once a round: a moment of the machine's own
            # slowness falls on a query of each seed rather than on all of one seed's
            for _ in range(SEED_REPEAT):
                for doc in seeds:
                    took = ask(doc)
                    samples.append(took)
                    per_seed[doc["name"]].append(took)
    return samples, per_seed


def percentiles_ms(seconds: list[float]) -> tuple[float, float]:
    """The median and 95th percentile (nearest rank) of timings in seconds, in ms."""
    ms = sorted(s * 1e3 for s in seconds)
    return statistics.median(ms), ms[min(len(ms) - 1, round(0.95 * (len(ms) - 1)))]


def median_ms(call: Callable[[], object], repeat: int) -> tuple[float, float]:
    """The median and 95th percentile of ``repeat`` timed calls (one untimed first), ms."""
    call()
    seconds = []
    for _ in range(repeat):
        start = time.perf_counter()
        call()
        seconds.append(time.perf_counter() - start)
    return percentiles_ms(seconds)


def preparing(count: int) -> None:
    """The per-design cost of an import's preparation in one process
    (``prepare_batch``: parse, validate, canonical forms, analysis, classes), with
    and without the finite check, on ``count`` designs of the generated file."""
    from catalog.catalogue.entry import prepare_batch
    from catalog.limits import DEFAULT_LIMITS

    with tempfile.TemporaryDirectory() as folder:
        data = Path(folder) / "designs.jsonl"
        write_documents(data, count)
        with data.open(encoding="utf-8") as lines:
            items = [(k, json.loads(line)) for k, line in enumerate(lines)]
    for finite in (True, False):
        options = MobilityOptions(finite=finite)
        prepare_batch(items[:20], None, options, DEFAULT_LIMITS)  # imports and caches warm
        best = min(
            timed(lambda o=options: prepare_batch(items, None, o, DEFAULT_LIMITS)) for _ in range(3)
        )
        check = "with" if finite else "without"
        print(f"  prepare, {check} the finite check: {best / len(items) * 1e3:.2f} ms a design")


def timed(call: Callable[[], object]) -> float:
    start = time.perf_counter()
    call()
    return time.perf_counter() - start


def listing(repeat: int) -> None:
    """The listing figures (see the module's docstring) on a fresh SQLite catalogue."""
    with tempfile.TemporaryDirectory() as folder:
        url = f"sqlite:///{folder}/listing.db"
        upgrade(url)
        repo = Repository(make_engine(url))
        with Catalogue(repo, options=MobilityOptions(finite=False)) as catalogue:
            catalogue.seed(seeds_dir())
            report = catalogue.import_items(
                iter_paths([serroblib_dir()], "serroblib"), mode="per-item", dedup="none"
            )
        assert report.failed == 0, report.errors[:3]
        total = repo.count()
        print(f"SQLite catalogue of {total} designs (the seeds and the SerRobLib tables)")
        figures = [
            ("in-process, whole rows", lambda: repo.list(limit=1000)),
            ("in-process, summary columns", lambda: repo.list_summaries(limit=1000)),
        ]
        for label, call in figures:
            median, p95 = median_ms(call, repeat)
            print(f"  {label:30s} median {median:6.1f} ms, p95 {p95:6.1f} ms")
        with serving(url) as client:

            def page() -> None:
                answer = client.get("/designs", params={"limit": 1000})
                assert answer.status_code == 200 and len(answer.json()["items"]) == 1000

            median, p95 = median_ms(page, repeat)
        print(f"  {'GET /designs?limit=1000, HTTP':30s} median {median:6.1f} ms, p95 {p95:6.1f} ms")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument(
        "--count", type=int, nargs="+", default=[1000], help="designs a file (one run each)"
    )
    parser.add_argument("--queries", type=int, default=100)
    parser.add_argument("--no-postgres", action="store_true")
    parser.add_argument(
        "--workers", type=int, default=None, help="import workers (default: one a core)"
    )
    parser.add_argument(
        "--list",
        action="store_true",
        help="time the listing (a page of 1000 designs) instead of the import",
    )
    parser.add_argument("--repeat", type=int, default=50, help="timed calls per --list figure")
    parser.add_argument(
        "--prepare",
        action="store_true",
        help="time the preparation of one design in one process instead of the import",
    )
    parser.add_argument(
        "--finite",
        choices=["both", "on", "off"],
        default="both",
        help="imports with the finite-mobility check on, off, or both",
    )
    parser.add_argument("--keep", metavar="DIR", help="keep each SQLite catalogue imported in DIR")
    parser.add_argument(
        "--query",
        metavar="URL",
        help="time POST /isomorphism alone against the catalogue at URL (one kept so)",
    )
    parser.add_argument(
        "--server",
        choices=["process", "thread"],
        default="process",
        help="serve the queries from a process of its own (as deployed) or a thread of this one",
    )
    args = parser.parse_args()
    print(
        f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
        f"Python {platform.python_version()}"
    )
    if args.list:
        listing(args.repeat)
        return
    if args.prepare:
        preparing(args.count[0])
        return
    if args.query:
        query_only(args.query, args.queries, args.server)
        return
    for count in args.count:
        run(count, args)


def print_latency(label: str, url: str, data: Path, queries: int, stored: int, server: str) -> None:
    """The figures of :func:`query_latency`, printed."""
    samples, per_seed = query_latency(url, data, queries, server)
    median, p95 = percentiles_ms(samples)
    print(
        f"  {label:10s} POST /isomorphism over HTTP, {stored} designs, "
        f"{len(samples)} queries: median {median:.1f} ms, p95 {p95:.1f} ms"
    )
    seeds = {name: percentiles_ms(times) for name, times in per_seed.items()}
    slowest = sorted(seeds.items(), key=lambda kv: -kv[1][1])
    over = sum(1 for _, (_, p) in slowest if p >= 10.0)
    print(
        f"    seeds ({SEED_REPEAT} queries each), p95 of 10 ms or more: {over} of {len(seeds)}; "
        "slowest (median / p95): "
        + ", ".join(f"{name} {m:.1f} / {p:.1f} ms" for name, (m, p) in slowest[:4])
    )


def query_only(url: str, queries: int, server: str) -> None:
    """``POST /isomorphism`` against a kept catalogue (``--query``), the queries the
    first ``queries`` designs of the generated file."""
    with tempfile.TemporaryDirectory() as folder:
        data = Path(folder) / "designs.jsonl"
        write_documents(data, queries)
        print_latency("kept", url, data, queries, Repository(make_engine(url)).count(), server)


def run(count: int, args: argparse.Namespace) -> None:
    with tempfile.TemporaryDirectory() as folder:
        data = Path(folder) / "designs.jsonl"
        write_documents(data, count)
        size = data.stat().st_size / 2**20
        print(f"{count} designs, {size:.1f} MiB of JSON Lines, workers {args.workers or 'auto'}")
        kept = Path(args.keep) if args.keep else Path(folder)
        kept.mkdir(parents=True, exist_ok=True)

        def sqlite_url() -> str:
            name = f"designs-{count}.db" if args.keep else f"{secrets.token_hex(4)}.db"
            (kept / name).unlink(missing_ok=True)
            return f"sqlite:///{kept / name}"

        backends = [("SQLite", sqlite_url)]
        if not args.no_postgres:
            backends.append(("PostgreSQL", postgres_database))
        for label, make in backends:
            modes = {"both": (False, True), "on": (True,), "off": (False,)}[args.finite]
            for finite in modes:
                url = make()
                elapsed, stored = import_file(url, data, finite, args.workers)
                own, child = rss_mib()
                check = "with" if finite else "without"
                print(
                    f"  {label:10s} import {check} the finite check: {stored / elapsed:7.1f} "
                    f"designs/s ({elapsed:.1f} s); peak RSS {own:.0f} MiB, a worker {child:.0f} MiB"
                )
                if finite or args.finite == "off":
                    print_latency(label, url, data, args.queries, stored + 33, args.server)
                if label == "PostgreSQL":
                    drop_postgres(url)


if __name__ == "__main__":
    main()
