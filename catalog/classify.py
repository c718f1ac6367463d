"""Classes of designs and classification reports (DESIGN.md section 6).

Everything here works on the mapping :func:`catalog.analysis.analyze` returns, so
a catalogue can classify stored analyses without recomputing them:

- :func:`classes_of` gives the classes of one design;
- :func:`class_tree` counts the designs of each class over a collection;
- :func:`iter_report` writes a classification report as JSON, CSV, Markdown or
  HTML, in pieces of text (the HTML page carries each design's composition
  diagram, :func:`catalog.diagram.composition_svg`); :func:`report` joins them.
  The designs may be stored records: their analyses are read, and a design is
  built only for its diagram.

The class families, in report order: ``architecture`` (serial, parallel, hybrid,
closed, open), ``legs`` (their number), ``notation``, ``symmetry``
(``symmetric``: two or more legs, all of one notation; ``asymmetric``: two or
more legs of different notations; null with fewer than two), ``dof``, ``dom``,
``motion`` (``tTrR``), ``motion_qualifier`` (its type: translational, planar,
spherical, Schoenflies, parasitic; ``none`` when the analysis names none, as for
a general 3T3R motion or a turn about one fixed axis), ``overconstrained`` (overconstraint > 0) and
``actuation`` (fully, under, redundant, none). The numeric classes are null for
a design without geometry. In the tree and the reports a class is written as a
string: null as ``unknown``, true / false as ``yes`` / ``no``.

All functions are pure and deterministic: the same input gives the same bytes.
"""

from __future__ import annotations

import csv
import html
import io
import itertools
import json
import re
import sys
import zlib
from collections.abc import Callable, Iterable, Iterator, Mapping
from dataclasses import dataclass
from typing import Any, Literal, Protocol

from catalog.diagram import composition_svg
from catalog.errors import LimitExceededError, Problem
from catalog.model import Design

__all__ = [
    "FAMILIES",
    "ReportItem",
    "ReportRecord",
    "class_label",
    "class_tree",
    "classes_of",
    "figures_of",
    "iter_report",
    "report",
]

#: the class families, in the order reports list them, with their headings
FAMILIES: dict[str, str] = {
    "architecture": "Architecture",
    "legs": "Number of legs",
    "notation": "Notation",
    "symmetry": "Symmetry",
    "dof": "DOF",
    "dom": "DOM",
    "motion": "Motion type",
    "motion_qualifier": "Motion qualifier",
    "overconstrained": "Overconstrained",
    "actuation": "Actuation",
}

UNKNOWN = "unknown"

ReportFormat = Literal["json", "csv", "md", "html"]


# --- classes -------------------------------------------------------------------------


def classes_of(analysis: Mapping[str, Any]) -> dict[str, Any]:
    """The classes of one design, from its analysis mapping.

    Keys are :data:`FAMILIES`; values are strings, integers, booleans or None.
    """
    legs = list(analysis.get("composition", {}).get("legs", []))
    notations = [leg["notation"] for leg in legs]
    symmetry: str | None = None
    if len(notations) >= 2:
        symmetry = "symmetric" if len(set(notations)) == 1 else "asymmetric"
    qualifier = analysis.get("motion_qualifier")
    overconstraint = analysis.get("overconstraint")
    actuation = analysis.get("actuation")
    return {
        "architecture": analysis.get("architecture"),
        "legs": len(legs),
        "notation": analysis.get("notation"),
        "symmetry": symmetry,
        "dof": analysis.get("dof"),
        "dom": analysis.get("dom"),
        "motion": analysis.get("motion"),
        "motion_qualifier": (
            qualifier.get("type")
            if isinstance(qualifier, Mapping)
            else (None if analysis.get("motion") is None else "none")
        ),
        "overconstrained": None if overconstraint is None else overconstraint > 0,
        "actuation": actuation.get("status") if isinstance(actuation, Mapping) else None,
    }


def class_label(value: Any) -> str:
    """A class value as the tree and the reports write it."""
    if value is None:
        return UNKNOWN
    if isinstance(value, bool):
        return "yes" if value else "no"
    return str(value)


def _natural_key(text: str) -> tuple[tuple[int, int | str], ...]:
    """Sort key that orders digit runs by their value (``d2`` before ``d10``)."""
    return tuple(
        (0, int(part)) if part.isdigit() else (1, part) for part in re.split(r"(\d+)", text) if part
    )


