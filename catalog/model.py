"""Design documents: the input format of DESIGN.md section 3, validated strictly.

Three forms come in (links + joints, ``legs:`` with ``repeat``, ``notation:``)
and one comes out: a :class:`Design` in the links + joints form, with every
implied link and joint spelt out. :func:`canonical_json` of a design is the same
bytes for the same design, and :func:`content_hash` its SHA-256.

Every problem found is reported as a :class:`~catalog.errors.Problem` naming the
field (``joints[2].axis.direction``), collected into one
:class:`~catalog.errors.DesignError`; nothing is built from an invalid document.
Every value of a document is checked before anything else reads it
(:func:`check_document_value`), within :class:`~catalog.limits.Limits`.
The full format is documented in ``docs/DOCUMENTS.md``.
"""

from __future__ import annotations

import datetime
import hashlib
import json
import math
import re
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from enum import StrEnum
from functools import cached_property
from typing import TYPE_CHECKING, Annotated, Any, Literal

import networkx as nx
import numpy as np
from pydantic import (
    AfterValidator,
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    PrivateAttr,
    ValidationInfo,
    field_validator,
    model_validator,
)
from pydantic import ValidationError as PydanticValidationError

from catalog import geometry
from catalog.errors import DesignError, LimitExceededError, Problem
from catalog.limits import DEFAULT_LIMITS, Limits

if TYPE_CHECKING:
    from catalog.topology.constraints import Annotations
    from catalog.topology.graph import Composition
    from catalog.topology.space import MotionSpace

FORMAT: Literal["manipcat/1"] = "manipcat/1"


class JointType(StrEnum):
    """The lower pairs (paper Fig. 1)."""

    R = "R"  # revolute
    P = "P"  # prismatic
    H = "H"  # helical
    C = "C"  # cylindrical
    U = "U"  # universal (two revolute axes intersecting at right angles)
    S = "S"  # spherical
    E = "E"  # planar


#: Degrees of freedom of each joint type.
JOINT_FREEDOM: dict[JointType, int] = {
    JointType.R: 1,
    JointType.P: 1,
    JointType.H: 1,
    JointType.C: 2,
    JointType.U: 2,
    JointType.S: 3,
    JointType.E: 3,
}

#: Relations that a declared constraint may name (DESIGN.md sections 4 and 9): the six
#: situations of two axes (``geometry.Relation``), the two sets and metric conditions;
#: ``RelationName`` spells the same names for the document's schema
PAIR_RELATIONS = tuple(r.value for r in geometry.Relation)
SET_RELATIONS = ("parallel", "concurrent")
RelationName = Literal[
    "general",
    "parallel",
    "perpendicular",
    "intersecting",
    "coaxial",
    "perpendicular-intersecting",
    "concurrent",
    "metric",
]


def _plain_zero(x: float) -> float:
    return 0.0 if x == 0.0 else x  # -0.0 -> 0.0, so equal designs give equal bytes


def _limits_of(info: ValidationInfo) -> Limits:
    """The limits a validation runs under (``context={"limits": ...}``), else the defaults."""
    context = info.context
    if isinstance(context, Mapping):
        limits = context.get("limits")
        if isinstance(limits, Limits):
            return limits
    return DEFAULT_LIMITS


def _check_magnitude(x: float, info: ValidationInfo) -> float:
    bound = _limits_of(info).max_magnitude
    if not abs(x) <= bound:
        raise ValueError(f"{x:g} is out of range: the magnitude is at most {bound:g}")
    return x


def _check_vector(
    v: tuple[float, float, float], info: ValidationInfo
) -> tuple[float, float, float]:
    bound = _limits_of(info).max_magnitude
    x, y, z = v
    if abs(x) <= bound and abs(y) <= bound and abs(z) <= bound and bound < math.inf:
        # every component finite and within the bound: what the checks below pass
        return (0.0 if x == 0.0 else x, 0.0 if y == 0.0 else y, 0.0 if z == 0.0 else z)
    if not all(math.isfinite(c) for c in v):
        raise ValueError("every component must be a finite number")
    for c in v:
        if abs(c) > bound:
            raise ValueError(
                f"the component {c:g} is out of range: a component's magnitude is at most {bound:g}"
            )
    return (_plain_zero(v[0]), _plain_zero(v[1]), _plain_zero(v[2]))


def _check_direction(
    v: tuple[float, float, float], info: ValidationInfo
) -> tuple[float, float, float]:
    v = _check_vector(v, info)
    if math.hypot(*v) < 1e-12:
        raise ValueError("the vector must not be zero")
    return v


def _from_list(v: Any) -> Any:
    if isinstance(v, list):
        return tuple(v)
    return v


def _vector_from_list(v: Any) -> Any:
    if isinstance(v, list | tuple):
        if len(v) != 3:
            raise ValueError(f"a vector has exactly 3 components [x, y, z], got {len(v)}")
        return tuple(v)
    return v


#: a finite number of the geometry (pitch, constant quantity), at most ``Limits.max_magnitude``
Magnitude = Annotated[float, Field(allow_inf_nan=False), AfterValidator(_check_magnitude)]
_Triple = tuple[float, float, float]
Point = Annotated[_Triple, BeforeValidator(_vector_from_list), AfterValidator(_check_vector)]
Direction = Annotated[_Triple, BeforeValidator(_vector_from_list), AfterValidator(_check_direction)]
Id = Annotated[str, Field(min_length=1, max_length=200, pattern=r"^[^\s#]+$")]
#: ids of two (or three) axes, written as a list
_IdPair = Annotated[tuple[Id, Id], BeforeValidator(_from_list)]
_IdTriple = Annotated[tuple[Id, Id, Id], BeforeValidator(_from_list)]


class _Strict(BaseModel):
    # strict: a number is a number (not "0"), a boolean true or false (not "yes" or 1)
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False, strict=True)


class Axis(_Strict):
    """A joint axis at the initial configuration: a direction and a point on it.

    Prismatic axes carry a direction only.
    """

    direction: Direction
    point: Point | None = None


