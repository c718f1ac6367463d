"""Tests of catalog.io.serroblib: the SerRobLib tables, read and turned into designs.

The whole-library tests read the tables under ``MANIPCAT_SERROBLIB`` (default
the copy the package carries, ``catalog.resources.serroblib_dir()``); they fail when
the tables are missing. Every
expectation about the tables is checked against a plain ``csv`` reading of the
files, not against the reader under test.
"""

from __future__ import annotations

import csv
import math
import os
import re
import subprocess
import sys
from collections import Counter
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from catalog.errors import InputFormatError
from catalog.io.serroblib import (
    REFERENCE,
    ExpressionError,
    SerRobLibRow,
    evaluate,
    generic_joint_value,
    generic_value,
    joint_variable_index,
    parse_expression,
    read_table,
    read_tables,
    row_to_design,
    row_to_document,
)
from catalog.model import Design
from catalog.resources import serroblib_dir
from catalog.topology.constraints import annotate

DATA = Path(
    os.environ.get(
        "MANIPCAT_SERROBLIB",
        serroblib_dir(),
    )
)


def test_the_tables_are_there():
    assert (DATA / "mdl_1dof").is_dir(), f"SerRobLib tables not found under {DATA}"


# ---------------------------------------------------------------------------
# An independent reading of the tables


def raw_rows() -> Iterator[tuple[Path, int, list[str]]]:
    """(file, 1-based line, cells) of every data row, by plain csv."""
    for table in sorted(DATA.rglob("*.csv")):
        with table.open(encoding="utf-8", newline="") as handle:
            for number, cells in enumerate(csv.reader(handle, delimiter=";"), start=1):
                if number > 2 and any(c.strip() for c in cells):
                    yield table, number, cells


def raw_flags(cells: list[str]) -> tuple[int, ...]:
    n = int(re.match(r"S(\d)", cells[0]).group(1))  # type: ignore[union-attr]
    start = 1 + 8 * n + 3
    return tuple(int(c) for c in cells[start : start + 6])


@pytest.fixture(scope="module")
def rows() -> list[SerRobLibRow]:
    return list(read_tables(DATA))


@pytest.fixture(scope="module")
def by_name(rows: list[SerRobLibRow]) -> dict[str, tuple[SerRobLibRow, Design]]:
    return {row.name: (row, row_to_design(row)) for row in rows}


def axis(design: Design, joint_id: str) -> tuple[np.ndarray, np.ndarray | None]:
    ax = design.joint(joint_id).axis
    assert ax is not None
    point = None if ax.point is None else np.array(ax.point)
    return np.array(ax.direction), point


def relation(design: Design, a: str, b: str) -> str:
    for r in annotate(design).relations:
        if set(r.axes) == {a, b}:
            return r.relation
    raise AssertionError(f"no relation between {a} and {b}")


# ---------------------------------------------------------------------------
# The whole library


def test_every_table_and_row_is_read(rows: list[SerRobLibRow]) -> None:
    raw = list(raw_rows())
    assert len(raw) == 1234
    assert len(rows) == 1234
    assert [(r.file, r.line, r.name) for r in rows] == [(str(f), n, c[0]) for f, n, c in raw]
    tables = sorted(DATA.rglob("*.csv"))
    assert len(tables) == 96
    assert {r.file for r in rows} == {str(t) for t in tables}
    # one joint count per folder, named in the rows
    for r in rows:
        assert len(r.joints) == len(r.types) == int(r.name[1])
        assert f"mdl_{len(r.joints)}dof" in r.file


def test_names_are_unique_per_table(rows: list[SerRobLibRow]) -> None:
    per_table: dict[Path, Counter[str]] = {}
    for table, _, cells in raw_rows():
        per_table.setdefault(table, Counter())[cells[0]] += 1
    assert len(per_table) == 96
    for table, names in per_table.items():
        assert max(names.values()) == 1, table
    assert len({r.name for r in rows}) == 1234


