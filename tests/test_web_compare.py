"""The page's Compare and Classes views in a browser (Debian's Chromium, driven by
Playwright) against the app served by uvicorn on a seeded SQLite catalogue, and the
page-wide checks: every view fits 1280 and 400 pixels without a horizontal scroll.

The Tripteron and the paper's Fig. 3b 3-PRRR are isomorphic at the topology level
(the README's ``manipcat find``); Fig. 3a, the 3-PRRR with its legs in orthogonal
planes, has their composition but not their topology.
"""

from __future__ import annotations

import os
import re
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


@pytest.fixture(scope="module")
def base_url(tmp_path_factory: pytest.TempPathFactory) -> Iterator[str]:
    with serve_catalogue(tmp_path_factory, "web-compare") as url:
        yield url


def seed(api: httpx.Client, source_end: str) -> dict[str, Any]:
    """The stored seed read from the file whose name ends with ``source_end``."""
    for item in api.get("/designs", params={"limit": 1000}).json()["items"]:
        record: dict[str, Any] = api.get(f"/designs/{item['id']}").json()
        if str(record["source"]).endswith(source_end):
            return record
    raise AssertionError(f"no seed from {source_end}")


def no_horizontal_scroll(page: Page) -> None:
    widths = page.evaluate(
        "[document.documentElement.scrollWidth, document.documentElement.clientWidth]"
    )
    assert widths[0] <= widths[1], widths


def axis_strokes(page: Page, side: str) -> dict[str, str]:
    """Joint id -> the stroke of its axis line in the 3-D view of ``side``."""
    strokes: dict[str, str] = page.locator(
        f'.compare-side[data-side="{side}"] svg.v3d-svg .v3d-axis line'
    ).evaluate_all(
        "lines => Object.fromEntries(lines.map(l =>"
        " [l.closest('[data-joint]').dataset.joint, l.getAttribute('stroke')]))"
    )
    return strokes


def test_two_designs_of_one_topology_side_by_side(
    browser: Browser, base_url: str, api: httpx.Client, tmp_path: Path
):
    tripteron = seed(api, "tripteron.yaml")
    fig3b = seed(api, "fig3b_3prrr_translational.yaml")
    answer = api.post("/compare", json={"a": tripteron["id"], "b": fig3b["id"]}).json()
    assert answer["topology"] is True
    assert answer["similarity"] == 1.0
    joints = answer["mapping"]["joints"]
    assert len(joints) == 12  # 3 legs of P, R, R, R
    url = f"{base_url}/#compare=a={tripteron['id']}&b={fig3b['id']}"
    with opened(browser, url) as page:
        out = page.locator("#compare-out")
        expect(out.locator("#compare-title")).to_have_text(
            "Tripteron and 3-PRRR translational (Tripteron-like)"
        )
        for level in ("composition", "composition_unactuated", "topology"):
            expect(out.locator(f'tr[data-level="{level}"]')).to_have_attribute("data-equal", "true")
        expect(out.locator('tr[data-level="geometry"]')).to_have_attribute("data-equal", "false")
        expect(out.locator("#compare-similarity")).to_have_text("100 %from graph edit distance")
        rows = out.locator("table.compare-joints tbody tr")
        expect(rows).to_have_count(12)
        shown = rows.evaluate_all("rows => rows.map(r => [r.dataset.a, r.dataset.b])")
        assert dict(shown) == joints
        expect(out.locator(".compare-differences li")).to_have_count(0)

        # both diagrams inline, both 3-D views drawn, every axis coloured by the mapping
        expect(out.locator(".cmp-diagram svg g.joint")).to_have_count(24)
        for side in ("a", "b"):
            svg = out.locator(f'.compare-side[data-side="{side}"] svg.v3d-svg')
            expect(svg).to_have_attribute("data-colouring", "mapping")
            expect(svg.locator(".v3d-axis line")).to_have_count(12)
        strokes_a, strokes_b = axis_strokes(page, "a"), axis_strokes(page, "b")
        assert {strokes_a[ja] for ja in joints} == {strokes_b[jb] for jb in joints.values()}
        assert len(set(strokes_a.values())) == 12
        for ja, jb in joints.items():
            assert strokes_a[ja] == strokes_b[jb], (ja, jb)
        label = out.locator(
            f'.compare-side[data-side="b"] .cmp-diagram g.joint[data-joint="{joints["X.J1"]}"]'
            " text.joint-id"
        )
        expect(label).to_have_attribute("fill", strokes_a["X.J1"])

        # hovering a row picks the pair out in both views; the toggle gives back the legs
        rows.first.hover()
        expect(out.locator('.compare-side[data-side="b"] .v3d-axis.hl')).to_have_count(1)
        page.get_by_role("button", name="Colour the 3-D views by the mapping").click()
        expect(out.locator("svg.v3d-svg[data-colouring=legs]")).to_have_count(2)
        page.get_by_role("button", name="Colour the 3-D views by the mapping").click()
        no_horizontal_scroll(page)
        page.screenshot(path=str(tmp_path / "compare-1280.png"), full_page=True)
        if WRITE_IMAGES:
            # the README's picture: the comparison's head, mapping and both drawings
            page.locator("#compare-out").evaluate("e => e.scrollIntoView({block: 'start'})")
            page.screenshot(path=str(IMAGES / "web.png"))
    with opened(browser, url, width=400) as narrow:
        expect(narrow.locator("table.compare-joints tbody tr")).to_have_count(12)
        expect(narrow.locator("svg.v3d-svg[data-colouring=mapping]")).to_have_count(2)
        no_horizontal_scroll(narrow)
        narrow.screenshot(path=str(tmp_path / "compare-400.png"), full_page=True)