#: the geometry fields each joint type takes
_GEOMETRY_FIELDS: dict[JointType, frozenset[str]] = {
    JointType.R: frozenset({"axis"}),
    JointType.P: frozenset({"axis"}),
    JointType.H: frozenset({"axis", "pitch"}),
    JointType.C: frozenset({"axis"}),
    JointType.U: frozenset({"axes"}),
    JointType.S: frozenset({"centre"}),
    JointType.E: frozenset({"normal", "point"}),
}


class _JointBody(_Strict):
    """Type, actuation and geometry of a joint, shared by both joint forms."""

    type: JointType
    actuated: bool = False
    #: which of an actuated multi-freedom joint's elementary axes carry the actuator,
    #: numbered as the axes are named (``J#1``, ``J#2``, ...); default all of them,
    #: but for a C joint its translation (``#2``)
    actuated_axes: Annotated[tuple[int, ...], BeforeValidator(_from_list)] | None = None
    axis: Axis | None = None
    axes: Annotated[tuple[Axis, Axis], BeforeValidator(_from_list)] | None = None
    centre: Point | None = None
    pitch: Magnitude | None = None
    normal: Direction | None = None
    point: Point | None = None

    @field_validator("type", mode="before")
    @classmethod
    def _known_type(cls, v: Any) -> Any:
        if isinstance(v, JointType):
            return v
        if isinstance(v, str) and v.upper() in JointType.__members__:
            return JointType(v.upper())
        known = ", ".join(t.value for t in JointType)
        raise ValueError(f"unknown joint type {v!r} (expected one of {known})")

    @field_validator("pitch")
    @classmethod
    def _nonzero_pitch(cls, v: float | None) -> float | None:
        if v is not None and v == 0.0:
            raise ValueError("a helical joint's pitch must not be zero (that is an R joint)")
        return v

    @field_validator("actuated_axes")
    @classmethod
    def _actuated_axes(cls, v: tuple[int, ...] | None, info: ValidationInfo) -> Any:
        if v is None:
            return v
        t = info.data.get("type")
        if not info.data.get("actuated", False):
            raise ValueError("actuated_axes names the actuated axes of an actuated joint: "
                             "set actuated: true")  # fmt: skip
        if not v or len(set(v)) != len(v):
            raise ValueError("list each actuated axis once, at least one")
        if isinstance(t, JointType) and not all(1 <= k <= JOINT_FREEDOM[t] for k in v):
            raise ValueError(f"a {t.value} joint has axes 1 to {JOINT_FREEDOM[t]}, got {list(v)}")
        return tuple(sorted(v))

    @property
    def freedom(self) -> int:
        return JOINT_FREEDOM[self.type]

    @property
    def actuators(self) -> tuple[int, ...]:
        """The elementary axes (1-based, as in ``J#k``) that carry an actuator."""
        if not self.actuated:
            return ()
        if self.actuated_axes is not None:
            return self.actuated_axes
        if self.type is JointType.C:
            return (2,)  # the field actuates a cylindrical joint's translation
        return tuple(range(1, self.freedom + 1))

    @property
    def has_geometry(self) -> bool:
        """True when the fields that locate this joint type are present."""
        t = self.type
        if t in (JointType.R, JointType.P, JointType.H, JointType.C):
            return self.axis is not None
        if t is JointType.U:
            return self.axes is not None
        if t is JointType.S:
            return self.centre is not None
        return self.normal is not None or self.point is not None

    def geometry_problems(self) -> list[Problem]:
        """Fields this joint's type does not take, or takes incompletely (relative paths)."""
        t = self.type
        allowed = _GEOMETRY_FIELDS[t]
        problems: list[Problem] = []
        for name in ("axis", "axes", "centre", "pitch", "normal", "point"):
            if name not in allowed and getattr(self, name) is not None:
                problems.append(Problem(name, f"a {t.value} joint takes no {name!r}"))
        if not self.has_geometry:
            return problems
        if t is JointType.P:
            assert self.axis is not None
            if self.axis.point is not None:
                problems.append(
                    Problem(
                        "axis.point",
                        "a prismatic joint has a direction only; its axis takes no point",
                    )
                )
        elif t in (JointType.R, JointType.H, JointType.C):
            assert self.axis is not None
            if self.axis.point is None:
                problems.append(Problem("axis.point", f"a {t.value} joint's axis needs a point"))
            if t is JointType.H and self.pitch is None:
                problems.append(Problem("pitch", "a helical joint needs its pitch (m/rad)"))
        elif t is JointType.U:
            assert self.axes is not None
            for k, ax in enumerate(self.axes):
                if ax.point is None:
                    problems.append(Problem(f"axes[{k}].point", "a U joint's axis needs a point"))
        elif t is JointType.E:
            if self.normal is None:
                problems.append(Problem("normal", "a planar joint needs the plane's normal"))
            if self.point is None:
                problems.append(Problem("point", "a planar joint needs a point of the plane"))
        return problems

    def moved(self, R: np.ndarray, t: np.ndarray) -> dict[str, Any]:
        """This joint's fields with its geometry moved by the rigid motion x -> R x + t."""

        def pt(p: _Triple | None) -> list[float] | None:
            return None if p is None else [float(c) for c in R @ np.asarray(p) + t]

        def dr(d: _Triple | None) -> list[float] | None:
            return None if d is None else [float(c) for c in R @ np.asarray(d)]

        def ax(a: Axis | None) -> dict[str, Any] | None:
            if a is None:
                return None
            return {"direction": dr(a.direction), "point": pt(a.point)}

        data = self.model_dump(exclude_none=True)
        if self.axis is not None:
            data["axis"] = ax(self.axis)
        if self.axes is not None:
            data["axes"] = [ax(a) for a in self.axes]
        if self.centre is not None:
            data["centre"] = pt(self.centre)
        if self.normal is not None:
            data["normal"] = dr(self.normal)
        if self.point is not None:
            data["point"] = pt(self.point)
        return {k: v for k, v in data.items() if v is not None}


