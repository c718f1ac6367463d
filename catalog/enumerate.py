"""Planar simple-jointed kinematic chains, one per isomorphism class, streamed.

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
The non-binary links (degree >= 3) are the vertices of a multigraph ``C``, the
*skeleton*; each maximal path of binary links (an *ear*, possibly with no
binary link at all, or closing on the same link: a loop) is an edge of ``C``
weighted by its number ``k`` of binary links. A *distribution* gives each vertex
pair of ``C`` the multiset of the lengths of its ears, and each vertex the
multiset of the lengths of its loops.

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
partitions of ``n - 3 - F``), then over the skeletons of each assortment, then
over the distributions of the binary links onto the ears of each skeleton.

Why each class comes out exactly once (no chain is compared with another):

1. *A chain determines its skeleton and distribution up to the skeleton's
   automorphisms.* Contracting the ears of ``G`` gives ``C`` and the
   distribution; an isomorphism ``phi: G1 -> G2`` of two chains keeps degrees,
   so it maps the non-binary links onto the non-binary links and each ear onto
   an ear of the same length with the images of its ends: it induces an
   isomorphism of the skeletons, so chains on non-isomorphic skeletons are not
   isomorphic. If ``G1`` and ``G2`` are built on one labelled skeleton ``C``,
   the restriction ``sigma`` of ``phi`` to ``V(C)`` keeps each vertex's degree,
   its number of loops and the number of ears of each pair (both chains have
   ``C``'s), so ``sigma`` is an automorphism of ``C`` and carries the
   distribution of ``G1`` onto that of ``G2``. Conversely every automorphism of
   ``C`` lifts to an isomorphism of the chains (each ear onto an ear of its
   length). So the isomorphism classes of chains are the pairs (isomorphism
   class of skeletons, orbit of distributions under the skeleton's automorphism
   group).
2. *Skeletons, one per class* (:func:`_skeletons`). The candidates
   (:func:`_skeleton_candidates`) contain every class at least once: a vertex
   is saturated with loops and edges to later vertices, and later vertices that
   are interchangeable so far (same degree, same multiplicities to every vertex
   already saturated, nothing placed among them yet) receive non-increasing
   multiplicities. Any multigraph of the class, labelled with the degrees in the
   assortment's order, can be brought to that order by transpositions of
   interchangeable vertices, vertex by vertex: such a transposition keeps the
   degrees and changes nothing already placed. The pruning (a pair of
   multiplicity ``m`` needs ``2(m - 1)`` binary links, a loop 3 of them and one
   unit of excess) totals quantities that do not depend on the labelling. The
   candidates can hold one class several times; they are deduplicated by their
   exact canonical keys (:func:`catalog.canonical.canonical_form` of the loop
   multigraph as a labelled simple graph: vertices by degree and loops, pairs by
   multiplicity), the first of each class kept. The set of keys is held for one
   assortment at a time: it grows with the number of skeletons (1 434 at 14
   links, ``F = 1``), not with the number of chains.
3. *Distributions, one per orbit* (:func:`_distributions`). A distribution is a
   row of option indices, one per position (the vertex pairs in order, then the
   vertices with loops); an automorphism ``sigma`` of the skeleton permutes the
   positions, and positions in one orbit have the same option list (same
   multiplicity, same number of loops), so the row ``r`` and its image
   ``r o sigma^-1`` are comparable. Every automorphism of the skeleton is
   listed (:func:`_automorphisms`: an exhaustive search over the bijections that
   keep the colour-refinement colours, checked pair by pair), and a row is
   kept if and only if no image is lexicographically smaller: exactly the least
   row of each orbit. The admissibility tests (ear count and sum, excess,
   ``W(T)``) hold for whole orbits, so the least row of an admissible orbit is
   admissible and kept, and every other row of the orbit is dropped.

Together: distinct items are non-isomorphic, and every class is produced.
Nothing is held across skeletons but the set of skeleton keys, so the chains
stream in constant memory. The tests check each step at small sizes (the
skeletons pairwise non-isomorphic and their automorphism groups whole, by VF2;
the distributions kept the least of each admissible orbit, computed row by row)
and the result (canonical keys of the items pairwise distinct, VF2++ on every
pair of one assortment, counts against a brute force and the published ones).

Measured on one core (bench/enumerate.py, x86_64), ``dof = 1``: 12 links (6 856
chains) counted in 0.2 s and listed as graphs in 0.3 s; 14 links (318 162)
counted in about 3 s and listed in 10 to 12 s; 16 links (19 819 281) counted in
2.6 min and listed in 11.5 min. The peak resident set stays under 60 MB at every
size, 5 to 10 MB above that of the imports.
"""