def _class_order(label: str) -> tuple[int, tuple[tuple[int, int | str], ...]]:
    return (1 if label == UNKNOWN else 0, _natural_key(label))


def class_tree(items: Iterable[tuple[str, Mapping[str, Any]]]) -> dict[str, Any]:
    """Counts and designs per class over ``(design id, analysis)`` pairs.

    ``{"total": N, "classes": {family: {class: {"count": n, "designs": [ids]}}}}``;
    families in :data:`FAMILIES` order, classes sorted (numbers by value,
    ``unknown`` last), ids sorted.
    """
    return _tree((design_id, _labels(classes_of(analysis))) for design_id, analysis in items)


def _labels(classes: Mapping[str, Any]) -> tuple[str, ...]:
    """The class labels of one design, in :data:`FAMILIES` order (shared strings)."""
    return tuple(sys.intern(class_label(classes[family])) for family in FAMILIES)


def _tree(items: Iterable[tuple[str, tuple[str, ...]]]) -> dict[str, Any]:
    """:func:`class_tree` of ``(design id, class labels)`` pairs."""
    found: dict[str, dict[str, list[str]]] = {family: {} for family in FAMILIES}
    ids: set[str] = set()
    for design_id, labels in items:
        ids.add(design_id)
        for family, label in zip(FAMILIES, labels, strict=True):
            found[family].setdefault(label, []).append(design_id)
    classes: dict[str, Any] = {}
    for family, members in found.items():
        classes[family] = {
            label: {
                "count": len(members[label]),
                "designs": sorted(members[label], key=_natural_key),
            }
            for label in sorted(members, key=_class_order)
        }
    return {"total": len(ids), "classes": classes}


def figures_of(analysis: Mapping[str, Any]) -> dict[str, Any]:
    """The key figures of one design: what the report tables show."""
    qualifier = analysis.get("motion_qualifier")
    actuation = analysis.get("actuation")
    return {
        "name": analysis.get("name"),
        "notation": analysis.get("notation"),
        "dof": analysis.get("dof"),
        "dom": analysis.get("dom"),
        "motion": analysis.get("motion"),
        "motion_qualifier": dict(qualifier) if isinstance(qualifier, Mapping) else None,
        "grubler": analysis.get("grubler"),
        "overconstraint": analysis.get("overconstraint"),
        "actuation": actuation.get("status") if isinstance(actuation, Mapping) else None,
    }


# --- reports ---------------------------------------------------------------------------

CSV_HEADER = (
    "id",
    "name",
    "architecture",
    "legs",
    "notation",
    "symmetry",
    "dof",
    "dom",
    "motion",
    "motion_qualifier",
    "grubler",
    "overconstraint",
    "overconstrained",
    "actuation",
)


class ReportRecord(Protocol):
    """A stored design as a report reads it (``catalog.store.DesignRecord`` is one):
    its id, its stored analysis, and its design, built only for the HTML diagrams."""

    @property
    def id(self) -> str: ...

    @property
    def analysis(self) -> Mapping[str, Any]: ...

    def design(self) -> Design: ...


#: what a report is made of: ``(design id, design, analysis)``, the design possibly as
#: a function that builds it (called for the HTML diagram only), or a stored record
ReportItem = tuple[str, Design | Callable[[], Design], Mapping[str, Any]] | ReportRecord


def _cell(value: Any) -> str:
    """A value for a table cell or CSV field (empty for null)."""
    if value is None:
        return ""
    if isinstance(value, bool):
        return "yes" if value else "no"
    return str(value)


def _motion_text(figures: Mapping[str, Any]) -> str:
    motion = figures["motion"] or ""
    qualifier = figures["motion_qualifier"]
    if qualifier:
        motion = f"{motion} {qualifier['type']}".strip()
    return motion


@dataclass(frozen=True, slots=True)
class _Entry:
    """What a report keeps of one design between reading it and writing the report.

    ``piece`` is the design's own text in the format (its JSON object, CSV row,
    Markdown table row, HTML figure cells), ``name`` its name as HTML and
    ``diagram`` its composition diagram (HTML only) compressed: the design itself and
    its analysis are not kept.
    """

    id: str
    labels: tuple[str, ...]
    piece: str
    name: str = ""
    diagram: bytes = b""