class Joint(_JointBody):
    """A joint of a design: it couples ``links[0]`` and ``links[1]``."""

    id: Id
    links: tuple[Id, Id]

    @field_validator("links", mode="before")
    @classmethod
    def _pair(cls, v: Any) -> Any:
        if isinstance(v, list | tuple) and len(v) != 2:
            raise ValueError(f"a joint couples exactly two links, got {len(v)}")
        return _from_list(v)

    def axis_names(self) -> list[str]:
        """Names of this joint's axes as used in constraints (``J``, or ``J#1``, ``J#2``)."""
        if self.type is JointType.U:
            return [f"{self.id}#1", f"{self.id}#2"]
        return [self.id]


class LegJoint(_JointBody):
    """A joint in the ``legs:`` form: its id and links are implied by its place."""


class Link(_Strict):
    """A rigid body. Its role (base, end-effector, link) follows from the design."""

    id: Id
    name: str | None = None


class Repeat(_Strict):
    """Copies of a leg turned about an axis by equal angles."""

    count: int = Field(ge=1, le=64)
    axis: Direction = (0.0, 0.0, 1.0)
    point: Point = (0.0, 0.0, 0.0)


class Leg(_Strict):
    """A serial chain of joints from the base to the end-effector."""

    name: Id | None = None
    joints: list[LegJoint] = Field(min_length=1)
    repeat: Repeat | None = None


class Quantity(_Strict):
    """A metric quantity: ``distance`` of two axes (m, along their common normal),
    ``angle`` of two axes (rad, between the directions, in [0, π/2]), ``ratio`` of two
    axes (distance / sin angle, the quantity of Bennett's condition), ``offset`` of
    three axes (m, along the middle one, between its common normals with the other
    two; signed along the middle axis' direction), or a constant ``value``."""

    distance: _IdPair | None = None
    angle: _IdPair | None = None
    ratio: _IdPair | None = None
    offset: _IdTriple | None = None
    value: Magnitude | None = None

    @model_validator(mode="after")
    def _one(self) -> Quantity:
        given = [k for k in QUANTITY_KINDS if getattr(self, k) is not None]
        if len(given) != 1:
            raise ValueError(
                "a quantity is one of 'distance', 'angle' or 'ratio' of two axes, "
                "'offset' of three, or a constant 'value'"
            )
        return self

    @property
    def kind(self) -> str:
        return next(k for k in QUANTITY_KINDS if getattr(self, k) is not None)

    @property
    def axes(self) -> tuple[str, ...]:
        if self.kind == "value":
            return ()
        names: tuple[str, ...] = getattr(self, self.kind)
        return names


QUANTITY_KINDS = ("distance", "angle", "ratio", "offset", "value")


class Constraint(_Strict):
    """A declared characteristic constraint between joint axes.

    ``metric`` constraints declare conditions outside the six situations, as
    equal quantities (``equal: [{ratio: [J1, J2]}, {ratio: [J2, J3]}]``, Bennett's
    condition); their ``axes`` are those the quantities name.
    """

    relation: RelationName
    axes: list[str] = Field(min_length=2)
    point: Point | None = None
    equal: list[Quantity] | None = None

    @model_validator(mode="before")
    @classmethod
    def _metric_axes(cls, data: Any) -> Any:
        if isinstance(data, Mapping) and data.get("relation") == "metric" and "axes" not in data:
            names: dict[str, None] = {}
            for q in data.get("equal") or []:
                if isinstance(q, Mapping):
                    for kind, pair in q.items():
                        if kind != "value" and isinstance(pair, list | tuple):
                            names.update(dict.fromkeys(str(a) for a in pair))
            return {**data, "axes": list(names)}
        return data

    @model_validator(mode="after")
    def _shape(self) -> Constraint:
        if self.relation == "metric":
            if self.equal is None or len(self.equal) < 2:
                raise ValueError("a metric constraint sets two or more quantities 'equal'")
            if all(q.kind == "value" for q in self.equal):
                raise ValueError("a metric constraint needs a quantity of the axes")
            return self
        if self.equal is not None:
            raise ValueError("only a metric constraint takes 'equal'")
        if self.relation in PAIR_RELATIONS and self.relation != "parallel" and len(self.axes) != 2:
            raise ValueError(f"a {self.relation!r} relation holds between exactly two axes")
        if self.point is not None and self.relation != "concurrent":
            raise ValueError("only a concurrent set takes a 'point'")
        if len(set(self.axes)) != len(self.axes):
            raise ValueError("an axis is named twice")
        return self


class Expected(_Strict):
    """Literature values for the analysis of a design, with their source."""

    dof: int | None = Field(default=None, ge=0)
    dom: int | None = Field(default=None, ge=0, le=6)
    motion: Annotated[str, Field(pattern=r"^[0-3]T[0-3]R$")] | None = None
    motion_qualifier: (
        Literal["translational", "spherical", "planar", "Schoenflies", "parasitic"] | None
    ) = None
    singular: bool | None = None
    idle: int | None = Field(default=None, ge=0)
    overconstraint: int | None = None
    grubler: int | None = None
    source: str = Field(min_length=1)


def _links_from_list(v: Any) -> Any:
    if isinstance(v, list):
        return [{"id": x} if isinstance(x, str) else x for x in v]
    return v


class Document(_Strict):
    """A design document as written (any of the three forms)."""

    format: Literal["manipcat/1"] = FORMAT
    name: str = Field(min_length=1, max_length=300)
    description: str | None = None
    references: list[str] = []
    base: Id | None = None
    end_effector: Id | None = None
    end_effector_point: Point | None = None
    links: Annotated[list[Link], BeforeValidator(_links_from_list)] | None = None
    joints: list[Joint] | None = None
    legs: list[Leg] | None = None
    notation: str | None = None
    constraints: list[Constraint] = []
    expected: Expected | None = None
    metadata: dict[str, Any] = {}

    @model_validator(mode="after")
    def _one_form(self) -> Document:
        given = [f for f in ("joints", "legs", "notation") if getattr(self, f) is not None]
        if len(given) != 1:
            raise ValueError(
                "exactly one of 'joints', 'legs' or 'notation' describes the composition"
                + (f" (got {', '.join(given)})" if given else "")
            )
        if self.links is not None and self.joints is None:
            raise ValueError("'links' goes with the 'joints' form only")
        return self


