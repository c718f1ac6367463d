"""Hostile input, faults and load through a real HTTP client against the served app,
on SQLite and on PostgreSQL: every refusal is a problem+json naming the field, and
nothing refused is stored."""

from __future__ import annotations

import copy
import hashlib
import json
import logging
import threading
import time
from collections.abc import Iterator
from datetime import UTC, datetime, timedelta
from pathlib import Path
from typing import Any

import anyio
import httpx
import pytest
import yaml
from databases import DatabaseFactory, new_database, postgres_admin
from servers import serving
from sqlalchemy import inspect, text

from catalog.catalogue import Catalogue
from catalog.errors import NotMigratedError
from catalog.settings import Settings
from catalog.store import Repository, make_engine
from service.app import create_app

__all__ = ["new_database", "postgres_admin"]

SEEDS = Path(__file__).resolve().parents[1] / "seeds"


def seed_doc(stem: str) -> dict[str, Any]:
    data = yaml.safe_load((SEEDS / f"{stem}.yaml").read_text(encoding="utf-8"))
    assert isinstance(data, dict)
    return data


def arm(name: str) -> dict[str, Any]:
    doc = seed_doc("planar_2r_arm")
    doc["name"] = name
    return doc


@pytest.fixture(scope="module")
def database(new_database: DatabaseFactory) -> str:
    return new_database()


@pytest.fixture(scope="module")
def api(database: str) -> Iterator[httpx.Client]:
    with (
        serving(Settings(database_url=database, finite_check=False)) as url,
        httpx.Client(base_url=url, timeout=60) as http,
    ):
        yield http


def problem(response: httpx.Response, *statuses: int) -> dict[str, Any]:
    assert response.status_code in statuses, (response.status_code, response.text[:500])
    assert response.headers["content-type"].startswith("application/problem+json")
    body: dict[str, Any] = response.json()
    assert body["status"] == response.status_code
    assert body["request_id"] == response.headers["x-request-id"]
    return body


def fields(body: dict[str, Any]) -> list[str]:
    return [e["field"] for e in body["errors"]]


def count(api: httpx.Client) -> int:
    designs: int = api.get("/health").json()["designs"]
    return designs


# --- 1. magnitudes -------------------------------------------------------------------


def test_a_huge_vector_component_is_refused_naming_it(api: httpx.Client):
    doc = arm("huge arm")
    doc["joints"][1]["axis"]["point"] = [1e200, 0, 0]
    for path in ("/analyze", "/designs"):
        body = problem(api.post(path, json=doc), 422)
        assert "joints[1].axis.point" in fields(body)
    doc["joints"][1]["axis"]["point"] = [0.4, 0, 0]
    doc["joints"][1]["axis"]["direction"] = [0, 1e200, 1e200]
    body = problem(api.post("/analyze", json=doc), 422)
    assert "joints[1].axis.direction" in fields(body)


# --- 2. encodings ------------------------------------------------------------------------


@pytest.mark.parametrize("encoding", ["latin-1", "utf-16"])
@pytest.mark.parametrize("path", ["/designs", "/analyze"])
def test_a_body_that_is_not_utf8_is_400_naming_the_body(api: httpx.Client, path, encoding):
    text = json.dumps(arm("Müller arm é"), ensure_ascii=False)
    before = count(api)
    body = problem(
        api.post(path, content=text.encode(encoding), headers={"content-type": "application/json"}),
        400,
    )
    assert fields(body) == ["body"]
    assert "UTF-8" in body["detail"]
    assert count(api) == before


# --- 3. depth and recursive aliases ----------------------------------------------------


