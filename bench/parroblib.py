"""Benchmark of the ParRobLib import. Run: ``python bench/parroblib.py [PATH ...]``.

Imports ParRobLib's robots (default: every motion-type folder of the copy the
package carries; a path narrows it to a folder) into a new SQLite file and a new
PostgreSQL database, per item and without deduplication, as ``manipcat import
--format parroblib --mode per-item --dedup none`` does, and prints per motion
type: the robots read, those built and those that cannot be (their leg missing
from SerRobLib, or their legs not closing), the designs stored, the seconds and
designs per second of each database, and the agreement of the stored analyses
with the library (:func:`catalog.io.parroblib.agreement`): motions equal, more or
less than the folder's, joint groups held, and the actuation against the rank
loss where the motions are equal. ``--sqlite-only`` skips PostgreSQL; ``--keep
DIR`` keeps each folder's SQLite catalogue there (``DIR/sym_3T3R.db``) for
``manipcat report --parroblib``;
``--finite/--no-finite`` sets the import's finite check (the assembly's check of
regularity keeps its own). Figures: docs/PARROBLIB.md.
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import platform
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path
from typing import Any

from catalog.catalogue import Catalogue
from catalog.errors import InputFormatError
from catalog.io.parroblib import agreement, iter_documents
from catalog.kinematics.motion import MobilityOptions
from catalog.resources import parroblib_dir
from catalog.store import Repository, make_engine, upgrade


def _service_bench() -> Any:
    """bench/service.py, for its PostgreSQL helpers (a module named ``service`` would
    be the package)."""
    spec = importlib.util.spec_from_file_location(
        "bench_service", Path(__file__).with_name("service.py")
    )
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def import_folder(url: str, folder: Path, finite: bool) -> tuple[float, int, list[str]]:
    """Seconds, designs stored and the positions of the robots that could not be built."""
    upgrade(url)
    unbuilt: list[str] = []

    def failed(position: str, error: InputFormatError) -> None:
        unbuilt.append(f"{position}: {error}")

    with Catalogue(Repository(make_engine(url)), options=MobilityOptions(finite=finite)) as cat:
        start = time.perf_counter()
        report = cat.import_items(
            iter_documents(folder, on_error=failed), mode="per-item", dedup="none"
        )
        elapsed = time.perf_counter() - start
    assert report.failed == 0, report.errors[:3]
    return elapsed, report.stored, unbuilt


def agreement_counts(url: str) -> Counter[str]:
    engine = make_engine(url)
    counts: Counter[str] = Counter()
    try:
        for row in Repository(engine).iter_all():
            found = agreement(row.document, row.analysis)
            counts[f"motion {found.relation}"] += 1
            if found.groups is not None:
                counts[f"groups {'held' if found.groups else 'not held'}"] += 1
            if found.actuation is not None:
                valid = "rank loss 0" if found.rank_loss == 0 else "rank loss > 0"
                counts[f"{valid}: {'agrees' if found.actuation else 'disagrees'}"] += 1
    finally:
        engine.dispose()
    return counts


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("paths", nargs="*", type=Path)
    parser.add_argument("--sqlite-only", action="store_true")
    parser.add_argument("--finite", action=argparse.BooleanOptionalAction, default=True)
    parser.add_argument("--keep", type=Path, help="keep the SQLite catalogues in this folder")
    args = parser.parse_args()
    folders = args.paths or sorted(p for p in parroblib_dir().glob("sym_*") if p.is_dir())
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, Python {sys.version.split()[0]}")
    bench = None if args.sqlite_only else _service_bench()
    for folder in folders:
        with tempfile.TemporaryDirectory() as scratch:
            where = Path(scratch) / "parroblib.db"
            if args.keep is not None:
                args.keep.mkdir(parents=True, exist_ok=True)
                where = args.keep / f"{folder.name}.db"
                where.unlink(missing_ok=True)
            urls = {"SQLite": f"sqlite:///{where}"}
            if bench is not None:
                urls["PostgreSQL"] = bench.postgres_database()
            try:
                line = [folder.name]
                counts: Counter[str] = Counter()
                for name, url in urls.items():
                    seconds, stored, unbuilt = import_folder(url, folder, args.finite)
                    line.append(
                        f"{name} {stored} designs in {seconds:.0f} s ({stored / seconds:.1f}/s)"
                    )
                    counts = agreement_counts(url)
                missing = sum("not in the SerRobLib tables" in u for u in unbuilt)
                line.append(f"unbuilt: {missing} leg missing, {len(unbuilt) - missing} not closed")
                print("  " + "; ".join(line))
                print("    " + ", ".join(f"{k} {v}" for k, v in sorted(counts.items())))
            finally:
                if "PostgreSQL" in urls:
                    bench.drop_postgres(urls["PostgreSQL"])


if __name__ == "__main__":
    main()