@dataclass
class Derived:
    """What the modules derive from one immutable design, each once: the model (the
    document) and its data (these) kept apart, typed."""

    annotations: Annotations | None = None  # topology.constraints.annotate
    composition: Composition | None = None  # topology.graph.composition
    motion_space: MotionSpace | None = None  # topology.space.motion_space
    canonical: str | None = None  # canonical_json


class Design(_Strict):
    """A validated design in the links + joints form.

    Build one with :func:`parse_design` (or ``catalog.io.documents``); the
    constructor alone does not run the structural checks.
    """

    format: Literal["manipcat/1"] = FORMAT
    name: str
    description: str | None = None
    references: list[str] = []
    base: Id
    end_effector: Id | None = None
    end_effector_point: Point | None = None
    links: list[Link]
    joints: list[Joint]
    constraints: list[Constraint] = []
    expected: Expected | None = None
    metadata: dict[str, Any] = {}

    #: results derived from this (immutable) design, kept by the modules that derive
    #: them (its constraint annotations, composition, motion space); never serialised
    _derived: Derived = PrivateAttr(default_factory=lambda: Derived())

    @property
    def derived(self) -> Derived:
        return self._derived

    @cached_property
    def has_geometry(self) -> bool:
        """True when every joint is located (a notation-only design has none)."""
        return bool(self.joints) and all(j.has_geometry for j in self.joints)

    def joint(self, joint_id: str) -> Joint:
        for j in self.joints:
            if j.id == joint_id:
                return j
        raise KeyError(joint_id)

    def role(self, link_id: str) -> str:
        """``base``, ``ee`` or ``link``."""
        if link_id == self.base:
            return "base"
        if link_id == self.end_effector:
            return "ee"
        return "link"

    def points(self) -> np.ndarray:
        """Every located point of the design (axis points, centres), shape (N, 3), metres."""
        pts: list[_Triple] = []
        for j in self.joints:
            if j.axis is not None and j.axis.point is not None:
                pts.append(j.axis.point)
            for a in j.axes or ():
                if a.point is not None:
                    pts.append(a.point)
            if j.centre is not None:
                pts.append(j.centre)
            if j.point is not None:
                pts.append(j.point)
        return np.asarray(pts, dtype=float).reshape(-1, 3)

    def length_scale(self) -> float:
        """The design's length scale (RMS distance of its points from their centroid)."""
        return self._tolerance.length / geometry.ANGLE_TOL

    def tolerance(self) -> geometry.Tolerance:
        """Angular and length tolerances for this design (DESIGN.md section 4)."""
        return self._tolerance

    @cached_property
    def _tolerance(self) -> geometry.Tolerance:
        return geometry.tolerance_for(self.points())


# ---------------------------------------------------------------------------
# Notation


_NOTATION_PART = re.compile(r"^(?:(\d+)-)?((?:_[A-Za-z]_|[A-Za-z])+)$")
_NOTATION_LETTER = re.compile(r"_([A-Za-z])_|([A-Za-z])")


def parse_notation(notation: str) -> list[tuple[int, list[tuple[JointType, bool]]]]:
    """Parse ``3-_R_RR`` / ``6-UPS`` / ``RRR+2-RPR`` into (count, [(type, actuated)]) groups.

    Raises ``ValueError`` with a message that says what is wrong.
    """
    text = notation.strip()
    if not text:
        raise ValueError("the notation is empty")
    groups: list[tuple[int, list[tuple[JointType, bool]]]] = []
    for part in text.split("+"):
        part = part.strip()
        m = _NOTATION_PART.match(part)
        if m is None:
            raise ValueError(
                f"cannot read {part!r}: write [count-]letters, an actuated joint "
                "between underscores, e.g. 3-_R_RR"
            )
        count = int(m.group(1)) if m.group(1) else 1
        if not 1 <= count <= 64:
            raise ValueError(f"leg count {count} in {part!r} is out of range 1..64")
        joints: list[tuple[JointType, bool]] = []
        for lm in _NOTATION_LETTER.finditer(m.group(2)):
            letter = (lm.group(1) or lm.group(2)).upper()
            if letter not in JointType.__members__:
                known = ", ".join(t.value for t in JointType)
                raise ValueError(f"unknown joint type {letter!r} in {part!r} (expected {known})")
            joints.append((JointType(letter), lm.group(1) is not None))
        groups.append((count, joints))
    return groups


def leg_letters(types: Iterable[tuple[JointType | str, bool]]) -> str:
    """The notation of one serial leg: letters base to end-effector, actuated ones as ``_X_``."""
    return "".join(f"_{t}_" if act else str(t) for t, act in types)


# ---------------------------------------------------------------------------
# Document values

#: characters no text of a document holds: lone surrogates (not text at all) and the
#: C0 control characters but tab, line feed and carriage return (PostgreSQL refuses NUL)
_BAD_CHARACTER = re.compile("[\x00-\x08\x0b\x0c\x0e-\x1f\ud800-\udfff]")
_ESCAPED = re.compile(r'["\\\t\n\r]')
#: what a text may hold that costs more than one byte as JSON, or is refused
_SPECIAL = re.compile('["\\\\\x00-\x1f\ud800-\udfff]')
#: problems with values reported at most, per document
_MAX_VALUE_PROBLEMS = 20

#: where a value is: (where its container is, its key or index); None for the document
_Path = tuple[Any, str | int] | None


def _escaped(text: str) -> str:
    """``text`` with the characters no document holds written as ``\\uXXXX``."""
    return _BAD_CHARACTER.sub(lambda m: f"\\u{ord(m.group()):04x}", text)


def _path_text(path: _Path) -> str:
    """A path as a field name: ``metadata.tags[2]``."""
    keys: list[str | int] = []
    while path is not None:
        path, key = path
        keys.append(key)
    return field_name(keys[::-1])


