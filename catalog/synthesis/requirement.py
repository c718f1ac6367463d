"""The requirement of a synthesis: what a searched design must be, and how far one is.

A requirement is a small YAML or JSON document (``format: manipcat-requirement/1``,
DESIGN.md section 10, docs/SYNTHESIS.md) validated as strictly as a design: every
value first (:func:`catalog.model.check_document_value`), then the schema (unknown
fields, strict types), then the consistency of the fields with one another. Every
problem names its field, and they are raised together as one
:class:`RequirementError` (a :class:`~catalog.errors.DesignError`).

Three pure functions compare designs with a requirement:

- :func:`describes` checks a design's composition before it is analysed
  (architecture, legs, joints per leg, joint types, actuators and their
  placement, size), from :func:`catalog.topology.graph.composition`;
- :func:`differences` lists what the mapping of :func:`catalog.analysis.analyze`
  misses of the requirement, each difference with its weight;
- :func:`distance` is the sum of those weights, 0 exactly when :func:`meets`.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import AfterValidator, BeforeValidator, Field, ValidationInfo
from pydantic import ValidationError as PydanticValidationError

from catalog.errors import DesignError, ManipcatError, Problem
from catalog.io.documents import read_documents
from catalog.io.safe_load import input_error
from catalog.limits import DEFAULT_LIMITS, Limits
from catalog.model import (
    JOINT_FREEDOM,
    Design,
    JointType,
    Magnitude,
    _Strict,
    check_document_value,
    problems_from_pydantic,
)
from catalog.topology.graph import composition

FORMAT: Literal["manipcat-requirement/1"] = "manipcat-requirement/1"

#: the qualifiers a requirement may ask for: the subgroups the numeric core names
#: (``catalog.kinematics.motion._qualifier``), but ``parasitic``, which is no motion
#: to ask for (``parasitic_motion_allowed`` accepts it)
QUALIFIERS = ("translational", "planar", "spherical", "Schoenflies")
Qualifier = Literal["translational", "planar", "spherical", "Schoenflies"]

#: the motions ``tTrR`` each qualifier fits: the subgroup (3T0R, 2T1R, 0T3R, 3T1R)
#: and those of its subgroups the numeric core names so
QUALIFIER_MOTIONS: dict[str, tuple[str, ...]] = {
    "translational": ("1T0R", "2T0R", "3T0R"),
    "planar": ("1T1R", "2T1R"),
    "spherical": ("0T2R", "0T3R"),
    "Schoenflies": ("1T1R", "2T1R", "3T1R"),
}

#: the joint types a requirement may allow
JOINT_TYPES = ("R", "P", "U", "S", "C")
#: U, S and C group elementary R and P axes: a U two intersecting perpendicular R
#: axes, an S three concurrent R axes, a C an R axis and a P along it. A design's
#: joint of one of these types is allowed when its type is listed, or when the types
#: of its axes all are.
GROUPED_AXES: dict[str, frozenset[str]] = {
    "U": frozenset({"R"}),
    "S": frozenset({"R"}),
    "C": frozenset({"R", "P"}),
}
#: joint types that turn (a requirement with rotations needs one of them)
_TURNING = frozenset({"R", "U", "S", "C"})

# --- weights of the distance (docs/SYNTHESIS.md, "The distance") --------------------

#: per unit of DOF away (a DOF above the requirement's costs nothing when parasitic
#: motion is allowed: it is idle motion)
DOF_WEIGHT = 1.0
#: per unit of DOM away
DOM_WEIGHT = 1.0
#: per translation of the motion type away (``t`` of ``tTrR``)
TRANSLATION_WEIGHT = 1.0
#: per rotation of the motion type away (``r`` of ``tTrR``)
ROTATION_WEIGHT = 1.0
#: a qualifier other than the one required (or none where one is required)
QUALIFIER_STEP = 1.0
#: holding the actuators still does not hold the end-effector
ACTUATION_STEP = 1.0
#: each kind of parasitic motion when it is not allowed: idle motions beyond the
#: requirement's DOF - DOM, an end-effector DOM above the requirement's, a motion
#: that drifts out of its instantaneous type (the core's ``parasitic`` qualifier)
PARASITIC_STEP = 1.0
#: the design has joints that never move along its motion (the core's ``locked``):
#: a joint that does nothing is not part of a design that meets a requirement
LOCKED_STEP = 1.0
#: per actuator away from the required count
ACTUATOR_WEIGHT = 1.0
#: some actuator is not on a joint at the base when ``actuator_placement: base``
PLACEMENT_STEP = 1.0
#: a serial design for a parallel requirement or the other way round (or a hybrid one)
ARCHITECTURE_STEP = 1.0
#: per leg away from the required count
LEG_WEIGHT = 1.0
#: legs of more than one composition when ``identical_legs`` is true
IDENTICAL_STEP = 1.0
#: per one-freedom joint a leg is outside ``leg_joints``, summed over the legs
LEG_JOINT_WEIGHT = 1.0
#: per joint type of the design the requirement does not allow
JOINT_TYPE_STEP = 1.0
#: a design the numeric core has not analysed (no geometry) or without an end-effector:
#: larger than the numeric terms of any design near the requirement
NO_GEOMETRY_DISTANCE = 100.0


class RequirementError(DesignError):
    """A requirement document is invalid. ``problems`` names every failing field."""

    kind = "invalid-requirement"

    def __init__(self, problems: list[Problem], source: str | None = None) -> None:
        where = f"{source}: " if source else ""
        if len(problems) == 1:
            message = f"{where}invalid requirement: {problems[0]}"
        else:
            listed = "; ".join(str(p) for p in problems)
            message = f"{where}invalid requirement ({len(problems)} problems): {listed}"
        ManipcatError.__init__(self, message, problems)
        self.source = source


# --- the document --------------------------------------------------------------------


def _known_joint_type(v: Any) -> Any:
    if isinstance(v, str) and v.upper() in JOINT_TYPES:
        return v.upper()
    if isinstance(v, str):
        raise ValueError(
            f"unknown joint type {v!r} (expected one of {', '.join(JOINT_TYPES)}; "
            "U, S and C group R and P axes)"
        )
    return v  # the strict type check names what it is


_MOTION = re.compile(r"[0-3]T[0-3]R")


def _motion_type(v: str) -> str:
    if _MOTION.fullmatch(v) is None:
        raise ValueError(
            f"{v!r} is not a motion type: write tTrR, t translations and r rotations "
            "from 0 to 3 (3T0R, 0T3R, 3T1R)"
        )
    return v


def _askable_qualifier(v: Any) -> Any:
    if v == "parasitic":
        raise ValueError(
            "a parasitic motion is not asked for: set parasitic_motion_allowed to accept one"
        )
    return v


def _pair(v: Any) -> Any:
    if isinstance(v, list):
        if len(v) != 2:
            raise ValueError(f"give [min, max], two numbers, got {len(v)}")
        return tuple(v)
    return v


def _tuple(v: Any) -> Any:
    return tuple(v) if isinstance(v, list) else v


def _bounds(v: Any) -> Any:
    if isinstance(v, list):
        if len(v) != 2:
            raise ValueError(f"give [min, max] or {{min: , max: }}, got {len(v)} numbers")
        return {"min": v[0], "max": v[1]}
    return v


def _unique(v: tuple[str, ...]) -> tuple[str, ...]:
    if len(set(v)) != len(v):
        raise ValueError("a joint type is listed twice")
    return v


def _within_limits(v: int, info: ValidationInfo) -> int:
    """A count a design within the limits can reach (``context={"limits": ...}``)."""
    context = info.context
    limits = context.get("limits") if isinstance(context, Mapping) else None
    bound = (limits if isinstance(limits, Limits) else DEFAULT_LIMITS).max_joints
    if v > 3 * bound:
        raise ValueError(f"{v} is more than a design within the limit of {bound} joints has")
    return v


JointTypeLetter = Annotated[str, BeforeValidator(_known_joint_type)]
Count = Annotated[int, Field(ge=1), AfterValidator(_within_limits)]
Length = Annotated[Magnitude, Field(gt=0)]


class SizeBounds(_Strict):
    """Bounds (m) on a design's size: the largest distance between two of its located
    points (axis points, S centres, E points) at the initial configuration."""

    min: Length | None = None
    max: Length | None = None


class Requirement(_Strict):
    """A validated synthesis requirement (build one with :func:`load_requirement`).

    ``None`` leaves a field free: any qualifier, any number of legs (two or more for
    a parallel architecture), any number of joints per leg, any number of actuators
    (those that hold the end-effector), any size.
    """

    format: Literal["manipcat-requirement/1"] = FORMAT
    name: Annotated[str, Field(min_length=1, max_length=300)] | None = None
    description: str | None = None
    dof: Count
    dom: Annotated[int, Field(ge=1, le=6)]
    motion: Annotated[str, AfterValidator(_motion_type)]
    qualifier: Annotated[Qualifier, BeforeValidator(_askable_qualifier)] | None = None
    architecture: Literal["serial", "parallel"]
    legs: Count | None = None
    identical_legs: bool = False
    #: one-freedom joints per leg (a U counts 2, an S 3, a C 2), [min, max]
    leg_joints: Annotated[tuple[Count, Count], BeforeValidator(_pair)] | None = None
    joint_types: Annotated[
        tuple[JointTypeLetter, ...],
        BeforeValidator(_tuple),
        Field(min_length=1),
        AfterValidator(_unique),
    ] = JOINT_TYPES
    #: actuated elementary axes (a U actuated on both axes counts 2)
    actuators: Count | None = None
    actuator_placement: Literal["base", "anywhere"] = "anywhere"
    parasitic_motion_allowed: bool = False
    size: Annotated[SizeBounds, BeforeValidator(_bounds)] | None = None

    @property
    def translations(self) -> int:
        """``t`` of the motion ``tTrR``."""
        return int(self.motion[0])

    @property
    def rotations(self) -> int:
        """``r`` of the motion ``tTrR``."""
        return int(self.motion[2])

    @property
    def leg_count(self) -> int | None:
        """The number of legs required: 1 for a serial architecture."""
        return 1 if self.architecture == "serial" and self.legs is None else self.legs


def _allowed(joint_type: str, allowed: Iterable[str]) -> bool:
    """Whether a design's joint type is allowed by a requirement's joint types."""
    listed = set(allowed)
    return joint_type in listed or GROUPED_AXES.get(joint_type, frozenset({""})) <= listed


def _consistency(req: Requirement, limits: Limits) -> list[Problem]:
    """The problems of fields that contradict one another, each naming a field."""
    problems: list[Problem] = []
    t, r = req.translations, req.rotations
    if req.dom != t + r:
        problems.append(
            Problem("dom", f"the motion {req.motion} has DOM {t + r} (t + r), not {req.dom}")
        )
    if req.dof < req.dom:
        problems.append(Problem("dof", f"the DOF ({req.dof}) must be at least the DOM ({req.dom})"))
    if req.qualifier is not None and req.motion not in QUALIFIER_MOTIONS[req.qualifier]:
        *others, last = QUALIFIER_MOTIONS[req.qualifier]
        fits = f"{', '.join(others)} or {last}"
        problems.append(
            Problem(
                "qualifier",
                f"a {req.qualifier} motion is {fits}, not {req.motion}",
            )
        )
    if req.architecture == "serial" and req.legs not in (None, 1):
        problems.append(Problem("legs", f"a serial architecture has one leg, not {req.legs}"))
    if req.architecture == "parallel" and req.legs == 1:
        problems.append(Problem("legs", "a parallel architecture has two legs or more"))
    legs = req.leg_count
    if req.leg_joints is not None:
        low, high = req.leg_joints
        if low > high:
            problems.append(
                Problem("leg_joints", f"the least ({low}) is more than the most ({high})")
            )
        if high > limits.max_joints:
            problems.append(
                Problem(
                    "leg_joints[1]",
                    f"{high} joints in a leg are more than a design may have ({limits.max_joints})",
                )
            )
        if legs is not None and legs * low > limits.max_joints:
            problems.append(
                Problem(
                    "leg_joints[0]",
                    f"{legs} legs of at least {low} joints are more joints than a design "
                    f"may have ({limits.max_joints})",
                )
            )
        if req.architecture == "serial" and not low <= req.dof <= high:
            problems.append(
                Problem(
                    "leg_joints",
                    f"a serial chain's DOF is the freedom of its joints: [{low}, {high}] "
                    f"does not hold the DOF {req.dof}",
                )
            )
        elif high < req.dom:
            problems.append(
                Problem(
                    "leg_joints[1]",
                    f"a leg of at most {high} one-freedom joints cannot give the "
                    f"end-effector the DOM {req.dom}",
                )
            )
    if req.actuators is not None and req.actuators < req.dom:
        problems.append(
            Problem(
                "actuators",
                f"{req.actuators} actuator(s) cannot hold an end-effector of DOM {req.dom}",
            )
        )
    if r > 0 and not _TURNING & set(req.joint_types):
        problems.append(
            Problem("joint_types", f"the motion {req.motion} turns: allow R, U, S or C joints")
        )
    if req.actuator_placement == "base" and legs is not None:
        most = max(JOINT_FREEDOM[JointType(j)] for j in JOINT_TYPES if _allowed(j, req.joint_types))
        needed = req.actuators if req.actuators is not None else req.dom
        if needed > legs * most:
            problems.append(
                Problem(
                    "actuator_placement",
                    f"{legs} leg(s) have at most {legs * most} actuated axes on joints at the "
                    f"base, fewer than the {needed} actuators needed",
                )
            )
    if req.size is not None:
        if req.size.min is None and req.size.max is None:
            problems.append(Problem("size", "give the least size (min), the most (max) or both"))
        elif req.size.min is not None and req.size.max is not None and req.size.min > req.size.max:
            problems.append(
                Problem(
                    "size",
                    f"the least ({req.size.min:g} m) is more than the most ({req.size.max:g} m)",
                )
            )
    return problems


def load_requirement(
    data: Any, source: str | None = None, *, limits: Limits = DEFAULT_LIMITS
) -> Requirement:
    """Validate a requirement document (a mapping) and return its :class:`Requirement`.

    ``source`` (a file name) prefixes the error message. Raises
    :class:`RequirementError` listing every problem, each naming its field (a dotted
    path: ``leg_joints[1]``, ``size.max``), or
    :class:`~catalog.errors.LimitExceededError` for a document past ``limits``.
    """
    if not isinstance(data, Mapping):
        raise RequirementError([Problem("", "a requirement is a mapping (an object)")], source)
    try:
        check_document_value(data, limits=limits, source=source)
    except DesignError as exc:
        raise RequirementError(exc.problems, source) from None
    try:
        req = Requirement.model_validate(dict(data), context={"limits": limits})
    except PydanticValidationError as exc:
        raise RequirementError(problems_from_pydantic(exc), source) from None
    problems = _consistency(req, limits)
    if problems:
        raise RequirementError(problems, source)
    return req


def read_requirement(path: Path | str, *, limits: Limits = DEFAULT_LIMITS) -> Requirement:
    """The requirement of a YAML or JSON file (one document), read within ``limits``.

    Raises :class:`~catalog.errors.InputFormatError` for a file that cannot be read,
    is not UTF-8, YAML or JSON, or holds other than one document, and
    :class:`RequirementError` for an invalid requirement.
    """
    path = Path(path)
    if path.is_dir():
        raise input_error(str(path), "a requirement is a file, not a folder")
    documents = list(read_documents(path, limits=limits))
    if len(documents) != 1:
        raise input_error(str(path), f"a requirement file holds one document, not {len(documents)}")
    ((source, data),) = documents
    return load_requirement(data, source, limits=limits)


# --- compositions ----------------------------------------------------------------------


@dataclass(frozen=True)
class _Part:
    """A piece of a leg notation read: one-freedom joints, joint types, actuated joints,
    and how many of them are on its base side (None: the notation does not say)."""

    freedom: int
    types: frozenset[str]
    actuated: int | None
    at_base: int | None


_TOKEN = re.compile(r"_([A-Z])_|([A-Z])|(\()|\)(\d*)|(\|)|\{((?:[A-Z]\d+)+)\}")
_COUNTED = re.compile(r"([A-Z])(\d+)")


def _letter(letter: str, actuated: bool) -> _Part:
    freedom = JOINT_FREEDOM[JointType(letter)]
    return _Part(freedom, frozenset({letter}), int(actuated), int(actuated))


def _series(parts: list[_Part]) -> _Part:
    actuated = [p.actuated for p in parts]
    return _Part(
        sum(p.freedom for p in parts),
        frozenset().union(*(p.types for p in parts)),
        None if None in actuated else sum(a for a in actuated if a is not None),
        parts[0].at_base,
    )


def _parallel(parts: list[_Part]) -> _Part:
    actuated = [p.actuated for p in parts]
    at_base = [p.at_base for p in parts]
    return _Part(
        sum(p.freedom for p in parts),
        frozenset().union(*(p.types for p in parts)),
        None if None in actuated else sum(a for a in actuated if a is not None),
        None if None in at_base else sum(a for a in at_base if a is not None),
    )


def _leg_part(notation: str) -> _Part | None:
    """A leg's notation (``composition``'s: ``_P_RRR``, ``_R_R(RR)2R``, ``(RR|RP)``,
    ``{R4P2}``) read from the base: None when it cannot be read."""
    tokens = list(_TOKEN.finditer(notation))
    if sum(len(m.group(0)) for m in tokens) != len(notation):
        return None
    position = 0

    def sequence() -> _Part | None:
        nonlocal position
        parts: list[_Part] = []
        while position < len(tokens):
            m = tokens[position]
            if m.group(1) or m.group(2):
                parts.append(_letter(m.group(1) or m.group(2), bool(m.group(1))))
                position += 1
            elif m.group(6):
                counts = [(t, int(n)) for t, n in _COUNTED.findall(m.group(6))]
                freedom = sum(JOINT_FREEDOM[JointType(t)] * n for t, n in counts)
                parts.append(_Part(freedom, frozenset(t for t, _ in counts), None, None))
                position += 1
            elif m.group(3):
                position += 1
                branches = [sequence()]
                while position < len(tokens) and tokens[position].group(5):
                    position += 1
                    branches.append(sequence())
                if position == len(tokens) or not tokens[position].group(0).startswith(")"):
                    return None
                copies = tokens[position].group(4)
                position += 1
                if any(b is None for b in branches):
                    return None
                read = [b for b in branches if b is not None]
                if copies:
                    read = read * int(copies)
                parts.append(_parallel(read))
            else:
                break  # a closing bracket or a bar: the caller's
        return _series(parts) if parts else None

    part = sequence()
    return part if position == len(tokens) else None


def _composition_differences(
    req: Requirement, comp: Mapping[str, Any], actuators: int
) -> list[Difference]:
    """What a composition (``Composition.as_dict()``: the analysis' ``composition``)
    misses of the requirement, ``actuators`` the design's actuated axes."""
    out: list[Difference] = []
    architecture = comp.get("architecture")
    legs = list(comp.get("legs") or [])
    if architecture != req.architecture:
        out.append(
            Difference(
                "architecture",
                f"the design is {architecture}, not {req.architecture}",
                ARCHITECTURE_STEP,
            )
        )
    required_legs = req.leg_count
    if required_legs is not None and len(legs) != required_legs:
        out.append(
            Difference(
                "legs",
                f"the design has {len(legs)} legs, not {required_legs}",
                LEG_WEIGHT * abs(len(legs) - required_legs),
            )
        )
    notations = [str(leg.get("notation")) for leg in legs]
    if req.identical_legs and len(set(notations)) > 1:
        out.append(
            Difference(
                "identical_legs",
                f"the legs differ: {', '.join(dict.fromkeys(notations))}",
                IDENTICAL_STEP,
            )
        )
    parts = [_leg_part(n) for n in notations]
    if req.leg_joints is not None:
        low, high = req.leg_joints
        off = 0
        unread = 0
        for part in parts:
            if part is None:
                unread += 1
            else:
                off += max(0, low - part.freedom, part.freedom - high)
        if off:
            counts = ", ".join(str(p.freedom) for p in parts if p is not None)
            out.append(
                Difference(
                    "leg_joints",
                    f"legs of {counts} one-freedom joints, not {low} to {high}",
                    LEG_JOINT_WEIGHT * off,
                )
            )
        if unread:
            out.append(
                Difference(
                    "leg_joints",
                    f"{unread} leg notation(s) cannot be read",
                    LEG_JOINT_WEIGHT * unread,
                )
            )
    used = [str(t) for t in (comp.get("joints_by_type") or {})]
    refused = [t for t in used if not _allowed(t, req.joint_types)]
    if refused:
        out.append(
            Difference(
                "joint_types",
                f"the design has {', '.join(refused)} joints; the requirement allows "
                f"{', '.join(req.joint_types)}",
                JOINT_TYPE_STEP * len(refused),
            )
        )
    if req.actuators is not None and actuators != req.actuators:
        out.append(
            Difference(
                "actuators",
                f"the design has {actuators} actuators, not {req.actuators}",
                ACTUATOR_WEIGHT * abs(actuators - req.actuators),
            )
        )
    if req.actuator_placement == "base":
        on_legs = [p.actuated if p is not None else None for p in parts]
        at_base = [p.at_base if p is not None else None for p in parts]
        total = comp.get("actuated")
        unknown = None in on_legs or None in at_base
        if unknown or sum(a for a in at_base if a is not None) != total:
            out.append(
                Difference(
                    "actuator_placement",
                    "the actuators cannot be placed from the legs' notation"
                    if unknown
                    else "some actuator is not on a joint at the base",
                    PLACEMENT_STEP,
                )
            )
    return out


# --- designs and analyses --------------------------------------------------------------


@dataclass(frozen=True)
class Difference:
    """One way a design misses a requirement: the requirement's field, what is
    wrong, and the weight it adds to :func:`distance` (always positive)."""

    field: str
    message: str
    weight: float

    def __str__(self) -> str:
        return f"{self.field}: {self.message} (+{self.weight:g})"

    def as_dict(self) -> dict[str, Any]:
        return {"field": self.field, "message": self.message, "weight": self.weight}


def design_size(design: Design) -> float:
    """The largest distance (m) between two located points of ``design`` (axis points,
    S centres, E points) at its initial configuration; 0 with fewer than two."""
    points = design.points()  # (N, 3)
    if len(points) < 2:
        return 0.0
    gaps = points[:, None, :] - points[None, :, :]  # (N, N, 3)
    return float(np.sqrt(np.max(np.einsum("ijk,ijk->ij", gaps, gaps))))


def describes(requirement: Requirement, design: Design) -> list[Problem]:
    """The problems of ``design``'s composition against ``requirement``, before any
    analysis: architecture, legs, identical legs, joints per leg, joint types, the
    actuators' count and placement, and size (which needs the design's geometry).

    Each problem names the requirement's field; none when the composition fits.
    """
    comp = composition(design).as_dict()
    actuators = sum(len(joint.actuators) for joint in design.joints)
    problems = [
        Problem(d.field, d.message) for d in _composition_differences(requirement, comp, actuators)
    ]
    bounds = requirement.size
    if bounds is not None:
        if not design.has_geometry:
            problems.append(Problem("size", "the design has no geometry to measure"))
        else:
            size = design_size(design)
            slack = design.tolerance().length
            if bounds.min is not None and size < bounds.min - slack:
                problems.append(
                    Problem(
                        "size.min", f"the design is {size:.6g} m across, less than {bounds.min:g} m"
                    )
                )
            if bounds.max is not None and size > bounds.max + slack:
                problems.append(
                    Problem(
                        "size.max", f"the design is {size:.6g} m across, more than {bounds.max:g} m"
                    )
                )
    return problems


def differences(requirement: Requirement, analysis: Mapping[str, Any]) -> list[Difference]:
    """What the design of ``analysis`` (the mapping of :func:`catalog.analysis.analyze`)
    misses of ``requirement``, each with its weight; empty when it meets it.

    Read from the analysis: ``dof``, ``dom``, ``motion``, ``motion_qualifier``,
    ``idle``, ``actuation`` (``actuators``, ``holds_end_effector``) and the
    ``composition`` (architecture, legs, joint types). The size is not in the
    analysis: :func:`describes` checks it on the design.
    """
    req = requirement
    comp = analysis.get("composition") or {}
    actuation = analysis.get("actuation") or {}
    actuators = actuation.get("actuators")
    if actuators is None:
        actuators = comp.get("actuated", 0)
    out: list[Difference] = []
    dof = analysis.get("dof")
    dom = analysis.get("dom")
    if dof is None:
        out.append(
            Difference(
                "dof",
                "the design has no geometry: the numeric core has not analysed it",
                NO_GEOMETRY_DISTANCE,
            )
        )
    else:
        short = max(0, req.dof - dof)
        extra = 0 if req.parasitic_motion_allowed else max(0, dof - req.dof)
        if short or extra:
            out.append(Difference("dof", f"DOF {dof}, not {req.dof}", DOF_WEIGHT * (short + extra)))
        if dom is None:
            out.append(Difference("dom", "the design has no end-effector", NO_GEOMETRY_DISTANCE))
    if dof is not None and dom is not None:
        out.extend(_motion_differences(req, analysis, dof, dom))
        if actuation.get("holds_end_effector") is not True:
            out.append(
                Difference(
                    "actuators",
                    "holding the actuators still does not hold the end-effector",
                    ACTUATION_STEP,
                )
            )
    out.extend(_composition_differences(req, comp, int(actuators)))
    return out


def _motion_differences(
    req: Requirement, analysis: Mapping[str, Any], dof: int, dom: int
) -> list[Difference]:
    out: list[Difference] = []
    if dom != req.dom:
        out.append(Difference("dom", f"DOM {dom}, not {req.dom}", DOM_WEIGHT * abs(dom - req.dom)))
    motion = str(analysis.get("motion") or f"{dom}T0R")
    t, r = int(motion[0]), int(motion[2])
    if t != req.translations:
        out.append(
            Difference(
                "motion",
                f"{t} translations ({motion}), not {req.translations} ({req.motion})",
                TRANSLATION_WEIGHT * abs(t - req.translations),
            )
        )
    if r != req.rotations:
        out.append(
            Difference(
                "motion",
                f"{r} rotations ({motion}), not {req.rotations} ({req.motion})",
                ROTATION_WEIGHT * abs(r - req.rotations),
            )
        )
    found = analysis.get("motion_qualifier") or {}
    qualifier = found.get("type")
    if req.qualifier is not None and qualifier != req.qualifier:
        out.append(
            Difference(
                "qualifier",
                f"the motion is {qualifier or 'of no subgroup the core names'}, "
                f"not {req.qualifier}",
                QUALIFIER_STEP,
            )
        )
    if not req.parasitic_motion_allowed:
        idle = analysis.get("idle")
        idle = dof - dom if idle is None else int(idle)
        if idle > req.dof - req.dom:
            out.append(
                Difference(
                    "parasitic_motion_allowed",
                    f"{idle} idle motion(s), more than the {req.dof - req.dom} the DOF and "
                    "DOM leave",
                    PARASITIC_STEP,
                )
            )
        if dom > req.dom:
            out.append(
                Difference(
                    "parasitic_motion_allowed",
                    f"the end-effector moves in {dom - req.dom} direction(s) more than asked",
                    PARASITIC_STEP,
                )
            )
        if qualifier == "parasitic":
            out.append(
                Difference(
                    "parasitic_motion_allowed",
                    "the motion drifts out of its instantaneous type (parasitic)",
                    PARASITIC_STEP,
                )
            )
    locked = analysis.get("locked") or []
    if locked:
        out.append(
            Difference(
                "leg_joints",
                f"{len(locked)} joint(s) never move: {', '.join(map(str, locked[:6]))}",
                LOCKED_STEP,
            )
        )
    return out


def distance(requirement: Requirement, analysis: Mapping[str, Any]) -> float:
    """How far the design of ``analysis`` is from ``requirement``: the sum of the
    weights of its :func:`differences`, 0 exactly when it :func:`meets` it."""
    return float(sum(d.weight for d in differences(requirement, analysis)))


def meets(requirement: Requirement, analysis: Mapping[str, Any]) -> bool:
    """Whether the design of ``analysis`` meets ``requirement`` (no difference)."""
    return not differences(requirement, analysis)