@pytest.mark.parametrize(
    ("text", "media"),
    [
        ("[" * 100_000 + "]" * 100_000, "application/json"),
        ('{"a":' * 100_000 + "1" + "}" * 100_000, "application/json"),
        ("[" * 100_000 + "]" * 100_000, "application/yaml"),
        ("- " * 5_000 + "x", "application/yaml"),
        ("&a [*a]", "application/yaml"),
        ("name: &n x\nmetadata: &m {self: *m}\n", "application/yaml"),
    ],
    ids=["json-array", "json-object", "yaml-flow", "yaml-block", "yaml-self-alias", "yaml-cycle"],
)
def test_deep_or_recursive_documents_are_refused(api: httpx.Client, text, media):
    for path in ("/analyze", "/designs"):
        body = problem(api.post(path, content=text, headers={"content-type": media}), 400, 413)
        assert fields(body)[0].startswith("body"), body


# --- 4. strings that cannot be stored ---------------------------------------------------


def test_lone_surrogates_and_nul_are_refused_before_storing(api: httpx.Client):
    before = count(api)
    raw = json.dumps(arm("surrogate arm"))[:-1] + ', "metadata": {"\\ud800": 1}}'
    body = problem(
        api.post("/designs", content=raw, headers={"content-type": "application/json"}), 400, 422
    )
    assert any(f.startswith("metadata") for f in fields(body)), body
    body = problem(api.post("/designs", json=arm("a\u0000b")), 400, 422)
    assert "name" in fields(body)
    raw = json.dumps(arm("value arm"))[:-1] + ', "metadata": {"note": "x\\udfffy"}}'
    body = problem(
        api.post("/designs", content=raw, headers={"content-type": "application/json"}), 400, 422
    )
    assert "metadata.note" in fields(body)
    assert count(api) == before
    body = problem(api.get("/designs", params={"q": "a\x00b"}), 400)
    assert fields(body) == ["q"]
    problem(api.get("/designs/a%00b"), 400, 404)


# --- 5. integer filters out of range ----------------------------------------------------


@pytest.mark.parametrize(
    ("name", "value"),
    [("dof", "99999999999999999999"), ("dof", "2147483648"), ("legs", "2147483648")],
)
def test_integer_filters_are_bounded(api: httpx.Client, name, value):
    body = problem(api.get("/designs", params={name: value}), 400)
    assert fields(body) == [name]
    body = problem(api.get("/reports/classification", params={name: value}), 400)
    assert fields(body) == [name]


# --- 6. alias bombs and the size after expansion ---------------------------------------


def laughs(levels: int, width: int = 9) -> str:
    lines = ['a0: &a0 "lol"']
    for k in range(1, levels + 1):
        refs = ", ".join([f"*a{k - 1}"] * width)
        lines.append(f"a{k}: &a{k} [{refs}]")
    lines.append(f"name: x\nmetadata: {{bomb: *a{levels}}}")
    return "\n".join(lines) + "\n"


def test_yaml_alias_bombs_are_refused_at_once(api: httpx.Client):
    bomb = laughs(8)
    assert len(bomb) < 600
    before = count(api)
    for path in ("/analyze", "/designs"):
        body = problem(
            api.post(path, content=bomb, headers={"content-type": "application/yaml"}), 400, 413
        )
        assert fields(body)[0].startswith("body")
    imported = api.post(
        "/designs/import",
        content=bomb,
        headers={"content-type": "application/yaml"},
        params={"mode": "per-item"},
    )
    assert imported.status_code in (200, 400, 413), imported.text[:300]
    if imported.status_code == 200:
        assert imported.json()["stored"] == 0
    assert count(api) == before


def test_the_document_size_limit_holds_after_expansion_and_on_import(database: str):
    cfg = Settings(database_url=database, finite_check=False, seed_on_start=False)
    doc = arm("padded arm")
    doc["description"] = "x" * 20_000
    bigger = [copy.deepcopy(doc) for _ in range(2)]
    bigger[1]["name"] = "padded arm 2"
    small = cfg.model_copy(update={"max_document_bytes": 8 * 1024})
    with serving(small) as url, httpx.Client(base_url=url, timeout=60) as http:
        before = count(http)
        body = problem(http.post("/designs", json=doc), 413)
        assert fields(body)[0].startswith("body") or "document" in body["detail"]
        report = http.post("/designs/import", json=bigger, params={"mode": "per-item"})
        assert report.status_code == 200, report.text[:300]
        assert report.json()["stored"] == 0
        assert report.json()["failed"] == 2
        assert count(http) == before