def text_problem(text: str) -> str | None:
    """What is wrong with a text of a document, or None."""
    found = _BAD_CHARACTER.search(text)
    if found is None:
        return None
    code = ord(found.group())
    at = f"(character {found.start() + 1})"
    if 0xD800 <= code <= 0xDFFF:
        return f"a lone surrogate U+{code:04X} {at} is not text"
    return f"the control character U+{code:04X} {at} is not allowed in text"


def _text_size(text: str) -> int:
    """Bytes of ``text`` as a JSON string (UTF-8, quotes and escapes included)."""
    size = len(text) if text.isascii() else len(text.encode("utf-8", "surrogatepass"))
    if _ESCAPED.search(text) is not None:
        size += len(_ESCAPED.findall(text))
    return size + 2


def _integer_size(value: int) -> int:
    if value.bit_length() <= 10_000:  # about 3000 digits: Python converts up to 4300
        return len(str(value))
    return int(value.bit_length() * 0.30103) + 2  # the digits, without converting


#: texts seen to need no escape and to be ASCII (one byte a character as JSON): keys
#: and short values recur from document to document; cleared when full
_PLAIN: set[str] = set()
_PLAIN_MAX = 4096


def _remember_plain(text: str) -> None:
    if len(text) <= 64:
        if len(_PLAIN) >= _PLAIN_MAX:
            _PLAIN.clear()
        _PLAIN.add(text)


def check_document_value(
    data: Any, *, limits: Limits = DEFAULT_LIMITS, source: str | None = None
) -> None:
    """Check every value of a document before anything reads it.

    Walks ``data`` (mappings, lists and their contents, keys included) once, with a
    stack no deeper than ``limits.max_depth`` and no more steps than
    ``limits.max_document_bytes``, so a shared or cyclic structure (YAML aliases)
    costs no more than its bound. Raises :class:`LimitExceededError` when the
    document is nested deeper than ``limits.max_depth`` or is larger than
    ``limits.max_document_bytes`` as compact JSON (UTF-8), and :class:`DesignError`
    naming each field (up to 20) whose text holds a lone surrogate or a control
    character other than tab, line feed and carriage return, whose key is not text,
    whose number is NaN or infinite, or whose value is not a JSON value (dates and
    times, as YAML reads them, count as text).
    """
    where = f"{source}: " if source else ""
    budget = limits.max_document_bytes
    max_depth = limits.max_depth
    problems: list[Problem] = []

    def problem(path: _Path, message: str) -> None:
        if len(problems) < _MAX_VALUE_PROBLEMS:
            problems.append(Problem(_path_text(path), message))

    def too_large(path: _Path) -> LimitExceededError:
        while path is not None and path[0] is not None:
            path = path[0]  # the top-level key it ran over in
        message = f"the document exceeds the limit of {budget} bytes (as JSON)"
        return LimitExceededError(
            f"{where}the document is larger than the limit of {budget} bytes (as JSON)",
            [Problem(_path_text(path), message)],
        )

    size = 0
    plain = _PLAIN
    # open containers: (their items, whether they are a mapping's, their path); the
    # first holds the document itself, under no key
    stack: list[tuple[Iterator[tuple[Any, Any]], bool, _Path]] = [
        (iter([(None, data)]), False, None)
    ]
    while stack:
        items, mapping, parent = stack[-1]
        for key, value in items:
            if mapping:
                if type(key) is str and key in plain:
                    size += len(key) + 2
                elif isinstance(key, str):
                    if _SPECIAL.search(key) is None and key.isascii():
                        size += len(key) + 2
                        _remember_plain(key)
                    else:
                        size += _text_size(key)
                        wrong = text_problem(key)
                        if wrong is not None:
                            problem((parent, key), f"the key: {wrong}")
                else:
                    wrong = f"a key is text, not {_kind_of(key)}"
                    key = repr(key)
                    size += len(key) + 2
                    problem((parent, key), wrong)
            kind = type(value)
            container = False
            if isinstance(value, float):  # the usual kinds first
                if math.isfinite(value):
                    size += len(repr(value))
                else:
                    size += 4
                    problem(
                        parent if key is None else (parent, key), f"{value} is not a finite number"
                    )
            elif kind is str and value in plain:
                size += len(value) + 2
            elif kind is dict or kind is list:
                container = True
            elif isinstance(value, str):
                if _SPECIAL.search(value) is None and value.isascii():
                    size += len(value) + 2
                    _remember_plain(value)
                else:
                    size += _text_size(value)
                    wrong = text_problem(value)
                    if wrong is not None:
                        problem(parent if key is None else (parent, key), wrong)
            elif value is True or value is None:
                size += 4
            elif value is False:
                size += 5
            elif isinstance(value, int):
                size += _integer_size(value)
            elif isinstance(value, Mapping | list | tuple):
                container = True
            elif isinstance(value, datetime.date | datetime.time):
                size += len(value.isoformat()) + 2
            else:
                problem(
                    parent if key is None else (parent, key),
                    f"a {type(value).__name__} is not a value of a document",
                )
            if container:
                path = parent if key is None else (parent, key)
                if len(stack) > max_depth:
                    field = _path_text(path)
                    raise LimitExceededError(
                        f"{where}the document is nested deeper than {max_depth} levels at {field}",
                        [Problem(field, f"nested deeper than the limit of {max_depth} levels")],
                    )
                # brackets, commas and colons
                if kind is dict or (kind is not list and isinstance(value, Mapping)):
                    size += max(2, 1 + 2 * len(value))
                    stack.append((iter(value.items()), True, path))
                else:
                    size += max(2, 1 + len(value))
                    stack.append((enumerate(value), False, path))
                if size > budget:
                    raise too_large(path)
                break  # into the container just opened
            if size > budget:
                raise too_large(parent if key is None else (parent, key))
        else:
            stack.pop()  # every item read
    if problems:
        raise DesignError(problems, source)


# ---------------------------------------------------------------------------
# Parsing


def field_name(loc: Sequence[int | str]) -> str:
    """The field at ``loc`` (keys and indexes from the document down): ``joints[2].axis``.

    Characters no document may hold (see :func:`check_document_value`) are written
    as ``\\uXXXX``, so that the name itself is always printable text.
    """
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            text = _escaped(str(part))
            out += f".{text}" if out else text
    return out


