"""The report of a synthesis run: the convergence chart (valid SVG, step lines at
the hand-computed positions of a 640 x 320 px chart whose plot is 512 x 236 px) and
the run record as Markdown, JSON and a standalone HTML page.

The records are built by hand around real designs: the seeds' 3-PRRR
translational (Wang & Baron Fig. 3(b)) and Tsai 3-UPU, both 3 DOF 3T0R
translational, analysed by the numeric core, with their real topology keys.
"""

from __future__ import annotations

import copy
import itertools
import json
import xml.etree.ElementTree as ET
from html.parser import HTMLParser
from pathlib import Path
from typing import Any

import pytest

from catalog.analysis import analyze
from catalog.io.documents import load_design, read_documents
from catalog.isomorphism import design_keys
from catalog.synthesis.report import convergence_svg, run_report

SEEDS = Path(__file__).resolve().parents[1] / "seeds"
NS = "{http://www.w3.org/2000/svg}"
CONVERGENCE = [[32, 4.0, 0], [64, 1.0, 0], [96, 0.0, 1], [128, 0.0, 1], [160, 0.0, 2]]
REQUIREMENT = {
    "name": "3T0R translational parallel manipulator",
    "dof": 3,
    "dom": 3,
    "motion": "3T0R",
    "qualifier": "translational",
    "architecture": "parallel",
    "legs": 3,
}


def document(stem: str) -> dict[str, Any]:
    ((_, data),) = list(read_documents(SEEDS / f"{stem}.yaml"))
    assert isinstance(data, dict)
    return data


def found(stem: str, generation: int, evaluation: int, design_id: str | None) -> dict[str, Any]:
    data = document(stem)
    design = load_design(data)
    return {
        "name": data["name"],
        "topology_key": design_keys(design)["topology"],
        "generation": generation,
        "evaluation": evaluation,
        "design_id": design_id,
        "document": data,
        "analysis": analyze(design),
    }


@pytest.fixture(scope="module")
def record() -> dict[str, Any]:
    return {
        "run": "3f2a9c1b7d40",
        "requirement": REQUIREMENT,
        "method": "genetic",
        "seed": 1,
        "evaluations": 160,
        "budget": None,
        "evaluated": 160,
        "valid": 9,
        "classes": 2,
        "best_distance": 0.0,
        "seconds": 10.24,
        "convergence": CONVERGENCE,
        "found": [
            found("fig3b_3prrr_translational", 3, 97, None),
            found("tsai_3upu", 5, 150, "7c1d2e3f4a5b"),
        ],
    }


EMPTY = {
    "run": "0a1b2c3d4e5f",
    "requirement": {"dof": 3, "dom": 3, "motion": "3T0R"},
    "method": "random",
    "seed": 7,
    "evaluations": None,
    "budget": 0.5,
    "evaluated": 0,
    "valid": 0,
    "classes": 0,
    "best_distance": None,
    "seconds": 0.5,
    "convergence": [],
    "found": [],
}


# --- the convergence chart -----------------------------------------------------------


def by_class(root: ET.Element, cls: str) -> list[ET.Element]:
    return [e for e in root.iter() if cls in (e.get("class") or "").split()]


def points(root: ET.Element, cls: str) -> list[tuple[float, float]]:
    (line,) = by_class(root, cls)
    assert line.tag == f"{NS}polyline"
    return [(float(x), float(y)) for x, y in (p.split(",") for p in line.get("points", "").split())]


def texts(root: ET.Element, cls: str) -> list[str]:
    return [e.text or "" for e in by_class(root, cls)]


def plot_box(root: ET.Element) -> tuple[float, float, float, float]:
    (frame,) = by_class(root, "plot")
    x, y = float(frame.get("x", 0)), float(frame.get("y", 0))
    return x, y, x + float(frame.get("width", 0)), y + float(frame.get("height", 0))


def test_the_chart_steps_the_best_distance_and_the_classes_against_the_evaluations() -> None:
    root = ET.fromstring(convergence_svg(CONVERGENCE))
    assert root.tag == f"{NS}svg"
    assert (root.get("width"), root.get("height")) == ("640", "320")
    x0, y0, x1, y1 = plot_box(root)
    assert (x1 - x0, y1 - y0) == (512, 236)
    distance = points(root, "best-distance")
    classes = points(root, "classes-found")
    # a step line: each of the 5 points, and a corner before each of the last 4
    assert len(distance) == len(classes) == 2 * len(CONVERGENCE) - 1
    assert sorted({x for x, _ in distance}) == sorted({x for x, _ in classes})
    xs = [distance[2 * i][0] for i in range(len(CONVERGENCE))]
    # evaluations from 0 (left edge) to the last count, 160 (right edge): 3.2 px each
    assert xs == pytest.approx([x0 + 3.2 * e for e, _, _ in CONVERGENCE])
    assert xs[-1] == x1
    # best distance 0..4 on the left axis (ticks 0 1 2 3 4), 59 px a unit
    assert [y for _, y in distance[::2]] == pytest.approx([y0, y1 - 59, y1, y1, y1])
    assert distance[1] == (xs[1], y0)  # 4.0 holds until 64 evaluations, then drops
    assert texts(root, "distance-tick") == ["0", "1", "2", "3", "4"]
    # classes 0..2 on the right axis, 118 px a class
    assert [y for _, y in classes[::2]] == pytest.approx([y1, y1, y1 - 118, y1 - 118, y0])
    assert texts(root, "classes-tick") == ["0", "1", "2"]
    # round ticks every 25 evaluations (80 px, the least room), 150 left out for
    # being 32 px from the last count's label (40 px is half the least room)
    assert texts(root, "x-tick") == ["0", "25", "50", "75", "100", "125", "160"]
    labels = texts(root, "axis-label") + texts(root, "legend-label")
    assert labels == [
        "evaluations",
        "best distance",
        "classes found",
        "best distance",
        "classes found",
    ]
    assert not root.findall(f".//{NS}script")
    assert not root.findall(f".//{NS}title")
    assert not any(
        e.get("href") or e.get("{http://www.w3.org/1999/xlink}href") for e in root.iter()
    )


