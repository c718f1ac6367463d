"""Enumeration of planar simple-jointed kinematic chains (catalog.enumerate)."""

from __future__ import annotations

import itertools
import json
import tracemalloc
from collections.abc import Iterable, Iterator

import networkx as nx
import pytest
from networkx.algorithms import isomorphism as nxiso
from networkx.generators.atlas import graph_atlas_g
from typer.testing import CliRunner

from catalog import enumerate as chains_module
from catalog.canonical import canonical_form
from catalog.cli import app
from catalog.enumerate import (
    JOINT_LABEL,
    LINK_LABEL,
    MAX_LINKS,
    count_chains,
    degree_counts,
    enumerate_chain_edges,
    enumerate_chains,
    joint_count,
    mobility,
)
from catalog.errors import LimitExceededError, TimeBudgetExceededError
from catalog.isomorphism import graph_key
from catalog.parallel import LocalExecutor

# OEIS A233288: 1-DOF chains with 4, 6, 8, 10, 12 links
PUBLISHED_F1 = {4: 1, 6: 2, 8: 16, 10: 230, 12: 6856}
# the table of docs/ISOMORPHISM.md beyond the published terms (the F = 1 figure of 14 links
# and the F = 2, 3 figures are the method's, reproduced by the previous enumeration that
# deduplicated every chain through keys confirmed by VF2)
TABLE = {(14, 1): 318162, (11, 2): 839, (13, 2): 29685, (12, 3): 2422, (14, 3): 97194}
# the sizes whose items are checked pairwise: links 4 to 11, F = 1 to 3 (the families
# that are not empty)
SMALL = [
    (n, f) for n in range(4, 12) for f in (1, 2, 3) if f <= n - 3 and joint_count(n, f) is not None
]


@pytest.fixture(scope="module")
def ten_bar() -> list[nx.Graph]:
    return list(enumerate_chains(10, 1))


@pytest.fixture(scope="module")
def small_families() -> dict[tuple[int, int], list[nx.Graph]]:
    return {(n, f): list(enumerate_chains(n, f)) for n, f in SMALL}


# --------------------------------------------------------------------------- independent checks


def satisfies_definition(graph: nx.Graph, dof: int) -> bool:
    """The definition, checked by brute force over every set of links."""
    n = graph.number_of_nodes()
    if sorted(graph.nodes) != list(range(n)):
        return False
    if 3 * (n - 1) - 2 * graph.number_of_edges() != dof:
        return False
    if not nx.is_connected(graph) or min(d for _, d in graph.degree()) < 2:
        return False
    if any(a == b for a, b in graph.edges()):
        return False
    edge_masks = [(1 << a) | (1 << b) for a, b in graph.edges()]
    for mask in range(1 << n):
        k = mask.bit_count()
        if k < 2:
            continue
        inside = sum(1 for m in edge_masks if m & mask == m)
        if 3 * (k - 1) - 2 * inside < 1:
            return False
    return True


def degree_groups(graphs: Iterable[nx.Graph]) -> list[list[nx.Graph]]:
    """The graphs grouped by degree sequence (isomorphic graphs share one)."""
    groups: dict[tuple[int, ...], list[nx.Graph]] = {}
    for g in graphs:
        groups.setdefault(tuple(sorted(d for _, d in g.degree())), []).append(g)
    return list(groups.values())


def pairwise_non_isomorphic(graphs: list[nx.Graph]) -> bool:
    """No two graphs isomorphic (networkx VF2++, within equal degree sequences)."""
    return not any(
        nx.vf2pp_is_isomorphic(a, b)
        for group in degree_groups(graphs)
        for a, b in itertools.combinations(group, 2)
    )


def _sparse(graph: nx.Graph) -> bool:
    """F(S) >= 1 for every set S of at least two vertices (isolated vertices allowed)."""
    index = {v: i for i, v in enumerate(graph)}
    edge_masks = [(1 << index[a]) | (1 << index[b]) for a, b in graph.edges()]
    for mask in range(1 << len(index)):
        k = mask.bit_count()
        if k >= 2 and 3 * (k - 1) - 2 * sum(1 for m in edge_masks if m & mask == m) < 1:
            return False
    return True


def _classes(graphs: Iterable[nx.Graph]) -> list[nx.Graph]:
    groups: dict[tuple[int, ...], list[nx.Graph]] = {}
    found: list[nx.Graph] = []
    for g in graphs:
        group = groups.setdefault(tuple(sorted(d for _, d in g.degree())), [])
        if not any(nx.is_isomorphic(g, h) for h in group):
            group.append(g)
            found.append(g)
    return found