def report(
    items: Iterable[ReportItem],
    fmt: ReportFormat,
    title: str = "Classification report",
    *,
    generated: str | None = None,
    max_designs: int | None = None,
) -> str:
    """A classification report of ``(design id, design, analysis)`` triples (or stored
    records): the text of :func:`iter_report` in one string."""
    return "".join(iter_report(items, fmt, title, generated=generated, max_designs=max_designs))


def iter_report(
    items: Iterable[ReportItem],
    fmt: ReportFormat,
    title: str = "Classification report",
    *,
    generated: str | None = None,
    max_designs: int | None = None,
) -> Iterator[str]:
    """A classification report, as pieces of text of about 64 KB.

    ``items`` are ``(design id, design, analysis)`` triples, where the design may
    be a function that builds it, or stored records with ``id``, ``analysis`` and
    ``design()`` (:class:`ReportRecord`); the analyses are the stored mappings of
    :func:`catalog.analysis.analyze`, never recomputed, and a design is built only
    for the HTML diagram.

    ``fmt``: ``json`` (the class tree and a ``designs`` list of each design's
    figures and classes), ``csv`` (a header row and one row per design),
    ``md`` (a section per class family, with tables) or ``html`` (a standalone
    page with a table of contents, a section per class and each design's
    composition diagram inline). ``generated`` (e.g. a date) is printed when
    given; nothing else varies between two calls on the same input, whatever its
    order (designs are listed by id).

    The summary at the top needs every design, so ``items`` is read to its end
    before the first piece is produced; what is kept of each design meanwhile is
    its id, its class labels and its own text in the format (about 1 KB; in HTML
    its diagram as well, compressed, about 3 KB), so the memory grows with the
    number of designs by that much and no more. Errors (a design that cannot be
    built, a format unknown, a limit) are raised before the first piece.

    Raises ``ValueError`` for an unknown format or a negative ``max_designs``, and
    :class:`~catalog.errors.LimitExceededError` naming ``limit`` as soon as
    ``items`` holds more than ``max_designs`` designs.
    """
    if fmt not in _WRITERS:
        raise ValueError(f"unknown report format {fmt!r}: use json, csv, md or html")
    if max_designs is not None and max_designs < 0:
        raise ValueError(f"max_designs must be 0 or more, got {max_designs}")
    entries = _read(items, fmt, max_designs)
    tree = _tree((e.id, e.labels) for e in entries)
    return _WRITERS[fmt](entries, tree, title, generated)


def _source(item: ReportItem) -> tuple[str, Design | Callable[[], Design], Mapping[str, Any]]:
    if isinstance(item, tuple):
        return item
    return item.id, item.design, item.analysis


def _read(items: Iterable[ReportItem], fmt: str, max_designs: int | None) -> list[_Entry]:
    """One entry per design, sorted by id."""
    rows = io.StringIO()
    writer = csv.writer(rows, lineterminator="\r\n")
    entries: list[_Entry] = []
    for item in items:
        if max_designs is not None and len(entries) >= max_designs:
            raise LimitExceededError(
                f"the report holds more than {max_designs} designs, its limit",
                [Problem("limit", f"at most {max_designs} designs in one report")],
            )
        design_id, source, analysis = _source(item)
        figures, classes = figures_of(analysis), classes_of(analysis)
        labels = _labels(classes)
        if fmt == "json":
            obj = {"id": design_id, "figures": figures, "classes": classes}
            entries.append(_Entry(design_id, labels, _json_at(obj, 2)))
        elif fmt == "csv":
            row = {
                **{key: _cell(value) for key, value in classes.items()},
                "id": design_id,
                "name": _cell(figures["name"]),
                "grubler": _cell(figures["grubler"]),
                "overconstraint": _cell(figures["overconstraint"]),
            }
            rows.seek(0)
            rows.truncate()
            writer.writerow([row[key] for key in CSV_HEADER])
            entries.append(_Entry(design_id, labels, rows.getvalue()))
        elif fmt == "md":
            entries.append(_Entry(design_id, labels, _md_design_row(design_id, figures)))
        else:
            design = source if isinstance(source, Design) else source()
            svg = composition_svg(design).strip()
            entries.append(
                _Entry(
                    design_id,
                    labels,
                    _html_figure_cells(figures),
                    _h(figures["name"] or design_id),
                    zlib.compress(svg.encode("utf-8"), 1),
                )
            )
    entries.sort(key=lambda e: _natural_key(e.id))
    return entries


