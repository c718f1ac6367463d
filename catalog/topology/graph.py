"""Kinematic composition: the composition graph, legs, notation, Grübler-Kutzbach.

The composition graph (DESIGN.md section 4) is bipartite: a node per link
(``kind="link"``, ``role`` base / ee / link) and a node per joint
(``kind="joint"``, ``type``, ``actuated``), each joint node joined to its two
links (edge attribute ``side`` 0 or 1: which element of the joint the link is
attached to). Node keys are ``("link", id)`` and ``("joint", id)``. The same
structure holds n-joints and n-links without special cases.

A **leg** is a base-to-end-effector subchain: a connected piece of the
mechanism once the base and the end-effector are taken away, together with the
joints that attach it to them (a joint coupling base and end-effector directly
is a leg of its own).
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field
from typing import Any, Literal, TypeAlias

import networkx as nx

from catalog.canonical import LabelledGraph
from catalog.model import JOINT_FREEDOM, Design, Joint, JointType, leg_letters

Architecture = Literal["serial", "parallel", "hybrid", "closed", "open"]
#: what the graph builders of this module and of :mod:`catalog.isomorphism` fill
GraphBuilder: TypeAlias = "nx.Graph | LabelledGraph"


def composition_graph(design: Design, *, actuation: bool = True) -> nx.Graph:
    """The bipartite kinematic-composition graph of a design.

    Beside the attributes of the module's docstring, each node and edge has the
    ``label`` its canonical key reads (:mod:`catalog.isomorphism`): ``link:<role>``,
    ``joint:<type>`` with a ``*`` for an actuated joint (unless ``actuation`` is
    false: the composition without actuation), and ``""`` on the edges.
    """
    graph = nx.Graph(name=design.name, base=design.base, end_effector=design.end_effector)
    add_composition(graph, design, actuation=actuation)
    return graph


def add_composition(graph: GraphBuilder, design: Design, *, actuation: bool = True) -> None:
    """Add the nodes and edges of :func:`composition_graph` to ``graph`` (an empty
    ``nx.Graph``, or a :class:`~catalog.canonical.LabelledGraph`, which keeps the
    labels only), in the same order."""
    add_node, add_edge = graph.add_node, graph.add_edge
    for link in design.links:
        role = design.role(link.id)
        add_node(("link", link.id), kind="link", role=role, label=f"link:{role}")
    for joint in design.joints:
        node = ("joint", joint.id)
        kind = joint.type.value
        label = f"joint:{kind}*" if actuation and joint.actuated else f"joint:{kind}"
        add_node(node, kind="joint", type=kind, actuated=joint.actuated, label=label)
        for side, lid in enumerate(joint.links):
            add_edge(node, ("link", lid), side=side, label="")


def link_graph(design: Design) -> nx.MultiGraph:
    """Links as nodes, joints as edges (key = joint id, attribute ``joint``)."""
    graph = nx.MultiGraph()
    graph.add_nodes_from(link.id for link in design.links)
    for joint in design.joints:
        graph.add_edge(joint.links[0], joint.links[1], key=joint.id, joint=joint)
    return graph


def independent_loops(design: Design) -> int:
    """Number of independent loops (cyclomatic number) of the link graph."""
    return len(design.joints) - len(design.links) + 1


@dataclass(frozen=True)
class Leg:
    """One base-to-end-effector subchain.

    ``joints`` lists the leg's joint ids; for a serial leg in order from the base
    (``serial`` is then true), otherwise in design order. ``notation`` is the
    leg's composition in letters (``_R_RR``; loops as ``(RR)2`` or ``(RR|RP)``).
    """

    joints: tuple[str, ...]
    links: tuple[str, ...]
    serial: bool
    notation: str


@dataclass(frozen=True)
class Composition:
    """What the kinematic composition says of a design, without geometry."""

    architecture: Architecture
    legs: tuple[Leg, ...]
    notation: str | None
    links: int
    joints: int
    joints_by_type: dict[str, int]
    actuated: int
    loops: int
    branches: tuple[tuple[str, ...], ...] = field(default=())

    def as_dict(self) -> dict[str, Any]:
        return {
            "architecture": self.architecture,
            "notation": self.notation,
            "links": self.links,
            "joints": self.joints,
            "joints_by_type": dict(self.joints_by_type),
            "actuated": self.actuated,
            "loops": self.loops,
            "legs": [
                {"notation": leg.notation, "joints": list(leg.joints), "serial": leg.serial}
                for leg in self.legs
            ],
        }


# --- leg notation by series-parallel reduction ---------------------------------

# A label is a small tree: ("J", letter-with-actuation) | ("S", parts) | ("P", parts)
Label = tuple[Any, ...]


def _reverse(label: Label) -> Label:
    if label[0] == "J":
        return label
    if label[0] == "S":
        return ("S", tuple(_reverse(p) for p in reversed(label[1])))
    return ("P", tuple(_reverse(p) for p in label[1]))


def _render(label: Label) -> str:
    if label[0] == "J":
        return str(label[1])
    if label[0] == "S":
        return "".join(_render(p) for p in label[1])
    parts = sorted(_render(p) for p in label[1])
    if len(set(parts)) == 1:
        return f"({parts[0]}){len(parts)}"
    return "(" + "|".join(parts) + ")"


def _series(a: Label, b: Label) -> Label:
    pa = a[1] if a[0] == "S" else (a,)
    pb = b[1] if b[0] == "S" else (b,)
    return ("S", tuple(pa) + tuple(pb))


def _two_terminal_notation(
    edges: list[tuple[str, str, Label]], source: str, sink: str
) -> str | None:
    """Reduce a two-terminal network of labelled edges to one label, or None."""
    edges = list(edges)
    changed = True
    while changed and len(edges) > 1:
        changed = False
        # parallel reduction: edges between the same two nodes
        groups: dict[frozenset[str], list[int]] = {}
        for i, (u, v, _) in enumerate(edges):
            groups.setdefault(frozenset((u, v)), []).append(i)
        for key, idx in groups.items():
            if len(idx) > 1 and len(key) == 2:
                u, v = edges[idx[0]][0], edges[idx[0]][1]
                parts = tuple(
                    edges[i][2] if edges[i][0] == u else _reverse(edges[i][2]) for i in idx
                )
                keep = [e for i, e in enumerate(edges) if i not in idx]
                edges = [*keep, (u, v, ("P", parts))]
                changed = True
                break
        if changed:
            continue
        # series reduction: an inner node on exactly two edges
        degree: Counter[str] = Counter()
        for u, v, _ in edges:
            degree[u] += 1
            degree[v] += 1
        for node, d in degree.items():
            if d == 2 and node not in (source, sink):
                (i, e1), (k, e2) = [(i, e) for i, e in enumerate(edges) if node in e[:2]]
                a = e1[2] if e1[1] == node else _reverse(e1[2])
                start = e1[0] if e1[1] == node else e1[1]
                b = e2[2] if e2[0] == node else _reverse(e2[2])
                end = e2[1] if e2[0] == node else e2[0]
                keep = [e for j, e in enumerate(edges) if j not in (i, k)]
                edges = [*keep, (start, end, _series(a, b))]
                changed = True
                break
    if len(edges) != 1:
        return None
    u, v, label = edges[0]
    if {u, v} != {source, sink}:
        return None
    return _render(label if u == source else _reverse(label))


def _joint_label(joint: Joint) -> Label:
    return ("J", leg_letters([(joint.type.value, joint.actuated)]))


def _link_edges(design: Design) -> tuple[list[str], list[tuple[str, str, str, Joint]]]:
    """The nodes of :func:`link_graph` and ``(u, v, joint id, joint)`` of each of its
    edges, in the order of its ``nodes`` and ``edges(keys=True, data="joint")`` (node
    by node, each edge once), read off plain dicts built in the same order."""
    adj: dict[str, dict[str, dict[str, Joint]]] = {link.id: {} for link in design.links}
    for joint in design.joints:
        a, b = joint.links
        for u in (a, b):
            if u not in adj:
                adj[u] = {}
        keys = adj[a].get(b)
        if keys is None:
            keys = adj[a][b] = {}
            adj[b][a] = keys
        keys[joint.id] = joint
    out: list[tuple[str, str, str, Joint]] = []
    seen: set[str] = set()
    for u, neighbours in adj.items():
        for v, keys in neighbours.items():
            if v not in seen:
                out.extend((u, v, jid, joint) for jid, joint in keys.items())
        seen.add(u)
    return list(adj), out


def _inner_components(
    nodes: list[str], edges: list[tuple[str, str, str, Joint]], base: str, ee: str
) -> list[set[str]]:
    """The connected components of the link graph (``nodes``, ``edges``) without base
    and end-effector, in the order of ``nx.connected_components`` (by their first
    node)."""
    near: dict[str, list[str]] = {node: [] for node in nodes}
    for u, v, _, _ in edges:
        near[u].append(v)
        near[v].append(u)
    outside = {base, ee}
    seen: set[str] = set()
    out: list[set[str]] = []
    for start in near:
        if start in outside or start in seen:
            continue
        component = {start}
        stack = [start]
        while stack:
            for w in near[stack.pop()]:
                if w not in component and w not in outside:
                    component.add(w)
                    stack.append(w)
        seen |= component
        out.append(component)
    return out


def legs(design: Design) -> tuple[list[Leg], list[tuple[str, ...]]]:
    """The legs of a design and its branches (pieces touching only base or only EE).

    A design with no end-effector has no legs.
    """
    if design.end_effector is None:
        return [], []
    base, ee = design.base, design.end_effector
    nodes, edges = _link_edges(design)
    by_id = {j.id: j for j in reversed(design.joints)}  # the first of an id, as design.joint
    order = {j.id: i for i, j in enumerate(design.joints)}
    found: list[tuple[int, Leg]] = []
    branches: list[tuple[str, ...]] = []
    for u, v, jid, _ in edges:
        if {u, v} == {base, ee}:
            joint = by_id[jid]
            label = _render(_joint_label(joint))
            found.append((order[jid], Leg((jid,), (), True, label)))
    for comp in _inner_components(nodes, edges, base, ee):
        leg_edges = [edge for edge in edges if edge[0] in comp or edge[1] in comp]
        touches = {n for u, v, _, _ in leg_edges for n in (u, v)} & {base, ee}
        joint_ids = tuple(sorted((k for _, _, k, _ in leg_edges), key=order.__getitem__))
        if touches != {base, ee}:
            branches.append(joint_ids)
            continue
        chain = _serial_order(leg_edges, base, ee)
        if chain is not None:
            letters = leg_letters((by_id[j].type.value, by_id[j].actuated) for j in chain)
            leg = Leg(tuple(chain), tuple(sorted(comp)), True, letters)
        else:
            labelled = [(u, v, _joint_label(j)) for u, v, _, j in leg_edges]
            notation = _two_terminal_notation(labelled, base, ee)
            if notation is None:
                counts = Counter(j.type.value for _, _, _, j in leg_edges)
                notation = "{" + "".join(f"{t}{n}" for t, n in sorted(counts.items())) + "}"
            leg = Leg(joint_ids, tuple(sorted(comp)), False, notation)
        found.append((min(order[j] for j in joint_ids), leg))
    found.sort(key=lambda item: item[0])
    return [leg for _, leg in found], branches


def _serial_order(edges: list[tuple[str, str, str, Joint]], base: str, ee: str) -> list[str] | None:
    """Joint ids from base to end-effector when the leg is a simple chain, else None."""
    incident: dict[str, list[tuple[str, str]]] = {}
    for u, v, k, _ in edges:
        incident.setdefault(u, []).append((k, v))
        incident.setdefault(v, []).append((k, u))
    if len(incident.get(base, [])) != 1 or len(incident.get(ee, [])) != 1:
        return None
    chain: list[str] = []
    node, came = base, None
    while node != ee:
        options = [(k, w) for k, w in incident[node] if k != came]
        if len(options) != 1 or (node != base and len(incident[node]) != 2):
            return None
        came, node = options[0]
        chain.append(came)
    return chain if len(chain) == len(edges) else None


def design_notation(leg_list: list[Leg]) -> str | None:
    """``3-RRR``, ``6-UPS``, ``RRR+2-RPR``; a serial chain is its letters alone."""
    if not leg_list:
        return None
    counts: Counter[str] = Counter(leg.notation for leg in leg_list)
    seen: list[str] = []
    for leg in leg_list:
        if leg.notation not in seen:
            seen.append(leg.notation)
    return "+".join(f"{counts[n]}-{n}" if counts[n] > 1 else n for n in seen)


def _loop_notation(design: Design) -> str | None:
    """Letters around a single-loop mechanism, starting at the base."""
    graph = link_graph(design)
    if independent_loops(design) != 1 or any(d != 2 for _, d in graph.degree()):
        return None
    base_joints = [j for j in design.joints if design.base in j.links]
    start = base_joints[0]
    letters = [(start.type.value, start.actuated)]
    node = start.links[1] if start.links[0] == design.base else start.links[0]
    came = start.id
    while node != design.base:
        joint = next(j for j in design.joints if node in j.links and j.id != came)
        letters.append((joint.type.value, joint.actuated))
        node = joint.links[1] if joint.links[0] == node else joint.links[0]
        came = joint.id
    return leg_letters(letters)


def composition(design: Design) -> Composition:
    """Architecture, legs, notation and counts of a design (kept with the design,
    which is immutable, so that the analyses that ask for it share one)."""
    derived = design.derived
    if derived.composition is None:
        derived.composition = _composition(design)
    return derived.composition


def _composition(design: Design) -> Composition:
    leg_list, branches = legs(design)
    loops = independent_loops(design)
    if design.end_effector is None:
        architecture: Architecture = "closed" if loops > 0 else "open"
        notation = _loop_notation(design)
    elif len(leg_list) >= 2:
        architecture = "parallel"
        notation = design_notation(leg_list)
    elif loops == 0 and not branches:
        architecture = "serial"
        notation = design_notation(leg_list)
    else:
        architecture = "hybrid"
        notation = design_notation(leg_list)
    by_type = Counter(j.type.value for j in design.joints)
    return Composition(
        architecture=architecture,
        legs=tuple(leg_list),
        notation=notation,
        links=len(design.links),
        joints=len(design.joints),
        joints_by_type={t.value: by_type[t.value] for t in JointType if by_type[t.value]},
        actuated=sum(1 for j in design.joints if j.actuated),
        loops=loops,
        branches=tuple(branches),
    )


def serial_chain(design: Design) -> list[Joint] | None:
    """The joints from base to end-effector when the design is a serial R/P chain."""
    comp = composition(design)
    if comp.architecture != "serial" or len(comp.legs) != 1:
        return None
    chain = [design.joint(j) for j in comp.legs[0].joints]
    if any(j.type not in (JointType.R, JointType.P) for j in chain):
        return None
    if len(chain) != len(design.joints):
        return None
    return chain


def grubler(design: Design, order: int = 6) -> int:
    """Grübler-Kutzbach mobility ``order (n_links - 1 - n_joints) + sum of freedoms``.

    ``order`` is 6 for spatial mechanisms and 3 for planar or spherical ones.
    """
    freedom = sum(JOINT_FREEDOM[j.type] for j in design.joints)
    return order * (len(design.links) - 1 - len(design.joints)) + freedom