def test_a_pair_of_another_topology_from_the_form_then_back(
    browser: Browser, base_url: str, api: httpx.Client, tmp_path: Path
):
    tripteron = seed(api, "tripteron.yaml")
    fig3a = seed(api, "fig3a_3prrr_zero_mobility.yaml")
    fig3b = seed(api, "fig3b_3prrr_translational.yaml")
    answer = api.post("/compare", json={"a": tripteron["id"], "b": fig3a["id"]}).json()
    assert answer["composition"] is True
    assert answer["topology"] is False
    assert answer["differences"]
    first = f"{base_url}/#compare=a={tripteron['id']}&b={fig3b['id']}"
    with opened(browser, first) as page:
        expect(page.locator("table.compare-joints tbody tr")).to_have_count(12)
        # b by its name, from the form
        page.get_by_label("Design b").fill(fig3a["name"])
        page.get_by_role("button", name="Compare", exact=True).click()
        out = page.locator("#compare-out")
        expect(out.locator('tr[data-level="topology"]')).to_have_attribute("data-equal", "false")
        expect(out.locator('tr[data-level="composition"]')).to_have_attribute("data-equal", "true")
        assert page.url.endswith(f"#compare=a={tripteron['id']}&b={fig3a['id']}")
        messages = out.locator(".compare-differences li").all_inner_texts()
        assert [m.split(" ", 1)[1] for m in messages] == [
            d["message"] for d in answer["differences"]
        ]
        # the similarity of graphs that differ is a time-bounded edit distance: below 1
        # (0 when a loaded machine runs out of its budget first), shown as a
        # percentage of the value the page was given
        value = float(out.locator("#compare-similarity").get_attribute("data-value") or "nan")
        assert 0 <= value < 1
        assert 0 <= answer["similarity"] < 1
        expect(out.locator("#compare-similarity")).to_contain_text(
            f"{round(value * 1000) / 10:g} %"
        )
        # the composition still maps the joints
        expect(out.locator("table.compare-joints tbody tr")).to_have_count(12)
        expect(out.locator(".compare-side svg.v3d-svg")).to_have_count(2)
        no_horizontal_scroll(page)
        page.screenshot(path=str(tmp_path / "compare-differences.png"), full_page=True)

        # the back button shows the first pair again; Escape closes the comparison
        page.go_back()
        expect(out.locator('tr[data-level="topology"]')).to_have_attribute("data-equal", "true")
        expect(out.locator(".compare-differences li")).to_have_count(0)
        out.locator("#compare-title").focus()
        page.keyboard.press("Escape")
        expect(out.locator("#compare-title")).to_have_count(0)
        expect(page.get_by_label("Design a")).to_be_focused()


