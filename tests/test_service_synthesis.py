"""Synthesis runs as jobs of the REST API, through a real HTTP client against the app
served by uvicorn, on SQLite and on PostgreSQL."""

from __future__ import annotations

import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import httpx
import pytest
import yaml
from databases import DatabaseFactory, engine, new_database, postgres_admin
from servers import serving
from sqlalchemy import Engine

from catalog.catalogue import Catalogue
from catalog.catalogue.synthesis import parse_run_request, run_synthesis_job
from catalog.settings import Settings
from catalog.store import Repository, make_engine

__all__ = ["engine", "new_database", "postgres_admin"]

ROOT = Path(__file__).resolve().parents[1]
REQUIREMENT = ROOT / "examples" / "requirements" / "0t3r_spherical.yaml"
KEY = "synthesis-key"
WRITE = {"X-API-Key": KEY}
EVALUATIONS = 64


def requirement() -> dict[str, Any]:
    data = yaml.safe_load(REQUIREMENT.read_text(encoding="utf-8"))
    assert isinstance(data, dict)
    return data


@pytest.fixture(scope="module")
def api(new_database: DatabaseFactory) -> Iterator[httpx.Client]:
    """The service on an empty catalogue, evaluating in its own process, with the
    limits of a synthesis lowered (a minute, 1000 evaluations)."""
    settings = Settings(
        database_url=new_database(),
        seed_on_start=False,
        api_key=KEY,
        synthesis_workers=1,
        synthesis_max_budget=60.0,
        synthesis_max_evaluations=1000,
    )
    with serving(settings) as url, httpx.Client(base_url=url, timeout=60) as http:
        yield http


def problem(response: httpx.Response, status: int) -> dict[str, Any]:
    assert response.status_code == status, response.text
    assert response.headers["content-type"].startswith("application/problem+json")
    body = response.json()
    assert body["status"] == status
    return body


def fields(body: dict[str, Any]) -> set[str]:
    return {error["field"] for error in body["errors"]}


def start(api: httpx.Client, **asked: Any) -> dict[str, Any]:
    """POST a run; the accepted job."""
    answer = api.post("/synthesis", json={"requirement": requirement(), **asked}, headers=WRITE)
    assert answer.status_code == 202, answer.text
    job = answer.json()
    assert answer.headers["location"] == f"/synthesis/{job['id']}" == job["url"]
    assert job["kind"] == "synthesis"
    assert job["status"] in ("queued", "running", "done")
    return job


def finished(api: httpx.Client, job_id: str, timeout: float = 60.0) -> dict[str, Any]:
    """Poll the job until it is done or failed (at most ``timeout`` seconds)."""
    deadline = time.monotonic() + timeout
    while True:
        job = api.get(f"/synthesis/{job_id}").json()
        if job["status"] in ("done", "failed"):
            return job
        assert time.monotonic() < deadline, f"the run did not finish: {job}"
        time.sleep(0.1)


def run(api: httpx.Client, **asked: Any) -> dict[str, Any]:
    job = finished(api, start(api, **asked)["id"])
    assert job["status"] == "done", job["report"]
    return job


def keys(job: dict[str, Any]) -> list[str]:
    return [entry["topology_key"] for entry in job["report"]["found"]]


@pytest.fixture(scope="module")
def first(api: httpx.Client) -> dict[str, Any]:
    """A run of 64 evaluations with seed 1 on the empty catalogue."""
    return run(api, evaluations=EVALUATIONS, seed=1)


def test_a_run_finds_stores_and_lists_designs_that_meet_the_requirement(
    api: httpx.Client, first: dict[str, Any]
):
    job = first
    assert job["evaluated"] == job["done"] == job["total"] == EVALUATIONS
    assert job["classes"] >= 1
    assert job["valid"] >= job["classes"]
    assert job["best_distance"] == 0.0
    assert job["seconds"] > 0
    assert job["stored"] == job["classes"]  # the catalogue was empty
    assert job["duplicates"] == 0
    assert job["finished_at"] is not None
    report = job["report"]
    assert report["run"] == job["id"]
    assert (report["method"], report["seed"], report["evaluations"]) == ("genetic", 1, 64)
    assert report["budget"] is None
    assert report["where"] == "local (1 process)"
    assert report["evaluated"] == EVALUATIONS
    assert report["convergence"][-1] == [EVALUATIONS, 0.0, job["classes"]]
    assert len(set(keys(job))) == job["classes"]
    assert all(entry["new"] is True for entry in report["found"])

    listed = api.get(f"/synthesis/{job['id']}/designs").json()
    assert listed["next_cursor"] is None
    items = listed["items"]
    assert sorted(d["id"] for d in items) == sorted(e["design_id"] for e in report["found"])
    for item in items:
        assert item["motion"] == "0T3R"
        assert (item["architecture"], item["legs"], item["dof"]) == ("parallel", 3, 3)
        stored = api.get(f"/designs/{item['id']}").json()
        source = stored["source"]
        assert source["library"] == "manipcat-synthesis"
        assert source["run"] == job["id"]
        assert (source["method"], source["seed"]) == ("genetic", 1)
        assert stored["keys"]["topology"] in keys(job)
        assert stored["document"]["metadata"]["synthesis"]["run"] == job["id"]