def test_every_row_is_a_valid_design(by_name: dict[str, tuple[SerRobLibRow, Design]]) -> None:
    flags = {cells[0]: raw_flags(cells) for _, _, cells in raw_rows()}
    assert len(by_name) == len(flags) == 1234
    for name, (row, design) in by_name.items():
        letters = re.fullmatch(r"S(\d)([RP]+)\d+(V\d+)?", name)
        assert letters is not None, name
        n = int(letters.group(1))
        assert [j.type.value for j in design.joints] == list(letters.group(2))
        assert [j.id for j in design.joints] == [f"J{i}" for i in range(1, n + 1)]
        chain = ["base", *(f"L{i}" for i in range(1, n)), "ee"]
        assert [list(j.links) for j in design.joints] == [
            [chain[i], chain[i + 1]] for i in range(n)
        ]
        assert design.name == name
        assert (design.base, design.end_effector) == ("base", "ee")
        assert design.has_geometry
        assert design.end_effector_point is not None
        info = design.metadata["serroblib"]
        assert info["ee_flags"] == list(flags[name])
        assert info["name"] == name
        assert info["line"] == row.line
        assert design.references == [REFERENCE, f"serroblib:{info['file']}:{row.line}"]
        assert row.file.endswith(info["file"])
        for j in design.joints:
            assert j.axis is not None
            assert (j.axis.point is None) == (j.type.value == "P")


def test_velocity_flags_match_the_geometry(
    by_name: dict[str, tuple[SerRobLibRow, Design]],
) -> None:
    """The zero components of the end-effector velocity are exactly the table's 0 flags.

    From the design's axes alone: a revolute joint moves the end-effector point
    with ``z x (p - o)`` and turns it about ``z``; a prismatic one moves it along
    ``z``. A velocity component that no joint produces is one the table marks 0.
    """
    for name, (row, design) in by_name.items():
        assert design.end_effector_point is not None
        p = np.array(design.end_effector_point)
        columns = []
        for j in design.joints:
            z, o = axis(design, j.id)
            if o is None:
                columns.append(np.r_[z, 0.0, 0.0, 0.0])
            else:
                columns.append(np.r_[np.cross(z, p - o), z])
        jac = np.array(columns).T
        produced = tuple(int(np.abs(jac[k]).max() > 1e-9) for k in range(6))
        assert produced == row.ee_flags, name


def test_further_columns_are_kept(by_name: dict[str, tuple[SerRobLibRow, Design]]) -> None:
    row, design = by_name["S4RPRR2V1"]
    assert row.types == "RPRR"
    assert row.joints[3] == ("R", "0", "0", "pi/2", "0", "q4", "0", "0")
    assert row.joints[1].d == "q2"
    assert row.joints[1].theta == "theta2"
    assert row.ee_flags == (1, 1, 1, 1, 1, 1)
    assert row.extra == {
        "phix0": "0",
        "phiy0": "1",
        "phiz0": "1",
        "Positionsbeeinflussendes Gelenk": "2",
        "Weitere Eigenschaften/Gelenkfolge": "RPU",
        "Manuell": "0",
        "Roboter": "0",
        "3T0R-PKM": "0",
        "3T1R-PKM": "0",
        "Herkunft Struktursynthese/Gelenkfolge": "1",
    }
    info = design.metadata["serroblib"]
    assert info["file"] == "mdl_4dof/S4RPRR.csv"
    assert info["phi_ne"] == ["0", "0", "0"]
    assert info["Weitere Eigenschaften/Gelenkfolge"] == "RPU"
    assert info["generic_values"]["a3"] == generic_value("a3", "length")
    assert info["generic_values"]["theta2"] == generic_value("theta2", "angle")
    assert info["generic_values"]["q2"] == generic_joint_value(2, "P")


def test_a_folder_a_subfolder_and_a_file_read_alike(rows: list[SerRobLibRow]) -> None:
    table = DATA / "mdl_3dof" / "S3RRR.csv"
    assert list(read_tables(table)) == list(read_table(table))
    assert [r.name for r in read_table(table)] == ["S3RRR1"]
    sub = list(read_tables(DATA / "mdl_2dof"))
    assert [r.name for r in sub] == ["S2PP1", "S2RR1", "S2RR2", "S2RR3"]
    assert [r for r in rows if "mdl_2dof" in r.file] == sub


def test_documents_are_the_same_bytes_every_time(rows: list[SerRobLibRow]) -> None:
    first = [row_to_document(r) for r in rows[:40]]
    again = [row_to_document(r) for r in read_tables(DATA) if r.name in {d["name"] for d in first}]
    assert first == again


# ---------------------------------------------------------------------------
# Rows derived by hand