def test_compare_with_from_a_design_and_a_missing_design(
    browser: Browser, base_url: str, api: httpx.Client
):
    four_bar = seed(api, "fig2a_planar_four_bar.yaml")
    bennett = seed(api, "fig2c_bennett_linkage.yaml")
    with opened(browser, f"{base_url}/#design={four_bar['id']}") as page:
        detail = page.locator("#detail")
        expect(detail.locator("#detail-title")).to_have_text(four_bar["name"])
        detail.get_by_label("Compare with…").fill(bennett["id"])
        detail.get_by_role("button", name="Compare", exact=True).click()
        out = page.locator("#compare-out")
        # the README's comparison: same composition, another topology, J1->J1 ... J4->J4
        expect(out.locator('tr[data-level="composition"]')).to_have_attribute("data-equal", "true")
        expect(out.locator('tr[data-level="topology"]')).to_have_attribute("data-equal", "false")
        rows = out.locator("table.compare-joints tbody tr")
        expect(rows).to_have_count(4)
        assert rows.evaluate_all("rs => rs.map(r => r.dataset.a + '->' + r.dataset.b)") == [
            "J1->J1",
            "J2->J2",
            "J3->J3",
            "J4->J4",
        ]
        expect(out.locator(".compare-differences li").last).to_contain_text(
            "metric 0 metric conditions in a, 5 in b"
        )
    with opened(browser, f"{base_url}/#compare=a={four_bar['id']}&b=000000000000") as page:
        expect(page.locator("#compare-out .problem")).to_contain_text("No such design")


def test_the_class_tree_adds_up_and_a_class_opens_its_members(
    browser: Browser, base_url: str, api: httpx.Client, tmp_path: Path
):
    total = api.get("/health").json()["designs"]
    assert total == 33
    with opened(browser, f"{base_url}/#classes") as page:
        view = page.locator("#classes-tree-view")
        expect(page.locator("#classes-title")).to_be_in_viewport()
        bars = view.locator("svg.chart-motion a")
        expect(bars).to_have_count(10)  # the seeds' ten motion types
        counts = bars.evaluate_all("bars => bars.map(b => Number(b.dataset.count))")
        assert sum(counts) == total
        expect(view.locator("#classes-topology-status")).to_have_text(
            "32 topology classes among 33 designs."
        )
        tree = view.locator("#classes-tree")
        motion_counts = tree.locator(":scope > li > details > summary .count")
        assert sum(int(c) for c in motion_counts.all_inner_texts()) == total
        arch_counts = tree.locator(".ctree-arch > summary .count")
        assert sum(int(c) for c in arch_counts.evaluate_all("n => n.map(x => x.textContent)")) == (
            total
        )
        topo_counts = tree.locator(".ctree-topology .count").evaluate_all(
            "n => n.map(x => Number(x.textContent))"
        )
        assert sum(topo_counts) == total
        # the Tripteron and Fig. 3b share a class: 32 classes, one of 2 designs
        assert sorted(topo_counts)[-2:] == [1, 2]
        assert len(topo_counts) == 32
        sizes = view.locator("svg.chart-sizes .chart-column")
        assert sizes.evaluate_all("c => c.map(x => [x.dataset.size, x.dataset.classes])") == [
            ["1", "31"],
            ["2", "1"],
        ]
        no_horizontal_scroll(page)
        page.locator("#classes").screenshot(path=str(tmp_path / "classes-1280.png"))

        # a bar opens its members: the designs of that motion type
        expected = {
            d["id"]
            for d in api.get("/designs", params={"motion": "3T0R", "limit": 1000}).json()["items"]
        }
        assert len(expected) == 6
        bars.and_(page.locator('[data-motion="3T0R"]')).click()
        panel = page.locator("#class-members")
        expect(panel.locator("#class-members-title")).to_have_text("3T0R: 6 designs")
        ids = panel.locator(".class-member-list li").evaluate_all("l => l.map(x => x.dataset.id)")
        assert set(ids) == expected
        assert page.url.endswith("#classes=motion=3T0R")

        # the tree's topology class of two opens both, with a comparison link
        tree.locator('li[data-motion="3T0R"] > details > summary').click()
        tree.locator('li[data-motion="3T0R"] li[data-architecture="parallel"] summary').click()
        pair = tree.locator('.ctree-topology li:has(.count[data-count="2"]) button')
        expect(pair).to_contain_text("Tripteron")
        pair.click()
        expect(panel.locator("#class-members-title")).to_have_text(
            "3T0R, parallel, one topology class: 2 designs"
        )
        expect(panel.locator(".class-member-list li")).to_have_count(2)
        pair_ids = panel.locator(".class-member-list li").evaluate_all(
            "l => l.map(x => x.dataset.id)"
        )
        link = panel.get_by_role("link", name=re.compile("^compare with "))
        expect(link).to_have_attribute("href", f"#compare=a={pair_ids[0]}&b={pair_ids[1]}")
        page.screenshot(path=str(tmp_path / "classes-members.png"))
        # Escape closes it; the catalogue button filters the table
        panel.locator("#class-members-title").focus()
        page.keyboard.press("Escape")
        expect(panel).to_be_hidden()
        assert page.url.endswith("#classes")
        # back: the class closed, then the motion type opened before it
        page.go_back()
        expect(panel.locator("#class-members-title")).to_contain_text("one topology class")
        page.go_back()
        expect(panel.locator("#class-members-title")).to_have_text("3T0R: 6 designs")
        panel.get_by_role("button", name="Show them in the catalogue").click()
        expect(page.locator("#designs")).to_have_attribute("aria-busy", "false")
        shown = page.locator("#designs tbody tr").evaluate_all("r => r.map(x => x.dataset.id)")
        assert set(shown) == expected
    spherical = api.get("/designs", params={"motion": "0T3R", "architecture": "parallel"})
    assert sorted(d["name"] for d in spherical.json()["items"]) == [
        "Agile Eye",
        "Spherical 3-RRR parallel manipulator",
    ]
    with opened(browser, f"{base_url}/#classes=motion=0T3R&architecture=parallel", 400) as narrow:
        expect(narrow.locator("#class-members-title")).to_have_text("0T3R, parallel: 2 designs")
        no_horizontal_scroll(narrow)
        narrow.locator("#classes").screenshot(path=str(tmp_path / "classes-400.png"))


