"""Canonical keys, isomorphism search with mappings, and comparison of designs.

Levels (DESIGN.md section 6):

- ``composition``: the kinematic composition (links with their role, joints with
  their type and, unless ignored, actuation);
- ``topology``: the composition plus the constraint annotations (paper section 3).

Each level has a labelled graph (:func:`level_graph`) and a key
(:func:`design_key`): the SHA-256 digest of the graph's canonical form with its
node and edge labels (:mod:`catalog.canonical`). The key is exact: two designs
have equal keys if and only if their level graphs are isomorphic, whatever the
order and the names of their links and joints. A search therefore needs no
confirmation, and the joint-to-joint and link-to-link mapping of two designs
of equal keys pairs the nodes of their canonical orders (node ``i`` with node
``i``). Every key records its algorithm and version (:data:`KEY_ALGORITHM`), so
that stored keys can be recomputed when it changes. :func:`match` (VF2) finds
an isomorphism by search; it stays as the independent check of the keys.

The topology graph holds, beside the link and joint nodes, an axis node for each
axis of a U joint (joined to its joint and to the link on its side), a relation
node for each adjacent pair (labelled with the Fig. 6 situation, joined to the
two axes), a set node for each supplementary set and a metric node for each
metric condition (joined to its axes, the edge labelled with the quantity).

Every search and the comparison take a time budget (seconds): the canonical
labelling reads the clock at every node of its search tree, VF2 at each
candidate pair, the comparison at each of its steps, and past the budget they
raise :class:`~catalog.errors.TimeBudgetExceededError` rather than answer in
part.
"""

from __future__ import annotations

import itertools
import time
from collections.abc import Callable, Hashable, Iterable, Mapping
from dataclasses import dataclass
from typing import Any, Literal, TypeVar

import networkx as nx
import numpy as np
from networkx.algorithms import isomorphism as nxiso
from numpy.typing import NDArray

from catalog.canonical import (
    AnyGraph,
    CanonicalForm,
    LabelledGraph,
    canonical_form,
    canonical_mapping,
)
from catalog.errors import check_deadline, deadline_after
from catalog.geometry import Tolerance
from catalog.model import Design, JointType
from catalog.topology.constraints import Annotations, annotate
from catalog.topology.graph import GraphBuilder, add_composition, composition_graph

Level = Literal["composition", "topology"]
T = TypeVar("T")
LEVELS: tuple[Level, ...] = ("composition", "topology")

FloatArray = NDArray[np.float64]
_NONE: FloatArray = np.zeros((0, 3))

#: the key's algorithm and version; stored with every key
KEY_ALGORITHM = "canon-1"
#: seconds :func:`design_keys` may take by default (a hostile graph's labelling stops)
KEY_TIME_BUDGET = 5.0
#: Weisfeiler-Lehman rounds of the node colours that prune VF2 (:func:`_colours`)
WL_ITERATIONS = 5


def _axis_node(design: Design, name: str) -> tuple[str, str]:
    if "#" in name:
        jid = name.split("#", 1)[0]
        if design.joint(jid).type is JointType.U:
            return ("axis", name)
    return ("joint", name)


def topology_graph(
    design: Design, annotations: Annotations | None = None, *, actuation: bool = True
) -> nx.Graph:
    """The labelled topology graph: composition plus constraint annotations."""
    ann = annotations if annotations is not None else annotate(design)
    graph = composition_graph(design, actuation=actuation)
    _add_annotations(graph, design, ann)
    return graph


def _add_annotations(graph: GraphBuilder, design: Design, ann: Annotations) -> None:
    """Turn the composition in ``graph`` into the topology graph (:func:`topology_graph`)."""
    universal = {j.id for j in design.joints if j.type is JointType.U}
    for joint in design.joints:
        if joint.id in universal:  # its two axes, each on the side of its link
            node = ("joint", joint.id)
            for k, lid in enumerate(joint.links, start=1):
                axis = ("axis", f"{joint.id}#{k}")
                graph.remove_edge(node, ("link", lid))
                graph.add_node(axis, label="axis")
                graph.add_edge(node, axis, label="")
                graph.add_edge(axis, ("link", lid), label="")

    def axis_node(name: str) -> tuple[str, str]:  # _axis_node, the U joints looked up once
        if "#" in name and name.split("#", 1)[0] in universal:
            return ("axis", name)
        return ("joint", name)

    add_node, add_edge = graph.add_node, graph.add_edge
    for r in ann.relations:
        rel = ("relation", f"{r.axes[0]}|{r.axes[1]}")
        add_node(rel, label=f"relation:{r.relation}")
        for name in r.axes:
            add_edge(rel, axis_node(name), label="")
    for s in ann.sets:
        node = ("set", f"{s.relation}:{','.join(s.axes)}")
        add_node(node, label=f"set:{s.relation}")
        for name in s.axes:
            add_edge(node, axis_node(name), label="")
    for i, m in enumerate(ann.metric):
        node = ("metric", str(i))
        kinds = sorted(kind for kind, _, _ in m.quantities)
        add_node(node, label="metric:" + ",".join(kinds))
        for q, (kind, axes, value) in enumerate(m.quantities):
            term = ("term", f"{i}.{q}")
            constant = f"={value:.9g}" if kind == "value" else ""
            add_node(term, label=f"term:{kind}{constant}")
            add_edge(node, term, label="")
            for position, name in enumerate(axes):
                # offset(a, b, c) is symmetric in a and c: the middle axis is marked
                mark = "mid" if kind == "offset" and position == 1 else ""
                add_edge(term, axis_node(name), label=mark)


