"""A synthesis run: what was asked, the search, its record and its designs stored.

:class:`RunSpec` is what a run is asked (the requirement, the search method, the
seed and the evaluations or the time budget); :func:`synthesize` runs it on an
executor (:mod:`catalog.parallel`: this machine's process pool, or a Dask
cluster); :func:`run_record` is the JSON-ready record of the run (its figures,
its convergence, each class found with its design document and analysis), the
one shape the CLI writes, the service's jobs report and
:mod:`catalog.synthesis.report` renders; :func:`store_found` stores the designs
found in the catalogue, each with its provenance (:func:`provenance`, the
``source`` of a stored design: requirement, run, generation, seed).
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Literal

from catalog.kinematics.motion import MobilityOptions
from catalog.parallel import Executor
from catalog.synthesis.requirement import Requirement
from catalog.synthesis.search import Evaluation, SearchResult

if TYPE_CHECKING:
    from catalog.catalogue import Catalogue

__all__ = [
    "LIBRARY",
    "METHODS",
    "Method",
    "RunSpec",
    "found_document",
    "provenance",
    "run_figures",
    "run_id",
    "run_record",
    "store_found",
    "synthesize",
]

Method = Literal["genetic", "random"]
#: the search methods a run may use
METHODS: tuple[Method, ...] = ("genetic", "random")
#: the ``library`` of a stored design's ``source`` when a synthesis found it
LIBRARY = "manipcat-synthesis"


@dataclass(frozen=True)
class RunSpec:
    """What a run is asked: ``requirement``, the search ``method``, the ``seed`` of
    its draws and when it stops (``evaluations`` done, or ``budget`` seconds
    passed; one of them or both). With ``evaluations`` alone the run is a function
    of the spec."""

    requirement: Requirement
    method: Method = "genetic"
    seed: int = 0
    evaluations: int | None = None
    budget: float | None = None

    def __post_init__(self) -> None:
        if self.method not in METHODS:
            raise ValueError(f"unknown method {self.method!r} (expected genetic or random)")
        if self.evaluations is None and self.budget is None:
            raise ValueError("give evaluations or a budget")

    def as_dict(self) -> dict[str, Any]:
        return {
            "requirement": self.requirement.model_dump(mode="json", exclude_none=True),
            "method": self.method,
            "seed": self.seed,
            "evaluations": self.evaluations,
            "budget": self.budget,
        }


def run_id(spec: RunSpec) -> str:
    """A name of the run of ``spec``: 12 hexadecimal digits of the hash of the spec
    (the same spec, the same name; a run with a time budget should be named by
    its job instead, since two of them differ)."""
    text = json.dumps(spec.as_dict(), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:12]


def synthesize(
    spec: RunSpec,
    *,
    options: MobilityOptions | None = None,
    executor: Executor | None = None,
    progress: Callable[[SearchResult], None] | None = None,
) -> SearchResult:
    """Run the search of ``spec`` with its evaluations on ``executor`` (this process
    when none); ``progress(result)`` after each evaluation."""
    from catalog.synthesis.evolve import genetic_search
    from catalog.synthesis.search import random_search

    search = genetic_search if spec.method == "genetic" else random_search
    return search(
        spec.requirement,
        spec.evaluations,
        spec.seed,
        options,
        budget=spec.budget,
        progress=progress,
        executor=executor,
    )


def found_document(spec: RunSpec, found: Evaluation, run: str) -> dict[str, Any]:
    """The design document of a class found by the run ``run``, with what it came
    from in ``metadata.synthesis``: the genome, the requirement's name, the run,
    the method, the seed, the generation and the evaluation's rank."""
    document = dict(found.document)
    metadata = dict(document.get("metadata") or {})
    metadata["synthesis"] = {
        **(metadata.get("synthesis") or {}),
        "requirement": spec.requirement.name or spec.requirement.motion,
        "run": run,
        "method": spec.method,
        "seed": spec.seed,
        "generation": found.generation,
        "evaluation": found.index,
    }
    document["metadata"] = metadata
    return document


def provenance(document: dict[str, Any], position: str | None) -> dict[str, Any] | None:
    """The ``source`` a stored design found by a synthesis keeps: ``{"library":
    "manipcat-synthesis", "requirement", "run", "method", "seed", "generation",
    "evaluation", "position"}``, from the document's ``metadata.synthesis``;
    ``None`` for a document that a synthesis did not find."""
    info = (document.get("metadata") or {}).get("synthesis")
    if not isinstance(info, dict) or "run" not in info:
        return None
    return {
        "library": LIBRARY,
        "requirement": info.get("requirement"),
        "run": info["run"],
        "method": info.get("method"),
        "seed": info.get("seed"),
        "generation": info.get("generation"),
        "evaluation": info.get("evaluation"),
        "position": position,
    }


def run_figures(spec: RunSpec, result: SearchResult, run: str, where: str) -> dict[str, Any]:
    """The figures of a run, finished or not: the spec, where it runs, ``evaluated``,
    ``valid``, ``classes``, ``best_distance``, ``seconds`` and the ``convergence``
    (``[evaluated, best distance, classes]`` after each batch)."""
    return {
        "run": run,
        **spec.as_dict(),
        "where": where,
        "evaluated": result.evaluated,
        "valid": result.valid,
        "classes": result.classes,
        "best_distance": result.best_distance,
        "seconds": round(result.seconds, 3),
        "convergence": [list(point) for point in result.convergence],
    }


def run_record(
    spec: RunSpec,
    result: SearchResult,
    run: str,
    *,
    where: str = "local",
    stored: list[tuple[str, bool]] | None = None,
) -> dict[str, Any]:
    """The JSON-ready record of a run: its figures (:func:`run_figures`) and each
    class found (``found``: its name, topology key, generation, evaluation, design
    document and analysis; with ``stored``, the ``(design id, new)`` of each in the
    catalogue)."""
    found = []
    for k, evaluation in enumerate(result.found):
        document = found_document(spec, evaluation, run)
        entry: dict[str, Any] = {
            "name": document.get("name"),
            "topology_key": evaluation.topology_key,
            "generation": evaluation.generation,
            "evaluation": evaluation.index,
            "design_id": None,
            "new": None,
            "document": document,
            "analysis": evaluation.analysis,
        }
        if stored is not None and k < len(stored):
            entry["design_id"], entry["new"] = stored[k]
        found.append(entry)
    return {**run_figures(spec, result, run, where), "found": found}


def store_found(
    catalogue: Catalogue, spec: RunSpec, result: SearchResult, run: str
) -> list[tuple[str, bool]]:
    """Store each class ``result`` found in ``catalogue`` (deduplicated at the
    topology level: a class already catalogued is not stored again); returns the
    ``(design id, new)`` of each, in the order found."""
    stored = []
    for evaluation in result.found:
        document = found_document(spec, evaluation, run)
        ident, existing = catalogue.add(document, source=f"synthesis {run}", dedup="topology")
        stored.append((ident, existing is None))
    return stored