@pytest.fixture(scope="module")
def brute_force_counts() -> dict[tuple[int, int], int]:
    """Counts for up to 8 links from the graph atlas (every graph on up to 7 vertices).

    A chain with 8 links has a link of degree 2 (the average degree is below 3);
    removing it leaves a 7-vertex graph without rigid subsets, so every chain is a
    sparse atlas graph plus one vertex joined to two of its vertices.
    """
    counts: dict[tuple[int, int], int] = {}
    sparse7: list[nx.Graph] = []
    for g in graph_atlas_g():
        n = g.number_of_nodes()
        if n == 0:
            continue
        if not _sparse(g):
            continue
        if n == 7:
            sparse7.append(g)
        if nx.is_connected(g) and min(d for _, d in g.degree()) >= 2:
            dof = 3 * (n - 1) - 2 * g.number_of_edges()
            counts[(n, dof)] = counts.get((n, dof), 0) + 1
    grown = []
    for h in sparse7:
        for a, b in itertools.combinations(list(h), 2):
            g = h.copy()
            g.add_edges_from([(7, a), (7, b)])
            if nx.is_connected(g) and min(d for _, d in g.degree()) >= 2 and _sparse(g):
                grown.append(g)
    for g in _classes(grown):
        dof = 3 * 7 - 2 * g.number_of_edges()
        counts[(8, dof)] = counts.get((8, dof), 0) + 1
    return counts


# --------------------------------------------------------------------------- counts


@pytest.mark.parametrize(("links", "expected"), sorted(PUBLISHED_F1.items()))
def test_published_one_dof_counts(links: int, expected: int, ten_bar: list[nx.Graph]) -> None:
    assert count_chains(links) == expected
    if links == 10:
        assert len(ten_bar) == expected


@pytest.mark.parametrize(("links", "dof"), [(11, 2), (12, 3)])
def test_table_counts(links: int, dof: int) -> None:
    assert count_chains(links, dof) == TABLE[(links, dof)]


@pytest.mark.slow
@pytest.mark.parametrize(("links", "dof"), [(14, 1), (13, 2), (14, 3)])
def test_table_counts_of_the_largest_sizes(links: int, dof: int) -> None:
    assert count_chains(links, dof) == TABLE[(links, dof)]


@pytest.mark.parametrize("links", range(1, 9))
@pytest.mark.parametrize("dof", range(1, 6))
def test_counts_agree_with_brute_force(
    links: int, dof: int, brute_force_counts: dict[tuple[int, int], int]
) -> None:
    assert count_chains(links, dof) == brute_force_counts.get((links, dof), 0)


def test_brute_force_reproduces_published_counts(
    brute_force_counts: dict[tuple[int, int], int],
) -> None:
    assert {n: brute_force_counts.get((n, 1), 0) for n in (4, 6, 8)} == {4: 1, 6: 2, 8: 16}


def test_small_multi_dof_counts_by_hand() -> None:
    # F = 2: the five-bar; 7 links: three theta chains and two four-bars sharing a link
    assert count_chains(5, 2) == 1
    assert count_chains(7, 2) == 4
    # F = 3: the six-bar loop
    assert count_chains(6, 3) == 1
    assert joint_count(7, 2) == 8


def test_parity_or_mobility_without_chain_gives_nothing() -> None:
    assert joint_count(5, 1) is None
    assert list(enumerate_chains(5, 1)) == []
    assert count_chains(9, 1) == 0
    assert count_chains(3, 1) == 0  # the triangle is rigid
    assert count_chains(2, 1) == 0  # a single joint leaves links of degree 1
    assert count_chains(6, 5) == 0  # beyond F = n - 3


# --------------------------------------------------------------------------- no duplicates


@pytest.mark.parametrize(("links", "dof"), SMALL)
def test_items_have_distinct_canonical_keys(
    links: int, dof: int, small_families: dict[tuple[int, int], list[nx.Graph]]
) -> None:
    chains = small_families[(links, dof)]
    keys = {canonical_form(g, node_label="label", edge_label="label").key for g in chains}
    assert len(keys) == len(chains) == count_chains(links, dof)


@pytest.mark.parametrize(("links", "dof"), [(n, f) for n, f in SMALL if n <= 9])
def test_items_are_pairwise_non_isomorphic_by_vf2pp(
    links: int, dof: int, small_families: dict[tuple[int, int], list[nx.Graph]]
) -> None:
    chains = small_families[(links, dof)]
    assert chains
    assert pairwise_non_isomorphic(chains)