def _labelled_graph(
    design: Design, level: Level, actuation: bool, annotations: Annotations | None
) -> LabelledGraph:
    """:func:`level_graph` as a :class:`~catalog.canonical.LabelledGraph` (the labels
    only, the same order: the same canonical form), for the keys."""
    graph = LabelledGraph()
    add_composition(graph, design, actuation=actuation)
    if level == "topology":
        _add_annotations(
            graph, design, annotations if annotations is not None else annotate(design)
        )
    elif level != "composition":
        raise ValueError(f"unknown level {level!r} (expected one of {', '.join(LEVELS)})")
    return graph


def level_graph(
    design: Design,
    level: Level,
    *,
    actuation: bool = True,
    annotations: Annotations | None = None,
) -> nx.Graph:
    """The labelled graph of a design at a level."""
    if level == "composition":
        return composition_graph(design, actuation=actuation)
    if level == "topology":
        return topology_graph(design, annotations, actuation=actuation)
    raise ValueError(f"unknown level {level!r} (expected one of {', '.join(LEVELS)})")


def graph_form(graph: AnyGraph, *, deadline: float | None = None) -> CanonicalForm:
    """The canonical form of a labelled graph (node and edge attribute ``label``).

    Raises :class:`~catalog.errors.TimeBudgetExceededError` past ``deadline`` (a
    ``time.perf_counter()`` value).
    """
    return canonical_form(graph, node_label="label", edge_label="label", deadline=deadline)


def graph_key(
    graph: AnyGraph, *, deadline: float | None = None, form: CanonicalForm | None = None
) -> str:
    """The key of a labelled graph (node and edge attribute ``label``):
    ``canon-1:<nodes>:<edges>:<SHA-256 of the canonical form>``, equal for two
    graphs if and only if they are isomorphic. ``form``: the graph's
    :func:`graph_form`, when already computed."""
    if form is None:
        form = graph_form(graph, deadline=deadline)
    return f"{KEY_ALGORITHM}:{graph.number_of_nodes()}:{graph.number_of_edges()}:{form.key}"


def canonical_match(
    g1: nx.Graph, g2: nx.Graph, *, deadline: float | None = None
) -> dict[Hashable, Hashable] | None:
    """A label-preserving isomorphism ``g1 -> g2`` from the two canonical orders, or
    None when there is none (what :func:`match` answers, without a search)."""
    if (g1.number_of_nodes(), g1.number_of_edges()) != (g2.number_of_nodes(), g2.number_of_edges()):
        return None
    return canonical_mapping(graph_form(g1, deadline=deadline), graph_form(g2, deadline=deadline))


def design_key(
    design: Design,
    level: Level,
    *,
    actuation: bool = True,
    annotations: Annotations | None = None,
    deadline: float | None = None,
) -> str:
    """The canonical key of a design at a level (with or without actuation)."""
    graph = level_graph(design, level, actuation=actuation, annotations=annotations)
    return graph_key(graph, deadline=deadline)


def design_keys(design: Design, *, time_budget: float | None = KEY_TIME_BUDGET) -> dict[str, str]:
    """Every key a catalogue indexes: composition with and without actuation, topology.

    ``time_budget`` (seconds, None for none) bounds the three canonical labellings
    together (:class:`~catalog.errors.TimeBudgetExceededError`).
    """
    forms = design_forms(design, INDEXED, time_budget=time_budget)
    return {name: forms[name].key for name in INDEXED} | {"algorithm": KEY_ALGORITHM}


#: the (level, actuation) pair of each named form a catalogue keeps for a design
FORMS: dict[str, tuple[Level, bool]] = {
    "composition": ("composition", True),
    "composition_unactuated": ("composition", False),
    "topology": ("topology", True),
    "topology_unactuated": ("topology", False),
}
#: the forms whose keys a catalogue indexes (the others it keeps for the mappings)
INDEXED = ("composition", "composition_unactuated", "topology")


def form_name(level: Level, actuation: bool) -> str:
    """The name in :data:`FORMS` of a level with or without actuation."""
    return level if actuation else f"{level}_unactuated"


@dataclass(frozen=True)
class LevelForm:
    """A design's graph at one level in canonical form: its :func:`graph_key` and,
    for each position of the canonical order, the joint or link id there (None
    for the annotation nodes). Two designs of equal keys map joint to joint and
    link to link by position (:func:`order_mapping`), with no graph rebuilt."""

    key: str
    order: tuple[str | None, ...]

    @classmethod
    def of(cls, graph: AnyGraph, form: CanonicalForm) -> LevelForm:
        order = tuple(
            str(node[1]) if isinstance(node, tuple) and node[0] in ("joint", "link") else None
            for node in form.order
        )
        return cls(graph_key(graph, form=form), order)


def order_mapping(query: CanonicalForm, order: Iterable[str | None]) -> Mapping_:
    """The mapping from the design whose level graph has the canonical form
    ``query`` to the design of :attr:`LevelForm.order` ``order`` (of an equal key):
    node ``i`` of one canonical order to node ``i`` of the other."""
    joints: dict[str, str] = {}
    links: dict[str, str] = {}
    for node, there in zip(query.order, order, strict=True):
        if there is not None and isinstance(node, tuple):
            if node[0] == "joint":
                joints[str(node[1])] = there
            elif node[0] == "link":
                links[str(node[1])] = there
    return Mapping_(joints, links)


