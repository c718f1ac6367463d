"""The page's Import and Synthesis views in a browser (Debian's Chromium, driven by
Playwright) against the app served by uvicorn on a seeded SQLite catalogue, with
synthesis runs evaluated in the job's own thread (``synthesis_workers=1``).

Without /usr/bin/chromium these tests fail (they are not skipped), as tests/test_web.py.
"""

from __future__ import annotations

import re
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import httpx
import pytest
import yaml
from browsers import api, browser, opened, serve_catalogue
from playwright.sync_api import Browser, Page, expect

__all__ = ["api", "browser"]  # fixtures shared with the other browser tests

ROOT = Path(__file__).resolve().parents[1]
SEEDS = ROOT / "seeds"
REQUIREMENTS = ROOT / "examples" / "requirements"
#: a synthesis run of 64 evaluations takes a few seconds; the page polls once a second
RUN_TIMEOUT_MS = 90_000


@pytest.fixture(scope="module")
def base_url(tmp_path_factory: pytest.TempPathFactory) -> Iterator[str]:
    with serve_catalogue(tmp_path_factory, "web-runs", synthesis_workers=1) as url:
        yield url


def no_sideways_scroll(page: Page) -> None:
    width = page.evaluate("() => document.documentElement.scrollWidth")
    viewport = page.evaluate("() => window.innerWidth")
    assert width <= viewport, f"the page is {width} px wide in a {viewport} px window"


def seed(name: str, new_name: str) -> dict[str, Any]:
    document: dict[str, Any] = yaml.safe_load((SEEDS / name).read_text(encoding="utf-8"))
    document["name"] = new_name
    return document


def stream_file(tmp_path: Path) -> Path:
    """Three YAML documents: two valid seeds renamed, and one with a joint type 'Q'."""
    bad = seed("planar_3r_arm.yaml", "Imported broken arm")
    bad["joints"][1]["type"] = "Q"
    documents = [
        seed("planar_2r_arm.yaml", "Imported 2R arm"),
        bad,
        seed("scara_rrpr.yaml", "Imported SCARA"),
    ]
    path = tmp_path / "designs.yaml"
    path.write_text(yaml.safe_dump_all(documents, sort_keys=False), encoding="utf-8")
    return path


def figure(page: Page, section: str, role: str) -> str:
    return page.locator(f"#{section} [data-role={role}]").inner_text()


def wait_run(api: httpx.Client, run: str) -> dict[str, Any]:
    deadline = time.monotonic() + RUN_TIMEOUT_MS / 1000
    while time.monotonic() < deadline:
        job: dict[str, Any] = api.get(f"/synthesis/{run}").json()
        if job["status"] in ("done", "failed"):
            return job
        time.sleep(0.2)
    raise AssertionError(f"the run {run} did not finish")


def spherical() -> dict[str, Any]:
    requirement: dict[str, Any] = yaml.safe_load(
        (REQUIREMENTS / "0t3r_spherical.yaml").read_text(encoding="utf-8")
    )
    return requirement


def test_an_import_shows_what_was_stored_and_each_failed_item(
    browser: Browser, base_url: str, api: httpx.Client, tmp_path: Path
):
    before = api.get("/health").json()["designs"]
    path = stream_file(tmp_path)
    with opened(browser, f"{base_url}/#import") as page:
        view = page.locator("#import")
        expect(view.get_by_label("Mode")).to_be_visible()
        view.get_by_label("File").set_input_files(str(path))
        view.get_by_label("Mode").select_option("per-item")
        view.get_by_label("Duplicates").select_option("exact")
        view.get_by_role("button", name="Start the import").click()

        expect(page).to_have_url(re.compile(r"#import=job=[0-9a-f]+$"))
        expect(page.locator("#imp-status")).to_have_text("done")
        assert figure(page, "import", "read") == "3"
        assert figure(page, "import", "stored") == "2"
        assert figure(page, "import", "duplicates") == "0"
        assert figure(page, "import", "failed") == "1"
        rows = page.locator("#imp-error-table tbody tr")
        expect(rows).to_have_count(1)
        cells = rows.first.locator("td").all_inner_texts()
        assert cells[0] == "body#2"  # the second document of the body
        assert cells[1] == "joints[1].type"
        assert "unknown joint type 'Q'" in cells[2]
        job = page.url.rsplit("=", 1)[1]
        page.screenshot(path=str(tmp_path / "import-1280.png"), full_page=True)
        no_sideways_scroll(page)

        # the service stored the two valid documents
        assert api.get("/health").json()["designs"] == before + 2
        names = {d["name"] for d in api.get("/designs", params={"q": "Imported"}).json()["items"]}
        assert names == {"Imported 2R arm", "Imported SCARA"}
        report = api.get(f"/jobs/{job}").json()
        assert (report["stored"], report["failed"]) == (2, 1)

        # all or nothing: the same file stores nothing, and says why
        view.get_by_label("Mode").select_option("all-or-nothing")
        view.get_by_role("button", name="Start the import").click()
        expect(page).not_to_have_url(re.compile(f"job={job}$"))
        expect(page.locator("#imp-status")).to_have_text("failed")
        assert figure(page, "import", "stored") == "0"
        assert figure(page, "import", "failed") == "1"
        expect(page.locator("#imp-outcome")).to_contain_text("Nothing was stored")
        expect(page.locator("#imp-error-table tbody tr td").nth(1)).to_have_text("joints[1].type")
        assert api.get("/health").json()["designs"] == before + 2

        # the back button shows the first job again
        page.go_back()
        expect(page).to_have_url(re.compile(f"#import=job={job}$"))
        expect(page.locator("#imp-status")).to_have_text("done")
        assert figure(page, "import", "stored") == "2"

    # at 400 px: the error table scrolls in its region, the page does not
    with opened(browser, f"{base_url}/#import=job={job}", width=400) as narrow:
        expect(narrow.locator("#imp-error-table tbody tr")).to_have_count(1)
        narrow.screenshot(path=str(tmp_path / "import-400.png"), full_page=True)
        no_sideways_scroll(narrow)


