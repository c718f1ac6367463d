"""Benchmark of the isomorphism engine. Run: ``python bench/isomorphism.py``.

Prints the key computation time per design, the lookup latency (key, bucket,
mapping of the candidates from their canonical orders) against collections of
1 000, 10 000 and 100 000 designs beside a plain VF2 scan of the same collection
in the same run, and the enumeration time of 1-DOF planar kinematic chains of 8,
10 and 12 links.

The collections are the designs decoded from serial topology codes (all 5 958
five-joint and 44 064 six-joint codes, then seven-joint codes in enumeration
order), each a distinct topology with a generic geometry; the queries are
members of the collection with new ids and their joints in another order.

``--keys`` prints instead the key computation per seed design (canonical form
against the former Weisfeiler-Lehman hash, and the VF2 confirmation the former
keys needed), ``--search`` the cost of a catalogue search (``find_isomorphic``,
what ``POST /isomorphism`` runs) on a catalogue of the seeds and SerRobLib, by
exact keys and by the former WL keys confirmed with VF2.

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
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import networkx as nx
import numpy as np

from catalog.canonical import canonical_mapping
from catalog.enumerate import enumerate_chains
from catalog.errors import TimeBudgetExceededError
from catalog.io.documents import load_design, read_designs
from catalog.isomorphism import (
    compare,
    design_keys,
    graph_form,
    graph_key,
    level_graph,
    match,
)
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


def wl_key(graph: nx.Graph) -> str:
    """The former key (``wl-nx-1``): a Weisfeiler-Lehman hash, 5 rounds, 16 bytes."""
    digest = nx.weisfeiler_lehman_graph_hash(
        graph, node_attr="label", edge_attr="label", iterations=5, digest_size=16
    )
    return f"wl-nx-1:{graph.number_of_nodes()}:{graph.number_of_edges()}:{digest}"


def wl_design_keys(design: Design) -> dict[str, str]:
    """The former :func:`design_keys`: the same graphs, hashed by :func:`wl_key`."""
    ann = annotate(design)
    return {
        "composition": wl_key(level_graph(design, "composition")),
        "composition_unactuated": wl_key(level_graph(design, "composition", actuation=False)),
        "topology": wl_key(level_graph(design, "topology", annotations=ann)),
    }


def renamed(data: dict, rng: random.Random) -> dict:
    """A design document with new joint and link ids (constraints included), its
    joints and links in another order."""
    doc = json.loads(json.dumps(data))
    ids = [j["id"] for j in doc["joints"]] + [link["id"] for link in doc["links"]]
    fresh = [f"n{k}" for k in range(len(ids))]
    rng.shuffle(fresh)
    rename = dict(zip(ids, fresh, strict=True))

    def axis(name: str) -> str:
        head, _, k = name.partition("#")
        return rename[head] + (f"#{k}" if k else "")

    for j in doc["joints"]:
        j["id"] = rename[j["id"]]
        j["links"] = [rename[x] for x in j["links"]]
    doc["links"] = [{**link, "id": rename[link["id"]]} for link in doc["links"]]
    rng.shuffle(doc["joints"])
    rng.shuffle(doc["links"])
    doc["base"] = rename[doc["base"]]
    if doc.get("end_effector"):
        doc["end_effector"] = rename[doc["end_effector"]]
    for c in doc.get("constraints", []):
        c["axes"] = [axis(a) for a in c["axes"]]
        for q in c.get("equal") or []:
            for kind, names in list(q.items()):
                if kind != "value" and names is not None:
                    q[kind] = [axis(a) for a in names]
    doc.pop("expected", None)
    return doc


SYMMETRIC = ("gough_stewart_6ups", "hexa_6rus", "delta_clavel", "linear_delta", "tsai_3upu")


def seed_data() -> dict[str, dict]:
    return {
        p.stem: design_dict(next(read_designs(p))) for p in sorted((ROOT / "seeds").glob("*.yaml"))
    }


def timed(run: Callable[[], object], repeat: int) -> float:
    """The median time of ``run`` over ``repeat`` calls (seconds)."""
    samples = []
    for _ in range(repeat):
        start = time.perf_counter()
        run()
        samples.append(time.perf_counter() - start)
    return statistics.median(samples)


def key_figures(repeat: int) -> None:
    """Key computation per seed design: canonical form against the former WL hash."""
    seeds = seed_data()
    rng = random.Random(3)
    rows = []
    for stem, data in seeds.items():
        design = parse_design(data)
        graph = level_graph(design, "topology")
        other = level_graph(load_design(renamed(data, rng)), "topology")
        rows.append(
            (
                stem,
                graph.number_of_nodes(),
                timed(lambda g=graph: graph_key(g), repeat),
                timed(lambda g=graph: wl_key(g), repeat),
                timed(lambda d=design: design_keys(d), repeat),
                timed(lambda d=design: wl_design_keys(d), repeat),
                # what the former keys needed beside: VF2 confirming a renamed copy,
                # against the canonical mapping of the two forms
                timed(lambda g=graph, h=other: match(g, h), max(1, repeat // 4)),
                timed(
                    lambda g=graph, h=other: canonical_mapping(graph_form(g), graph_form(h)), repeat
                ),
            )
        )
    print(f"\nkeys of the {len(rows)} seeds (median of {repeat} runs each; ms)")
    print(f"  {'':28s} {'nodes':>5s} {'canon':>8s} {'WL':>8s} | {'keys':>8s} {'WL keys':>8s}"
          f" | {'VF2 confirm':>11s} {'canon map':>9s}")  # fmt: skip
    for row in rows:
        if row[0] in SYMMETRIC:
            name, nodes, *ts = row
            cells = [f"{t * 1e3:8.3f}" for t in ts]
            print(f"  {name:28s} {nodes:5d} {cells[0]} {cells[1]} | {cells[2]} {cells[3]}"
                  f" | {ts[4] * 1e3:11.3f} {ts[5] * 1e3:9.3f}")  # fmt: skip
    names = ["topology key (canonical)", "topology key (WL, former)",
             "design_keys (annotate, 3 graphs, 3 canonical keys)", "design_keys (WL, former)",
             "VF2 confirmation of a renamed copy (former)",
             "canonical mapping of a renamed copy (2 forms)"]  # fmt: skip
    for k, name in enumerate(names):
        print(f"  {name:52s} {stats([row[2 + k] for row in rows])}")


def find_wl(repository: Any, design: Design, time_budget: float) -> list[tuple[Any, dict]]:
    """The former ``find_isomorphic`` at the topology level: the WL key's bucket
    (stored keys of :func:`wl_key`), each candidate confirmed by VF2."""
    deadline = time.perf_counter() + time_budget
    graph = level_graph(design, "topology")
    found = []
    for record in repository.by_key("topology", wl_key(graph)):
        mapping = match(graph, level_graph(record.design(), "topology"), deadline=deadline)
        if mapping is not None:
            found.append((record, mapping))
    return found


def search_figures(queries: int) -> None:
    """A catalogue search (``find_isomorphic``, topology level) on the seeds and
    SerRobLib: exact keys against the former WL keys confirmed with VF2."""
    import shutil
    import tempfile

    from sqlalchemy import update

    from catalog.catalogue import Catalogue
    from catalog.io.serroblib import read_tables, row_to_document
    from catalog.kinematics.motion import MobilityOptions
    from catalog.resources import serroblib_dir
    from catalog.store import Repository, make_engine, upgrade
    from catalog.store.models import DesignRow

    seeds = seed_data()
    serroblib = [design_dict(load_design(row_to_document(r))) for r in read_tables(serroblib_dir())]
    folder = Path(tempfile.mkdtemp(prefix="manipcat-bench-"))
    try:
        url = f"sqlite:///{folder / 'canon.sqlite'}"
        upgrade(url)
        engine = make_engine(url)
        catalogue = Catalogue(Repository(engine), options=MobilityOptions(finite=False))
        start = time.perf_counter()
        items = [(f"seed:{k}", d) for k, d in seeds.items()]
        items += [(f"serroblib:{i}", d) for i, d in enumerate(serroblib)]
        report = catalogue.import_items(items, mode="per-item", dedup="none")
        catalogue.close()
        print(f"\ncatalogue: {report.stored} designs (33 seeds, {len(serroblib)} SerRobLib chains)"
              f" imported in {time.perf_counter() - start:.1f} s")  # fmt: skip
        # the same catalogue keyed by the former algorithm
        shutil.copy(folder / "canon.sqlite", folder / "wl.sqlite")
        wl_engine = make_engine(f"sqlite:///{folder / 'wl.sqlite'}")
        wl_repo = Repository(wl_engine)
        with wl_engine.begin() as connection:
            for record in wl_repo.iter_all():
                key = wl_key(level_graph(record.design(), "topology"))
                connection.execute(
                    update(DesignRow)
                    .where(DesignRow.id == record.id)
                    .values(topology_key=key, key_algorithm="wl-nx-1")
                )
        rng = random.Random(7)
        cases = [(stem, renamed(data, rng)) for stem, data in seeds.items()]
        picked = rng.sample(range(len(serroblib)), min(queries, len(serroblib)))
        cases += [(f"serroblib:{i}", renamed(serroblib[i], rng)) for i in picked]
        new, old, per_seed = [], [], {}
        for name, doc in cases:
            design = load_design(doc)
            t_new = timed(lambda d=design: catalogue.find(d, time_budget=60.0), 3)
            t_old = timed(lambda d=design: find_wl(wl_repo, d, 60.0), 3)
            hits_new = sorted(r.id for r, _ in catalogue.find(design, time_budget=60.0))
            hits_old = sorted(r.id for r, _ in find_wl(wl_repo, design, 60.0))
            assert hits_new == hits_old and hits_new, name
            new.append(t_new)
            old.append(t_old)
            per_seed[name] = (t_new, t_old, len(hits_new))
        print(f"search by topology, {len(cases)} renamed queries (33 seeds, {len(picked)} chains)")
        print(f"  exact keys, canonical mappings: {stats(new)}")
        print(f"  WL keys + VF2 (former):         {stats(old)}")
        for name in (*SYMMETRIC, "puma560", "ur5"):
            t_new, t_old, hits = per_seed[name]
            print(f"  {name:28s} {t_new * 1e3:8.2f} ms against {t_old * 1e3:8.2f} ms"
                  f" ({hits} hit{'s' if hits != 1 else ''})")  # fmt: skip
        engine.dispose()
        wl_engine.dispose()
    finally:
        shutil.rmtree(folder, ignore_errors=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--sizes", type=int, nargs="+", default=[1_000, 10_000, 100_000])
    parser.add_argument("--queries", type=int, default=50)
    parser.add_argument("--scan-queries", type=int, default=3)
    parser.add_argument("--links", type=int, nargs="+", default=[8, 10, 12])
    parser.add_argument(
        "--compare", type=float, metavar="BUDGET", help="only the comparisons, with this budget"
    )
    parser.add_argument("--keys", action="store_true", help="only the keys of the seeds")
    parser.add_argument("--search", action="store_true", help="only the catalogue search")
    parser.add_argument("--repeat", type=int, default=21, help="runs per timing of --keys")
    args = parser.parse_args()
    print(f"machine: {platform.processor() or platform.machine()}, {platform.python_version()}, "
          f"networkx {nx.__version__}, numpy {np.__version__}")  # fmt: skip
    if args.compare is not None:
        compare_figures(args.compare)
        return
    if args.keys or args.search:
        if args.keys:
            key_figures(args.repeat)
        if args.search:
            search_figures(args.queries)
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
            form = graph_form(graph)
            hits = [
                i
                for i in index.get(graph_key(graph, form=form), [])
                if canonical_mapping(form, graph_form(rows[i][1])) is not None
            ]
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
        found = list(enumerate_chains(links, 1))
        print(f"  {links:2d} links: {len(found):5d} chains in {time.perf_counter() - start:7.2f} s")


if __name__ == "__main__":
    main()
