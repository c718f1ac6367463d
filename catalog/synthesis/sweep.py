"""The coupling sweep of the genetic search: legs placed in every coupling, the
couplings that have worked first.

A leg that meets a requirement in one placement often does in others, each
another topology class (structure synthesis lists a leg with several
couplings), so the genetic search (:mod:`catalog.synthesis.evolve`) queues the
legs of the valid designs it finds, and the legs that pass the leg screen
(:mod:`catalog.synthesis.legs`), to be evaluated in each coupling of
:func:`coupling_variants`. A sweep takes the legs of fewest prismatic joints first
and, among those, the legs of each number of joints in turn, so that no leg
length starves the others. Within a leg it tries first the couplings that have
met the requirement most often so far (over every leg swept, the rate with one
success and one failure assumed before any is seen: an untried coupling ranks
with a half). Every leg waiting is tried in its first :data:`PATIENCE` couplings
before any is tried in the rest, and a leg none of whose first couplings met
the requirement is given up. Which couplings work depends on the leg far less than
on the requirement (the base and platform axes must let the legs' constraints
span what the platform may not do), so the rates learnt on the first legs spare
the later ones most of the placements that cannot close or cannot meet it.

Everything is a function of the order of the legs added and of the evaluations
reported back, so a run stays a function of its seed and its evaluations.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field, replace

from catalog.synthesis.coupled import (
    BASE_METHODS,
    PLATFORM_METHODS,
    POSE_COORDINATES,
    CouplingGenes,
)
from catalog.synthesis.genome import TURNS, Genome
from catalog.synthesis.requirement import Requirement
from catalog.synthesis.search import Evaluation

__all__ = ["PATIENCE", "CouplingSweep", "coupling_variants", "leg_of"]

#: the couplings of a leg tried before it is given up when none met the requirement
PATIENCE = 12

Coupling = tuple[int, int, float | None]


def coupling_variants(genome: Genome, requirement: Requirement) -> list[Genome]:
    """The leg of ``genome`` (its code, geometry seed and actuated joint) coupled in
    every way the coupling genes allow: each base method, platform method and turn,
    in that order (5 x 6 x 3 = 90 genomes)."""
    motion = requirement.motion if requirement.motion in POSE_COORDINATES else "3T3R"
    return [
        replace(
            genome,
            coupling=CouplingGenes(base=base, platform=platform, motion=motion, turn=turn),
            aligned=False,
            own_geometry=False,
        )
        for base in sorted(BASE_METHODS)
        for platform in sorted(PLATFORM_METHODS)
        for turn in TURNS
    ]


def leg_of(genome: Genome) -> tuple[int, ...]:
    """What makes a leg for the sweep: its code and its actuated joint."""
    code = genome.code
    return (code.n, code.x0, code.x1, code.x2, code.x3, code.x4, genome.actuated)


def _coupling(genome: Genome) -> Coupling:
    genes = genome.coupling
    assert genes is not None
    return (genes.base, genes.platform, genes.turn)


@dataclass
class _Leg:
    """One leg in the sweep: the variants not taken yet, those taken, those whose
    evaluation came back, and how many of those met the requirement."""

    left: list[Genome]
    taken: int = 0
    back: int = 0
    valid: int = 0

    def allowance(self, patience: int, rest: bool) -> int:
        """How many more variants the leg may take now: its first ``patience``, or
        with ``rest`` the others, once one of them met the requirement."""
        if not rest:
            return max(0, min(len(self.left), patience - self.taken))
        return len(self.left) if self.valid else 0


@dataclass
class CouplingSweep:
    """The legs waiting to be swept over the couplings, and what the couplings
    have done so far (see the module's docstring)."""

    requirement: Requirement
    patience: int = PATIENCE
    _legs: dict[tuple[int, int], list[_Leg]] = field(default_factory=dict)
    _seen: set[tuple[int, ...]] = field(default_factory=set)
    _tally: dict[Coupling, list[int]] = field(default_factory=dict)
    _out: list[_Leg] = field(default_factory=list)

    def __contains__(self, genome: Genome) -> bool:
        return leg_of(genome) in self._seen

    def add(self, genome: Genome) -> None:
        """Queue the leg of ``genome`` (once a leg)."""
        leg = leg_of(genome)
        if leg in self._seen:
            return
        self._seen.add(leg)
        code = genome.code
        waiting = self._legs.setdefault((code.prismatic, code.n), [])
        waiting.append(_Leg(coupling_variants(genome, self.requirement)))

    def _rate(self, genome: Genome) -> float:
        met, tried = self._tally.get(_coupling(genome), (0, 0))
        return (met + 1) / (tried + 2)

    def take(self, count: int) -> list[Genome]:
        """Up to ``count`` variants to evaluate next; :meth:`report` must be given
        their evaluations, in the same order, before the next call. The first
        :attr:`patience` couplings of every leg waiting come before the rest of
        any leg's: a sweep goes wide over the legs before it goes deep."""
        taken: list[Genome] = []
        out: list[_Leg] = []
        for rest in (False, True):
            while len(taken) < count:
                live = {
                    key: [leg for leg in waiting if leg.allowance(self.patience, rest)]
                    for key, waiting in self._legs.items()
                }
                live = {key: legs for key, legs in live.items() if legs}
                if not live:
                    break
                fewest = min(p for p, _ in live)
                for key in sorted(k for k in live if k[0] == fewest):
                    leg = live[key][0]
                    if len(taken) >= count or not leg.allowance(self.patience, rest):
                        continue
                    rates = [self._rate(v) for v in leg.left]
                    best = max(range(len(rates)), key=lambda i: (rates[i], -i))
                    taken.append(leg.left.pop(best))
                    leg.taken += 1
                    out.append(leg)
        self._out = out
        return taken

    def report(self, evaluations: Sequence[Evaluation]) -> None:
        """The evaluations of the variants of the last :meth:`take` (those done: a
        run out of time reports fewer)."""
        for leg, evaluation in zip(self._out, evaluations, strict=False):
            leg.back += 1
            met = evaluation.distance == 0.0
            leg.valid += met
            tally = self._tally.setdefault(_coupling(evaluation.genome), [0, 0])
            tally[0] += met
            tally[1] += 1
        self._out = []
        for key, waiting in list(self._legs.items()):
            kept = [
                leg
                for leg in waiting
                if leg.left and not (leg.back == leg.taken >= self.patience and leg.valid == 0)
            ]
            if kept:
                self._legs[key] = kept
            else:
                del self._legs[key]
