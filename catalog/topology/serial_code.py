"""The serial topology code (n, x0, x1, x2, x3, x4) of paper section 3.

For a serial chain of n revolute (R) and prismatic (P) joints, numbered 1..n
from the base:

- ``x0``: bit i-1 is 1 when joint i is R;
- ``x1``: bit i-2 is 1 when axis i intersects axis i-1 (i = 2..n);
- ``x2``: two bits per joint i = 2..n at bits 2(i-2), 2(i-2)+1: the orientation
  of axis i against axis i-1, ``00`` parallel, ``01`` perpendicular, ``10``
  general (``11`` is not a code);
- ``x3``: the joints whose axes are concurrent (one supplementary set);
- ``x4``: the joints whose axes are parallel (one supplementary set), a set that
  the adjacent relations do not already imply.

x1 and x2 together give the six situations of Fig. 6 per adjacent pair. For a
pair with a P joint only the orientation means something (the intersection bit
must be 0), and two consecutive parallel P joints are no chain of interest.
A chain with more supplementary sets than x3 and x4 hold is encoded with
``partial = True``. See docs/SERIAL_CODE.md for the counts.
"""

from __future__ import annotations

import itertools
import time
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from catalog.errors import CodeError, LimitExceededError, Problem, TimeBudgetExceededError
from catalog.geometry import Relation
from catalog.model import Design, JointType, parse_design
from catalog.topology.constraints import Annotations, annotate
from catalog.topology.graph import serial_chain

ORIENTATIONS = ("parallel", "perpendicular", "general")

#: (intersect bit, orientation) -> Fig. 6 situation
SITUATION = {(int(r.intersects), ORIENTATIONS.index(r.orientation)): r.value for r in Relation}
BITS_OF = {v: k for k, v in SITUATION.items()}

MAX_CODE_JOINTS = 30


@dataclass(frozen=True)
class SerialCode:
    """A serial topology code; joints are numbered from 1 at the base."""

    n: int
    x0: int
    x1: int
    x2: int
    x3: int = 0
    x4: int = 0
    partial: bool = False

    def as_dict(self) -> dict[str, Any]:
        return {
            "n": self.n,
            "x0": self.x0,
            "x1": self.x1,
            "x2": self.x2,
            "x3": self.x3,
            "x4": self.x4,
            "partial": self.partial,
        }

    def is_revolute(self, i: int) -> bool:
        """Joint i (1-based) is R."""
        return bool(self.x0 >> (i - 1) & 1)

    def types(self) -> str:
        return "".join("R" if self.is_revolute(i) else "P" for i in range(1, self.n + 1))

    @property
    def prismatic(self) -> int:
        """How many of the joints are P."""
        return self.n - bin(self.x0 & ((1 << self.n) - 1)).count("1")

    def intersects(self, i: int) -> bool:
        """Axis i (2..n) intersects axis i-1."""
        return bool(self.x1 >> (i - 2) & 1)

    def orientation_bits(self, i: int) -> int:
        return self.x2 >> (2 * (i - 2)) & 3

    def orientation(self, i: int) -> str:
        return ORIENTATIONS[self.orientation_bits(i)]

    def situation(self, i: int) -> str:
        """The Fig. 6 situation of the pair (i-1, i)."""
        return SITUATION[(int(self.intersects(i)), self.orientation_bits(i))]

    def concurrent(self) -> list[int]:
        return [i for i in range(1, self.n + 1) if self.x3 >> (i - 1) & 1]

    def parallel(self) -> list[int]:
        return [i for i in range(1, self.n + 1) if self.x4 >> (i - 1) & 1]

    def problems(self) -> list[str]:
        """Why this is not a meaningful code (empty when it is)."""
        n = self.n
        out: list[str] = []
        if not 1 <= n <= MAX_CODE_JOINTS:
            return [f"n = {n} is out of range 1..{MAX_CODE_JOINTS}"]
        for name, value, bits in (
            ("x0", self.x0, n),
            ("x1", self.x1, n - 1),
            ("x2", self.x2, 2 * (n - 1)),
            ("x3", self.x3, n),
            ("x4", self.x4, n),
        ):
            if not 0 <= value < 1 << bits:
                out.append(f"{name} = {value} does not fit in {bits} bits")
        if out:
            return out
        for i in range(2, n + 1):
            if self.orientation_bits(i) == 3:
                out.append(f"x2: joint {i} has orientation bits 11, which is no orientation")
            both_r = self.is_revolute(i) and self.is_revolute(i - 1)
            if self.intersects(i) and not both_r:
                out.append(
                    f"x1: joints {i - 1} and {i} include a prismatic joint, "
                    "so their intersection bit means nothing"
                )
            if (
                not self.is_revolute(i)
                and not self.is_revolute(i - 1)
                and self.orientation_bits(i) == 0
            ):
                out.append(f"joints {i - 1} and {i} are two consecutive parallel P joints")
        for label, members in (("x3", self.concurrent()), ("x4", self.parallel())):
            if len(members) == 1:
                out.append(f"{label} marks a single joint; a set needs two or more")
        if any(not self.is_revolute(i) for i in self.concurrent()):
            out.append("x3: a prismatic joint has no location, so it is in no concurrent set")
        return out