def test_a_chart_without_evaluations_says_so() -> None:
    root = ET.fromstring(convergence_svg([]))
    assert texts(root, "empty") == ["no evaluations"]
    assert not root.findall(f".//{NS}polyline")


def test_a_single_point_is_a_dot_at_the_end_of_the_axis() -> None:
    root = ET.fromstring(convergence_svg([[32, 2.0, 0]]))
    _, y0, x1, y1 = plot_box(root)
    assert points(root, "best-distance") == [(x1, y0)]
    assert points(root, "classes-found") == [(x1, y1)]
    (dot,) = by_class(root, "best-distance-last")
    assert (float(dot.get("cx", 0)), float(dot.get("cy", 0))) == (x1, y0)
    assert texts(root, "x-tick")[-1] == "32"


def test_distances_all_zero_still_span_an_axis() -> None:
    root = ET.fromstring(convergence_svg([[32, 0.0, 1], [64, 0.0, 1]]))
    _, y0, _, y1 = plot_box(root)
    assert [y for _, y in points(root, "best-distance")] == [y1, y1, y1]
    # 0..1 in steps of 0.2; one class on a 0..1 axis
    assert texts(root, "distance-tick") == ["0", "0.2", "0.4", "0.6", "0.8", "1"]
    assert [y for _, y in points(root, "classes-found")] == [y0, y0, y0]
    assert texts(root, "x-tick") == ["0", "10", "20", "30", "40", "50", "64"]


def test_large_counts_are_grouped_and_spaced() -> None:
    svg = convergence_svg([[400_000, 2.5, 0], [800_000, 0.5, 17], [1_200_000, 0.0, 25]])
    root = ET.fromstring(svg)
    labels = texts(root, "x-tick")
    assert labels == ["0", "200,000", "400,000", "600,000", "800,000", "1,000,000", "1,200,000"]
    xs = [float(e.get("x", 0)) for e in by_class(root, "x-tick")]
    assert min(b - a for a, b in itertools.pairwise(xs)) >= 80
    assert texts(root, "classes-tick") == ["0", "5", "10", "15", "20", "25"]
    assert texts(root, "distance-tick") == ["0", "0.5", "1", "1.5", "2", "2.5"]


def test_a_chart_too_small_for_its_plot_is_refused() -> None:
    with pytest.raises(ValueError, match="no room"):
        convergence_svg(CONVERGENCE, width=150)
    root = ET.fromstring(convergence_svg(CONVERGENCE, width=900, height=400))
    x0, y0, x1, y1 = plot_box(root)
    assert (x1 - x0, y1 - y0) == (772, 316)


# --- the report ----------------------------------------------------------------------


def table_rows(text: str, heading: str) -> list[list[str]]:
    """The body rows of the Markdown table after ``heading``."""
    lines = text.splitlines()
    start = lines.index(heading)
    rows = []
    for line in lines[start + 1 :]:
        if line.startswith("## "):
            break
        if line.startswith("| ") and not line.startswith("| ---"):
            rows.append([c.strip() for c in line.strip("|").split(" | ")])
    return rows[1:]  # the head row off


def test_markdown_lists_the_run_and_one_row_per_class(record: dict[str, Any]) -> None:
    text = run_report(record, "md")
    assert text.startswith("# 3T0R translational parallel manipulator\n")
    assert "Requirement: DOF 3, DOM 3, motion 3T0R translational." in text
    run = table_rows(text, "Requirement: DOF 3, DOM 3, motion 3T0R translational.")
    assert run == [
        ["3f2a9c1b7d40", "genetic", "1", "160 evaluations", "160", "9", "2", "0", "10.2"]
    ]
    rows = table_rows(text, "## Classes found (2)")
    prrr, upu = record["found"]
    assert rows == [
        [
            "1",
            "3-PRRR translational (Tripteron-like)",
            "3T0R translational",
            "3",
            "3",
            "3",
            "97",
            f"`{prrr['topology_key'].rsplit(':', 1)[1][:12]}`",
            "",
        ],
        [
            "2",
            upu["name"],
            "3T0R translational",
            "3",
            "3",
            "5",
            "150",
            f"`{upu['topology_key'].rsplit(':', 1)[1][:12]}`",
            "`7c1d2e3f4a5b`",
        ],
    ]
    assert rows[0][7] != rows[1][7]


