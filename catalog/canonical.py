"""Canonical forms of labelled graphs: exact isomorphism keys.

API::

    form = canonical_form(graph, node_label="label", edge_label="label", deadline=None)
    form.key          # SHA-256 (hex) of form.certificate
    form.certificate  # text: the graph relabelled in canonical order, with its labels
    form.order        # the nodes of ``graph`` in canonical order
    certificate(graph)             # form.certificate
    canonical_mapping(form, other) # node -> node isomorphism of two forms, or None
    LabelledGraph()                # a graph of labels only, in plain dicts: the same
                                   # form as its nx.Graph, built faster

Two undirected graphs (``nx.Graph`` or ``nx.MultiGraph``) get the same
certificate, hence the same key, if and only if they are isomorphic with their
labels: a bijection of the nodes that keeps every node label and maps each
edge onto an edge of the same label (parallel edges as the multiset of their
labels, self-loops as part of their node's label). When two forms are equal,
``a.order[i] -> b.order[i]`` is such an isomorphism.

Labels are compared by their JSON text (``json.dumps`` with sorted keys; a value
JSON cannot write by its ``repr``): ``"1"`` and ``1`` differ, ``1`` and ``1.0``
too. A missing attribute is the label ``None``; ``node_label=None`` or
``edge_label=None`` ignores the labels.

Method: individualisation and refinement (McKay and Piperno, "Practical graph
isomorphism, II", J. Symb. Comput. 60, 2014). Colour refinement takes the
partition of the nodes by label to the coarsest equitable partition finer than
it (each node of a cell has, for each edge label, the same number of
neighbours in each cell), splitting cells by neighbour counts in an order that
depends on the graph only. Each node of the search tree individualises one
vertex of its target cell (the first largest non-trivial cell) and refines
again; a leaf is a discrete partition, an order of the vertices. The canonical
leaf is the least under (the refinement traces along its path, the relabelled
edge list). The tree is pruned

- by invariants: a node whose traces exceed the best leaf's is dropped;
- by automorphisms: two leaves with equal relabelled graphs give an
  automorphism; so does a sibling whose refined partition matches the first
  child's once its cells are paired (the cheap test of the leg swaps of a
  parallel design). A child in the orbit of an explored child, under the
  automorphisms found that fix the node's individualised vertices, is skipped,
  and a leaf equivalent to an earlier one abandons the subtree that holds it.

A deadline (a ``time.perf_counter()`` value) is read at every node of the tree
and during long refinements; past it
:class:`~catalog.errors.TimeBudgetExceededError` is raised.
"""

from __future__ import annotations

import hashlib
import json
from collections import deque
from collections.abc import Hashable, Iterable
from dataclasses import dataclass
from functools import lru_cache
from json.encoder import encode_basestring
from typing import Any, TypeAlias

import networkx as nx

from catalog.errors import check_deadline

#: the certificate's format and version (its first field)
CERTIFICATE_FORMAT = "canon/1"


@dataclass(frozen=True)
class CanonicalForm:
    """The canonical form of a labelled graph.

    ``certificate`` describes the graph relabelled by ``order`` (node ``order[i]``
    becomes ``i``) with its labels; ``key`` is its SHA-256 digest (hex).
    """

    key: str
    certificate: str
    order: list[Hashable]


def canonical_form(
    graph: AnyGraph,
    *,
    node_label: str | None = "label",
    edge_label: str | None = "label",
    deadline: float | None = None,
) -> CanonicalForm:
    """The canonical form of an undirected (multi)graph with node and edge labels
    (the attributes ``node_label`` and ``edge_label``), or of a :class:`LabelledGraph`
    (the same form as the ``nx.Graph`` of the same nodes, edges and labels).

    Raises ``ValueError`` for a directed graph and
    :class:`~catalog.errors.TimeBudgetExceededError` past ``deadline``.
    """
    if graph.is_directed():
        raise ValueError("canonical forms are of undirected graphs")
    prepared = _Prepared.of(graph, node_label, edge_label)
    order = _Search(prepared, deadline).run()
    text = prepared.certificate(order)
    nodes = prepared.nodes
    return CanonicalForm(
        key=hashlib.sha256(text.encode()).hexdigest(),
        certificate=text,
        order=[nodes[v] for v in order],
    )


