"""Request bodies: read within the size limit, then decoded and parsed safely.

The body is read as bytes and refused past the limit (declared or streamed)
before anything is parsed. Parsing (UTF-8 only; JSON, or YAML by content type)
goes through the library's one safe loader, which bounds nesting depth, YAML
aliases and the size after expansion (docs/DOCUMENTS.md, "Limits").
"""

from __future__ import annotations

from collections.abc import AsyncIterator, Mapping
from typing import Any

from fastapi import Request

from catalog.errors import InputFormatError, Problem
from catalog.io.safe_load import decode_text, load_json, load_yaml
from catalog.limits import Limits
from service.problems import ServiceError

YAML_TYPES = ("application/yaml", "application/x-yaml", "text/yaml", "text/x-yaml")
JSON_TYPES = ("application/json", "application/problem+json", "text/json")
#: media types a document body may carry: JSON, YAML, and the untyped ones (none,
#: ``text/plain``, and curl's ``-d`` default), which are read as JSON, then YAML
DOCUMENT_TYPES = (*JSON_TYPES, *YAML_TYPES, "text/plain", "application/x-www-form-urlencoded", "")


def media_type(request: Request) -> str:
    return (request.headers.get("content-type") or "").split(";")[0].strip().lower()


async def stream_body(request: Request, limit: int) -> AsyncIterator[bytes]:
    """The request body chunk by chunk, refused (413, field ``body``) past ``limit``
    bytes: on the declared ``Content-Length`` before a byte is read, else as it streams."""
    declared = request.headers.get("content-length")
    if declared is not None and declared.isdigit() and int(declared) > limit:
        raise body_too_large(limit)
    size = 0
    async for chunk in request.stream():
        size += len(chunk)
        if size > limit:
            raise body_too_large(limit)
        yield chunk


def body_too_large(limit: int) -> ServiceError:
    return ServiceError("limit-exceeded", 413, f"the body is larger than {limit} bytes", "body")


async def read_body(request: Request, limit: int) -> bytes:
    """The request body, refused past ``limit`` bytes (declared or streamed)."""
    return b"".join([chunk async for chunk in stream_body(request, limit)])


def check_media_type(kind: str, accepted: tuple[str, ...]) -> None:
    if kind not in accepted:
        raise ServiceError(
            "unsupported-media-type",
            415,
            f"the body's media type {kind!r} is not accepted here "
            f"(give {', '.join(t for t in accepted if t)})",
            "content-type",
        )


def parse_body(body: bytes, kind: str, limits: Limits) -> Any:
    """A JSON or YAML body (by media type; JSON, then YAML, when none is given)."""
    check_media_type(kind, DOCUMENT_TYPES)
    text = decode_text(body, "body")
    if not text.strip():
        raise InputFormatError("the body is empty", [Problem("body", "a document is required")])
    if kind in YAML_TYPES:
        return load_yaml(text, limits=limits, source="body")
    if kind in JSON_TYPES:
        return load_json(text, limits=limits, source="body")
    try:
        return load_json(text, limits=limits, source="body")
    except InputFormatError as json_error:
        try:
            return load_yaml(text, limits=limits, source="body")
        except InputFormatError as yaml_error:
            raise (json_error if text.lstrip()[:1] in "{[" else yaml_error) from None


def as_mapping(data: Any, field: str) -> Mapping[str, Any]:
    if not isinstance(data, Mapping):
        raise InputFormatError(
            f"{field} must be an object", [Problem(field, "expected an object (a mapping)")]
        )
    return data
