"""Benchmark of the isomorphism engine. Run: ``python bench/isomorphism.py``.

Prints the key computation time per design, the lookup latency (key, bucket,
VF2 confirmation of the candidates) against collections of 1 000, 10 000 and
100 000 designs beside a plain VF2 scan of the same collection in the same run,
and the enumeration time of 1-DOF planar kinematic chains of 8, 10 and 12 links.

The collections are the designs decoded from serial topology codes (all 5 958
five-joint and 44 064 six-joint codes, then seven-joint codes in enumeration
order), each a distinct topology with a generic geometry; the queries are
members of the collection with new ids and their joints in another order.

``--compare BUDGET`` prints instead the time of ``compare`` on 200-joint chains and
on symmetric parallel designs renamed or moved.
"""

from __future__ import annotations

import argparse
import itertools
import json
import multiprocessing
import platform
import random
import statistics
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import networkx as nx
import numpy as np

from catalog.enumerate import enumerate_chains
from catalog.errors import TimeBudgetExceededError
from catalog.io.documents import read_designs
from catalog.isomorphism import compare, graph_key, level_graph, match
from catalog.model import Design, design_dict, parse_design
from catalog.topology.constraints import annotate
from catalog.topology.serial_code import SerialCode, decode, enumerate_codes

ROOT = Path(__file__).resolve().parents[1]


def stats(samples: list[float]) -> str:
    ms = sorted(s * 1e3 for s in samples)
    p95 = ms[min(len(ms) - 1, round(0.95 * (len(ms) - 1)))]
    return f"median {statistics.median(ms):8.3f} ms   p95 {p95:8.3f} ms"


def codes(total: int) -> list[SerialCode]:
    source = itertools.chain(enumerate_codes(5), enumerate_codes(6), enumerate_codes(7))
    return list(itertools.islice(source, total))


def keyed(code: SerialCode) -> tuple[str, nx.Graph, dict]:
    design = decode(code, verify=False)
    graph = level_graph(design, "topology", annotations=annotate(design))
    return graph_key(graph), graph, design_dict(design)


def relabelled(data: dict, rng: random.Random) -> Design:
    doc = {**data, "joints": [dict(j) for j in data["joints"]]}
    rename = {j["id"]: f"q{k}" for k, j in enumerate(doc["joints"])}
    for j in doc["joints"]:
        j["id"] = rename[j["id"]]
    rng.shuffle(doc["joints"])
    doc.pop("links")
    return parse_design(doc)


def moved(data: dict, salt: int) -> dict:
    """A design document under a rigid motion of its axes and centres."""
    rng = np.random.default_rng(salt)
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    q *= np.sign(np.linalg.det(q))
    t = rng.normal(size=3)
    doc = json.loads(json.dumps(data))
    for j in doc["joints"]:
        for axis in ([j["axis"]] if "axis" in j else []) + list(j.get("axes") or []):
            axis["direction"] = (q @ np.array(axis["direction"])).tolist()
            if "point" in axis:
                axis["point"] = (q @ np.array(axis["point"]) + t).tolist()
        if "centre" in j:
            j["centre"] = (q @ np.array(j["centre"]) + t).tolist()
    doc["constraints"] = [c for c in doc.get("constraints", []) if c["relation"] != "metric"]
    doc.pop("end_effector_point", None)
    return doc


def serial_chain(rng: np.random.Generator, n: int) -> dict:
    joints = [
        {
            "id": f"J{i}",
            "type": "R",
            "links": ["base" if i == 1 else f"L{i - 1}", "ee" if i == n else f"L{i}"],
            "axis": {
                "direction": rng.normal(size=3).tolist(),
                "point": rng.normal(size=3).tolist(),
            },
        }
        for i in range(1, n + 1)
    ]
    doc = {"name": f"chain {n}", "base": "base", "end_effector": "ee", "joints": joints}
    return design_dict(parse_design(doc))