def certificate(
    graph: nx.Graph,
    *,
    node_label: str | None = "label",
    edge_label: str | None = "label",
    deadline: float | None = None,
) -> str:
    """The certificate of :func:`canonical_form`: equal iff the graphs are isomorphic."""
    form = canonical_form(graph, node_label=node_label, edge_label=edge_label, deadline=deadline)
    return form.certificate


def canonical_mapping(a: CanonicalForm, b: CanonicalForm) -> dict[Hashable, Hashable] | None:
    """The isomorphism ``a.order[i] -> b.order[i]`` of the graphs of two canonical
    forms, or None when their certificates differ (the graphs are not isomorphic)."""
    if a.certificate != b.certificate:
        return None
    return dict(zip(a.order, b.order, strict=True))


# --- the graph as integers ------------------------------------------------------------


def _json(value: Any) -> str:
    try:
        return json.dumps(value, sort_keys=True, ensure_ascii=False, default=repr)
    except (TypeError, ValueError):  # keys JSON cannot sort, circular values
        return json.dumps(repr(value), ensure_ascii=False)


#: the JSON text of text labels (the usual kind), across graphs; cleared when full
_TEXT_OF_STR: dict[str, str] = {}
_TEXT_OF_STR_MAX = 4096


class _Texts:
    """The JSON text of label values, each distinct value (by type and value) written once."""

    def __init__(self) -> None:
        self._seen: dict[tuple[type, Any], str] = {}

    def __call__(self, value: Any) -> str:
        if type(value) is str:  # what json.dumps writes for a text, whatever its options
            text = _TEXT_OF_STR.get(value)
            if text is None:
                if len(_TEXT_OF_STR) >= _TEXT_OF_STR_MAX:
                    _TEXT_OF_STR.clear()
                text = _TEXT_OF_STR[value] = encode_basestring(value)
            return text
        key = (type(value), value)
        try:
            text = self._seen.get(key)
        except TypeError:  # an unhashable value
            return _json(value)
        if text is None:
            text = self._seen[key] = _json(value)
        return text


class LabelledGraph:
    """An undirected graph with one ``label`` a node and an edge, in plain dicts: what
    :func:`canonical_form` reads of an ``nx.Graph`` labelled so, built in a fraction
    of its time (for the graphs a design's keys are computed from).

    ``add_node``, ``add_edge`` and ``remove_edge`` are those of ``nx.Graph`` (the
    attributes other than ``label`` are dropped) and keep its order of nodes, of
    neighbours and so of edges: insertion order, an edge removed and added again
    last. A node added by an edge alone has the label None, as in ``nx.Graph``.
    """

    __slots__ = ("_adj", "_node")

    def __init__(self) -> None:
        self._node: dict[Hashable, Any] = {}
        self._adj: dict[Hashable, dict[Hashable, Any]] = {}

    def add_node(self, node: Hashable, **attr: Any) -> None:
        if node not in self._node:
            self._adj[node] = {}
            self._node[node] = attr.get("label")
        elif "label" in attr:
            self._node[node] = attr["label"]

    def add_edge(self, u: Hashable, v: Hashable, **attr: Any) -> None:
        adj = self._adj
        if u not in adj:
            adj[u] = {}
            self._node[u] = None
        if v not in adj:
            adj[v] = {}
            self._node[v] = None
        if v in adj[u] and "label" not in attr:
            return
        label = attr.get("label")
        adj[u][v] = label
        adj[v][u] = label

    def remove_edge(self, u: Hashable, v: Hashable) -> None:
        del self._adj[u][v]
        if u != v:
            del self._adj[v][u]

    def is_directed(self) -> bool:
        return False

    def number_of_nodes(self) -> int:
        return len(self._node)

    def number_of_edges(self) -> int:
        adj = self._adj
        ends = sum(len(neighbours) for neighbours in adj.values())
        loops = sum(1 for u, neighbours in adj.items() if u in neighbours)
        return (ends + loops) // 2


#: what :func:`canonical_form` takes: a networkx graph or a :class:`LabelledGraph`
AnyGraph: TypeAlias = "nx.Graph | LabelledGraph"