_CHUNK = 1 << 16
"""Characters per piece of a report (about)."""


def _chunked(lines: Iterable[str], end: str = "\n", sep: str = "\n") -> Iterator[str]:
    """``sep.join(lines) + end`` in pieces of about :data:`_CHUNK` characters."""
    pending: list[str] = []
    size = 0
    started = False
    for line in lines:
        pending.append(line)
        size += len(line) + len(sep)
        if size >= _CHUNK:
            yield (sep if started else "") + sep.join(pending)
            started, pending, size = True, [], 0
    yield (sep if started and pending else "") + sep.join(pending) + end


def _json_at(value: Any, depth: int) -> str:
    """``value`` as the indented JSON of the report, for a place ``depth`` levels deep."""
    text = json.dumps(value, indent=2, ensure_ascii=False)
    return text.replace("\n", "\n" + "  " * depth)


def _json_report(
    entries: list[_Entry], tree: dict[str, Any], title: str, generated: str | None
) -> Iterator[str]:
    def lines() -> Iterator[str]:
        yield "{"
        yield f'  "title": {_json_at(title, 1)},'
        if generated is not None:
            yield f'  "generated": {_json_at(generated, 1)},'
        yield f'  "total": {tree["total"]},'
        yield '  "classes": {'
        families = list(tree["classes"].items())
        for k, (family, classes) in enumerate(families):
            comma = "," if k < len(families) - 1 else ""
            yield f"    {json.dumps(family)}: {_json_at(classes, 2)}{comma}"
        yield "  },"
        if not entries:
            yield '  "designs": []'
        else:
            yield '  "designs": ['
            for k, entry in enumerate(entries):
                yield f"    {entry.piece}" + ("," if k < len(entries) - 1 else "")
            yield "  ]"
        yield "}"

    return _chunked(lines())


def _csv_report(
    entries: list[_Entry], tree: dict[str, Any], title: str, generated: str | None
) -> Iterator[str]:
    buffer = io.StringIO()
    csv.writer(buffer, lineterminator="\r\n").writerow(CSV_HEADER)
    return _chunked(itertools.chain([buffer.getvalue()], (e.piece for e in entries)), "", "")


# --- Markdown

_MD_SPECIAL = re.compile(r"([\\`*_\[\]<>|~]|&(?=#?\w+;))")


def _md(text: str) -> str:
    """Text for a Markdown table cell or heading: the characters that would start
    emphasis, code, links, raw HTML, an entity or a cell escaped; lines joined."""
    return _MD_SPECIAL.sub(r"\\\1", " ".join(str(text).split()))


def _md_code(text: str | None) -> str:
    if not text:
        return ""
    body = str(text).replace("|", "\\|")
    fence = "``" if "`" in body else "`"
    return f"{fence}{body}{fence}" if fence == "`" else f"{fence} {body} {fence}"


_FIGURE_COLUMNS = ("Design", "Notation", "DOF", "DOM", "Motion", "Grübler", "Overconstraint")


def _md_design_row(design_id: str, figures: Mapping[str, Any]) -> str:
    cells = [
        f"{_md(figures['name'] or design_id)} ({_md_code(design_id)})",
        _md_code(figures["notation"]),
        _cell(figures["dof"]),
        _cell(figures["dom"]),
        _md(_motion_text(figures)),
        _cell(figures["grubler"]),
        _cell(figures["overconstraint"]),
        _md(_cell(figures["actuation"])),
    ]
    return "| " + " | ".join(cells) + " |"


def _markdown_report(
    entries: list[_Entry], tree: dict[str, Any], title: str, generated: str | None
) -> Iterator[str]:
    by_id = {e.id: e for e in entries}
    header = "| " + " | ".join((*_FIGURE_COLUMNS, "Actuation")) + " |"
    rule = "| --- | --- | ---: | ---: | --- | ---: | ---: | --- |"

    def lines() -> Iterator[str]:
        yield from (f"# {_md(title)}", "")
        summary = f"{tree['total']} designs."
        if generated is not None:
            summary += f" Generated {_md(generated)}."
        yield from (summary, "")
        for family, heading in FAMILIES.items():
            classes = tree["classes"][family]
            yield from (f"## {heading}", "", f"| {heading} | Designs |", "| --- | ---: |")
            for label, node in classes.items():
                shown = _md_code(label) if family == "notation" and label != UNKNOWN else _md(label)
                yield f"| {shown} | {node['count']} |"
            yield ""
            for label, node in classes.items():
                shown = _md_code(label) if family == "notation" and label != UNKNOWN else _md(label)
                count = node["count"]
                yield f"### {heading}: {shown} ({count} design{'s' if count != 1 else ''})"
                yield from ("", header, rule)
                yield from (by_id[i].piece for i in node["designs"])
                yield ""

    return _chunked(lines(), "")