def design_forms(
    design: Design,
    names: Iterable[str] = tuple(FORMS),
    *,
    time_budget: float | None = KEY_TIME_BUDGET,
) -> dict[str, LevelForm]:
    """The design's :class:`LevelForm` for each name of :data:`FORMS` asked.

    ``time_budget`` (seconds, None for none) bounds the labellings together
    (:class:`~catalog.errors.TimeBudgetExceededError`).
    """
    deadline = deadline_after(time_budget)
    ann = annotate(design)
    # with no joint actuated a level's graphs with and without actuation are one
    unactuated = not any(joint.actuated for joint in design.joints)
    done: dict[Level, LevelForm] = {}
    out: dict[str, LevelForm] = {}
    for name in names:
        level, actuation = FORMS[name]
        if unactuated and level in done:
            out[name] = done[level]
            continue
        graph = _labelled_graph(design, level, actuation, ann)
        out[name] = done[level] = LevelForm.of(graph, graph_form(graph, deadline=deadline))
    return out


@dataclass(frozen=True)
class SearchQuery:
    """A design asked for at one level (with or without actuation): its canonical
    form there and the key that form has, and the indexed key whose bucket holds
    the candidates (the same key, but for the topology without actuation, which a
    catalogue does not index: its designs are among those of equal unactuated
    composition)."""

    name: str  # the name in FORMS
    key: str
    form: CanonicalForm
    bucket: str  # a name of INDEXED
    bucket_key: str


def search_query(
    design: Design, level: Level, *, actuation: bool = True, deadline: float | None = None
) -> SearchQuery:
    """The :class:`SearchQuery` of ``design`` at ``level``."""
    name = form_name(level, actuation)
    graph = _labelled_graph(design, level, actuation, None)
    form = graph_form(graph, deadline=deadline)
    key = graph_key(graph, form=form)
    if name in INDEXED:
        return SearchQuery(name, key, form, name, key)
    composition = _labelled_graph(design, "composition", False, None)
    bucket_key = graph_key(composition, deadline=deadline)
    return SearchQuery(name, key, form, "composition_unactuated", bucket_key)


def matches(
    query: SearchQuery, candidates: Iterable[tuple[T, LevelForm]], *, deadline: float | None = None
) -> list[tuple[T, Mapping_]]:
    """The candidates isomorphic to the query, each with the mapping from the
    query's design to it: those whose form at the query's level has the query's
    key (the keys are exact), mapped by canonical order (:func:`order_mapping`).
    The one search of the library and of the catalogue: a bucket of candidates
    by key, then this."""
    found = []
    for item, form in candidates:
        check_deadline(deadline, "the search")
        if form.key == query.key:
            found.append((item, order_mapping(query.form, form.order)))
    return found


def _same_label(a: Mapping[str, Any], b: Mapping[str, Any]) -> bool:
    return bool(a.get("label") == b.get("label"))


Colours = tuple[dict[Hashable, str], dict[Hashable, str]]


def _colours(g1: nx.Graph, g2: nx.Graph) -> Colours:
    """The Weisfeiler-Lehman colour of every node of both graphs (node and edge labels,
    :data:`WL_ITERATIONS` rounds). An isomorphism maps each node onto one of the same
    colour, so pairing only such nodes prunes VF2's search without changing what it
    yields nor in which order."""

    def colour(g: nx.Graph) -> dict[Hashable, str]:
        rounds = nx.weisfeiler_lehman_subgraph_hashes(
            g, edge_attr="label", node_attr="label", iterations=WL_ITERATIONS, digest_size=16
        )
        return {node: hashes[-1] for node, hashes in rounds.items()}

    return colour(g1), colour(g2)


class _TimedMatcher(nxiso.GraphMatcher):  # type: ignore[misc]
    """VF2 that stops at a deadline: the clock is read at every candidate pair.

    With ``colours`` (:func:`_colours`) only nodes of the same colour are paired.
    """

    def __init__(
        self, g1: nx.Graph, g2: nx.Graph, deadline: float | None, colours: Colours | None = None
    ) -> None:
        super().__init__(g1, g2, node_match=_same_label, edge_match=_same_label)
        self.deadline = deadline
        self.colours = colours

    def syntactic_feasibility(self, G1_node: Hashable, G2_node: Hashable) -> bool:
        if self.colours is not None and self.colours[0][G1_node] != self.colours[1][G2_node]:
            return False
        return bool(super().syntactic_feasibility(G1_node, G2_node))

    def semantic_feasibility(self, G1_node: Hashable, G2_node: Hashable) -> bool:
        check_deadline(self.deadline, "the isomorphism search")
        return bool(super().semantic_feasibility(G1_node, G2_node))


class _AxisMatcher(_TimedMatcher):
    """VF2 over topology graphs that keeps the angles between the axes as well.

    A node carrying an axis direction (a joint, or an axis of a U) is paired only
    with one whose ``|cos|`` to each axis paired so far is the same within
    ``margin``: a rigid motion (and a scale) keeps every angle, so this drops only
    isomorphisms under which the axes cannot be congruent, and yields the others in
    VF2's order.
    """

    def __init__(
        self,
        g1: nx.Graph,
        g2: nx.Graph,
        deadline: float | None,
        directions: tuple[dict[Hashable, FloatArray], dict[Hashable, FloatArray]],
        margin: float,
    ) -> None:
        super().__init__(g1, g2, deadline, _colours(g1, g2))
        self.directions = directions
        self.margin = margin

    def semantic_feasibility(self, G1_node: Hashable, G2_node: Hashable) -> bool:
        if not super().semantic_feasibility(G1_node, G2_node):
            return False
        dirs_1, dirs_2 = self.directions
        u, v = dirs_1.get(G1_node), dirs_2.get(G2_node)
        if u is None or v is None:
            return True
        paired = [(p, q) for p, q in self.core_1.items() if p in dirs_1 and q in dirs_2]
        if not paired:
            return True
        left = np.array([dirs_1[p] for p, _ in paired]) @ u
        right = np.array([dirs_2[q] for _, q in paired]) @ v
        return bool(np.all(np.abs(np.abs(left) - np.abs(right)) <= self.margin))


