"""The catalogue as a whole: classes, classification reports, health, the web page."""

from __future__ import annotations

import itertools
from pathlib import Path
from typing import Any, Literal

from fastapi import APIRouter, Request
from fastapi.responses import FileResponse, Response, StreamingResponse

from catalog import __version__
from catalog.classify import class_tree, iter_report
from catalog.store import current_revision
from service import schemas
from service.deps import Config, Filters, Repo, run_cpu

router = APIRouter(tags=["catalogue"])

WEB = Path(__file__).resolve().parents[1] / "web"
REPORT_TYPES = {
    "json": "application/json",
    "csv": "text/csv; charset=utf-8",
    "md": "text/markdown; charset=utf-8",
    "html": "text/html; charset=utf-8",
}


@router.get("/classes", response_model=schemas.ClassTree)
async def classes(request: Request, repo: Repo) -> dict[str, Any]:
    """The classes of the catalogue as a tree with counts."""
    tree: dict[str, Any] = await run_cpu(
        request, lambda: class_tree((r.id, r.analysis) for r in repo.iter_all())
    )
    return tree


@router.get(
    "/classes/topology",
    response_model=schemas.TopologyClasses,
    responses=schemas.problem_responses(400),
)
async def topology_classes(request: Request, repo: Repo, filters: Filters) -> dict[str, Any]:
    """The topology classes (isomorphism classes at the topology level, the
    characteristic constraints included) of the designs matching the filters, the
    largest first, each with its members (id, name, notation), oldest first."""

    def grouped() -> dict[str, Any]:
        classes: dict[str, list[dict[str, Any]]] = {}
        total = 0
        for key, ident, name, notation in repo.topology_members(**filters):
            classes.setdefault(key, []).append({"id": ident, "name": name, "notation": notation})
            total += 1
        ordered = sorted(classes.items(), key=lambda item: (-len(item[1]), item[0]))
        return {
            "total": total,
            "classes": [
                {"key": key, "count": len(members), "designs": members} for key, members in ordered
            ],
        }

    result: dict[str, Any] = await run_cpu(request, grouped)
    return result


@router.get(
    "/reports/classification",
    response_class=Response,
    responses={
        200: {
            "description": "the report",
            "content": {
                t.split(";")[0]: {"schema": {"type": "object" if f == "json" else "string"}}
                for f, t in REPORT_TYPES.items()
            },
        },
        **schemas.problem_responses(400, 413, 503),
    },
)
async def classification_report(
    request: Request,
    repo: Repo,
    cfg: Config,
    filters: Filters,
    format: Literal["json", "csv", "md", "html"] = "html",
) -> Response:
    """The classification report of the catalogue or a filtered part, streamed.

    More than ``MANIPCAT_REPORT_MAX_DESIGNS`` designs is 413 (field ``limit``):
    filter the report. The whole catalogue is read, and checked against the limit,
    before the first byte is sent."""
    pieces = iter_report(repo.iter_all(1000, **filters), format, max_designs=cfg.report_max_designs)
    first = await run_cpu(request, next, pieces, "")
    return StreamingResponse(itertools.chain([first], pieces), media_type=REPORT_TYPES[format])


@router.get("/health", response_model=schemas.Health)
def health(request: Request, repo: Repo, cfg: Config) -> dict[str, Any]:
    """The service's state: version, database and its revision, designs stored."""
    engine = request.app.state.engine
    return {
        "status": "ok",
        "version": __version__,
        "database": engine.dialect.name,
        "revision": current_revision(engine),
        "designs": repo.count(),
        "read_only": cfg.read_only,
        "api_key_required": bool(cfg.api_key),
    }


#: the media types of the page's static files (service/web/), by suffix
WEB_TYPES = {".js": "text/javascript; charset=utf-8", ".css": "text/css; charset=utf-8"}


@router.get("/web/{name}", include_in_schema=False)
def web_file(name: str) -> Response:
    """A script or style sheet of the page (``service/web/NAME``); 404 for any other
    name (no folders, no other suffixes)."""
    path = WEB / name
    if "/" in name or name.startswith(".") or path.suffix not in WEB_TYPES or not path.is_file():
        return Response("not found", status_code=404, media_type="text/plain")
    return FileResponse(path, media_type=WEB_TYPES[path.suffix])


@router.get("/", include_in_schema=False)
def page() -> Response:
    index = WEB / "index.html"
    if index.is_file():
        return FileResponse(index, media_type="text/html")
    return Response(
        "<!doctype html><title>manipcat</title><p>See <a href=/docs>/docs</a>.",
        media_type="text/html",
    )
