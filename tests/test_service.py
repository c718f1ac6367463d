"""The REST API through a real HTTP client against the app served by uvicorn, on SQLite
and on PostgreSQL."""

from __future__ import annotations

import io
import json
import time
import xml.etree.ElementTree as ET
import zipfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import httpx
import pytest
import yaml
from databases import DatabaseFactory, new_database, postgres_admin
from servers import serving

from catalog.settings import Settings

__all__ = ["new_database", "postgres_admin"]

SEEDS = Path(__file__).resolve().parents[1] / "seeds"


@contextmanager
def client(settings: Settings) -> Iterator[httpx.Client]:
    """An HTTP client for the app served with ``settings``."""
    with serving(settings) as url, httpx.Client(base_url=url, timeout=60) as http:
        yield http


@pytest.fixture(scope="module")
def database(new_database: DatabaseFactory) -> str:
    return new_database()


@pytest.fixture(scope="module")
def api(database: str) -> Iterator[httpx.Client]:
    with client(Settings(database_url=database, finite_check=False)) as http:
        yield http


def seed_text(stem: str) -> str:
    return (SEEDS / f"{stem}.yaml").read_text(encoding="utf-8")


def seed_doc(stem: str) -> dict[str, Any]:
    data = yaml.safe_load(seed_text(stem))
    assert isinstance(data, dict)
    return data


def renamed(stem: str, name: str) -> dict[str, Any]:
    """A seed with another name and a moved axis: a new design (different hash)."""
    doc = seed_doc(stem)
    doc["name"] = name
    return doc


def problem(response: httpx.Response, status: int) -> dict[str, Any]:
    assert response.status_code == status, response.text
    assert response.headers["content-type"].startswith("application/problem+json")
    body = response.json()
    assert body["status"] == status
    return body


def test_health_and_the_seeded_catalogue(api: httpx.Client):
    health = api.get("/health").json()
    assert health["status"] == "ok"
    assert health["designs"] >= 33
    assert health["revision"]
    assert api.get("/openapi.json").json()["info"]["title"] == "manipcat"
    assert api.get("/docs").status_code == 200


def test_create_get_and_deduplicate(api: httpx.Client):
    yaml_body = seed_text("planar_2r_arm").replace("Planar 2R arm", "2R arm, API copy")
    created = api.post("/designs", content=yaml_body, headers={"content-type": "application/yaml"})
    assert created.status_code == 201, created.text
    body = created.json()
    assert body["created"] is True
    ident = body["id"]
    again = api.post("/designs", content=yaml_body, headers={"content-type": "application/yaml"})
    assert again.status_code == 200
    assert again.json()["duplicate_of"] == ident
    fetched = api.get(f"/designs/{ident}").json()
    assert fetched["name"] == "2R arm, API copy"
    assert fetched["analysis"]["motion"] == "1T1R"
    assert fetched["keys"]["algorithm"] == "canon-1"
    assert fetched["document"]["name"] == "2R arm, API copy"  # the document as given


def test_an_invalid_document_is_refused_with_the_field_and_nothing_is_stored(api: httpx.Client):
    before = api.get("/health").json()["designs"]
    doc = seed_doc("ur5")
    doc["name"] = "broken"
    doc["joints"][2]["axis"]["direction"] = [0, 0, 0]
    body = problem(api.post("/designs", json=doc), 422)
    assert body["errors"][0]["field"] == "joints[2].axis.direction"
    assert "zero" in body["errors"][0]["message"]
    assert api.get("/health").json()["designs"] == before
    problem(
        api.post("/designs", content=b"{not json", headers={"content-type": "application/json"}),
        400,
    )


