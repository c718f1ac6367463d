"""URDF in and out: robot descriptions as design documents, and designs as URDF.

**Reading.** A URDF (Unified Robot Description Format) file describes a robot
as a tree of links joined by joints, each joint placing its child link's frame
in its parent's (``<origin xyz rpy>``) and moving it about or along an axis
given in that frame (``<axis xyz>``). :func:`read_urdf` reads the XML with the
standard library's expat parser, refusing a document type declaration and
every entity declaration (so no entity is ever expanded and nothing outside
the text is fetched), within :class:`~catalog.limits.Limits` (the text's length,
the elements' nesting); meshes, inertias, materials and Gazebo elements are
not read. :func:`urdf_document` turns it into a ``manipcat/1`` document:

- ``revolute`` and ``continuous`` joints are ``R``, ``prismatic`` joints ``P``;
  ``fixed`` joints weld their links into one body; ``floating`` and ``planar``
  joints are refused, naming the joint;
- every axis is written in base coordinates (the root link's frame) at the
  configuration ``q``: the joint values given by name, the others at the
  URDF's zero (where each child frame is its joint's origin) or, asked for, at
  generic values (:func:`generic_value`; the zero is often a singular pose, a
  stretched arm with extra parallel axes). An axis is its direction, and for
  ``R`` the origin of the joint frame, which lies on it;
- links are named after the URDF link at the root of each welded body (ids are
  sanitised: white space and ``#`` become ``_``, and a name taken twice gets a
  ``_2`` suffix); the base is the URDF's root link;
- the end-effector is the body at the only leaf of the tree, or the body of the
  link ``end_effector`` names (a tree with several leaves and no choice is an
  error naming them); ``end_effector_point`` is that link's frame origin (for a
  leaf body, its last fixed link: the tool frame). Branches that lead neither to
  the end-effector nor into a closed loop are dropped unless ``keep_branches``
  (they are listed in the metadata);
- joints named by a ``<transmission>`` are actuated when the URDF has any, else
  every movable joint but the mimic joints;
- joint limits, URDF names and types, the folded links, mimic relations and the
  configuration go into ``metadata.urdf``.

A mimic joint (``<mimic joint multiplier offset>``) follows its leader: its
value at ``q`` is ``multiplier * q[leader] + offset``. The design format has no
coupling of joint values, so a mimic joint stays a joint of the design,
unactuated, with its relation in the metadata: the numeric core counts it as a
freedom of its own.

**Closed loops** are described beside the URDF as the Gepetto
example-parallel-robots do: a YAML loop file (:func:`read_loops`) with
``closed_loop: [[frame_a, frame_b], ...]`` (each frame a link's name, or a
joint's, meaning its child link), ``type: [6d | 3d, ...]`` (default ``6d``),
``name_mot: [joint, ...]`` (the actuated joints) and ``joint_name`` /
``joint_type`` (``SPHERICAL``, ``CARDAN`` or ``FIXED``: a URDF joint read as a
spherical joint at its origin, a universal joint about its frame's x then y
axes, or welded). A ``6d`` pair welds the two frames' bodies into one (the
frames must coincide at ``q``), a ``3d`` pair joins them by a spherical joint
at the frames' common origin. manipcat adds two optional keys, ``end_effector``
(a link) and ``constraints`` (declared constraints, the metric conditions the
geometry alone does not say). :func:`read_urdf_file` reads ``<stem>.yaml``
beside the URDF as its loop file when it has a ``closed_loop`` key.

**Writing.** :func:`design_to_urdf` writes a design with geometry as URDF:
a spanning tree of its links from the base (frames placed so that each joint's
axis is the z axis of its child frame, through the axis point for ``R``), ``R``
as ``revolute`` (with the limits recorded in the metadata of an imported
design, else ``continuous``), ``P`` as ``prismatic`` (the recorded limits, else
±1 m), a ``<transmission>`` for each actuated joint, and the end-effector point
as a fixed tool link; no inertia, visual or collision element. Each
joint that closes a loop is written as in the Gepetto convention: an ``R`` or
``P`` joint ends in a frame welded (``6d``) to a frame of its other link, a
spherical joint is a ``3d`` pair of frames at its centre (spherical joints are
taken as the loop-closing joints first); the loop file says so, with the
actuated joints and the end-effector. ``H`` joints, and ``U``, ``C``, ``E`` and
spherical joints inside the tree, have no URDF counterpart: they are refused
naming the joint, unless ``expand`` writes each as a chain of revolute and
prismatic joints through dummy links (``U``: two R; ``C``: R then P; ``S``: R
about x, y, z through its centre; ``E``: two P in the plane, then R about its
normal), whose import is that chain. Reading what was written gives the same
design up to names and metadata: the same topology and the same axes.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
import xml.parsers.expat
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Literal

import numpy as np
import yaml
from numpy.typing import NDArray

from catalog import geometry
from catalog.errors import ManipcatError, Problem
from catalog.io.safe_load import decode_text, input_error, load_yaml
from catalog.kinematics.lie import exp_twist, invert, pose_error
from catalog.limits import DEFAULT_LIMITS, Limits
from catalog.model import FORMAT, Design, Joint, JointType

__all__ = [
    "URDF_FILE_SUFFIXES",
    "URDF_SUFFIXES",
    "XACRO_SUFFIXES",
    "Closure",
    "LoopSpec",
    "Mimic",
    "Urdf",
    "UrdfExport",
    "UrdfExportError",
    "UrdfJoint",
    "UrdfOptions",
    "design_to_urdf",
    "generic_value",
    "parse_configuration",
    "parse_xml",
    "read_loops",
    "read_urdf",
    "read_urdf_file",
    "urdf_document",
    "urdf_files",
]

FloatArray = NDArray[np.float64]

#: suffixes of URDF files; ``.xacro`` files are macro sources, refused with a hint
URDF_SUFFIXES = (".urdf",)
XACRO_SUFFIXES = (".xacro",)
#: the suffixes of a file named that is read as URDF (a folder's are ``URDF_SUFFIXES``)
URDF_FILE_SUFFIXES = URDF_SUFFIXES + XACRO_SUFFIXES

#: URDF joint types read as design joints, and the one each becomes
_MOVABLE: dict[str, JointType] = {
    "revolute": JointType.R,
    "continuous": JointType.R,
    "prismatic": JointType.P,
}
_REFUSED = {
    "floating": "a floating joint (six freedoms) has no counterpart in a design",
    "planar": "a planar joint is not read (describe it as two prismatic and one revolute joint)",
}
_JOINT_TYPES = (*_MOVABLE, "fixed", *_REFUSED)

#: decimals the geometry is written with, so the same URDF gives the same bytes
_DECIMALS = 12
#: how close (relative to the robot's size, and in radians) the two frames of a
#: closure must be at the configuration read
_CLOSURE_TOL = 1e-6

#: where between its limits a generic joint value falls when the usual one is outside
_GOLDEN = 0.381966011250105

#: below this cosine of the pitch a rotation is read with roll 0 (:func:`_rpy`)
_GIMBAL = 1e-8

_EYE4 = np.eye(4)
_EYE4.flags.writeable = False


# --- XML ---------------------------------------------------------------------------------


@dataclass
class Element:
    """An XML element as read: its tag, attributes, children and line (from 1)."""

    tag: str
    attrs: dict[str, str]
    line: int
    children: list[Element] = field(default_factory=list)

    def find(self, tag: str) -> Element | None:
        return next((c for c in self.children if c.tag == tag), None)

    def findall(self, tag: str) -> list[Element]:
        return [c for c in self.children if c.tag == tag]

    def iter(self) -> Iterator[Element]:
        stack = [self]
        while stack:
            element = stack.pop()
            yield element
            stack.extend(reversed(element.children))


class _RefusedXmlError(Exception):
    """XML the reader does not take (a DTD, an entity, a depth past the limit)."""


def parse_xml(data: bytes | str, source: str, limits: Limits = DEFAULT_LIMITS) -> Element:
    """The root element of an XML text, read safely.

    ``data`` is UTF-8 (bytes, a leading byte order mark dropped) or text, at most
    ``limits.max_document_text`` characters, its elements nested at most
    ``limits.max_depth`` levels. A document type declaration, an entity
    declaration or reference to an external entity, and an encoding other than
    UTF-8 are refused. Character data is not kept (URDF says everything in
    attributes). Raises :class:`~catalog.errors.InputFormatError` at ``source``.
    """
    text = decode_text(data, source) if isinstance(data, bytes | bytearray) else data
    text = text.removeprefix("\ufeff")
    if len(text) > limits.max_document_text:
        raise input_error(
            source,
            f"the text is longer than the limit of {limits.max_document_text} characters",
        )
    parser = xml.parsers.expat.ParserCreate()
    parser.SetParamEntityParsing(xml.parsers.expat.XML_PARAM_ENTITY_PARSING_NEVER)
    stack: list[Element] = []
    roots: list[Element] = []

    def refuse(what: str) -> None:
        raise _RefusedXmlError(f"{what} (line {parser.CurrentLineNumber})")

    def doctype(*_: Any) -> None:
        refuse("a document type declaration (<!DOCTYPE ...>) is not accepted")

    def entity(*_: Any) -> None:
        refuse("an entity declaration is not accepted")

    def external(*_: Any) -> int:
        refuse("an external entity is not accepted")
        return 0  # pragma: no cover - refuse raises

    def declaration(_version: str | None, encoding: str | None, _standalone: int) -> None:
        if encoding is not None and encoding.strip().lower().replace("_", "-") not in (
            "utf-8",
            "utf8",
        ):
            refuse(f"the encoding {encoding!r} is declared: the text must be UTF-8")

    def start(tag: str, attrs: dict[str, str]) -> None:
        if len(stack) >= limits.max_depth:
            refuse(f"elements nested deeper than the limit of {limits.max_depth} levels")
        element = Element(tag, dict(attrs), parser.CurrentLineNumber)
        (stack[-1].children if stack else roots).append(element)
        stack.append(element)

    def end(_tag: str) -> None:
        stack.pop()

    parser.StartDoctypeDeclHandler = doctype
    parser.EntityDeclHandler = entity
    parser.UnparsedEntityDeclHandler = entity
    parser.NotationDeclHandler = entity
    parser.ExternalEntityRefHandler = external
    parser.XmlDeclHandler = declaration
    parser.StartElementHandler = start
    parser.EndElementHandler = end
    try:
        encoded = text.encode("utf-8")
    except UnicodeEncodeError as exc:  # a lone surrogate in text given as str
        message = f"not UTF-8 text: {exc.reason} at character {exc.start}"
        raise input_error(source, message) from None
    try:
        parser.Parse(encoded, True)
    except _RefusedXmlError as exc:
        raise input_error(source, f"not accepted XML: {exc}") from None
    except xml.parsers.expat.ExpatError as exc:
        message = xml.parsers.expat.errors.messages[exc.code] if exc.code else str(exc)
        raise input_error(
            source, f"not well-formed XML: {message} (line {exc.lineno} column {exc.offset + 1})"
        ) from None
    except RecursionError:  # pragma: no cover - the depth bound comes first
        raise input_error(source, "not accepted XML: nested too deep to read") from None
    if not roots:  # pragma: no cover - expat refuses a text without an element
        raise input_error(source, "not well-formed XML: no element")
    return roots[0]


# --- the URDF model --------------------------------------------------------------------


@dataclass(frozen=True)
class Mimic:
    """A mimic joint's relation: ``value = multiplier * value(joint) + offset``."""

    joint: str
    multiplier: float = 1.0
    offset: float = 0.0