# --- 7. strict types, duplicate keys, unknown parameters -------------------------------


def test_strings_are_not_numbers_and_words_are_not_booleans(api: httpx.Client):
    doc = arm("coerced arm")
    doc["joints"][0]["axis"]["point"] = ["0", 0, 0]
    body = problem(api.post("/designs", json=doc), 422)
    assert fields(body)[0].startswith("joints[0].axis.point")
    doc = arm("coerced arm")
    doc["joints"][0]["actuated"] = "yes"
    body = problem(api.post("/designs", json=doc), 422)
    assert fields(body) == ["joints[0].actuated"]


def test_nan_and_duplicate_keys_are_refused_naming_the_field(api: httpx.Client):
    raw = json.dumps(arm("nan arm"))[:-1] + ', "metadata": {"x": NaN}}'
    body = problem(
        api.post("/designs", content=raw, headers={"content-type": "application/json"}), 400, 422
    )
    assert fields(body)
    assert all(fields(body)), body
    assert any("metadata" in f or f == "body" for f in fields(body))
    raw = '{"name": "one", "name": "two", "notation": "RR"}'
    body = problem(
        api.post("/analyze", content=raw, headers={"content-type": "application/json"}), 400
    )
    assert "name" in body["detail"]


def test_unknown_query_parameters_are_refused(api: httpx.Client):
    body = problem(api.get("/designs", params={"name": "UR5"}), 400)
    assert fields(body) == ["name"]
    body = problem(api.post("/analyze", json=arm("x"), params={"charateristic": "true"}), 400)
    assert fields(body) == ["charateristic"]
    assert api.get("/designs", params={"q": "UR5", "limit": 5}).status_code == 200


def test_an_unknown_body_member_of_a_query_is_refused(api: httpx.Client):
    body = problem(api.post("/isomorphism", json={"design_id": "x", "levle": "topology"}), 400)
    assert "levle" in fields(body)
    body = problem(api.post("/compare", json={"a": 3, "b": "x"}), 400)
    assert fields(body)[0].startswith("a")


# --- the catch-all -----------------------------------------------------------------


def test_an_unexpected_fault_is_a_logged_500_with_a_request_id(
    database: str, monkeypatch: pytest.MonkeyPatch, caplog: pytest.LogCaptureFixture
):
    def broken(self: Repository, **_: Any) -> int:
        raise RuntimeError("disk on fire")

    cfg = Settings(database_url=database, finite_check=False, seed_on_start=False)
    with serving(cfg) as url, httpx.Client(base_url=url, timeout=60) as http:
        monkeypatch.setattr(Repository, "count", broken)
        with caplog.at_level(logging.ERROR, logger="manipcat.service"):
            answer = http.get("/health", headers={"x-request-id": "trace-42"})
        body = problem(answer, 500)
        assert body["request_id"] == "trace-42"
        assert "disk on fire" not in answer.text
        logged = [r for r in caplog.records if "trace-42" in r.getMessage()]
        assert logged
        assert logged[0].exc_info
        assert "disk on fire" in str(logged[0].exc_info[1])
        monkeypatch.undo()
        assert http.get("/health").status_code == 200


# --- work off the event loop -----------------------------------------------------------


def test_parsing_and_analysis_run_off_the_event_loop(
    database: str, monkeypatch: pytest.MonkeyPatch
):
    """While one request's validation is held, the server still answers others."""
    from service.routers import queries

    release = threading.Event()
    entered = threading.Event()
    original = queries.load_design

    def held(*args: Any, **kwargs: Any) -> Any:
        entered.set()
        release.wait(30)
        return original(*args, **kwargs)

    monkeypatch.setattr(queries, "load_design", held)
    cfg = Settings(database_url=database, finite_check=False, seed_on_start=False)
    with serving(cfg) as url, httpx.Client(base_url=url, timeout=5) as http:
        answers: list[int] = []

        def heavy() -> None:
            with httpx.Client(base_url=url, timeout=60) as other:
                answers.append(other.post("/analyze", json=arm("held arm")).status_code)

        worker = threading.Thread(target=heavy)
        worker.start()
        try:
            assert entered.wait(10)
            assert http.get("/health").status_code == 200  # times out if the loop is held
            assert not answers
        finally:
            release.set()
            worker.join(30)
        assert answers == [200]