# --- encoding -------------------------------------------------------------------


def _implied_parallel(code_pairs: dict[int, int], members: list[int]) -> bool:
    """A run of consecutive joints whose adjacent pairs are all parallel is implied."""
    if members != list(range(members[0], members[-1] + 1)):
        return False
    return all(code_pairs[i] == 0 for i in members[1:])


def _implied_concurrent(intersect: dict[int, int], orient: dict[int, int], m: list[int]) -> bool:
    """Consecutive axes, all coaxial pairs but one intersecting pair, meet at one point."""
    if m != list(range(m[0], m[-1] + 1)):
        return False
    if not all(intersect[i] for i in m[1:]):
        return False
    return sum(1 for i in m[1:] if orient[i] != 0) <= 1


def encode(design: Design, annotations: Annotations | None = None) -> SerialCode | None:
    """The serial code of a design, or None when it is not a serial R/P chain."""
    chain = serial_chain(design)
    if chain is None or len(chain) > MAX_CODE_JOINTS:
        return None
    ann = annotations if annotations is not None else annotate(design)
    position = {j.id: i for i, j in enumerate(chain, start=1)}
    n = len(chain)
    x0 = sum(1 << (i - 1) for i, j in enumerate(chain, start=1) if j.type is JointType.R)
    intersect: dict[int, int] = {}
    orient: dict[int, int] = {}
    for i in range(2, n + 1):
        relation = ann.relation(chain[i - 2].id, chain[i - 1].id)
        if relation is None:
            return None  # no relation known for this pair (composition-only design)
        bit, o = BITS_OF[relation]
        intersect[i], orient[i] = bit, o
    x1 = sum(bit << (i - 2) for i, bit in intersect.items())
    x2 = sum(o << (2 * (i - 2)) for i, o in orient.items())
    concurrent: list[list[int]] = []
    parallel: list[list[int]] = []
    for s in ann.sets:
        members = sorted(position[a] for a in s.axes)
        if s.relation == "parallel":
            if not _implied_parallel(orient, members):
                parallel.append(members)
        elif not _implied_concurrent(intersect, orient, members):
            concurrent.append(members)
    x3 = sum(1 << (i - 1) for i in concurrent[0]) if concurrent else 0
    x4 = sum(1 << (i - 1) for i in parallel[0]) if parallel else 0
    return SerialCode(n, x0, x1, x2, x3, x4, len(concurrent) > 1 or len(parallel) > 1)


# --- decoding -------------------------------------------------------------------


def _random_unit(rng: np.random.Generator) -> NDArray[np.float64]:
    while True:
        v = rng.normal(size=3)
        norm = float(np.linalg.norm(v))
        if norm > 1e-3:
            return v / norm


def _perpendicular_unit(d: NDArray[np.float64], rng: np.random.Generator) -> NDArray[np.float64]:
    while True:
        v = rng.normal(size=3)
        v = v - (v @ d) * d
        norm = float(np.linalg.norm(v))
        if norm > 1e-3:
            return v / norm


