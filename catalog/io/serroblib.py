"""Reading the serial-chain tables of SerRobLib and turning their rows into designs.

SerRobLib (M. Schappler, Leibniz Universität Hannover, MIT licence) lists serial
robot structures as semicolon-separated tables, one per joint sequence
(``mdl_4dof/S4RPRR.csv``). Each table has two header rows; every further row is
one chain:

- ``Name`` (``S4RPRR1``: ``S``, the joint count, the joint letters, a serial
  number and an optional ``V<k>`` variant);
- per joint ``Typ; beta; b; alpha; a; theta; d; offset``, the modified
  Denavit-Hartenberg parameters of Khalil and Kleinfinger: the transform from
  frame i-1 to frame i is ``Rz(beta) Tz(b) Rx(alpha) Tx(a) Rz(theta) Tz(d)``, and
  the joint variable ``q<i>`` stands in ``theta`` (R) or ``d`` (P), shifted by
  ``offset``;
- ``phi_N_E``: three XYZ Euler angles from the last frame to the end-effector frame;
- nine 0/1 end-effector flags, the first six ``vx0 vy0 vz0 wx0 wy0 wz0`` (which
  velocity components of the end-effector point and of the end-effector the chain
  produces, in base coordinates), the last three the same for Euler-angle rates;
- further named columns (the joint that last moves the end-effector position, a
  joint-group string, where the chain came from).

Entries are numbers, expressions of ``pi`` or free symbols (``a2``, ``d3``,
``theta1``): a free symbol is a generic non-zero length or angle, so it is the
``0`` and ``pi/2`` entries that make axes intersect, parallel or perpendicular.
:func:`row_to_document` places every free symbol and every joint variable at a
deterministic generic value (:func:`generic_value`) and writes the chain as a
design document with each joint axis in the base frame; :func:`row_to_design`
validates it with :func:`catalog.io.documents.load_design`.

Expressions are read by a small evaluator over :mod:`ast` (numbers, ``pi``,
``+ - * /``, unary signs, parentheses, identifiers as free symbols); nothing is
ever passed to :func:`eval`.
"""

from __future__ import annotations

import ast
import csv
import hashlib
import math
import re
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path, PurePath
from typing import Any, Literal, NamedTuple

import numpy as np
from numpy.typing import NDArray

from catalog.errors import InputFormatError, Problem
from catalog.io.documents import load_design
from catalog.model import Design

__all__ = [
    "JOINT_COLUMNS",
    "REFERENCE",
    "Expression",
    "ExpressionError",
    "MDHJoint",
    "SerRobLibRow",
    "chain_frames",
    "evaluate",
    "generic_joint_value",
    "generic_value",
    "joint_variable_index",
    "parse_expression",
    "read_table",
    "read_tables",
    "row_to_design",
    "row_to_document",
    "semicolon_rows",
    "symbol_kind",
]

#: The literature reference every imported chain carries.
REFERENCE = (
    "Schappler, M., SerRobLib: serial robot structures library, "
    "Leibniz Universität Hannover (MIT licence)"
)

#: The columns of one joint, in table order.
JOINT_COLUMNS = ("Typ", "beta", "b", "alpha", "a", "theta", "d", "offset")

_PHI_COLUMNS = ("phix_NE", "phiy_NE", "phiz_NE")
_FLAG_COLUMNS = (
    "vx0",
    "vy0",
    "vz0",
    "wx0",
    "wy0",
    "wz0",
    "phix0",
    "phiy0",
    "phiz0",
)
_JOINT_TYPES = ("R", "P")
_NAME = re.compile(r"^S(\d+)([A-Za-z]+?)(\d+)(?:V\d+)?$")
_JOINT_VARIABLE = re.compile(r"^q(\d+)$")
_MAX_EXPRESSION = 200
_DECIMALS = 12  # geometry is written rounded, so the same row gives the same bytes

Kind = Literal["length", "angle"]
FloatArray = NDArray[np.float64]


# ---------------------------------------------------------------------------
# Expressions


class ExpressionError(ValueError):
    """An entry is not an expression the evaluator accepts, or cannot be evaluated."""


_BINARY: dict[type[ast.operator], str] = {
    ast.Add: "+",
    ast.Sub: "-",
    ast.Mult: "*",
    ast.Div: "/",
}