def test_the_same_run_again_finds_the_same_classes_and_stores_nothing_new(
    api: httpx.Client, first: dict[str, Any]
):
    before = api.get("/health").json()["designs"]
    again = run(api, evaluations=EVALUATIONS, seed=1)
    assert again["id"] != first["id"]
    assert keys(again) == keys(first)
    assert again["classes"] == first["classes"]
    assert again["stored"] == 0
    assert again["duplicates"] == again["classes"]
    assert all(entry["new"] is False for entry in again["report"]["found"])
    assert api.get("/health").json()["designs"] == before
    # the designs of the second run are those the first stored
    ids = {d["id"] for d in api.get(f"/synthesis/{again['id']}/designs").json()["items"]}
    assert ids == {e["design_id"] for e in first["report"]["found"]}


def test_the_report_of_a_run_has_its_classes_diagrams_and_convergence(
    api: httpx.Client, first: dict[str, Any]
):
    url = f"/synthesis/{first['id']}/report"
    page = api.get(url)
    assert page.status_code == 200
    assert page.headers["content-type"].startswith("text/html")
    assert page.text.count("<svg") == 1 + first["classes"]  # the plot, a diagram a class
    markdown = api.get(url, params={"format": "md"}).text
    assert markdown.count("| 0T3R spherical |") == first["classes"]
    plot = api.get(url, params={"format": "svg"})
    assert plot.headers["content-type"] == "image/svg+xml"
    assert ">64<" in plot.text  # the evaluations axis ends at the run's 64
    record = api.get(url, params={"format": "json"}).json()
    assert record["found"] == first["report"]["found"]
    assert api.get(url, params={"format": "pdf"}).status_code == 400


def test_the_designs_of_a_run_are_filtered_and_paged_as_the_catalogue_is(
    api: httpx.Client, first: dict[str, Any]
):
    url = f"/synthesis/{first['id']}/designs"
    assert api.get(url, params={"dof": 2}).json()["items"] == []
    assert api.get(url, params={"motion": "3T0R"}).json()["items"] == []
    spherical = api.get(url, params={"motion": "0T3R", "legs": 3}).json()["items"]
    assert len(spherical) == first["classes"]
    seen: list[str] = []
    cursor = None
    while True:
        params: dict[str, Any] = {"limit": 1}
        if cursor:
            params["cursor"] = cursor
        page = api.get(url, params=params).json()
        assert len(page["items"]) <= 1
        seen.extend(d["id"] for d in page["items"])
        cursor = page["next_cursor"]
        if cursor is None:
            break
    assert sorted(seen) == sorted(d["id"] for d in spherical)
    assert fields(problem(api.get(url, params={"limit": 0}), 400)) == {"limit"}
    assert fields(problem(api.get(url, params={"dofs": 2}), 400)) == {"dofs"}


def test_a_run_with_a_time_budget_that_stores_nothing(api: httpx.Client):
    job = run(api, budget="0.5s", seed=2, method="random", store=False)
    assert job["total"] is None
    assert job["report"]["budget"] == 0.5
    assert job["report"]["evaluations"] is None
    assert job["report"]["method"] == "random"
    assert job["evaluated"] > 0
    assert job["seconds"] >= 0.5
    assert job["stored"] == job["duplicates"] == 0
    assert all(entry["design_id"] is None for entry in job["report"]["found"])
    assert api.get(f"/synthesis/{job['id']}/designs").json()["items"] == []