@dataclass(frozen=True)
class UrdfJoint:
    """A URDF joint: ``origin`` (4x4) places the joint frame (the child link's frame
    at zero) in the parent link's frame; ``axis`` (3,) is a unit vector in the
    joint frame (x when not given); ``limit`` holds the ``<limit>`` numbers given
    (``lower``, ``upper`` in rad or m; ``effort``, ``velocity``)."""

    name: str
    type: str
    parent: str
    child: str
    origin: FloatArray
    axis: FloatArray
    limit: Mapping[str, float]
    mimic: Mimic | None
    line: int


@dataclass(frozen=True)
class Urdf:
    """A robot as its URDF describes it: links in the order given, joints, and the
    joints named by a ``<transmission>``."""

    name: str
    links: tuple[str, ...]
    joints: tuple[UrdfJoint, ...]
    transmissions: tuple[str, ...]
    source: str

    def joint(self, name: str) -> UrdfJoint:
        for j in self.joints:
            if j.name == name:
                return j
        raise KeyError(name)


def _numbers(
    owner: str, element: Element, attr: str, count: int, default: Sequence[float]
) -> list[float]:
    """``count`` finite numbers of an attribute (space-separated), ``default`` when absent."""
    raw = element.attrs.get(attr)
    if raw is None:
        return list(default)
    parts = raw.split()
    where = f"{owner}: <{element.tag} {attr}={raw!r}> (line {element.line})"
    if len(parts) != count:
        raise _UrdfError(f"{where}: expected {count} number{'s' if count > 1 else ''}")
    values: list[float] = []
    for part in parts:
        try:
            if "_" in part:  # Python reads 1_000; URDF readers do not
                raise ValueError(part)
            value = float(part)
        except ValueError:
            hint = " (a xacro expression: expand the xacro first)" if "$" in part else ""
            raise _UrdfError(f"{where}: {part!r} is not a number{hint}") from None
        if not math.isfinite(value):
            raise _UrdfError(f"{where}: {part!r} is not a finite number")
        values.append(value)
    return values


class _UrdfError(Exception):
    """A URDF problem, said without the source (added by :func:`read_urdf`)."""


def _rotation(rpy: Sequence[float]) -> FloatArray:
    """URDF's fixed-axis roll, pitch, yaw: ``Rz(yaw) Ry(pitch) Rx(roll)``, (3, 3)."""
    roll, pitch, yaw = rpy
    twists = np.array([[0, 0, 1, 0, 0, 0], [0, 1, 0, 0, 0, 0], [1, 0, 0, 0, 0, 0]], dtype=float)
    T = exp_twist(twists, np.array([yaw, pitch, roll]))
    rotation: FloatArray = T[0, :3, :3] @ T[1, :3, :3] @ T[2, :3, :3]
    return rotation


def _rpy(R: FloatArray) -> tuple[float, float, float]:
    """Roll, pitch, yaw of a rotation (the inverse of :func:`_rotation`). Within
    1e-8 of pitch ±π/2 the roll is taken 0 (the rotation is then off by at most
    about 1e-8 rad; the writer's own frames keep the pitch at 0)."""
    c = math.hypot(R[0, 0], R[1, 0])
    pitch = math.atan2(-R[2, 0], c)
    if c < _GIMBAL:
        return 0.0, pitch, math.atan2(-R[0, 1], R[1, 1])
    return math.atan2(R[2, 1], R[2, 2]), pitch, math.atan2(R[1, 0], R[0, 0])


def _pose(owner: str, element: Element | None) -> FloatArray:
    T = np.eye(4)
    if element is None:
        return T
    xyz = _numbers(owner, element, "xyz", 3, (0.0, 0.0, 0.0))
    rpy = _numbers(owner, element, "rpy", 3, (0.0, 0.0, 0.0))
    T[:3, :3] = _rotation(rpy)
    T[:3, 3] = xyz
    return T


def _name(element: Element, what: str) -> str:
    name = element.attrs.get("name")
    if name is None or not name.strip():
        raise _UrdfError(f"a <{what}> without a name (line {element.line})")
    return name


def _link_ref(owner: str, joint: Element, tag: str) -> str:
    ref = joint.find(tag)
    if ref is None or not ref.attrs.get("link"):
        raise _UrdfError(f"{owner} (line {joint.line}): no <{tag} link=...>")
    return ref.attrs["link"]


