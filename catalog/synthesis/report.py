"""The report of a finished synthesis run, from its run record.

A run record is the plain, JSON-ready mapping of one search: the run id
(``run``), the ``requirement`` (its fields), the ``method`` (``random`` or
``genetic``), ``seed``, the stop asked for (``evaluations``, or ``budget`` in
seconds), the tallies (``evaluated``, ``valid``, ``classes``, ``best_distance``,
``seconds``), the ``convergence`` (``[evaluated, best distance so far, classes
found so far]`` after each batch or generation, evaluated increasing) and the
classes ``found`` (one per topology class, in the order found: ``name``,
``topology_key``, ``generation``, ``evaluation``, ``design_id`` or null, the
design ``document`` and its ``analysis``, the mapping of
:func:`catalog.analysis.analyze`).

:func:`convergence_svg` draws the convergence; :func:`run_report` writes the
record as Markdown, JSON or a standalone HTML page (the convergence and each
class's composition diagram inline). Both are pure functions of their
arguments.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from html import escape
from typing import Any

__all__ = ["REPORT_FORMATS", "convergence_svg", "run_report"]

#: the formats of :func:`run_report`
REPORT_FORMATS = ("json", "md", "html")

# --- the convergence chart (px) ----------------------------------------------------

LEFT = 64.0  #: room for the best distance axis (ticks, label)
RIGHT = 64.0  #: room for the classes found axis
TOP = 36.0  #: room for the legend
BOTTOM = 48.0  #: room for the evaluations axis
FONT_SIZE = 11.0
TICK = 5.0  #: length of a tick mark
X_TICK_SPACING = 80.0  #: the least room between two labelled evaluation ticks
Y_TICKS = 5  #: about how many ticks a vertical axis has
INK = "#222222"
MUTED = "#666666"
GRID = "#e3e3e3"
#: the series' colours (Okabe-Ito blue and vermilion)
DISTANCE_INK = "#0072b2"
CLASSES_INK = "#d55e00"


def _n(value: float) -> str:
    """A coordinate, rounded to 0.01 and written without trailing zeros."""
    text = f"{round(value, 2):.2f}".rstrip("0").rstrip(".")
    return "0" if text in ("-0", "") else text


def _count(value: float) -> str:
    """A count of evaluations or classes, its thousands grouped (``1,200``)."""
    return f"{round(value):,}" if float(value).is_integer() else f"{value:,.6g}"


def _number(value: float) -> str:
    """A distance: up to six significant digits, no trailing zeros."""
    if abs(value) >= 1e5:
        return f"{value:,.0f}"
    return f"{round(value, 6):g}"


def _step(span: float, count: float, factors: Sequence[float] = (1, 2, 2.5, 5, 10)) -> float:
    """The smallest round step (a factor of a power of ten) that cuts ``span`` into
    at most ``count`` parts."""
    raw = span / max(count, 1.0)
    power = 10.0 ** math.floor(math.log10(raw))
    for factor in factors:
        if factor * power >= raw * (1 - 1e-9):
            return factor * power
    return 10 * power


def _axis(high: float, *, integer: bool) -> tuple[float, list[float]]:
    """The top of a vertical axis from 0 that holds ``high`` and its round ticks;
    an axis of nothing but zeros still spans one unit."""
    if high <= 0:
        high = 1.0
    step = _step(high, Y_TICKS, (1, 2, 5, 10) if integer else (1, 2, 2.5, 5, 10))
    if integer:
        step = max(1.0, round(step))
    parts = math.ceil(high / step - 1e-9)
    return parts * step, [i * step for i in range(parts + 1)]


def _half_widths(a: str, b: str) -> float:
    """Half the estimated widths of two labels together (px): how far apart two
    centred labels must be not to touch."""
    return 0.6 * FONT_SIZE * (len(a) + len(b)) / 2


def _steps(points: Sequence[tuple[float, float]]) -> list[tuple[float, float]]:
    """The corners of a step line through ``points``: each value holds until the
    next point's abscissa, where the line goes straight to the next value."""
    out: list[tuple[float, float]] = []
    for i, (x, y) in enumerate(points):
        if i:
            out.append((x, points[i - 1][1]))
        out.append((x, y))
    return out