def test_a_synthesis_run_from_the_spherical_example(
    browser: Browser, base_url: str, api: httpx.Client, tmp_path: Path
):
    with opened(browser, f"{base_url}/#synthesis") as page:
        view = page.locator("#synthesis")
        view.get_by_role("button", name="3T0R translational").click()
        expect(view.get_by_label("Motion", exact=True)).to_have_value("3T0R")
        view.get_by_role("button", name="0T3R spherical").click()
        # the example's values (examples/requirements/0t3r_spherical.yaml)
        expect(view.get_by_label("Motion", exact=True)).to_have_value("0T3R")
        expect(view.get_by_label("Qualifier")).to_have_value("spherical")
        expect(view.get_by_label("Joints per leg, least")).to_have_value("3")
        expect(view.get_by_label("Joints per leg, most")).to_have_value("3")
        expect(view.get_by_label("Actuator placement")).to_have_value("base")
        assert view.get_by_label("Identical legs").is_checked()
        checked = [t for t in "RPUSC" if view.locator(f"#syn-type-{t}").is_checked()]
        assert checked == ["R"]
        view.get_by_label("Evaluations").fill("64")
        view.get_by_label("Seed").fill("1")
        with page.expect_request(
            lambda r: r.method == "POST" and r.url.endswith("/synthesis")
        ) as sent:
            view.get_by_role("button", name="Start the run").click()
        body = sent.value.post_data_json
        assert body["requirement"] == {
            k: v for k, v in spherical().items() if k not in ("description",)
        } | {"parasitic_motion_allowed": False}
        assert (body["evaluations"], body["seed"], body["method"]) == (64, 1, "genetic")

        expect(page).to_have_url(re.compile(r"#synthesis=run=[0-9a-f]+$"))
        run = page.url.rsplit("=", 1)[1]
        expect(page.locator("#syn-status")).to_have_text("done", timeout=RUN_TIMEOUT_MS)
        job = api.get(f"/synthesis/{run}").json()
        assert job["evaluated"] == job["total"] == 64
        expect(page.locator("#synthesis [data-role=evaluated]")).to_have_text("64 of 64")
        progress = page.locator("#syn-progress")
        assert progress.evaluate("p => [p.value, p.max]") == [64, 64]
        classes = int(figure(page, "synthesis", "classes"))
        assert classes == job["classes"] >= 1
        assert figure(page, "synthesis", "best") == "0"  # the seeds' 3-RRR meets it
        page.wait_for_function(
            "() => { const img = document.querySelector('#syn-plot-img');"
            " return img && !img.hidden && img.complete && img.naturalWidth > 0; }"
        )
        expect(page.locator("#syn-plot-img")).to_have_attribute("alt", re.compile("64 evaluations"))
        expect(page.locator("#syn-report-html")).to_have_attribute(
            "href", f"/synthesis/{run}/report"
        )
        found = page.locator("#syn-found-table tbody tr")
        expect(found).to_have_count(len(job["report"]["found"]))
        page.screenshot(path=str(tmp_path / "synthesis-1280.png"), full_page=True)
        no_sideways_scroll(page)

        link = found.first.locator("a")
        design = link.get_attribute("data-id")
        assert design in {d["id"] for d in api.get(f"/synthesis/{run}/designs").json()["items"]}
        link.click()
        expect(page).to_have_url(re.compile(f"#design={design}$"))
        expect(page.locator("#detail [data-role=motion]")).to_have_text("0T3R")
        assert page.locator("#detail").evaluate("d => d.getBoundingClientRect().top") < 1000
        page.screenshot(path=str(tmp_path / "synthesis-design.png"))

        # back: the run again
        page.go_back()
        expect(page).to_have_url(re.compile(f"#synthesis=run={run}$"))
        expect(page.locator("#synthesis [data-role=evaluated]")).to_have_text("64 of 64")


