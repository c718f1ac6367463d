"""Planar simple-jointed kinematic chains, one per isomorphism class.

Definition
----------
A chain is a finite simple graph ``G``: its vertices are the links, its edges
the joints (binary, revolute). With ``n`` links and ``j`` joints its planar
mobility is ``F = 3(n - 1) - 2j``. For a set ``S`` of links, ``e(S)`` is the
number of joints between links of ``S`` and ``F(S) = 3(|S| - 1) - 2e(S)`` the
mobility of the sub-chain it spans. The family enumerated for ``links = n`` and
``dof = F`` (``F >= 1``) is the set of graphs with

1. ``n`` vertices and ``j = (3(n - 1) - F) / 2`` edges (none when that is not a
   whole number);
2. ``G`` connected;
3. every link of degree at least 2 (no dangling link);
4. no rigid sub-chain: ``F(S) >= 1`` for every set ``S`` of at least two links.
   As ``F >= 1`` this holds for ``S = V`` too, so it is the same as asking it for
   proper subsets only.

Consequences, used for pruning and checked by the tests:

- ``F <= n - 3`` (condition 3 gives ``j >= n``); the ``n``-cycle is the only
  chain without a link of degree 3 or more, and it has ``F = n - 3``.
- For ``F = 1`` conditions 2 and 3 follow from 4 when ``n >= 3``: removing a
  link of degree ``d`` leaves ``F(V - v) = 1 + 2d - 3``, which must be ``>= 1``;
  and a cut link ``v`` splitting the others into ``A`` and ``B`` would give
  ``F(A + v) + F(B + v) = F - 1 = 0``. So a 1-DOF chain is 2-connected and the
  definition coincides with the classic one (OEIS A233288: 1, 2, 16, 230, 6856
  chains with 4, 6, 8, 10, 12 links).
- For ``F >= 2`` a cut link can occur (two four-bars sharing a link: 7 links,
  ``F = 2``), and such fractionated chains are part of the family.

Method
------
Generation goes through the contracted graph of the type-synthesis literature.
The non-binary links (degree >= 3) are the vertices of a multigraph ``C``; each
maximal path of binary links (an *ear*, possibly with no binary link at all, or
closing on the same link: a loop) is an edge of ``C`` weighted by its number
``k`` of binary links. ``C`` and the weights determine ``G`` and conversely, and
two chains are isomorphic exactly when their weighted contracted graphs are.

Condition 4 reduces to the contracted graph. A violating set ``S`` can be
shrunk, link by link, to one where each link has at least two neighbours in
``S``; such a set is a set ``T`` of vertices of ``C`` together with whole ears
between them. An ear with ``k`` binary links changes ``F(S)`` by ``k - 2``, so
the worst choice takes the ears with ``k <= 1`` and condition 4 reads, with
``W(T)`` the sum of ``max(0, 2 - k)`` over the ears joining two distinct
vertices of ``T``:

- every loop has ``k >= 3`` (``k = 2`` is a triangle), and
- ``W(T) <= 3|T| - 4`` for every ``T`` with ``|T| >= 2``.

For ``T = V(C)`` this is the same as: the ears have at most ``F - 1`` binary
links beyond two each (summed over the ears), so a 1-DOF chain has at most two
binary links in series; for a pair ``T = {a, b}`` it bounds the parallel ears.

The enumeration runs over the link assortments (how many links of each degree:
partitions of ``n - 3 - F``), then over the contracted multigraphs of each
assortment (edges placed vertex by vertex, interchangeable vertices taken in
order only; the results are deduplicated through :func:`~catalog.isomorphism.graph_key`
buckets confirmed with :func:`~catalog.isomorphism.match`), then over the
distributions of the binary links onto the ears. The distributions of one
contracted graph are generated as arrays, filtered by the conditions above,
and only the lexicographically least of each orbit under the graph's
automorphisms is kept. The resulting chains are deduplicated once more through
``graph_key`` buckets confirmed with ``match``, which is the proof that no two
representatives returned are isomorphic.

Measured on one core for ``dof = 1``: 8 links (16 chains) in about 0.01 s, 10
links (230) in about 0.08 s, 12 links (6856) in about 2 s, 14 links (318162) in
about two minutes. Most of the time goes into building and keying the chains.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import networkx as nx
import numpy as np
import numpy.typing as npt
from networkx.algorithms import isomorphism as nxiso

from catalog.errors import (
    LimitExceededError,
    Problem,
    check_deadline,
    deadline_after,
)
from catalog.isomorphism import graph_key, match

#: the largest number of links :func:`enumerate_chains` accepts
MAX_LINKS = 14
#: the ``label`` of every link (node) of a returned chain
LINK_LABEL = "link"
#: the ``label`` of every joint (edge) of a returned chain
JOINT_LABEL = "R"

IntArray = npt.NDArray[np.int64]

# rows of candidate distributions processed at once by the subset check
_CHUNK_CELLS = 1 << 22


class _Clock:
    """A deadline on ``time.perf_counter()``; ``None`` means no limit."""

    def __init__(self, time_budget: float | None) -> None:
        self.deadline = deadline_after(time_budget)

    def check(self) -> None:
        """Raise :class:`TimeBudgetExceededError` once the deadline has passed."""
        check_deadline(self.deadline, "the chain enumeration")


def joint_count(links: int, dof: int) -> int | None:
    """The number of joints ``j`` with ``3(links - 1) - 2j = dof``, or None when there is none."""
    twice = 3 * (links - 1) - dof
    if twice < 0 or twice % 2:
        return None
    return twice // 2


def mobility(graph: nx.Graph) -> int:
    """The planar mobility ``3(n - 1) - 2j`` of a chain graph."""
    return 3 * (int(graph.number_of_nodes()) - 1) - 2 * int(graph.number_of_edges())


def degree_counts(graph: nx.Graph) -> dict[int, int]:
    """How many links of each degree a chain has (its link assortment), by degree."""
    counts: dict[int, int] = {}
    for _, d in graph.degree():
        counts[int(d)] = counts.get(int(d), 0) + 1
    return dict(sorted(counts.items()))


# --------------------------------------------------------------------------- assortments


def _partitions(total: int, largest: int) -> Iterator[tuple[int, ...]]:
    """Partitions of ``total`` into parts of at most ``largest``, parts non-increasing."""
    if total == 0:
        yield ()
        return
    for part in range(min(total, largest), 0, -1):
        for rest in _partitions(total - part, part):
            yield (part, *rest)


def _assortments(links: int, dof: int) -> Iterator[tuple[int, ...]]:
    """Degrees (non-increasing) of the non-binary links of the chains of the family.

    The degrees exceed 2 by a total of ``2j - 2n = n - 3 - F``.
    """
    extra = links - 3 - dof
    if extra < 0:
        return
    for parts in _partitions(extra, extra):
        if len(parts) <= links:
            yield tuple(p + 2 for p in parts)


# --------------------------------------------------------------------------- contracted graphs


@dataclass(frozen=True)
class _Skeleton:
    """A contracted graph: vertex degrees, loops per vertex, multiplicity per vertex pair."""

    degrees: tuple[int, ...]
    loops: tuple[int, ...]
    pairs: tuple[tuple[int, int], ...]
    multiplicity: tuple[int, ...]

    def graph(self) -> nx.Graph:
        """The labelled simple graph of the multigraph (loops and multiplicities as labels)."""
        g = nx.Graph()
        for v, (d, loops) in enumerate(zip(self.degrees, self.loops, strict=True)):
            g.add_node(v, label=f"d{d}l{loops}")
        for (a, b), m in zip(self.pairs, self.multiplicity, strict=True):
            g.add_edge(a, b, label=f"m{m}")
        return g


def _connected(size: int, pairs: Sequence[tuple[int, int]]) -> bool:
    parent = list(range(size))

    def find(x: int) -> int:
        while parent[x] != x:
            parent[x] = parent[parent[x]]
            x = parent[x]
        return x

    for a, b in pairs:
        parent[find(a)] = find(b)
    return len({find(v) for v in range(size)}) == 1


def _skeleton_candidates(
    degrees: tuple[int, ...], binaries: int, excess_cap: int, clock: _Clock
) -> Iterator[_Skeleton]:
    """Connected loop multigraphs with these degrees that could carry ``binaries`` binary links.

    Vertex ``v`` is saturated with loops and edges to later vertices; later vertices
    that are still interchangeable (same degree, same edges so far) receive
    non-increasing multiplicities. A pair of multiplicity ``m`` needs at least
    ``2(m - 1)`` binary links, a loop 3 and one unit of excess.
    """
    size = len(degrees)
    remaining = list(degrees)
    loops = [0] * size
    mult: dict[tuple[int, int], int] = {}
    steps = 0

    def state(u: int, v: int) -> tuple[int, ...]:
        return (degrees[u], *(mult.get((w, u), 0) for w in range(v)))

    def spread(
        v: int,
        later: list[int],
        index: int,
        left: int,
        need: int,
        cap_prev: dict[tuple[int, ...], int],
    ) -> Iterator[int]:
        # distribute ``left`` edge ends of v over later[index:]; yields the binaries needed
        if left == 0:
            yield need
            return
        if index == len(later):
            return
        capacity = sum(remaining[u] for u in later[index:])
        if capacity < left:
            return
        u = later[index]
        key = state(u, v)
        top = min(remaining[u], left, cap_prev.get(key, left))
        for m in range(top, -1, -1):
            extra = 2 * (m - 1) if m > 0 else 0
            if need + extra > binaries:
                continue
            if m:
                mult[(v, u)] = m
                remaining[u] -= m
            previous = cap_prev.get(key)
            cap_prev[key] = m
            yield from spread(v, later, index + 1, left - m, need + extra, cap_prev)
            if previous is None:
                del cap_prev[key]
            else:
                cap_prev[key] = previous
            if m:
                remaining[u] += m
                del mult[(v, u)]

    def place(v: int, need: int, loop_units: int) -> Iterator[_Skeleton]:
        nonlocal steps
        steps += 1
        if steps % 256 == 0:
            clock.check()
        if v == size:
            pairs = tuple(sorted(mult))
            if _connected(size, pairs):
                yield _Skeleton(degrees, tuple(loops), pairs, tuple(mult[p] for p in pairs))
            return
        r = remaining[v]
        later = [u for u in range(v + 1, size) if remaining[u] > 0]
        for count in range(r // 2, -1, -1):
            if loop_units + count > excess_cap or need + 3 * count > binaries:
                continue
            if size > 1 and 2 * count == r and r == degrees[v]:
                continue  # a vertex with only loops is cut off from the others
            loops[v] = count
            remaining[v] = r - 2 * count
            for need2 in spread(v, later, 0, r - 2 * count, need + 3 * count, {}):
                remaining[v] = 0
                yield from place(v + 1, need2, loop_units + count)
                remaining[v] = r - 2 * count
            remaining[v] = r
            loops[v] = 0

    yield from place(0, 0, 0)


def _skeletons(
    degrees: tuple[int, ...], binaries: int, excess_cap: int, clock: _Clock
) -> list[_Skeleton]:
    """The contracted multigraphs of an assortment, one per isomorphism class."""
    buckets: dict[str, list[nx.Graph]] = {}
    found: list[_Skeleton] = []
    for skeleton in _skeleton_candidates(degrees, binaries, excess_cap, clock):
        g = skeleton.graph()
        bucket = buckets.setdefault(graph_key(g), [])
        if any(match(g, h, deadline=clock.deadline) is not None for h in bucket):
            continue
        bucket.append(g)
        found.append(skeleton)
    return found


def _label_equal(a: dict[str, Any], b: dict[str, Any]) -> bool:
    return bool(a.get("label") == b.get("label"))


def _automorphisms(skeleton: _Skeleton, clock: _Clock) -> list[dict[int, int]]:
    """The label-preserving automorphisms of a contracted graph (identity included)."""
    g = skeleton.graph()
    matcher = nxiso.GraphMatcher(g, g, node_match=_label_equal, edge_match=_label_equal)
    found: list[dict[int, int]] = []
    for mapping in matcher.isomorphisms_iter():
        found.append({int(a): int(b) for a, b in mapping.items()})
        if len(found) % 64 == 0:
            clock.check()
    return found


# --------------------------------------------------------------------------- distributions


@dataclass(frozen=True)
class _Options:
    """The admissible multisets of ear lengths for one position (a pair or a vertex's loops)."""

    values: tuple[tuple[int, ...], ...]
    sums: IntArray
    weights: IntArray
    excess: IntArray


@lru_cache(maxsize=256)
def _options(kind: str, count: int, binaries: int, excess_cap: int) -> _Options:
    """Non-decreasing tuples of ``count`` ear lengths for a pair or for the loops of a vertex.

    A pair takes at most one direct joint (``k = 0``) and weight
    ``sum(max(0, 2 - k)) <= 2``; a loop has ``k >= 3``.
    """
    low = 3 if kind == "loop" else 0
    values: list[tuple[int, ...]] = []
    for ks in itertools.combinations_with_replacement(range(low, binaries + 1), count):
        if sum(ks) > binaries:
            continue
        excess = sum(max(0, k - 2) for k in ks)
        if excess > excess_cap:
            continue
        if kind == "pair" and (ks.count(0) > 1 or sum(max(0, 2 - k) for k in ks) > 2):
            continue
        values.append(ks)
    return _Options(
        tuple(values),
        np.array([sum(ks) for ks in values], dtype=np.int64),
        np.array([sum(max(0, 2 - k) for k in ks) for ks in values], dtype=np.int64),
        np.array([sum(max(0, k - 2) for k in ks) for ks in values], dtype=np.int64),
    )


def _distributions(
    skeleton: _Skeleton, binaries: int, excess_cap: int, clock: _Clock
) -> Iterator[list[tuple[int, ...]]]:
    """Admissible ear lengths per position, one per orbit of the automorphisms.

    Positions are the vertex pairs (in order), then the vertices with loops.
    """
    size = len(skeleton.degrees)
    loop_vertices = [v for v, c in enumerate(skeleton.loops) if c]
    options = [_options("pair", m, binaries, excess_cap) for m in skeleton.multiplicity] + [
        _options("loop", skeleton.loops[v], binaries, excess_cap) for v in loop_vertices
    ]
    if any(not len(o.values) for o in options):
        return
    minimum = [int(o.sums.min()) for o in options]
    min_rest = [sum(minimum[i:]) for i in range(len(options) + 1)]

    codes: IntArray = np.zeros((1, 0), dtype=np.int64)
    sums: IntArray = np.zeros(1, dtype=np.int64)
    excess: IntArray = np.zeros(1, dtype=np.int64)
    for i, opt in enumerate(options):
        clock.check()
        count = len(opt.values)
        s = (sums[:, None] + opt.sums[None, :]).ravel()
        x = (excess[:, None] + opt.excess[None, :]).ravel()
        keep = (s + min_rest[i + 1] <= binaries) & (x <= excess_cap)
        rows = np.repeat(np.arange(len(codes)), count)[keep]
        cols = np.tile(np.arange(count), len(codes))[keep]
        codes = np.concatenate([codes[rows], cols[:, None]], axis=1)
        sums, excess = s[keep], x[keep]
        if not len(codes):
            return
    codes = codes[sums == binaries]
    if not len(codes):
        return

    keep_rows = np.ones(len(codes), dtype=bool)
    # no rigid sub-chain: W(T) <= 3|T| - 4 for every vertex set T with |T| >= 2
    if skeleton.pairs:
        masks = np.arange(1 << size, dtype=np.int64)
        popcount = np.zeros(1 << size, dtype=np.int64)
        for v in range(size):
            popcount += (masks >> v) & 1
        bound = np.where(popcount >= 2, 3 * popcount - 4, 1 << 30)
        inside = np.stack(
            [((masks >> a) & 1) & ((masks >> b) & 1) for a, b in skeleton.pairs]
        ).astype(np.int64)
        weight_of = [options[p].weights for p in range(len(skeleton.pairs))]
        step = max(1, _CHUNK_CELLS // (1 << size))
        for start in range(0, len(codes), step):
            clock.check()
            block = codes[start : start + step]
            weights = np.stack(
                [weight_of[p][block[:, p]] for p in range(len(skeleton.pairs))], axis=1
            )
            keep_rows[start : start + step] = ((weights @ inside) <= bound).all(axis=1)

    # one distribution per orbit: the lexicographically least
    position = {pair: p for p, pair in enumerate(skeleton.pairs)}
    offset = len(skeleton.pairs)
    loop_position = {v: offset + i for i, v in enumerate(loop_vertices)}
    rows_index = np.arange(len(codes))
    for sigma in _automorphisms(skeleton, clock):
        inverse = np.empty(codes.shape[1], dtype=np.int64)
        for (a, b), p in position.items():
            image = (min(sigma[a], sigma[b]), max(sigma[a], sigma[b]))
            inverse[position[image]] = p
        for v, p in loop_position.items():
            inverse[loop_position[sigma[v]]] = p
        if np.array_equal(inverse, np.arange(codes.shape[1])):
            continue
        clock.check()
        diff = codes[:, inverse] - codes
        nonzero = diff != 0
        first = nonzero.argmax(axis=1)
        smaller = nonzero.any(axis=1) & (diff[rows_index, first] < 0)
        keep_rows &= ~smaller

    for row in codes[keep_rows]:
        yield [options[p].values[int(c)] for p, c in enumerate(row)]


# --------------------------------------------------------------------------- chains


def _chain_graph(links: int, skeleton: _Skeleton, lengths: Sequence[tuple[int, ...]]) -> nx.Graph:
    """The chain of a contracted graph with ear lengths (binary links numbered after the others)."""
    g = nx.Graph()
    g.add_nodes_from(range(links), label=LINK_LABEL)
    fresh = len(skeleton.degrees)
    ends = list(skeleton.pairs) + [(v, v) for v, c in enumerate(skeleton.loops) if c]
    for (a, b), ks in zip(ends, lengths, strict=True):
        for k in ks:
            path = [a, *range(fresh, fresh + k), b]
            fresh += k
            for x, y in itertools.pairwise(path):
                g.add_edge(x, y, label=JOINT_LABEL)
    assert fresh == links, "the ear lengths must account for every binary link"
    return g


def _cycle(links: int) -> nx.Graph:
    g = nx.cycle_graph(links)
    nx.set_node_attributes(g, LINK_LABEL, "label")
    nx.set_edge_attributes(g, JOINT_LABEL, "label")
    return g


def _check_arguments(links: int, dof: int) -> None:
    problems: list[Problem] = []
    if not 1 <= links <= MAX_LINKS:
        problems.append(Problem("links", f"must be between 1 and {MAX_LINKS}, got {links}"))
    if dof < 1:
        problems.append(Problem("dof", f"must be at least 1, got {dof}"))
    if problems:
        listed = "; ".join(str(p) for p in problems)
        raise LimitExceededError(f"unsupported chain enumeration: {listed}", problems)


def enumerate_chains(
    links: int, dof: int = 1, *, time_budget: float | None = None
) -> list[nx.Graph]:
    """One chain per isomorphism class of the family of ``links`` links and mobility ``dof``.

    The family is defined in the module documentation. Each chain is an
    ``nx.Graph`` on the nodes ``0 .. links - 1`` (the links of degree 3 or more
    first, by non-increasing degree) whose nodes carry ``label="link"`` and edges
    ``label="R"``, so that :func:`~catalog.isomorphism.graph_key` applies. A
    number of links and mobility that admit no chain (wrong parity, ``dof >
    links - 3``) give an empty list.

    Raises :class:`~catalog.errors.LimitExceededError` when ``links`` is not in
    ``1 .. MAX_LINKS`` or ``dof < 1``, and
    :class:`~catalog.errors.TimeBudgetExceededError` once ``time_budget``
    seconds have passed.
    """
    _check_arguments(links, dof)
    clock = _Clock(time_budget)
    clock.check()
    if joint_count(links, dof) is None:
        return []
    candidates: list[nx.Graph] = []
    for degrees in _assortments(links, dof):
        if not degrees:
            candidates.append(_cycle(links))
            continue
        binaries = links - len(degrees)
        # the ears' binary links beyond two each: at most F - 1 (F for a single vertex)
        excess_cap = dof - 1 if len(degrees) > 1 else dof
        for skeleton in _skeletons(degrees, binaries, excess_cap, clock):
            for lengths in _distributions(skeleton, binaries, excess_cap, clock):
                if len(candidates) % 256 == 0:
                    clock.check()
                candidates.append(_chain_graph(links, skeleton, lengths))
    return _representatives(candidates, clock)


def _representatives(graphs: Sequence[nx.Graph], clock: _Clock) -> list[nx.Graph]:
    """The first graph of each isomorphism class: ``graph_key`` buckets confirmed by ``match``."""
    buckets: dict[str, list[nx.Graph]] = {}
    found: list[nx.Graph] = []
    for k, g in enumerate(graphs):
        if k % 128 == 0:
            clock.check()
        bucket = buckets.setdefault(graph_key(g), [])
        if any(match(g, h, deadline=clock.deadline) is not None for h in bucket):
            continue
        bucket.append(g)
        found.append(g)
    return found


def count_chains(links: int, dof: int = 1, time_budget: float | None = None) -> int:
    """The number of isomorphism classes of chains (see :func:`enumerate_chains`)."""
    return len(enumerate_chains(links, dof, time_budget=time_budget))