def _text(x: float, y: float, text: str, *, cls: str, anchor: str = "middle", **extra: str) -> str:
    attrs = "".join(f' {k.replace("_", "-")}="{v}"' for k, v in extra.items())
    return (
        f'<text class="{cls}" x="{_n(x)}" y="{_n(y)}" text-anchor="{anchor}"{attrs}>'
        f"{escape(text)}</text>"
    )


def convergence_svg(
    convergence: Sequence[Sequence[float]], *, width: int = 640, height: int = 320
) -> str:
    """The convergence of a run as a standalone SVG of ``width`` by ``height`` px.

    ``convergence`` is the run record's: ``[evaluated, best distance so far,
    classes found so far]`` after each batch, evaluated increasing. The best
    distance (left axis, from 0) and the classes found (right axis, from 0, whole
    numbers) are step lines against the evaluations (from 0 to the last count, the
    axis's last label); a dot marks each line's last value, a legend above the plot
    names the two lines. No evaluations gives a chart saying so.

    Like the composition diagrams (:mod:`catalog.diagram`) the drawing uses
    presentation attributes only (no ids, no style sheet, no script, no external
    reference), so several can share one HTML page, with coordinates rounded to
    0.01 and classes for programs that read it: the ``plot`` frame, the
    ``best-distance`` and ``classes-found`` polylines, ``x-tick``, ``distance-tick``
    and ``classes-tick`` labels. Raises ``ValueError`` when ``width`` or
    ``height`` leave no room for the plot.
    """
    plot_w = width - LEFT - RIGHT
    plot_h = height - TOP - BOTTOM
    if plot_w < 80 or plot_h < 60:
        raise ValueError(f"a {width} x {height} px chart leaves no room for the plot")
    out = [
        f'<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 {width} {height}" '
        f'width="{width}" height="{height}" font-family="sans-serif" '
        f'font-size="{_n(FONT_SIZE)}" fill="{INK}" role="img" '
        'aria-label="convergence of the search">',
        f'<rect class="background" x="0" y="0" width="{width}" height="{height}" fill="#ffffff"/>',
    ]
    x0, y0, x1, y1 = LEFT, TOP, LEFT + plot_w, TOP + plot_h
    frame = (
        f'<rect class="plot" x="{_n(x0)}" y="{_n(y0)}" width="{_n(plot_w)}" '
        f'height="{_n(plot_h)}" fill="none" stroke="{MUTED}" stroke-width="1"/>'
    )
    rows = [(float(p[0]), float(p[1]), float(p[2])) for p in convergence]
    if not rows:
        out.append(frame)
        out.append(
            _text(
                (x0 + x1) / 2,
                (y0 + y1) / 2,
                "no evaluations",
                cls="empty",
                dominant_baseline="middle",
                fill=MUTED,
            )
        )
        out.append("</svg>")
        return "\n".join(out) + "\n"

    x_max = max(r[0] for r in rows)
    x_max = x_max if x_max > 0 else 1.0
    d_top, d_ticks = _axis(max(r[1] for r in rows), integer=False)
    d_low = min(0.0, min(r[1] for r in rows))
    c_top, c_ticks = _axis(max(r[2] for r in rows), integer=True)

    def px(x: float) -> float:
        return x0 + plot_w * x / x_max

    def py_distance(d: float) -> float:
        return y1 - plot_h * (d - d_low) / (d_top - d_low)

    def py_classes(c: float) -> float:
        return y1 - plot_h * c / c_top

    # grid and ticks of the best distance (left), classes found (right)
    for d in d_ticks:
        y = py_distance(d)
        out.append(
            f'<line class="grid" x1="{_n(x0)}" y1="{_n(y)}" x2="{_n(x1)}" y2="{_n(y)}" '
            f'stroke="{GRID}" stroke-width="1"/>'
        )
        out.append(
            f'<line x1="{_n(x0 - TICK)}" y1="{_n(y)}" x2="{_n(x0)}" y2="{_n(y)}" '
            f'stroke="{DISTANCE_INK}" stroke-width="1"/>'
        )
        out.append(
            _text(
                x0 - TICK - 3,
                y,
                _number(d),
                cls="distance-tick",
                anchor="end",
                dominant_baseline="middle",
            )
        )
    for c in c_ticks:
        y = py_classes(c)
        out.append(
            f'<line x1="{_n(x1)}" y1="{_n(y)}" x2="{_n(x1 + TICK)}" y2="{_n(y)}" '
            f'stroke="{CLASSES_INK}" stroke-width="1"/>'
        )
        out.append(
            _text(
                x1 + TICK + 3,
                y,
                _count(c),
                cls="classes-tick",
                anchor="start",
                dominant_baseline="middle",
            )
        )
    # evaluations: round ticks from 0, then the last count, which ends the axis
    # (whole numbers: a step of 2.5 only from 25 on), a round tick too close to the
    # last count's label left out
    step = _step(x_max, plot_w / X_TICK_SPACING)
    if not step.is_integer():
        step = max(1.0, _step(x_max, plot_w / X_TICK_SPACING, (1, 2, 5, 10)))
    last = _count(x_max)
    x_ticks = [
        x
        for x in (i * step for i in range(math.floor(x_max / step * (1 + 1e-9)) + 1))
        if px(x_max) - px(x) >= max(X_TICK_SPACING / 2, _half_widths(_count(x), last) + 8)
    ] + [x_max]
    for x in x_ticks:
        x_px = px(x)
        out.append(
            f'<line x1="{_n(x_px)}" y1="{_n(y1)}" x2="{_n(x_px)}" y2="{_n(y1 + TICK)}" '
            f'stroke="{INK}" stroke-width="1"/>'
        )
        out.append(_text(x_px, y1 + TICK + FONT_SIZE + 2, _count(x), cls="x-tick"))
    out.append(frame)
    # axis labels
    out.append(_text((x0 + x1) / 2, height - 10, "evaluations", cls="axis-label"))
    mid = (y0 + y1) / 2
    out.append(
        _text(
            14,
            mid,
            "best distance",
            cls="axis-label",
            transform=f"rotate(-90 14 {_n(mid)})",
            dominant_baseline="middle",
            fill=DISTANCE_INK,
        )
    )
    right = width - 14
    out.append(
        _text(
            right,
            mid,
            "classes found",
            cls="axis-label",
            transform=f"rotate(90 {_n(right)} {_n(mid)})",
            dominant_baseline="middle",
            fill=CLASSES_INK,
        )
    )
    # the two step lines, a dot on each last value
    for cls, ink, points, dash in (
        ("best-distance", DISTANCE_INK, [(px(r[0]), py_distance(r[1])) for r in rows], ""),
        (
            "classes-found",
            CLASSES_INK,
            [(px(r[0]), py_classes(r[2])) for r in rows],
            ' stroke-dasharray="6 3"',
        ),
    ):
        corners = " ".join(f"{_n(x)},{_n(y)}" for x, y in _steps(points))
        out.append(
            f'<polyline class="{cls}" points="{corners}" fill="none" stroke="{ink}" '
            f'stroke-width="2" stroke-linejoin="round"{dash}/>'
        )
        last_x, last_y = points[-1]
        out.append(
            f'<circle class="{cls}-last" cx="{_n(last_x)}" cy="{_n(last_y)}" r="3" fill="{ink}"/>'
        )
    # the legend, above the plot
    legend_y = TOP / 2
    at = x0
    out.append('<g class="legend">')
    for label, ink, dash in (
        ("best distance", DISTANCE_INK, ""),
        ("classes found", CLASSES_INK, ' stroke-dasharray="6 3"'),
    ):
        out.append(
            f'<line x1="{_n(at)}" y1="{_n(legend_y)}" x2="{_n(at + 22)}" y2="{_n(legend_y)}" '
            f'stroke="{ink}" stroke-width="2"{dash}/>'
        )
        out.append(
            _text(
                at + 28,
                legend_y,
                label,
                cls="legend-label",
                anchor="start",
                dominant_baseline="middle",
            )
        )
        at += 28 + 0.6 * FONT_SIZE * len(label) + 18
    out.append("</g>")
    out.append("</svg>")
    return "\n".join(out) + "\n"


