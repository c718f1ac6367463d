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

A search draws its genomes in the parent process and has them evaluated in
batches by an :class:`~catalog.parallel.Executor` (this process by default, the
machine's process pool or a Dask cluster), which hands the evaluations back in
the batch's order; the tally (best distance, classes, deduplication by topology
key) is the parent's alone. The batches and the draws do not depend on the
executor, so a run finds the same designs wherever it is evaluated.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from catalog.analysis import analyze
from catalog.errors import ManipcatError
from catalog.io.documents import load_design
from catalog.isomorphism import design_keys
from catalog.kinematics.motion import MobilityOptions
from catalog.parallel import Executor, LocalExecutor
from catalog.synthesis.genome import Genome, decode_genomes, random_genome
from catalog.synthesis.requirement import Requirement, describes, distance

__all__ = [
    "BATCH",
    "CHUNK",
    "Evaluation",
    "Run",
    "SearchResult",
    "evaluate",
    "evaluate_batch",
    "random_search",
]

#: the distance of a genome whose design cannot be built or analysed
UNBUILDABLE = 1000.0
#: genomes a random search draws and has evaluated at once
BATCH = 32
#: genomes an executor's task evaluates together (:func:`evaluate_batch`): the
#: coupled variants of a leg come in runs, and a run closes in shared arrays
CHUNK = 8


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
    #: the generation the genome was bred in (0: drawn at random), and its rank
    #: among the run's evaluations (from 1); the run sets them
    generation: int = 0
    index: int = 0


def evaluate(
    genome: Genome, requirement: Requirement, options: MobilityOptions | None = None
) -> Evaluation:
    """Decode, check, analyse and score one genome. A design that cannot be built,
    or whose analysis fails (a limit, a time budget), scores :data:`UNBUILDABLE`
    with the reason in ``problem``."""
    return evaluate_batch([genome], requirement, options)[0]


def evaluate_batch(
    genomes: Sequence[Genome], requirement: Requirement, options: MobilityOptions | None = None
) -> list[Evaluation]:
    """:func:`evaluate` of each genome, the batch path: the genomes decoded together
    (:func:`~catalog.synthesis.genome.decode_genomes`, the loop closures of the
    coupled ones solved in shared arrays), then each design analysed. Each
    evaluation is the one the genome gets alone."""
    out = []
    for genome, decoded in zip(genomes, decode_genomes(genomes), strict=True):
        if isinstance(decoded, ManipcatError):
            out.append(Evaluation(genome, {}, UNBUILDABLE, None, None, str(decoded)))
        else:
            out.append(_scored(genome, decoded, requirement, options))
    return out


def _scored(
    genome: Genome,
    document: dict[str, Any],
    requirement: Requirement,
    options: MobilityOptions | None,
) -> Evaluation:
    """The evaluation of ``genome`` decoded to ``document``."""
    try:
        design = load_design(document)
    except ManipcatError as exc:
        return Evaluation(genome, {}, UNBUILDABLE, None, None, str(exc))
    except np.linalg.LinAlgError as exc:
        return Evaluation(genome, {}, UNBUILDABLE, None, None, f"degenerate geometry: {exc}")
    try:
        analysis = analyze(design, options)
        key = design_keys(design)["topology"]
    except ManipcatError as exc:
        return Evaluation(genome, document, UNBUILDABLE, None, None, str(exc))
    score = distance(requirement, analysis)
    if score == 0.0 and describes(requirement, design):
        score = 1.0  # the analysis fits and the composition does not: never kept
    return Evaluation(genome, document, score, analysis, key)


def _evaluate_task(
    task: tuple[list[Genome], Requirement, MobilityOptions | None],
) -> list[Evaluation]:
    """:func:`evaluate_batch` of one task, as an executor's worker runs it."""
    return evaluate_batch(*task)


@dataclass
class SearchResult:
    """What a search found: one evaluation per topology class meeting the
    requirement (the first found of each, in the order found), how many genomes
    were evaluated, and the best distance after each evaluation."""

    found: list[Evaluation] = field(default_factory=list)
    evaluated: int = 0
    #: the evaluations whose design met the requirement, repeats of a class included
    valid: int = 0
    best: list[float] = field(default_factory=list)
    seconds: float = 0.0
    #: ``(evaluated, best distance, classes)`` after each batch
    convergence: list[tuple[int, float, int]] = field(default_factory=list)

    @property
    def classes(self) -> int:
        return len(self.found)

    @property
    def best_distance(self) -> float | None:
        return self.best[-1] if self.best else None