def _read_joint(element: Element) -> UrdfJoint:
    name = _name(element, "joint")
    owner = f"joint {name!r}"
    kind = element.attrs.get("type")
    if kind not in _JOINT_TYPES:
        raise _UrdfError(
            f"{owner} (line {element.line}): the type {kind!r} is not a URDF joint type "
            f"(expected one of {', '.join(_JOINT_TYPES)})"
        )
    if kind in _REFUSED:
        raise _UrdfError(f"{owner} (line {element.line}) is {kind}: {_REFUSED[kind]}")
    parent = _link_ref(owner, element, "parent")
    child = _link_ref(owner, element, "child")
    origin = _pose(owner, element.find("origin"))
    axis_element = element.find("axis")
    axis = np.array(
        _numbers(owner, axis_element, "xyz", 3, (1.0, 0.0, 0.0))
        if axis_element is not None
        else (1.0, 0.0, 0.0)
    )
    if kind in _MOVABLE:
        norm = float(np.linalg.norm(axis))
        if not norm > 1e-12:
            raise _UrdfError(f"{owner} (line {element.line}): <axis xyz> is the zero vector")
        axis = axis / norm
    limit: dict[str, float] = {}
    limit_element = element.find("limit")
    if limit_element is not None:
        for key in ("lower", "upper", "effort", "velocity"):
            if key in limit_element.attrs:
                limit[key] = _numbers(owner, limit_element, key, 1, (0.0,))[0]
    mimic: Mimic | None = None
    mimic_element = element.find("mimic")
    if mimic_element is not None and kind in _MOVABLE:
        leader = mimic_element.attrs.get("joint")
        if not leader:
            raise _UrdfError(f"{owner}: <mimic> (line {mimic_element.line}) names no joint")
        mimic = Mimic(
            leader,
            _numbers(owner, mimic_element, "multiplier", 1, (1.0,))[0],
            _numbers(owner, mimic_element, "offset", 1, (0.0,))[0],
        )
    return UrdfJoint(name, kind, parent, child, origin, axis, limit, mimic, element.line)


def read_urdf(data: bytes | str, *, source: str = "body", limits: Limits = DEFAULT_LIMITS) -> Urdf:
    """The robot of a URDF text (:func:`parse_xml`, then the URDF's structure).

    Raises :class:`~catalog.errors.InputFormatError` at ``source``, the message
    naming the element and its line: XML that is not well formed or not accepted,
    a root element other than ``<robot>``, a xacro file, a link or joint without a
    name or given twice, a joint type URDF does not have, a floating or planar
    joint, a number that is not one, a joint naming a link that is not declared,
    a link that is the child of two joints, and a joint graph that is not one tree.
    """
    root = parse_xml(data, source, limits)
    try:
        return _read_robot(root, source)
    except _UrdfError as exc:
        raise input_error(source, str(exc)) from None


def _read_robot(root: Element, source: str) -> Urdf:
    for element in root.iter():
        if element.tag.startswith("xacro:"):
            raise _UrdfError(
                f"a xacro file: <{element.tag}> (line {element.line}) is a xacro macro; "
                "expand it into plain URDF with xacro first"
            )
    if root.tag != "robot":
        raise _UrdfError(f"the root element is <{root.tag}>, not <robot>: not a URDF")
    links: dict[str, int] = {}
    for element in root.findall("link"):
        name = _name(element, "link")
        if name in links:
            raise _UrdfError(
                f"link {name!r} is declared twice (lines {links[name]} and {element.line})"
            )
        links[name] = element.line
    joints: list[UrdfJoint] = []
    seen: dict[str, int] = {}
    parent_of: dict[str, str] = {}
    for element in root.findall("joint"):
        joint = _read_joint(element)
        if joint.name in seen:
            raise _UrdfError(
                f"joint {joint.name!r} is declared twice (lines {seen[joint.name]} and "
                f"{joint.line})"
            )
        seen[joint.name] = joint.line
        for end in (joint.parent, joint.child):
            if end not in links:
                raise _UrdfError(
                    f"joint {joint.name!r} (line {joint.line}) names the link {end!r}, "
                    "which is not declared"
                )
        if joint.parent == joint.child:
            raise _UrdfError(
                f"joint {joint.name!r} (line {joint.line}) couples the link {joint.child!r} "
                "to itself"
            )
        if joint.child in parent_of:
            raise _UrdfError(
                f"link {joint.child!r} is the child of two joints, {parent_of[joint.child]!r} "
                f"and {joint.name!r}: a URDF is a tree (describe a closed loop in a loop "
                "file beside it)"
            )
        parent_of[joint.child] = joint.name
        joints.append(joint)
    if not links:
        raise _UrdfError("the robot has no <link>")
    roots = [name for name in links if name not in parent_of]
    if len(roots) != 1:
        if not roots:
            raise _UrdfError("every link is a joint's child: the joints form a cycle")
        raise _UrdfError(
            f"the links form {len(roots)} trees (roots {', '.join(repr(r) for r in roots[:10])}"
            f"{', ...' if len(roots) > 10 else ''}): a URDF is one tree"
        )
    by_name = {j.name: j for j in joints}
    for joint in joints:
        if joint.mimic is not None:
            leader = by_name.get(joint.mimic.joint)
            if leader is None or leader.type not in _MOVABLE:
                raise _UrdfError(
                    f"joint {joint.name!r} (line {joint.line}) mimics {joint.mimic.joint!r}, "
                    "which is not a movable joint of the robot"
                )
    transmissions: list[str] = []
    for element in root.findall("transmission"):
        for ref in element.findall("joint"):
            name = ref.attrs.get("name", "")
            if name in by_name and name not in transmissions:
                transmissions.append(name)
    robot = Urdf(
        root.attrs.get("name") or Path(source).stem or "robot",
        tuple(links),
        tuple(joints),
        tuple(transmissions),
        source,
    )
    _tree_order(robot)  # every link reachable from the root, or an error
    return robot


def _tree_order(robot: Urdf) -> list[str]:
    """The links from the root, parents before children (breadth first, in the order
    the joints are given)."""
    children: dict[str, list[UrdfJoint]] = {}
    for joint in robot.joints:
        children.setdefault(joint.parent, []).append(joint)
    child_links = {j.child for j in robot.joints}
    root = next(name for name in robot.links if name not in child_links)
    order = [root]
    for link in order:
        order.extend(j.child for j in children.get(link, ()))
    if len(order) != len(robot.links):
        cut = sorted(set(robot.links) - set(order))
        raise _UrdfError(
            f"the links {', '.join(repr(c) for c in cut[:10])} are not reachable from the "
            f"root {root!r}: the joints among them form a cycle"
        )
    return order


# --- loop files ------------------------------------------------------------------------

ClosureKind = Literal["6d", "3d"]
JointOverride = Literal["SPHERICAL", "CARDAN", "FIXED"]
_LOOP_KEYS = (
    "closed_loop",
    "type",
    "name_mot",
    "joint_name",
    "joint_type",
    "end_effector",
    "constraints",
)


@dataclass(frozen=True)
class Closure:
    """Two frames (link or joint names) that a closed loop holds together: ``6d``
    welds them, ``3d`` holds their origins together (a spherical joint)."""

    a: str
    b: str
    kind: ClosureKind = "6d"


@dataclass(frozen=True)
class LoopSpec:
    """What a loop file says beside a URDF (:func:`read_loops`)."""

    closures: tuple[Closure, ...] = ()
    actuated: tuple[str, ...] | None = None
    overrides: Mapping[str, JointOverride] = field(default_factory=dict)
    end_effector: str | None = None
    constraints: tuple[Mapping[str, Any], ...] = ()


def _string_list(data: Mapping[str, Any], key: str, source: str) -> list[str]:
    value = data.get(key)
    if value is None:
        return []
    if not isinstance(value, list) or not all(isinstance(v, str) and v for v in value):
        raise input_error(source, f"{key}: expected a list of names")
    return list(value)