def test_s1r1_turns_about_the_base_z_axis(by_name: dict[str, tuple[SerRobLibRow, Design]]) -> None:
    row, design = by_name["S1R1"]
    assert row.joints[0] == ("R", "0", "0", "0", "0", "q1", "d1", "0")
    d1 = generic_value("d1", "length")
    z, o = axis(design, "J1")
    assert z == pytest.approx([0, 0, 1], abs=1e-12)
    assert o == pytest.approx([0, 0, d1], abs=1e-12)
    # the end-effector point is on the axis: it only turns
    assert design.end_effector_point == pytest.approx((0, 0, d1), abs=1e-12)
    assert row.ee_flags == (0, 0, 0, 0, 0, 1)


def test_s1p1_slides_along_the_base_z_axis(by_name: dict[str, tuple[SerRobLibRow, Design]]) -> None:
    row, design = by_name["S1P1"]
    assert row.joints[0] == ("P", "0", "0", "0", "0", "0", "q1", "0")
    z, o = axis(design, "J1")
    assert o is None
    assert z == pytest.approx([0, 0, 1], abs=1e-12)
    q1 = generic_joint_value(1, "P")
    assert 0.1 <= q1 <= 0.5
    assert design.end_effector_point == pytest.approx((0, 0, q1), abs=1e-12)
    assert row.ee_flags == (0, 0, 1, 0, 0, 0)


def test_s3rrr1_is_planar(by_name: dict[str, tuple[SerRobLibRow, Design]]) -> None:
    row, design = by_name["S3RRR1"]
    a2, a3 = generic_value("a2", "length"), generic_value("a3", "length")
    d1, d2, d3 = (generic_value(f"d{i}", "length") for i in (1, 2, 3))
    q1, q2 = generic_joint_value(1, "R"), generic_joint_value(2, "R")
    for j in ("J1", "J2", "J3"):
        assert axis(design, j)[0] == pytest.approx([0, 0, 1], abs=1e-12)
    assert relation(design, "J1", "J2") == "parallel"
    assert relation(design, "J2", "J3") == "parallel"
    # frame 2 sits a2 along x1 (turned by q1), frame 3 a further a3 along x2 (q1 + q2)
    o2 = axis(design, "J2")[1]
    assert o2 == pytest.approx([a2 * math.cos(q1), a2 * math.sin(q1), d1 + d2], abs=1e-12)
    p = np.array(design.end_effector_point)
    expected = [
        a2 * math.cos(q1) + a3 * math.cos(q1 + q2),
        a2 * math.sin(q1) + a3 * math.sin(q1 + q2),
        d1 + d2 + d3,
    ]
    assert p == pytest.approx(expected, abs=1e-12)
    reach = math.sqrt(a2**2 + a3**2 + 2 * a2 * a3 * math.cos(q2))
    assert math.hypot(p[0], p[1]) == pytest.approx(reach, abs=1e-12)
    assert axis(design, "J3")[1] == pytest.approx(expected, abs=1e-12)
    assert row.ee_flags == (1, 1, 0, 0, 0, 1)


def test_a_quarter_twist_makes_consecutive_axes_perpendicular(
    by_name: dict[str, tuple[SerRobLibRow, Design]],
) -> None:
    row, design = by_name["S7RRRRRRR1"]
    assert row.joints[1][:5] == ("R", "0", "0", "pi/2", "0")
    q1 = generic_joint_value(1, "R")
    d1 = generic_value("d1", "length")
    z1, o1 = axis(design, "J1")
    z2, o2 = axis(design, "J2")
    # z2 = Rz(q1) Rx(pi/2) ez = Rz(q1) (0, -1, 0); frames 1 and 2 share their origin
    assert z2 == pytest.approx([math.sin(q1), -math.cos(q1), 0], abs=1e-12)
    assert float(z1 @ z2) == pytest.approx(0.0, abs=1e-12)
    assert o1 == pytest.approx([0, 0, d1], abs=1e-12)
    assert o2 == pytest.approx([0, 0, d1], abs=1e-12)
    assert relation(design, "J1", "J2") == "perpendicular-intersecting"
    assert relation(design, "J2", "J3") == "perpendicular-intersecting"