def _check_node(node: ast.expr, text: str, symbols: set[str]) -> None:
    """Refuse everything but numbers, names, ``+ - * /`` and unary signs."""
    if isinstance(node, ast.Constant):
        value = node.value
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ExpressionError(f"{text!r}: only numbers are allowed, not {value!r}")
    elif isinstance(node, ast.Name):
        if node.id != "pi":
            symbols.add(node.id)
    elif isinstance(node, ast.BinOp):
        if type(node.op) not in _BINARY:
            raise ExpressionError(f"{text!r}: only + - * / are allowed")
        _check_node(node.left, text, symbols)
        _check_node(node.right, text, symbols)
    elif isinstance(node, ast.UnaryOp):
        if not isinstance(node.op, ast.USub | ast.UAdd):
            raise ExpressionError(f"{text!r}: only a unary + or - is allowed")
        _check_node(node.operand, text, symbols)
    else:
        raise ExpressionError(
            f"{text!r}: {type(node).__name__.lower()} is not allowed "
            "(numbers, pi, symbols, + - * / and parentheses only)"
        )


def _value(node: ast.expr, bindings: Mapping[str, float], text: str) -> float:
    if isinstance(node, ast.Constant):
        assert isinstance(node.value, int | float)  # checked when parsed
        return float(node.value)
    if isinstance(node, ast.Name):
        if node.id == "pi":
            return math.pi
        try:
            return float(bindings[node.id])
        except KeyError:
            raise ExpressionError(f"{text!r}: the free symbol {node.id!r} has no value") from None
    if isinstance(node, ast.UnaryOp):
        operand = _value(node.operand, bindings, text)
        return -operand if isinstance(node.op, ast.USub) else operand
    assert isinstance(node, ast.BinOp)
    left = _value(node.left, bindings, text)
    right = _value(node.right, bindings, text)
    op = _BINARY[type(node.op)]
    if op == "+":
        return left + right
    if op == "-":
        return left - right
    if op == "*":
        return left * right
    if right == 0.0:
        raise ExpressionError(f"{text!r}: division by zero")
    return left / right


@dataclass(frozen=True)
class Expression:
    """A parsed table entry: its text and its free symbols (``pi`` is not one)."""

    text: str
    symbols: frozenset[str]
    tree: ast.expr = field(repr=False, compare=False)

    def evaluate(self, bindings: Mapping[str, float] | None = None) -> float:
        """The value, with every free symbol taken from ``bindings``.

        Raises :class:`ExpressionError` for an unbound symbol, a division by zero
        or a result that is not a finite number.
        """
        result = _value(self.tree, bindings or {}, self.text)
        if not math.isfinite(result):
            raise ExpressionError(f"{self.text!r}: the value is not a finite number")
        return result


def parse_expression(text: str) -> Expression:
    """Parse a table entry such as ``0``, ``-pi/2``, ``2*pi/3``, ``a2`` or ``q3``.

    Raises :class:`ExpressionError` for anything else (calls, attributes,
    subscripts, strings, powers, syntax errors, an empty entry).
    """
    return _parse_expression(text)


@lru_cache(maxsize=4096)
def _parse_expression(text: str) -> Expression:
    stripped = text.strip()
    if not stripped:
        raise ExpressionError("an empty entry is not an expression")
    if len(stripped) > _MAX_EXPRESSION:
        raise ExpressionError(f"an expression is at most {_MAX_EXPRESSION} characters long")
    try:
        tree = ast.parse(stripped, mode="eval")
    except SyntaxError:
        raise ExpressionError(f"{stripped!r} is not an expression") from None
    symbols: set[str] = set()
    _check_node(tree.body, stripped, symbols)
    return Expression(stripped, frozenset(symbols), tree.body)


def evaluate(text: str, bindings: Mapping[str, float] | None = None) -> float:
    """Parse and evaluate ``text``; every free symbol must be bound in ``bindings``."""
    return parse_expression(text).evaluate(bindings)


def joint_variable_index(symbol: str) -> int | None:
    """``i`` for the joint variable ``q<i>``, else ``None``."""
    m = _JOINT_VARIABLE.match(symbol)
    return int(m.group(1)) if m else None


# ---------------------------------------------------------------------------
# Generic values


