"""Stored designs: create, list, read, delete, diagram, URDF, bulk import and its jobs."""

from __future__ import annotations

import tempfile
from typing import Annotated, Any

from fastapi import APIRouter, Path, Query, Request
from fastapi.responses import JSONResponse, Response

from catalog.catalogue import Dedup, ImportMode
from catalog.diagram import composition_svg
from catalog.errors import InputFormatError, Problem
from catalog.io.bulk import is_zip, iter_archive, iter_stream, sniff
from catalog.io.urdf import (
    UrdfExport,
    UrdfOptions,
    design_to_urdf,
    parse_configuration,
    read_urdf,
    urdf_document,
)
from catalog.scene import design_scene
from catalog.store import Repository
from service import schemas
from service.bodies import check_media_type, media_type, stream_body
from service.deps import Cat, Config, Filters, Repo, Text, Write, run_cpu
from service.routers.queries import document_reader

router = APIRouter(tags=["designs"])

DesignId = Annotated[Text, Path(max_length=64, description="a stored design's id")]
JobId = Annotated[Text, Path(max_length=64, description="a job's id")]
#: the media types of a URDF body
URDF_TYPES = ("application/xml", "text/xml", "application/urdf+xml")
#: the media types of a zip archive of design files
ARCHIVE_TYPES = ("application/zip", "application/x-zip-compressed")
IMPORT_TYPES = (
    "application/json",
    "application/x-ndjson",
    "application/jsonl",
    "application/yaml",
    "application/x-yaml",
    "text/yaml",
    "text/x-yaml",
    "text/plain",
    "",
    *URDF_TYPES,
    *ARCHIVE_TYPES,
)
#: the import body's declared media types: the design documents', and URDF
IMPORT_BODY: dict[str, Any] = {
    "requestBody": {
        **schemas.IMPORT_BODY["requestBody"],
        "description": "designs as a JSON array, JSON Lines or multi-document YAML, a zip "
        "archive of such files (application/zip), or one robot as URDF (application/xml)",
        "content": {
            **schemas.IMPORT_BODY["requestBody"]["content"],
            "application/xml": {"schema": {"type": "string"}},
            "application/zip": {"schema": {"type": "string", "format": "binary"}},
        },
    }
}


@router.post(
    "/designs",
    status_code=201,
    dependencies=[Write],
    response_model=schemas.CreatedDesign,
    responses={
        200: {"model": schemas.CreatedDesign, "description": "already stored (deduplicated)"},
        **schemas.problem_responses(400, 401, 403, 413, 415, 422, 503),
    },
    openapi_extra=schemas.document_body("a design document (JSON or YAML)"),
)
async def create_design(
    request: Request, catalogue: Cat, cfg: Config, dedup: Dedup = "exact"
) -> JSONResponse:
    """Store a design document (JSON or YAML). With ``dedup`` (default ``exact``)
    a design already stored is not stored again: the answer names it."""
    document = await document_reader(request, cfg)

    def store() -> dict[str, Any]:
        data = document()
        added = catalogue.add(data, source="api", dedup=dedup)
        record = catalogue.store.get(added.id)
        return {
            **record.as_dict(),
            "created": added.duplicate_of is None,
            "duplicate_of": added.duplicate_of,
        }

    out = await run_cpu(request, store)
    return JSONResponse(out, status_code=201 if out["created"] else 200)


@router.get(
    "/designs",
    response_model=schemas.DesignPage,
    responses=schemas.problem_responses(400),
)
def list_designs(
    repo: Repo,
    filters: Filters,
    cursor: Annotated[Text | None, Query(max_length=200)] = None,
    limit: Annotated[int, Query(ge=1, le=1000)] = 50,
) -> dict[str, Any]:
    """Designs matching every filter given, a page at a time (``next_cursor``)."""
    rows, next_cursor = repo.list_summaries(**filters, cursor=cursor, limit=limit)
    return {"items": [r.as_dict() for r in rows], "next_cursor": next_cursor}


