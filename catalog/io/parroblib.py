"""Reading ParRobLib's symmetric parallel robots and assembling them as designs.

ParRobLib (M. Schappler, Leibniz Universität Hannover, MIT licence) lists the
symmetric parallel robots found by a structure synthesis, one folder per motion
type (``sym_3T0R``). Each folder has a list ``sym_<t>T<r>R_list.csv`` with one
row per robot (``Name;Beinkette;Gelenkgruppen``: the robot, its leg's SerRobLib
chain, the groups of parallel joint axes along the leg) and, per leg family, an
``actuation.csv`` with one row per actuation (the actuated joints of every leg,
the rank loss of the platform's DOF with those joints held, and the value of
every free alpha/theta angle of the leg: ``p`` 0, ``o`` pi/2, ``b`` 0 or pi/2,
``a`` any).

A robot of ``n`` legs becomes a design in the ``legs:`` form, one design per
actuation:

1. **The leg** is its SerRobLib row (:mod:`catalog.io.serroblib`). Its free
   lengths take SerRobLib's generic values, except those the synthesis zeroed
   (``a1 = d1 = 0``, and ``a2 = d2 = 0`` after a first prismatic joint); its free
   alpha/theta angles take the values the actuation's last column codes, one
   letter per symbol in alphabetical order of the symbol names (``a`` keeps the
   generic angle); its joint variables are the unknowns of the assembly.
2. **The base and platform frames** of the legs follow the coupling methods
   ``G1``-``G10`` and ``P1``-``P10`` of the name (:func:`base_frames`,
   :func:`platform_frames`), with the radii and angles of :class:`Dimensions`.
3. **Assembly.** The legs do not close by themselves: :func:`closed_configurations` solves
   the loop closure (each leg's last frame at its platform frame: the point and
   the joint axis) by damped minimum-norm Gauss-Newton over the legs' joint
   variables and the platform pose coordinates that the motion type allows (the
   orientation is held at the identity for a translational platform, and a
   platform that may tilt is closed level first), from
   several starts drawn from a generator seeded by the robot's name. A
   configuration is kept when it closes and the numeric core finds it regular
   (neither the joints' nor the end-effector's motion singular); among the
   regular ones found, the robot takes the operation mode where its platform
   moves most, and each actuation a configuration where it holds the platform
   when there is one (:func:`robot_documents`).

:func:`robot_documents` yields the designs; :func:`agreement` checks a design
against the library: the parallel-axis groups against ``Gelenkgruppen``, the
platform's motion against the folder's flags, and the actuation against the
rank loss.
"""

from __future__ import annotations

import csv
import hashlib
import io
import itertools
import json
import math
import re
import string
from collections import Counter
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass, field, replace
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from catalog.errors import InputFormatError, ManipcatError
from catalog.geometry import cross, parallel_groups
from catalog.io.documents import load_design
from catalog.io.serroblib import (
    JOINT_COLUMNS,
    SerRobLibRow,
    generic_joint_value,
    generic_value,
    parse_expression,
    read_tables,
    semicolon_rows,
    symbol_kind,
)
from catalog.kinematics.lie import skew
from catalog.kinematics.linalg import DAMPING_LIMIT, DAMPING_START, damped_step, next_damping
from catalog.kinematics.motion import Mobility, MobilityOptions, analyze_mobility
from catalog.parallel import ordered_map, pool_size, process_pool

__all__ = [
    "AGREEMENT_FORMATS",
    "MOTION_FLAGS",
    "POINT_ONLY",
    "REFERENCE",
    "Actuation",
    "Agreement",
    "Assembly",
    "AssemblyError",
    "Dimensions",
    "Job",
    "LegJoint",
    "Robot",
    "agreement",
    "agreement_report",
    "assembly_document",
    "base_frames",
    "build",
    "close_loops",
    "closed_configurations",
    "end_effector_axis",
    "free_angles",
    "free_lengths",
    "groups_agree",
    "iter_documents",
    "leg_groups",
    "leg_joints",
    "platform_frames",
    "provenance",
    "read_actuations",
    "read_robot_list",
    "read_robots",
    "robot_documents",
]

FloatArray = NDArray[np.float64]

#: The literature reference every imported robot carries.
REFERENCE = (
    "Schappler, M., ParRobLib: parallel robot structures library, "
    "Leibniz Universität Hannover (MIT licence)"
)

#: ParRobLib's platform flags ``vx vy vz wx wy wz`` of each motion-type folder.
MOTION_FLAGS: dict[str, tuple[int, int, int, int, int, int]] = {
    "2T0R": (1, 1, 0, 0, 0, 0),
    "2T1R": (1, 1, 0, 0, 0, 1),
    "3T0R": (1, 1, 1, 0, 0, 0),
    "3T1R": (1, 1, 1, 0, 0, 1),
    "3T2R": (1, 1, 1, 1, 1, 0),
    "3T3R": (1, 1, 1, 1, 1, 1),
}

_ROBOT_NAME = re.compile(r"^P(\d)([RP]+)(\d+)(V\d+)?G(\d+)P(\d+)$")
_ACTUATION_NAME = re.compile(r"^(P\d[RP]+\d+(?:V\d+)?G\d+P\d+)A(\d+)$")
_ANGLE_CODES = {"p": 0.0, "o": math.pi / 2, "b": 0.0}


class AssemblyError(InputFormatError):
    """A robot of the library cannot be built: its leg is not in SerRobLib, or its
    legs do not close."""

    kind = "assembly-failed"


# ---------------------------------------------------------------------------
# Tables


@dataclass(frozen=True)
class Robot:
    """One row of a motion-type list: a robot, its leg chain and its couplings.

    ``family`` is the name without the couplings (``P3PRRR1``: the folder of its
    actuations); ``groups`` the leg's parallel-axis groups (``(1, 2, 2, 3, 3)``)
    or ``None`` where the list says ``?``; ``motion`` the folder's motion type.
    """

    name: str
    family: str
    legs: int
    leg_chain: str
    base_method: int
    platform_method: int
    groups: tuple[int, ...] | None
    motion: str
    file: str
    line: int

    @property
    def flags(self) -> tuple[int, int, int, int, int, int]:
        """The folder's platform flags ``vx vy vz wx wy wz``."""
        return MOTION_FLAGS[self.motion]


@dataclass(frozen=True)
class Actuation:
    """One row of an ``actuation.csv``: which joints of each leg are actuated.

    ``actuated`` holds one tuple of 0-based joint indices per leg; ``rank_loss``
    the platform DOF lost with those joints held (0: a valid actuation);
    ``angles`` the codes of the free angles, one string per alternative
    (``("pa",)``), empty when the leg has no free angle.
    """

    name: str
    robot: str
    number: int
    actuated: tuple[tuple[int, ...], ...]
    rank_loss: int
    angles: tuple[str, ...]
    file: str
    line: int


def _error(file: str, line: int, message: str) -> InputFormatError:
    return InputFormatError(f"{file}:{line}: {message}")


def _motion_of(folder: Path) -> str | None:
    m = re.fullmatch(r"sym_(\dT\dR)", folder.name)
    return m.group(1) if m and m.group(1) in MOTION_FLAGS else None


def _rows(path: Path) -> Iterator[tuple[int, list[str]]]:
    for line, cells in semicolon_rows(path):
        yield line, [c.strip() for c in cells]


