"""Synthesis runs as jobs of the catalogue: the request read, the work of a job.

:func:`parse_run_request` reads what a front end is asked (the body of ``POST
/synthesis``: a requirement document, the method, the seed, the evaluations or
the time budget, whether to store what is found) into a
:class:`~catalog.synthesis.runs.RunSpec` within the configured limits, naming
every failing field at once. :func:`budget_seconds` reads a time budget given
as text (``90``, ``90s``, ``10m``, ``1h``). :func:`run_synthesis_job` is the
work of one job (a row of the ``jobs`` table of kind ``synthesis``): the run on
an executor, its progress written to the job at most once a second, the
designs found stored, and the job finished with the run's record
(:func:`~catalog.synthesis.runs.run_record`) as its report.
"""

from __future__ import annotations

import contextlib
import math
import threading
import time
from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, cast

from catalog.errors import InputFormatError, ManipcatError, Problem
from catalog.kinematics.motion import MobilityOptions
from catalog.parallel import Executor
from catalog.settings import Settings
from catalog.store.errors import NotFoundError
from catalog.store.repository import JobCounts, JobRecord, Repository
from catalog.synthesis.requirement import Requirement, RequirementError, load_requirement
from catalog.synthesis.runs import (
    METHODS,
    Method,
    RunSpec,
    run_figures,
    run_record,
    store_found,
    synthesize,
)
from catalog.synthesis.search import SearchResult

if TYPE_CHECKING:
    from catalog.catalogue.catalogue import Catalogue

__all__ = [
    "JOB_KIND",
    "MAX_SEED",
    "PROGRESS_EVERY",
    "REQUEST_FIELDS",
    "RunRequest",
    "budget_seconds",
    "job_view",
    "parse_run_request",
    "run_design_ids",
    "run_synthesis_job",
    "synthesis_job",
]

#: the ``kind`` of a synthesis job in the ``jobs`` table
JOB_KIND = "synthesis"
#: seconds between two writes of a running job's progress
PROGRESS_EVERY = 1.0
#: the fields of a synthesis request
REQUEST_FIELDS = ("requirement", "method", "seed", "evaluations", "budget", "store")
#: the largest seed a request may give
MAX_SEED = 2**63 - 1
#: the units a time budget may be given in, as seconds
BUDGET_UNITS = {"s": 1.0, "m": 60.0, "h": 3600.0}
#: the reason a job stopped by its server's shutdown fails with
STOPPED = "interrupted: the server stopped before the job finished"


@dataclass(frozen=True)
class RunRequest:
    """A synthesis request read: the run's ``spec``, and whether the designs found
    are stored in the catalogue (``store``)."""

    spec: RunSpec
    store: bool = True


# --- the request -------------------------------------------------------------------------


def budget_seconds(text: str) -> float:
    """A time budget as seconds: ``"90"``, ``"90s"``, ``"10m"``, ``"1h"`` (more than 0,
    finite). Raises :class:`~catalog.errors.InputFormatError` naming ``budget``."""
    raw = text.strip().lower()
    unit = BUDGET_UNITS.get(raw[-1:]) if raw else None
    number = raw[:-1] if unit is not None else raw
    try:
        seconds = float(number) * (unit or 1.0)
    except ValueError:
        raise _budget_error(
            f"{text!r} is not a duration (seconds, or with a unit: 90s, 10m, 1h)"
        ) from None
    if not 0 < seconds < math.inf:
        raise _budget_error("the budget must be more than 0 seconds")
    return seconds


def _budget_error(message: str) -> InputFormatError:
    return InputFormatError(f"invalid budget: {message}", [Problem("budget", message)])


def _is_int(value: Any) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def _budget(value: Any, limit: float, problems: list[Problem]) -> float | None:
    if value is None:
        return None
    if isinstance(value, str):
        try:
            seconds = budget_seconds(value)
        except ManipcatError as exc:
            problems.extend(exc.problems)
            return None
    elif isinstance(value, int | float) and not isinstance(value, bool):
        seconds = float(value)
        if not 0 < seconds < math.inf:
            problems.append(Problem("budget", "the budget must be more than 0 seconds"))
            return None
    else:
        problems.append(
            Problem("budget", "expected seconds (a number) or a duration (90s, 10m, 1h)")
        )
        return None
    if seconds > limit:
        problems.append(
            Problem("budget", f"at most {limit:g} seconds (MANIPCAT_SYNTHESIS_MAX_BUDGET)")
        )
        return None
    return seconds


