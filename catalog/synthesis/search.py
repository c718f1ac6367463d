"""Evaluating genomes against a requirement, and the plain random search.

:func:`evaluate` decodes a genome, checks its composition against the requirement
(:func:`~catalog.synthesis.requirement.describes`), analyses it with the numeric
core (:func:`catalog.analysis.analyze`, finite check included unless the options
say otherwise) and scores it (:func:`~catalog.synthesis.requirement.distance`).
:func:`random_search` draws genomes within the requirement from a generator
seeded by ``seed`` and keeps one design per topology class (the topology key of
:func:`catalog.isomorphism.design_keys`, characteristic constraints included)
among those that meet the requirement: the baseline a guided search is measured
against. A run is a function of the requirement, the seed and the number of
evaluations.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from catalog.analysis import analyze
from catalog.errors import ManipcatError
from catalog.io.documents import load_design
from catalog.isomorphism import design_keys
from catalog.kinematics.motion import MobilityOptions
from catalog.synthesis.genome import Genome, decode_genome, random_genome
from catalog.synthesis.requirement import Requirement, describes, distance

__all__ = ["Evaluation", "SearchResult", "evaluate", "random_search"]

#: the distance of a genome whose design cannot be built or analysed
UNBUILDABLE = 1000.0


@dataclass(frozen=True)
class Evaluation:
    """One genome scored: its design document, its distance to the requirement
    (0: it meets it), the analysis (``None`` when the design could not be analysed)
    and the topology key of the design."""

    genome: Genome
    document: dict[str, Any]
    distance: float
    analysis: dict[str, Any] | None
    topology_key: str | None
    problem: str | None = None


def evaluate(
    genome: Genome, requirement: Requirement, options: MobilityOptions | None = None
) -> Evaluation:
    """Decode, check, analyse and score one genome. A design that cannot be built,
    or whose analysis fails (a limit, a time budget), scores :data:`UNBUILDABLE`
    with the reason in ``problem``."""
    try:
        document = decode_genome(genome)
        design = load_design(document)
    except ManipcatError as exc:
        return Evaluation(genome, {}, UNBUILDABLE, None, None, str(exc))
    try:
        analysis = analyze(design, options)
        key = design_keys(design)["topology"]
    except ManipcatError as exc:
        return Evaluation(genome, document, UNBUILDABLE, None, None, str(exc))
    score = distance(requirement, analysis)
    if score == 0.0 and describes(requirement, design):
        score = 1.0  # the analysis fits and the composition does not: never kept
    return Evaluation(genome, document, score, analysis, key)


@dataclass
class SearchResult:
    """What a search found: one evaluation per topology class meeting the
    requirement (the first found of each, in the order found), how many genomes
    were evaluated, and the best distance after each evaluation."""

    found: list[Evaluation] = field(default_factory=list)
    evaluated: int = 0
    best: list[float] = field(default_factory=list)

    @property
    def classes(self) -> int:
        return len(self.found)


def random_search(
    requirement: Requirement,
    evaluations: int,
    seed: int,
    options: MobilityOptions | None = None,
) -> SearchResult:
    """``evaluations`` genomes drawn at random within ``requirement`` from a
    generator seeded by ``seed``; the designs that meet it, one per topology class."""
    if evaluations < 0:
        raise ValueError("evaluations must be 0 or more")
    rng = np.random.default_rng(seed)
    result = SearchResult()
    seen: set[str] = set()
    best = UNBUILDABLE
    for _ in range(evaluations):
        scored = evaluate(random_genome(rng, requirement), requirement, options)
        result.evaluated += 1
        best = min(best, scored.distance)
        result.best.append(best)
        if scored.distance == 0.0 and scored.topology_key not in seen:
            assert scored.topology_key is not None
            seen.add(scored.topology_key)
            result.found.append(scored)
    return result
