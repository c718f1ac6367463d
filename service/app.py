"""The FastAPI application: thin routes that parse, call ``catalog``, and return.

Start it with ``manipcat serve`` (or ``uvicorn service.app:create_app --factory``).
A new database is migrated, and filled from ``seeds/`` when empty, on start
(never in read-only mode, which writes nothing). OpenAPI documentation is served
at ``/docs``; the spec at ``/openapi.json`` declares every body, every answer and
every error reply.
"""

from __future__ import annotations

import threading
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager
from typing import Any

from anyio import CapacityLimiter
from fastapi import Depends, FastAPI
from fastapi.openapi.utils import get_openapi
from fastapi.routing import APIRoute
from sqlalchemy import Engine

from catalog import __version__
from catalog.catalogue import Catalogue
from catalog.settings import Settings, load_settings
from catalog.store import Repository, make_engine, seeds_dir, upgrade
from catalog.store.database import require_migrated
from catalog.store.jobs import JobRunner
from service import problems, schemas
from service.deps import known_query
from service.routers import catalogue, designs, queries, synthesis


def create_app(settings: Settings | None = None) -> FastAPI:
    """Build the service for ``settings`` (default: from the environment)."""
    cfg = settings or load_settings()

    @asynccontextmanager
    async def lifespan(app: FastAPI) -> AsyncIterator[None]:
        engine = make_engine(
            cfg.database_url, busy_timeout=cfg.busy_timeout, read_only=cfg.read_only
        )
        try:
            catalogue = open_catalogue(engine, cfg)
            runner = JobRunner(
                catalogue.store, max_workers=cfg.job_workers, max_queued=cfg.job_queue
            )
            app.state.catalogue = catalogue
            app.state.engine = engine
            app.state.jobs = runner
            app.state.cpu_limiter = CapacityLimiter(cfg.workers)
            app.state.stopping = stopping = threading.Event()
            try:
                yield
            finally:
                stopping.set()  # a running synthesis stops at its next evaluation
                runner.shutdown(wait=True, timeout=10)
                catalogue.close()
        finally:
            engine.dispose()

    app = FastAPI(
        title="manipcat",
        version=__version__,
        description="Catalogue and classification of serial and parallel manipulators.",
        lifespan=lifespan,
        dependencies=[Depends(known_query)],
    )
    app.state.settings = cfg
    problems.install(app)
    routers = (designs.router, queries.router, catalogue.router, synthesis.router)
    for router in routers:
        app.include_router(router)
    app.state.route_methods = [
        (route.path_regex, route.methods)
        for router in routers
        for route in router.routes
        if isinstance(route, APIRoute)
    ]

    def openapi() -> dict[str, Any]:
        if app.openapi_schema is None:
            app.openapi_schema = spec(app)
        return app.openapi_schema

    app.openapi = openapi  # type: ignore[method-assign]
    return app


def open_catalogue(engine: Engine, cfg: Settings) -> Catalogue:
    """The catalogue: migrated, swept of the jobs a stopped server left, and seeded
    when empty; in read-only mode only checked, never written."""
    if cfg.read_only:
        require_migrated(engine)
    else:
        upgrade(engine)
    catalogue = Catalogue.of_settings(Repository(engine), cfg)
    if not cfg.read_only:
        catalogue.store.fail_orphaned_jobs()
        if cfg.seed_on_start:
            catalogue.seed(seeds_dir(), only_if_empty=True)
    return catalogue


def spec(app: FastAPI) -> dict[str, Any]:
    """The OpenAPI document: FastAPI's, with the request bodies' schemas, the problem
    replies, and query errors as the service answers them (400, not 422)."""
    out = get_openapi(
        title=app.title, version=app.version, description=app.description, routes=app.routes
    )
    components = out.setdefault("components", {}).setdefault("schemas", {})
    document = schemas.document_schema()
    components.update(document.pop("$defs", {}))
    components["DesignDocument"] = document
    for model in (
        schemas.ProblemDetails,
        schemas.IsomorphismQuery,
        schemas.CompareQuery,
        schemas.SynthesisRequest,
    ):
        found = model.model_json_schema(ref_template="#/components/schemas/{model}")
        components.update(found.pop("$defs", {}))
        components[model.__name__] = found
    components.pop("HTTPValidationError", None)
    components.pop("ValidationError", None)
    for operations in out.get("paths", {}).values():
        for operation in operations.values():
            responses = operation.setdefault("responses", {})
            default_422 = responses.get("422", {})
            if "HTTPValidationError" in str(default_422):
                del responses["422"]
            if operation.get("parameters") and "400" not in responses:
                responses["400"] = schemas.problem_responses(400)[400]
            responses.setdefault("500", schemas.problem_responses(500)[500])
    return out