def test_the_offset_shifts_the_joint_angle(by_name: dict[str, tuple[SerRobLibRow, Design]]) -> None:
    """S2RR1: alpha1 = alpha2 = -pi/2 and offset1 = -pi/2, worked out by hand."""
    row, design = by_name["S2RR1"]
    assert row.joints[0].offset == "-pi/2"
    q1 = generic_joint_value(1, "R")
    d2 = generic_value("d2", "length")
    z1, o1 = axis(design, "J1")
    assert z1 == pytest.approx([0, 1, 0], abs=1e-12)  # Rx(-pi/2) ez
    assert o1 == pytest.approx([0, 0, 0], abs=1e-12)
    # with theta1 = q1 - pi/2: z2 = Rx(-pi/2) Rz(theta1) Rx(-pi/2) ez = (cos q1, 0, -sin q1)
    z2, o2 = axis(design, "J2")
    assert z2 == pytest.approx([math.cos(q1), 0, -math.sin(q1)], abs=1e-12)
    # frame 2 lies d2 along its own z axis, and it carries the end-effector point
    tip = (d2 * math.cos(q1), 0, -d2 * math.sin(q1))
    assert o2 == pytest.approx(tip, abs=1e-12)
    assert design.end_effector_point == pytest.approx(tip, abs=1e-12)
    assert relation(design, "J1", "J2") == "perpendicular-intersecting"


# ---------------------------------------------------------------------------
# Expressions


@pytest.mark.parametrize(
    ("text", "value"),
    [
        ("0", 0.0),
        ("pi", math.pi),
        ("-pi/2", -math.pi / 2),
        ("pi/2", math.pi / 2),
        ("2*pi/3", 2 * math.pi / 3),
        ("-(1 + 2) * 3", -9.0),
        ("+0.25 - 1e-1", 0.15),
        ("1/4/2", 0.125),
    ],
)
def test_expressions_evaluate(text: str, value: float) -> None:
    assert evaluate(text) == pytest.approx(value, abs=1e-15)
    assert parse_expression(text).symbols == frozenset()


def test_identifiers_are_free_symbols() -> None:
    expr = parse_expression("a2 - 2*theta1 + pi")
    assert expr.symbols == frozenset({"a2", "theta1"})
    assert expr.evaluate({"a2": 0.3, "theta1": 0.1}) == pytest.approx(0.1 + math.pi)
    assert parse_expression("q3").symbols == frozenset({"q3"})
    with pytest.raises(ExpressionError, match="a2"):
        evaluate("a2 + 1")
    assert (joint_variable_index("q3"), joint_variable_index("q12")) == (3, 12)
    assert joint_variable_index("qa") is None
    assert joint_variable_index("d3") is None


@pytest.mark.parametrize(
    "text",
    [
        "__import__('os')",
        "os.system",
        "pi.real",
        "a[0]",
        "'pi'",
        "2**3",
        "1 // 2",
        "lambda: 0",
        "1 if a else 2",
        "a2 b",
        "",
        "True",
        "1j",
        "1/0",
        "1e400",
    ],
)
def test_anything_else_is_refused(text: str) -> None:
    with pytest.raises(ExpressionError):
        evaluate(text, {"a": 1.0})


def _arithmetic() -> st.SearchStrategy[tuple[str, float]]:
    leaves = st.one_of(
        st.integers(0, 9).map(lambda n: (str(n), float(n))),
        st.just(("pi", math.pi)),
    )

    def combine(children: st.SearchStrategy[tuple[str, float]]) -> st.SearchStrategy[Any]:
        binary = st.tuples(children, st.sampled_from("+-*"), children).map(
            lambda t: (
                f"({t[0][0]} {t[1]} {t[2][0]})",
                {"+": t[0][1] + t[2][1], "-": t[0][1] - t[2][1], "*": t[0][1] * t[2][1]}[t[1]],
            )
        )
        negated = children.map(lambda c: (f"-{c[0]}", -c[1]))
        halved = children.map(lambda c: (f"{c[0]}/2", c[1] / 2))
        return st.one_of(binary, negated, halved)

    return st.recursive(leaves, combine, max_leaves=8)


@settings(max_examples=150, deadline=None)
@given(_arithmetic())
def test_evaluation_agrees_with_arithmetic(case: tuple[str, float]) -> None:
    text, value = case
    assert evaluate(text) == pytest.approx(value, rel=1e-12, abs=1e-12)


# ---------------------------------------------------------------------------
# Generic values


NAMES = [f"{p}{i}" for p in ("a", "d", "b", "theta", "alpha", "beta", "q") for i in range(1, 60)]


