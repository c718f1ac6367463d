"""Errors as ``application/problem+json`` (RFC 9457), mapped in one place.

Every domain error of the ``catalog`` family becomes a problem document with the
failing fields: ``{"type", "title", "status", "detail", "errors": [{"field",
"message"}], "request_id"}``. Every request carries an id (the client's
``X-Request-ID`` when it gives a sane one, else a new one), echoed in the
``X-Request-ID`` header of the answer and in every problem document. Any other
exception is a fault of the service: :class:`RequestContext` logs it with its
traceback and the request id, and answers a problem+json 500 naming that id.
"""

from __future__ import annotations

import logging
import math
import re
import secrets
from typing import Any

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from starlette.exceptions import HTTPException as StarletteHTTPException
from starlette.types import ASGIApp, Message, Receive, Scope, Send

from catalog.errors import ManipcatError, Problem

log = logging.getLogger("manipcat.service")

#: HTTP status of each domain error kind
STATUS = {
    "invalid-design": 422,
    "invalid-code": 422,
    "invalid-requirement": 422,
    "invalid-input": 400,
    "invalid-query": 400,
    "limit-exceeded": 413,
    "time-budget-exceeded": 503,
    "busy": 503,
    "not-found": 404,
    "conflict": 409,
    "unauthorized": 401,
    "read-only": 403,
    "unsupported-media-type": 415,
    "import-interrupted": 500,
    "not-migrated": 503,
    "scheduler-unavailable": 503,
}

TITLES = {
    400: "Bad request",
    401: "Unauthorized",
    403: "Forbidden",
    404: "Not found",
    405: "Method not allowed",
    409: "Conflict",
    413: "Too large",
    415: "Unsupported media type",
    422: "Invalid input",
    500: "Internal error",
    503: "Unavailable",
}

#: a client's request id is kept when it looks like one
_REQUEST_ID = re.compile(r"[A-Za-z0-9._:-]{1,64}")


class ServiceError(ManipcatError):
    """A service-level refusal (authentication, read-only mode, media type)."""

    def __init__(
        self,
        kind: str,
        status: int,
        message: str,
        field: str = "",
        headers: dict[str, str] | None = None,
    ) -> None:
        super().__init__(message, [Problem(field, message)] if field else [])
        self.kind = kind
        self.status = status
        self.headers = headers or {}


def request_id(request: Request) -> str | None:
    rid: str | None = request.scope.get("state", {}).get("request_id")
    return rid


def problem(
    status: int,
    kind: str,
    detail: str,
    errors: list[dict[str, str]],
    *,
    rid: str | None = None,
    headers: dict[str, str] | None = None,
    extra: dict[str, Any] | None = None,
) -> JSONResponse:
    body: dict[str, Any] = {
        "type": f"/problems/{kind}",
        "title": TITLES.get(status, "Error"),
        "status": status,
        "detail": detail,
        "errors": errors,
        "request_id": rid,
        **(extra or {}),
    }
    return JSONResponse(
        body, status_code=status, media_type="application/problem+json", headers=headers
    )


class RequestContext:
    """ASGI middleware: a request id for every request, and the catch-all for faults.

    An exception that reaches it is logged with its traceback and answered with a
    problem+json 500 (when no answer has started); the server goes on.
    """

    def __init__(self, app: ASGIApp) -> None:
        self.app = app

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        given = dict(scope.get("headers") or []).get(b"x-request-id", b"").decode("latin-1")
        rid = given if _REQUEST_ID.fullmatch(given) else secrets.token_hex(8)
        scope.setdefault("state", {})["request_id"] = rid
        started = False

        async def send_with_id(message: Message) -> None:
            nonlocal started
            if message["type"] == "http.response.start":
                started = True
                headers = list(message.get("headers", []))
                headers.append((b"x-request-id", rid.encode()))
                message = {**message, "headers": headers}
            await send(message)

        try:
            await self.app(scope, receive, send_with_id)
        except Exception:
            log.exception(
                "unexpected error in %s %s (request %s)", scope["method"], scope["path"], rid
            )
            if started:
                raise
            response = problem(
                500,
                "internal",
                f"an unexpected error occurred; it was logged as request {rid}",
                [],
                rid=rid,
            )
            await response(scope, receive, send_with_id)


def allowed_methods(request: Request) -> list[str]:
    """The methods of every route at the request's path (a 405's ``Allow``)."""
    methods: set[str] = set()
    path = request.url.path
    for pattern, route_methods in getattr(request.app.state, "route_methods", ()):
        if pattern.match(path):
            methods |= set(route_methods)
    return sorted(methods)


def install(app: FastAPI) -> None:
    """Register the one handler of the domain family, problem bodies for the rest, and
    the request context with its catch-all."""

    @app.exception_handler(ManipcatError)
    async def domain_error(request: Request, exc: ManipcatError) -> JSONResponse:
        status = getattr(exc, "status", None) or STATUS.get(exc.kind, 400)
        errors = [p.as_dict() for p in exc.problems]
        headers = dict(getattr(exc, "headers", None) or {})
        retry_after = getattr(exc, "retry_after", None)
        if status == 503 and "Retry-After" not in headers:
            headers["Retry-After"] = str(max(1, math.ceil(retry_after or 1)))
        report = getattr(exc, "report", None)
        extra = {"report": report.as_dict()} if report is not None else None
        return problem(
            status,
            exc.kind,
            str(exc),
            errors,
            rid=request_id(request),
            headers=headers,
            extra=extra,
        )

    @app.exception_handler(RequestValidationError)
    async def request_error(request: Request, exc: RequestValidationError) -> JSONResponse:
        errors = []
        for err in exc.errors():
            loc = [str(p) for p in err.get("loc", ()) if p not in ("body", "query", "path")]
            errors.append({"field": ".".join(loc), "message": str(err.get("msg", ""))})
        detail = "; ".join(f"{e['field']}: {e['message']}" for e in errors) or "invalid request"
        return problem(400, "invalid-request", detail, errors, rid=request_id(request))

    @app.exception_handler(StarletteHTTPException)
    async def http_error(request: Request, exc: StarletteHTTPException) -> JSONResponse:
        headers = dict(exc.headers or {})
        if exc.status_code == 405:
            headers["Allow"] = ", ".join(allowed_methods(request))
        return problem(
            exc.status_code, "http", str(exc.detail), [], rid=request_id(request), headers=headers
        )

    app.add_middleware(RequestContext)