def _axis_directions(design: Design) -> dict[Hashable, FloatArray]:
    """The unit direction of each topology-graph node that carries an axis."""
    from catalog import geometry
    from catalog.topology.constraints import axis_elements

    return {
        _axis_node(design, e.name): geometry.unit(np.asarray(e.direction, dtype=float))
        for e in axis_elements(design)
        if e.kind != "point" and e.direction is not None
    }


def match(
    g1: nx.Graph, g2: nx.Graph, *, deadline: float | None = None
) -> dict[Hashable, Hashable] | None:
    """A label-preserving isomorphism ``g1 -> g2`` (VF2), or None when there is none.

    The exact keys make the search needless for deciding isomorphism, and
    :func:`canonical_match` gives a mapping without one; VF2 stays as their
    independent check. Raises :class:`~catalog.errors.TimeBudgetExceededError`
    past ``deadline`` (a ``time.perf_counter()`` value).
    """
    if (g1.number_of_nodes(), g1.number_of_edges()) != (g2.number_of_nodes(), g2.number_of_edges()):
        return None
    for mapping in _TimedMatcher(g1, g2, deadline).isomorphisms_iter():
        return dict(mapping)
    return None


@dataclass(frozen=True)
class Mapping_:
    """Joint-to-joint and link-to-link correspondence of two isomorphic designs."""

    joints: dict[str, str]
    links: dict[str, str]

    def as_dict(self) -> dict[str, dict[str, str]]:
        return {"joints": dict(self.joints), "links": dict(self.links)}


def design_mapping(mapping: Mapping[Hashable, Hashable]) -> Mapping_:
    """The joint and link part of a graph isomorphism between two level graphs."""
    joints: dict[str, str] = {}
    links: dict[str, str] = {}
    for a, b in mapping.items():
        if isinstance(a, tuple) and isinstance(b, tuple):
            if a[0] == "joint":
                joints[str(a[1])] = str(b[1])
            elif a[0] == "link":
                links[str(a[1])] = str(b[1])
    return Mapping_(joints, links)


def classes(
    graphs: Iterable[tuple[Hashable, nx.Graph]],
    *,
    key: Callable[[nx.Graph], str] | None = None,
    deadline: float | None = None,
) -> list[list[Hashable]]:
    """Isomorphism classes of labelled graphs, by key.

    Returns the classes (lists of the given ids) in order of first appearance.
    With the default key (:func:`graph_key`, exact) a class is a bucket of equal
    keys; another ``key`` is taken as a bucket only, each graph confirmed with VF2
    against the representatives of its own bucket.
    """
    exact = key is None
    buckets: dict[str, list[tuple[nx.Graph, list[Hashable]]]] = {}
    order: list[list[Hashable]] = []
    for ident, graph in graphs:
        check_deadline(deadline, "the isomorphism classes")
        bucket = buckets.setdefault(
            graph_key(graph, deadline=deadline) if key is None else key(graph), []
        )
        for representative, members in bucket:
            if exact or match(graph, representative, deadline=deadline) is not None:
                members.append(ident)
                break
        else:
            members_new = [ident]
            bucket.append((graph, members_new))
            order.append(members_new)
    return order


# --- search in a collection ---------------------------------------------------------


@dataclass(frozen=True)
class Found:
    """A design found isomorphic to the query, with the correspondence."""

    id: str
    mapping: Mapping_

    def as_dict(self) -> dict[str, Any]:
        return {"id": self.id, "mapping": self.mapping.as_dict()}


#: every level, with and without actuation
ALL_INDEXES: tuple[tuple[Level, bool], ...] = tuple(
    (level, act) for level in LEVELS for act in (True, False)
)


