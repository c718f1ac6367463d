"""The plain graphs the keys are computed from give the forms of the networkx graphs."""

from __future__ import annotations

import random
from pathlib import Path

import networkx as nx
import pytest

from catalog.canonical import LabelledGraph, canonical_form
from catalog.io.documents import read_designs
from catalog.isomorphism import (
    FORMS,
    LevelForm,
    _labelled_graph,
    design_forms,
    graph_form,
    level_graph,
    search_query,
)

SEEDS = Path(__file__).resolve().parents[1] / "seeds"
STEMS = sorted(p.stem for p in SEEDS.glob("*.yaml"))


@pytest.mark.parametrize("stem", STEMS)
def test_seed_level_graphs_have_the_networkx_forms(stem: str) -> None:
    (design,) = read_designs(SEEDS / f"{stem}.yaml")
    forms = design_forms(design)
    for name, (level, actuation) in FORMS.items():
        graph = level_graph(design, level, actuation=actuation)
        plain = _labelled_graph(design, level, actuation, None)
        assert list(plain._node) == list(graph.nodes)
        assert (plain.number_of_nodes(), plain.number_of_edges()) == (
            graph.number_of_nodes(),
            graph.number_of_edges(),
        )
        expected = graph_form(graph)
        assert graph_form(plain) == expected
        assert forms[name] == LevelForm.of(graph, expected)
    query = search_query(design, "topology", actuation=False)
    assert query.form == graph_form(level_graph(design, "topology", actuation=False))


def _random_edits(seed: int) -> tuple[nx.Graph, LabelledGraph]:
    """One sequence of node and edge insertions, relabellings and removals applied to
    an ``nx.Graph`` and to a :class:`LabelledGraph`."""
    rng = random.Random(seed)
    graph = nx.Graph()
    plain = LabelledGraph()
    labels = ["a", "b", "", "c"]
    for _ in range(60):
        step = rng.random()
        u, v = rng.randrange(12), rng.randrange(12)
        if step < 0.2:
            label = rng.choice(labels)
            graph.add_node(u, label=label, other=1)
            plain.add_node(u, label=label, other=1)
        elif step < 0.3:
            graph.add_node(u, other=2)  # no label: an unlabelled node keeps its label
            plain.add_node(u, other=2)
        elif step < 0.75:
            label = rng.choice(labels)
            if rng.random() < 0.2:
                graph.add_edge(u, v)  # a new edge without a label has the label None
                plain.add_edge(u, v)
            else:
                graph.add_edge(u, v, label=label)
                plain.add_edge(u, v, label=label)
        elif graph.has_edge(u, v):
            graph.remove_edge(u, v)
            plain.remove_edge(u, v)
    return graph, plain


@pytest.mark.parametrize("seed", range(40))
def test_edits_keep_the_order_and_the_form_of_networkx(seed: int) -> None:
    graph, plain = _random_edits(seed)
    assert list(plain._node) == list(graph.nodes)
    assert plain._node == {u: data.get("label") for u, data in graph.nodes(data=True)}
    assert [(u, list(nbrs)) for u, nbrs in plain._adj.items()] == [
        (u, list(nbrs)) for u, nbrs in graph.adjacency()
    ]
    assert plain.number_of_edges() == graph.number_of_edges()
    for node_label, edge_label in (("label", "label"), (None, "label"), ("label", None)):
        assert canonical_form(plain, node_label=node_label, edge_label=edge_label) == (
            canonical_form(graph, node_label=node_label, edge_label=edge_label)
        )