class Run:
    """The bookkeeping of one search: when it stops (``evaluations`` done or
    ``budget`` seconds passed; one of them is needed), each batch of genomes
    evaluated by ``executor`` (this process when none is given) and tallied into
    :attr:`result` in the batch's order (the best distance so far, the evaluations
    that met the requirement, the first of each topology class), ``progress(result)``
    after each evaluation."""

    def __init__(
        self,
        requirement: Requirement,
        evaluations: int | None,
        options: MobilityOptions | None,
        budget: float | None,
        progress: Callable[[SearchResult], None] | None,
        executor: Executor | None = None,
    ) -> None:
        if evaluations is None and budget is None:
            raise ValueError("give evaluations or a budget")
        if evaluations is not None and evaluations < 0:
            raise ValueError("evaluations must be 0 or more")
        if budget is not None and budget <= 0:
            raise ValueError("budget must be more than 0 seconds")
        self.requirement = requirement
        self.evaluations = evaluations
        self.options = options
        self.progress = progress
        self.executor: Executor = executor or LocalExecutor(1)
        self.start = time.perf_counter()
        self.deadline = None if budget is None else self.start + budget
        self.result = SearchResult()
        self._seen: set[str] = set()
        self._best = UNBUILDABLE

    def done(self) -> bool:
        if self.evaluations is not None and self.result.evaluated >= self.evaluations:
            return True
        return self.deadline is not None and time.perf_counter() >= self.deadline

    def room(self, wanted: int) -> int:
        """How many of ``wanted`` more evaluations the run may still make."""
        if self.evaluations is None:
            return wanted
        return max(0, min(wanted, self.evaluations - self.result.evaluated))

    def score_all(self, genomes: list[Genome], generation: int = 0) -> list[Evaluation]:
        """Evaluate ``genomes`` (those the run has room for) with the executor and
        tally them in order; stops early, the rest cancelled, when the time budget
        runs out. Returns the evaluations tallied."""
        batch = genomes[: self.room(len(genomes))]
        tasks = [
            (batch[k : k + CHUNK], self.requirement, self.options)
            for k in range(0, len(batch), CHUNK)
        ]
        scored: list[Evaluation] = []
        results = self.executor.map(_evaluate_task, tasks)
        try:
            for evaluation in (e for chunk in results for e in chunk):
                scored.append(self._tally(evaluation, generation))
                if self.done():
                    break
        finally:
            close = getattr(results, "close", None)
            if close is not None:
                close()
        result = self.result
        if scored:
            result.convergence.append((result.evaluated, self._best, result.classes))
        return scored

    def _tally(self, evaluation: Evaluation, generation: int) -> Evaluation:
        result = self.result
        result.evaluated += 1
        scored = replace(evaluation, generation=generation, index=result.evaluated)
        self._best = min(self._best, scored.distance)
        result.best.append(self._best)
        if scored.distance == 0.0:
            result.valid += 1
            if scored.topology_key not in self._seen:
                assert scored.topology_key is not None
                self._seen.add(scored.topology_key)
                result.found.append(scored)
        result.seconds = time.perf_counter() - self.start
        if self.progress is not None:
            self.progress(result)
        return scored


def random_search(
    requirement: Requirement,
    evaluations: int | None,
    seed: int,
    options: MobilityOptions | None = None,
    *,
    budget: float | None = None,
    progress: Callable[[SearchResult], None] | None = None,
    executor: Executor | None = None,
) -> SearchResult:
    """Genomes drawn at random within ``requirement`` from a generator seeded by
    ``seed``, :data:`BATCH` at a time, until ``evaluations`` are done or ``budget``
    seconds have passed (whichever comes first; one of them is needed); the
    designs that meet the requirement, one per topology class. With
    ``evaluations`` alone the result is a function of the requirement and the
    seed, whatever the ``executor``; a time budget stops wherever the machine has
    got to. ``progress(result)`` is called after each evaluation."""
    run = Run(requirement, evaluations, options, budget, progress, executor)
    rng = np.random.default_rng(seed)
    while not run.done():
        genomes = [random_genome(rng, requirement) for _ in range(run.room(BATCH))]
        run.score_all(genomes)
    return run.result