# --- the report ---------------------------------------------------------------------


def _heading(record: Mapping[str, Any]) -> str:
    name = (record.get("requirement") or {}).get("name")
    return str(name) if name else f"Synthesis run {record.get('run', '')}".rstrip()


def _qualifier(value: Any) -> str | None:
    """The type of a motion qualifier (the analysis' mapping, or its text)."""
    if isinstance(value, Mapping):
        value = value.get("type")
    return None if value is None else str(value)


def _motion(motion: Any, qualifier: Any) -> str:
    """A motion type and its qualifier, ``3T0R translational``."""
    return " ".join(str(p) for p in (motion, _qualifier(qualifier)) if p is not None)


def _cell(value: Any) -> str:
    return "" if value is None else str(value)


def _asked(record: Mapping[str, Any]) -> str:
    """The requirement's motion in words: ``DOF 3, DOM 3, motion 3T0R translational``."""
    req = record.get("requirement") or {}
    parts = []
    if req.get("dof") is not None:
        parts.append(f"DOF {req['dof']}")
    if req.get("dom") is not None:
        parts.append(f"DOM {req['dom']}")
    motion = _motion(req.get("motion"), req.get("qualifier"))
    if motion:
        parts.append(f"motion {motion}")
    return ", ".join(parts)


def _stop(record: Mapping[str, Any]) -> str:
    """What the run was asked to do: a number of evaluations, a time budget, or both."""
    parts = []
    if record.get("evaluations") is not None:
        parts.append(f"{_count(record['evaluations'])} evaluations")
    if record.get("budget") is not None:
        parts.append(f"{_number(float(record['budget']))} s")
    return " or ".join(parts)