def test_generic_values_are_in_range_and_distinct() -> None:
    lengths = [generic_value(n, "length") for n in NAMES]
    angles = [generic_value(n, "angle") for n in NAMES]
    assert all(0.1 <= v <= 0.5 for v in lengths)
    assert all(0.2 <= v <= 1.3 for v in angles)
    half_pi = math.pi / 2
    assert all(abs(v - half_pi * round(v / half_pi)) >= 0.2 for v in angles)
    assert len(set(lengths)) == len(set(angles)) == len(NAMES)
    # spread over the ranges, not bunched at one end
    assert min(lengths) < 0.15
    assert max(lengths) > 0.45
    assert min(angles) < 0.3
    assert max(angles) > 1.2
    assert generic_joint_value(2, "R") == generic_value("q2", "angle")
    assert generic_joint_value(2, "P") == generic_value("q2", "length")
    assert generic_joint_value(1, "R") != generic_joint_value(2, "R")
    with pytest.raises(ValueError, match="kind"):
        generic_value("a2", "mass")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="joint type"):
        generic_joint_value(1, "S")


def test_generic_values_do_not_depend_on_the_process() -> None:
    here = [generic_value(n, "length") for n in NAMES[:5]] + [generic_joint_value(3, "R")]
    code = (
        "from catalog.io.serroblib import generic_value as g, generic_joint_value as q;"
        f"print(repr([g(n, 'length') for n in {NAMES[:5]!r}] + [q(3, 'R')]))"
    )
    env = {**os.environ, "PYTHONHASHSEED": "4242"}
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True
    )
    assert out.stdout.strip() == repr(here)


# ---------------------------------------------------------------------------
# Malformed tables


HEADER_1 = (
    "Name;Gelenk 1;;;;;;;;EE-Transformation (phi_N_E);;;EE-FG (Basis-KS);;;;;;;;;"
    "Weitere Eigenschaften;;Herkunft Struktursynthese;;;;\n"
    ";Typ;beta;b;alpha;a;theta;d;offset;phix_NE;phiy_NE;phiz_NE;vx0;vy0;vz0;wx0;wy0;wz0;"
    "phix0;phiy0;phiz0;Positionsbeeinflussendes Gelenk;Gelenkfolge;Manuell;Roboter;"
    "3T0R-PKM;3T1R-PKM;Gelenkfolge\n"
)
GOOD_R = "S1R1;R;0;0;0;0;q1;d1;0;0;0;0;0;0;0;0;0;1;0;0;1;0;;1;0;0;0;0"
GOOD_P = "S1P1;P;0;0;0;0;0;q1;0;0;0;0;0;0;1;0;0;0;0;0;0;1;;1;0;0;0;0"


def write_table(tmp_path: Path, *rows: str, name: str = "S1X.csv") -> Path:
    path = tmp_path / name
    path.write_text(HEADER_1 + "\n".join(rows) + "\n", encoding="utf-8")
    return path


def test_a_small_table_reads(tmp_path: Path) -> None:
    path = write_table(tmp_path, GOOD_R, "", GOOD_P)
    rows = list(read_table(path))
    assert [(r.name, r.line, r.types) for r in rows] == [("S1R1", 3, "R"), ("S1P1", 5, "P")]
    assert rows[0].ee_flags == (0, 0, 0, 0, 0, 1)
    assert rows[1].ee_flags == (0, 0, 1, 0, 0, 0)
    assert rows[0].library_file == "S1X.csv"
    assert rows[0].extra["Manuell"] == "1"
    design = row_to_design(rows[1])
    assert design.metadata["serroblib"]["file"] == "S1X.csv"
    assert design.references[1] == "serroblib:S1X.csv:5"


def _replace(row: str, index: int, value: str) -> str:
    cells = row.split(";")
    cells[index] = value
    return ";".join(cells)


BAD_ROWS = {
    "missing column": (GOOD_R.rsplit(";", 1)[0], "27 columns, but a row of 1 joints"),
    "extra column": (GOOD_R + ";0", "29 columns, but a row of 1 joints in this table has 28"),
    "unknown type": (_replace(GOOD_R, 1, "X"), "unknown joint type 'X'"),
    "type against name": (_replace(GOOD_R, 1, "P"), "P in the table but R in the name"),
    "flag not 0/1": (_replace(GOOD_R, 12, "2"), "vx0"),
    "rate flag not 0/1": (_replace(GOOD_R, 20, "yes"), "phiz0"),
    "variable in d of R": (_replace(_replace(GOOD_R, 6, "0"), 7, "q1"), "out of place"),
    "variable missing": (_replace(GOOD_R, 6, "theta1"), "q1 is missing"),
    "variable of another joint": (_replace(GOOD_R, 6, "q2"), "q2 is out of place"),
    "variable in phi": (_replace(GOOD_R, 9, "q1"), "phix_NE"),
    "variable in a P theta": (_replace(GOOD_P, 6, "q1"), "out of place"),
    "code in an entry": (_replace(GOOD_R, 4, "__import__('os')"), "joint 1 alpha"),
    "attribute in an entry": (_replace(GOOD_R, 5, "os.sep"), "joint 1 a"),
    "bad name": (_replace(GOOD_R, 0, "robot1"), "not a chain name"),
    "joint count against header": (_replace(GOOD_R, 0, "S2RR1"), "header describes 1"),
}


