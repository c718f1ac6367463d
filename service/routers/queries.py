"""Questions asked of designs: analysis, isomorphism search and comparison."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

from fastapi import APIRouter, Request

from catalog.analysis import analyze
from catalog.errors import InputFormatError, Problem
from catalog.io.documents import load_design
from catalog.isomorphism import compare
from catalog.model import Design
from catalog.settings import Settings
from catalog.store import Repository
from service import schemas
from service.bodies import as_mapping, media_type, parse_body, read_body
from service.deps import Cat, Config, Repo, run_cpu

router = APIRouter(tags=["queries"])


async def document_reader(request: Request, cfg: Settings) -> Callable[[], Mapping[str, Any]]:
    """Read the body (within its size limit) on the event loop; the function returned
    parses it as a JSON or YAML document (a mapping): run it in the worker pool."""
    body = await read_body(request, cfg.max_body_bytes)
    kind = media_type(request)
    return lambda: as_mapping(parse_body(body, kind, cfg.limits), "body")


def design_of(data: Any, field: str, cfg: Settings) -> Design:
    return load_design(as_mapping(data, field), limits=cfg.limits, source=field)


def resolve(repo: Repository, value: Any, field: str, cfg: Settings) -> tuple[Design, str | None]:
    """A design given as a stored design's id or as a document."""
    if isinstance(value, str):
        return repo.get(value).design(), value
    return design_of(value, field, cfg), None


@router.post(
    "/analyze",
    response_model=schemas.Analysis,
    responses=schemas.problem_responses(400, 413, 415, 422, 503),
    openapi_extra=schemas.document_body("a design document (JSON or YAML)"),
)
async def analyze_design(
    request: Request, cfg: Config, characteristic: bool = False
) -> dict[str, Any]:
    """Analyse a design document without storing it (the keys of ``manipcat analyze``)."""
    document = await document_reader(request, cfg)

    def run() -> dict[str, Any]:
        design = design_of(document(), "body", cfg)
        return analyze(design, cfg.mobility_options, characteristic=characteristic)

    return await run_cpu(request, run)


@router.post(
    "/isomorphism",
    response_model=schemas.IsomorphismAnswer,
    responses=schemas.problem_responses(400, 404, 413, 415, 422, 503),
    openapi_extra=schemas.json_body(
        "#/components/schemas/IsomorphismQuery",
        '``{"design": <document>}`` or ``{"design_id": <id>}``, with ``"level"``',
    ),
)
async def isomorphism(request: Request, catalogue: Cat, cfg: Config) -> dict[str, Any]:
    """Stored designs isomorphic to ``{"design": <document>}`` or
    ``{"design_id": <id>}`` at ``"level"`` (composition or topology), with mappings."""
    document = await document_reader(request, cfg)

    def run() -> dict[str, Any]:
        query = schemas.parse_query(schemas.IsomorphismQuery, document())
        if query.design_id is not None:
            design, _ = resolve(catalogue.store, query.design_id, "design_id", cfg)
        elif query.design is not None:
            design = design_of(query.design, "design", cfg)
        else:
            raise InputFormatError(
                "give 'design' (a document) or 'design_id'", [Problem("design", "required")]
            )
        found = catalogue.find(design, query.level, actuation=not query.ignore_actuation)
        return {
            "level": query.level,
            "ignore_actuation": query.ignore_actuation,
            "results": [{"id": r.id, "name": r.name, "mapping": m.as_dict()} for r, m in found],
        }

    return await run_cpu(request, run)


@router.post(
    "/compare",
    response_model=schemas.Comparison,
    responses=schemas.problem_responses(400, 404, 413, 415, 422, 503),
    openapi_extra=schemas.json_body(
        "#/components/schemas/CompareQuery",
        '``{"a": ..., "b": ...}``, each a design document or a stored design\'s id',
    ),
)
async def compare_designs(request: Request, repo: Repo, cfg: Config) -> dict[str, Any]:
    """Compare ``{"a": ..., "b": ...}``, each a document or a stored design's id."""
    document = await document_reader(request, cfg)

    def run() -> dict[str, Any]:
        query = schemas.parse_query(schemas.CompareQuery, document())
        a, a_id = resolve(repo, query.a, "a", cfg)
        b, b_id = resolve(repo, query.b, "b", cfg)
        result = compare(a, b, time_budget=cfg.search_time_budget)
        return {**result, "a": {"id": a_id, "name": a.name}, "b": {"id": b_id, "name": b.name}}

    return await run_cpu(request, run)