#: what a field of each strict type takes (pydantic's error types)
_EXPECTED = {
    "float_type": "a number",
    "int_type": "an integer",
    "bool_type": "true or false",
    "string_type": "text",
    "list_type": "a list",
    "tuple_type": "a list",
    "dict_type": "a mapping",
    "model_type": "a mapping",
}


def _kind_of(value: Any) -> str:
    """A value's JSON kind in words, with the value when it is short: ``the text '0'``."""
    if isinstance(value, str):
        return f"the text {value!r}" if len(value) <= 40 else "text"
    if isinstance(value, bool):
        return f"the boolean {str(value).lower()}"
    if isinstance(value, int):
        return f"the integer {value}" if -(10**18) < value < 10**18 else "an integer"
    if isinstance(value, float):
        return f"the number {value!r}"
    if value is None:
        return "null"
    if isinstance(value, Mapping):
        return "a mapping"
    if isinstance(value, list | tuple):
        return "a list"
    return f"a {type(value).__name__}"


def _type_message(error_type: str, value: Any) -> str:
    if error_type == "float_type" and isinstance(value, int) and not isinstance(value, bool):
        return "the integer is out of the range of numbers"  # past 1.8e308: no float holds it
    return f"expected {_EXPECTED[error_type]}, got {_kind_of(value)}"


def problems_from_pydantic(exc: PydanticValidationError) -> list[Problem]:
    """The problems of a pydantic validation error, each naming its field (dotted path)."""
    problems = []
    for err in exc.errors(include_url=False):
        loc = [p for p in err["loc"] if not (isinstance(p, str) and p.startswith("function-"))]
        # drop pydantic's union/tag noise such as 'list[...]' or 'tuple[...]'
        loc = [p for p in loc if not (isinstance(p, str) and "[" in p)]
        msg = err["msg"]
        if msg.startswith("Value error, "):
            msg = msg[len("Value error, ") :]
        if err["type"] == "extra_forbidden":
            msg = "unknown field"
        elif err["type"] in _EXPECTED:
            msg = _type_message(err["type"], err.get("input"))
        problems.append(Problem(field_name(loc), msg))
    # one message per field and text
    seen: set[tuple[str, str]] = set()
    unique = []
    for p in problems:
        if (p.field, p.message) not in seen:
            seen.add((p.field, p.message))
            unique.append(p)
    return unique


def _letter_name(index: int) -> str:
    name = ""
    index += 1
    while index:
        index, rem = divmod(index - 1, 26)
        name = chr(ord("A") + rem) + name
    return name


def _count_joints(data: Mapping[str, Any]) -> int:
    """Joints a document expands to, counted before validating it (limits come first)."""
    joints = data.get("joints")
    if isinstance(joints, list):
        return len(joints)
    total = 0
    legs = data.get("legs")
    if isinstance(legs, list):
        for leg in legs:
            if not isinstance(leg, Mapping):
                continue
            n = len(leg.get("joints") or []) if isinstance(leg.get("joints"), list) else 0
            rep = leg.get("repeat")
            count = rep.get("count", 1) if isinstance(rep, Mapping) else 1
            total += n * (count if isinstance(count, int) and count > 0 else 1)
        return total
    notation = data.get("notation")
    if isinstance(notation, str):
        try:
            return sum(c * len(js) for c, js in parse_notation(notation))
        except ValueError:
            return 0
    return 0


def _expand_legs(
    legs: Sequence[tuple[str | None, list[dict[str, Any]]]],
    base: str,
    ee: str,
) -> list[dict[str, Any]]:
    """Joints (as dicts) of serial legs from ``base`` to ``ee`` with the implied names.

    A leg named ``N`` has joints ``N.J1 ..`` and links ``N.L1 ..``; a leg named
    ``None`` (a single chain) has joints ``J1 ..`` and links ``L1 ..``.
    """
    out: list[dict[str, Any]] = []
    for name, joints in legs:
        prefix = "" if name is None else f"{name}."
        m = len(joints)
        for j, body in enumerate(joints, start=1):
            a = base if j == 1 else f"{prefix}L{j - 1}"
            b = ee if j == m else f"{prefix}L{j}"
            out.append({**body, "id": f"{prefix}J{j}", "links": [a, b]})
    return out


def _legs_to_joints(doc: Document, base: str, ee: str) -> tuple[list[dict[str, Any]], list[str]]:
    """Expand the ``legs:`` form; returns joint dicts and, per joint, its field path."""
    named: list[tuple[str | None, list[dict[str, Any]]]] = []
    paths: list[str] = []
    position = 0
    assert doc.legs is not None
    for li, leg in enumerate(doc.legs):
        count = leg.repeat.count if leg.repeat else 1
        for copy in range(count):
            if leg.name is None:
                name = _letter_name(position)
            else:
                name = f"{leg.name}{copy + 1}" if count > 1 else leg.name
            position += 1
            if leg.repeat is not None and copy > 0:
                R, t = geometry.rotation_about(
                    leg.repeat.axis, leg.repeat.point, 2.0 * math.pi * copy / count
                )
                bodies = [j.moved(R, t) for j in leg.joints]
            else:
                bodies = [j.model_dump(exclude_none=True) for j in leg.joints]
            named.append((name, bodies))
            paths.extend(f"legs[{li}].joints[{k}]" for k in range(len(bodies)))
    return _expand_legs(named, base, ee), paths


def _notation_to_joints(notation: str, base: str, ee: str) -> list[dict[str, Any]]:
    groups = parse_notation(notation)
    named: list[tuple[str | None, list[dict[str, Any]]]] = []
    position = 0
    for count, joints in groups:
        for _ in range(count):
            bodies = [{"type": t.value, "actuated": act} for t, act in joints]
            named.append((_letter_name(position), bodies))
            position += 1
    if len(named) == 1:
        named = [(None, named[0][1])]  # a single chain: J1, J2, ... and L1, L2, ...
    return _expand_legs(named, base, ee)