def compare_figures(budget: float) -> None:
    """Time of ``compare`` on large chains and on symmetric designs renamed."""
    rng = random.Random(1)
    chains = np.random.default_rng(1)
    a = serial_chain(chains, 200)
    cases = {
        "200-joint chain, moved": (a, moved(a, 3)),
        "200-joint chain, moved and renamed": (a, design_dict(relabelled(moved(a, 3), rng))),
        "200-joint chains, two at random": (a, serial_chain(chains, 200)),
    }
    for stem in ("gough_stewart_6ups", "hexa_6rus", "delta_clavel", "tsai_3upu"):
        data = design_dict(next(read_designs(ROOT / "seeds" / f"{stem}.yaml")))
        data["constraints"] = []  # declared relations name the joints: dropped
        cases[f"{stem}, renamed"] = (data, design_dict(relabelled(data, random.Random(1))))
        cases[f"{stem}, moved"] = (data, moved(data, 3))
    print(f"\ncompare (time budget {budget:g} s)")
    for name, (x, y) in cases.items():
        start = time.perf_counter()
        try:
            result = compare(parse_design(x), parse_design(y), time_budget=budget)
            outcome = "geometry equal" if result["geometry"] else "geometry differs"
            if not result["topology"]:
                outcome = "topology differs"
        except TimeBudgetExceededError:
            outcome = "time budget exceeded"
        print(f"  {name:40s} {time.perf_counter() - start:7.2f} s  {outcome}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--sizes", type=int, nargs="+", default=[1_000, 10_000, 100_000])
    parser.add_argument("--queries", type=int, default=50)
    parser.add_argument("--scan-queries", type=int, default=3)
    parser.add_argument("--links", type=int, nargs="+", default=[8, 10, 12])
    parser.add_argument(
        "--compare", type=float, metavar="BUDGET", help="only the comparisons, with this budget"
    )
    args = parser.parse_args()
    print(f"machine: {platform.processor() or platform.machine()}, {platform.python_version()}, "
          f"networkx {nx.__version__}, numpy {np.__version__}")  # fmt: skip
    if args.compare is not None:
        compare_figures(args.compare)
        return

    total = max(args.sizes)
    t = time.perf_counter()
    with ProcessPoolExecutor(2, mp_context=multiprocessing.get_context("spawn")) as pool:
        rows = list(pool.map(keyed, codes(total), chunksize=500))
    print(f"\nbuilt {len(rows)} designs with their topology keys in "
          f"{time.perf_counter() - t:.1f} s (2 processes)")  # fmt: skip

    rng = random.Random(0)
    sample = [rows[i][2] for i in rng.sample(range(len(rows)), 300)]
    per_key = []
    for data in sample:
        design = parse_design(data)
        start = time.perf_counter()
        graph_key(level_graph(design, "topology"))
        per_key.append(time.perf_counter() - start)
    print(f"topology key per design (annotate + graph + hash): {stats(per_key)}")

    print("\nlookup against collections (keyed) and a plain VF2 scan of the same collection")
    for size in args.sizes:
        index: dict[str, list[int]] = {}
        for i, (key, _, _) in enumerate(rows[:size]):
            index.setdefault(key, []).append(i)
        queries = [relabelled(rows[i][2], rng) for i in rng.sample(range(size), args.queries)]
        lookups = []
        for q in queries:
            start = time.perf_counter()
            graph = level_graph(q, "topology")
            hits = [i for i in index.get(graph_key(graph), []) if match(graph, rows[i][1])]
            lookups.append(time.perf_counter() - start)
            assert len(hits) == 1
        scans = []
        for q in queries[: args.scan_queries]:
            start = time.perf_counter()
            graph = level_graph(q, "topology")
            hits = [i for i in range(size) if match(graph, rows[i][1]) is not None]
            scans.append(time.perf_counter() - start)
            assert len(hits) == 1
        ratio = statistics.median(scans) / statistics.median(lookups)
        print(f"  {size:>7d} designs: keyed {stats(lookups)} | scan median "
              f"{statistics.median(scans) * 1e3:9.1f} ms | scan / keyed {ratio:8.0f}x")  # fmt: skip

    print("\nenumeration of 1-DOF planar kinematic chains (one core)")
    for links in args.links:
        start = time.perf_counter()
        found = enumerate_chains(links, 1)
        print(f"  {links:2d} links: {len(found):5d} chains in {time.perf_counter() - start:7.2f} s")


if __name__ == "__main__":
    main()