from __future__ import annotations

import itertools
import time
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import networkx as nx
import numpy as np
import numpy.typing as npt

from catalog.canonical import canonical_form
from catalog.errors import (
    LimitExceededError,
    Problem,
    check_deadline,
    deadline_after,
)
from catalog.parallel import Executor

#: the largest number of links :func:`enumerate_chains` accepts. 16 links with
#: ``dof = 1`` are a background job: 19 819 281 chains, about 2.6 minutes to count,
#: 11.5 to list as graphs, in under 60 MB.
MAX_LINKS = 16
#: the ``label`` of every link (node) of a returned chain
LINK_LABEL = "link"
#: the ``label`` of every joint (edge) of a returned chain
JOINT_LABEL = "R"

IntArray = npt.NDArray[np.int64]
#: a chain as its joints: pairs ``(a, b)`` of links with ``a < b``, sorted
Edges = tuple[tuple[int, int], ...]

# cells (rows times options) of candidate distributions built at once
_CHUNK_CELLS = 1 << 16
# chains produced between two readings of the clock
_CLOCK_ITEMS = 256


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


def degree_counts(chain: nx.Graph | Iterable[tuple[int, int]]) -> dict[int, int]:
    """How many links of each degree a chain has (its link assortment), by degree.

    ``chain``: a graph, or its joints as pairs of links (every link of a chain has
    a joint).
    """
    degree: dict[int, int] = {}
    if isinstance(chain, nx.Graph):
        degree = {v: int(d) for v, d in chain.degree()}
    else:
        for a, b in chain:
            degree[a] = degree.get(a, 0) + 1
            degree[b] = degree.get(b, 0) + 1
    counts: dict[int, int] = {}
    for d in degree.values():
        counts[d] = counts.get(d, 0) + 1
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
) -> Iterator[_Skeleton]:
    """The contracted multigraphs of an assortment, one per isomorphism class.

    The first candidate of each class is kept, told by the exact canonical key of
    :meth:`_Skeleton.graph` (degrees and loops on the vertices, multiplicities on
    the pairs): equal keys exactly for isomorphic skeletons.
    """
    seen: set[str] = set()
    for skeleton in _skeleton_candidates(degrees, binaries, excess_cap, clock):
        key = canonical_form(
            skeleton.graph(), node_label="label", edge_label="label", deadline=clock.deadline
        ).key
        if key in seen:
            continue
        seen.add(key)
        yield skeleton


def _automorphisms(skeleton: _Skeleton, clock: _Clock) -> list[tuple[int, ...]]:
    """Every automorphism of a contracted graph (identity included), as ``sigma[v]``.

    An automorphism keeps each vertex's degree and loops and each pair's
    multiplicity. The vertices are first coloured by colour refinement (degree
    and loops, then the multiset of (multiplicity, colour) of the neighbours,
    until stable), which every automorphism keeps; the search then tries, vertex
    by vertex, every image of the same colour that keeps the multiplicities to
    the vertices already mapped. It is exhaustive over the colour-keeping
    bijections, so it lists the whole group.
    """
    size = len(skeleton.degrees)
    adjacency = [[0] * size for _ in range(size)]
    for (a, b), m in zip(skeleton.pairs, skeleton.multiplicity, strict=True):
        adjacency[a][b] = adjacency[b][a] = m
    colour = _ranks([(d, c) for d, c in zip(skeleton.degrees, skeleton.loops, strict=True)])
    while True:
        signature = [
            (
                colour[v],
                tuple(sorted((adjacency[v][w], colour[w]) for w in range(size) if adjacency[v][w])),
            )
            for v in range(size)
        ]
        refined = _ranks(signature)
        if max(refined) == max(colour):
            break
        colour = refined
    members: dict[int, list[int]] = {}
    for v, c in enumerate(colour):
        members.setdefault(c, []).append(v)
    # map the vertices in breadth-first order, so that each has a mapped neighbour
    order: list[int] = []
    placed = [False] * size
    for root in range(size):
        if placed[root]:
            continue
        placed[root] = True
        queue = [root]
        while queue:
            v = queue.pop(0)
            order.append(v)
            for w in range(size):
                if adjacency[v][w] and not placed[w]:
                    placed[w] = True
                    queue.append(w)
    sigma = [-1] * size
    used = [False] * size
    found: list[tuple[int, ...]] = []
    steps = 0

    def extend(i: int) -> None:
        nonlocal steps
        steps += 1
        if steps % 1024 == 0:
            clock.check()
        if i == size:
            found.append(tuple(sigma))
            return
        v = order[i]
        row = adjacency[v]
        for w in members[colour[v]]:
            if used[w]:
                continue
            image = adjacency[w]
            if all(row[u] == image[sigma[u]] for u in order[:i]):
                sigma[v], used[w] = w, True
                extend(i + 1)
                sigma[v], used[w] = -1, False

    extend(0)
    return found