def parse_design(
    data: Mapping[str, Any],
    *,
    limits: Limits = DEFAULT_LIMITS,
    source: str | None = None,
) -> Design:
    """Validate a document (any form) and return the expanded :class:`Design`.

    ``source`` (a file name, an import position) prefixes the error message.
    Raises :class:`DesignError` listing every problem, or :class:`LimitExceededError`
    when the document is larger than ``limits`` allow (checked first, before any
    other work): every value first (:func:`check_document_value`: size, depth,
    text, finite numbers), then the joints and links. Types are strict (a number
    is not text, a boolean is ``true`` or ``false``) and every number of the
    geometry is at most ``limits.max_magnitude`` in magnitude.
    """
    if not isinstance(data, Mapping):
        raise DesignError([Problem("", "a design document is a mapping (an object)")], source)
    check_document_value(data, limits=limits, source=source)
    context = {"limits": limits}
    n_joints = _count_joints(data)
    if n_joints > limits.max_joints:
        raise LimitExceededError(
            f"{source + ': ' if source else ''}the design has {n_joints} joints, more than the "
            f"limit of {limits.max_joints}",
            [Problem("joints", f"{n_joints} joints exceed the limit of {limits.max_joints}")],
        )
    try:
        doc = Document.model_validate(dict(data), context=context)
    except PydanticValidationError as exc:
        raise DesignError(problems_from_pydantic(exc), source) from None

    problems: list[Problem] = []
    joints: list[Joint] = []
    joint_dicts: list[dict[str, Any]] = []
    if doc.joints is not None:
        base = doc.base or "base"
        ee = doc.end_effector
        joints = list(doc.joints)  # validated already, under the same limits
        paths = [f"joints[{i}]" for i in range(len(joints))]
    elif doc.legs is not None:
        base = doc.base or "base"
        ee = doc.end_effector or "ee"
        joint_dicts, paths = _legs_to_joints(doc, base, ee)
    else:
        assert doc.notation is not None
        base = doc.base or "base"
        ee = doc.end_effector or "ee"
        try:
            joint_dicts = _notation_to_joints(doc.notation, base, ee)
        except ValueError as exc:
            raise DesignError([Problem("notation", str(exc))], source) from None
        paths = ["notation"] * len(joint_dicts)

    # the expanded forms' joints, each validated as a joint of the design
    for body, path in zip(joint_dicts, paths if doc.joints is None else (), strict=True):
        try:
            joints.append(Joint.model_validate(body, context=context))
        except PydanticValidationError as exc:  # a rotated copy can still fail a check
            problems.extend(
                Problem(f"{path}.{p.field}" if p.field else path, p.message)
                for p in problems_from_pydantic(exc)
            )
    if problems:
        raise DesignError(problems, source)

    for joint, path in zip(joints, paths, strict=True):
        problems.extend(Problem(f"{path}.{p.field}", p.message) for p in joint.geometry_problems())

    located = [j.has_geometry for j in joints]
    if any(located) and not all(located):
        for joint, path, ok in zip(joints, paths, located, strict=True):
            if not ok:
                problems.append(
                    Problem(
                        path,
                        f"joint {joint.id!r} has no geometry while others have: "
                        "give every joint its geometry, or none",
                    )
                )

    links = _build_links(doc, joints, paths, base, ee, problems)
    if len(links) > limits.max_links:
        raise LimitExceededError(
            f"{source + ': ' if source else ''}the design has {len(links)} links, more than the "
            f"limit of {limits.max_links}",
            [Problem("links", f"{len(links)} links exceed the limit of {limits.max_links}")],
        )

    design = Design(
        name=doc.name,
        description=doc.description,
        references=doc.references,
        base=base,
        end_effector=ee,
        end_effector_point=doc.end_effector_point,
        links=links,
        joints=joints,
        constraints=doc.constraints,
        expected=doc.expected,
        metadata=doc.metadata,
    )
    if not problems and design.has_geometry:
        problems.extend(_universal_joint_problems(design, paths))
    problems.extend(_constraint_problems(design))
    if problems:
        # the copies of a repeated leg share their field paths: report each problem once
        raise DesignError(list(dict.fromkeys(problems)), source)
    return design


def _build_links(
    doc: Document,
    joints: list[Joint],
    paths: list[str],
    base: str,
    ee: str | None,
    problems: list[Problem],
) -> list[Link]:
    """The design's links (declared ones first, in order), with the structural checks."""
    used: dict[str, None] = {}
    for joint, path in zip(joints, paths, strict=True):
        a, b = joint.links
        if a == b:
            problems.append(Problem(f"{path}.links", f"joint {joint.id!r} couples {a!r} to itself"))
        used.setdefault(a)
        used.setdefault(b)

    joint_ids: dict[str, str] = {}
    for joint, path in zip(joints, paths, strict=True):
        if joint.id in joint_ids:
            problems.append(
                Problem(
                    f"{path}.id",
                    f"duplicate joint id {joint.id!r} (first at {joint_ids[joint.id]})",
                )
            )
        else:
            joint_ids[joint.id] = path

    if doc.links is not None:
        declared: dict[str, int] = {}
        for i, link in enumerate(doc.links):
            if link.id in declared:
                problems.append(Problem(f"links[{i}].id", f"duplicate link id {link.id!r}"))
            declared.setdefault(link.id, i)
        for i, link in enumerate(doc.links):
            if link.id not in used and declared[link.id] == i:
                problems.append(
                    Problem(f"links[{i}]", f"link {link.id!r} is never connected by a joint")
                )
        for joint, path in zip(joints, paths, strict=True):
            for k, lid in enumerate(joint.links):
                if lid not in declared:
                    problems.append(
                        Problem(f"{path}.links[{k}]", f"link {lid!r} is not in 'links'")
                    )
        links = [doc.links[i] for i in sorted(set(declared.values()))]
        links += [Link(id=lid) for lid in used if lid not in declared]
    else:
        links = [Link(id=lid) for lid in used]

    link_ids = {link.id for link in links}
    for lid in sorted(link_ids & set(joint_ids)):
        problems.append(Problem(joint_ids[lid] + ".id", f"{lid!r} names both a joint and a link"))

    if base not in used:
        problems.append(Problem("base", f"the base {base!r} is not coupled by any joint"))
    if doc.end_effector_point is not None and ee is None:
        problems.append(
            Problem("end_effector_point", "an end-effector point needs an end_effector link")
        )
    if ee is not None:
        if ee == base:
            problems.append(Problem("end_effector", "the end-effector cannot be the base"))
        elif ee not in used:
            problems.append(
                Problem("end_effector", f"the end-effector {ee!r} is not coupled by any joint")
            )

    if (
        joints
        and not any(p.field.endswith(".links") for p in problems)
        and not _connected(used, joints)
    ):
        graph: nx.Graph = nx.Graph()
        graph.add_nodes_from(used)
        graph.add_edges_from(j.links for j in joints)
        if not nx.is_connected(graph):
            parts = sorted((sorted(c) for c in nx.connected_components(graph)), key=len)
            stray = ", ".join(parts[0][:5])
            problems.append(
                Problem(
                    "joints",
                    f"the mechanism falls apart into {len(parts)} pieces; "
                    f"links {stray} are not connected to the rest",
                )
            )
    if not joints:
        problems.append(Problem("joints", "a design needs at least one joint"))
    return links