#: the run table's columns
RUN_COLUMNS = (
    "run",
    "method",
    "seed",
    "stop",
    "evaluated",
    "valid",
    "classes",
    "best distance",
    "seconds",
)
#: the classes table's columns
CLASS_COLUMNS = (
    "rank",
    "name",
    "motion",
    "DOF",
    "DOM",
    "generation",
    "evaluation",
    "topology key",
    "design id",
)


def _run_cells(record: Mapping[str, Any]) -> list[str]:
    best = record.get("best_distance")
    seconds = record.get("seconds")
    return [
        _cell(record.get("run")),
        _cell(record.get("method")),
        _cell(record.get("seed")),
        _stop(record),
        _cell(record.get("evaluated")),
        _cell(record.get("valid")),
        _cell(record.get("classes")),
        "" if best is None else _number(float(best)),
        "" if seconds is None else f"{float(seconds):.1f}",
    ]


def _short_key(key: str | None) -> str:
    """The first 12 characters of a topology key's digest (the part after its last
    colon: ``canon-1:41:66:17efa46c2a85…`` gives ``17efa46c2a85``), enough to tell
    the classes of a run apart."""
    return "" if not key else key.rsplit(":", 1)[-1][:12]


def _class_cells(rank: int, entry: Mapping[str, Any]) -> list[str]:
    analysis = entry.get("analysis") or {}
    return [
        str(rank),
        _cell(entry.get("name")),
        _motion(analysis.get("motion"), analysis.get("motion_qualifier")),
        _cell(analysis.get("dof")),
        _cell(analysis.get("dom")),
        _cell(entry.get("generation")),
        _cell(entry.get("evaluation")),
        _short_key(entry.get("topology_key")),
        _cell(entry.get("design_id")),
    ]


def _md(text: str) -> str:
    """A Markdown table cell: its bars escaped, on one line."""
    return " ".join(text.replace("|", "\\|").split())


def _md_row(cells: Sequence[str]) -> str:
    return "| " + " | ".join(cells) + " |"