@pytest.mark.parametrize("case", sorted(BAD_ROWS))
def test_malformed_rows_name_file_and_line(tmp_path: Path, case: str) -> None:
    bad, message = BAD_ROWS[case]
    path = write_table(tmp_path, GOOD_P, bad)
    with pytest.raises(InputFormatError) as info:
        list(read_table(path))
    text = str(info.value)
    assert text.startswith(f"{path}:4: "), text
    assert message in text
    assert info.value.problems[0].field == f"{path}:4"


def test_the_good_rows_before_a_bad_one_are_yielded(tmp_path: Path) -> None:
    path = write_table(tmp_path, GOOD_P, GOOD_R, _replace(GOOD_R, 1, "X"))
    reader = read_table(path)
    assert [next(reader).name, next(reader).name] == ["S1P1", "S1R1"]
    with pytest.raises(InputFormatError, match=r":5: joint 1: unknown joint type"):
        next(reader)


def test_a_name_twice_in_a_table_is_refused(tmp_path: Path) -> None:
    path = write_table(tmp_path, GOOD_R, GOOD_P, GOOD_R)
    with pytest.raises(InputFormatError, match=r":5: S1R1 is already on line 3"):
        list(read_table(path))


def test_malformed_headers_and_files(tmp_path: Path) -> None:
    headerless = tmp_path / "a.csv"
    headerless.write_text(GOOD_R + "\n", encoding="utf-8")
    with pytest.raises(InputFormatError, match=r"a\.csv:1: .*two header rows"):
        list(read_table(headerless))
    wrong = tmp_path / "b.csv"
    wrong.write_text(HEADER_1.replace(";alpha;", ";alfa;") + GOOD_R + "\n", encoding="utf-8")
    with pytest.raises(InputFormatError, match=r"b\.csv:2: joint 1: the header columns"):
        list(read_table(wrong))
    not_serroblib = tmp_path / "c.csv"
    not_serroblib.write_text("x;y\n1;2\n", encoding="utf-8")
    with pytest.raises(InputFormatError, match=r"c\.csv:1: not a SerRobLib table"):
        list(read_table(not_serroblib))
    binary = tmp_path / "d.csv"
    binary.write_bytes(HEADER_1.encode() + b"\xff\xfe\x00;\n")
    with pytest.raises(InputFormatError, match=r"d\.csv:\d+: not UTF-8"):
        list(read_table(binary))
    with pytest.raises(InputFormatError, match="cannot read"):
        list(read_table(tmp_path / "missing.csv"))


def test_a_folder_is_searched_recursively_in_path_order(tmp_path: Path) -> None:
    (tmp_path / "mdl_1dof" / "deeper").mkdir(parents=True)
    write_table(tmp_path / "mdl_1dof" / "deeper", GOOD_P, name="A.csv")
    write_table(tmp_path / "mdl_1dof", GOOD_R, name="S1R.csv")
    write_table(tmp_path, _replace(GOOD_R, 0, "S1R2"), name="Z.csv")
    (tmp_path / "mdl_1dof" / "notes.txt").write_text("not a table", encoding="utf-8")
    rows = list(read_tables(tmp_path))
    # path order compares part by part, upper case first:
    # Z.csv < mdl_1dof/S1R.csv < mdl_1dof/deeper/A.csv
    assert [(r.name, Path(r.file).name) for r in rows] == [
        ("S1R2", "Z.csv"),
        ("S1R1", "S1R.csv"),
        ("S1P1", "A.csv"),
    ]
    assert [r.library_file for r in rows] == ["Z.csv", "mdl_1dof/S1R.csv", "mdl_1dof/deeper/A.csv"]
    doc = row_to_document(rows[1])
    assert doc["joints"][0]["axis"]["point"] == [0.0, 0.0, round(generic_value("d1", "length"), 12)]
    assert doc["references"][1] == "serroblib:mdl_1dof/S1R.csv:3"