def _geometry(code: SerialCode, rng: np.random.Generator) -> list[dict[str, Any]]:
    """Axes (direction, point or None) realising the code, drawn at random."""
    n = code.n
    x3, x4 = set(code.concurrent()), set(code.parallel())
    dirs: list[NDArray[np.float64]] = []
    points: list[NDArray[np.float64] | None] = []
    centre: NDArray[np.float64] | None = None
    for i in range(1, n + 1):
        revolute = code.is_revolute(i)
        prev_d = dirs[-1] if dirs else None
        prev_p = points[-1] if points else None
        orient = code.orientation(i) if i > 1 else "general"
        hit = i > 1 and code.intersects(i)
        earlier_par = [k for k in sorted(x4) if k < i]
        # direction from the orientation and the parallel set
        if i in x4 and earlier_par:
            d = dirs[earlier_par[0] - 1]
        elif prev_d is not None and orient == "parallel":
            d = prev_d
        elif prev_d is not None and orient == "perpendicular":
            d = _perpendicular_unit(prev_d, rng)
        else:
            d = _random_unit(rng)
        p: NDArray[np.float64] | None = None
        if revolute:
            through_centre = i in x3 and centre is not None
            if hit and orient == "parallel":
                assert prev_p is not None
                p = prev_p  # coaxial
            elif hit:
                assert prev_p is not None and prev_d is not None
                if through_centre and (i - 1) in x3:
                    assert centre is not None
                    p = centre
                elif through_centre:
                    assert centre is not None
                    if orient == "perpendicular":
                        foot = prev_p + ((centre - prev_p) @ prev_d) * prev_d
                    else:
                        foot = prev_p + rng.uniform(-1.0, 1.0) * prev_d
                    gap = float(np.linalg.norm(foot - centre))
                    if gap > 1e-9:
                        d = (foot - centre) / gap
                    else:  # the centre is on the previous axis: any line through it meets it
                        d = (
                            _perpendicular_unit(prev_d, rng)
                            if orient == "perpendicular"
                            else _random_unit(rng)
                        )
                    p = centre
                else:
                    p = prev_p + rng.uniform(-1.0, 1.0) * prev_d
            elif through_centre:
                p = centre
            else:
                p = rng.uniform(-1.0, 1.0, size=3)
            if i in x3 and centre is None:
                assert p is not None
                centre = p + rng.uniform(-1.0, 1.0) * d
        dirs.append(d)
        points.append(p)
    joints = []
    for i, (d, p) in enumerate(zip(dirs, points, strict=True), start=1):
        axis: dict[str, Any] = {"direction": [float(c) for c in d]}
        if p is not None:
            axis["point"] = [float(c) for c in p]
        joints.append(
            {
                "id": f"J{i}",
                "type": "R" if code.is_revolute(i) else "P",
                "links": ["base" if i == 1 else f"L{i - 1}", "ee" if i == n else f"L{i}"],
                "axis": axis,
            }
        )
    return joints


def decode(code: SerialCode, *, seed: int | None = None, verify: bool = True) -> Design:
    """A serial design with a generic geometry that has exactly the coded relations.

    The geometry is drawn at random (seeded from the code, or ``seed``) with the
    coded relations imposed and no others; with ``verify`` the relations derived
    from it are checked to give the code back (a few draws are tried before
    :class:`CodeError` says the code cannot be realised).
    """
    problems = code.problems()
    if problems:
        raise CodeError(f"not a serial code: {'; '.join(problems)}")
    key = [code.n, code.x0, code.x1, code.x2, code.x3, code.x4] if seed is None else [seed]
    attempts = 8 if verify else 1
    for attempt in range(attempts):
        rng = np.random.default_rng([*key, attempt])
        document = {
            "name": f"serial code {code.types()} ({code.n}, {code.x0}, {code.x1}, "
            f"{code.x2}, {code.x3}, {code.x4})",
            "base": "base",
            "end_effector": "ee",
            "joints": _geometry(code, rng),
        }
        design = parse_design(document)
        if not verify:
            return design
        got = encode(design)
        if got is not None and got == SerialCode(
            code.n, code.x0, code.x1, code.x2, code.x3, code.x4, False
        ):
            return design
    raise CodeError(
        f"serial code ({code.n}, {code.x0}, {code.x1}, {code.x2}, {code.x3}, {code.x4}) "
        "cannot be realised: its relations contradict one another"
    )


# --- enumeration ----------------------------------------------------------------


def pair_options(a_revolute: bool, b_revolute: bool) -> list[tuple[int, int]]:
    """Meaningful (intersect bit, orientation bits) for an adjacent pair of joint types."""
    if a_revolute and b_revolute:
        return [(bit, o) for bit in (0, 1) for o in (0, 1, 2)]
    if not a_revolute and not b_revolute:
        return [(0, 1), (0, 2)]  # two consecutive parallel P joints are excluded
    return [(0, 0), (0, 1), (0, 2)]


def _type_words(n: int, max_prismatic: int) -> Iterator[int]:
    """The x0 words of ``n`` joints with at most ``max_prismatic`` P joints, ascending.

    Built from the last joint's bit down (a 0 bit, P, before a 1 bit, R), so that no
    word with too many P joints is ever looked at.
    """

    def words(bits: int, prismatic: int) -> Iterator[int]:
        if bits == 0:
            yield 0
            return
        top = 1 << (bits - 1)
        if prismatic > 0:
            yield from words(bits - 1, prismatic - 1)
        for rest in words(bits - 1, prismatic):
            yield top | rest

    if max_prismatic >= 0:
        yield from words(n, max_prismatic)