def run_report(record: Mapping[str, Any], fmt: str = "md") -> str:
    """The report of one synthesis run from its run record (module docstring).

    ``fmt``: ``md`` (a heading with the requirement's name, the requirement's
    motion, a table of the run's figures, then one row per class found: rank,
    name, motion type and qualifier, DOF, DOM, generation, evaluation, the
    topology key's first 12 digest characters, the design id when the class is
    stored), ``json`` (the record as it is, keys sorted, indented by 2) or
    ``html`` (the Markdown's tables as a standalone page with inline CSS, the
    convergence chart and each class's composition diagram as inline SVG; every
    text of the record escaped). Seconds are wall-clock seconds of the run.
    Raises ``ValueError`` for another format.
    """
    if fmt not in REPORT_FORMATS:
        raise ValueError(f"unknown format {fmt!r}: use {', '.join(REPORT_FORMATS)}")
    if fmt == "json":
        return json.dumps(dict(record), indent=2, sort_keys=True)
    found = list(record.get("found") or [])
    if fmt == "html":
        return _html_report(record, found)
    lines = [f"# {_heading(record)}", ""]
    asked = _asked(record)
    if asked:
        lines += [f"Requirement: {asked}.", ""]
    lines.append(_md_row(RUN_COLUMNS))
    lines.append(_md_row(["---"] * len(RUN_COLUMNS)))
    lines.append(_md_row([_md(c) for c in _run_cells(record)]))
    lines += ["", f"## Classes found ({len(found)})", ""]
    if not found:
        lines.append("No design met the requirement.")
        return "\n".join(lines) + "\n"
    lines.append(_md_row(CLASS_COLUMNS))
    lines.append(_md_row(["---"] * len(CLASS_COLUMNS)))
    for rank, entry in enumerate(found, 1):
        cells = [_md(c) for c in _class_cells(rank, entry)]
        for i in (7, 8):  # the key and the id, as code
            cells[i] = f"`{cells[i]}`" if cells[i] else ""
        lines.append(_md_row(cells))
    return "\n".join(lines) + "\n"


def _diagram(document: Mapping[str, Any]) -> str:
    """The composition diagram of a class's design document (inline SVG), or why
    there is none."""
    from catalog.diagram import composition_svg
    from catalog.errors import ManipcatError
    from catalog.io.documents import load_design

    try:
        return composition_svg(load_design(document)).strip()
    except ManipcatError as exc:
        return f'<p class="no-diagram">no diagram: {escape(str(exc))}</p>'


def _html_report(record: Mapping[str, Any], found: list[Mapping[str, Any]]) -> str:
    heading = escape(_heading(record))
    out = [
        "<!DOCTYPE html>",
        '<html lang="en"><head><meta charset="utf-8">',
        f"<title>{heading}</title>",
        "<style>body{font-family:system-ui,sans-serif;margin:2rem;max-width:80rem}"
        "table{border-collapse:collapse;margin:1rem 0}td,th{border:1px solid #ccc;"
        "padding:.3rem .6rem;text-align:left;vertical-align:top}"
        "figure{margin:1rem 0}figure svg{max-width:100%;height:auto}"
        "td.diagram svg{max-width:28rem;height:auto}code{font-size:.9em}</style>"
        "</head><body>",
        f"<h1>{heading}</h1>",
    ]
    asked = _asked(record)
    if asked:
        out.append(f"<p>Requirement: {escape(asked)}.</p>")
    out.append("<table><tr>" + "".join(f"<th>{escape(h)}</th>" for h in RUN_COLUMNS) + "</tr>")
    out.append(
        "<tr>" + "".join(f"<td>{escape(c)}</td>" for c in _run_cells(record)) + "</tr></table>"
    )
    out.append("<h2>Convergence</h2>")
    out.append(
        f'<figure class="convergence">{convergence_svg(record.get("convergence") or []).strip()}'
        "</figure>"
    )
    out.append(f"<h2>Classes found ({len(found)})</h2>")
    if not found:
        out.append("<p>No design met the requirement.</p>")
    else:
        out.append(
            "<table><tr>"
            + "".join(f"<th>{escape(h)}</th>" for h in (*CLASS_COLUMNS, "composition"))
            + "</tr>"
        )
        for rank, entry in enumerate(found, 1):
            cells = [escape(c) for c in _class_cells(rank, entry)]
            for i in (7, 8):
                cells[i] = f"<code>{cells[i]}</code>" if cells[i] else ""
            out.append(
                "<tr>"
                + "".join(f"<td>{c}</td>" for c in cells)
                + f'<td class="diagram">{_diagram(entry.get("document") or {})}</td></tr>'
            )
        out.append("</table>")
    out.append("</body></html>")
    return "\n".join(out) + "\n"