class Collection:
    """Designs indexed by their keys: a lookup costs a dictionary access, no scan of
    the collection and no confirmation (the keys are exact); the mapping of each
    design found pairs the two canonical orders.

    The catalogue's store indexes the same keys in its tables; this in-memory
    index serves files, enumerations and tests.
    """

    def __init__(
        self,
        indexes: Iterable[tuple[Level, bool]] = ALL_INDEXES,
        *,
        legs: bool = True,
    ) -> None:
        """``indexes``: the (level, actuation) pairs to index; ``legs``: index legs too."""
        self._indexes = tuple(indexes)
        self._with_legs = legs
        self._designs: dict[str, Design] = {}
        self._index: dict[tuple[str, bool], dict[str, list[str]]] = {k: {} for k in self._indexes}
        self._forms: dict[tuple[str, bool], dict[str, LevelForm]] = {k: {} for k in self._indexes}
        self._legs: dict[tuple[str, bool], dict[str, set[str]]] = {}
        self._leg_sets: dict[tuple[str, bool], dict[str, set[str]]] = {}

    def __len__(self) -> int:
        return len(self._designs)

    def add(self, ident: str, design: Design) -> None:
        """Index a design under the collection's levels (and its legs)."""
        self._designs[ident] = design
        names = [form_name(level, actuation) for level, actuation in self._indexes]
        forms = design_forms(design, names)
        legs = leg_designs(design) if self._with_legs else []
        for (level, actuation), name in zip(self._indexes, names, strict=True):
            form = forms[name]
            self._forms[(level, actuation)][ident] = form
            self._index[(level, actuation)].setdefault(form.key, []).append(ident)
            if self._with_legs:
                leg_keys = {design_key(leg, level, actuation=actuation) for leg in legs}
                for lk in leg_keys:
                    self._legs.setdefault((level, actuation), {}).setdefault(lk, set()).add(ident)
                if len(leg_keys) == 1:
                    (only,) = leg_keys
                    table = self._leg_sets.setdefault((level, actuation), {})
                    table.setdefault(only, set()).add(ident)

    def get(self, ident: str) -> Design:
        return self._designs[ident]

    def find(
        self,
        design: Design,
        level: Level = "topology",
        *,
        actuation: bool = True,
        time_budget: float | None = 5.0,
    ) -> list[Found]:
        """Designs of the collection isomorphic to ``design`` at ``level``, with mappings
        (:func:`matches` on the bucket of the query's key)."""
        index = (level, actuation)
        if index not in self._index:
            raise ValueError(f"the collection does not index {level} (actuation {actuation})")
        deadline = deadline_after(time_budget)
        query = search_query(design, level, actuation=actuation, deadline=deadline)
        forms = self._forms[index]
        bucket = self._index[index].get(query.key, [])
        found = matches(query, ((ident, forms[ident]) for ident in bucket), deadline=deadline)
        return [Found(ident, mapping) for ident, mapping in found]

    def containing_leg(
        self,
        leg: Design,
        level: Level = "composition",
        *,
        actuation: bool = True,
        time_budget: float | None = 5.0,
    ) -> list[str]:
        """Designs with a leg isomorphic to ``leg`` (a serial design, base to end-effector)."""
        return self._leg_query(self._legs, leg, level, actuation, time_budget, every=False)

    def all_legs(
        self,
        leg: Design,
        level: Level = "composition",
        *,
        actuation: bool = True,
        time_budget: float | None = 5.0,
    ) -> list[str]:
        """Designs every leg of which is isomorphic to ``leg``."""
        return self._leg_query(self._leg_sets, leg, level, actuation, time_budget, every=True)

    def _leg_query(
        self,
        table: dict[tuple[str, bool], dict[str, set[str]]],
        leg: Design,
        level: Level,
        actuation: bool,
        time_budget: float | None,
        *,
        every: bool,
    ) -> list[str]:
        deadline = deadline_after(time_budget)
        key = graph_key(level_graph(leg, level, actuation=actuation), deadline=deadline)
        out = []
        for ident in sorted(table.get((level, actuation), {}).get(key, set())):
            check_deadline(deadline, "the search by legs")
            hits = [
                design_key(x, level, actuation=actuation, deadline=deadline) == key
                for x in leg_designs(self.get(ident))
            ]
            if (all(hits) if every else any(hits)) and hits:
                out.append(ident)
        return out


def leg_designs(design: Design) -> list[Design]:
    """Each leg of a design as a design of its own (its joints, the base and the
    end-effector; relations among its own axes when the design has geometry)."""
    from catalog.topology.graph import legs as design_legs

    leg_list, _ = design_legs(design)
    out = []
    for k, leg in enumerate(leg_list):
        joints = [design.joint(j) for j in leg.joints]
        names = {n for j in joints for n in j.axis_names()}
        constraints = [c for c in design.constraints if set(c.axes) <= names]
        ends = (design.base, design.end_effector)
        links = [link for link in design.links if link.id in leg.links or link.id in ends]
        out.append(
            Design(
                name=f"{design.name} leg {k + 1}",
                base=design.base,
                end_effector=design.end_effector,
                links=links,
                joints=joints,
                constraints=constraints,
            )
        )
    return out


# --- comparison ---------------------------------------------------------------------


def _isomorphism(
    g1: nx.Graph, g2: nx.Graph, deadline: float | None
) -> dict[Hashable, Hashable] | None:
    """An isomorphism ``g1 -> g2``: the identity of names when it is one (two
    versions of one document), else the pairing of the canonical orders; None
    when the graphs are not isomorphic."""
    if (g1.number_of_nodes(), g1.number_of_edges()) != (g2.number_of_nodes(), g2.number_of_edges()):
        return None
    if (
        set(g1.nodes) == set(g2.nodes)
        and all(g1.nodes[n].get("label") == g2.nodes[n].get("label") for n in g1.nodes)
        and all(
            g2.has_edge(u, v) and g1.edges[u, v].get("label") == g2.edges[u, v].get("label")
            for u, v in g1.edges
        )
    ):
        return {n: n for n in g1.nodes}
    return canonical_match(g1, g2, deadline=deadline)


def _axis_map(a: Design, b: Design, mapping: Mapping_) -> dict[str, str]:
    """Axis names of ``a`` -> axis names of ``b`` under a joint and link mapping."""
    out: dict[str, str] = {}
    for ja in a.joints:
        jb = b.joint(mapping.joints[ja.id])
        if ja.type is JointType.U and jb.type is JointType.U:
            first_side = mapping.links.get(ja.links[0]) == jb.links[0]
            out[f"{ja.id}#1"] = f"{jb.id}#1" if first_side else f"{jb.id}#2"
            out[f"{ja.id}#2"] = f"{jb.id}#2" if first_side else f"{jb.id}#1"
        else:
            out[ja.id] = jb.id
    return out