@pytest.mark.parametrize(
    ("links", "dof"), [(12, 1), pytest.param(13, 2, marks=pytest.mark.slow), (12, 3)]
)
def test_items_of_larger_sizes_have_distinct_canonical_keys(links: int, dof: int) -> None:
    keys: set[str] = set()
    total = 0
    for g in enumerate_chains(links, dof):
        keys.add(canonical_form(g, node_label="label", edge_label="label").key)
        total += 1
    assert len(keys) == total == TABLE.get((links, dof), PUBLISHED_F1.get(links))


def _skeleton_families() -> Iterator[tuple[tuple[int, ...], list[chains_module._Skeleton]]]:
    """The skeletons of every assortment of 6 to 12 links, F = 1 to 3."""
    clock = chains_module._Clock(None)
    for links, dof in itertools.product(range(6, 13), (1, 2, 3)):
        if joint_count(links, dof) is None:
            continue
        for degrees in chains_module._assortments(links, dof):
            if degrees:
                binaries = links - len(degrees)
                cap = dof - 1 if len(degrees) > 1 else dof
                found = list(chains_module._skeletons(degrees, binaries, cap, clock))
                yield degrees, found


def _labelled_matcher(a: nx.Graph, b: nx.Graph) -> nxiso.GraphMatcher:
    same = nxiso.categorical_node_match("label", None)
    return nxiso.GraphMatcher(
        a, b, node_match=same, edge_match=nxiso.categorical_edge_match("label", None)
    )


def test_skeletons_are_one_per_class_and_their_groups_complete() -> None:
    """The two ingredients of the duplicate-freeness: no two skeletons of an assortment
    isomorphic (VF2 with the labels), and the automorphisms listed are the whole
    group (VF2's list of the self-isomorphisms)."""
    clock = chains_module._Clock(None)
    symmetric = 0
    for _, found in _skeleton_families():
        graphs = [s.graph() for s in found]
        for a, b in itertools.combinations(graphs, 2):
            assert not _labelled_matcher(a, b).is_isomorphic()
        for s, g in zip(found, graphs, strict=True):
            mine = set(chains_module._automorphisms(s, clock))
            theirs = {
                tuple(m[v] for v in range(len(s.degrees)))
                for m in _labelled_matcher(g, g).isomorphisms_iter()
            }
            assert mine == theirs
        symmetric += sum(1 for s in found if len(chains_module._automorphisms(s, clock)) > 1)
    assert symmetric > 0


def _admissible_rows(
    skeleton: chains_module._Skeleton,
    options: list[chains_module._Options],
    binaries: int,
    cap: int,
) -> Iterator[tuple[int, ...]]:
    """The rows of option indices that sum to ``binaries`` within the excess cap and
    leave no rigid vertex set, one row at a time (``W(T) <= 3|T| - 4``)."""
    ends = chains_module._ends(skeleton)
    size = len(skeleton.degrees)

    def rows(prefix: tuple[int, ...], total: int) -> Iterator[tuple[int, ...]]:
        if len(prefix) == len(options):
            if total == binaries:
                yield prefix
            return
        opt = options[len(prefix)]
        for c, ks in enumerate(opt.values):
            if total + sum(ks) <= binaries:
                yield from rows((*prefix, c), total + sum(ks))

    for row in rows((), 0):
        lengths = [options[p].values[c] for p, c in enumerate(row)]
        if sum(max(0, k - 2) for ks in lengths for k in ks) > cap:
            continue
        weight = {
            end: sum(max(0, 2 - k) for k in ks) for end, ks in zip(ends, lengths, strict=True)
        }
        if all(
            sum(w for (a, b), w in weight.items() if a != b and a in t and b in t) <= 3 * r - 4
            for r in range(2, size + 1)
            for t in itertools.combinations(range(size), r)
        ):
            yield row


def test_distributions_are_the_least_of_each_admissible_orbit() -> None:
    """For every skeleton of 8 to 10 links: the rows kept are exactly the least row of
    each orbit of the admissible rows, the rows and their images built one at a time."""
    clock = chains_module._Clock(None)
    checked = 0
    for links, dof in [(8, 1), (9, 2), (10, 1), (10, 3)]:
        for degrees in chains_module._assortments(links, dof):
            if not degrees:
                continue
            binaries = links - len(degrees)
            cap = dof - 1 if len(degrees) > 1 else dof
            for s in chains_module._skeletons(degrees, binaries, cap, clock):
                options = chains_module._position_options(s, binaries, cap)
                kept = [
                    tuple(row)
                    for block in chains_module._distributions(s, options, binaries, cap, clock)
                    for row in block.tolist()
                ]
                assert kept == sorted(set(kept))
                ends = chains_module._ends(s)
                sigmas = chains_module._automorphisms(s, clock)
                minima = set()
                for row in _admissible_rows(s, options, binaries, cap):
                    images = []
                    for sigma in sigmas:
                        image = {}
                        for (a, b), c in zip(ends, row, strict=True):
                            image[(min(sigma[a], sigma[b]), max(sigma[a], sigma[b]))] = c
                        images.append(tuple(image[end] for end in ends))
                    minima.add(min(images))
                assert set(kept) == minima
                checked += len(kept)
    # the counts of the four families, none of which holds the cycle
    assert checked == 16 + 40 + 230 + 98