def test_bad_requests_name_their_field(api: httpx.Client):
    def post(body: dict[str, Any], status: int, headers: dict[str, str] = WRITE) -> set[str]:
        return fields(problem(api.post("/synthesis", json=body, headers=headers), status))

    wrong = requirement() | {"dom": 2}  # a 0T3R motion has a DOM of 3
    assert post({"requirement": wrong, "evaluations": 8}, 422) == {"requirement.dom"}
    unknown = requirement() | {"colour": "red"}
    assert post({"requirement": unknown, "evaluations": 8}, 422) == {"requirement.colour"}
    assert post({"requirement": requirement(), "budget": "2m"}, 400) == {"budget"}
    assert post({"requirement": requirement(), "budget": 61}, 400) == {"budget"}
    assert post({"requirement": requirement(), "budget": "soon"}, 400) == {"budget"}
    assert post({"requirement": requirement(), "budget": 0}, 400) == {"budget"}
    assert post({"requirement": requirement(), "evaluations": 1001}, 400) == {"evaluations"}
    assert post({"requirement": requirement(), "evaluations": 0}, 400) == {"evaluations"}
    assert post({"requirement": requirement()}, 400) == {"evaluations"}
    body = {"requirement": requirement(), "evaluations": 8, "method": "annealing"}
    assert post(body, 400) == {"method"}
    assert post({"requirement": requirement(), "evaluations": 8, "seed": -1}, 400) == {"seed"}
    assert post({"requirement": requirement(), "evaluations": 8, "seed": True}, 400) == {"seed"}
    assert post({"requirement": requirement(), "evaluations": 8, "runs": 2}, 400) == {"runs"}
    assert post({"evaluations": 8}, 400) == {"requirement"}
    # a request's own fields and its requirement's, all named at once
    assert post({"requirement": wrong}, 400) == {"evaluations", "requirement.dom"}
    assert post({"requirement": requirement(), "evaluations": 8}, 401, {}) == {"X-API-Key"}


def test_unknown_runs_and_other_jobs_are_not_found(api: httpx.Client):
    problem(api.get("/synthesis/nosuchjob"), 404)
    problem(api.get("/synthesis/nosuchjob/designs"), 404)
    accepted = api.post("/designs/import", json=[], params={"async": "true"}, headers=WRITE)
    assert accepted.status_code == 202, accepted.text
    imported = accepted.json()["job"]
    body = problem(api.get(f"/synthesis/{imported}"), 404)
    assert "import" in body["errors"][0]["message"]
    problem(api.get(f"/synthesis/{imported}/designs"), 404)


def test_the_routes_are_in_the_openapi_document(api: httpx.Client):
    spec = api.get("/openapi.json").json()
    post = spec["paths"]["/synthesis"]["post"]
    assert "Location" in post["responses"]["202"]["headers"]
    assert {"401", "422", "503"} <= set(post["responses"])
    body = spec["components"]["schemas"]["SynthesisRequest"]
    assert body["required"] == ["requirement"]
    assert "dof" in spec["components"]["schemas"]["Requirement"]["properties"]
    assert set(spec["paths"]["/synthesis/{run_id}/designs"]["get"]["responses"]) >= {"200", "404"}


def test_a_server_that_stops_fails_its_running_synthesis(new_database: DatabaseFactory):
    url = new_database()
    settings = Settings(database_url=url, seed_on_start=False, synthesis_workers=1)
    with serving(settings) as base, httpx.Client(base_url=base, timeout=60) as http:
        asked = {"requirement": requirement(), "budget": "10m", "store": False}
        job_id = http.post("/synthesis", json=asked).json()["id"]
        deadline = time.monotonic() + 30
        while http.get(f"/synthesis/{job_id}").json()["evaluated"] == 0:
            assert time.monotonic() < deadline
            time.sleep(0.1)
        stopping = time.monotonic()
    assert time.monotonic() - stopping < 10  # the run stopped, not the runner's timeout
    made = make_engine(url)
    try:
        job = Repository(made).get_job(job_id)
    finally:
        made.dispose()
    assert job.status == "failed"
    assert job.report is not None
    assert job.report["error"] == "interrupted: the server stopped before the job finished"
    assert job.report["evaluated"] >= 1
    assert job.report["budget"] == 600.0


class BrokenExecutor:
    """An executor whose workers are lost at the first batch."""

    where = "nowhere"

    def __init__(self) -> None:
        self.closed = False

    def map(self, function: Any, items: Any) -> Any:
        raise RuntimeError("the workers are gone")

    def close(self) -> None:
        self.closed = True


def test_a_run_that_fails_marks_its_job_failed_and_closes_its_executor(engine: Engine):
    catalogue = Catalogue(Repository(engine))
    asked = parse_run_request({"requirement": requirement(), "evaluations": 8}, Settings())
    job_id = catalogue.store.create_job("synthesis", total=8)
    executor = BrokenExecutor()
    with pytest.raises(RuntimeError, match="the workers are gone"):
        run_synthesis_job(catalogue, job_id, asked.spec, options=None, executor=executor)
    assert executor.closed
    job = catalogue.store.get_job(job_id)
    assert (job.status, job.done, job.stored, job.total) == ("failed", 0, 0, 8)
    assert job.report is not None
    assert job.report["error"] == "RuntimeError: the workers are gone"
    assert job.report["run"] == job_id
    assert job.report["where"] == "nowhere"
