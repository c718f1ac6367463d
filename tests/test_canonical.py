"""Canonical forms of labelled graphs: equal keys exactly for isomorphic graphs."""

from __future__ import annotations

import contextlib
import hashlib
import itertools
import json
import random
import time
from collections.abc import Hashable, Mapping
from pathlib import Path

import networkx as nx
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from catalog.canonical import (
    CERTIFICATE_FORMAT,
    CanonicalForm,
    canonical_form,
    canonical_mapping,
    certificate,
)
from catalog.errors import TimeBudgetExceededError
from catalog.io.documents import read_designs
from catalog.isomorphism import graph_key, level_graph, match

SEEDS = Path(__file__).resolve().parents[1] / "seeds"
STEMS = sorted(p.stem for p in SEEDS.glob("*.yaml"))
LEVELS = [("composition", True), ("composition", False), ("topology", True)]


def shuffled(graph: nx.Graph, rng: random.Random) -> nx.Graph:
    """The same graph under new node names, nodes and edges inserted in another order."""
    nodes = list(graph.nodes)
    names = [("n", k) for k in range(len(nodes))]
    rng.shuffle(names)
    rename = dict(zip(nodes, names, strict=True))
    out = type(graph)()
    items = [(rename[v], dict(data)) for v, data in graph.nodes(data=True)]
    rng.shuffle(items)
    out.add_nodes_from(items)
    edges = [(rename[u], rename[v], dict(data)) for u, v, data in graph.edges(data=True)]
    rng.shuffle(edges)
    out.add_edges_from(edges)
    return out


def subdivided(graph: nx.Graph) -> nx.Graph:
    """Each edge replaced by a node carrying its label: labelled isomorphisms of two
    simple graphs are the node-labelled isomorphisms of their subdivisions."""
    out = nx.Graph()
    for v, label in graph.nodes(data="label"):
        out.add_node(("v", v), label=("node", label))
    for k, (u, v, label) in enumerate(graph.edges(data="label")):
        out.add_node(("e", k), label=("edge", label))
        out.add_edges_from([(("v", u), ("e", k)), (("e", k), ("v", v))])
    return out


def isomorphic(g1: nx.Graph, g2: nx.Graph) -> bool:
    """The oracle: networkx's VF2++ (node labels; edge labels through subdivision).
    VF2++ finds no mapping between two empty graphs: the empty mapping is one."""
    if g1.number_of_nodes() == g2.number_of_nodes() == 0:
        return True
    labels = {
        label for _, _, label in itertools.chain(g1.edges(data="label"), g2.edges(data="label"))
    }
    if len(labels) <= 1:
        return bool(nx.vf2pp_is_isomorphic(g1, g2, node_label="label"))
    return bool(nx.vf2pp_is_isomorphic(subdivided(g1), subdivided(g2), node_label="label"))


def assert_isomorphism(g1: nx.Graph, g2: nx.Graph, mapping: Mapping[Hashable, Hashable]) -> None:
    """``mapping`` is a bijection g1 -> g2 keeping node labels, edges and edge labels."""
    assert set(mapping) == set(g1.nodes)
    assert sorted(map(repr, mapping.values())) == sorted(map(repr, g2.nodes))
    for v in g1.nodes:
        assert g1.nodes[v].get("label") == g2.nodes[mapping[v]].get("label")
    assert g1.number_of_edges() == g2.number_of_edges()
    for u, v, label in g1.edges(data="label"):
        a, b = mapping[u], mapping[v]
        assert g2.has_edge(a, b)
        assert g2.edges[a, b].get("label") == label


def form(graph: nx.Graph) -> CanonicalForm:
    return canonical_form(graph, node_label="label", edge_label="label")


# --- random labelled graphs -------------------------------------------------------------


@st.composite
def labelled_graphs(draw: st.DrawFn, max_nodes: int = 9) -> nx.Graph:
    n = draw(st.integers(min_value=0, max_value=max_nodes))
    pairs = list(itertools.combinations(range(n), 2))
    edges = draw(st.lists(st.sampled_from(pairs), unique=True)) if pairs else []
    graph = nx.Graph()
    for v in range(n):
        graph.add_node(v, label=draw(st.sampled_from(["link", "joint"])))
    edge_labels = draw(st.sampled_from([[""], ["", "mid"]]))
    for u, v in edges:
        graph.add_edge(u, v, label=draw(st.sampled_from(edge_labels)))
    return graph