def _ranks(values: Sequence[Any]) -> list[int]:
    """Each value's rank among the distinct values (values sortable among themselves)."""
    table = {value: rank for rank, value in enumerate(sorted(set(values)))}
    return [table[value] for value in values]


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


def _ends(skeleton: _Skeleton) -> list[tuple[int, int]]:
    """The positions of a distribution: the vertex pairs (in order), then ``(v, v)`` for
    each vertex with loops."""
    return list(skeleton.pairs) + [(v, v) for v, c in enumerate(skeleton.loops) if c]


def _position_options(skeleton: _Skeleton, binaries: int, excess_cap: int) -> list[_Options]:
    """The options of each position of :func:`_ends`."""
    return [_options("pair", m, binaries, excess_cap) for m in skeleton.multiplicity] + [
        _options("loop", c, binaries, excess_cap) for c in skeleton.loops if c
    ]


class _LeastInOrbit:
    """Whether a row is the lexicographically least of its orbit under the
    automorphisms of the skeleton (each acting on the positions)."""

    def __init__(self, skeleton: _Skeleton, clock: _Clock) -> None:
        ends = _ends(skeleton)
        position = {end: p for p, end in enumerate(ends)}
        identity = np.arange(len(ends))
        self.inverses: list[IntArray] = []
        for sigma in _automorphisms(skeleton, clock):
            inverse = np.empty(len(ends), dtype=np.int64)
            for (a, b), p in position.items():
                inverse[position[(min(sigma[a], sigma[b]), max(sigma[a], sigma[b]))]] = p
            if not np.array_equal(inverse, identity):
                self.inverses.append(inverse)

    def __call__(self, codes: IntArray) -> npt.NDArray[np.bool_]:
        """``codes``: (rows, positions) option indices; True where no image is smaller."""
        keep = np.ones(len(codes), dtype=bool)
        rows = np.arange(len(codes))
        for inverse in self.inverses:
            diff = codes[:, inverse] - codes  # the image of each row, minus the row
            first = (diff != 0).argmax(axis=1)
            keep &= diff[rows, first] >= 0
        return keep


class _NoRigidSubchain:
    """``W(T) <= 3|T| - 4`` for every vertex set ``T`` of at least two vertices.

    Only the sets whose largest possible ``W`` (each pair at its heaviest option)
    exceeds the bound are tested.
    """

    def __init__(self, skeleton: _Skeleton, options: Sequence[_Options]) -> None:
        size, pairs = len(skeleton.degrees), skeleton.pairs
        self.pairs = len(pairs)
        self.inside: IntArray | None = None
        if not pairs:
            return
        masks = np.arange(1 << size, dtype=np.int64)
        popcount = np.zeros(1 << size, dtype=np.int64)
        for v in range(size):
            popcount += (masks >> v) & 1
        inside = np.stack([((masks >> a) & (masks >> b)) & 1 for a, b in pairs])
        heaviest = np.array([int(options[p].weights.max()) for p in range(len(pairs))])
        bound = 3 * popcount - 4
        tested = (popcount >= 2) & (heaviest @ inside > bound)
        if not tested.any():
            return
        # integer products: no BLAS call (its threads cost more than they give here)
        self.inside = inside[:, tested]
        self.bound = bound[tested]
        self.offsets = np.cumsum([0] + [len(options[p].values) for p in range(len(pairs) - 1)])
        self.weights = np.concatenate([options[p].weights for p in range(len(pairs))])

    def __call__(self, codes: IntArray) -> npt.NDArray[np.bool_]:
        """``codes``: (rows, positions) option indices; True where no set is rigid."""
        if self.inside is None:
            return np.ones(len(codes), dtype=bool)
        weights = self.weights[codes[:, : self.pairs] + self.offsets]
        return np.asarray(((weights @ self.inside) <= self.bound).all(axis=1))