def test_list_filters_and_cursor_pages(api: httpx.Client):
    translational = api.get("/designs", params={"motion": "3T0R", "limit": 100}).json()["items"]
    names = {d["name"] for d in translational}
    assert "Tripteron" in names
    assert all(d["motion"] == "3T0R" for d in translational)
    parallel = api.get("/designs", params={"architecture": "parallel", "legs": 6}).json()["items"]
    assert {d["notation"] for d in parallel} >= {"6-U_P_S", "6-_R_US"}
    found = api.get("/designs", params={"q": "bennett"}).json()["items"]
    assert [d["name"] for d in found] == ["Bennett linkage"]
    seen: list[str] = []
    cursor = None
    while True:
        params: dict[str, Any] = {"limit": 7}
        if cursor:
            params["cursor"] = cursor
        page = api.get("/designs", params=params).json()
        seen.extend(d["id"] for d in page["items"])
        cursor = page["next_cursor"]
        if cursor is None:
            break
    assert len(seen) == len(set(seen)) == api.get("/health").json()["designs"]
    problem(api.get("/designs", params={"limit": 0}), 400)
    problem(api.get("/designs", params={"cursor": "garbage"}), 400)


def test_not_found_is_a_problem(api: httpx.Client):
    body = problem(api.get("/designs/nosuchdesign"), 404)
    assert "nosuchdesign" in body["detail"]


def test_diagram_is_svg(api: httpx.Client):
    ident = api.get("/designs", params={"q": "PUMA 560"}).json()["items"][0]["id"]
    response = api.get(f"/designs/{ident}/diagram.svg")
    assert response.headers["content-type"].startswith("image/svg+xml")
    root = ET.fromstring(response.text)
    assert root.tag.endswith("svg")


def test_analyze_without_storing(api: httpx.Client):
    before = api.get("/health").json()["designs"]
    result = api.post("/analyze", json=seed_doc("tsai_3upu")).json()
    assert result["notation"] == "3-U_P_U"
    assert (result["dof"], result["dom"], result["motion"]) == (3, 3, "3T0R")
    assert result["motion_qualifier"] == {"type": "translational"}
    assert api.get("/health").json()["designs"] == before
    yaml_result = api.post(
        "/analyze", content=seed_text("scara_rrpr"), headers={"content-type": "application/yaml"}
    ).json()
    assert yaml_result["motion"] == "3T1R"


def test_isomorphism_by_document_and_by_id(api: httpx.Client):
    doc = seed_doc("tripteron")
    doc["name"] = "another Tripteron"
    result = api.post("/isomorphism", json={"design": doc, "level": "topology"}).json()
    names = sorted(r["name"] for r in result["results"])
    assert names == ["3-PRRR translational (Tripteron-like)", "Tripteron"]
    assert all(r["mapping"]["joints"] for r in result["results"])
    ident = api.get("/designs", params={"q": "Tripteron"}).json()["items"][0]["id"]
    by_id = api.post("/isomorphism", json={"design_id": ident, "level": "composition"}).json()
    assert len(by_id["results"]) >= 4  # the four 3-PRRR seeds share their composition
    problem(api.post("/isomorphism", json={"level": "topology"}), 400)
    problem(api.post("/isomorphism", json={"design": doc, "level": "shape"}), 400)


def test_compare_ids_and_documents(api: httpx.Client):
    items = api.get("/designs", params={"q": "3-RRR", "limit": 100}).json()["items"]
    by_name = {d["name"]: d["id"] for d in items}
    planar = next(v for k, v in by_name.items() if k.startswith("Planar 3-RRR"))
    result = api.post("/compare", json={"a": planar, "b": seed_doc("fig5_spherical_3rrr")}).json()
    assert result["composition"] is True
    assert result["topology"] is False
    assert result["geometry"] is False
    assert 0.0 <= result["similarity"] <= 1.0
    assert result["differences"]
    same = api.post("/compare", json={"a": planar, "b": planar}).json()
    assert same["geometry"] is True