def _evaluations(value: Any, limit: int, problems: list[Problem]) -> int | None:
    if value is None:
        return None
    if not _is_int(value) or value < 1:
        problems.append(Problem("evaluations", "expected an integer of at least 1"))
        return None
    if value > limit:
        problems.append(
            Problem("evaluations", f"at most {limit} (MANIPCAT_SYNTHESIS_MAX_EVALUATIONS)")
        )
        return None
    return int(value)


def _requirement(
    value: Any, settings: Settings, problems: list[Problem]
) -> tuple[Requirement | None, list[Problem]]:
    """The requirement of ``value`` and its own problems, each field under
    ``requirement.``; a missing or malformed member goes to ``problems``."""
    if value is None:
        problems.append(Problem("requirement", "required: a requirement document"))
        return None, []
    if not isinstance(value, Mapping):
        problems.append(Problem("requirement", "expected a requirement document (an object)"))
        return None, []
    try:
        return load_requirement(value, limits=settings.limits), []
    except RequirementError as exc:
        return None, [
            Problem(f"requirement.{p.field}" if p.field else "requirement", p.message)
            for p in exc.problems
        ]


def parse_run_request(body: Any, settings: Settings) -> RunRequest:
    """The synthesis request ``body`` (a mapping: ``requirement``, and optionally
    ``method`` ``genetic`` or ``random``, ``seed`` an integer from 0, ``evaluations``,
    ``budget`` in seconds or with a unit, ``store``) within ``settings``' limits
    (``synthesis_max_evaluations``, ``synthesis_max_budget``, the document limits).

    ``evaluations`` or ``budget`` (or both) is required. Every problem names its
    field; a body whose only problems are the requirement's raises
    :class:`~catalog.synthesis.requirement.RequirementError` (``requirement.dof``,
    ...), any other :class:`~catalog.errors.InputFormatError` listing them all. A
    requirement past the document limits raises ``LimitExceededError``.
    """
    if not isinstance(body, Mapping):
        raise InputFormatError(
            "a synthesis request is an object",
            [Problem("body", "expected an object with a requirement")],
        )
    problems: list[Problem] = [
        Problem(str(name), f"not a field of a synthesis request ({', '.join(REQUEST_FIELDS)})")
        for name in body
        if name not in REQUEST_FIELDS
    ]
    method = body.get("method", "genetic")
    if method not in METHODS:
        problems.append(Problem("method", f"expected one of {', '.join(METHODS)}"))
    seed = body.get("seed", 0)
    if not _is_int(seed) or not 0 <= seed <= MAX_SEED:
        problems.append(Problem("seed", f"expected an integer from 0 to {MAX_SEED}"))
    evaluations = _evaluations(
        body.get("evaluations"), settings.synthesis_max_evaluations, problems
    )
    budget = _budget(body.get("budget"), settings.synthesis_max_budget, problems)
    if body.get("evaluations") is None and body.get("budget") is None:
        problems.append(Problem("evaluations", "give evaluations or a budget (or both)"))
    store = body.get("store", True)
    if not isinstance(store, bool):
        problems.append(Problem("store", "expected true or false"))
    requirement, requirement_problems = _requirement(body.get("requirement"), settings, problems)
    if problems:
        every = problems + requirement_problems
        listed = "; ".join(str(p) for p in every)
        raise InputFormatError(f"invalid synthesis request: {listed}", every)
    if requirement_problems:
        raise RequirementError(requirement_problems)
    assert requirement is not None
    spec = RunSpec(requirement, cast(Method, method), seed, evaluations, budget)
    return RunRequest(spec, store)


# --- the job -----------------------------------------------------------------------------


class _StoppedError(Exception):
    """The server is stopping: the run ends here."""