def _edges(
    graph: AnyGraph, index: dict[Hashable, int], label: str | None
) -> list[tuple[int, int, Any]]:
    """``(u, v, value of label)`` of each edge of ``graph.edges(data=label)`` (the value
    None without a label), in its order, the nodes by their ``index``; read off the
    adjacency of a plain ``nx.Graph`` (or a :class:`LabelledGraph`) without the views."""
    if isinstance(graph, LabelledGraph):
        plain = label == "label"
        out: list[tuple[int, int, Any]] = []
        seen: set[int] = set()
        for u, neighbours in graph._adj.items():
            i = index[u]
            for v, value in neighbours.items():
                k = index[v]
                if k not in seen:
                    out.append((i, k, value if plain else None))
            seen.add(i)
        return out
    if type(graph) is not nx.Graph:
        if label is None:
            return [(index[u], index[v], None) for u, v in graph.edges]
        return [(index[u], index[v], value) for u, v, value in graph.edges(data=label)]
    out = []
    seen = set()
    for u, neighbours in graph._adj.items():
        i = index[u]
        for v, data in neighbours.items():
            k = index[v]
            if k not in seen:
                out.append((i, k, data.get(label) if label is not None else None))
        seen.add(i)
    return out


@dataclass
class _Prepared:
    """A graph as vertices ``0 .. n - 1``: colours by label, edges by label.

    ``colour[v]`` is the rank of the vertex's label among the distinct labels;
    ``adjacency[l][v]`` lists the neighbours of ``v`` over edges of label ``l``
    (ranked the same way); ``edges`` are ``(u, v, l)`` with ``u < v``.
    """

    nodes: list[Hashable]
    colour: list[int]
    node_table: list[tuple[str, tuple[str, ...]]]
    edge_table: list[tuple[str, ...]]
    edges: list[tuple[int, int, int]]
    adjacency: list[list[list[int]]]
    edge_index: dict[int, int]

    @classmethod
    def of(cls, graph: AnyGraph, node_label: str | None, edge_label: str | None) -> _Prepared:
        text = _Texts()
        if isinstance(graph, LabelledGraph) or type(graph) is nx.Graph:
            nodes = list(graph._node)
        else:
            nodes = list(graph.nodes)
        n = len(nodes)
        index = {v: i for i, v in enumerate(nodes)}
        if node_label is None:
            node_text = ["null"] * n
        elif isinstance(graph, LabelledGraph):
            values = list(graph._node.values()) if node_label == "label" else [None] * n
            known = _TEXT_OF_STR.get
            node_text = [(known(x) or text(x)) if type(x) is str else text(x) for x in values]
        elif type(graph) is nx.Graph:  # graph.nodes(data=node_label), without the view
            values = [data.get(node_label) for data in graph._node.values()]
            known = _TEXT_OF_STR.get  # what text() returns for a text it has written
            node_text = [(known(x) or text(x)) if type(x) is str else text(x) for x in values]
        else:
            node_text = [text(value) for _, value in graph.nodes(data=node_label)]
        pairs: dict[tuple[int, int], list[str]] = {}
        loops: dict[int, list[str]] = {}
        known = _TEXT_OF_STR.get
        for u, v, value in _edges(graph, index, edge_label):
            if edge_label is None:
                label = "null"
            elif type(value) is str:
                label = known(value) or text(value)
            else:
                label = text(value)
            if u == v:
                loops.setdefault(u, []).append(label)
                continue
            pair = (u, v) if u < v else (v, u)
            found = pairs.get(pair)
            if found is None:
                pairs[pair] = [label]
            else:
                found.append(label)
        node_keys = [
            (t, tuple(sorted(loops[v])) if v in loops else ()) for v, t in enumerate(node_text)
        ]
        node_table = sorted(set(node_keys))
        node_rank = {k: r for r, k in enumerate(node_table)}
        edge_keys = {pair: tuple(sorted(ls)) for pair, ls in pairs.items()}
        edge_table = sorted(set(edge_keys.values()))
        edge_rank = {k: r for r, k in enumerate(edge_table)}
        adjacency: list[list[list[int]]] = [[[] for _ in range(n)] for _ in edge_table]
        edges: list[tuple[int, int, int]] = []
        edge_index: dict[int, int] = {}
        for (u, v), key in edge_keys.items():
            rank = edge_rank[key]
            adjacency[rank][u].append(v)
            adjacency[rank][v].append(u)
            edges.append((u, v, rank))
            edge_index[u * n + v] = rank
        return cls(
            nodes=nodes,
            colour=[node_rank[k] for k in node_keys],
            node_table=node_table,
            edge_table=edge_table,
            edges=edges,
            adjacency=adjacency,
            edge_index=edge_index,
        )

    def codes(self, lab: list[int]) -> list[int]:
        """The edges relabelled by the order ``lab`` (vertex ``lab[i]`` becomes
        ``i``), each coded as an integer, sorted."""
        n = len(lab)
        labels = max(1, len(self.edge_table))
        position = [0] * n
        for i, v in enumerate(lab):
            position[v] = i
        out = []
        for u, v, rank in self.edges:
            a, b = position[u], position[v]
            if a > b:
                a, b = b, a
            out.append((a * n + b) * labels + rank)
        out.sort()
        return out

    def is_automorphism(self, gamma: list[int]) -> bool:
        """Whether the permutation ``gamma`` (vertex -> vertex) keeps every edge and
        its label (colours are kept by construction)."""
        n = len(gamma)
        index = self.edge_index
        for u, v, rank in self.edges:
            a, b = gamma[u], gamma[v]
            if a > b:
                a, b = b, a
            if index.get(a * n + b) != rank:
                return False
        return True

    def certificate(self, order: list[int]) -> str:
        """The certificate of the graph relabelled by ``order``: the node labels (by
        runs: canonical positions follow the label order), the edge labels, and
        the edges ``a-b:l`` sorted."""
        n = len(order)
        labels = max(1, len(self.edge_table))
        counts = [0] * len(self.node_table)
        for c in self.colour:
            counts[c] += 1
        head = _head(tuple(self.node_table), tuple(counts), tuple(self.edge_table))
        body = []
        for code in self.codes(order):
            pair, rank = divmod(code, labels)
            a, b = divmod(pair, n)
            body.append(f"{a}-{b}:{rank}")
        return f"{CERTIFICATE_FORMAT}|{n}|{len(self.edges)}|{head}|{' '.join(body)}"