@settings(max_examples=300, deadline=None)
@given(labelled_graphs(), st.integers(min_value=0, max_value=2**32))
def test_a_relabelled_graph_has_the_same_form_and_the_orders_map_one_onto_the_other(
    graph: nx.Graph, salt: int
):
    other = shuffled(graph, random.Random(salt))
    a, b = form(graph), form(other)
    assert a.key == b.key
    assert a.certificate == b.certificate
    mapping = canonical_mapping(a, b)
    assert mapping is not None
    assert_isomorphism(graph, other, mapping)


def perturbed(graph: nx.Graph, how: int, salt: int) -> nx.Graph:
    """A graph close to ``graph``: two edges swapped keeping every degree, one node's
    or one edge's label changed, or one edge moved."""
    rng = random.Random(salt)
    out = graph.copy()
    edges = sorted(out.edges)
    if how == 0 and len(edges) >= 2 and out.number_of_nodes() >= 4:
        with contextlib.suppress(nx.NetworkXException):  # no swap possible
            nx.double_edge_swap(out, nswap=1, max_tries=100, seed=salt)
    elif how == 1 and out.number_of_nodes():
        v = rng.choice(sorted(out.nodes))
        out.nodes[v]["label"] = "joint" if out.nodes[v]["label"] == "link" else "link"
    elif how == 2 and edges:
        u, v = rng.choice(edges)
        out.edges[u, v]["label"] = "mid" if out.edges[u, v]["label"] == "" else ""
    elif how == 3 and edges:
        missing = [p for p in itertools.combinations(sorted(out.nodes), 2) if not out.has_edge(*p)]
        if missing:
            label = out.edges[rng.choice(edges)]["label"]
            out.remove_edge(*rng.choice(edges))
            out.add_edge(*rng.choice(missing), label=label)
    return shuffled(out, rng)


@settings(max_examples=300, deadline=None)
@given(
    labelled_graphs(max_nodes=8),
    st.integers(min_value=0, max_value=3),
    st.integers(min_value=0, max_value=2**32),
)
def test_keys_are_equal_exactly_when_the_oracle_finds_an_isomorphism(
    graph: nx.Graph, how: int, salt: int
):
    other = perturbed(graph, how, salt)
    assert (form(graph).key == form(other).key) == isomorphic(graph, other)


