"""The web page in a browser: Debian's Chromium, driven by Playwright, against the app
served by uvicorn on a seeded SQLite catalogue (the setup is tests/browsers.py).

CI installs the browser with ``apt-get install chromium``; without it these tests fail
(they are not skipped), so that a missing browser is never mistaken for a passing page.
"""

from __future__ import annotations

import json
import re
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import httpx
import pytest
import yaml
from browsers import api, browser, opened, serve_catalogue
from playwright.sync_api import Browser, Locator, Page, Request, expect

__all__ = ["api", "browser"]  # fixtures shared with the other browser tests

SEEDS = Path(__file__).resolve().parents[1] / "seeds"


@pytest.fixture(scope="module")
def base_url(tmp_path_factory: pytest.TempPathFactory) -> Iterator[str]:
    with serve_catalogue(tmp_path_factory, "web") as url:
        yield url


@pytest.fixture
def page(browser: Browser, base_url: str) -> Iterator[Page]:
    with opened(browser, f"{base_url}/") as the_page:
        settled(the_page)
        yield the_page


def settled(page: Page) -> None:
    """Wait until the table has its answer."""
    expect(page.locator("#designs")).to_have_attribute("aria-busy", "false")


def filters(page: Page) -> Locator:
    return page.get_by_role("search", name="Filter the designs")


def table_ids(page: Page) -> list[str]:
    ids: list[str] = page.locator("#designs tbody tr").evaluate_all(
        "rows => rows.map(row => row.dataset.id)"
    )
    return ids


def all_ids(api: httpx.Client, **params: Any) -> list[str]:
    items = api.get("/designs", params={**params, "limit": 1000}).json()["items"]
    return [d["id"] for d in items]


def is_analyze(request: Request) -> bool:
    return request.method == "POST" and request.url.endswith("/analyze")


def test_the_table_lists_every_seed_page_by_page(page: Page, api: httpx.Client):
    first_page = len(table_ids(page))
    assert 0 < first_page < 33  # the rest comes with "more"
    clicks = 0
    while page.locator("#more").is_visible():
        page.get_by_role("button", name="More designs").click()
        settled(page)
        clicks += 1
    assert clicks >= 1
    ids = table_ids(page)
    assert len(ids) == len(set(ids)) == 33
    assert set(ids) == set(all_ids(api))
    expect(page.locator("#list-status")).to_have_text("All 33 designs of the catalogue shown.")


def test_filtering_by_motion_type_shows_what_the_api_returns(page: Page, api: httpx.Client):
    expected = all_ids(api, motion="3T0R")
    assert len(expected) >= 6
    filters(page).get_by_label("Motion type").select_option("3T0R")
    settled(page)
    assert sorted(table_ids(page)) == sorted(expected)
    assert set(page.locator("#designs tbody td.motion").all_inner_texts()) == {"3T0R"}
    report = page.locator("#selection-reports a[data-format=csv]")
    assert "motion=3T0R" in (report.get_attribute("href") or "")

    # the class of the overview gives the same designs, and says so
    filters(page).get_by_label("Motion type").select_option("")
    settled(page)
    page.locator('.chips button[data-facet="motion"][data-value="3T0R"]').click()
    settled(page)
    assert sorted(table_ids(page)) == sorted(expected)
    expect(filters(page).get_by_label("Motion type")).to_have_value("3T0R")
    expect(page.locator('.chips button[data-value="3T0R"]')).to_have_attribute(
        "aria-pressed", "true"
    )


def test_a_class_without_a_filter_lists_its_designs(page: Page, api: httpx.Client):
    tree = api.get("/classes").json()
    redundant = tree["classes"]["actuation"]["redundant"]
    page.locator('.chips button[data-facet="actuation"][data-value="redundant"]').click()
    settled(page)
    assert sorted(table_ids(page)) == sorted(redundant["designs"])
    expect(page.locator("#active-class")).to_be_visible()
    page.get_by_role("button", name="Show all designs").click()
    settled(page)
    assert len(table_ids(page)) > redundant["count"]


def test_a_design_shows_its_figures_and_its_diagram(page: Page, api: httpx.Client):
    puma = api.get("/designs", params={"q": "PUMA 560"}).json()["items"][0]
    page.locator("#designs tbody tr", has_text="PUMA 560").locator("td.motion").click()
    detail = page.locator("#detail")
    expect(detail.locator("#detail-title")).to_have_text("PUMA 560")
    expect(detail.locator(".figures-key dt:text-is('DOF') + dd")).to_have_text("6")
    expect(detail.locator(".figures-key dt:text-is('DOM') + dd")).to_have_text("6")
    expect(detail.locator("[data-role=motion]")).to_have_text("3T3R")
    diagram = detail.locator("img#diagram")
    expect(diagram).to_have_attribute("src", f"/designs/{puma['id']}/diagram.svg")
    page.wait_for_function(
        "() => { const img = document.querySelector('#diagram');"
        " return img !== null && img.complete && img.naturalWidth > 0; }"
    )
    expect(detail.locator("table.relations tbody tr")).to_have_count(5)
    expect(detail.locator("table.sets")).to_contain_text("concurrent")
    assert page.url.endswith(f"#design={puma['id']}")
    expect(page.locator(f'#designs tr[data-id="{puma["id"]}"]')).to_have_attribute(
        "aria-current", "true"
    )

    # the address opens the same design; Escape closes it
    page.reload()
    expect(page.locator("#detail-title")).to_have_text("PUMA 560")
    page.locator("#detail-close").focus()
    page.keyboard.press("Escape")
    expect(page.locator("#detail")).to_be_hidden()