# --------------------------------------------------------------------------- structure


def test_four_bar_is_the_four_cycle() -> None:
    (four_bar,) = enumerate_chains(4)
    assert nx.is_isomorphic(four_bar, nx.cycle_graph(4))


def test_watt_and_stephenson() -> None:
    chains = list(enumerate_chains(6))
    assert len(chains) == 2
    kinds = set()
    for g in chains:
        assert sorted((d for _, d in g.degree()), reverse=True) == [3, 3, 2, 2, 2, 2]
        a, b = (v for v, d in g.degree() if d == 3)
        kinds.add("watt" if g.has_edge(a, b) else "stephenson")
    assert kinds == {"watt", "stephenson"}


def test_chains_are_labelled_and_keyed() -> None:
    for g in enumerate_chains(8):
        assert sorted(g.nodes) == list(range(8))
        assert all(data["label"] == LINK_LABEL for _, data in g.nodes(data=True))
        assert all(data["label"] == JOINT_LABEL for _, _, data in g.edges(data=True))
        assert graph_key(g).startswith("canon-")
        assert mobility(g) == 1
        assert degree_counts(g) == dict(sorted(degree_counts(g).items()))


def test_edges_are_the_graphs_joints() -> None:
    graphs = list(enumerate_chains(10, 3))
    edges = list(enumerate_chain_edges(10, 3))
    assert len(edges) == len(graphs) == 98
    for g, e in zip(graphs, edges, strict=True):
        assert e == tuple(sorted((min(a, b), max(a, b)) for a, b in g.edges()))
        assert degree_counts(e) == degree_counts(g)
    # the links of degree 3 or more come first, by non-increasing degree
    for g in graphs:
        degrees = [g.degree(v) for v in range(10)]
        heavy = [d for d in degrees if d > 2]
        assert degrees[: len(heavy)] == sorted(heavy, reverse=True)


@pytest.mark.parametrize(
    ("links", "dof"), [(4, 1), (6, 1), (8, 1), (7, 2), (9, 2), (8, 3), (10, 3)]
)
def test_chains_satisfy_definition(
    links: int, dof: int, small_families: dict[tuple[int, int], list[nx.Graph]]
) -> None:
    chains = small_families[(links, dof)]
    assert chains
    assert all(satisfies_definition(g, dof) for g in chains)


def test_ten_bar_chains_satisfy_definition_and_are_distinct(ten_bar: list[nx.Graph]) -> None:
    assert all(satisfies_definition(g, 1) for g in ten_bar)
    assert pairwise_non_isomorphic(ten_bar)
    # classic properties of 1-DOF chains: 2-connected, at most two binary links in series
    for g in ten_bar:
        assert nx.is_biconnected(g)
        binary = [v for v, d in g.degree() if d == 2]
        series = g.subgraph(binary)
        assert all(len(c) <= 2 for c in nx.connected_components(series))


# --------------------------------------------------------------------------- streaming


def test_chains_are_streamed_in_constant_memory() -> None:
    """12 links: listing the 6 856 chains one at a time and counting them hold a few
    megabytes (the list of the graphs alone takes about 65 MB)."""
    count_chains(8)  # caches and imports outside the measure
    tracemalloc.start()
    try:
        seen = sum(1 for _ in enumerate_chains(12, 1))
        _, streamed = tracemalloc.get_traced_memory()
        tracemalloc.reset_peak()
        counted = count_chains(12, 1)
        _, counting = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert seen == counted == 6856
    assert streamed < 10e6
    assert counting < 10e6


def test_the_first_chain_comes_before_the_others_are_built() -> None:
    chains = enumerate_chains(MAX_LINKS, 1, time_budget=60)
    first = next(chains)
    assert first.number_of_nodes() == MAX_LINKS
    assert satisfies_definition(first, 1)


# --------------------------------------------------------------------------- errors


def test_time_budget_of_zero_raises_at_the_call() -> None:
    with pytest.raises(TimeBudgetExceededError):
        enumerate_chains(8, time_budget=0)
    with pytest.raises(TimeBudgetExceededError):
        count_chains(4, 1, time_budget=0.0)