_RANGES: dict[str, tuple[float, float]] = {
    "length": (0.1, 0.5),  # metres
    "angle": (0.2, 1.3),  # radians: inside (0, pi/2), away from its ends
}


def generic_value(symbol: str, kind: Kind) -> float:
    """The generic value of a free symbol: a length in [0.1, 0.5) m or an angle in [0.2, 1.3) rad.

    Derived from the SHA-256 of the kind and the name, so the same symbol always
    gets the same value, whatever the process or platform. The angles stay at
    least 0.27 rad from every multiple of pi/2.
    """
    if kind not in _RANGES:
        raise ValueError(f"kind must be 'length' or 'angle', not {kind!r}")
    return _generic_value(symbol, kind)


@lru_cache(maxsize=4096)
def _generic_value(symbol: str, kind: Kind) -> float:
    low, high = _RANGES[kind]
    digest = hashlib.sha256(f"serroblib/{kind}/{symbol}".encode()).digest()
    fraction = int.from_bytes(digest[:8], "big") / 2.0**64
    return low + (high - low) * fraction


def generic_joint_value(index: int, joint_type: str) -> float:
    """The generic value of the variable ``q<index>``: an angle (R) or a length (P)."""
    if joint_type == "R":
        return generic_value(f"q{index}", "angle")
    if joint_type == "P":
        return generic_value(f"q{index}", "length")
    raise ValueError(f"joint type must be 'R' or 'P', not {joint_type!r}")


# ---------------------------------------------------------------------------
# Rows


class MDHJoint(NamedTuple):
    """One joint's entries as written in the table (stripped strings)."""

    type: str
    beta: str
    b: str
    alpha: str
    a: str
    theta: str
    d: str
    offset: str


@dataclass(frozen=True)
class SerRobLibRow:
    """One chain of a SerRobLib table, as written.

    ``file`` is the table's path as it was read and ``line`` the row's 1-based line
    in it; ``types`` the joint letters (``"RPRR"``); ``joints`` the per-joint MDH
    entries; ``phi_ne`` the three entries of ``phi_N_E``; ``ee_flags`` the flags
    ``vx0 vy0 vz0 wx0 wy0 wz0``; ``extra`` every further column by its header name
    (the Euler-rate flags ``phix0 phiy0 phiz0`` included). A column name the
    header uses twice is qualified by its group heading, ``group/name``.
    """

    name: str
    file: str
    line: int
    types: str
    joints: tuple[MDHJoint, ...]
    phi_ne: tuple[str, str, str]
    ee_flags: tuple[int, int, int, int, int, int]
    extra: dict[str, str]

    @property
    def library_file(self) -> str:
        """The table's path inside the library (``mdl_4dof/S4RPRR.csv``), else its file name.

        This, not the local path, goes into documents, so a chain imported from
        two checkouts of the library is the same design.
        """
        parts = PurePath(self.file).parts
        for k in range(len(parts) - 1, -1, -1):
            if re.fullmatch(r"mdl_\d+dof", parts[k]):
                return "/".join(parts[k:])
        return PurePath(self.file).name


@dataclass(frozen=True)
class _Header:
    joints: int
    extra_names: tuple[str, ...]

    @property
    def width(self) -> int:
        fixed = len(_PHI_COLUMNS) + len(_FLAG_COLUMNS)
        return 1 + len(JOINT_COLUMNS) * self.joints + fixed + len(self.extra_names)


def _error(file: str, line: int, message: str) -> InputFormatError:
    return InputFormatError(f"{file}:{line}: {message}", [Problem(f"{file}:{line}", message)])


