"""The 3-D view of a design in the web page: Debian's Chromium, driven by Playwright,
against the app served by uvicorn on a seeded SQLite catalogue (as tests/test_web.py)."""

from __future__ import annotations

import os
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import httpx
import pytest
from browsers import api, browser, opened, serve_catalogue
from playwright.sync_api import Browser, Page, expect

__all__ = ["api", "browser"]  # fixtures shared with the other browser tests

#: where the README's screenshots are written when asked (MANIPCAT_README_IMAGES=1);
#: a run of the tests otherwise writes nothing in the checkout
IMAGES = Path(__file__).resolve().parents[1] / "docs" / "images"
WRITE_IMAGES = os.environ.get("MANIPCAT_README_IMAGES") == "1"
#: elementary axes drawn as lines per joint type (an S joint is drawn as its centre)
LINES = {"R": 1, "P": 1, "H": 1, "C": 2, "U": 2, "E": 3, "S": 0}


@pytest.fixture(scope="module")
def base_url(tmp_path_factory: pytest.TempPathFactory) -> Iterator[str]:
    with serve_catalogue(tmp_path_factory, "web") as url:
        yield url


def stored(api: httpx.Client, source_end: str) -> dict[str, Any]:
    """The stored seed design whose source ends with ``source_end``."""
    for item in api.get("/designs", params={"limit": 1000}).json()["items"]:
        record = api.get(f"/designs/{item['id']}").json()
        if record["source"].endswith(source_end):
            return record
    raise AssertionError(source_end)


def expected_lines(document: dict[str, Any]) -> int:
    """Axis lines of a design document, counted from its joints (legs repeated)."""
    if "legs" in document:
        return sum(
            (leg.get("repeat") or {}).get("count", 1) * sum(LINES[j["type"]] for j in leg["joints"])
            for leg in document["legs"]
        )
    return sum(LINES[j["type"]] for j in document["joints"])


def line_coordinates(page: Page, axis: str) -> list[float]:
    coords: list[float] = page.locator(f'g.v3d-axis[data-axis="{axis}"] line').evaluate(
        "l => ['x1', 'y1', 'x2', 'y2'].map(k => +l.getAttribute(k))"
    )
    return coords


def test_the_3prrr_in_3d_turns_highlights_and_moves(
    browser: Browser, base_url: str, api: httpx.Client, tmp_path: Path
):
    record = stored(api, "fig3b_3prrr_translational.yaml")
    assert expected_lines(record["document"]) == 12  # 3 legs of P R R R
    scene = api.get(f"/designs/{record['id']}/scene").json()
    with opened(browser, f"{base_url}/#design={record['id']}") as page:
        svg = page.locator("#detail svg.v3d-svg")
        expect(svg).to_be_visible()
        lines = svg.locator("g.v3d-axis line.axis-line")
        expect(lines).to_have_count(12)
        assert svg.get_attribute("tabindex") == "0"
        assert "3-D view of" in (svg.get_attribute("aria-label") or "")
        # every axis inside the drawing's box
        box = svg.bounding_box()
        assert box is not None
        assert box["width"] <= 1280
        for rect in lines.evaluate_all("ls => ls.map(l => l.getBoundingClientRect().toJSON())"):
            assert box["x"] - 1 <= rect["left"]
            assert rect["right"] <= box["x"] + box["width"] + 1
            assert box["y"] - 1 <= rect["top"]
            assert rect["bottom"] <= box["y"] + box["height"] + 1
        svg.scroll_into_view_if_needed()
        page.screenshot(path=str(tmp_path / "view3d.png"), full_page=False)
        svg.screenshot(path=str(tmp_path / "view3d-svg.png"))
        if WRITE_IMAGES:
            svg.screenshot(path=str(IMAGES / "view3d.png"))  # not in the README yet

        # dragging turns the view: the lines move
        box = svg.bounding_box()
        assert box is not None
        before = line_coordinates(page, "A.J2")
        page.mouse.move(box["x"] + box["width"] / 2, box["y"] + box["height"] / 2)
        page.mouse.down()
        page.mouse.move(box["x"] + box["width"] / 2 + 80, box["y"] + box["height"] / 2 + 30)
        page.mouse.up()
        turned = line_coordinates(page, "A.J2")
        assert turned != before
        # keys turn it too, and 0 resets
        svg.focus()
        page.keyboard.press("ArrowLeft")
        assert line_coordinates(page, "A.J2") != turned
        page.keyboard.press("0")
        assert line_coordinates(page, "A.J2") == pytest.approx(before, abs=0.01)

        # selecting a relation highlights exactly its axes
        relation = next(
            n for n, r in enumerate(scene["relations"]) if r["axes"] == ["A.J1", "B.J1"]
        )
        button = page.locator(f'button.v3d-relation[data-relation="{relation}"]')
        button.click()
        expect(button).to_have_attribute("aria-pressed", "true")
        highlighted = svg.locator("g.v3d-axis.hl").evaluate_all("gs => gs.map(g => g.dataset.axis)")
        assert sorted(highlighted) == ["A.J1", "B.J1"]
        svg.screenshot(path=str(tmp_path / "view3d-relation.png"))
        button.click()
        expect(button).to_have_attribute("aria-pressed", "false")
        page.mouse.move(0, 0)
        expect(svg.locator("g.v3d-axis.hl")).to_have_count(0)

        # the animation moves the axes along the motion, and stops
        start = line_coordinates(page, "A.J3")
        animate = page.get_by_role("button", name="Animate the motion")
        animate.click()
        expect(svg).to_have_attribute("data-animating", "true")
        page.wait_for_timeout(700)
        moving = line_coordinates(page, "A.J3")
        assert moving != start
        svg.screenshot(path=str(tmp_path / "view3d-moving.png"))
        animate.click()
        expect(svg).to_have_attribute("data-animating", "false")
        stopped = line_coordinates(page, "A.J3")
        assert stopped == pytest.approx(start, abs=0.01)
        page.wait_for_timeout(300)
        assert line_coordinates(page, "A.J3") == stopped


def test_the_gough_stewart_draws_its_centres_and_fits_a_narrow_screen(
    browser: Browser, base_url: str, api: httpx.Client, tmp_path: Path
):
    record = stored(api, "gough_stewart_6ups.yaml")
    expected = expected_lines(record["document"])
    assert expected == 18  # six legs of U P S: 2 + 1 lines, the S as its centre
    with opened(browser, f"{base_url}/#design={record['id']}", width=390) as page:
        svg = page.locator("#detail svg.v3d-svg")
        expect(svg.locator("line.axis-line")).to_have_count(expected)
        expect(svg.locator("circle.v3d-centre.v3d-S")).to_have_count(6)
        expect(svg.locator("rect.v3d-centre.v3d-U")).to_have_count(6)
        svg.scroll_into_view_if_needed()
        svg.screenshot(path=str(tmp_path / "view3d-narrow.png"))
        overflow = page.evaluate(
            "() => document.documentElement.scrollWidth - document.documentElement.clientWidth"
        )
        assert overflow <= 0