def run_synthesis_job(
    catalogue: Catalogue,
    job_id: str,
    spec: RunSpec,
    *,
    options: MobilityOptions | None,
    executor: Executor,
    store: bool = True,
    stop: threading.Event | None = None,
) -> dict[str, Any]:
    """The work of the queued synthesis job ``job_id``: run ``spec`` on ``executor``
    (closed here, whatever happens), write the job's progress (``done`` the
    evaluations, the partial record as its report) at most once a second, store the
    classes found (with ``store``), and finish the job: ``done`` the evaluations,
    ``stored`` the new classes, ``duplicates`` those already catalogued, the report
    the run's record (:func:`~catalog.synthesis.runs.run_record`, the run named by
    the job). Returns that record.

    A failure marks the job failed with the error in its report and raises it; so
    does ``stop`` being set (the server stopping), with the reason ``interrupted:
    the server stopped before the job finished``.
    """
    repository = catalogue.store
    where = executor.where
    result = SearchResult()
    counts = JobCounts(0, 0, 0, 0)
    try:
        repository.start_job(job_id, run_figures(spec, result, job_id, where))
        last = time.monotonic()

        def progress(now: SearchResult) -> None:
            nonlocal last, result
            result = now
            if stop is not None and stop.is_set():
                raise _StoppedError(STOPPED)
            moment = time.monotonic()
            if moment - last >= PROGRESS_EVERY:
                last = moment
                repository.update_job(
                    job_id,
                    done=now.evaluated,
                    total=spec.evaluations,
                    report=run_figures(spec, now, job_id, where),
                )

        result = synthesize(spec, options=options, executor=executor, progress=progress)
        counts = JobCounts(result.evaluated, 0, 0, 0)
        stored = store_found(catalogue, spec, result, job_id) if store else None
        new = sum(1 for _, fresh in stored or () if fresh)
        counts = JobCounts(result.evaluated, new, len(stored or ()) - new, 0)
        record = run_record(spec, result, job_id, where=where, stored=stored)
        repository.finish_job(job_id, "done", counts, record)
    except BaseException as exc:
        reason = str(exc) if isinstance(exc, _StoppedError) else f"{type(exc).__name__}: {exc}"
        failure = run_figures(spec, result, job_id, where) | {"error": reason}
        counts = counts._replace(done=result.evaluated)
        try:
            repository.finish_job(job_id, "failed", counts, failure)
        except Exception as finishing:  # finished meanwhile, or left to the orphan sweep
            exc.add_note(f"job {job_id} could not be marked failed: {finishing}")
        raise
    finally:
        with contextlib.suppress(Exception):
            executor.close()
    return record


# --- the job as the front ends show it -----------------------------------------------------


def synthesis_job(repository: Repository, job_id: str) -> JobRecord:
    """The synthesis job ``job_id``; raises ``NotFoundError`` when there is no job of
    that id, or when it is not a synthesis (an import job)."""
    job = repository.get_job(job_id)
    if job.kind != JOB_KIND:
        raise NotFoundError(
            f"no synthesis job with id {job_id!r}",
            [Problem("id", f"job {job_id!r} is an {job.kind} job, not a synthesis")],
        )
    return job


def job_view(job: JobRecord) -> dict[str, Any]:
    """A synthesis job as the front ends show it: the job (:meth:`JobRecord.as_dict`),
    with the run's figures read from its report (``evaluated``, ``classes``,
    ``valid``, ``best_distance``, ``seconds``; those of the partial record while it
    runs)."""
    report = job.report or {}
    return {
        **job.as_dict(),
        "evaluated": int(report.get("evaluated", job.done)),
        "classes": int(report.get("classes", 0)),
        "valid": int(report.get("valid", 0)),
        "best_distance": report.get("best_distance"),
        "seconds": float(report.get("seconds", 0.0)),
    }


def run_design_ids(job: JobRecord) -> list[str]:
    """The catalogue's ids of the designs a finished synthesis job found (the new
    ones and those already catalogued), in the order found; none while it runs or
    when it did not store them."""
    found = (job.report or {}).get("found") or []
    return [entry["design_id"] for entry in found if entry.get("design_id")]