def check_size(n: int, max_prismatic: int = 3) -> None:
    """Raise :class:`~catalog.errors.LimitExceededError` naming ``joints`` (``n``) when it
    is not in ``1 .. MAX_CODE_JOINTS``, or ``max_prismatic`` when it is negative."""
    problems: list[Problem] = []
    if not 1 <= n <= MAX_CODE_JOINTS:
        problems.append(Problem("joints", f"must be between 1 and {MAX_CODE_JOINTS}, got {n}"))
    if max_prismatic < 0:
        problems.append(Problem("max_prismatic", f"must be 0 or more, got {max_prismatic}"))
    if problems:
        listed = "; ".join(str(p) for p in problems)
        raise LimitExceededError(f"unsupported serial code enumeration: {listed}", problems)


#: codes listed between two readings of the clock by :func:`enumerate_codes`
_CLOCK_EVERY = 1024


def enumerate_codes(
    n: int, max_prismatic: int = 3, *, time_budget: float | None = None
) -> Iterator[SerialCode]:
    """Every meaningful code of ``n`` joints without supplementary sets (x3 = x4 = 0).

    Order: x0 ascending, then the pairs from joint 2 outwards. The codes are produced
    one by one (for many joints there are far too many to list: see
    :func:`code_counts`). ``time_budget`` (seconds, counted from the first code asked
    for) stops the listing with :class:`~catalog.errors.TimeBudgetExceededError`.
    Raises :class:`~catalog.errors.LimitExceededError` for ``n`` out of
    ``1 .. MAX_CODE_JOINTS`` (:func:`check_size`).
    """
    check_size(n, max_prismatic)
    deadline = None if time_budget is None else time.perf_counter() + time_budget
    listed = 0
    for x0 in _type_words(n, max_prismatic):
        rev = [bool(x0 >> k & 1) for k in range(n)]
        options = [pair_options(rev[k - 1], rev[k]) for k in range(1, n)]
        for choice in itertools.product(*options):
            checked = deadline is not None and listed % _CLOCK_EVERY == 0
            if checked and time.perf_counter() > (deadline or 0.0):
                raise TimeBudgetExceededError(
                    f"the serial code enumeration ran past its time budget of "
                    f"{time_budget:g} s after {listed} codes"
                )
            listed += 1
            x1 = sum(bit << k for k, (bit, _) in enumerate(choice))
            x2 = sum(o << (2 * k) for k, (_, o) in enumerate(choice))
            yield SerialCode(n, x0, x1, x2)


def code_counts(n: int, max_prismatic: int = 3) -> dict[str, int]:
    """How many codes there are for ``n`` joints with at most ``max_prismatic`` P joints.

    ``x0_values`` (the joint-type words: sum of C(n, k) for k <= ``max_prismatic``),
    ``x1_values`` = 2^(n-1), ``x2_values`` = 3^(n-1), their product ``raw``, and
    ``distinct``: the meaningful codes (no intersection bit next to a P joint, no two
    consecutive parallel P joints), the sum over the words of the product over
    adjacent pairs of the situations each pair can take (6 for R-R, 3 for R-P and
    P-R, 2 for P-P). Both sums are counted joint by joint over (P joints so far,
    type of the last joint), without listing the words: O(n × max_prismatic).
    Raises :class:`~catalog.errors.LimitExceededError` as :func:`check_size`.
    """
    check_size(n, max_prismatic)
    # ways[(p, last R)] = (words, codes) of the joints so far with p P joints
    ways: dict[tuple[int, bool], tuple[int, int]] = {(0, True): (1, 1)}
    if max_prismatic >= 1:
        ways[(1, False)] = (1, 1)
    for _ in range(1, n):
        step: dict[tuple[int, bool], tuple[int, int]] = {}
        for (p, last), (words, codes) in ways.items():
            for revolute in (True, False):
                q = p + (0 if revolute else 1)
                if q > max_prismatic:
                    continue
                pair = len(pair_options(last, revolute))
                before = step.get((q, revolute), (0, 0))
                step[(q, revolute)] = (before[0] + words, before[1] + codes * pair)
        ways = step
    x0_values = sum(words for words, _ in ways.values())
    x1_values = 1 << (n - 1)
    x2_values = 3 ** (n - 1)
    return {
        "joints": n,
        "x0_values": x0_values,
        "x1_values": x1_values,
        "x2_values": x2_values,
        "raw": x0_values * x1_values * x2_values,
        "distinct": sum(codes for _, codes in ways.values()),
    }