def read_loops(data: Any, *, source: str = "loops") -> LoopSpec:
    """A loop file's content (YAML text or bytes, or the data already read).

    Keys (all optional but ``closed_loop``): ``closed_loop`` (a list of frame
    pairs), ``type`` (``6d`` or ``3d`` per pair, any case; ``6d`` when absent),
    ``name_mot`` (the actuated joints), ``joint_name`` and ``joint_type`` (equal
    lists: ``SPHERICAL``, ``CARDAN`` or ``FIXED`` per joint), and manipcat's
    ``end_effector`` (a link) and ``constraints`` (declared constraints as in a
    design document, axes named by URDF joint). Raises :class:`~catalog.errors.InputFormatError`
    at ``source`` naming the key.
    """
    if isinstance(data, str | bytes | bytearray):
        data = load_yaml(data if isinstance(data, str) else bytes(data), source=source)
    if not isinstance(data, Mapping):
        raise input_error(source, "a loop file is a mapping with a 'closed_loop' list")
    unknown = sorted(str(k) for k in data if k not in _LOOP_KEYS)
    if unknown:
        raise input_error(
            source,
            f"unknown key{'s' if len(unknown) > 1 else ''} {', '.join(unknown)} "
            f"(a loop file has {', '.join(_LOOP_KEYS)})",
        )
    pairs = data.get("closed_loop") or []
    if not isinstance(pairs, list):
        raise input_error(source, "closed_loop: expected a list of [frame, frame] pairs")
    kinds = data.get("type")
    if kinds is None:
        kinds = ["6d"] * len(pairs)
    if not isinstance(kinds, list) or len(kinds) != len(pairs):
        raise input_error(source, "type: expected one of 6d, 3d for each pair of closed_loop")
    closures: list[Closure] = []
    for i, (pair, kind) in enumerate(zip(pairs, kinds, strict=True)):
        if (
            not isinstance(pair, list)
            or len(pair) != 2
            or not all(isinstance(f, str) and f for f in pair)
        ):
            raise input_error(source, f"closed_loop[{i}]: expected a pair of frame names")
        if not isinstance(kind, str) or kind.lower() not in ("6d", "3d"):
            raise input_error(source, f"type[{i}]: expected 6d or 3d, got {kind!r}")
        closures.append(Closure(pair[0], pair[1], "6d" if kind.lower() == "6d" else "3d"))
    names = _string_list(data, "joint_name", source)
    types = data.get("joint_type") or []
    if not isinstance(types, list) or len(types) != len(names):
        raise input_error(source, "joint_type: expected one type for each name of joint_name")
    overrides: dict[str, JointOverride] = {}
    for name, kind in zip(names, types, strict=True):
        if kind not in ("SPHERICAL", "CARDAN", "FIXED"):
            raise input_error(
                source, f"joint_type: {kind!r} for {name!r} is not SPHERICAL, CARDAN or FIXED"
            )
        overrides[name] = kind
    actuated = _string_list(data, "name_mot", source) if "name_mot" in data else None
    end_effector = data.get("end_effector")
    if end_effector is not None and (not isinstance(end_effector, str) or not end_effector):
        raise input_error(source, "end_effector: expected a link's name")
    constraints = data.get("constraints") or []
    if not isinstance(constraints, list) or not all(isinstance(c, Mapping) for c in constraints):
        raise input_error(source, "constraints: expected a list of declared constraints")
    return LoopSpec(
        tuple(closures),
        None if actuated is None else tuple(actuated),
        overrides,
        end_effector,
        tuple(constraints),
    )


# --- URDF -> document ------------------------------------------------------------------


@dataclass(frozen=True)
class UrdfOptions:
    """How a URDF becomes a design (:func:`urdf_document`): ``end_effector`` (a link's
    name), ``configuration`` (joint values by URDF name, rad or m; zero when not
    given, or with ``generic`` a generic value: :func:`generic_value`),
    ``keep_branches`` (keep the branches that lead neither to the end-effector nor
    into a loop), ``actuated`` (the actuated joints, overriding the transmissions
    and the loop file), ``snap`` (metres: a joint origin's offset components
    shorter than this are read as zero, for files exported from CAD whose axes
    meet a fraction of a millimetre apart; 0 reads the file as written)."""

    end_effector: str | None = None
    configuration: Mapping[str, float] = field(default_factory=dict)
    generic: bool = False
    keep_branches: bool = False
    actuated: tuple[str, ...] | None = None
    snap: float = 0.0


def parse_configuration(text: str) -> tuple[dict[str, float], bool]:
    """``"j2=0.5, j3=-1.2"`` as ``({"j2": 0.5, "j3": -1.2}, False)`` (the CLI's and
    the API's ``configuration``); an entry ``generic`` asks for generic values of
    the joints not given (:class:`UrdfOptions`). Raises
    :class:`~catalog.errors.InputFormatError` naming an entry that is neither
    ``generic`` nor ``name=number``."""
    values: dict[str, float] = {}
    generic = False
    for entry in text.split(","):
        if not entry.strip():
            continue
        if entry.strip() == "generic":
            generic = True
            continue
        name, sep, number = entry.partition("=")
        try:
            value = float(number) if sep and name.strip() else math.nan
        except ValueError:
            value = math.nan
        if not math.isfinite(value):
            raise input_error(
                "configuration",
                f"{entry.strip()!r} is neither 'generic' nor JOINT=VALUE (a finite number)",
            )
        values[name.strip()] = value
    return values, generic


class _Bodies:
    """Union-find of URDF links into rigid bodies."""

    def __init__(self, links: Iterable[str]) -> None:
        self.parent = {link: link for link in links}

    def find(self, link: str) -> str:
        root = link
        while self.parent[root] != root:
            root = self.parent[root]
        while self.parent[link] != root:
            self.parent[link], link = root, self.parent[link]
        return root

    def union(self, a: str, b: str) -> None:
        ra, rb = self.find(a), self.find(b)
        if ra != rb:
            self.parent[rb] = ra


class _Ids:
    """Sanitised, unique ids (links and joints share one name space)."""

    def __init__(self) -> None:
        self.used: set[str] = set()

    def take(self, name: str) -> str:
        base = "".join("_" if c.isspace() or c == "#" else c for c in name)[:190] or "_"
        ident, k = base, 1
        while ident in self.used:
            k += 1
            ident = f"{base}_{k}"
        self.used.add(ident)
        return ident


def generic_value(index: int, joint: UrdfJoint) -> float:
    """The generic value of the ``index``-th movable joint (from 1, in the URDF's
    order): :func:`catalog.io.serroblib.generic_joint_value` (an angle in [0.2, 1.3)
    rad, a length in [0.1, 0.5) m) when it lies within the joint's limits, else
    the point 0.382 of the way from the lower limit to the upper."""
    from catalog.io.serroblib import generic_joint_value

    kind = "P" if _MOVABLE[joint.type] is JointType.P else "R"
    value = generic_joint_value(index, kind)
    lower, upper = joint.limit.get("lower"), joint.limit.get("upper")
    if (
        joint.type != "continuous"
        and lower is not None
        and upper is not None
        and lower < upper
        and not lower <= value <= upper
    ):
        value = lower + _GOLDEN * (upper - lower)
    return value


def _values(
    robot: Urdf, configuration: Mapping[str, float], generic: bool, source: str
) -> dict[str, float]:
    """Each movable joint's value at ``configuration`` (the others 0, or generic with
    ``generic``; mimic joints from their leaders)."""
    by_name = {j.name: j for j in robot.joints}
    for name in configuration:
        joint = by_name.get(name)
        if joint is None:
            raise input_error(source, f"configuration: the robot has no joint {name!r}")
        if joint.type not in _MOVABLE:
            raise input_error(source, f"configuration: joint {name!r} is {joint.type}")
        if joint.mimic is not None:
            raise input_error(
                source,
                f"configuration: joint {name!r} mimics {joint.mimic.joint!r} (give its leader)",
            )
    values: dict[str, float] = {}
    index = {
        j.name: k for k, j in enumerate((j for j in robot.joints if j.type in _MOVABLE), start=1)
    }
    for joint in robot.joints:
        if joint.type not in _MOVABLE or joint.name in values:
            continue
        # follow the mimic relations to a joint of known value, then back
        chain: list[UrdfJoint] = []
        on_chain: set[str] = set()
        current = joint
        while current.mimic is not None and current.name not in values:
            if current.name in on_chain:
                names = ", ".join(repr(j.name) for j in chain)
                raise input_error(source, f"the mimic joints {names} form a cycle")
            chain.append(current)
            on_chain.add(current.name)
            current = by_name[current.mimic.joint]
        if current.name not in values:
            default = generic_value(index[current.name], current) if generic else 0.0
            values[current.name] = float(configuration.get(current.name, default))
        for follower in reversed(chain):
            assert follower.mimic is not None
            leader_value = values[follower.mimic.joint]
            values[follower.name] = follower.mimic.multiplier * leader_value + follower.mimic.offset
    return values