def _parse_header(file: str, groups: list[str], names: list[str]) -> _Header:
    names = [c.strip() for c in names]
    groups = [c.strip() for c in groups]
    if not groups or groups[0] != "Name" or not names or names[0] != "":
        raise _error(file, 1, "not a SerRobLib table: the first header row must begin with 'Name'")
    k = 1
    joints = 0
    while k < len(names) and names[k] == "Typ":
        found = names[k : k + len(JOINT_COLUMNS)]
        if tuple(found) != JOINT_COLUMNS:
            raise _error(
                file,
                2,
                f"joint {joints + 1}: the header columns are {';'.join(found)}, "
                f"expected {';'.join(JOINT_COLUMNS)}",
            )
        joints += 1
        k += len(JOINT_COLUMNS)
    if joints == 0:
        raise _error(file, 2, "the header names no joint (no 'Typ' column after 'Name')")
    tail = (*_PHI_COLUMNS, *_FLAG_COLUMNS)
    if tuple(names[k : k + len(tail)]) != tail:
        raise _error(
            file,
            2,
            f"after the {joints} joints the header must continue with {';'.join(tail)}",
        )
    start = k + len(tail)
    raw = [names[j] or f"column {j + 1}" for j in range(start, len(names))]
    group_of: list[str] = []
    current = ""
    for j in range(len(names)):
        if j < len(groups) and groups[j]:
            current = groups[j]
        group_of.append(current)
    extra_names = tuple(
        f"{group_of[start + j]}/{n}" if raw.count(n) > 1 else n for j, n in enumerate(raw)
    )
    if len(set(extra_names)) != len(extra_names):
        raise _error(file, 2, "the header names a further column twice in the same group")
    return _Header(joints, extra_names)


def _check_entry(file: str, line: int, where: str, text: str) -> Expression:
    try:
        return parse_expression(text)
    except ExpressionError as exc:
        raise _error(file, line, f"{where}: {exc}") from None


def _parse_row(file: str, line: int, cells: list[str], header: _Header) -> SerRobLibRow:
    cells = [c.strip() for c in cells]
    name = cells[0]
    m = _NAME.match(name)
    if m is None:
        raise _error(
            file, line, f"{name!r} is not a chain name S<joints><letters><number>[V<variant>]"
        )
    count, letters = int(m.group(1)), m.group(2)
    if count != len(letters):
        raise _error(file, line, f"{name}: the name says {count} joints but has letters {letters}")
    if count != header.joints:
        raise _error(
            file,
            line,
            f"{name} has {count} joints but the table's header describes {header.joints}",
        )
    if len(cells) != header.width:
        raise _error(
            file,
            line,
            f"{name}: {len(cells)} columns, but a row of {count} joints in this table has "
            f"{header.width}",
        )

    joints: list[MDHJoint] = []
    for i in range(1, count + 1):
        entry = MDHJoint(*cells[1 + 8 * (i - 1) : 1 + 8 * i])
        if entry.type not in _JOINT_TYPES:
            raise _error(
                file, line, f"joint {i}: unknown joint type {entry.type!r} (expected R or P)"
            )
        if entry.type != letters[i - 1].upper():
            raise _error(
                file,
                line,
                f"joint {i} is {entry.type} in the table but {letters[i - 1]} in the name {name}",
            )
        variable_column = "theta" if entry.type == "R" else "d"
        has_variable = False
        for column in JOINT_COLUMNS[1:]:
            expr = _check_entry(file, line, f"joint {i} {column}", getattr(entry, column))
            for symbol in sorted(expr.symbols):
                k = joint_variable_index(symbol)
                if k is not None and (k != i or column != variable_column):
                    raise _error(
                        file,
                        line,
                        f"joint {i} {column}: the joint variable {symbol} is out of place "
                        f"(q<i> belongs in joint i's theta for R, d for P)",
                    )
            has_variable = has_variable or f"q{i}" in expr.symbols
        if not has_variable:
            raise _error(
                file,
                line,
                f"joint {i} ({entry.type}): its variable q{i} is missing from {variable_column}",
            )
        joints.append(entry)

    k = 1 + 8 * count
    phi = cells[k : k + 3]
    for axis, text in zip("xyz", phi, strict=True):
        expr = _check_entry(file, line, f"phi{axis}_NE", text)
        if any(joint_variable_index(s) is not None for s in expr.symbols):
            raise _error(file, line, f"phi{axis}_NE: a joint variable is out of place")
    flags = cells[k + 3 : k + 12]
    for flag_name, text in zip(_FLAG_COLUMNS, flags, strict=True):
        if text not in ("0", "1"):
            raise _error(file, line, f"the flag {flag_name} is {text!r}, not 0 or 1")
    ee_flags = (
        int(flags[0]),
        int(flags[1]),
        int(flags[2]),
        int(flags[3]),
        int(flags[4]),
        int(flags[5]),
    )
    extra = dict(zip(_FLAG_COLUMNS[6:], flags[6:], strict=True))
    extra.update(zip(header.extra_names, cells[k + 12 :], strict=True))
    return SerRobLibRow(
        name=name,
        file=file,
        line=line,
        types="".join(j.type for j in joints),
        joints=tuple(joints),
        phi_ne=(phi[0], phi[1], phi[2]),
        ee_flags=ee_flags,
        extra=extra,
    )