def test_time_budget_is_read_while_streaming_and_counting() -> None:
    # 14 links take seconds; a budget of 0.05 s stops both in the middle
    chains = enumerate_chains(14, 1, time_budget=0.05)
    with pytest.raises(TimeBudgetExceededError):
        for _ in chains:
            pass
    with pytest.raises(TimeBudgetExceededError):
        count_chains(14, 1, time_budget=0.05)


@pytest.mark.parametrize(
    ("links", "dof", "field"), [(MAX_LINKS + 1, 1, "links"), (0, 1, "links"), (8, 0, "dof")]
)
def test_unsupported_arguments(links: int, dof: int, field: str) -> None:
    assert MAX_LINKS == 16
    with pytest.raises(LimitExceededError) as info:
        enumerate_chains(links, dof)
    assert [p.field for p in info.value.problems] == [field]
    with pytest.raises(LimitExceededError):
        count_chains(links, dof)


# --------------------------------------------------------------------------- command line


def test_cli_count_json() -> None:
    result = CliRunner().invoke(
        app, ["enumerate", "chains", "--links", "8", "--dof", "1", "--count", "--json"]
    )
    assert result.exit_code == 0, result.output
    assert json.loads(result.stdout) == {"links": 8, "dof": 1, "count": 16}
    assert result.stdout.strip() == '{"links": 8, "dof": 1, "count": 16}'
    twelve = CliRunner().invoke(app, ["enumerate", "chains", "--links", "12", "--count"])
    assert twelve.stdout.strip() == "6856"


def test_cli_lists_chains_as_json() -> None:
    result = CliRunner().invoke(app, ["enumerate", "chains", "--links", "6", "--json"])
    assert result.exit_code == 0, result.output
    lines = [json.loads(line) for line in result.stdout.splitlines()]
    assert len(lines) == 2
    graphs = []
    for line in lines:
        assert set(line) == {"links", "dof", "edges", "degrees"}
        assert (line["links"], line["dof"]) == (6, 1)
        assert line["degrees"] == {"2": 4, "3": 2}
        g = nx.Graph()
        g.add_nodes_from(range(6))
        g.add_edges_from(map(tuple, line["edges"]))
        assert satisfies_definition(g, 1)
        graphs.append(g)
    assert not nx.is_isomorphic(*graphs)


def test_cli_text_output() -> None:
    result = CliRunner().invoke(app, ["enumerate", "chains", "--links", "8"])
    assert result.exit_code == 0, result.output
    assert len(result.stdout.splitlines()) == 16
    assert result.stdout.splitlines()[0].split()[:2] == ["4^2", "2^6"]
    count = CliRunner().invoke(app, ["enumerate", "chains", "--links", "8", "--count"])
    assert count.stdout.strip() == "16"


def test_cli_domain_errors_exit_2() -> None:
    result = CliRunner().invoke(
        app, ["enumerate", "chains", "--links", str(MAX_LINKS + 1), "--count", "--json"]
    )
    assert result.exit_code == 2
    assert json.loads(result.stdout)["error"]["kind"] == "limit-exceeded"
    late = CliRunner().invoke(
        app, ["enumerate", "chains", "--links", "8", "--time-budget", "0", "--json"]
    )
    assert late.exit_code == 2
    assert json.loads(late.stdout)["error"]["kind"] == "time-budget-exceeded"


def test_cli_stops_a_listing_past_its_budget() -> None:
    result = CliRunner().invoke(
        app, ["enumerate", "chains", "--links", "14", "--budget", "0.2", "--json"]
    )
    assert result.exit_code == 2
    *chains, last = [json.loads(line) for line in result.stdout.splitlines()]
    assert last["error"]["kind"] == "time-budget-exceeded"
    assert all(line["links"] == 14 and len(line["edges"]) == 19 for line in chains)


def test_counts_on_a_process_pool_are_the_published_ones() -> None:
    """Each link assortment counted by a worker of its own: 12 links of 1 DOF are
    6 856 chains, of 3 DOF 2 422 (the published counts above)."""
    with LocalExecutor(2) as pool:
        assert count_chains(12, 1, executor=pool) == PUBLISHED_F1[12]
        assert count_chains(12, 3, executor=pool) == TABLE[(12, 3)]
    result = CliRunner().invoke(
        app, ["enumerate", "chains", "-n", "10", "--count", "--workers", "2", "--json"]
    )
    assert result.exit_code == 0, result.output
    assert json.loads(result.output) == {"links": 10, "dof": 1, "count": 230}