@pytest.mark.parametrize("width", [1280, 400])
def test_no_view_scrolls_sideways(
    browser: Browser, base_url: str, api: httpx.Client, width: int, tmp_path: Path
):
    gough = seed(api, "gough_stewart_6ups.yaml")
    tripteron = seed(api, "tripteron.yaml")
    views = {
        "catalogue": ("", "#designs[aria-busy=false] tbody tr"),
        "design": (f"#design={gough['id']}", "#detail svg.v3d-svg"),
        "classes": ("#classes", "svg.chart-sizes"),
        "compare": (f"#compare=a={gough['id']}&b={tripteron['id']}", ".compare-side svg.v3d-svg"),
        "analyse": ("#analyse", "#doc-form"),
        "import": ("#import", "#import-view form"),
        "synthesis": ("#synthesis", "#synthesis-view form"),
    }
    with opened(browser, f"{base_url}/", width) as page:
        for name, (fragment, ready) in views.items():
            page.goto(f"{base_url}/{fragment}")
            expect(page.locator(ready).first).to_be_visible()
            no_horizontal_scroll(page)
            if name in ("catalogue", "design", "compare"):
                page.screenshot(path=str(tmp_path / f"{name}-{width}.png"), full_page=True)
        # the catalogue's table fits its region at 1280 (no sideways scroll there either)
        if width == 1280:
            page.goto(f"{base_url}/")
            expect(page.locator("#designs")).to_have_attribute("aria-busy", "false")
            region = page.locator(".table-region").evaluate("r => [r.scrollWidth, r.clientWidth]")
            assert region[0] <= region[1], region


def test_the_keyboard_reaches_the_new_views(browser: Browser, base_url: str):
    with opened(browser, f"{base_url}/") as page:
        expect(page.locator("#designs")).to_have_attribute("aria-busy", "false")
        nav = page.get_by_role("navigation", name="Page sections")
        nav.get_by_role("link", name="Compare").focus()
        page.keyboard.press("Enter")
        assert page.url.endswith("#compare")
        expect(page.get_by_label("Design a")).to_be_focused()
        outline = page.get_by_label("Design a").evaluate("e => getComputedStyle(e).outlineStyle")
        assert outline == "solid"  # the visible focus of :focus-visible
        page.keyboard.press("Tab")
        expect(page.get_by_label("Design b")).to_be_focused()
        page.keyboard.press("Tab")
        expect(page.get_by_role("button", name="Compare", exact=True)).to_be_focused()
        # the empty form says what is missing, by field
        page.keyboard.press("Enter")
        expect(page.locator("#compare-errors li")).to_have_count(2)
        expect(page.get_by_label("Design a")).to_have_attribute("aria-invalid", "true")

        nav.get_by_role("link", name="Classes").focus()
        page.keyboard.press("Enter")
        expect(page.locator("#classes-title")).to_be_focused()
        bar = page.locator("svg.chart-motion a").first
        bar.focus()
        page.keyboard.press("Enter")
        expect(page.locator("#class-members-title")).to_be_focused()