def test_classes_and_reports(api: httpx.Client):
    tree = api.get("/classes").json()
    assert tree["total"] == api.get("/health").json()["designs"]
    motion = tree["classes"]["motion"]
    translational = api.get("/designs", params={"motion": "3T0R", "limit": 1000}).json()["items"]
    assert motion["3T0R"]["count"] == len(translational) >= 6
    assert sorted(motion["3T0R"]["designs"]) == sorted(d["id"] for d in translational)
    for fmt, media in (
        ("json", "application/json"),
        ("csv", "text/csv"),
        ("md", "text/markdown"),
        ("html", "text/html"),
    ):
        response = api.get("/reports/classification", params={"format": fmt})
        assert response.status_code == 200
        assert response.headers["content-type"].startswith(media)
    filtered = api.get(
        "/reports/classification", params={"format": "json", "architecture": "serial"}
    ).json()
    serial = api.get("/designs", params={"architecture": "serial", "limit": 1000}).json()
    assert filtered["total"] == len(serial["items"])


def ndjson(docs: list[Any]) -> bytes:
    return b"\n".join(json.dumps(d).encode() for d in docs) + b"\n"


def test_bulk_import_modes_and_idempotence(api: httpx.Client):
    good = [renamed("planar_3r_arm", f"3R arm copy {k}") for k in range(3)]
    bad = seed_doc("planar_3r_arm")
    bad["name"] = "bad arm"
    bad["joints"][1]["type"] = "Q"
    body = ndjson([good[0], bad, good[1], good[2]])
    headers = {"content-type": "application/x-ndjson"}
    before = api.get("/health").json()["designs"]
    strict = api.post("/designs/import", content=body, headers=headers).json()
    assert strict["committed"] is False
    assert strict["stored"] == 0
    assert api.get("/health").json()["designs"] == before
    per_item = api.post(
        "/designs/import", content=body, headers=headers, params={"mode": "per-item"}
    ).json()
    assert per_item["stored"] == 3
    assert per_item["failed"] == 1
    error = per_item["errors"][0]
    assert error["field"].startswith("joints[1].type")
    assert "2" in str(error["position"])  # the second line
    again = api.post(
        "/designs/import", content=body, headers=headers, params={"mode": "per-item"}
    ).json()
    assert again["stored"] == 0
    assert again["duplicates"] == 3
    multi = "---\n".join(yaml.safe_dump(renamed("planar_2r_arm", f"2R yaml {k}")) for k in range(2))
    yaml_import = api.post(
        "/designs/import", content=multi, headers={"content-type": "application/yaml"}
    ).json()
    assert yaml_import["stored"] == 2


def test_bulk_import_of_a_zip_archive_reads_each_member_by_its_suffix(api: httpx.Client):
    """A zip of a YAML file of two documents, a JSON Lines file with one bad record
    and a README (not a design file): the members in the order of their names,
    each document at ``body/member#n`` (``:line`` for JSON Lines)."""
    bad = seed_doc("planar_3r_arm")
    bad["name"] = "zipped bad arm"
    bad["joints"][1]["type"] = "Q"
    two = "---\n".join(yaml.safe_dump(renamed("planar_2r_arm", f"2R zipped {k}")) for k in range(2))
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", zipfile.ZIP_DEFLATED) as archive:
        archive.writestr("b/arms.yaml", two)
        archive.writestr("a/more.jsonl", ndjson([renamed("planar_3r_arm", "3R zipped"), bad]))
        archive.writestr("README.md", "not a design")
    body = buffer.getvalue()
    answer = api.post(
        "/designs/import",
        content=body,
        headers={"content-type": "application/zip"},
        params={"mode": "per-item"},
    )
    assert answer.status_code == 200, answer.text
    report = answer.json()
    assert (report["total"], report["stored"], report["failed"]) == (4, 3, 1)
    [error] = report["errors"]
    assert error["position"] == "body/a/more.jsonl:2"
    assert error["field"].startswith("joints[1].type")
    untyped = api.post("/designs/import", content=body, params={"mode": "per-item"}).json()
    assert (untyped["total"], untyped["stored"], untyped["duplicates"]) == (4, 0, 3)
    broken = api.post(
        "/designs/import", content=body[:40], headers={"content-type": "application/zip"}
    )
    assert broken.status_code == 400
    assert "zip" in broken.json()["detail"]