@router.get(
    "/designs/{design_id}",
    response_model=schemas.StoredDesign,
    responses=schemas.problem_responses(400, 404),
)
def get_design(design_id: DesignId, repo: Repo) -> dict[str, Any]:
    """A stored design: the document as given, its keys, analysis and classes."""
    return repo.get(design_id).as_dict()


@router.delete(
    "/designs/{design_id}",
    status_code=204,
    dependencies=[Write],
    response_class=Response,
    responses=schemas.problem_responses(400, 401, 403, 404),
)
def delete_design(design_id: DesignId, repo: Repo) -> Response:
    """Delete a stored design."""
    repo.delete(design_id)
    return Response(status_code=204)


@router.get(
    "/designs/{design_id}/diagram.svg",
    response_class=Response,
    responses={
        200: {"content": {"image/svg+xml": {"schema": {"type": "string"}}}},
        **schemas.problem_responses(400, 404),
    },
)
async def diagram(request: Request, design_id: DesignId, repo: Repo) -> Response:
    """The composition diagram (paper Fig. 4-8 style) as SVG."""
    svg = await run_cpu(request, lambda: composition_svg(repo.get(design_id).design()))
    return Response(svg, media_type="image/svg+xml")


@router.get(
    "/designs/{design_id}/scene",
    response_model=schemas.Scene,
    responses=schemas.problem_responses(400, 404, 422),
)
async def design_scene_route(request: Request, design_id: DesignId, repo: Repo) -> JSONResponse:
    """The 3-D scene of a design at its initial configuration (metres, base frame):
    every elementary joint axis, the links, the characteristic relations with the axes
    they involve, and configurations sampled along each mode of the motion. A design
    without geometry is refused (422)."""
    scene = await run_cpu(request, lambda: design_scene(repo.get(design_id).design()))
    return JSONResponse(scene)


def _is_urdf_body(kind: str, first: bytes) -> bool:
    """A URDF body: an XML media type, or an untyped body whose text starts with ``<``."""
    if kind in URDF_TYPES:
        return True
    untyped = kind in ("", "text/plain")
    return untyped and first.lstrip(b"\xef\xbb\xbf \t\r\n").startswith(b"<")