def semicolon_rows(path: str | Path) -> Iterator[tuple[int, list[str]]]:
    """``(line, cells)`` for every row of a semicolon-separated table that is not blank
    (UTF-8, a byte-order mark allowed): the tables of SerRobLib and ParRobLib.

    Raises :class:`~catalog.errors.InputFormatError` naming the file (and the line)
    for a file that cannot be read, is not a table or is not UTF-8 text.
    """
    file = str(path)
    try:
        handle = open(path, encoding="utf-8-sig", newline="")  # noqa: SIM115
    except OSError as exc:
        raise InputFormatError(f"{file}: cannot read: {exc.strerror}") from None
    with handle:
        reader = csv.reader(handle, delimiter=";", strict=True)
        try:
            for cells in reader:
                if any(c.strip() for c in cells):
                    yield reader.line_num, cells
        except csv.Error as exc:
            raise _error(file, reader.line_num, f"not a readable table: {exc}") from None
        except UnicodeDecodeError:
            raise _error(file, reader.line_num + 1, "not UTF-8 text") from None


def read_table(path: str | Path) -> Iterator[SerRobLibRow]:
    """The rows of one SerRobLib table, in file order.

    Blank lines are skipped. Raises :class:`~catalog.errors.InputFormatError`
    naming the file and line for an unreadable file, a malformed header or row
    (wrong column count for its joint count, unknown joint type, a flag not 0/1,
    a joint variable missing or in the wrong column, an entry that is not an
    expression) or a name the table already has.
    """
    file = str(path)
    rows = semicolon_rows(path)
    groups = next(rows, None)
    names = next(rows, None)
    if groups is None or names is None:
        raise _error(file, 1, "a SerRobLib table has two header rows")
    header = _parse_header(file, groups[1], names[1])
    seen: dict[str, int] = {}
    for line, cells in rows:
        row = _parse_row(file, line, cells, header)
        if row.name in seen:
            raise _error(file, line, f"{row.name} is already on line {seen[row.name]}")
        seen[row.name] = line
        yield row


def read_tables(path: str | Path) -> Iterator[SerRobLibRow]:
    """The rows of a table, or of every ``*.csv`` under a folder (recursively, sorted by path)."""
    root = Path(path)
    if not root.is_dir():
        yield from read_table(root)
        return
    for table in sorted(p for p in root.rglob("*.csv") if p.is_file()):
        yield from read_table(table)


# ---------------------------------------------------------------------------
# Geometry


def _rot_z(angle: float) -> FloatArray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array(
        [[c, -s, 0.0, 0.0], [s, c, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]]
    )


def _rot_x(angle: float) -> FloatArray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array(
        [[1.0, 0.0, 0.0, 0.0], [0.0, c, -s, 0.0], [0.0, s, c, 0.0], [0.0, 0.0, 0.0, 1.0]]
    )


def _trans(x: float, z: float) -> FloatArray:
    t = np.eye(4)
    t[0, 3] = x
    t[2, 3] = z
    return t


def _mdh(beta: float, b: float, alpha: float, a: float, theta: float, d: float) -> FloatArray:
    """``Rz(beta) Tz(b) Rx(alpha) Tx(a) Rz(theta) Tz(d)``."""
    result: FloatArray = (
        _rot_z(beta) @ _trans(0.0, b) @ _rot_x(alpha) @ _trans(a, 0.0) @ _rot_z(theta)
    ) @ _trans(0.0, d)
    return result


def symbol_kind(column: str, joint_type: str) -> Kind:
    """What a free symbol in ``column`` of a joint of ``joint_type`` stands for."""
    if column in ("b", "a", "d") or (column == "offset" and joint_type == "P"):
        return "length"
    return "angle"


def _bound(expr: Expression, kind: Kind) -> dict[str, float]:
    return {s: generic_value(s, kind) for s in expr.symbols}


