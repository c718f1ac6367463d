"""Synthesis runs as jobs: start one, follow it, list the designs it found."""

from __future__ import annotations

from typing import Annotated, Any

from fastapi import APIRouter, Path, Query, Request
from fastapi.responses import JSONResponse, Response

from catalog.catalogue import DesignFilters
from catalog.catalogue.synthesis import (
    JOB_KIND,
    job_view,
    parse_run_request,
    run_design_ids,
    run_synthesis_job,
    synthesis_job,
)
from catalog.parallel import open_executor
from catalog.store import JobRecord
from catalog.synthesis.report import convergence_svg, run_report
from service import schemas
from service.bodies import media_type, parse_body, read_body
from service.deps import Cat, Config, Filters, Repo, Text, Write, run_cpu
from service.routers.designs import list_designs

router = APIRouter(tags=["synthesis"])

RunId = Annotated[Text, Path(max_length=64, description="a synthesis job's id")]


def _view(job: JobRecord) -> dict[str, Any]:
    return {**job_view(job), "url": f"/synthesis/{job.id}"}


@router.post(
    "/synthesis",
    status_code=202,
    dependencies=[Write],
    response_model=schemas.SynthesisJob,
    responses={
        202: {
            "description": "accepted as a job",
            "headers": {
                "Location": {
                    "description": "the job: GET it to follow the run",
                    "schema": {"type": "string"},
                }
            },
        },
        **schemas.problem_responses(400, 401, 403, 413, 415, 422, 503),
    },
    openapi_extra=schemas.json_body(
        "#/components/schemas/SynthesisRequest", "a requirement and the run's settings"
    ),
)
async def start_synthesis(request: Request, catalogue: Cat, cfg: Config) -> JSONResponse:
    """Search for designs that meet a requirement (docs/SYNTHESIS.md), as a job:
    ``GET /synthesis/{id}`` follows it, ``GET /synthesis/{id}/designs`` lists the
    designs it stored."""
    body = await read_body(request, cfg.max_body_bytes)
    kind = media_type(request)
    asked = await run_cpu(
        request, lambda: parse_run_request(parse_body(body, kind, cfg.limits), cfg)
    )
    executor = await run_cpu(request, open_executor, cfg.dask_scheduler, cfg.synthesis_workers)
    try:
        job_id = catalogue.store.create_job(JOB_KIND, total=asked.spec.evaluations)
        stopping = request.app.state.stopping
        request.app.state.jobs.submit(
            job_id,
            lambda: run_synthesis_job(
                catalogue,
                job_id,
                asked.spec,
                options=catalogue.options,
                executor=executor,
                store=asked.store,
                stop=stopping,
            ),
        )
    except BaseException:
        executor.close()
        raise
    url = f"/synthesis/{job_id}"
    job = catalogue.store.get_job(job_id)
    return JSONResponse(_view(job), status_code=202, headers={"Location": url})


@router.get(
    "/synthesis/{run_id}",
    response_model=schemas.SynthesisJob,
    responses=schemas.problem_responses(400, 404),
)
def get_synthesis(run_id: RunId, repo: Repo) -> dict[str, Any]:
    """A synthesis job: its status, the run's figures so far (``evaluated`` of
    ``total``, ``classes``, ``valid``, ``best_distance``, ``seconds``) and its report
    (when done: the run's record, with each class found and its design's id)."""
    return _view(synthesis_job(repo, run_id))


@router.get(
    "/synthesis/{run_id}/designs",
    response_model=schemas.DesignPage,
    responses=schemas.problem_responses(400, 404),
)
def list_synthesis_designs(
    run_id: RunId,
    repo: Repo,
    filters: Filters,
    cursor: Annotated[Text | None, Query(max_length=200)] = None,
    limit: Annotated[int, Query(ge=1, le=1000)] = 50,
) -> dict[str, Any]:
    """The catalogue's designs of the classes a synthesis job found (none while it
    runs, or when it did not store them), filtered and paged as ``GET /designs``."""
    ids = run_design_ids(synthesis_job(repo, run_id))
    return list_designs(repo, DesignFilters(**filters, ids=ids), cursor, limit)


#: the media type of each format of a run's report
RUN_REPORT_TYPES = {
    "md": "text/markdown; charset=utf-8",
    "html": "text/html; charset=utf-8",
    "json": "application/json",
    "svg": "image/svg+xml",
}


@router.get(
    "/synthesis/{run_id}/report",
    response_class=Response,
    responses={
        200: {
            "description": "the report in the format asked for",
            "content": {
                t.split(";")[0]: {"schema": {"type": "object" if "json" in t else "string"}}
                for t in RUN_REPORT_TYPES.values()
            },
        },
        **schemas.problem_responses(400, 404),
    },
)
def synthesis_report(
    run_id: RunId,
    repo: Repo,
    format: Annotated[
        str, Query(pattern="^(md|html|json|svg)$", description="md, html, json or svg")
    ] = "html",
) -> Response:
    """The report of a synthesis job: the run's figures, each class found with its
    composition diagram, and the convergence plot (``svg``: the plot alone). While
    the job runs, the figures so far."""
    report = dict(synthesis_job(repo, run_id).report or {})
    report.setdefault("run", run_id)
    report.setdefault("found", [])
    report.setdefault("convergence", [])
    if format == "svg":
        body = convergence_svg(report["convergence"])
    else:
        body = run_report(report, format)
    return Response(body, media_type=RUN_REPORT_TYPES[format])