def _connected(links: Mapping[str, None], joints: Sequence[Joint]) -> bool:
    """Whether the joints join every link of ``links`` (not empty) into one piece."""
    neighbours: dict[str, list[str]] = {lid: [] for lid in links}
    for joint in joints:
        a, b = joint.links
        neighbours[a].append(b)
        neighbours[b].append(a)
    start = next(iter(neighbours))
    seen = {start}
    todo = [start]
    while todo:
        for other in neighbours[todo.pop()]:
            if other not in seen:
                seen.add(other)
                todo.append(other)
    return len(seen) == len(neighbours)


def _universal_joint_problems(design: Design, paths: list[str]) -> list[Problem]:
    tol = design.tolerance()
    universal = [
        (joint, path)
        for joint, path in zip(design.joints, paths, strict=True)
        if joint.type is JointType.U and joint.axes is not None
    ]
    if not universal:
        return []
    # the two axes of every U joint as lines, the pairs related at once
    axes = [axis for joint, _ in universal for axis in joint.axes or ()]
    points = [axis.point for axis in axes if axis.point is not None]
    assert len(points) == len(axes)
    lines = geometry.plucker([a.direction for a in axes], points)
    pairs = [(2 * k, 2 * k + 1) for k in range(len(universal))]
    relations = geometry.pair_relations(lines[:, :3], lines[:, 3:], pairs, tol)
    problems = []
    for (joint, path), rel in zip(universal, relations, strict=True):
        if rel is not geometry.Relation.PERPENDICULAR_INTERSECTING:
            problems.append(
                Problem(
                    f"{path}.axes",
                    f"the two axes of U joint {joint.id!r} must intersect at right angles "
                    f"(they are {rel.value})",
                )
            )
    return problems


def axis_table(design: Design) -> dict[str, tuple[Joint, int]]:
    """Every axis name of the design -> (joint, index of the axis within the joint)."""
    table: dict[str, tuple[Joint, int]] = {}
    for j in design.joints:
        for k, name in enumerate(j.axis_names()):
            table[name] = (j, k)
    return table


def _constraint_problems(design: Design) -> list[Problem]:
    table = axis_table(design)
    problems = []
    for i, c in enumerate(design.constraints):
        for k, name in enumerate(c.axes):
            field = f"constraints[{i}].axes[{k}]"
            if name in table:
                joint = table[name][0]
            else:
                base_id = name.split("#", 1)[0]
                try:
                    joint = design.joint(base_id)
                except KeyError:
                    problems.append(Problem(field, f"no joint axis is named {name!r}"))
                    continue
                if joint.type is JointType.U:
                    msg = f"U joint {base_id!r} has two axes: name {base_id}#1 or {base_id}#2"
                else:
                    msg = f"joint {base_id!r} has a single axis: name it {base_id!r}"
                problems.append(Problem(field, msg))
                continue
            if joint.type is JointType.S and c.relation != "concurrent":
                problems.append(
                    Problem(
                        field,
                        f"spherical joint {name!r} is a point: it can only be in a concurrent set",
                    )
                )
            if c.relation == "metric" and c.equal is not None:
                kinds = {q.kind for q in c.equal if name in q.axes}
                if joint.type in (JointType.P, JointType.E, JointType.S) and kinds - {"angle"}:
                    problems.append(
                        Problem(
                            field,
                            f"{name!r} has no line (a {joint.type.value} joint): "
                            "only an angle applies to it",
                        )
                    )
                if joint.type is JointType.S:
                    problems.append(
                        Problem(field, f"spherical joint {name!r} is a point: it has no angle")
                    )
                continue
            if joint.type in (JointType.P, JointType.E) and c.relation not in (
                "parallel",
                "perpendicular",
                "general",
            ):
                problems.append(
                    Problem(
                        field,
                        f"{name!r} is a direction only ({joint.type.value} joint): "
                        f"{c.relation!r} does not apply to it",
                    )
                )
    return problems


# ---------------------------------------------------------------------------
# Canonical form


def design_dict(design: Design) -> dict[str, Any]:
    """The design as plain JSON-ready data (the expanded links + joints form)."""
    data: dict[str, Any] = design.model_dump(mode="json", exclude_none=True)
    return data


def canonical_json(design: Design) -> str:
    """The design's canonical JSON: sorted keys, no white space, floats for numbers.

    Written once per design and kept with it (``design.derived``): a design is immutable.
    """
    derived = design.derived
    if derived.canonical is None:
        derived.canonical = json.dumps(
            design_dict(design),
            sort_keys=True,
            separators=(",", ":"),
            ensure_ascii=False,
            allow_nan=False,
        )
    return derived.canonical


def content_hash(design: Design) -> str:
    """SHA-256 (hex) of :func:`canonical_json`: the design's identity."""
    return hashlib.sha256(canonical_json(design).encode("utf-8")).hexdigest()