@lru_cache(maxsize=4096)
def _head(
    node_table: tuple[tuple[str, tuple[str, ...]], ...],
    counts: tuple[int, ...],
    edge_table: tuple[tuple[str, ...], ...],
) -> str:
    """The labels part of a certificate (:meth:`_Prepared.certificate`): many graphs
    share one (the same labels, as many times)."""
    return json.dumps(
        {
            "nodes": [
                [t, list(loops), k] for (t, loops), k in zip(node_table, counts, strict=True)
            ],
            "edges": [list(t) for t in edge_table],
        },
        ensure_ascii=False,
        separators=(",", ":"),
    )


# --- partitions and refinement ----------------------------------------------------------


@dataclass
class _Partition:
    """An ordered partition of ``0 .. n - 1``: ``lab`` lists the vertices cell by
    cell, ``cell[v]`` is the start (in ``lab``) of the cell of ``v`` and
    ``size[s]`` the size of the cell that starts at ``s``."""

    lab: list[int]
    cell: list[int]
    size: list[int]
    cells: int

    def copy(self) -> _Partition:
        return _Partition(self.lab[:], self.cell[:], self.size[:], self.cells)

    def target(self) -> int:
        """The start of the first largest cell (of two or more vertices)."""
        best, best_size = -1, 1
        s, n, size = 0, len(self.lab), self.size
        while s < n:
            z = size[s]
            if z > best_size:
                best, best_size = s, z
            s += z
        return best

    def individualise(self, start: int, v: int) -> None:
        """Split ``{v}`` off the front of the cell at ``start``."""
        lab, size = self.lab, self.size
        z = size[start]
        i = lab.index(v, start, start + z)
        lab[start], lab[i] = lab[i], lab[start]
        size[start] = 1
        size[start + 1] = z - 1
        cell = self.cell
        for u in lab[start + 1 : start + z]:
            cell[u] = start + 1
        self.cells += 1