# --- HTML

_CSS = """
:root { color-scheme: light; }
body { font-family: system-ui, -apple-system, "Segoe UI", sans-serif; margin: 0;
  color: #1d1d1f; background: #fafafa; line-height: 1.45; }
main { max-width: 1180px; margin: 0 auto; padding: 24px 28px 64px; }
h1 { font-size: 1.7rem; margin: 0.2em 0 0.1em; }
h2 { font-size: 1.3rem; margin: 2.2em 0 0.6em; padding-bottom: 0.2em;
  border-bottom: 2px solid #d7dce4; }
h3 { font-size: 1.05rem; margin: 1.6em 0 0.5em; }
p.summary { color: #555; margin-top: 0; }
nav.toc { background: #fff; border: 1px solid #dde2ea; border-radius: 8px;
  padding: 12px 20px; margin: 18px 0; columns: 2 300px; column-gap: 32px; }
nav.toc h2 { border: 0; margin: 0 0 0.4em; font-size: 1.05rem; column-span: all; }
nav.toc ul { margin: 0; padding-left: 1.1em; }
nav.toc > ul > li { break-inside: avoid; margin-bottom: 0.4em; }
nav.toc ul ul { font-size: 0.92em; color: #555; }
a { color: #0b5cad; text-decoration: none; }
a:hover { text-decoration: underline; }
table { border-collapse: collapse; background: #fff; margin: 0.4em 0 1em;
  font-size: 0.92rem; }
th, td { border: 1px solid #dde2ea; padding: 4px 10px; text-align: left;
  vertical-align: top; }
th { background: #eef2f7; font-weight: 600; }
table.designs { width: 100%; }
td.num, th.num { text-align: right; font-variant-numeric: tabular-nums; }
code { white-space: nowrap; font-family: ui-monospace, "SFMono-Regular", Menlo, Consolas, monospace;
  font-size: 0.92em; background: #f0f2f5; padding: 0 3px; border-radius: 3px; }
.muted { color: #888; }
article.design { background: #fff; border: 1px solid #dde2ea; border-radius: 8px;
  padding: 6px 20px 16px; margin: 18px 0; }
article.design h3 { margin-top: 0.8em; }
.classes { display: flex; flex-wrap: wrap; gap: 6px; margin: 0.4em 0 0.8em; padding: 0;
  list-style: none; }
.classes li { background: #eef2f7; border-radius: 10px; padding: 1px 9px;
  font-size: 0.85rem; }
.classes li span { color: #667; }
.diagram { overflow-x: auto; }
.diagram svg { max-width: 100%; height: auto; display: block; }
""".strip()


def _h(value: Any) -> str:
    return html.escape(str(value), quote=True)


def _html_code(text: str | None) -> str:
    return f"<code>{_h(text)}</code>" if text else ""


def _num(value: Any) -> str:
    return f'<td class="num">{_h(_cell(value))}</td>'


def _html_figure_cells(figures: Mapping[str, Any]) -> str:
    """The cells of a design's key figures, after its name."""
    return (
        f"<td>{_html_code(figures['notation'])}</td>"
        + _num(figures["dof"])
        + _num(figures["dom"])
        + f"<td>{_h(_motion_text(figures))}</td>"
        + _num(figures["grubler"])
        + _num(figures["overconstraint"])
        + f"<td>{_h(_cell(figures['actuation']))}</td>"
    )


_HTML_HEAD_ROW = (
    '<tr><th>Design</th><th>Notation</th><th class="num">DOF</th><th class="num">DOM</th>'
    '<th>Motion</th><th class="num">Grübler</th><th class="num">Overconstraint</th>'
    "<th>Actuation</th></tr>"
)