def test_random_pairs_of_graphs_of_one_size_and_labels():
    """Pairs drawn with the same nodes, edge count and label counts: the keys agree
    with the oracle on every pair (both answers occur)."""
    rng = random.Random(11)
    answers = []
    for _ in range(400):
        n = rng.randrange(2, 9)
        m = rng.randrange(0, n * (n - 1) // 2 + 1)
        node_labels = [rng.choice(["a", "b"]) for _ in range(n)]
        edge_labels = [rng.choice(["", "mid"]) for _ in range(m)]
        pair = []
        for _ in range(2):
            g = nx.Graph()
            g.add_nodes_from((v, {"label": label}) for v, label in enumerate(node_labels))
            chosen = rng.sample(list(itertools.combinations(range(n), 2)), m)
            g.add_edges_from(
                (u, v, {"label": lab}) for (u, v), lab in zip(chosen, edge_labels, strict=True)
            )
            pair.append(g)
        same = isomorphic(*pair)
        assert (form(pair[0]).key == form(pair[1]).key) == same
        answers.append(same)
    assert 20 < sum(answers) < 380


# --- the level graphs of the seeds --------------------------------------------------------


@pytest.mark.parametrize("stem", STEMS)
def test_every_level_graph_of_a_seed_keeps_its_form_under_relabelling(stem: str):
    design = next(read_designs(SEEDS / f"{stem}.yaml"))
    for k, (level, actuation) in enumerate(LEVELS):
        graph = level_graph(design, level, actuation=actuation)
        other = shuffled(graph, random.Random(k))
        a, b = form(graph), form(other)
        assert a.key == b.key
        mapping = canonical_mapping(a, b)
        assert mapping is not None
        assert_isomorphism(graph, other, mapping)


def test_seed_keys_agree_with_vf2_on_every_pair():
    """Equal keys exactly for the pairs VF2 (``match``) finds isomorphic: the 3-PRRR
    of Fig. 3 share their composition, Fig. 3(b) and the Tripteron their topology."""
    designs = {stem: next(read_designs(SEEDS / f"{stem}.yaml")) for stem in STEMS}
    shared = set()
    for level, actuation in LEVELS:
        graphs = {s: level_graph(d, level, actuation=actuation) for s, d in designs.items()}
        keys = {s: graph_key(g) for s, g in graphs.items()}
        for a, b in itertools.combinations(STEMS, 2):
            assert (keys[a] == keys[b]) == (match(graphs[a], graphs[b]) is not None), (a, b)
            if keys[a] == keys[b]:
                shared.add((level, actuation, a, b))
    assert ("topology", True, "fig3b_3prrr_translational", "tripteron") in shared
    assert ("composition", True, "fig3a_3prrr_zero_mobility", "fig3c_3prrr_generic") in shared
    assert ("topology", True, "fig4_planar_3rrr", "fig5_spherical_3rrr") not in shared


@pytest.mark.parametrize(
    ("stem", "automorphisms"),
    [("gough_stewart_6ups", 720), ("hexa_6rus", 48), ("delta_clavel", 48), ("fig4_planar_3rrr", 6)],
)
def test_symmetric_seeds_map_onto_every_relabelling(stem: str, automorphisms: int):
    """The parallel seeds with many automorphisms (counted by VF2++): each of a few
    relabellings gets the seed's key and an isomorphism from the canonical orders."""
    design = next(read_designs(SEEDS / f"{stem}.yaml"))
    graph = level_graph(design, "topology")
    assert sum(1 for _ in nx.vf2pp_all_isomorphisms(graph, graph, node_label="label")) == (
        automorphisms
    )
    a = form(graph)
    for salt in range(5):
        other = shuffled(graph, random.Random(salt))
        b = form(other)
        assert b.key == a.key
        mapping = canonical_mapping(a, b)
        assert mapping is not None
        assert_isomorphism(graph, other, mapping)


def test_a_design_of_sixty_four_identical_legs():
    """The most legs a notation may give: 64! automorphisms at the composition level."""
    from catalog.model import parse_design

    design = parse_design({"name": "many legs", "notation": "64-_R_R"})
    for level in ("composition", "topology"):
        graph = level_graph(design, level)
        other = shuffled(graph, random.Random(1))
        a, b = form(graph), form(other)
        assert a.key == b.key
        mapping = canonical_mapping(a, b)
        assert mapping is not None
        assert_isomorphism(graph, other, mapping)


# --- hard families ------------------------------------------------------------------------


def labelled(graph: nx.Graph) -> nx.Graph:
    """``graph`` with the node label ``v`` and the edge label ``e`` everywhere."""
    out = nx.Graph()
    out.add_nodes_from(graph.nodes, label="v")
    out.add_edges_from(graph.edges, label="e")
    return out


def wl_hash(graph: nx.Graph) -> str:
    return str(nx.weisfeiler_lehman_graph_hash(graph, node_attr="label", edge_attr="label"))


def shrikhande() -> nx.Graph:
    """The Cayley graph of Z4 x Z4 with generators ±(1, 0), ±(0, 1), ±(1, 1)."""
    g = nx.Graph()
    for x, y in itertools.product(range(4), repeat=2):
        for dx, dy in ((1, 0), (0, 1), (1, 1)):
            g.add_edge((x, y), ((x + dx) % 4, (y + dy) % 4))
    return g


def chang() -> nx.Graph:
    """A Chang graph: the triangular graph T(8) Seidel-switched on the four vertices
    of a perfect matching of K8."""
    t8 = nx.line_graph(nx.complete_graph(8))
    switched = t8.copy()
    matching = [(0, 1), (2, 3), (4, 5), (6, 7)]
    for u in matching:
        for v in t8.nodes:
            if v not in matching:
                if switched.has_edge(u, v):
                    switched.remove_edge(u, v)
                else:
                    switched.add_edge(u, v)
    return switched


HARD_PAIRS = {
    # srg(16, 6, 2, 2): the 4 x 4 rook's graph and the Shrikhande graph
    "rook-shrikhande": (
        nx.cartesian_product(nx.complete_graph(4), nx.complete_graph(4)),
        shrikhande(),
    ),
    # srg(28, 12, 6, 4): T(8) and a Chang graph
    "t8-chang": (nx.line_graph(nx.complete_graph(8)), chang()),
    # cubic graphs on 10 vertices: the Petersen graph and the pentagonal prism
    "petersen-prism": (
        nx.petersen_graph(),
        nx.cartesian_product(nx.cycle_graph(5), nx.complete_graph(2)),
    ),
    # 2-regular on 6 vertices: a hexagon and two triangles
    "hexagon-triangles": (
        nx.cycle_graph(6),
        nx.disjoint_union(nx.cycle_graph(3), nx.cycle_graph(3)),
    ),
}


@pytest.mark.parametrize("name", sorted(HARD_PAIRS))
def test_regular_graphs_that_colour_refinement_cannot_tell_apart(name: str):
    g1, g2 = (labelled(g) for g in HARD_PAIRS[name])
    assert sorted(d for _, d in g1.degree) == sorted(d for _, d in g2.degree)
    assert wl_hash(g1) == wl_hash(g2)  # Weisfeiler-Lehman (the former key) cannot tell
    assert not nx.vf2pp_is_isomorphic(g1, g2, node_label="label")
    assert form(g1).key != form(g2).key
    for graph in (g1, g2):
        other = shuffled(graph, random.Random(5))
        a, b = form(graph), form(other)
        assert a.key == b.key
        mapping = canonical_mapping(a, b)
        assert mapping is not None
        assert_isomorphism(graph, other, mapping)


def test_random_cubic_graphs_agree_with_the_oracle():
    graphs = [labelled(nx.random_regular_graph(3, 12, seed=s)) for s in range(30)]
    keys = [form(g).key for g in graphs]
    for i, j in itertools.combinations(range(len(graphs)), 2):
        same = bool(nx.vf2pp_is_isomorphic(graphs[i], graphs[j], node_label="label"))
        assert (keys[i] == keys[j]) == same
    assert 1 < len(set(keys)) <= len(graphs)


def test_large_symmetric_graphs_are_labelled():
    """Graphs with huge automorphism groups (a star, a perfect matching, an empty
    graph, a complete graph, the 6-cube) keep their form under relabelling."""
    graphs = [
        nx.star_graph(150),
        nx.Graph([(2 * i, 2 * i + 1) for i in range(60)]),
        nx.empty_graph(100),
        nx.complete_graph(40),
        nx.hypercube_graph(6),
    ]
    for k, graph in enumerate(graphs):
        g = labelled(graph)
        other = shuffled(g, random.Random(k))
        a, b = form(g), form(other)
        assert a.key == b.key
        mapping = canonical_mapping(a, b)
        assert mapping is not None
        assert_isomorphism(g, other, mapping)


# --- labels, multigraphs, the certificate ----------------------------------------------------


def test_the_certificate_of_a_path():
    """A path of three unlabelled nodes: the two ends (one neighbour) come before the
    middle (two), the edges join each end to the middle."""
    text = certificate(nx.path_graph(3))
    assert text == (
        f'{CERTIFICATE_FORMAT}|3|2|{{"nodes":[["null",[],3]],"edges":[["null"]]}}|0-2:0 1-2:0'
    )
    found = canonical_form(nx.path_graph(3))
    assert found.key == hashlib.sha256(text.encode()).hexdigest()
    assert found.order[2] == 1


def test_empty_and_single_node_graphs():
    assert certificate(nx.Graph()) == f'{CERTIFICATE_FORMAT}|0|0|{{"nodes":[],"edges":[]}}|'
    one = nx.Graph()
    one.add_node("x", label="link:base")
    found = canonical_form(one)
    assert found.order == ["x"]
    assert found.certificate == (
        f'{CERTIFICATE_FORMAT}|1|0|{{"nodes":[["\\"link:base\\"",[],1]],"edges":[]}}|'
    )


def test_labels_are_compared_by_their_json_text():
    def single(label: object) -> str:
        g = nx.Graph()
        g.add_node(0, label=label)
        return canonical_form(g).key

    assert single("1") != single(1)
    assert single(1) != single(1.0)
    bare = nx.Graph()
    bare.add_node(0)  # no label: the label None
    assert single(None) == canonical_form(bare).key
    assert single(("a", 1)) == single(["a", 1])


class _Viewed(nx.Graph):  # type: ignore[misc]
    """A graph class of its own: read through networkx's views, not its adjacency."""


def test_a_plain_graph_reads_as_its_views_say():
    labels: list[object] = ["link:base", 'quote " and \\', "é", "tab\there", 3, None, ("a", 1)]

    def build(kind: type[nx.Graph]) -> nx.Graph:
        g = kind()
        for i, label in enumerate(labels):
            g.add_node(("n", i), label=label)
        g.add_node(("n", len(labels)))  # no label
        for i in range(len(labels)):
            g.add_edge(("n", i), ("n", (i * 3 + 1) % (len(labels) + 1)), label=["", "x"][i % 2])
        g.add_edge(("n", 2), ("n", 2), label="loop")
        g.add_edge(("n", 0), ("n", 5))  # no label
        return g

    plain, viewed = canonical_form(build(nx.Graph)), canonical_form(build(_Viewed))
    assert (plain.key, plain.certificate, plain.order) == (
        viewed.key,
        viewed.certificate,
        viewed.order,
    )
    for text in labels[1:4]:  # each label as json.dumps writes it (no escape to ASCII)
        label = json.dumps(text, ensure_ascii=False)
        assert json.dumps(label, ensure_ascii=False) in plain.certificate
    for node_label, edge_label in [(None, "label"), ("label", None), (None, None)]:
        a = canonical_form(build(nx.Graph), node_label=node_label, edge_label=edge_label)
        b = canonical_form(build(_Viewed), node_label=node_label, edge_label=edge_label)
        assert (a.certificate, a.order) == (b.certificate, b.order)


def test_labels_can_be_ignored():
    a, b = nx.path_graph(3), nx.path_graph(3)
    nx.set_node_attributes(a, {0: "x", 1: "y", 2: "x"}, "label")
    nx.set_edge_attributes(b, {(0, 1): "p", (1, 2): "q"}, "label")
    assert canonical_form(a).key != canonical_form(b).key
    assert (
        canonical_form(a, node_label=None, edge_label=None).key
        == canonical_form(b, node_label=None, edge_label=None).key
        == canonical_form(nx.path_graph(3)).key
    )


def test_multigraphs_count_parallel_edges_and_loops():
    def multigraph(edges: list[tuple[int, int, str]]) -> nx.MultiGraph:
        g = nx.MultiGraph()
        g.add_nodes_from(range(3))
        for u, v, label in edges:
            g.add_edge(u, v, label=label)
        return g

    double = multigraph([(0, 1, "a"), (0, 1, "b"), (1, 2, "a")])
    reordered = multigraph([(2, 1, "a"), (1, 0, "b"), (1, 0, "a")])
    assert canonical_form(double).key == canonical_form(reordered).key
    same_labels = multigraph([(0, 1, "a"), (0, 1, "a"), (1, 2, "b")])
    assert canonical_form(double).key != canonical_form(same_labels).key
    simple = multigraph([(0, 1, "a"), (1, 2, "a")])
    assert canonical_form(double).key != canonical_form(simple).key
    looped = multigraph([(0, 1, "a"), (1, 2, "a"), (0, 0, "a")])
    other_end = multigraph([(0, 1, "a"), (1, 2, "a"), (2, 2, "a")])
    middle = multigraph([(0, 1, "a"), (1, 2, "a"), (1, 1, "a")])
    assert canonical_form(looped).key == canonical_form(other_end).key
    assert canonical_form(looped).key != canonical_form(middle).key
    assert canonical_form(looped).key != canonical_form(simple).key
    mapping = canonical_mapping(canonical_form(looped), canonical_form(other_end))
    assert mapping == {0: 2, 1: 1, 2: 0}


def test_non_isomorphic_forms_give_no_mapping():
    assert canonical_mapping(form(nx.path_graph(4)), form(nx.star_graph(3))) is None


def test_directed_graphs_are_refused():
    with pytest.raises(ValueError, match="undirected"):
        canonical_form(nx.DiGraph([(0, 1)]))


def test_the_labelling_honours_its_deadline():
    graph = labelled(nx.hypercube_graph(4))
    with pytest.raises(TimeBudgetExceededError, match="canonical labelling"):
        canonical_form(graph, deadline=time.perf_counter() - 1.0)