#: refinement steps between two readings of the clock
_CLOCK_STEPS = 256


def _touched(vertices: Iterable[int], cell: list[int], size: list[int]) -> dict[int, list[int]]:
    """The vertices, in the order given, grouped by the non-trivial cell (its start) they
    lie in: the cells a splitter may split."""
    touched: dict[int, list[int]] = {}
    for v in vertices:
        c = cell[v]
        if size[c] > 1:
            found = touched.get(c)
            if found is None:
                touched[c] = [v]
            else:
                found.append(v)
    return touched


def _refine(
    graph: _Prepared,
    p: _Partition,
    splitters: list[int],
    deadline: float | None,
    bound: tuple[int, ...] | None = None,
) -> tuple[int, ...] | None:
    """Refine ``p`` in place to the coarsest equitable partition finer than it,
    given that it is equitable but for the cells starting at ``splitters``.

    A splitter cell ``W`` splits every cell by the number of neighbours its
    vertices have in ``W`` (per edge label), the fragments in increasing order of
    that number; the fragments join the splitters, all of them if their cell was
    one already, else all but the first largest (Hopcroft). Returns the trace:
    each split as (cell start, number of fragments, then count and size of each).

    With ``bound`` (the trace of the best node of the level), the refinement stops
    and returns None as soon as its trace exceeds it (the node is pruned); once
    it falls below, it goes on without comparing.
    """
    lab, cell, size = p.lab, p.cell, p.size
    n = len(lab)
    queue = deque(splitters)
    pending = set(splitters)
    trace: list[int] = []
    cells = p.cells
    steps = 0
    compared = 0
    adjacency = graph.adjacency
    while queue and cells < n:
        steps += 1
        if steps % _CLOCK_STEPS == 0:
            check_deadline(deadline, "the canonical labelling", "refining")
        if bound is not None and len(trace) > compared:
            mine, theirs = tuple(trace[compared:]), bound[compared : len(trace)]
            if mine != theirs:
                if mine > theirs:
                    return None
                bound = None
            compared = len(trace)
        s = queue.popleft()
        pending.discard(s)
        if size[s] == 1:
            cells = _split_by_vertex(
                lab, cell, size, cells, lab[s], adjacency, queue, pending, trace
            )
            continue
        members = lab[s : s + size[s]]
        for adj in adjacency:
            count: dict[int, int] = {}
            get = count.get
            for w in members:
                for v in adj[w]:
                    count[v] = get(v, 0) + 1
            if not count:
                continue
            touched = _touched(count, cell, size)
            for c in sorted(touched) if len(touched) > 1 else touched:
                hit = touched[c]
                z = size[c]
                groups: dict[int, list[int]] = {}
                if len(hit) == z:
                    first = count[hit[0]]
                    if all(count[v] == first for v in hit):
                        continue
                else:
                    groups[0] = [v for v in lab[c : c + z] if v not in count]
                for v in hit:
                    k = count[v]
                    g = groups.get(k)
                    if g is None:
                        groups[k] = [v]
                    else:
                        g.append(v)
                keys = sorted(groups)
                trace.append(c)
                trace.append(len(keys))
                pos = c
                largest, largest_size = c, 0
                fragments: list[int] = []
                for k in keys:
                    frag = groups[k]
                    fz = len(frag)
                    lab[pos : pos + fz] = frag
                    if pos != c:
                        for v in frag:
                            cell[v] = pos
                    size[pos] = fz
                    fragments.append(pos)
                    if fz > largest_size:
                        largest, largest_size = pos, fz
                    trace.append(k)
                    trace.append(fz)
                    pos += fz
                cells += len(keys) - 1
                if c in pending:
                    fragments[0] = -1  # pending already
                else:
                    # the first largest is counted by the cell's other fragments
                    fragments[fragments.index(largest)] = -1
                for start in fragments:
                    if start >= 0:
                        queue.append(start)
                        pending.add(start)
            if cells == n:
                break
    p.cells = cells
    out = tuple(trace)
    if bound is not None and out[compared:] > bound[compared:]:
        return None
    return out