def _candidate_rows(
    options: Sequence[_Options], binaries: int, excess_cap: int, clock: _Clock
) -> Iterator[IntArray]:
    """Blocks of rows of option indices whose ear lengths sum to ``binaries`` within the
    excess cap, in lexicographic order; each block holds at most about ``_CHUNK_CELLS``
    cells, so that the memory does not grow with the number of rows."""
    count = len(options)
    minimum = [int(o.sums.min()) for o in options]
    maximum = [int(o.sums.max()) for o in options]
    min_rest = [sum(minimum[i:]) for i in range(count + 1)]
    max_rest = [sum(maximum[i:]) for i in range(count + 1)]
    if not min_rest[0] <= binaries <= max_rest[0]:
        return

    def extend(codes: IntArray, sums: IntArray, excess: IntArray, i: int) -> Iterator[IntArray]:
        if i == count:
            yield codes  # the bounds make every sum equal to ``binaries``
            return
        opt = options[i]
        width = len(opt.values)
        step = max(1, _CHUNK_CELLS // (width * (i + 1)))
        for start in range(0, len(codes), step):
            clock.check()
            block = codes[start : start + step]
            s = (sums[start : start + step, None] + opt.sums[None, :]).ravel()
            x = (excess[start : start + step, None] + opt.excess[None, :]).ravel()
            keep = (s + min_rest[i + 1] <= binaries) & (s + max_rest[i + 1] >= binaries)
            keep &= x <= excess_cap
            if not keep.any():
                continue
            rows = np.repeat(np.arange(len(block)), width)[keep]
            cols = np.tile(np.arange(width), len(block))[keep]
            grown = np.concatenate([block[rows], cols[:, None]], axis=1)
            yield from extend(grown, s[keep], x[keep], i + 1)

    empty = np.zeros(1, dtype=np.int64)
    yield from extend(np.zeros((1, 0), dtype=np.int64), empty, empty, 0)


def _distributions(
    skeleton: _Skeleton,
    options: Sequence[_Options],
    binaries: int,
    excess_cap: int,
    clock: _Clock,
) -> Iterator[IntArray]:
    """Blocks of admissible distributions of a skeleton, one per orbit of its
    automorphisms (the lexicographically least), as rows of option indices per
    position of :func:`_ends`."""
    if any(not len(o.values) for o in options):
        return
    least: _LeastInOrbit | None = None
    rigid: _NoRigidSubchain | None = None
    for codes in _candidate_rows(options, binaries, excess_cap, clock):
        if least is None or rigid is None:
            least, rigid = _LeastInOrbit(skeleton, clock), _NoRigidSubchain(skeleton, options)
        codes = codes[least(codes)]
        codes = codes[rigid(codes)]
        if len(codes):
            yield codes


# --------------------------------------------------------------------------- chains


def _check_arguments(links: int, dof: int) -> None:
    problems: list[Problem] = []
    if not 1 <= links <= MAX_LINKS:
        problems.append(Problem("links", f"must be between 1 and {MAX_LINKS}, got {links}"))
    if dof < 1:
        problems.append(Problem("dof", f"must be at least 1, got {dof}"))
    if problems:
        listed = "; ".join(str(p) for p in problems)
        raise LimitExceededError(f"unsupported chain enumeration: {listed}", problems)


def _start(links: int, dof: int, time_budget: float | None) -> _Clock | None:
    """The clock of an enumeration after checking its arguments, or None when the
    numbers admit no chain."""
    _check_arguments(links, dof)
    clock = _Clock(time_budget)
    clock.check()
    if joint_count(links, dof) is None:
        return None
    return clock


def _blocks(
    links: int, dof: int, clock: _Clock
) -> Iterator[tuple[_Skeleton, list[_Options], IntArray]]:
    """The distributions of every skeleton of the family, block by block (the cycle,
    the chain without a skeleton, is not among them)."""
    for degrees in _assortments(links, dof):
        if degrees:
            yield from _assortment_blocks(links, dof, degrees, clock)


def _assortment_blocks(
    links: int, dof: int, degrees: tuple[int, ...], clock: _Clock
) -> Iterator[tuple[_Skeleton, list[_Options], IntArray]]:
    """The distributions of the skeletons of one assortment ``degrees`` (the
    degrees of the links of degree 3 or more)."""
    binaries = links - len(degrees)
    # the ears' binary links beyond two each: at most F - 1 (F for a single vertex)
    excess_cap = dof - 1 if len(degrees) > 1 else dof
    for skeleton in _skeletons(degrees, binaries, excess_cap, clock):
        clock.check()
        options = _position_options(skeleton, binaries, excess_cap)
        for codes in _distributions(skeleton, options, binaries, excess_cap, clock):
            yield skeleton, options, codes


def _has_cycle(links: int, dof: int) -> bool:
    """Whether the ``links``-cycle is in the family (it is when ``dof = links - 3``)."""
    return links >= 4 and dof == links - 3


def _edge_lists(links: int, dof: int, clock: _Clock) -> Iterator[Edges]:
    if _has_cycle(links, dof):
        yield tuple(sorted([*((i, i + 1) for i in range(links - 1)), (0, links - 1)]))
    produced = 0
    for skeleton, options, codes in _blocks(links, dof, clock):
        ends = _ends(skeleton)
        values = [o.values for o in options]
        first = len(skeleton.degrees)
        for row in codes.tolist():
            produced += 1
            if produced % _CLOCK_ITEMS == 0:
                clock.check()
            fresh = first
            edges: list[tuple[int, int]] = []
            for (a, b), choices, c in zip(ends, values, row, strict=True):
                for k in choices[c]:
                    if k == 0:
                        edges.append((a, b))
                        continue
                    last = fresh + k - 1
                    edges.append((a, fresh))
                    edges.extend((x, x + 1) for x in range(fresh, last))
                    edges.append((b, last))
                    fresh = last + 1
            assert fresh == links, "the ear lengths must account for every binary link"
            edges.sort()
            yield tuple(edges)


def enumerate_chain_edges(
    links: int, dof: int = 1, *, time_budget: float | None = None
) -> Iterator[Edges]:
    """The chains of :func:`enumerate_chains` as their joints, without building graphs.

    Each item is the tuple of the chain's joints ``(a, b)``, ``a < b``, sorted,
    on the links ``0 .. links - 1`` (the links of degree 3 or more first, by
    non-increasing degree). The arguments are checked, and the clock started, at
    the call; the items are produced one at a time, in constant memory.
    """
    clock = _start(links, dof, time_budget)
    if clock is None:
        return iter(())
    return _edge_lists(links, dof, clock)


def enumerate_chains(
    links: int, dof: int = 1, *, time_budget: float | None = None
) -> Iterator[nx.Graph]:
    """One chain per isomorphism class of the family of ``links`` links and mobility
    ``dof``, streamed: an iterator that builds each chain when it is asked for it.

    The family is defined in the module documentation; no two chains produced are
    isomorphic, by construction (no chain is compared with another). Each chain
    is an ``nx.Graph`` on the nodes ``0 .. links - 1`` (the links of degree 3 or
    more first, by non-increasing degree) whose nodes carry ``label="link"`` and
    edges ``label="R"``, so that :func:`~catalog.isomorphism.graph_key` applies.
    A number of links and mobility that admit no chain (wrong parity, ``dof >
    links - 3``) give an empty iterator.

    Raises, at the call, :class:`~catalog.errors.LimitExceededError` when
    ``links`` is not in ``1 .. MAX_LINKS`` or ``dof < 1``, and
    :class:`~catalog.errors.TimeBudgetExceededError`, during the iteration, once
    ``time_budget`` seconds have passed since the call (the time the caller
    spends on the items counts).
    """
    edge_lists = enumerate_chain_edges(links, dof, time_budget=time_budget)
    return (_graph(links, edges) for edges in edge_lists)


def _graph(links: int, edges: Edges) -> nx.Graph:
    g = nx.Graph()
    g.add_nodes_from(range(links), label=LINK_LABEL)
    g.add_edges_from(edges, label=JOINT_LABEL)
    return g


def count_chains(
    links: int,
    dof: int = 1,
    time_budget: float | None = None,
    *,
    executor: Executor | None = None,
) -> int:
    """The number of isomorphism classes of chains (see :func:`enumerate_chains`),
    counted without building them: the distributions are counted block by block.

    With ``executor`` (:mod:`catalog.parallel`: the machine's process pool or a Dask
    cluster) each link assortment is counted by a worker of its own, within what
    is left of ``time_budget`` when it is handed out."""
    clock = _start(links, dof, time_budget)
    if clock is None:
        return 0
    total = 1 if _has_cycle(links, dof) else 0
    if executor is None:
        for _, _, codes in _blocks(links, dof, clock):
            total += len(codes)
        return total
    assortments = [degrees for degrees in _assortments(links, dof) if degrees]
    deadline = clock.deadline
    left = None if deadline is None else max(deadline - time.perf_counter(), 0.0)
    tasks = [(links, dof, degrees, left) for degrees in assortments]
    return total + sum(executor.map(_count_assortment, tasks))


def _count_assortment(task: tuple[int, int, tuple[int, ...], float | None]) -> int:
    """The chains of one assortment, counted (a worker's task of :func:`count_chains`)."""
    links, dof, degrees, time_budget = task
    clock = _Clock(time_budget)
    return sum(len(codes) for _, _, codes in _assortment_blocks(links, dof, degrees, clock))