def _geometry_equal(a: Design, b: Design, mapping: Mapping_, allow_scale: bool) -> bool:
    from catalog.congruence import congruence
    from catalog.topology.constraints import axis_elements

    ea = axis_elements(a)
    eb = {e.name: e for e in axis_elements(b)}
    names = _axis_map(a, b, mapping)
    kinds = [e.kind for e in ea]
    zero = (0.0, 0.0, 0.0)

    def arrays(elements: list[Any]) -> tuple[Any, Any]:
        import numpy as np

        dirs = np.array([e.direction or (1.0, 0.0, 0.0) for e in elements], dtype=float)
        pts = np.array([e.point or zero for e in elements], dtype=float)
        return dirs, pts

    other = [eb[names[e.name]] for e in ea]
    if [e.kind for e in other] != kinds:
        return False
    da, pa = arrays(ea)
    db, pb = arrays(other)
    if (
        any(
            ja.pitch != b.joint(mapping.joints[ja.id]).pitch
            for ja in a.joints
            if ja.type is JointType.H
        )
        and not allow_scale
    ):
        return False
    return bool(congruence(kinds, da, pa, db, pb, allow_scale=allow_scale, explain=False).congruent)


#: designs with up to this many axis elements compare every pairwise angle and
#: distance (N²/2 of each, as arrays row by row); larger ones per-element figures
PAIRWISE_ELEMENTS = 1024


@dataclass(frozen=True)
class _Invariants:
    """Mapping-free invariants of a design's axes, each sorted.

    ``pairwise``: ``angles`` are the pairwise angles (rad, unoriented) of the lines and
    directions and ``distances`` the pairwise distances (m) of the lines and points.
    Otherwise ``angles`` holds, per line or direction ``i``, ``Σ_j (n_i · n_j)²``
    (``terms`` of them: a sum that a rotation keeps) and ``distances`` is empty.
    """

    pairwise: bool
    angles: FloatArray
    distances: FloatArray
    terms: int


def _invariants(design: Design, deadline: float | None = None) -> _Invariants:
    """The invariants of the axes: congruent designs have equal invariants under any
    mapping, so unequal ones settle a comparison at once. Checks ``deadline`` row by
    row (:class:`~catalog.errors.TimeBudgetExceededError`)."""
    from catalog import geometry
    from catalog.topology.constraints import axis_elements

    elements = axis_elements(design)
    oriented = [e.direction for e in elements if e.kind != "point"]
    dirs = geometry.unit(np.array(oriented, dtype=float).reshape(-1, 3)) if oriented else _NONE
    if len(elements) > PAIRWISE_ELEMENTS:
        per_axis = np.einsum("ij,jk,ik->i", dirs, dirs.T @ dirs, dirs)
        return _Invariants(False, np.sort(per_axis), _NONE[:, 0], len(dirs))
    angles = []
    for i in range(len(dirs) - 1):
        check_deadline(deadline, "the comparison", "comparing the axes")
        u, v = dirs[i], dirs[i + 1 :]
        sine = np.linalg.norm(geometry.cross(u, v), axis=1)
        angles.append(np.arctan2(sine, np.abs(np.sum(u * v, axis=1))))
    located = [e for e in elements if e.kind != "direction"]
    line = np.array([e.kind == "line" for e in located], dtype=bool)
    points = np.array([e.point for e in located], dtype=float).reshape(-1, 3)
    n = np.zeros_like(points)
    if np.any(line):
        n[line] = geometry.unit(np.array([e.direction for e in located if e.kind == "line"]))
    m = geometry.cross(points, n)
    distances = []
    for i in range(len(located) - 1):
        check_deadline(deadline, "the comparison", "comparing the axes")
        rest = slice(i + 1, None)
        d = np.empty(len(located) - i - 1)
        other_line = line[rest]
        gap = points[rest] - points[i]
        if line[i]:
            both = other_line
            d[both] = geometry.line_distances(n[i], m[i], n[rest][both], m[rest][both])
            d[~both] = np.linalg.norm(geometry.cross(gap[~both], n[i]), axis=1)
        else:
            d[other_line] = np.linalg.norm(
                geometry.cross(-gap[other_line], n[rest][other_line]), axis=1
            )
            d[~other_line] = np.linalg.norm(gap[~other_line], axis=1)
        distances.append(d)
    return _Invariants(
        True,
        np.sort(np.concatenate(angles)) if angles else _NONE[:, 0],
        np.sort(np.concatenate(distances)) if distances else _NONE[:, 0],
        len(dirs),
    )


def _invariants_agree(a: _Invariants, b: _Invariants, tol: Tolerance, allow_scale: bool) -> bool:
    """Whether the invariants of two designs allow them to be congruent (similar with
    ``allow_scale``), with margins of 10³ times the design's tolerances."""
    if (a.pairwise, a.angles.shape, a.distances.shape) != (
        b.pairwise,
        b.angles.shape,
        b.distances.shape,
    ):
        return False
    # a per-axis sum of squared cosines moves by at most 4 × terms × the angle
    margin = 1e3 * tol.angle * (1.0 if a.pairwise else 4.0 * a.terms)
    if a.angles.size and float(np.max(np.abs(a.angles - b.angles))) > margin:
        return False
    dist_a, dist_b = a.distances, b.distances
    if dist_a.size:
        if allow_scale:
            top_a, top_b = float(dist_a[-1]), float(dist_b[-1])
            if top_a > tol.length and top_b > tol.length:
                dist_a, dist_b = dist_a / top_a, dist_b / top_b
            limit = 1e3 * tol.angle
        else:
            limit = 1e3 * tol.length
        if float(np.max(np.abs(dist_a - dist_b))) > limit:
            return False
    return True