# --- read-only -------------------------------------------------------------------------


def start_and_stop(cfg: Settings) -> None:
    """Run the app's start-up and shut-down, as a server would."""
    app = create_app(cfg)

    async def cycle() -> None:
        async with app.router.lifespan_context(app):
            pass

    anyio.run(cycle)


def test_read_only_mode_never_writes_on_start(tmp_path: Path):
    missing = tmp_path / "never.db"
    with pytest.raises(NotMigratedError, match="manipcat db upgrade"):
        start_and_stop(Settings(database_url=f"sqlite:///{missing}", read_only=True))
    assert not missing.exists()
    empty = tmp_path / "empty.db"
    empty.touch()
    with pytest.raises(NotMigratedError):
        start_and_stop(Settings(database_url=f"sqlite:///{empty}", read_only=True))
    assert empty.stat().st_size == 0


def test_read_only_mode_serves_reads_and_changes_no_byte(tmp_path: Path):
    path = tmp_path / "catalogue.db"
    url = f"sqlite:///{path}"
    start_and_stop(Settings(database_url=url, finite_check=False))  # migrated and seeded
    before = hashlib.sha256(path.read_bytes()).hexdigest()
    cfg = Settings(database_url=url, read_only=True)
    with serving(cfg) as base, httpx.Client(base_url=base, timeout=60) as http:
        assert http.get("/health").json()["designs"] >= 33
        assert http.get("/designs", params={"limit": 2}).status_code == 200
        problem(http.post("/designs", json=arm("read-only arm")), 403)
        problem(http.post("/designs/import", json=[arm("read-only arm")]), 403)
    assert hashlib.sha256(path.read_bytes()).hexdigest() == before


@pytest.mark.parametrize("new_database", ["postgresql"], indirect=True)
def test_read_only_mode_on_an_empty_postgres_database_writes_nothing(
    new_database: DatabaseFactory,
):
    url = new_database()
    with pytest.raises(NotMigratedError):
        start_and_stop(Settings(database_url=url, read_only=True))
    engine = make_engine(url)
    try:
        assert inspect(engine).get_table_names() == []
    finally:
        engine.dispose()


# --- jobs ------------------------------------------------------------------------------


def test_a_full_job_queue_is_503_with_retry_after(
    new_database: DatabaseFactory, monkeypatch: pytest.MonkeyPatch
):
    release = threading.Event()
    original = Catalogue.import_items

    def held(self: Catalogue, *args: Any, **kwargs: Any) -> Any:
        release.wait(30)
        return original(self, *args, **kwargs)

    monkeypatch.setattr(Catalogue, "import_items", held)
    cfg = Settings(
        database_url=new_database(),
        finite_check=False,
        seed_on_start=False,
        job_workers=1,
        job_queue=1,
    )
    with serving(cfg) as url, httpx.Client(base_url=url, timeout=60) as http:
        try:
            params = {"async": "true", "mode": "per-item"}
            first = http.post("/designs/import", json=[arm("job 1")], params=params)
            second = http.post("/designs/import", json=[arm("job 2")], params=params)
            assert (first.status_code, second.status_code) == (202, 202)
            third = http.post("/designs/import", json=[arm("job 3")], params=params)
            body = problem(third, 503)
            assert body["type"] == "/problems/busy"
            assert int(third.headers["retry-after"]) >= 1
        finally:
            release.set()
        for accepted in (first, second):
            job = wait_for(http, accepted.json()["url"])
            assert (job["status"], job["stored"]) == ("done", 1)


