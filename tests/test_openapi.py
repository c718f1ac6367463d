"""The OpenAPI document says what the service does, and the service keeps to it.

schemathesis generates requests from the served spec (the design document's
schema included) against the app under uvicorn, on SQLite and on PostgreSQL, and
checks that no answer is a server error and that every answer conforms to the
spec: its status is declared, its media type and body match the declared ones.
``MANIPCAT_SCHEMATHESIS_EXAMPLES`` sets the examples per operation (default 20:
a few hundred requests per database); ``bench/schemathesis.sh`` runs a large one.
"""

from __future__ import annotations

import json
import os
from collections import Counter
from collections.abc import Iterator
from typing import Any

import httpx
import pytest
import schemathesis
from databases import DatabaseFactory, new_database, postgres_admin
from hypothesis import HealthCheck, settings
from schemathesis.checks import not_a_server_error
from schemathesis.specs.openapi.checks import (
    content_type_conformance,
    response_headers_conformance,
    response_schema_conformance,
    status_code_conformance,
)
from servers import serving

from catalog.settings import Settings
from service.app import create_app

__all__ = ["new_database", "postgres_admin"]

EXAMPLES = int(os.environ.get("MANIPCAT_SCHEMATHESIS_EXAMPLES", "20"))
SPEC = create_app(Settings(database_url="sqlite://", seed_on_start=False)).openapi()
schema = schemathesis.openapi.from_dict(SPEC)
CHECKS = [
    not_a_server_error,
    status_code_conformance,
    content_type_conformance,
    response_headers_conformance,
    response_schema_conformance,
]


@schemathesis.serializer("application/x-ndjson")
def ndjson(_ctx: Any, value: Any) -> dict[str, Any]:
    """JSON Lines bodies: a generated list as one record a line, a string as it is."""
    if isinstance(value, list):
        text = "".join(json.dumps(item) + "\n" for item in value)
    else:
        text = value if isinstance(value, str) else json.dumps(value)
    return {"data": text.encode("utf-8"), "headers": {"content-type": "application/x-ndjson"}}


@pytest.fixture(scope="module")
def served(new_database: DatabaseFactory) -> Iterator[str]:
    """The app on a fresh catalogue holding the seeds, limits kept small and fast."""
    cfg = Settings(
        database_url=new_database(),
        finite_check=False,
        search_time_budget=2.0,
        analysis_time_budget=2.0,
        max_joints=64,
        max_links=64,
    )
    with serving(cfg) as url:
        yield url


def operation(method: str, path: str) -> dict[str, Any]:
    found: dict[str, Any] = SPEC["paths"][path][method]
    return found


def test_every_route_declares_its_answers_and_errors():
    for path, operations in SPEC["paths"].items():
        for method, op in operations.items():
            responses = op["responses"]
            assert any(code.startswith("2") for code in responses), (method, path)
            assert "500" in responses, (method, path)
            for code, response in responses.items():
                if code.startswith(("4", "5")):
                    assert "application/problem+json" in response["content"], (method, path, code)
                if code.startswith("2") and code != "204":
                    content = response.get("content", {})
                    assert content, (method, path, code)
                    for media in content.values():
                        assert media["schema"] not in ({}, {"title": "Response"}), (method, path)
    assert "422" not in str(operation("get", "/designs")["responses"].keys())


def test_bodies_are_declared_with_the_design_document_schema():
    components = SPEC["components"]["schemas"]
    document = components["DesignDocument"]
    assert {"name", "joints", "legs", "notation", "links"} <= set(document["properties"])
    assert document["required"] == ["name"]
    assert document["additionalProperties"] is False
    for path in ("/designs", "/analyze"):
        body = operation("post", path)["requestBody"]["content"]
        assert body["application/json"]["schema"] == {"$ref": "#/components/schemas/DesignDocument"}
        assert "application/yaml" in body
    imports = operation("post", "/designs/import")["requestBody"]["content"]
    assert {"application/json", "application/x-ndjson", "application/yaml"} <= set(imports)
    assert operation("post", "/designs")["responses"]["401"]
    assert operation("post", "/designs")["responses"]["413"]
    assert operation("get", "/designs/{design_id}")["responses"]["404"]
    assert operation("post", "/compare")["responses"]["503"]


def test_a_wrong_method_is_405_with_allow(served: str):
    with httpx.Client(base_url=served) as http:
        answer = http.put("/designs")
    assert answer.status_code == 405
    assert answer.headers["content-type"].startswith("application/problem+json")
    assert set(answer.headers["allow"].replace(" ", "").split(",")) == {"GET", "POST"}


@schema.parametrize()
@settings(
    max_examples=EXAMPLES,
    deadline=None,
    derandomize=True,
    suppress_health_check=list(HealthCheck),
)
def test_generated_requests_get_no_server_error_and_conform(
    case: Any, served: str, sent: Counter[str]
):
    case.call_and_validate(base_url=served, checks=CHECKS, timeout=60)
    sent[f"{case.method} {case.path}"] += 1


@pytest.fixture(scope="module")
def sent() -> Iterator[Counter[str]]:
    """Requests sent per operation, printed at the end (``-s`` shows it)."""
    counts: Counter[str] = Counter()
    yield counts
    print(f"\nschemathesis sent {sum(counts.values())} requests: {dict(sorted(counts.items()))}")