def _frames(robot: Urdf, values: Mapping[str, float]) -> dict[str, FloatArray]:
    """Each link's frame (4x4) in the root link's frame at the joint ``values``."""
    order = _tree_order(robot)
    into = {j.child: j for j in robot.joints}
    frames: dict[str, FloatArray] = {order[0]: np.eye(4)}
    for link in order[1:]:
        joint = into[link]
        T = frames[joint.parent] @ joint.origin
        q = values.get(joint.name, 0.0)
        if q:
            twist = np.zeros(6)
            if _MOVABLE.get(joint.type) is JointType.P:
                twist[3:] = joint.axis
            else:
                twist[:3] = joint.axis
            T = T @ exp_twist(twist, q)
        frames[link] = T
    return frames


def _rounded(v: Iterable[float]) -> list[float]:
    return [round(float(c), _DECIMALS) + 0.0 for c in v]


def _direction(v: FloatArray) -> list[float]:
    return _rounded(geometry.unit(v))


@dataclass
class _Piece:
    """A design joint in the making, between two bodies (URDF link names of roots)."""

    ident: str
    urdf: str  # the URDF joint or closure it comes from
    type: JointType
    bodies: tuple[str, str]
    geometry: dict[str, Any]
    info: dict[str, Any]
    mimic: bool = False
    closure: bool = False  # the spherical joint of a 3d closure (never actuated)


def urdf_document(
    robot: Urdf,
    *,
    options: UrdfOptions | None = None,
    loops: LoopSpec | None = None,
    source: str | None = None,
) -> dict[str, Any]:
    """The ``manipcat/1`` document of a robot (the module's docstring says how).

    Raises :class:`~catalog.errors.InputFormatError` at ``source`` (default: the
    robot's) for what the robot cannot become: no movable joint, an end-effector
    link that is not one or is on the base, several leaves and no end-effector
    chosen, a configuration naming no joint, a loop frame that is not a link or
    joint, the two frames of a closure apart at the configuration, a loop file's
    joint that is not a movable joint.
    """
    opts = options or UrdfOptions()
    spec = loops or LoopSpec()
    where = source or robot.source
    try:
        return _document(robot, opts, spec, where)
    except _UrdfError as exc:
        raise input_error(where, str(exc)) from None


def _frame_link(robot: Urdf, name: str, what: str) -> str:
    if name in robot.links:
        return name
    for joint in robot.joints:
        if joint.name == name:
            return joint.child
    raise _UrdfError(f"{what}: {name!r} is neither a link nor a joint of the robot")


def snapped(robot: Urdf, length: float) -> Urdf:
    """``robot`` with every joint origin's offset component shorter than ``length``
    (metres) set to zero (:class:`UrdfOptions` ``snap``); the snapped joints are
    listed in the design's metadata."""
    if length < 0 or not math.isfinite(length):
        raise _UrdfError(f"snap must be a length of 0 m or more, not {length!r}")
    if length == 0:
        return robot
    joints = []
    for joint in robot.joints:
        offset = joint.origin[:3, 3]
        small = (offset != 0.0) & (np.abs(offset) < length)
        if small.any():
            origin = joint.origin.copy()
            origin[:3, 3][small] = 0.0
            joint = replace(joint, origin=origin)
        joints.append(joint)
    return replace(robot, joints=tuple(joints))