def test_isomorphic_designs_of_the_tripteron(page: Page, api: httpx.Client):
    fig3b = next(
        d
        for d in api.get("/designs", params={"q": "3-PRRR", "limit": 100}).json()["items"]
        if api.get(f"/designs/{d['id']}")
        .json()["source"]
        .endswith("fig3b_3prrr_translational.yaml")
    )
    filters(page).get_by_label("Text in name or references").fill("Tripteron")
    page.keyboard.press("Enter")
    settled(page)
    page.get_by_role("link", name="Tripteron", exact=True).click()
    expect(page.locator("#detail-title")).to_have_text("Tripteron")
    expect(page.get_by_label("Level")).to_have_value("topology")
    page.get_by_role("button", name="Find isomorphic designs").click()
    hits = page.locator("#iso-results li")
    expect(hits).to_have_count(2)
    names = sorted(hits.locator("a").all_inner_texts())
    assert (
        names
        == [fig3b["name"], "Tripteron"]
        == ["3-PRRR translational (Tripteron-like)", "Tripteron"]
    )
    assert fig3b["id"] in hits.evaluate_all("items => items.map(item => item.dataset.id)")

    page.get_by_label("Level").select_option("composition")
    page.get_by_role("button", name="Find isomorphic designs").click()
    expect(page.locator("#iso-results")).to_contain_text("composition level")
    assert hits.count() >= 4  # the four 3-PRRR seeds share their composition


def test_an_invalid_document_shows_the_field(page: Page):
    doc = yaml.safe_load((SEEDS / "planar_2r_arm.yaml").read_text(encoding="utf-8"))
    doc["joints"][0]["type"] = "Q"
    page.get_by_label("Design document").fill(json.dumps(doc, indent=2))
    with page.expect_request(is_analyze) as sent:
        page.get_by_role("button", name="Analyse", exact=True).click()
    assert sent.value.headers["content-type"] == "application/json"
    problem = page.locator("#doc-errors .problem")
    expect(problem).to_be_visible()
    expect(problem.locator("code")).to_have_text("joints[0].type")
    expect(problem).to_contain_text("unknown joint type 'Q'")
    expect(page.get_by_label("Design document")).to_have_attribute("aria-invalid", "true")


def test_a_valid_yaml_document_is_analysed_and_not_stored(page: Page, api: httpx.Client):
    before = api.get("/health").json()["designs"]
    text = (SEEDS / "tsai_3upu.yaml").read_text(encoding="utf-8")
    page.get_by_label("Design document").fill(text)
    expect(page.locator("#doc-format")).to_contain_text("YAML")
    with page.expect_request(is_analyze) as sent:
        page.get_by_role("button", name="Analyse", exact=True).click()
    assert sent.value.headers["content-type"] == "application/yaml"
    result = page.locator("#analysis-out")
    expect(result.locator("h3")).to_have_text("Tsai 3-UPU translational platform")
    expect(result.locator("[data-role=motion]")).to_have_text("3T0R")
    expect(result.locator(".figures-key")).to_contain_text("translational")
    expect(page.locator("#doc-errors")).to_be_empty()
    assert api.get("/health").json()["designs"] == before
    # this catalogue takes writes without a key
    expect(page.locator("#api-key-hint")).to_have_text(
        "This catalogue stores documents without a key."
    )
    expect(page.get_by_role("button", name="Store in the catalogue")).to_be_enabled()


def test_storing_needs_the_key_when_one_is_set(
    browser: Browser, tmp_path_factory: pytest.TempPathFactory
):
    key = "web-test-key"
    with (
        serve_catalogue(tmp_path_factory, "web-key", api_key=key, seed_on_start=False) as url,
        opened(browser, f"{url}/") as page,
    ):
        settled(page)
        expect(page.locator("#list-status")).to_have_text("The catalogue is empty.")
        page.get_by_label("Design document").fill(
            (SEEDS / "scara_rrpr.yaml").read_text(encoding="utf-8")
        )
        expect(page.locator("#api-key-hint")).to_have_text("Storing needs the catalogue's API key.")
        store = page.get_by_role("button", name="Store in the catalogue")
        expect(store).to_be_disabled()

        page.get_by_label(re.compile("API key")).fill("not-the-key")
        expect(store).to_be_enabled()
        store.click()
        expect(page.locator("#doc-errors .problem code")).to_have_text("X-API-Key")
        expect(page.get_by_label(re.compile("API key"))).to_have_attribute("aria-invalid", "true")

        page.get_by_label(re.compile("API key")).fill(key)
        store.click()
        expect(page.locator("#doc-errors .success")).to_contain_text("Stored as SCARA (RRPR)")
        settled(page)
        expect(page.locator("#designs tbody tr")).to_have_count(1)
        store.click()
        expect(page.locator("#doc-errors .success")).to_contain_text("Already in the catalogue")
        with httpx.Client(base_url=url) as client:
            assert client.get("/health").json()["designs"] == 1