def _differences(a: Design, b: Design, mapping: Mapping_ | None) -> list[dict[str, Any]]:
    from collections import Counter

    from catalog.topology.graph import composition

    out: list[dict[str, Any]] = []

    def note(kind: str, message: str, **extra: Any) -> None:
        out.append({"kind": kind, "message": message, **extra})

    ca, cb = composition(a), composition(b)
    if ca.architecture != cb.architecture:
        note("architecture", f"a is {ca.architecture}, b is {cb.architecture}")
    if ca.links != cb.links:
        note("links", f"{ca.links} links in a, {cb.links} in b")
    for t in sorted(set(ca.joints_by_type) | set(cb.joints_by_type)):
        na, nb = ca.joints_by_type.get(t, 0), cb.joints_by_type.get(t, 0)
        if na != nb:
            note("joint types", f"{na} {t} joints in a, {nb} in b", type=t, a=na, b=nb)
    if ca.actuated != cb.actuated:
        note("actuation", f"{ca.actuated} actuated joints in a, {cb.actuated} in b")
    legs_a = Counter(leg.notation for leg in ca.legs)
    legs_b = Counter(leg.notation for leg in cb.legs)
    for notation in sorted((legs_a - legs_b).elements()):
        note("legs", f"leg {notation} of a is missing from b", leg=notation, side="a")
    for notation in sorted((legs_b - legs_a).elements()):
        note("legs", f"leg {notation} of b is missing from a", leg=notation, side="b")

    ann_a, ann_b = annotate(a), annotate(b)
    if mapping is not None:
        names = _axis_map(a, b, mapping)
        for ja in a.joints:
            jb = b.joint(mapping.joints[ja.id])
            if ja.actuated != jb.actuated:
                state = "actuated" if ja.actuated else "passive"
                other = "actuated" if jb.actuated else "passive"
                note("actuation", f"joint {ja.id} is {state} in a, {jb.id} {other} in b",
                     joints=[ja.id, jb.id])  # fmt: skip
        for r in ann_a.relations:
            pair = (names[r.axes[0]], names[r.axes[1]])
            found = ann_b.relation(*pair)
            if found != r.relation:
                note(
                    "relation",
                    f"{r.axes[0]}-{r.axes[1]} {r.relation} in a, {pair[0]}-{pair[1]} {found} in b",
                    axes=list(r.axes),
                    a=r.relation,
                    b=found,
                )
        sets_b = {(s.relation, frozenset(s.axes)) for s in ann_b.sets}
        sets_a = {(s.relation, frozenset(names[x] for x in s.axes)) for s in ann_a.sets}
        back = {v: k for k, v in names.items()}
        for relation, members in sorted(sets_a - sets_b, key=lambda s: sorted(s[1])):
            shown = ", ".join(sorted(back[m] for m in members))
            note("set", f"{relation} set {shown} of a is not in b", relation=relation, side="a")
        for relation, members in sorted(sets_b - sets_a, key=lambda s: sorted(s[1])):
            shown = ", ".join(sorted(members))
            note("set", f"{relation} set {shown} of b is not in a", relation=relation, side="b")
    else:
        rel_a = Counter(r.relation for r in ann_a.relations)
        rel_b = Counter(r.relation for r in ann_b.relations)
        for rel in sorted(set(rel_a) | set(rel_b)):
            if rel_a[rel] != rel_b[rel]:
                note("relation", f"{rel_a[rel]} {rel} pairs in a, {rel_b[rel]} in b",
                     relation=rel, a=rel_a[rel], b=rel_b[rel])  # fmt: skip
        for kind in ("parallel", "concurrent"):
            na = sum(1 for s in ann_a.sets if s.relation == kind)
            nb = sum(1 for s in ann_b.sets if s.relation == kind)
            if na != nb:
                note("set", f"{na} {kind} sets in a, {nb} in b", relation=kind, a=na, b=nb)
    if len(ann_a.metric) != len(ann_b.metric):
        note("metric", f"{len(ann_a.metric)} metric conditions in a, {len(ann_b.metric)} in b")
    return out


#: networkx's edit-distance search compares every node label with every node label
#: and every edge with every edge before its clock starts; above this many such pairs
#: (about 0.1 s of them) the similarity is the bound of a known mapping instead
GED_MAX_PAIRS = 40_000


def _edit_cost(g1: nx.Graph, g2: nx.Graph, mapping: Mapping[Hashable, Hashable]) -> int:
    """The cost of the edit path that keeps the nodes ``mapping`` pairs (a node of
    ``g1`` onto one of ``g2``, one to one) and deletes or inserts the others: unit
    costs, a kept node or edge costing 1 when its label changes."""
    kept = {u: v for u, v in mapping.items() if u in g1 and v in g2}
    cost = sum(g1.nodes[u].get("label") != g2.nodes[v].get("label") for u, v in kept.items())
    cost += (g1.number_of_nodes() - len(kept)) + (g2.number_of_nodes() - len(kept))
    covered = 0
    for u, v, label in g1.edges(data="label"):
        a, b = kept.get(u), kept.get(v)
        if a is not None and b is not None and g2.has_edge(a, b):
            covered += 1
            cost += label != g2.edges[a, b].get("label")
        else:
            cost += 1
    return int(cost + g2.number_of_edges() - covered)