def _document(robot: Urdf, opts: UrdfOptions, spec: LoopSpec, source: str) -> dict[str, Any]:
    original = robot
    robot = snapped(robot, opts.snap)
    by_name = {j.name: j for j in robot.joints}
    for name in spec.overrides:
        if name not in by_name or by_name[name].type not in _MOVABLE:
            raise _UrdfError(f"loop file: joint_name: {name!r} is not a movable joint")
    values = _values(robot, opts.configuration, opts.generic, source)
    frames = _frames(robot, values)
    order = _tree_order(robot)
    into = {j.child: j for j in robot.joints}
    depth = {order[0]: 0}
    for link in order[1:]:
        depth[link] = depth[into[link].parent] + 1
    size = max(1.0, max((float(np.linalg.norm(T[:3, 3])) for T in frames.values()), default=0.0))

    bodies = _Bodies(robot.links)
    for joint in robot.joints:
        if joint.type == "fixed" or spec.overrides.get(joint.name) == "FIXED":
            bodies.union(joint.parent, joint.child)
    pieces: list[_Piece] = []
    spherical: list[_Piece] = []  # of the 3d closures, after the URDF's joints
    closure_frames: set[str] = set()
    for k, closure in enumerate(spec.closures):
        a = _frame_link(robot, closure.a, f"loop file: closed_loop[{k}]")
        b = _frame_link(robot, closure.b, f"loop file: closed_loop[{k}]")
        closure_frames.update((a, b))
        Ta, Tb = frames[a], frames[b]
        gap = float(np.linalg.norm(Ta[:3, 3] - Tb[:3, 3]))
        if gap > _CLOSURE_TOL * size:
            raise _UrdfError(
                f"loop file: closed_loop[{k}]: the frames {closure.a!r} and {closure.b!r} are "
                f"{gap:.6g} m apart at the configuration read: the loop must close there "
                "(give a configuration that closes it)"
            )
        if closure.kind == "6d":
            turn = float(np.linalg.norm(_rotation_vector(Ta[:3, :3].T @ Tb[:3, :3])))
            if turn > _CLOSURE_TOL:
                raise _UrdfError(
                    f"loop file: closed_loop[{k}]: the frames {closure.a!r} and {closure.b!r} "
                    f"are turned {turn:.6g} rad from each other at the configuration read: "
                    "a 6d closure welds them (use 3d for a spherical joint)"
                )
            bodies.union(a, b)
        else:
            centre = _rounded(0.5 * (Ta[:3, 3] + Tb[:3, 3]))
            spherical.append(
                _Piece(
                    closure.a,
                    closure.a,
                    JointType.S,
                    (a, b),
                    {"centre": centre},
                    {"closure": [closure.a, closure.b], "type": "3d"},
                    closure=True,
                )
            )
    for joint in robot.joints:
        if joint.type not in _MOVABLE or spec.overrides.get(joint.name) == "FIXED":
            continue
        T = frames[joint.child]
        info: dict[str, Any] = {"name": joint.name, "type": joint.type, **dict(joint.limit)}
        override = spec.overrides.get(joint.name)
        if override == "SPHERICAL":
            T0 = frames[joint.parent] @ joint.origin
            kind = JointType.S
            geo: dict[str, Any] = {"centre": _rounded(T0[:3, 3])}
            info["read_as"] = "SPHERICAL"
        elif override == "CARDAN":
            T0 = frames[joint.parent] @ joint.origin
            point = _rounded(T0[:3, 3])
            kind = JointType.U
            geo = {
                "axes": [
                    {"direction": _direction(T0[:3, 0]), "point": point},
                    {"direction": _direction(T0[:3, 1]), "point": point},
                ]
            }
            info["read_as"] = "CARDAN"
        else:
            kind = _MOVABLE[joint.type]
            axis: dict[str, Any] = {"direction": _direction(T[:3, :3] @ joint.axis)}
            if kind is JointType.R:
                axis["point"] = _rounded(T[:3, 3])
            geo = {"axis": axis}
        if joint.mimic is not None:
            info["mimic"] = {
                "joint": joint.mimic.joint,
                "multiplier": joint.mimic.multiplier,
                "offset": joint.mimic.offset,
            }
        pieces.append(
            _Piece(
                joint.name,
                joint.name,
                kind,
                (joint.parent, joint.child),
                geo,
                info,
                mimic=joint.mimic is not None,
            )
        )
    pieces.extend(spherical)
    if not pieces:
        raise _UrdfError("the robot has no movable joint: a design needs one")

    # bodies, in the order of their links in the URDF, named after their root-most
    # link that no closure names
    members: dict[str, list[str]] = {}
    for link in robot.links:
        members.setdefault(bodies.find(link), []).append(link)

    position = {link: k for k, link in enumerate(robot.links)}

    def rank(link: str) -> tuple[bool, int, int]:
        return (link in closure_frames, depth[link], position[link])

    head = {root: min(links, key=rank) for root, links in members.items()}
    base = bodies.find(order[0])
    incident: dict[str, list[int]] = {root: [] for root in members}
    for i, piece in enumerate(pieces):
        a, b = (bodies.find(x) for x in piece.bodies)
        if a == b:
            raise _UrdfError(
                f"joint {piece.urdf!r} couples two links of one rigid body "
                f"({piece.bodies[0]!r} and {piece.bodies[1]!r}, welded by fixed joints or a "
                "6d closure)"
            )
        piece.bodies = (a, b)
        incident[a].append(i)
        incident[b].append(i)

    # actuation
    if opts.actuated is not None:
        actuated: set[str] | None = set(opts.actuated)
        what = "actuated"
    elif spec.actuated is not None:
        actuated, what = set(spec.actuated), "loop file: name_mot"
    elif robot.transmissions:
        actuated, what = set(robot.transmissions), "transmissions"
    else:
        actuated, what = None, ""
    movable = {j.name for j in robot.joints if j.type in _MOVABLE}
    if actuated is not None and what != "transmissions":
        unknown = sorted(actuated - movable)
        if unknown:
            raise _UrdfError(
                f"{what}: {', '.join(repr(u) for u in unknown)} "
                f"{'is not a movable joint' if len(unknown) == 1 else 'are not movable joints'}"
            )

    # the end-effector
    chosen = opts.end_effector or spec.end_effector
    ee: str | None
    ee_link: str | None
    if chosen is not None:
        if chosen not in robot.links:
            listed = ", ".join(robot.links[:20]) + (", ..." if len(robot.links) > 20 else "")
            raise _UrdfError(f"end-effector: the robot has no link {chosen!r} (links: {listed})")
        ee, ee_link = bodies.find(chosen), chosen
        if ee == base:
            raise _UrdfError(f"end-effector: the link {chosen!r} is fixed to the base {order[0]!r}")
    else:
        leaves = [root for root in members if root != base and len(incident[root]) == 1]
        if len(leaves) > 1:
            names = ", ".join(head[leaf] for leaf in leaves[:20])
            raise _UrdfError(
                f"the tree has {len(leaves)} leaves ({names}{', ...' if len(leaves) > 20 else ''}"
                "): choose the end-effector link (--end-effector LINK)"
            )
        ee = leaves[0] if leaves else None
        ee_link = None
        if ee is not None:
            parents = {j.parent for j in robot.joints}
            tips = [link for link in members[ee] if link not in parents]
            ee_link = tips[0] if len(tips) == 1 else head[ee]

    # branches that lead nowhere
    dropped_pieces: list[int] = []
    dropped_bodies: list[str] = []
    if not opts.keep_branches:
        alive = set(range(len(pieces)))
        degree = {root: len(incident[root]) for root in members}
        queue = [root for root in members if degree[root] <= 1 and root not in (base, ee)]
        while queue:
            root = queue.pop()
            if root in dropped_bodies:
                continue
            dropped_bodies.append(root)
            for i in incident[root]:
                if i in alive:
                    alive.discard(i)
                    dropped_pieces.append(i)
                    other = next(x for x in pieces[i].bodies if x != root)
                    degree[other] -= 1
                    if degree[other] <= 1 and other not in (base, ee):
                        queue.append(other)
        kept = [p for i, p in enumerate(pieces) if i in alive]
    else:
        kept = pieces
    kept_bodies = [root for root in members if root not in dropped_bodies]
    if not kept:
        raise _UrdfError("no movable joint is left between the base and the end-effector")

    # ids and the document
    ids = _Ids()
    link_id = {root: ids.take(head[root]) for root in kept_bodies}
    joints: list[dict[str, Any]] = []
    joint_info: dict[str, Any] = {}
    for piece in kept:
        ident = ids.take(piece.ident)
        if piece.closure:
            on = False
        else:
            on = piece.urdf in actuated if actuated is not None else not piece.mimic
        joints.append(
            {
                "id": ident,
                "type": piece.type.value,
                "links": [link_id[piece.bodies[0]], link_id[piece.bodies[1]]],
                "actuated": on,
                **piece.geometry,
            }
        )
        joint_info[ident] = piece.info
    renamed = {piece.urdf: j["id"] for piece, j in zip(kept, joints, strict=True)}
    constraints = [_renamed(c, renamed) for c in spec.constraints]
    folded = {
        link_id[root]: members[root]
        for root in kept_bodies
        if len(members[root]) > 1 or link_id[root] != head[root]
    }
    about: dict[str, Any] = {"robot": robot.name, "joints": joint_info}
    if folded:
        about["links"] = folded
    moved = {name: v for name, v in values.items() if v}
    if moved:
        about["configuration"] = moved
    if ee_link is not None:
        about["end_effector_link"] = ee_link
    if spec.closures:
        about["closures"] = [{"frames": [c.a, c.b], "type": c.kind} for c in spec.closures]
    if opts.snap:
        about["snap"] = {
            "length": opts.snap,
            "joints": [
                j.name
                for j, o in zip(robot.joints, original.joints, strict=True)
                if j.origin is not o.origin
            ],
        }
    if dropped_pieces:
        about["dropped"] = {
            "joints": [pieces[i].urdf for i in sorted(dropped_pieces)],
            "links": [link for link in robot.links if bodies.find(link) in dropped_bodies],
        }
    document: dict[str, Any] = {
        "format": FORMAT,
        "name": robot.name,
        "description": f"Read from the URDF of the robot {robot.name!r}",
        "base": link_id[base],
        "links": [link_id[root] for root in kept_bodies],
        "joints": joints,
        "metadata": {"urdf": about},
    }
    if ee is not None:
        document["end_effector"] = link_id[ee]
    if ee_link is not None:
        document["end_effector_point"] = _rounded(frames[ee_link][:3, 3])
    if constraints:
        document["constraints"] = constraints
    return document


def _renamed(constraint: Mapping[str, Any], ids: Mapping[str, str]) -> dict[str, Any]:
    """A declared constraint of a loop file with its axes named by design ids (an
    axis ``J`` or ``J#k`` of the URDF joint ``J``; other names are left for the
    design's validation to report)."""

    def axis(name: Any) -> Any:
        if not isinstance(name, str):
            return name
        joint, sep, k = name.partition("#")
        return f"{ids.get(joint, joint)}{sep}{k}"

    out = dict(constraint)
    if isinstance(out.get("axes"), list):
        out["axes"] = [axis(a) for a in out["axes"]]
    if isinstance(out.get("equal"), list):
        out["equal"] = [
            {k: [axis(a) for a in v] if isinstance(v, list) else v for k, v in q.items()}
            if isinstance(q, Mapping)
            else q
            for q in out["equal"]
        ]
    return out


def _rotation_vector(R: FloatArray) -> FloatArray:
    """The rotation vector of a rotation matrix (3,), radians."""
    T = np.eye(4)
    T[:3, :3] = R
    turn: FloatArray = pose_error(T)[:3]
    return turn


# --- files and folders -----------------------------------------------------------------


def _side_loops(path: Path, limits: Limits) -> LoopSpec | None:
    """The loop file beside a URDF (``<stem>.yaml`` or ``.yml`` with ``closed_loop``)."""
    for suffix in (".yaml", ".yml"):
        side = path.with_suffix(suffix)
        if side.is_file():
            data = load_yaml(_read_bytes(side, limits), limits=limits, source=str(side))
            if isinstance(data, Mapping) and "closed_loop" in data:
                return read_loops(data, source=str(side))
    return None