def read_robot_list(path: str | Path) -> Iterator[Robot]:
    """The robots of one ``sym_<t>T<r>R_list.csv``, in file order."""
    path = Path(path)
    file = str(path)
    motion = _motion_of(path.parent)
    if motion is None:
        raise InputFormatError(f"{file}: not inside a motion-type folder sym_<t>T<r>R")
    rows = _rows(path)
    header = next(rows, None)
    if header is None or header[1][:3] != ["Name", "Beinkette", "Gelenkgruppen"]:
        raise _error(file, 1, "expected the header Name;Beinkette;Gelenkgruppen")
    for line, cells in rows:
        if len(cells) != 3:
            raise _error(file, line, f"expected 3 columns, got {len(cells)}")
        name, chain, groups_text = cells
        m = _ROBOT_NAME.match(name)
        if m is None:
            raise _error(file, line, f"{name!r} is not a ParRobLib robot name")
        legs, letters, number, variant, g, p = m.groups()
        if not re.fullmatch(rf"S{len(letters)}{letters}\d+(V\d+)?", chain):
            raise _error(file, line, f"leg chain {chain!r} does not match the robot's {letters}")
        groups: tuple[int, ...] | None = None
        if groups_text != "?":
            try:
                groups = tuple(int(x) for x in groups_text.split("-"))
            except ValueError:
                raise _error(file, line, f"joint groups {groups_text!r} are not 1-2-...") from None
            if len(groups) != len(letters):
                raise _error(file, line, f"joint groups {groups_text!r}: one per joint expected")
        yield Robot(
            name=name,
            family=f"P{legs}{letters}{number}{variant or ''}",
            legs=int(legs),
            leg_chain=chain,
            base_method=int(g),
            platform_method=int(p),
            groups=groups,
            motion=motion,
            file=file,
            line=line,
        )


def read_actuations(path: str | Path) -> Iterator[Actuation]:
    """The actuations of one ``actuation.csv``, in file order."""
    path = Path(path)
    file = str(path)
    rows = _rows(path)
    header = next(rows, None)
    if header is None or not header[1] or header[1][0] != "Name":
        raise _error(file, 1, "expected a header starting with Name")
    head = header[1]
    starts = [k for k, c in enumerate(head) if c.startswith("Aktuierung Bein")]
    try:
        loss_at = head.index("Rangverlust Plattform-FG")
    except ValueError:
        raise _error(file, 1, "no column 'Rangverlust Plattform-FG'") from None
    if not starts or starts[0] != 1:
        raise _error(file, 1, "expected the columns 'Aktuierung Bein <i>' after Name")
    bounds = [*starts, loss_at]
    width = len(head)
    for line, cells in rows:
        if len(cells) < loss_at + 1:
            raise _error(file, line, f"expected {width} columns, got {len(cells)}")
        m = _ACTUATION_NAME.match(cells[0])
        if m is None:
            raise _error(file, line, f"{cells[0]!r} is not a ParRobLib actuation name")
        actuated: list[tuple[int, ...]] = []
        for lo, hi in itertools.pairwise(bounds):
            flags = cells[lo:hi]
            if any(f not in ("0", "1") for f in flags):
                raise _error(file, line, f"actuation flags must be 0 or 1, got {flags}")
            actuated.append(tuple(k for k, f in enumerate(flags) if f == "1"))
        try:
            loss = int(cells[loss_at])
        except ValueError:
            raise _error(file, line, f"rank loss {cells[loss_at]!r} is not an integer") from None
        codes = cells[loss_at + 1] if len(cells) > loss_at + 1 else ""
        angles = tuple(a for a in codes.split(",") if a) if codes else ()
        if any(set(a) - set("poba") for a in angles):
            raise _error(file, line, f"angle codes {codes!r}: letters p, o, b or a expected")
        yield Actuation(
            name=cells[0],
            robot=m.group(1),
            number=int(m.group(2)),
            actuated=tuple(actuated),
            rank_loss=loss,
            angles=angles,
            file=file,
            line=line,
        )


def read_robots(path: str | Path) -> Iterator[Robot]:
    """The robots under ``path``: the library's root, one ``sym_<t>T<r>R`` folder,
    one family folder (``sym_3T0R/P3PRRR1``) or one list file, sorted by folder."""
    root = Path(path)
    if root.is_file():
        yield from read_robot_list(root)
        return
    if not root.is_dir():
        raise InputFormatError(f"{root}: no such file or folder")
    if _motion_of(root) is not None:
        yield from read_robot_list(root / f"{root.name}_list.csv")
        return
    if _motion_of(root.parent) is not None:  # one family
        for robot in read_robot_list(root.parent / f"{root.parent.name}_list.csv"):
            if robot.family == root.name:
                yield robot
        return
    folders = sorted(p for p in root.iterdir() if p.is_dir() and _motion_of(p) is not None)
    if not folders:
        raise InputFormatError(f"{root}: no sym_<t>T<r>R folder")
    for folder in folders:
        yield from read_robot_list(folder / f"{folder.name}_list.csv")


# ---------------------------------------------------------------------------
# Frames


def _rx(a: float) -> FloatArray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def _ry(a: float) -> FloatArray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _rz(a: float) -> FloatArray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _frame(R: FloatArray, r: FloatArray) -> FloatArray:
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = r
    return T


@dataclass(frozen=True)
class Dimensions:
    """The sizes the couplings take (metres, radians).

    ParRobLib's own defaults for the angles and pair distances: G4 and G8 tilt by
    30 degrees, legs in pairs are half a radius apart; P8's psi and P9/P10's phi
    default to 0 there, where P9 and P10 repeat P3 and P2, so a generic angle is
    taken here instead.
    """

    base_radius: float = 0.5
    platform_radius: float = 0.25
    base_tilt: float = math.radians(30.0)  # G4, G8
    base_pairs: float = 0.5  # G5-G8: pair distance over the base radius
    platform_pairs: float = 0.5  # P4-P6: pair distance over the platform radius
    platform_psi: float = 0.0  # P8
    platform_phi: float = math.radians(20.0)  # P9, P10
    height: float = 0.5  # the platform's first guess above the base plane


def _circle(legs: int, radius: float) -> list[tuple[float, FloatArray]]:
    out = []
    for i in range(legs):
        beta = 2.0 * math.pi * i / legs
        out.append((beta, _rz(beta) @ np.array([radius, 0.0, 0.0])))
    return out


def _pairs(
    legs: int, radius: float, distance: float, method: int
) -> list[tuple[float, FloatArray]]:
    if legs != 6:
        raise AssemblyError(f"coupling method {method} places 6 legs in pairs, not {legs}")
    out = []
    for k in range(3):
        gamma = 2.0 * math.pi * k / 3
        for j in (1, 2):
            out.append((gamma, _rz(gamma) @ np.array([radius, (-1) ** j * distance / 2, 0.0])))
    return out


def _oriented(kind: int, beta: float, tilt: float) -> FloatArray:
    """The rotations of the G1-G4 family at angle ``beta`` (``kind`` 1-4)."""
    if kind == 1:
        return _rz(math.pi / 2 + beta)
    if kind == 2:
        return _rx(-math.pi / 2) @ _ry(-beta) @ _rz(-math.pi / 2)
    if kind == 3:
        return _rx(-math.pi / 2) @ _ry(-math.pi / 2 - beta)
    return _rz(math.pi / 2 + beta) @ _rx(-tilt)


#: the platform coupling methods that couple a leg's end point and not its orientation
POINT_ONLY = frozenset({7})


def base_frames(method: int, legs: int, dims: Dimensions) -> FloatArray:
    """Each leg's base frame ``(legs, 4, 4)`` in base coordinates by method ``G<method>``.

    The leg's first joint axis is the frame's z axis through its origin.
    """
    r = dims.base_radius
    if method in (1, 2, 3, 4, 9, 10):
        places = _circle(legs, r)
    elif method in (5, 6, 7, 8):
        places = _pairs(legs, r, dims.base_pairs * r, method)
    else:
        raise AssemblyError(f"unknown base coupling method G{method}")
    frames = []
    for beta, point in places:
        if method == 9:
            R = _rx(math.pi / 2) @ _rz(math.pi / 2)
        elif method == 10:
            R = np.eye(3)
        else:
            R = _oriented((method - 1) % 4 + 1, beta, dims.base_tilt)
        frames.append(_frame(R, point))
    return np.stack(frames)