def similarity(
    g1: nx.Graph,
    g2: nx.Graph,
    time_budget: float = 2.0,
    *,
    mapping: Mapping[Hashable, Hashable] | None = None,
) -> tuple[float, str]:
    """``1 - GED / (size of g1 + size of g2)`` in [0, 1], and how it was obtained.

    The graph edit distance (unit costs, labels must match) is networkx's exact
    search stopped at ``time_budget`` seconds, which gives the best edit path found
    so far: an upper bound of the distance, so a lower bound of the similarity
    (``"ged"``, or ``"ged-bounded"`` when the search was cut short). Graphs whose
    label comparisons before that search exceed :data:`GED_MAX_PAIRS`
    (``|V1| |V2| + |E1| |E2|``) are not searched: the bound is the edit path that
    keeps the nodes ``mapping`` pairs (``g1`` node to ``g2`` node; by default the
    nodes of the same name), ``"ged-bounded"``.
    """
    size = g1.number_of_nodes() + g1.number_of_edges() + g2.number_of_nodes() + g2.number_of_edges()
    if size == 0:
        return 1.0, "ged"
    pairs = (
        g1.number_of_nodes() * g2.number_of_nodes() + g1.number_of_edges() * g2.number_of_edges()
    )
    if pairs > GED_MAX_PAIRS:
        known = mapping if mapping is not None else {n: n for n in g1.nodes if n in g2}
        return max(0.0, 1.0 - _edit_cost(g1, g2, known) / size), "ged-bounded"
    start = time.perf_counter()
    ged = nx.graph_edit_distance(
        g1, g2, node_match=_same_label, edge_match=_same_label, timeout=time_budget
    )
    cut = time.perf_counter() - start >= time_budget * 0.98
    if ged is None:  # nothing found in time: deleting g1 and inserting g2 is an edit path
        return 0.0, "ged-bounded"
    return max(0.0, 1.0 - float(ged) / size), "ged-bounded" if cut else "ged"


def compare(
    a: Design,
    b: Design,
    *,
    time_budget: float = 5.0,
    similarity_budget: float = 0.5,
) -> dict[str, Any]:
    """Compare two designs: equal at which levels, the mapping, differences, similarity.

    Keys: ``composition`` (with actuation), ``composition_unactuated``, ``topology``,
    ``geometry`` (congruent up to a rigid motion), ``geometry_up_to_scale``,
    ``mapping`` (joints and links, at the finest equal level, or null),
    ``differences`` (in the field's words), ``similarity`` and ``similarity_method``.

    ``time_budget`` (seconds) bounds the whole comparison but the similarity: every
    step (annotations, isomorphism searches, the invariants of the axes, each
    mapping tried for congruence, the differences) checks it and raises
    :class:`~catalog.errors.TimeBudgetExceededError` past it. The similarity comes
    last and gets what is left of it, at most ``similarity_budget`` (its best bound
    so far is kept, see :func:`similarity`).
    """
    deadline = deadline_after(time_budget)
    ann_a = annotate(a)
    check_deadline(deadline, "the comparison", "annotating a")
    ann_b = annotate(b)
    check_deadline(deadline, "the comparison", "annotating b")
    comp = {
        act: _isomorphism(
            composition_graph(a, actuation=act), composition_graph(b, actuation=act), deadline
        )
        for act in (True, False)
    }
    check_deadline(deadline, "the comparison", "matching the compositions")
    ta = topology_graph(a, ann_a)
    tb = topology_graph(b, ann_b)
    topo = _isomorphism(ta, tb, deadline) if comp[True] is not None else None
    check_deadline(deadline, "the comparison", "matching the topologies")
    geometry = scaled = False
    mapping: Mapping_ | None = None
    if topo is not None:
        mapping = design_mapping(topo)
        # try the isomorphisms in turn (a symmetric design has many) while the
        # mapping-free invariants leave the question open
        may_equal = may_scale = False
        if a.has_geometry and b.has_geometry:
            inv_a, inv_b = _invariants(a, deadline), _invariants(b, deadline)
            may_equal = _invariants_agree(inv_a, inv_b, a.tolerance(), False)
            may_scale = _invariants_agree(inv_a, inv_b, a.tolerance(), True)
        if may_scale:
            directions = (_axis_directions(a), _axis_directions(b))
            matcher = _AxisMatcher(ta, tb, deadline, directions, 1e3 * a.tolerance().angle)
            for candidate in itertools.chain([topo], matcher.isomorphisms_iter()):
                m = design_mapping(candidate)
                if not scaled:
                    scaled = _geometry_equal(a, b, m, allow_scale=True)
                if may_equal and _geometry_equal(a, b, m, allow_scale=False):
                    geometry = scaled = True
                    mapping = m
                    break
                if scaled and not may_equal:
                    break
                check_deadline(deadline, "the comparison", "trying the mappings for congruent axes")
    elif (found := comp[True]) is not None:
        mapping = design_mapping(found)
    differences = _differences(a, b, mapping)
    check_deadline(deadline, "the comparison", "listing the differences")
    if topo is not None:  # isomorphic graphs: no edit at all
        sim, method = 1.0, "ged"
    else:
        remaining = similarity_budget
        if deadline is not None:
            remaining = max(0.01, min(similarity_budget, deadline - time.perf_counter()))
        known = comp[True] if comp[True] is not None else comp[False]
        sim, method = similarity(ta, tb, remaining, mapping=known)
    return {
        "composition": comp[True] is not None,
        "composition_unactuated": comp[False] is not None,
        "topology": topo is not None,
        "geometry": geometry,
        "geometry_up_to_scale": scaled,
        "mapping": None if mapping is None else mapping.as_dict(),
        "differences": differences,
        "similarity": sim,
        "similarity_method": method,
    }