def _read_bytes(path: Path, limits: Limits) -> bytes:
    """The file's bytes; a file of more bytes than four times the characters
    ``limits`` lets a text have is refused unread (a character is at most four
    bytes of UTF-8; :func:`parse_xml` bounds the characters)."""
    limit = limits.max_document_text
    try:
        with path.open("rb") as handle:
            data = handle.read(4 * limit + 1)
    except OSError as exc:
        raise input_error(str(path), f"cannot read: {exc.strerror}") from None
    if len(data) > 4 * limit:
        raise input_error(str(path), f"the text is longer than the limit of {limit} characters")
    return data


def read_urdf_file(
    path: Path | str,
    *,
    options: UrdfOptions | None = None,
    loops: Path | str | LoopSpec | None = None,
    limits: Limits = DEFAULT_LIMITS,
) -> dict[str, Any]:
    """The design document of a URDF file (:func:`read_urdf`, :func:`urdf_document`).

    ``loops``: a loop file (its path, or one read); by default ``<stem>.yaml`` (or
    ``.yml``) beside the URDF when it has a ``closed_loop`` key. A ``.xacro`` file
    is refused (expand it first). Errors are at the file's path.
    """
    path = Path(path)
    source = str(path)
    if path.suffix.lower() in XACRO_SUFFIXES:
        raise input_error(source, "a xacro file: expand it into plain URDF with xacro first")
    if not path.exists():
        raise input_error(source, "no such file or directory")
    robot = read_urdf(_read_bytes(path, limits), source=source, limits=limits)
    if isinstance(loops, LoopSpec):
        spec: LoopSpec | None = loops
    elif loops is not None:
        loops_path = Path(loops)
        spec = read_loops(
            load_yaml(_read_bytes(loops_path, limits), limits=limits, source=str(loops_path)),
            source=str(loops_path),
        )
    else:
        spec = _side_loops(path, limits)
    document = urdf_document(robot, options=options, loops=spec, source=source)
    document["metadata"]["urdf"]["file"] = path.name
    return document


def urdf_files(path: Path) -> list[Path]:
    """The URDF files of a path: the file itself (whatever its suffix: a ``.xacro``
    is refused when read), or each ``*.urdf`` of a folder, recursively, sorted by path.
    Raises :class:`~catalog.errors.InputFormatError` for a path that does not exist."""
    if path.is_dir():
        return sorted(p for p in path.rglob("*") if p.is_file() and _is_urdf(p))
    if not path.exists():
        raise input_error(str(path), "no such file or directory")
    return [path]


def _is_urdf(path: Path) -> bool:
    return path.suffix.lower() in URDF_SUFFIXES


# --- design -> URDF --------------------------------------------------------------------


class UrdfExportError(ManipcatError):
    """A design that URDF cannot express (a joint named in each problem)."""

    kind = "invalid-design"


@dataclass(frozen=True)
class UrdfExport:
    """A design written as URDF: the URDF text, its loop file (YAML: the closures,
    the actuated joints, the end-effector, the metric conditions), whether the
    URDF needs it (closed loops, an end-effector that is not the only leaf, no
    actuated joint, metric conditions: what the URDF alone cannot say), and the
    counts of URDF links and joints written."""

    urdf: str
    loops: str
    needs_loops: bool
    links: int
    joints: int


@dataclass(frozen=True)
class _Element:
    """One elementary joint of the URDF: R or P about a line (point None for P)."""

    kind: JointType
    direction: FloatArray
    point: FloatArray | None


def _basis(direction: FloatArray) -> FloatArray:
    """A rotation (3, 3) whose z column is the unit ``direction`` (x chosen
    perpendicular to it, along the base axis least aligned with it)."""
    z = geometry.unit(direction)
    k = int(np.abs(z).argmin())
    x = geometry.unit(geometry.cross(_EYE4[k, :3], z))
    y = geometry.cross(z, x)
    return np.column_stack([x, y, z])


def _elements(joint: Joint) -> list[_Element]:
    """A joint as elementary R/P axes, in order from ``links[0]`` to ``links[1]``."""
    t = joint.type
    if t in (JointType.R, JointType.P):
        assert joint.axis is not None
        point = None if t is JointType.P or joint.axis.point is None else joint.axis.point
        return [
            _Element(t, np.array(joint.axis.direction), None if point is None else np.array(point))
        ]
    if t is JointType.C:
        assert joint.axis is not None and joint.axis.point is not None
        d = np.array(joint.axis.direction)
        return [
            _Element(JointType.R, d, np.array(joint.axis.point)),
            _Element(JointType.P, d, None),
        ]
    if t is JointType.U:
        assert joint.axes is not None
        return [_Element(JointType.R, np.array(a.direction), np.array(a.point)) for a in joint.axes]
    if t is JointType.S:
        assert joint.centre is not None
        c = np.array(joint.centre)
        return [_Element(JointType.R, _EYE4[k, :3].copy(), c) for k in range(3)]
    if t is JointType.E:
        assert joint.normal is not None and joint.point is not None
        B = _basis(np.array(joint.normal))
        return [
            _Element(JointType.P, B[:, 0], None),
            _Element(JointType.P, B[:, 1], None),
            _Element(JointType.R, B[:, 2], np.array(joint.point)),
        ]
    raise AssertionError(f"no elementary axes for {t}")  # pragma: no cover - H is refused


def _fmt(values: Iterable[float]) -> str:
    return " ".join(repr(float(v) + 0.0) for v in values)


def _spanning(design: Design) -> tuple[list[tuple[Joint, str, str]], list[Joint]]:
    """The tree joints (each with its parent and child link, from the base out) and
    the joints that close loops; spherical joints are taken to close loops first."""
    order = sorted(design.joints, key=lambda j: j.type is JointType.S)
    sets = _Bodies(link.id for link in design.links)
    tree_ids: set[str] = set()
    cuts: list[Joint] = []
    for joint in order:
        a, b = joint.links
        if sets.find(a) == sets.find(b):
            cuts.append(joint)
        else:
            sets.union(a, b)
            tree_ids.add(joint.id)
    adjacent: dict[str, list[Joint]] = {}
    for joint in design.joints:
        if joint.id in tree_ids:
            for link in joint.links:
                adjacent.setdefault(link, []).append(joint)
    tree: list[tuple[Joint, str, str]] = []
    reached = [design.base]
    seen = {design.base}
    for link in reached:
        for joint in adjacent.get(link, ()):
            other = joint.links[1] if joint.links[0] == link else joint.links[0]
            if other not in seen:
                seen.add(other)
                reached.append(other)
                tree.append((joint, link, other))
    cut_ids = {j.id for j in cuts}
    return tree, [j for j in design.joints if j.id in cut_ids]