def wait_for(http: httpx.Client, url: str) -> dict[str, Any]:
    deadline = time.monotonic() + 60
    while True:
        job: dict[str, Any] = http.get(url).json()
        if job["status"] in ("done", "failed") or time.monotonic() > deadline:
            return job
        time.sleep(0.05)


def test_a_job_left_running_by_a_dead_server_is_failed_on_start(new_database: DatabaseFactory):
    url = new_database()
    start_and_stop(Settings(database_url=url, seed_on_start=False))
    engine = make_engine(url)
    try:
        repo = Repository(engine)
        job = repo.create_job("import")
        repo.claim_job(job, "elsewhere/ns/1/dead")  # a runner no heartbeat renews
        with engine.begin() as connection:
            connection.execute(
                text("UPDATE jobs SET status = 'running', heartbeat_at = :t WHERE id = :id"),
                {"t": datetime.now(UTC) - timedelta(hours=1), "id": job},
            )
        assert repo.get_job(job).status == "running"
    finally:
        engine.dispose()
    cfg = Settings(database_url=url, seed_on_start=False)
    with serving(cfg) as base, httpx.Client(base_url=base, timeout=60) as http:
        found = http.get(f"/jobs/{job}").json()
    assert found["status"] == "failed"
    assert "interrupted" in found["report"]["error"]


# --- budgets ---------------------------------------------------------------------------


def test_a_report_past_its_limit_is_413_naming_it_and_a_filtered_one_streams(database: str):
    cfg = Settings(database_url=database, finite_check=False, report_max_designs=5)
    with serving(cfg) as url, httpx.Client(base_url=url, timeout=60) as http:
        assert count(http) > 5
        body = problem(http.get("/reports/classification", params={"format": "csv"}), 413)
        assert fields(body) == ["limit"]
        with http.stream(
            "GET",
            "/reports/classification",
            params={"format": "csv", "architecture": "serial", "dof": 2},
        ) as answer:
            assert answer.status_code == 200
            assert "content-length" not in answer.headers  # streamed, not built whole
            text = "".join(answer.iter_text())
        rows = text.strip().splitlines()
        assert rows[0].startswith("id,name,architecture")
        assert 1 <= len(rows) - 1 <= 5


# --- concurrent writers and the key ----------------------------------------------------


def test_eight_concurrent_http_imports_lose_nothing_and_report_everything(
    new_database: DatabaseFactory,
):
    cfg = Settings(database_url=new_database(), finite_check=False, seed_on_start=False)
    with serving(cfg) as url, httpx.Client(base_url=url, timeout=120) as http:
        reports: list[dict[str, Any]] = []

        def writer(k: int) -> None:
            docs = [arm(f"writer {k} arm {j}") for j in range(60)]
            with httpx.Client(base_url=url, timeout=120) as own:
                answer = own.post("/designs/import", json=docs, params={"mode": "per-item"})
            assert answer.status_code == 200, answer.text[:300]
            reports.append(answer.json())

        threads = [threading.Thread(target=writer, args=(k,)) for k in range(8)]
        for thread in threads:
            thread.start()
        for thread in threads:
            thread.join(120)
        assert len(reports) == 8
        assert sum(r["stored"] for r in reports) == 8 * 60
        assert all(r["committed"] and r["failed"] == 0 for r in reports)
        ids = {item["id"] for r in reports for item in r["stored_items"]}
        assert len(ids) == 8 * 60
        assert count(http) == 8 * 60


def test_a_write_without_the_key_is_401_before_its_body_is_read(database: str):
    cfg = Settings(
        database_url=database,
        finite_check=False,
        seed_on_start=False,
        api_key="k3y",
        max_body_bytes=4096,
    )
    with serving(cfg) as url, httpx.Client(base_url=url, timeout=60) as http:
        oversized = b"{" + b" " * 100_000 + b"}"
        for path in ("/designs", "/designs/import"):
            body = problem(
                http.post(path, content=oversized, headers={"content-type": "application/json"}),
                401,
            )
            assert fields(body) == ["X-API-Key"]
