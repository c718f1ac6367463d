"""Benchmark of the classification reports. Run: ``python bench/reports.py``.

Builds N records like the catalogue's (an id, the stored analysis, the canonical
JSON the design is rebuilt from) by repeating the seed catalogue under new ids,
then writes the report of all of them in each format through
:func:`catalog.classify.iter_report`, the pieces consumed as they come (as a
streamed response or a file would take them). Prints the designs per second and
the peak of the memory allocated meanwhile (tracemalloc, in a second run; the
records themselves, which a catalogue reads page by page, are not counted).

Figures (2-core Intel Xeon, Python 3.11.7). Before: every record's design rebuilt
first, as the CLI and the service did, and the report returned as one string; now:
:func:`iter_report` over the records, pieces consumed as they come::

    10 000 designs     before                         now
    json      27.28 s   367/s   350.9 MB     0.86 s  11 622/s   14.5 MB
    csv       18.60 s   538/s   294.5 MB     0.36 s  27 860/s    8.4 MB
    md        19.13 s   523/s   317.7 MB     0.37 s  27 242/s    8.8 MB
    html      29.03 s   345/s  1385.8 MB    29.40 s     340/s   35.7 MB

    2 000 designs      before                         now
    json       3.95 s   506/s    70.4 MB     0.13 s  15 264/s    2.7 MB
    html       5.74 s   349/s   277.8 MB     6.47 s     309/s    7.9 MB

The JSON, CSV and Markdown reports read the stored analyses only; they no longer
rebuild (parse and annotate) each design, which was nearly all of their time. An
HTML report draws each design's diagram, which needs the design: rebuilding it
(1.9 ms) and drawing it (0.9 ms) are its time, as before, while what it keeps of
each design until the page is written is its diagram compressed (about 2.6 KB
instead of 15 KB) rather than the designs, every diagram and the whole page.
"""

from __future__ import annotations

import argparse
import json
import platform
import time
import tracemalloc
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from catalog.analysis import analyze
from catalog.classify import iter_report
from catalog.io.documents import load_design, read_documents
from catalog.model import Design, canonical_json

ROOT = Path(__file__).resolve().parents[1]


@dataclass(frozen=True)
class Record:
    """A stored design as the report reads it (like ``catalog.store.DesignRecord``)."""

    id: str
    canonical: str
    analysis: Mapping[str, Any]

    def design(self) -> Design:
        return load_design(json.loads(self.canonical), source=self.id)


def records(count: int) -> list[Record]:
    seeds = []
    for path in sorted((ROOT / "seeds").glob("*.yaml")):
        for source, data in read_documents(path):
            design = load_design(data, source=source)
            seeds.append((path.stem, canonical_json(design), analyze(design)))
    return [
        Record(f"{stem}-{k}", canonical, analysis)
        for k in range(count // len(seeds) + 1)
        for stem, canonical, analysis in seeds
    ][:count]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--designs", type=int, nargs="+", default=[2000])
    parser.add_argument("--formats", nargs="+", default=["json", "csv", "md", "html"])
    args = parser.parse_args()
    print(f"machine: {platform.processor() or platform.machine()}, {platform.python_version()}")
    for count in args.designs:
        items = records(count)
        print(f"\n{count} designs")
        for fmt in args.formats:
            start = time.perf_counter()
            size = sum(len(piece) for piece in iter_report(items, fmt))  # type: ignore[arg-type]
            elapsed = time.perf_counter() - start
            tracemalloc.start()  # a second run: tracing slows the first one down
            for _ in iter_report(items, fmt):  # type: ignore[arg-type]
                pass
            _, peak = tracemalloc.get_traced_memory()
            tracemalloc.stop()
            print(
                f"  {fmt:4s} {elapsed:7.2f} s  {count / elapsed:8.0f} designs/s  "
                f"peak {peak / 1e6:7.1f} MB  output {size / 1e6:7.1f} MB"
            )


if __name__ == "__main__":
    main()