@router.post(
    "/designs/import",
    dependencies=[Write],
    response_model=schemas.ImportReport,
    responses={
        202: {"model": schemas.JobAccepted, "description": "accepted as a job"},
        **schemas.problem_responses(400, 401, 403, 413, 415, 503),
    },
    openapi_extra=IMPORT_BODY,
)
async def import_designs(
    request: Request,
    catalogue: Cat,
    cfg: Config,
    mode: ImportMode = "all-or-nothing",
    dedup: Dedup = "exact",
    background: Annotated[bool, Query(alias="async")] = False,
    end_effector: Annotated[
        Text | None, Query(max_length=200, description="URDF: the end-effector link")
    ] = None,
    configuration: Annotated[
        Text | None,
        Query(
            max_length=4000,
            description="URDF: joint values JOINT=VALUE,... (rad or m), or 'generic'",
        ),
    ] = None,
    keep_branches: Annotated[
        bool, Query(description="URDF: keep the branches that lead nowhere")
    ] = False,
    snap: Annotated[
        float,
        Query(
            ge=0.0,
            le=1.0,
            description="URDF: joint-origin offsets shorter than this (m) read as zero",
        ),
    ] = 0.0,
) -> JSONResponse:
    """Bulk import of a JSON array, JSON Lines (``application/x-ndjson``) or
    multi-document YAML, of a zip archive of such files (``application/zip``: each
    member read by its suffix, positions ``body/member#n``), or of one robot as
    URDF (``application/xml``; its end-effector, configuration and branches as
    ``manipcat import --format urdf`` takes them, docs/URDF.md). With ``async=true``
    it runs as a job (``GET /jobs/{id}``)."""
    kind = media_type(request)
    check_media_type(kind, IMPORT_TYPES)
    spool = tempfile.SpooledTemporaryFile(max_size=8 * 1024 * 1024)  # noqa: SIM115
    try:
        async for chunk in stream_body(request, cfg.max_import_bytes):
            spool.write(chunk)
        spool.seek(0)
        first = spool.read(512)
        archive = kind in ARCHIVE_TYPES or is_zip(first)
        fmt = "yaml" if archive else sniff(request.headers.get("content-type"), first)
        spool.seek(0)
        urdf = not archive and _is_urdf_body(kind, first)
    except BaseException:
        spool.close()
        raise
    given = end_effector is not None or configuration is not None or keep_branches or snap
    if not urdf and given:
        spool.close()
        raise InputFormatError(
            "end_effector, configuration, keep_branches and snap are for a URDF body",
            [Problem("content-type", "give the URDF as application/xml")],
        )
    urdf_items: list[tuple[str, Any]] | None = None
    if urdf:

        def read() -> list[tuple[str, Any]]:
            try:
                values, generic = parse_configuration(configuration or "")
                options = UrdfOptions(
                    end_effector=end_effector,
                    configuration=values,
                    generic=generic,
                    keep_branches=keep_branches,
                    snap=snap,
                )
                # at most four bytes a character: read_urdf bounds the text itself
                data = spool.read(4 * cfg.limits.max_document_text + 1)
                robot = read_urdf(data, source="body", limits=cfg.limits)
                return [("body", urdf_document(robot, options=options, source="body"))]
            finally:
                spool.close()

        urdf_items = await run_cpu(request, read)

    def run(job_id: str | None) -> dict[str, Any]:
        try:
            if urdf_items is not None:
                items = iter(urdf_items)
            elif archive:
                items = iter_archive(spool, "body", limits=cfg.limits)
            else:
                items = iter_stream(spool, fmt, "body", limits=cfg.limits)
            return catalogue.import_items(
                items, mode=mode, dedup=dedup, source="api", job_id=job_id
            ).as_dict()
        finally:
            spool.close()

    if background:
        runner = request.app.state.jobs
        job = catalogue.store.create_job("import")
        try:
            runner.submit(job, lambda: run(job))
        except BaseException:
            spool.close()
            raise
        return JSONResponse({"job": job, "url": f"/jobs/{job}"}, status_code=202)
    return JSONResponse(await run_cpu(request, run, None))


def _urdf_of(repo: Repository, design_id: str, expand: bool) -> UrdfExport:
    return design_to_urdf(repo.get(design_id).design(), expand=expand)


Expand = Annotated[
    bool,
    Query(
        description="write the joints URDF lacks (U, C, E, S closing no loop) as revolute "
        "and prismatic joints through dummy links"
    ),
]


@router.get(
    "/designs/{design_id}/urdf",
    response_class=Response,
    responses={
        200: {"content": {"application/xml": {"schema": {"type": "string"}}}},
        **schemas.problem_responses(400, 404, 422),
    },
)
async def design_urdf(
    request: Request, design_id: DesignId, repo: Repo, expand: Expand = False
) -> Response:
    """A stored design as URDF (``manipcat export --format urdf``); a design with
    closed loops also needs its loop file, ``GET /designs/{id}/urdf/loops``.
    A design URDF cannot express is refused (422) naming the joint."""
    written = await run_cpu(request, _urdf_of, repo, design_id, expand)
    return Response(written.urdf, media_type="application/xml")


@router.get(
    "/designs/{design_id}/urdf/loops",
    response_class=Response,
    responses={
        200: {"content": {"application/yaml": {"schema": {"type": "string"}}}},
        **schemas.problem_responses(400, 404, 422),
    },
)
async def design_urdf_loops(
    request: Request, design_id: DesignId, repo: Repo, expand: Expand = False
) -> Response:
    """The loop file (YAML) of a stored design's URDF: its closed loops as frame
    pairs, its actuated joints and its end-effector (docs/URDF.md)."""
    written = await run_cpu(request, _urdf_of, repo, design_id, expand)
    return Response(written.loops, media_type="application/yaml")


@router.get(
    "/jobs/{job_id}",
    response_model=schemas.Job,
    responses=schemas.problem_responses(400, 404),
)
def get_job(job_id: JobId, repo: Repo) -> dict[str, Any]:
    """A bulk-import job: its status, counts and report."""
    return repo.get_job(job_id).as_dict()