def platform_frames(method: int, legs: int, dims: Dimensions) -> FloatArray:
    """Each leg's coupling frame ``(legs, 4, 4)`` in platform coordinates by ``P<method>``.

    The leg's end-effector frame meets it. For P7 the orientation is whatever the
    leg reaches (:data:`POINT_ONLY`: only the point is coupled), and the frames
    returned have the platform's orientation.
    """
    r = dims.platform_radius
    if method in (1, 2, 3, 7, 8, 9, 10):
        places = _circle(legs, r)
    elif method in (4, 5, 6):
        places = _pairs(legs, r, dims.platform_pairs * r, method)
    else:
        raise AssemblyError(f"unknown platform coupling method P{method}")
    frames = []
    for beta, point in places:
        if method == 7:
            R = np.eye(3)
        elif method in (1, 2, 3):
            R = _oriented(method, beta, 0.0)
        elif method in (4, 5, 6):
            R = _oriented(method - 3, beta, 0.0)
        elif method == 8:
            R = _ry(math.pi / 2) @ _rx(dims.platform_psi)
        elif method == 9:
            R = _rx(-math.pi / 2) @ _ry(-math.pi / 2 - beta) @ _rx(-dims.platform_phi)
        else:
            R = _rx(-math.pi / 2) @ _ry(-beta) @ _rz(-math.pi / 2) @ _ry(-dims.platform_phi)
        frames.append(_frame(R, point))
    return np.stack(frames)


# ---------------------------------------------------------------------------
# Legs


@dataclass(frozen=True)
class LegJoint:
    """One joint of a leg: its type and MDH constants, the variable left out.

    The transform from frame i-1 to frame i is ``Rz(beta) Tz(b) Rx(alpha) Tx(a)
    Rz(theta + q) Tz(d)`` for R and ``... Rz(theta) Tz(d + q)`` for P (metres,
    radians).
    """

    type: str
    beta: float
    b: float
    alpha: float
    a: float
    theta: float
    d: float

    @cached_property
    def fixed(self) -> FloatArray:
        """``Rz(beta) Tz(b) Rx(alpha) Tx(a)`` ``(4, 4)``: the part the variable leaves."""
        T = _frame(_rz(self.beta) @ _rx(self.alpha), np.zeros(3))
        T[:3, 3] = _rz(self.beta) @ (
            np.array([0.0, 0.0, self.b]) + _rx(self.alpha) @ np.array([self.a, 0.0, 0.0])
        )
        return T


def _free_symbols(row: SerRobLibRow, columns: tuple[str, ...]) -> list[str]:
    """The free symbols of the leg's ``columns`` (its joint variables left out), sorted."""
    symbols: set[str] = set()
    for i, joint in enumerate(row.joints, start=1):
        for column in columns:
            symbols |= parse_expression(getattr(joint, column)).symbols - {f"q{i}"}
    return sorted(symbols)


def free_angles(row: SerRobLibRow) -> list[str]:
    """The leg's free alpha/theta symbols, in the order the angle codes follow."""
    return _free_symbols(row, ("alpha", "theta"))


def leg_joints(
    row: SerRobLibRow,
    codes: str,
    lengths: dict[str, float] | None = None,
    angles: dict[str, float] | None = None,
) -> tuple[LegJoint, ...]:
    """The leg's joints with its constants bound.

    Free lengths take SerRobLib's generic values, except ``a1 = d1 = 0`` and,
    after a first prismatic joint, ``a2 = d2 = 0``; free angles take ``codes``
    (one letter per symbol of :func:`free_angles`; ``a`` and a missing letter keep
    the generic angle). ``lengths`` and ``angles`` replace the generic values of
    the free lengths (metres) and the ``a``-coded angles (radians) they name.
    Raises :class:`~catalog.errors.InputFormatError` for codes longer than the
    leg's free angles.
    """
    names = free_angles(row)
    if len(codes) > len(names):
        raise InputFormatError(
            f"{row.name}: {len(codes)} angle codes {codes!r} for {len(names)} free angles"
        )
    bound: dict[str, float] = {}
    for k, name in enumerate(names):
        code = codes[k] if k < len(codes) else "a"
        if code in _ANGLE_CODES:
            bound[name] = _ANGLE_CODES[code]
        elif angles is not None and name in angles:
            bound[name] = angles[name]
    zeroed = {(1, "a"), (1, "d")}
    if row.joints[0].type == "P":
        zeroed |= {(2, "a"), (2, "d")}
    joints = []
    for i, joint in enumerate(row.joints, start=1):
        values: dict[str, float] = {}
        for column in JOINT_COLUMNS[1:]:
            expr = parse_expression(getattr(joint, column))
            bindings: dict[str, float] = {}
            for symbol in expr.symbols:
                if symbol == f"q{i}":
                    bindings[symbol] = 0.0
                elif symbol in bound:
                    bindings[symbol] = bound[symbol]
                elif (i, column) in zeroed:
                    bindings[symbol] = 0.0
                elif lengths is not None and symbol in lengths:
                    bindings[symbol] = lengths[symbol]
                else:
                    bindings[symbol] = generic_value(symbol, symbol_kind(column, joint.type))
            values[column] = expr.evaluate(bindings)
        variable = "theta" if joint.type == "R" else "d"
        values[variable] += values.pop("offset")
        joints.append(LegJoint(type=joint.type, **values))
    return tuple(joints)


def free_lengths(row: SerRobLibRow) -> list[str]:
    """The leg's free length symbols (in the b, a and d columns), sorted."""
    return _free_symbols(row, ("b", "a", "d"))


def end_effector_axis(row: SerRobLibRow) -> FloatArray:
    """The last joint's axis ``(3,)`` in the leg's end-effector frame.

    ParRobLib keeps SerRobLib's end-effector rotation ``phi_N_E`` (XYZ Euler
    angles) only for a leg with at most one rotational flag and resets it to the
    identity otherwise; the axis is z of the last frame, ``R_NE^T z``.
    """
    if sum(row.ee_flags[3:]) > 1:
        return np.array([0.0, 0.0, 1.0])
    a, b, c = (parse_expression(x).evaluate({}) for x in row.phi_ne)
    R_NE = _rx(a) @ _ry(b) @ _rz(c)
    return np.asarray(R_NE.T @ np.array([0.0, 0.0, 1.0]), dtype=np.float64)