def _joint_values(row: SerRobLibRow, i: int, joint: MDHJoint) -> dict[str, float]:
    """Joint ``i``'s MDH parameters at the generic configuration (the offset folded in)."""
    values: dict[str, float] = {}
    for column in JOINT_COLUMNS[1:]:
        expr = parse_expression(getattr(joint, column))
        bindings = _bound(expr, symbol_kind(column, joint.type))
        if f"q{i}" in bindings:
            bindings[f"q{i}"] = generic_joint_value(i, joint.type)
        try:
            values[column] = expr.evaluate(bindings)
        except ExpressionError as exc:
            raise _error(row.file, row.line, f"joint {i} {column}: {exc}") from None
    variable = "theta" if joint.type == "R" else "d"
    values[variable] += values.pop("offset")
    return values


def chain_frames(row: SerRobLibRow) -> list[FloatArray]:
    """The frames ``0_T_i`` (4x4, base coordinates) of joints 1..n at the generic configuration.

    Joint i's axis is the z axis of frame i through its origin, for R and P alike
    (the variable of a P joint sits in ``d``, a translation along that z axis).
    """
    frames: list[FloatArray] = []
    current = np.eye(4)
    for i, joint in enumerate(row.joints, start=1):
        v = _joint_values(row, i, joint)
        current = current @ _mdh(v["beta"], v["b"], v["alpha"], v["a"], v["theta"], v["d"])
        frames.append(current)
    return frames


def _clean(v: FloatArray) -> list[float]:
    return [round(float(c), _DECIMALS) + 0.0 for c in v]


def _direction(v: FloatArray) -> list[float]:
    return _clean(v / np.linalg.norm(v))


# ---------------------------------------------------------------------------
# Documents and designs


def row_to_document(row: SerRobLibRow) -> dict[str, Any]:
    """The chain as a design document (links + joints form) at the generic configuration.

    Links ``base, L1 .. L(n-1), ee``; joints ``J1 .. Jn`` (R or P) with their axes
    in the base frame: joint i along z of frame i, through frame i's origin (a P
    joint has a direction only). ``end_effector_point`` is the origin of the last
    frame, the point whose velocity the ``vx0 vy0 vz0`` flags describe. The
    metadata keep the row's name, library file, line, flags, ``phi_N_E``, the
    further columns and the generic values of its symbols.
    """
    frames = chain_frames(row)
    n = len(row.joints)
    links = ["base", *(f"L{i}" for i in range(1, n)), "ee"]
    joints: list[dict[str, Any]] = []
    for i, (joint, frame) in enumerate(zip(row.joints, frames, strict=True), start=1):
        axis: dict[str, Any] = {"direction": _direction(frame[:3, 2])}
        if joint.type == "R":
            axis["point"] = _clean(frame[:3, 3])
        joints.append(
            {"id": f"J{i}", "type": joint.type, "links": [links[i - 1], links[i]], "axis": axis}
        )

    parameters: dict[str, float] = {}
    for i, joint in enumerate(row.joints, start=1):
        for column in JOINT_COLUMNS[1:]:
            kind = symbol_kind(column, joint.type)
            for symbol in sorted(parse_expression(getattr(joint, column)).symbols):
                if symbol == f"q{i}":
                    parameters[symbol] = generic_joint_value(i, joint.type)
                else:
                    parameters.setdefault(symbol, generic_value(symbol, kind))

    library_file = row.library_file
    info: dict[str, Any] = {
        "name": row.name,
        "file": library_file,
        "line": row.line,
        "ee_flags": list(row.ee_flags),
        "phi_ne": list(row.phi_ne),
    }
    for key, value in row.extra.items():
        info.setdefault(key, value)
    info.setdefault("generic_values", dict(sorted(parameters.items())))
    return {
        "format": "manipcat/1",
        "name": row.name,
        "description": (
            f"SerRobLib serial chain {row.name} ({row.types}) at a generic configuration "
            "of its free parameters and joint variables"
        ),
        "references": [REFERENCE, f"serroblib:{library_file}:{row.line}"],
        "base": "base",
        "end_effector": "ee",
        "end_effector_point": _clean(frames[-1][:3, 3]),
        "links": links,
        "joints": joints,
        "metadata": {"serroblib": info},
    }


def row_to_design(row: SerRobLibRow) -> Design:
    """:func:`row_to_document` validated by :func:`~catalog.io.documents.load_design`.

    The source of any error is ``file:line``.
    """
    return load_design(row_to_document(row), source=f"{row.file}:{row.line}")