def _split_by_vertex(
    lab: list[int],
    cell: list[int],
    size: list[int],
    cells: int,
    w: int,
    adjacency: list[list[list[int]]],
    queue: deque[int],
    pending: set[int],
    trace: list[int],
) -> int:
    """:func:`_refine`'s step for a splitter of one vertex ``w``: a vertex has 0 or 1
    neighbour in it per edge label, so a cell splits in two at most, the vertices
    not joined to ``w`` first. Returns the number of cells."""
    n = len(lab)
    for adj in adjacency:
        touched = _touched(adj[w], cell, size)
        if not touched:
            continue
        for c in sorted(touched) if len(touched) > 1 else touched:
            hit = touched[c]
            z = size[c]
            k = len(hit)
            if k == z:
                continue
            end = c + z
            start = end - k
            if k == 1:
                v = hit[0]
                rest = lab[c:end]
                rest.remove(v)
                lab[c:start] = rest
                lab[start] = v
                cell[v] = start
            else:
                joined = set(hit)
                lab[c:start] = [v for v in lab[c:end] if v not in joined]
                lab[start:end] = hit
                for v in hit:
                    cell[v] = start
            size[c] = z - k
            size[start] = k
            trace.extend((c, 2, 0, z - k, 1, k))
            cells += 1
            if c in pending or k <= z - k:
                queue.append(start)
                pending.add(start)
            else:  # the joined vertices are the first largest fragment
                queue.append(c)
                pending.add(c)
        if cells == n:
            break
    return cells


# --- the search tree ------------------------------------------------------------------


@dataclass
class _Leaf:
    lab: list[int]
    seq: tuple[int, ...]
    traces: list[tuple[int, ...]]
    codes: list[int]


class _Orbits:
    """Union-find over the vertices of a target cell."""

    def __init__(self, vertices: list[int]) -> None:
        self.parent = {v: v for v in vertices}

    def find(self, v: int) -> int:
        parent = self.parent
        root = v
        while parent[root] != root:
            root = parent[root]
        while parent[v] != root:
            parent[v], v = root, parent[v]
        return root

    def union(self, a: int, b: int) -> bool:
        ra, rb = self.find(a), self.find(b)
        if ra == rb:
            return False
        if rb < ra:
            ra, rb = rb, ra
        self.parent[rb] = ra
        return True


class _Frame:
    """A node of the search tree being explored: its partition, the vertices it
    individualised (``seq``), its traces from the root, its target cell and the
    children explored so far."""

    __slots__ = (
        "explored",
        "first",
        "first_trace",
        "gens_seen",
        "next",
        "orbits",
        "part",
        "seq",
        "seq_set",
        "target",
        "targets",
        "traces",
    )

    def __init__(
        self, part: _Partition, seq: tuple[int, ...], traces: list[tuple[int, ...]]
    ) -> None:
        self.part = part
        self.seq = seq
        self.seq_set = frozenset(seq)
        self.traces = traces
        self.target = part.target()
        z = part.size[self.target]
        self.targets = part.lab[self.target : self.target + z]
        self.next = 0
        self.explored: list[int] = []
        self.orbits = _Orbits(self.targets)
        self.gens_seen = 0
        self.first: _Partition | None = None
        self.first_trace: tuple[int, ...] | None = None