def _leg_frames(
    joints: Sequence[LegJoint], bases: FloatArray, qs: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """Every leg's joint axes at its joint values: origins and z directions
    ``(legs, n, 3)`` in base coordinates, from the base frames ``(legs, 4, 4)``
    and the joint values ``qs`` ``(legs, n)`` (radians for R, metres for P)."""
    legs = len(bases)
    T = bases.copy()
    origins = np.empty((legs, len(joints), 3))
    axes = np.empty((legs, len(joints), 3))
    for k, joint in enumerate(joints):
        theta = joint.theta + (qs[:, k] if joint.type == "R" else 0.0)
        d = joint.d + (qs[:, k] if joint.type == "P" else 0.0)
        moving = np.zeros((legs, 4, 4))
        c, s_ = np.cos(theta), np.sin(theta)
        moving[:, 0, 0] = c
        moving[:, 0, 1] = -s_
        moving[:, 1, 0] = s_
        moving[:, 1, 1] = c
        moving[:, 2, 2] = 1.0
        moving[:, 2, 3] = d
        moving[:, 3, 3] = 1.0
        T = T @ joint.fixed @ moving
        origins[:, k] = T[:, :3, 3]
        axes[:, k] = T[:, :3, 2]
    return origins, axes


# ---------------------------------------------------------------------------
# Assembly


#: the platform pose coordinates each motion type lets the assembly move:
#: translations x y z, rotations about x y z (base axes); a planar platform's
#: height is free too (ParRobLib closes a planar robot's x, y and rotation about
#: z only, so the height is whatever the legs give)
_POSE_COORDINATES: dict[str, tuple[int, ...]] = {
    "2T0R": (0, 1, 2),
    "2T1R": (0, 1, 2, 5),
    "3T0R": (0, 1, 2),
    "3T1R": (0, 1, 2, 5),
    "3T2R": (0, 1, 2, 3, 4),
    "3T3R": (0, 1, 2, 3, 4, 5),
}


@dataclass(frozen=True)
class Assembly:
    """A closed configuration: per leg its joint origins and axes ``(n, 3)`` (base
    coordinates), and the platform's position ``(3,)`` and rotation ``(3, 3)``."""

    origins: tuple[FloatArray, ...]
    axes: tuple[FloatArray, ...]
    platform_position: FloatArray
    platform_rotation: FloatArray
    start: int
    residual: float
    dimensions: Dimensions
    joint_values: tuple[FloatArray, ...] = field(default=())


def _rotation(w: FloatArray) -> FloatArray:
    """``exp([w]x)`` (Rodrigues)."""
    angle = float(np.linalg.norm(w))
    if angle < 1e-15:
        return np.eye(3) + skew(w)
    k = skew(w / angle)
    return np.eye(3) + math.sin(angle) * k + (1.0 - math.cos(angle)) * (k @ k)


def _residual_and_jacobian(
    joints: Sequence[LegJoint],
    bases: FloatArray,
    points: FloatArray,
    directions: FloatArray | None,
    qs: FloatArray,
    position: FloatArray,
    rotation: FloatArray,
    pose: tuple[int, ...],
) -> tuple[FloatArray, FloatArray]:
    """The closure residual and its Jacobian over the joint values and ``pose``.

    Per leg: its last frame's origin minus its coupling point (``points[i]`` in
    platform coordinates), and, unless ``directions`` is ``None``, the last joint's
    axis crossed with its coupling direction ``directions[i]`` (zero when they are
    parallel, either sense: an axis is a line). Rows leg by leg, columns the joint
    values leg by leg, then the pose coordinates.
    """
    legs, n = qs.shape
    per_leg = 3 if directions is None else 6
    origins, axes = _leg_frames(joints, bases, qs)
    tip, z = origins[:, -1], axes[:, -1]  # (legs, 3)
    b_world = points @ rotation.T
    revolute = np.array([j.type == "R" for j in joints])
    # d tip / d q: z_k x (tip - o_k) for R, z_k for P         (legs, n, 3)
    d_tip = np.where(revolute[None, :, None], cross(axes, tip[:, None] - origins), axes)
    blocks = np.zeros((legs, per_leg, legs, n))
    blocks[np.arange(legs), :3, np.arange(legs)] = d_tip.transpose(0, 2, 1)
    pose_part = np.zeros((legs, per_leg, len(pose)))
    residual = np.zeros((legs, per_leg))
    residual[:, :3] = tip - (position + b_world)
    for c, coord in enumerate(pose):
        if coord < 3:
            pose_part[:, coord, c] = -1.0
        else:  # d(R b)/dw = -[R b]x, and the residual carries -R b
            pose_part[:, :3, c] = _unit_cross(coord - 3, b_world)
    if directions is not None:
        t = directions @ rotation.T  # (legs, 3)
        residual[:, 3:] = cross(z, t)
        # d(z x t)/dq = (z_k x z) x t for R, 0 for P
        d_axis = np.where(revolute[None, :, None], cross(cross(axes, z[:, None]), t[:, None]), 0.0)
        blocks[np.arange(legs), 3:, np.arange(legs)] = d_axis.transpose(0, 2, 1)
        for c, coord in enumerate(pose):
            if coord >= 3:  # d(z x t)/dw = z x (w x t)
                pose_part[:, 3:, c] = cross(z, -_unit_cross(coord - 3, t))
    J = np.concatenate(
        [blocks.reshape(legs * per_leg, legs * n), pose_part.reshape(legs * per_leg, -1)], axis=1
    )
    return residual.reshape(-1), J


def _unit_cross(axis: int, v: FloatArray) -> FloatArray:
    """``-(e_axis x v)`` for vectors ``v`` ``(..., 3)``: the column ``axis`` of ``[v]x``."""
    e = np.zeros(3)
    e[axis] = 1.0
    return -cross(e, v)


def _seed(name: str) -> int:
    return int.from_bytes(hashlib.sha256(f"parroblib/{name}".encode()).digest()[:8], "big")


def step_pose(
    qs: FloatArray,
    position: FloatArray,
    rotation: FloatArray,
    step: FloatArray,
    pose: tuple[int, ...],
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """A closure's step taken: the joint values ``(legs, n)`` plus the step's first
    ``legs * n`` entries, the platform position ``(3,)`` and rotation ``(3, 3)``
    moved by its last ones along the pose coordinates ``pose`` (0-2 translations
    along x, y, z in metres, 3-5 rotations about them in radians, applied on the
    left)."""
    legs, n = qs.shape
    new_position = position.copy()
    new_rotation = rotation
    for c, coord in enumerate(pose):
        value = float(step[legs * n + c])
        if coord < 3:
            new_position[coord] += value
        else:
            w = np.zeros(3)
            w[coord - 3] = value
            new_rotation = _rotation(w) @ new_rotation
    return qs + step[: legs * n].reshape(legs, n), new_position, new_rotation


def close_loops(
    joints: Sequence[LegJoint],
    bases: FloatArray,
    points: FloatArray,
    directions: FloatArray | None,
    motion: str,
    qs: FloatArray,
    position: FloatArray,
    *,
    tol: float,
    iterations: int = 200,
    level: bool = False,
) -> tuple[FloatArray, FloatArray, FloatArray, float] | None:
    """Joint values ``(legs, n)``, platform position ``(3,)`` and rotation ``(3, 3)``
    that close every leg, from the guess ``qs``, ``position`` (platform rotation
    the identity), and the largest residual left (metres or unit-vector
    components); ``None`` when the residual does not fall below ``tol``.

    Levenberg-Marquardt in its minimum-norm form: the step ``-J^T (J J^T + mu
    I)^-1 r`` over the joint variables and the platform coordinates ``motion``
    allows; ``mu`` shrinks after a step that lowers ``|r|`` and grows otherwise.
    """
    pose = tuple(c for c in _POSE_COORDINATES[motion] if not level or c < 3)
    rotation = np.eye(3)
    damping = DAMPING_START
    r, J = _residual_and_jacobian(joints, bases, points, directions, qs, position, rotation, pose)
    cost = float(r @ r)
    for _ in range(iterations):
        err = float(np.max(np.abs(r)))
        if err < tol:
            return qs, position, rotation, err
        step = -damped_step(J, r, damping)
        trial = step_pose(qs, position, rotation, step, pose)
        r_new, J_new = _residual_and_jacobian(joints, bases, points, directions, *trial, pose)
        new_cost = float(r_new @ r_new)
        better = new_cost < cost
        if better:
            (qs, position, rotation), r, J, cost = trial, r_new, J_new, new_cost
        damping = float(next_damping(damping, better))
        if damping > DAMPING_LIMIT:
            return None
    return None


#: The range of the free lengths drawn after SerRobLib's generic values (metres,
#: either sign), and the least distance of a drawn free angle from a multiple of
#: pi/2 (radians), so that what is drawn stays generic.
_LENGTHS = (0.05, 0.5)
_ANGLE_MARGIN = 0.2


def _draw_lengths(rng: np.random.Generator, names: Sequence[str]) -> dict[str, float]:
    size = rng.uniform(*_LENGTHS, len(names))
    sign = np.where(rng.random(len(names)) < 0.5, -1.0, 1.0)
    return {name: float(v) for name, v in zip(names, size * sign, strict=True)}


def _draw_angles(rng: np.random.Generator, names: Sequence[str], codes: str) -> dict[str, float]:
    """Generic angles in (-pi, pi) for the free angles coded ``a`` (or not coded)."""
    quarter = rng.integers(0, 4, len(names))
    inside = rng.uniform(_ANGLE_MARGIN, math.pi / 2 - _ANGLE_MARGIN, len(names))
    return {
        name: float(q * math.pi / 2 + v - math.pi)
        for k, (name, q, v) in enumerate(zip(names, quarter, inside, strict=True))
        if k >= len(codes) or codes[k] == "a"
    }


def leg_groups(axes: FloatArray) -> tuple[int, ...]:
    """The parallel-axis groups of one leg's axes ``(n, 3)`` written as ParRobLib
    writes them: joint k's group number, groups numbered by first joint
    (``(1, 2, 2, 3, 3)``)."""
    label = list(range(len(axes)))
    for group in parallel_groups(axes):
        for k in group:
            label[k] = group[0]
    numbers: dict[int, int] = {}
    return tuple(numbers.setdefault(x, len(numbers) + 1) for x in label)


def groups_agree(listed: Sequence[int], found: Sequence[Sequence[int]]) -> bool:
    """Whether the legs' groups ``found`` (one :func:`leg_groups` per leg) hold the
    list's groups ``listed``: every pair of joints the list makes parallel is
    parallel in every leg, and at least one leg has exactly the list's groups (a
    coupling may make one leg's axes parallel by coincidence of its place, as G9
    with P2 does for the leg at angle 0)."""
    target = tuple(listed)
    n = len(target)
    pairs = [(i, j) for i in range(n) for j in range(i + 1, n) if target[i] == target[j]]
    return all(all(g[i] == g[j] for i, j in pairs) for g in found) and any(
        tuple(g) == target for g in found
    )


def _variants(robot: Robot, dims: Dimensions) -> list[Dimensions]:
    """The coupling angles to try: ParRobLib's default first, then pi/2 and the
    generic default of :class:`Dimensions` for P8's psi and P9/P10's phi."""
    if robot.platform_method == 8:
        return [replace(dims, platform_psi=a) for a in (0.0, math.pi / 2, dims.platform_phi)]
    if robot.platform_method in (9, 10):
        return [replace(dims, platform_phi=a) for a in (dims.platform_phi, 0.0, math.pi / 2)]
    return [dims]


#: the draws of a leg's constants and the starts of the closure for each
DRAWS, STARTS = 12, 3


def closed_configurations(
    robot: Robot,
    row: SerRobLibRow,
    codes: str,
    dims: Dimensions,
    *,
    accept: Callable[[tuple[LegJoint, ...], Assembly], str | None] | None = None,
    draws: int = DRAWS,
    starts: int = STARTS,
) -> Iterator[tuple[bool, bool, tuple[LegJoint, ...], Assembly]]:
    """Every closed configuration of the robot's legs the assembly finds, lazily, in
    the order tried: ``(accepted, groups held, leg joints, assembly)``.

    Tries ``draws`` sets of leg constants (SerRobLib's generic values, then free
    lengths drawn in ``_LENGTHS`` of either sign and the ``a``-coded angles drawn
    away from multiples of pi/2) and, for each, ``starts`` guesses of the joint
    values and the platform position (the generic joint values with the platform
    ``dims.height`` above the base, then random ones), all from a generator seeded
    by the robot's name, so that the same robot always gives the same designs. For
    P8, P9 and P10 each coupling angle of :func:`_variants` is tried in turn.

    A configuration is accepted when every leg's parallel-axis groups are the
    list's (where it gives them) and ``accept(joints, assembly)`` returns no
    reason against it (a singular configuration, say).
    """
    names = free_lengths(row)
    angle_names = free_angles(row)
    bases = base_frames(robot.base_method, robot.legs, dims)
    for variant in _variants(robot, dims):
        rng = np.random.default_rng(_seed(robot.name))
        couplings = platform_frames(robot.platform_method, robot.legs, variant)
        points = couplings[:, :3, 3]
        directions = (
            None
            if robot.platform_method in POINT_ONLY
            else couplings[:, :3, :3] @ end_effector_axis(row)
        )
        for draw in range(draws):
            lengths = None if draw == 0 else _draw_lengths(rng, names)
            angles = None if draw == 0 else _draw_angles(rng, angle_names, codes)
            joints = leg_joints(row, codes, lengths, angles)
            found = _close_from_starts(
                robot, joints, bases, points, directions, variant, rng, starts
            )
            for start, assembly in found:
                assembly = replace(assembly, start=draw * starts + start)
                groups_ok = robot.groups is None or groups_agree(
                    robot.groups, [leg_groups(axes) for axes in assembly.axes]
                )
                accepted = groups_ok and (accept is None or accept(joints, assembly) is None)
                yield accepted, groups_ok, joints, assembly


def _first_accepted(
    robot: Robot, configurations: Iterator[tuple[bool, bool, tuple[LegJoint, ...], Assembly]]
) -> tuple[tuple[LegJoint, ...], Assembly, bool]:
    """The first accepted of ``configurations`` (consumed up to it) and ``True``;
    when none is, the first whose groups hold, else the first, and ``False``.
    Raises :class:`AssemblyError` when there is none."""
    fallback: tuple[bool, tuple[LegJoint, ...], Assembly] | None = None
    for accepted, groups_ok, joints, assembly in configurations:
        if accepted:
            return joints, assembly, True
        if fallback is None or (groups_ok and not fallback[0]):
            fallback = (groups_ok, joints, assembly)
    if fallback is not None:
        return fallback[1], fallback[2], False
    raise AssemblyError(
        f"{robot.name}: the loops did not close from {DRAWS * STARTS} starts "
        f"(leg {robot.leg_chain}, G{robot.base_method}, P{robot.platform_method})"
    )


def _close_from_starts(
    robot: Robot,
    joints: tuple[LegJoint, ...],
    bases: FloatArray,
    points: FloatArray,
    directions: FloatArray | None,
    dims: Dimensions,
    rng: np.random.Generator,
    starts: int,
) -> Iterator[tuple[int, Assembly]]:
    """The closed configurations found from ``starts`` guesses, lazily."""
    generic = np.array([generic_joint_value(k + 1, j.type) for k, j in enumerate(joints)])
    size = dims.base_radius + dims.platform_radius + sum(abs(j.a) + abs(j.d) for j in joints)
    spread = np.array([math.pi if j.type == "R" else 0.3 for j in joints])
    moving = 2 if robot.motion.startswith("2") else 3  # the height of a planar one is free
    n = len(joints)
    for start in range(starts):
        # every leg its own guess: a configuration where the legs repeat one
        # another's joint values is special (often singular) by its symmetry
        qs = np.tile(generic, (robot.legs, 1)) + rng.uniform(-1.0, 1.0, (robot.legs, n)) * spread
        position = np.array([0.0, 0.0, dims.height])
        position[:moving] += rng.normal(0.0, 0.2, moving)
        found = None
        for level in (True, False) if _motion_numbers(robot.motion)[1] >= 2 else (False,):
            # a platform that may tilt (3T2R, 3T3R) is closed level first: the list's
            # joint groups are those of the level platform (holding the rotation about
            # the vertical of 2T1R or 3T1R too makes their actuations singular more often)
            found = close_loops(
                joints,
                bases,
                points,
                directions,
                robot.motion,
                qs,
                position,
                tol=1e-12 * size,
                level=level,
            )
            if found is not None:
                break
        if found is None:
            continue
        qs, position, rotation, err = found
        origins, axes = _leg_frames(joints, bases, qs)
        yield (
            start,
            Assembly(
                origins=tuple(origins),
                axes=tuple(axes),
                platform_position=position,
                platform_rotation=rotation,
                start=start,
                residual=err,
                dimensions=dims,
                joint_values=tuple(qs),
            ),
        )


_LEG_NAMES = string.ascii_uppercase


# ---------------------------------------------------------------------------
# Documents

_DECIMALS = 12


def _clean(v: FloatArray) -> list[float]:
    return [round(float(c), _DECIMALS) + 0.0 for c in v]


def _direction(v: FloatArray) -> list[float]:
    return _clean(v / np.linalg.norm(v))


def assembly_document(
    robot: Robot,
    actuation: Actuation | None,
    joints: Sequence[LegJoint],
    assembly: Assembly,
    codes: str,
    dims: Dimensions,
) -> dict[str, Any]:
    """The assembled robot as a design document in the ``legs:`` form.

    Legs ``A``, ``B`` ...; the end-effector is the platform, its point the
    platform's centre. The metadata keep what the library says of the robot (the
    folder's motion type and flags, the couplings, the leg chain, the joint
    groups, the actuation and its rank loss, the angle codes) and the dimensions.
    """
    actuated = actuation.actuated if actuation is not None else ((),) * robot.legs
    legs = []
    for i in range(robot.legs):
        leg_joints_ = []
        for k, joint in enumerate(joints):
            axis: dict[str, Any] = {"direction": _direction(assembly.axes[i][k])}
            if joint.type == "R":
                axis["point"] = _clean(assembly.origins[i][k])
            entry: dict[str, Any] = {"type": joint.type, "axis": axis}
            if k in actuated[i]:
                entry["actuated"] = True
            leg_joints_.append(entry)
        legs.append({"name": _LEG_NAMES[i], "joints": leg_joints_})
    name = actuation.name if actuation is not None else robot.name
    folder = f"sym_{robot.motion}"
    info: dict[str, Any] = {
        "robot": robot.name,
        "family": robot.family,
        "motion": robot.motion,
        "flags": list(robot.flags),
        "leg_chain": robot.leg_chain,
        "legs": robot.legs,
        "base_coupling": f"G{robot.base_method}",
        "platform_coupling": f"P{robot.platform_method}",
        "joint_groups": None if robot.groups is None else list(robot.groups),
        "angle_codes": codes,
        "platform_rotation": [_clean(r) for r in assembly.platform_rotation],
        "dimensions": {
            "base_radius": assembly.dimensions.base_radius,
            "platform_radius": round(assembly.dimensions.platform_radius, _DECIMALS),
        },
        "list": f"{folder}/{folder}_list.csv:{robot.line}",
    }
    if actuation is not None:
        info["actuation"] = actuation.number
        info["actuated"] = [list(a) for a in actuation.actuated]
        info["rank_loss"] = actuation.rank_loss
    return {
        "format": "manipcat/1",
        "name": name,
        "description": (
            f"ParRobLib {robot.motion} robot {robot.name}: {robot.legs} legs "
            f"{robot.leg_chain}, base coupling G{robot.base_method}, platform coupling "
            f"P{robot.platform_method}, assembled at a generic closed configuration"
        ),
        "references": [REFERENCE, f"parroblib:{folder}/{robot.family}/actuation.csv"],
        "base": "base",
        "end_effector": "platform",
        "end_effector_point": _clean(assembly.platform_position),
        "legs": legs,
        "metadata": {"parroblib": info},
    }


# ---------------------------------------------------------------------------
# The library as designs


class _Regular:
    """An ``accept`` for :func:`closed_configurations` that rejects a configuration
    the numeric core finds singular; ``last`` keeps the mobility of the last
    configuration it was asked about."""

    def __init__(self, robot: Robot, options: MobilityOptions) -> None:
        self.robot = robot
        self.options = options
        self.last: Mobility | None = None

    def __call__(self, joints: tuple[LegJoint, ...], assembly: Assembly) -> str | None:
        document = assembly_document(self.robot, None, joints, assembly, "", assembly.dimensions)
        self.last = analyze_mobility(load_design(document), self.options)
        return "every closed configuration found is singular" if self.last.singular else None


#: accepted configurations tried beyond the first: for a platform with idle
#: motions (another operation mode may move it more), and for an actuation that
#: does not hold the platform at the first (a special configuration of it)
RETRIES = 4

#: one regular configuration: the leg joints, the assembly, the unactuated mobility
_Configuration = tuple[tuple[LegJoint, ...], Assembly, Mobility]


def _holds(document: dict[str, Any], options: MobilityOptions) -> bool:
    """Whether holding the document's actuated joints holds its platform."""
    found = analyze_mobility(load_design(document), options)
    return bool(found.actuation["holds_end_effector"])


def _regular_configurations(
    found: Iterator[tuple[bool, bool, tuple[LegJoint, ...], Assembly]], check: _Regular
) -> Iterator[_Configuration]:
    """The accepted configurations of ``found`` (checked by ``check``), with their mobility."""
    for accepted, _, joints, assembly in found:
        if accepted and check.last is not None:
            yield joints, assembly, check.last


def robot_documents(
    robot: Robot,
    row: SerRobLibRow,
    actuations: Sequence[Actuation],
    dims: Dimensions | None = None,
    options: MobilityOptions | None = None,
) -> Iterator[dict[str, Any]]:
    """One design document per actuation of ``robot`` (one, unactuated, when the
    library lists none), its legs ``row``. Raises :class:`AssemblyError` when the
    legs do not close.

    Actuations with the same angle codes share one regular closed configuration:
    the first found, unless it leaves the platform idle motions (a DOF above the
    DOM). The closed configurations of a robot may lie in several operation modes,
    so then the first of the highest DOM among up to :data:`RETRIES` further
    regular configurations is taken (the mode where the platform moves most,
    whatever its DOF). Holding the actuators holds
    the platform at a generic configuration of the mode when it does at any
    regular one, so an actuation that does not hold at the shared configuration
    is tried at those further ones of the same DOF and DOM, and assembled at the
    first where it holds (at the shared one when it holds at none: the actuation
    loses rank).
    """
    dims = dims or Dimensions()
    opts = options or MobilityOptions()
    by_codes: dict[str, list[Actuation | None]] = {}
    listed: list[Actuation | None] = list(actuations) if actuations else [None]
    for actuation in listed:
        codes = actuation.angles[0] if actuation is not None and actuation.angles else ""
        by_codes.setdefault(codes, []).append(actuation)
    for codes, group in by_codes.items():
        check = _Regular(robot, opts)
        found = closed_configurations(robot, row, codes, dims, accept=check)
        joints, assembly, accepted = _first_accepted(robot, found)
        base = check.last
        rest = _regular_configurations(found, check)
        tried: list[_Configuration] = []  # the further regular configurations, in order

        def further(
            k: int, rest: Iterator[_Configuration] = rest, tried: list[_Configuration] = tried
        ) -> _Configuration | None:
            while len(tried) <= k:
                if (following := next(rest, None)) is None:
                    return None
                tried.append(following)
            return tried[k]

        if accepted and base is not None and base.dom is not None and base.dom < base.dof:
            for k in range(RETRIES):
                if (other := further(k)) is None:
                    break
                mobility = other[2]
                if (mobility.dom or 0) > (base.dom or 0):
                    joints, assembly, base = other
                    if base.dom == base.dof:
                        break
        for actuation in group:
            document = assembly_document(
                robot, actuation, joints, assembly, codes, assembly.dimensions
            )
            if (
                accepted
                and base is not None
                and actuation is not None
                and not _holds(document, opts)
            ):
                for k in range(RETRIES):
                    if (other := further(k)) is None:
                        break
                    j, a, mobility = other
                    if a is assembly or (mobility.dof, mobility.dom) != (base.dof, base.dom):
                        continue
                    candidate = assembly_document(robot, actuation, j, a, codes, a.dimensions)
                    if _holds(candidate, opts):
                        document = candidate
                        break
            yield document


#: One robot to build: the robot, its leg (``None`` when SerRobLib has none), its
#: actuations, the dimensions and the options of the regularity check.
Job = tuple[Robot, SerRobLibRow | None, list[Actuation], Dimensions | None, MobilityOptions | None]


def build(job: Job) -> tuple[str, list[tuple[str, dict[str, Any]]], str | None]:
    """One robot's list position, its ``(position, document)`` pairs, and the
    reason it cannot be built (``None`` when it can).

    A plain function of plain data, so that a process pool can run it.
    """
    robot, row, listed, dims, options = job
    position = f"{robot.file}:{robot.line}"
    try:
        if row is None:
            raise AssemblyError(
                f"{robot.name}: its leg {robot.leg_chain} is not in the SerRobLib tables"
            )
        out = []
        for document in robot_documents(robot, row, listed, dims, options):
            number = document["metadata"]["parroblib"].get("actuation")
            out.append(((f"{position}#A{number}" if number else position), document))
        return position, out, None
    except ManipcatError as exc:
        reason = str(exc) if isinstance(exc, InputFormatError) else f"{robot.name}: {exc}"
        return position, [], reason


def _jobs(
    root: Path,
    legs: dict[str, SerRobLibRow],
    dims: Dimensions | None,
    options: MobilityOptions | None,
) -> Iterator[Job]:
    actuations: dict[str, list[Actuation]] = {}
    families: set[tuple[str, str]] = set()
    for robot in read_robots(root):
        if (robot.motion, robot.family) not in families:
            families.add((robot.motion, robot.family))
            table = Path(robot.file).parent / robot.family / "actuation.csv"
            if table.is_file():
                for actuation in read_actuations(table):
                    actuations.setdefault(actuation.robot, []).append(actuation)
        listed = actuations.get(robot.name, [])
        yield robot, legs.get(robot.leg_chain), listed, dims, options


def iter_documents(
    path: str | Path,
    *,
    serroblib: str | Path | None = None,
    on_error: Callable[[str, InputFormatError], None] | None = None,
    dims: Dimensions | None = None,
    options: MobilityOptions | None = None,
    workers: int | None = None,
) -> Iterator[tuple[str, dict[str, Any]]]:
    """``(position, document)`` for every robot and actuation under ``path`` (see
    :func:`read_robots`), in the library's order, the legs read from the SerRobLib
    tables ``serroblib`` (default: the copy the package carries). The position is
    ``<list file>:<line>#A<k>``.

    The robots are assembled in ``workers`` processes (default one a core;
    :mod:`catalog.parallel`), a few robots ahead of the one handed out; a single
    robot, or ``workers=1``, in this process. A robot that cannot be built (its
    leg is not in SerRobLib, its legs do not close) is passed to
    ``on_error(position, error)`` and the next one is read; without ``on_error``
    the error is raised.
    """
    from catalog.resources import serroblib_dir

    legs = {row.name: row for row in read_tables(serroblib or serroblib_dir())}
    jobs = _jobs(Path(path), legs, dims, options)
    size = pool_size(workers)
    first = list(itertools.islice(jobs, 2))
    pool = process_pool(size) if size > 1 and len(first) > 1 else None
    try:
        results = (
            map(build, itertools.chain(first, jobs))
            if pool is None
            else ordered_map(pool, build, itertools.chain(first, jobs), ahead=4 * size)
        )
        for position, documents, failure in results:
            if failure is not None:
                error = AssemblyError(failure)
                if on_error is None:
                    raise error
                on_error(position, error)
            yield from documents
    finally:
        if pool is not None:
            pool.shutdown(wait=True, cancel_futures=True)


# ---------------------------------------------------------------------------
# Agreement with the library


@dataclass(frozen=True)
class Agreement:
    """What the numeric core found of one imported robot against what the library says.

    ``relation`` compares the motion found with the folder's: ``equal``, ``more``
    (as many translations and rotations or more: the library's model enforces all
    closure components and cannot see a motion beyond the one it was synthesised
    for), ``less``, or ``other``; ``groups`` whether the legs' parallel-axis groups
    hold the list's (:func:`groups_agree`; ``None`` where the list gives none);
    ``actuation`` whether holding the actuated joints holds the platform exactly
    when the library's rank loss is 0 (``None`` unless the motions are equal).
    """

    robot: str
    actuation_name: str
    listed: str
    found: str | None
    relation: str
    groups: bool | None
    rank_loss: int | None
    holds: bool | None
    actuation: bool | None

    def as_dict(self) -> dict[str, Any]:
        return {
            "robot": self.robot,
            "actuation_name": self.actuation_name,
            "listed": self.listed,
            "found": self.found,
            "relation": self.relation,
            "groups": self.groups,
            "rank_loss": self.rank_loss,
            "holds": self.holds,
            "actuation": self.actuation,
        }


def _motion_numbers(motion: str) -> tuple[int, int]:
    m = re.fullmatch(r"(\d)T(\d)R", motion)
    if m is None:
        raise ValueError(f"not a motion type: {motion!r}")
    return int(m.group(1)), int(m.group(2))


def agreement(document: dict[str, Any], analysis: dict[str, Any]) -> Agreement:
    """The :class:`Agreement` of an imported robot's document (its
    ``metadata.parroblib``) and the analysis the catalogue stored for it (the keys
    of ``manipcat analyze``)."""
    info = document["metadata"]["parroblib"]
    listed = str(info["motion"])
    found = analysis.get("motion")
    if found is None:
        relation = "other"
    elif found == listed:
        relation = "equal"
    else:
        (t, r), (t2, r2) = _motion_numbers(listed), _motion_numbers(found)
        relation = "more" if t2 >= t and r2 >= r else "less" if t2 <= t and r2 <= r else "other"
    groups: bool | None = None
    if info.get("joint_groups") is not None:
        found_groups = [
            leg_groups(np.array([j["axis"]["direction"] for j in leg["joints"]]))
            for leg in document["legs"]
        ]
        groups = groups_agree(info["joint_groups"], found_groups)
    rank_loss = info.get("rank_loss")
    holds = (analysis.get("actuation") or {}).get("holds_end_effector")
    agrees = None
    if relation == "equal" and rank_loss is not None and holds is not None:
        agrees = (rank_loss == 0) == bool(holds)
    return Agreement(
        robot=str(info["robot"]),
        actuation_name=str(document["name"]),
        listed=listed,
        found=found,
        relation=relation,
        groups=groups,
        rank_loss=rank_loss,
        holds=holds,
        actuation=agrees,
    )


#: the formats of :func:`agreement_report`
AGREEMENT_FORMATS = ("json", "csv", "md", "html")

_CLASSES = (
    ("more", "More motion than the folder says"),
    ("less", "Less motion than the folder says"),
    ("other", "Another motion than the folder's"),
    ("actuation", "Actuation against the rank loss"),
    ("groups", "Joint groups not held"),
)


def _disagreements(found: Agreement) -> list[str]:
    out = []
    if found.relation != "equal":
        out.append(found.relation)
    if found.actuation is False:
        out.append("actuation")
    if found.groups is False:
        out.append("groups")
    return out


def agreement_report(
    items: Iterable[tuple[str, dict[str, Any], dict[str, Any]]], fmt: str = "md"
) -> str:
    """The report of the imported ParRobLib robots against the library.

    ``items`` are ``(design id, document, stored analysis)`` of the catalogue's
    designs; those without ``metadata.parroblib`` are skipped. ``fmt``: ``md`` (a
    summary per motion-type folder, then one table per class of disagreement:
    every robot whose motion found differs from its folder's, whose actuation
    disagrees with its rank loss, or whose joint groups are not held), ``json``
    (the summary and every disagreement), ``csv`` (one row per disagreement) or
    ``html`` (the Markdown's tables as a standalone page, each disagreeing design
    with its composition diagram). Designs are listed by robot name, then
    actuation, whatever the order of ``items``.
    """
    if fmt not in AGREEMENT_FORMATS:
        raise ValueError(f"unknown format {fmt!r}: use {', '.join(AGREEMENT_FORMATS)}")
    summary: dict[str, Counter[str]] = {}
    rows: list[tuple[str, str, Agreement]] = []
    documents: dict[str, dict[str, Any]] = {}
    for design_id, document, analysis in items:
        if "parroblib" not in (document.get("metadata") or {}):
            continue
        found = agreement(document, analysis)
        if fmt == "html" and _disagreements(found):
            documents[design_id] = document
        counts = summary.setdefault(found.listed, Counter())
        counts["designs"] += 1
        counts[f"motion {found.relation}"] += 1
        if found.groups is not None:
            counts["groups held" if found.groups else "groups not held"] += 1
        if found.actuation is not None:
            counts["actuation agrees" if found.actuation else "actuation disagrees"] += 1
        for kind in _disagreements(found):
            rows.append((kind, design_id, found))
    rows.sort(key=lambda r: (r[0], r[2].actuation_name, r[1]))
    folders = sorted(summary, key=lambda m: (_motion_numbers(m), m))
    if fmt == "json":
        return json.dumps(
            {
                "summary": {m: dict(sorted(summary[m].items())) for m in folders},
                "disagreements": [
                    {"kind": kind, "id": design_id, **found.as_dict()}
                    for kind, design_id, found in rows
                ],
            },
            indent=2,
            sort_keys=True,
        )
    columns = ("kind", "id", "design", "robot", "listed", "found", "rank_loss", "holds")
    if fmt == "csv":
        out = io.StringIO()
        writer = csv.writer(out, lineterminator="\r\n")
        writer.writerow(columns)
        for kind, design_id, f in rows:
            writer.writerow(
                [
                    kind,
                    design_id,
                    f.actuation_name,
                    f.robot,
                    f.listed,
                    f.found or "",
                    "" if f.rank_loss is None else f.rank_loss,
                    "" if f.holds is None else ("yes" if f.holds else "no"),
                ]
            )
        return out.getvalue()
    if fmt == "html":
        return _html_agreement(summary, folders, rows, documents)
    lines = ["# ParRobLib against the catalogue", ""]
    lines.append(
        "| folder | designs | motion equal | more | less | other | groups held | actuation agrees |"
    )
    lines.append("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for m in folders:
        lines.append("| " + " | ".join([m, *_summary_cells(summary[m])]) + " |")
    for kind, heading in _CLASSES:
        chosen = [(design_id, f) for k, design_id, f in rows if k == kind]
        if not chosen:
            continue
        lines += ["", f"## {heading} ({len(chosen)})", ""]
        lines.append("| design | id | listed | found | rank loss | holds |")
        lines.append("| --- | --- | --- | --- | --- | --- |")
        for design_id, f in chosen:
            holds = "" if f.holds is None else ("yes" if f.holds else "no")
            loss = "" if f.rank_loss is None else str(f.rank_loss)
            cells = (f.actuation_name, f"`{design_id}`", f.listed, f.found or "", loss, holds)
            lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def _summary_cells(counts: Counter[str]) -> list[str]:
    held = counts["groups held"] + counts["groups not held"]
    agreed = counts["actuation agrees"] + counts["actuation disagrees"]
    return [
        str(counts["designs"]),
        str(counts["motion equal"]),
        str(counts["motion more"]),
        str(counts["motion less"]),
        str(counts["motion other"]),
        f"{counts['groups held']} of {held}",
        f"{counts['actuation agrees']} of {agreed}",
    ]


def _html_agreement(
    summary: dict[str, Counter[str]],
    folders: list[str],
    rows: list[tuple[str, str, Agreement]],
    documents: dict[str, dict[str, Any]],
) -> str:
    from html import escape

    from catalog.diagram import composition_svg

    head = (
        "folder",
        "designs",
        "motion equal",
        "more",
        "less",
        "other",
        "groups held",
        "actuation agrees",
    )
    out = [
        "<!DOCTYPE html>",
        '<html lang="en"><head><meta charset="utf-8">',
        "<title>ParRobLib against the catalogue</title>",
        "<style>body{font-family:system-ui,sans-serif;margin:2rem;max-width:80rem}"
        "table{border-collapse:collapse;margin:1rem 0}td,th{border:1px solid #ccc;"
        "padding:.3rem .6rem;text-align:left;vertical-align:top}"
        "svg{max-width:28rem;height:auto}</style></head><body>",
        "<h1>ParRobLib against the catalogue</h1>",
        "<table><tr>" + "".join(f"<th>{escape(h)}</th>" for h in head) + "</tr>",
    ]
    for m in folders:
        cells = [m, *_summary_cells(summary[m])]
        out.append("<tr>" + "".join(f"<td>{escape(c)}</td>" for c in cells) + "</tr>")
    out.append("</table>")
    diagrams: dict[str, str] = {}
    for kind, heading in _CLASSES:
        chosen = [(design_id, f) for k, design_id, f in rows if k == kind]
        if not chosen:
            continue
        out.append(f"<h2>{escape(heading)} ({len(chosen)})</h2>")
        out.append(
            "<table><tr><th>design</th><th>listed</th><th>found</th><th>rank loss</th>"
            "<th>holds</th><th>composition</th></tr>"
        )
        for design_id, f in chosen:
            if design_id not in diagrams:
                diagrams[design_id] = composition_svg(load_design(documents[design_id])).strip()
            holds = "" if f.holds is None else ("yes" if f.holds else "no")
            loss = "" if f.rank_loss is None else str(f.rank_loss)
            cells = [f"{f.actuation_name} ({design_id})", f.listed, f.found or "", loss, holds]
            out.append(
                "<tr>"
                + "".join(f"<td>{escape(c)}</td>" for c in cells)
                + f"<td>{diagrams[design_id]}</td></tr>"
            )
        out.append("</table>")
    out.append("</body></html>")
    return "\n".join(out) + "\n"


def provenance(document: dict[str, Any], position: str | None) -> dict[str, Any] | None:
    """The ``source`` a stored ParRobLib design keeps (DESIGN.md section 10):
    ``{"library": "parroblib", "robot", "actuation", "leg", "motion_folder",
    "rank_loss", "position"}``, from the document's ``metadata.parroblib``; ``None``
    for a document that did not come from the library."""
    info = (document.get("metadata") or {}).get("parroblib")
    if not isinstance(info, dict) or "robot" not in info:
        return None
    return {
        "library": "parroblib",
        "robot": info["robot"],
        "actuation": info.get("actuation"),
        "leg": info.get("leg_chain"),
        "motion_folder": info.get("motion"),
        "rank_loss": info.get("rank_loss"),
        "position": position,
    }