def _html_report(
    entries: list[_Entry], tree: dict[str, Any], title: str, generated: str | None
) -> Iterator[str]:
    by_id = {e.id: (i, e) for i, e in enumerate(entries)}
    family_anchor = {family: f"family-{family.replace('_', '-')}" for family in FAMILIES}
    class_anchor: dict[tuple[str, str], str] = {}
    for family in FAMILIES:
        for i, label in enumerate(tree["classes"][family]):
            class_anchor[(family, label)] = f"{family_anchor[family]}-{i + 1}"

    def shown(family: str, label: str) -> str:
        if family == "notation" and label != UNKNOWN:
            return _html_code(label)
        return _h(label)

    def row(design_id: str) -> str:
        i, entry = by_id[design_id]
        return f'<tr><td><a href="#design-{i + 1}">{entry.name}</a></td>{entry.piece}</tr>'

    def lines() -> Iterator[str]:
        yield from (
            "<!DOCTYPE html>",
            '<html lang="en">',
            "<head>",
            '<meta charset="utf-8">',
            '<meta name="viewport" content="width=device-width, initial-scale=1">',
            f"<title>{_h(title)}</title>",
            f"<style>\n{_CSS}\n</style>",
            "</head>",
            "<body>",
            "<main>",
            f"<h1>{_h(title)}</h1>",
        )
        summary = f"{tree['total']} designs in {len(FAMILIES)} class families."
        if generated is not None:
            summary += f" Generated {generated}."
        yield f'<p class="summary">{_h(summary)}</p>'

        # table of contents
        yield from ('<nav class="toc">', "<h2>Contents</h2>", "<ul>")
        for family, heading in FAMILIES.items():
            items = ", ".join(
                f'<a href="#{class_anchor[(family, label)]}">{shown(family, label)}</a>'
                f" ({node['count']})"
                for label, node in tree["classes"][family].items()
            )
            yield (
                f'<li><a href="#{family_anchor[family]}">{_h(heading)}</a>'
                f"<ul><li>{items}</li></ul></li>"
            )
        yield from ('<li><a href="#designs">Designs and their diagrams</a></li>', "</ul>", "</nav>")

        # a section per family, a subsection per class
        for family, heading in FAMILIES.items():
            classes = tree["classes"][family]
            yield from (
                f'<section id="{family_anchor[family]}">',
                f"<h2>{_h(heading)}</h2>",
                "<table>",
                f'<tr><th>{_h(heading)}</th><th class="num">Designs</th></tr>',
            )
            for label, node in classes.items():
                yield (
                    f'<tr><td><a href="#{class_anchor[(family, label)]}">'
                    f"{shown(family, label)}</a></td>{_num(node['count'])}</tr>"
                )
            yield "</table>"
            for label, node in classes.items():
                count = node["count"]
                yield from (
                    f'<section id="{class_anchor[(family, label)]}">',
                    f"<h3>{_h(heading)}: {shown(family, label)} "
                    f'<span class="muted">({count} design{"s" if count != 1 else ""})</span></h3>',
                    '<table class="designs">',
                    _HTML_HEAD_ROW,
                )
                yield from (row(i) for i in node["designs"])
                yield from ("</table>", "</section>")
            yield "</section>"

        # every design: figures, classes, diagram
        yield from ('<section id="designs">', "<h2>Designs and their diagrams</h2>")
        for i, entry in enumerate(entries):
            yield from (
                f'<article class="design" id="design-{i + 1}">',
                f'<h3>{entry.name} <span class="muted">{_html_code(entry.id)}</span></h3>',
                "<table>",
                _HTML_HEAD_ROW.replace("<th>Design</th>", ""),
                f"<tr>{entry.piece}</tr>",
                "</table>",
                '<ul class="classes">',
            )
            for (family, heading), label in zip(FAMILIES.items(), entry.labels, strict=True):
                yield (
                    f"<li><span>{_h(heading)}</span> "
                    f'<a href="#{class_anchor[(family, label)]}">{shown(family, label)}</a></li>'
                )
            svg = zlib.decompress(entry.diagram).decode("utf-8")
            yield from ("</ul>", f'<div class="diagram">{svg}</div>', "</article>")
        yield from ("</section>", "</main>", "</body>", "</html>")

    return _chunked(lines())


_WRITERS: dict[str, Callable[[list[_Entry], dict[str, Any], str, str | None], Iterator[str]]] = {
    "json": _json_report,
    "csv": _csv_report,
    "md": _markdown_report,
    "html": _html_report,
}