class _Search:
    def __init__(self, graph: _Prepared, deadline: float | None) -> None:
        self.graph = graph
        self.deadline = deadline
        self.n = len(graph.nodes)
        #: the automorphisms found, each with the vertices it moves
        self.gens: list[tuple[list[int], frozenset[int]]] = []
        self.first: _Leaf | None = None
        self.best: _Leaf | None = None

    def run(self) -> list[int]:
        """The canonical order of the vertices."""
        n = self.n
        graph = self.graph
        check_deadline(self.deadline, "the canonical labelling")
        lab = sorted(range(n), key=graph.colour.__getitem__)
        cell = [0] * n
        size = [0] * n
        starts: list[int] = []
        for i, u in enumerate(lab):
            if i == 0 or graph.colour[u] != graph.colour[lab[i - 1]]:
                starts.append(i)
            cell[u] = starts[-1]
            size[starts[-1]] += 1
        root = _Partition(lab, cell, size, len(starts))
        trace = _refine(graph, root, starts, self.deadline)
        assert trace is not None
        if root.cells == n:
            return root.lab
        stack = [_Frame(root, (), [trace])]
        while stack:
            check_deadline(self.deadline, "the canonical labelling")
            frame = stack[-1]
            v = self._next_child(frame)
            if v is None:
                stack.pop()
                continue
            child = frame.part.copy()
            child.individualise(frame.target, v)
            best = self.best
            depth = len(frame.traces)
            bound = None
            if (
                best is not None
                and len(best.traces) > depth
                and frame.traces == best.traces[:depth]
            ):
                bound = best.traces[depth]
            refined = _refine(graph, child, [frame.target], self.deadline, bound)
            frame.explored.append(v)
            if refined is None:
                continue  # its trace exceeds the best's
            trace = refined
            traces = [*frame.traces, trace]
            if best is not None and traces > best.traces[: len(traces)]:
                continue  # every leaf below is worse than the best
            if frame.first is None:
                frame.first, frame.first_trace = child, trace
            elif trace == frame.first_trace and self._cheap_automorphism(frame.first, child):
                continue  # v is in the orbit of the first child
            seq = (*frame.seq, v)
            if child.cells < n:
                stack.append(_Frame(child, seq, traces))
                continue
            level = self._leaf(_Leaf(child.lab, seq, traces, graph.codes(child.lab)))
            if level is not None:
                del stack[level + 1 :]
        assert self.best is not None
        return self.best.lab

    def _next_child(self, frame: _Frame) -> int | None:
        """The next vertex of the frame's target cell in no orbit of an explored one."""
        if frame.gens_seen < len(self.gens):
            parent = frame.orbits.parent
            for gamma, moved in self.gens[frame.gens_seen :]:
                if moved.isdisjoint(frame.seq_set):  # it fixes the vertices individualised
                    for u in moved:
                        if u in parent:
                            frame.orbits.union(u, gamma[u])
            frame.gens_seen = len(self.gens)
        find = frame.orbits.find
        done = {find(u) for u in frame.explored}
        targets = frame.targets
        while frame.next < len(targets):
            v = targets[frame.next]
            frame.next += 1
            if find(v) not in done:
                return v
        return None

    def _cheap_automorphism(self, a: _Partition, b: _Partition) -> bool:
        """Whether pairing two refined partitions of one cell structure gives an
        automorphism (recorded if so): singleton cells position by position, the
        vertices common to two matching cells onto themselves, the others in order."""
        gamma = [0] * self.n
        size = a.size
        s, n = 0, self.n
        while s < n:
            z = size[s]
            if z == 1:
                gamma[a.lab[s]] = b.lab[s]
            else:
                left, right = a.lab[s : s + z], b.lab[s : s + z]
                in_left, in_right = set(left), set(right)
                only_right = iter([u for u in right if u not in in_left])
                for u in left:
                    gamma[u] = u if u in in_right else next(only_right)
            s += z
        if not self.graph.is_automorphism(gamma):
            return False
        self._record(gamma)
        return True

    def _record(self, gamma: list[int]) -> None:
        moved = frozenset(u for u, v in enumerate(gamma) if u != v)
        self.gens.append((gamma, moved))

    def _leaf(self, leaf: _Leaf) -> int | None:
        """Compare a leaf with the first and the best; returns the level to go back
        to when it is equivalent to one of them (an automorphism, recorded)."""
        first, best = self.first, self.best
        if first is None or best is None:
            self.first = self.best = leaf
            return None
        for other in (first,) if first is best else (first, best):
            if leaf.codes == other.codes:
                gamma = [0] * self.n
                for u, v in zip(other.lab, leaf.lab, strict=True):
                    gamma[u] = v
                self._record(gamma)
                common = 0
                for x, y in zip(other.seq, leaf.seq, strict=False):
                    if x != y:
                        break
                    common += 1
                return common
        if (leaf.traces, leaf.codes) < (best.traces, best.codes):
            self.best = leaf
        return None