def test_markdown_reads_each_class_from_its_analysis() -> None:
    """A 2T1R planar class (the planar 3-RPR) and a bar in a name."""
    entry = found("planar_3rpr", 0, 12, None)
    entry["name"] = "3-RPR | planar"
    record = {
        **EMPTY,
        "requirement": {"name": "planar", "dof": 3, "dom": 3, "motion": "2T1R"},
        "evaluated": 32,
        "valid": 1,
        "classes": 1,
        "best_distance": 0.0,
        "convergence": [[32, 0.0, 1]],
        "found": [entry],
    }
    text = run_report(record, "md")
    (row,) = table_rows(text, "## Classes found (1)")
    assert row[1:5] == ["3-RPR \\| planar", "2T1R planar", "3", "3"]
    assert "| 0.5 s |" in text  # the time budget, no evaluation count


def test_json_gives_the_record_as_it_is(record: dict[str, Any]) -> None:
    text = run_report(record, "json")
    assert json.loads(text) == record
    assert text == json.dumps(record, indent=2, sort_keys=True)
    assert text.index('"best_distance"') < text.index('"budget"') < text.index('"classes"')


class _Page(HTMLParser):
    """The tags of an HTML page, each ``svg`` element's source, and its text."""

    def __init__(self) -> None:
        super().__init__(convert_charrefs=True)
        self.tags: list[str] = []
        self.text: list[str] = []
        self.svg_starts: list[int] = []

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        self.tags.append(tag)
        if tag == "svg":
            self.svg_starts.append(len(self.tags))

    def handle_data(self, data: str) -> None:
        self.text.append(data)


def page(text: str) -> _Page:
    parser = _Page()
    parser.feed(text)
    parser.close()
    return parser


def svgs(text: str) -> list[ET.Element]:
    """Every top-level ``<svg>...</svg>`` of a page, parsed as XML."""
    out = []
    at = text.find("<svg")
    while at >= 0:
        end = text.index("</svg>", at) + len("</svg>")
        out.append(ET.fromstring(text[at:end]))
        at = text.find("<svg", end)
    return out


def test_html_is_a_standalone_page_with_the_chart_and_each_diagram(
    record: dict[str, Any],
) -> None:
    hostile = copy.deepcopy(record)
    hostile["requirement"]["name"] = "3T0R <b>& co"
    hostile["found"][0]["name"] = "<b>&PRRR"
    text = run_report(hostile, "html")
    assert text.startswith("<!DOCTYPE html>")
    assert "<b>" not in text
    assert "3T0R &lt;b&gt;&amp; co" in text
    assert "&lt;b&gt;&amp;PRRR" in text
    parsed = page(text)
    assert parsed.tags.count("h1") == 1
    assert parsed.tags.count("table") == 2
    assert parsed.tags.count("tr") == 1 + 1 + 1 + 2  # run head and row, classes head and two
    assert "3T0R <b>& co" in "".join(parsed.text)
    for external in ("<link", "<script", "src=", "href="):
        assert external not in text
    charts, *diagrams = svgs(text)
    assert len(points(charts, "best-distance")) == 2 * len(CONVERGENCE) - 1
    assert len(diagrams) == 2
    for diagram, entry in zip(diagrams, record["found"], strict=True):
        assert diagram.findtext(f"{NS}title") == entry["document"]["name"]
    # the 3-PRRR's legs have 4 joints each, the 3-UPU's 3 (a U is one joint)
    assert [len(by_class(d, "joint")) for d in diagrams] == [12, 9]


def test_html_names_a_class_it_cannot_draw(record: dict[str, Any]) -> None:
    broken = copy.deepcopy(record)
    broken["found"][1]["document"] = {"format": "manipcat/1", "name": "x"}
    text = run_report(broken, "html")
    assert len(svgs(text)) == 2  # the chart and the first class's diagram
    assert '<p class="no-diagram">no diagram: ' in text


@pytest.mark.parametrize("fmt", ["md", "json", "html"])
def test_a_run_that_found_nothing_is_reported(fmt: str) -> None:
    text = run_report(EMPTY, fmt)
    if fmt == "json":
        assert json.loads(text) == EMPTY
        return
    assert "Synthesis run 0a1b2c3d4e5f" in text  # the requirement has no name
    assert "Classes found (0)" in text
    assert "No design met the requirement." in text
    if fmt == "html":
        (chart,) = svgs(text)
        assert texts(chart, "empty") == ["no evaluations"]
    else:
        assert "| 0a1b2c3d4e5f | random | 7 | 0.5 s | 0 | 0 | 0 |  | 0.5 |" in text


def test_an_unknown_format_is_refused(record: dict[str, Any]) -> None:
    with pytest.raises(ValueError, match="unknown format 'csv': use json, md, html"):
        run_report(record, "csv")