def test_bulk_import_as_a_job_with_progress(api: httpx.Client):
    docs = [renamed("spherical_wrist", f"wrist {k}") for k in range(5)]
    accepted = api.post(
        "/designs/import",
        json=docs,
        params={"async": "true", "mode": "per-item"},
    )
    assert accepted.status_code == 202
    url = accepted.json()["url"]
    deadline = time.monotonic() + 60
    while True:
        job = api.get(url).json()
        if job["status"] in ("done", "failed") or time.monotonic() > deadline:
            break
        time.sleep(0.1)
    assert job["status"] == "done"
    assert job["stored"] == 5
    assert job["done"] == 5


def test_limits_are_enforced(database: str):
    settings = Settings(
        database_url=database,
        finite_check=False,
        max_body_bytes=4096,
        max_joints=8,
        search_time_budget=1e-9,
        seed_on_start=False,
    )
    with client(settings) as api_:
        big = seed_doc("franka_panda")
        big["description"] = "x" * 5000
        body = problem(api_.post("/analyze", json=big), 413)
        assert body["errors"][0]["field"] == "body"
        too_many = {"name": "long chain", "notation": "RRRRRRRRR"}
        body = problem(api_.post("/analyze", json=too_many), 413)
        assert body["errors"][0]["field"] == "joints"
        body = problem(
            api_.post("/isomorphism", json={"design": seed_doc("ur5"), "level": "topology"}),
            503,
        )
        assert "time budget" in body["detail"]


def test_writes_need_the_api_key_and_read_only_refuses_them(database: str):
    key = "s3cret-key"
    settings = Settings(database_url=database, finite_check=False, api_key=key, seed_on_start=False)
    with client(settings) as api_:
        doc = renamed("planar_2r_arm", "keyed arm")
        body = problem(api_.post("/designs", json=doc), 401)
        assert body["errors"][0]["field"] == "X-API-Key"
        problem(api_.post("/designs", json=doc, headers={"X-API-Key": "wrong"}), 401)
        created = api_.post("/designs", json=doc, headers={"X-API-Key": key})
        assert created.status_code == 201
        ident = created.json()["id"]
        problem(api_.delete(f"/designs/{ident}"), 401)
        assert api_.delete(f"/designs/{ident}", headers={"X-API-Key": key}).status_code == 204
        problem(api_.get(f"/designs/{ident}"), 404)
        assert api_.get("/designs").status_code == 200  # reads need no key
    with client(Settings(database_url=database, read_only=True, seed_on_start=False)) as api_:
        problem(api_.post("/designs", json=renamed("planar_2r_arm", "read-only arm")), 403)
        assert api_.get("/health").json()["read_only"] is True


def test_topology_classes_group_the_designs_by_their_topology_key(api: httpx.Client):
    """GET /classes/topology: every design once, in the class of its topology key,
    the largest classes first; the Tripteron and the paper's Fig. 3b 3-PRRR share
    one (the same topology), the filters narrow it as they narrow GET /designs."""
    answer = api.get("/classes/topology")
    assert answer.status_code == 200, answer.text
    grouped = answer.json()
    assert grouped["total"] == api.get("/health").json()["designs"]
    assert sum(c["count"] for c in grouped["classes"]) == grouped["total"]
    counts = [c["count"] for c in grouped["classes"]]
    assert counts == sorted(counts, reverse=True)
    by_name = {d["name"]: c["key"] for c in grouped["classes"] for d in c["designs"]}
    assert by_name["Tripteron"] == by_name["3-PRRR translational (Tripteron-like)"]
    tripteron = api.get("/designs", params={"q": "Tripteron", "limit": 1}).json()["items"][0]
    assert api.get(f"/designs/{tripteron['id']}").json()["keys"]["topology"] == by_name["Tripteron"]
    serial = api.get("/classes/topology", params={"architecture": "serial"}).json()
    listed = api.get("/designs", params={"architecture": "serial", "limit": 1000}).json()
    assert serial["total"] == len(listed["items"])
