"""Dependencies of the routes: the catalogue and its store, the writer check, the list
filters, strict query parameters, and the worker pool that runs CPU work off the
event loop."""

from __future__ import annotations

import hmac
from collections.abc import Callable
from typing import Annotated, Any, TypeVar

import anyio.to_thread
from anyio import CapacityLimiter
from fastapi import Depends, Query, Request
from fastapi.dependencies.models import Dependant
from fastapi.routing import APIRoute
from pydantic import AfterValidator

from catalog.catalogue import Catalogue, DesignFilters
from catalog.errors import InputFormatError, Problem
from catalog.model import text_problem
from catalog.settings import Settings
from catalog.store import Repository
from service.problems import ServiceError

T = TypeVar("T")

#: the largest value an integer filter takes (and a PostgreSQL ``integer`` holds)
MAX_FILTER_INT = 100_000


# The dependencies are coroutines: they read the app's state and the request and never
# block, and a plain function would cost a hop to the thread pool and back for each of
# them on every request (about 0.15 ms a hop, a dozen hops a request).


def _settings(request: Request) -> Settings:
    cfg: Settings = request.app.state.settings
    return cfg


def _catalogue(request: Request) -> Catalogue:
    found: Catalogue = request.app.state.catalogue
    return found


async def settings(request: Request) -> Settings:
    """The service's settings."""
    return _settings(request)


async def catalogue(request: Request) -> Catalogue:
    """The catalogue, opened on start: what the routes that store or search call."""
    return _catalogue(request)


async def repository(request: Request) -> Repository:
    """The catalogue's store: what the routes that only read call."""
    return _catalogue(request).store


async def writer(request: Request) -> None:
    """Writes need the API key when one is set (compared in constant time), and no
    read-only mode."""
    cfg = _settings(request)
    if cfg.read_only:
        raise ServiceError("read-only", 403, "the catalogue is read-only")
    if cfg.api_key:
        given = request.headers.get("x-api-key", "")
        if not hmac.compare_digest(given.encode(), cfg.api_key.encode()):
            raise ServiceError("unauthorized", 401, "a valid X-API-Key is required", "X-API-Key")


async def run_cpu(request: Request, fn: Callable[..., T], *args: Any, **kwargs: Any) -> T:
    """Run ``fn(*args, **kwargs)`` in the service's worker pool (``MANIPCAT_WORKERS``
    threads at most), so parsing, validation and analysis never hold the event loop."""
    limiter: CapacityLimiter = request.app.state.cpu_limiter
    return await anyio.to_thread.run_sync(lambda: fn(*args, **kwargs), limiter=limiter)


# --- strict parameters ---------------------------------------------------------------


def _plain_text(value: str) -> str:
    """Query and path text is text as a document's is: no lone surrogate, no control
    character but tab, line feed and carriage return (PostgreSQL refuses NUL)."""
    wrong = text_problem(value)
    if wrong is not None:
        raise ValueError(wrong)
    return value


Text = Annotated[str, AfterValidator(_plain_text)]
Count = Annotated[int | None, Query(ge=0, le=MAX_FILTER_INT)]


def query_names(dependant: Dependant) -> set[str]:
    """The query parameters a route (or dependency) takes, its dependencies' included."""
    names = {p.alias for p in dependant.query_params}
    for sub in dependant.dependencies:
        names |= query_names(sub)
    return names


async def known_query(request: Request) -> None:
    """Refuse query parameters the route does not take (a typo must not be ignored)."""
    route = request.scope.get("route")
    if not isinstance(route, APIRoute) or not request.query_params:
        return
    known = query_names(route.dependant)
    unknown = sorted(set(request.query_params) - known)
    if unknown:
        raise InputFormatError(
            f"unknown query parameter{'s' if len(unknown) > 1 else ''}: {', '.join(unknown)}",
            [
                Problem(name, f"not a parameter of this route (known: {', '.join(sorted(known))})")
                for name in unknown
            ],
        )


async def design_filters(
    architecture: Annotated[Text | None, Query(max_length=40)] = None,
    legs: Count = None,
    notation: Annotated[Text | None, Query(max_length=300)] = None,
    dof: Count = None,
    dom: Annotated[int | None, Query(ge=0, le=6)] = None,
    motion: Annotated[Text | None, Query(max_length=20)] = None,
    overconstrained: bool | None = None,
    has_geometry: bool | None = None,
    q: Annotated[
        Text | None, Query(max_length=300, description="text in the name or references")
    ] = None,
) -> DesignFilters:
    """The list filters, as the repository's keyword arguments."""
    return DesignFilters(
        architecture=architecture,
        legs=legs,
        notation=notation,
        dof=dof,
        dom=dom,
        motion=motion,
        overconstrained=overconstrained,
        has_geometry=has_geometry,
        text=q,
    )


Repo = Annotated[Repository, Depends(repository)]
Cat = Annotated[Catalogue, Depends(catalogue)]
Filters = Annotated[DesignFilters, Depends(design_filters)]
Config = Annotated[Settings, Depends(settings)]
Write = Depends(writer)