def design_to_urdf(design: Design, *, expand: bool = False) -> UrdfExport:
    """The design as URDF (and its loop file), as the module's docstring says.

    Raises :class:`UrdfExportError` for a design without geometry, a helical
    joint, an actuated spherical joint that closes a loop, and (unless
    ``expand``) a ``U``, ``C`` or ``E`` joint or a spherical joint that does not
    close a loop, each problem naming the joint.
    """
    if not design.has_geometry:
        raise UrdfExportError(
            f"cannot write {design.name!r} as URDF: the design has no geometry",
            [Problem("joints", "a design without geometry has no URDF")],
        )
    tree, cuts = _spanning(design)
    cut_ids = {j.id for j in cuts}
    problems: list[Problem] = []
    for i, joint in enumerate(design.joints):
        t = joint.type
        if t is JointType.H:
            problems.append(Problem(f"joints[{i}]", f"{joint.id}: URDF has no helical joint"))
        elif t is JointType.S and joint.id in cut_ids:
            if joint.actuated:
                problems.append(
                    Problem(
                        f"joints[{i}]",
                        f"{joint.id}: an actuated spherical joint closing a loop (a 3d pair of "
                        "frames carries no actuator)",
                    )
                )
        elif t not in (JointType.R, JointType.P) and not expand:
            what = {
                JointType.U: "a universal joint",
                JointType.C: "a cylindrical joint",
                JointType.E: "a planar joint",
                JointType.S: "a spherical joint that closes no loop",
            }[t]
            problems.append(Problem(f"joints[{i}]", f"{joint.id}: {what} has no URDF counterpart"))
    if problems:
        listed = "; ".join(str(p) for p in problems)
        hint = ""
        if any("counterpart" in p.message for p in problems):
            hint = " (expanding writes them as revolute and prismatic joints through dummy links)"
        raise UrdfExportError(f"cannot write {design.name!r} as URDF: {listed}{hint}", problems)

    metadata = design.metadata.get("urdf") if isinstance(design.metadata, Mapping) else None
    known = metadata.get("joints") if isinstance(metadata, Mapping) else None
    limits_of: Mapping[str, Any] = known if isinstance(known, Mapping) else {}

    used: set[str] = {link.id for link in design.links} | {j.id for j in design.joints}

    def fresh(name: str) -> str:
        ident, k = name, 1
        while ident in used:
            k += 1
            ident = f"{name}_{k}"
        used.add(ident)
        return ident

    robot = ET.Element("robot", {"name": design.name})
    frames: dict[str, FloatArray] = {design.base: np.eye(4)}
    links: list[str] = [design.base]
    urdf_joints: list[ET.Element] = []
    owner: dict[str, str] = {}  # the design joint each URDF joint comes from
    actuated: list[str] = []

    def add_link(name: str, T: FloatArray) -> None:
        frames[name] = T
        links.append(name)

    def add_joint(
        name: str, kind: str, parent: str, child: str, axis: bool, info: Mapping[str, Any] | None
    ) -> None:
        origin = invert(frames[parent]) @ frames[child]
        element = ET.Element("joint", {"name": name, "type": kind})
        ET.SubElement(
            element, "origin", {"xyz": _fmt(origin[:3, 3]), "rpy": _fmt(_rpy(origin[:3, :3]))}
        )
        ET.SubElement(element, "parent", {"link": parent})
        ET.SubElement(element, "child", {"link": child})
        if axis:
            ET.SubElement(element, "axis", {"xyz": "0 0 1"})
        if kind in ("revolute", "prismatic"):
            bounds = {"lower": -1.0, "upper": 1.0, "effort": 0.0, "velocity": 0.0}
            if info is not None:
                bounds.update(
                    {k: float(v) for k, v in info.items() if k in bounds and _is_number(v)}
                )
            ET.SubElement(element, "limit", {k: repr(v + 0.0) for k, v in bounds.items()})
        urdf_joints.append(element)

    def child_frame(parent: str, element: _Element) -> FloatArray:
        """The frame of the joint along ``element`` from ``parent``: z along the axis,
        through its point (a P joint's at the parent's origin), turned about z so that
        its origin's pitch is 0 (no gimbal lock in the rpy written)."""
        Rp = frames[parent][:3, :3]
        B = _basis(element.direction)
        r20, r21 = (Rp.T @ B)[2, :2]
        theta = math.atan2(-r20, r21) if math.hypot(r20, r21) > 0.0 else 0.0
        c, s = math.cos(theta), math.sin(theta)
        T = np.eye(4)
        T[:3, :3] = B @ np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        T[:3, 3] = frames[parent][:3, 3] if element.point is None else element.point
        return T

    def chain(joint: Joint, parent: str, child: str | None, forward: bool) -> str:
        """The joint's elementary axes from ``parent``, ending in ``child`` (a new
        link named after the joint when None); returns the last link."""
        pieces = _elements(joint)
        if not forward:
            pieces = pieces[::-1]
        numbered = len(pieces) > 1
        on = set(joint.actuators)
        axes_on = list(range(1, len(pieces) + 1))
        if not forward:
            axes_on = axes_on[::-1]
        current = parent
        for k, piece in enumerate(pieces):
            last = k == len(pieces) - 1
            name = fresh(f"{joint.id}.{k + 1}") if numbered else joint.id
            if last and child is not None:
                target = child
            else:
                target = fresh(f"{joint.id}.l{k + 1}" if not last else f"{joint.id}.a")
            add_link(target, child_frame(current, piece))
            info = limits_of.get(joint.id) if not numbered else None
            info_map = info if isinstance(info, Mapping) else None
            if piece.kind is JointType.P:
                kind = "prismatic"
            elif info_map is not None and info_map.get("type") == "revolute":
                kind = "revolute"
            else:
                kind = "continuous"
            add_joint(name, kind, current, target, True, info_map)
            owner[name] = joint.id
            if axes_on[k] in on:
                actuated.append(name)
            current = target
        return current

    closures: list[tuple[str, str, str]] = []
    for joint, parent, child in tree:
        chain(joint, parent, child, forward=joint.links[0] == parent)

    def fixed_frame(on: str, name: str, T: FloatArray) -> str:
        link = fresh(name)
        add_link(link, T)
        add_joint(fresh(f"{link}.fixed"), "fixed", on, link, False, None)
        return link

    for joint in cuts:
        a, b = joint.links
        if joint.type is JointType.S:
            assert joint.centre is not None
            T = np.eye(4)
            T[:3, 3] = joint.centre
            first = joint.id  # a URDF link: the design's ids are unique across links and joints
            add_link(first, T)
            add_joint(fresh(f"{first}.fixed"), "fixed", a, first, False, None)
            second = fixed_frame(b, f"{joint.id}.b", T)
            closures.append((first, second, "3d"))
            continue
        end = chain(joint, a, None, forward=True)
        second = fixed_frame(b, f"{joint.id}.b", frames[end])
        closures.append((end, second, "6d"))

    ee = design.end_effector
    ee_link = ee  # the URDF link that says the end-effector (and its point)
    if ee is not None and design.end_effector_point is not None:
        T = frames[ee].copy()
        T[:3, 3] = design.end_effector_point
        ee_link = fixed_frame(ee, f"{ee}.tool", T)

    # the design's links and joints in its order, then what the writing added
    design_links = [link.id for link in design.links]
    known_links = set(design_links)
    for name in design_links + [x for x in links if x not in known_links]:
        robot.append(ET.Element("link", {"name": name}))
    rank = {j.id: k for k, j in enumerate(design.joints)}
    robot.extend(
        sorted(urdf_joints, key=lambda e: rank.get(owner.get(e.attrib["name"], ""), len(rank)))
    )
    for name in actuated:
        transmission = ET.SubElement(robot, "transmission", {"name": f"{name}.transmission"})
        ET.SubElement(transmission, "type").text = "transmission_interface/SimpleTransmission"
        joint_ref = ET.SubElement(transmission, "joint", {"name": name})
        ET.SubElement(
            joint_ref, "hardwareInterface"
        ).text = "hardware_interface/EffortJointInterface"
        actuator = ET.SubElement(transmission, "actuator", {"name": f"{name}.actuator"})
        ET.SubElement(actuator, "mechanicalReduction").text = "1"
    ET.indent(robot, space="  ")
    text = '<?xml version="1.0" encoding="utf-8"?>\n' + ET.tostring(robot, encoding="unicode")

    leaves = _leaves(design)
    says_ee = ee is None or leaves == [ee]
    expanded = {j.id for j in design.joints if len(_elements(j)) > 1}
    # the geometry gives the relations and sets again; metric conditions are declared only
    constraints = [
        c.model_dump(mode="json", exclude_none=True)
        for c in design.constraints
        if c.relation == "metric" and not any(a.partition("#")[0] in expanded for a in c.axes)
    ]
    side: dict[str, Any] = {
        "closed_loop": [[a, b] for a, b, _ in closures],
        "type": [kind for _, _, kind in closures],
        "name_mot": actuated,
    }
    if ee_link is not None:
        side["end_effector"] = ee_link
    if constraints:
        side["constraints"] = constraints
    return UrdfExport(
        text + "\n",
        yaml.safe_dump(side, sort_keys=False, default_flow_style=None),
        bool(closures) or not says_ee or not actuated or bool(constraints),
        len(links),
        len(urdf_joints),
    )


def _is_number(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)


def _leaves(design: Design) -> list[str]:
    """The links but the base that one joint only touches."""
    count: dict[str, int] = {link.id: 0 for link in design.links}
    for joint in design.joints:
        for link in joint.links:
            count[link] += 1
    return [link for link, n in count.items() if n == 1 and link != design.base]