def test_a_bad_requirement_shows_the_field_error_by_its_field(
    browser: Browser, base_url: str, tmp_path: Path
):
    with opened(browser, f"{base_url}/#synthesis") as page:
        view = page.locator("#synthesis")
        view.get_by_role("button", name="0T3R spherical").click()
        view.get_by_label("DOM").fill("7")
        view.get_by_label("Evaluations").fill("64")
        view.get_by_role("button", name="Start the run").click()
        error = page.locator("#syn-dom-error")
        expect(error).to_be_visible()
        expect(error).to_contain_text("less than or equal to 6")
        expect(view.get_by_label("DOM")).to_have_attribute("aria-invalid", "true")
        expect(view.get_by_label("DOF")).not_to_have_attribute("aria-invalid", "true")
        expect(page.locator("#syn-errors .problem code")).to_have_text("requirement.dom")
        expect(view.get_by_label("DOM")).to_be_focused()
        assert "run=" not in page.url
        # the error sits right under the field
        field_box = view.get_by_label("DOM").bounding_box()
        error_box = error.bounding_box()
        assert field_box is not None
        assert error_box is not None
        assert 0 <= error_box["y"] - (field_box["y"] + field_box["height"]) < 30
        assert abs(error_box["x"] - field_box["x"]) < 5
        page.screenshot(path=str(tmp_path / "synthesis-error.png"), full_page=True)

        # one of the pair of joints per leg alone is refused before sending
        view.get_by_label("DOM").fill("3")
        view.get_by_label("Joints per leg, most").fill("")
        view.get_by_role("button", name="Start the run").click()
        expect(page.locator("#syn-leg-max-error")).to_contain_text("give the most")
        expect(view.get_by_label("DOM")).not_to_have_attribute("aria-invalid", "true")


def test_the_address_of_a_run_opens_it(
    browser: Browser, base_url: str, api: httpx.Client, tmp_path: Path
):
    body = {"requirement": spherical(), "method": "random", "seed": 2, "evaluations": 32}
    started = api.post("/synthesis", json=body)
    assert started.status_code == 202
    run = started.json()["id"]
    job = wait_run(api, run)
    assert job["status"] == "done"
    with opened(browser, f"{base_url}/#synthesis=run={run}", width=400) as page:
        expect(page.locator("#synthesis-out-title")).to_contain_text(run)
        expect(page.locator("#syn-status")).to_have_text("done")
        expect(page.locator("#synthesis [data-role=evaluated]")).to_have_text("32 of 32")
        expect(page.locator("#syn-summary")).to_contain_text("0T3R spherical")
        expect(page.locator("#syn-summary")).to_contain_text("random, seed 2, 32 evaluations")
        expect(page.locator("#syn-found-table tbody tr")).to_have_count(len(job["report"]["found"]))
        page.reload()
        expect(page.locator("#synthesis-out-title")).to_contain_text(run)
        expect(page.locator("#syn-status")).to_have_text("done")
        assert figure(page, "synthesis", "classes") == str(job["classes"])
        page.wait_for_function(
            "() => { const img = document.querySelector('#syn-plot-img');"
            " return img && !img.hidden && img.naturalWidth > 0; }"
        )
        page.screenshot(path=str(tmp_path / "run-400.png"), full_page=True)
        no_sideways_scroll(page)

        # the run's settings go back into the form
        page.get_by_role("button", name="Copy this run into the form").click()
        view = page.locator("#synthesis")
        expect(view.get_by_label("Method")).to_have_value("random")
        expect(view.get_by_label("Seed")).to_have_value("2")
        expect(view.get_by_label("Evaluations")).to_have_value("32")

        # an unknown run says so
        page.goto(f"{base_url}/#synthesis=run=0000")
        expect(page.locator("#synthesis-out .problem")).to_contain_text("No such synthesis run")


def test_writes_send_the_key_given_in_the_analyser(
    browser: Browser, tmp_path_factory: pytest.TempPathFactory, tmp_path: Path
):
    key = "web-runs-key"
    path = stream_file(tmp_path)
    with (
        serve_catalogue(
            tmp_path_factory, "web-runs-key", synthesis_workers=1, api_key=key, seed_on_start=False
        ) as url,
        opened(browser, f"{url}/#import") as page,
    ):
        view = page.locator("#import")
        expect(view.locator("[data-write-hint]")).to_contain_text("need the catalogue's API key")
        view.get_by_label("File").set_input_files(str(path))
        view.get_by_label("Mode").select_option("per-item")
        view.get_by_role("button", name="Start the import").click()
        expect(page.locator("#imp-errors .problem code")).to_have_text("X-API-Key")
        assert "job=" not in page.url

        page.locator("#imp-errors").get_by_role("button", name="Enter the API key").click()
        expect(page.locator("#api-key")).to_be_focused()
        page.keyboard.type(key)
        expect(view.locator("[data-write-hint]")).to_contain_text("is sent")
        view.get_by_role("button", name="Start the import").click()
        expect(page.locator("#imp-status")).to_have_text("done")
        assert figure(page, "import", "stored") == "2"
        with httpx.Client(base_url=url) as client:
            assert client.get("/health").json()["designs"] == 2
