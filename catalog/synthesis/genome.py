"""The genome of a symmetric parallel design, and its decoding into a design document.

A genome is the paper's numeric representation of a leg (section 5): its serial
topology code (the joint types and the relation of each pair of consecutive axes,
:mod:`catalog.topology.serial_code`), a seed that draws a generic geometry with
exactly those relations (:func:`catalog.topology.serial_code.decode`), the leg's
offset from the symmetry axis, which of its joints is actuated, and the number of
legs. Decoding copies the leg about the z axis by equal angles (the ``legs:``
form with ``repeat``), so the legs are identical and every genome is a design at
its initial configuration: the axes are given where they are, no loop needs to be
closed. The end-effector point is the origin, on the symmetry axis.

:func:`random_genome` draws a genome within a requirement (its legs, joints per
leg and joint types) from a generator the caller owns; :func:`decode_genome`
writes the design document.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from catalog.errors import CodeError, ManipcatError
from catalog.geometry import concurrency_point
from catalog.kinematics.lie import rotation_onto
from catalog.synthesis.coupled import (
    BASE_METHODS,
    PLATFORM_METHODS,
    POSE_COORDINATES,
    Closed,
    CouplingGenes,
    CouplingProblem,
    close_problems,
    closed_document,
    coupling_problem,
)
from catalog.synthesis.nature import LegAxes, drawn_axes
from catalog.synthesis.requirement import Requirement
from catalog.topology.serial_code import SerialCode, pair_options

__all__ = [
    "Genome",
    "aligned_joint",
    "allowed_types",
    "decode_genome",
    "decode_genomes",
    "grouped_code",
    "leg_scale",
    "random_code",
    "random_coupling",
    "random_genome",
]

#: the legs' offset from the symmetry axis drawn by :func:`random_genome`, metres
RADIUS = (0.2, 0.8)
#: joints per leg when the requirement leaves them free
DEFAULT_LEG_JOINTS = (3, 6)
#: the most prismatic joints of a leg drawn (as for the enumeration of codes)
MAX_PRISMATIC = 3


@dataclass(frozen=True)
class Genome:
    """A symmetric parallel design: ``legs`` copies of one leg about the z axis.

    ``code`` is the leg's serial topology code, ``seed`` the draw of its generic
    geometry within the code, ``radius`` (metres) the offset of the leg's drawn
    geometry along x before it is copied, ``actuated`` the 0-based index of the
    actuated joint of each leg (0: the joint at the base). ``aligned`` turns the
    leg so that the axis of its joint ``aligned_joint`` (0-based; 0, the first
    axis, by default) is the symmetry axis's direction (every leg then shares it:
    legs that generate a Schoenflies group about it give a Schoenflies platform,
    and with a later joint aligned the joints before it may lie across the axis,
    each leg's own way, so that actuators at the base on them differ);
    ``coupling`` (when given) couples the legs to the base and the platform by
    ParRobLib's methods instead (:mod:`catalog.synthesis.coupled`): each leg on its
    base frame, the loops closed with every leg its own joint values, so that the
    legs are no longer copies at one configuration. ``own_geometry`` draws each
    leg with its own seed (``seed``, ``seed + 1``, ...) within the one code, so that
    the legs share their topology and characteristic constraints but not their
    lengths: a design of rotated copies is special (four copies of a Schoenflies
    leg actuated alike cannot hold the platform's screw about the vertical), one
    of legs drawn each its own way is not. ``centred`` moves
    the centre of the leg's concurrent set (x3 of the code) onto the symmetry axis,
    in place of the offset (every leg's set then meets at one point: spherical
    legs give a spherical platform). ``axes`` gives the leg's axes explicitly, in
    the frame the code's drawing uses, in place of the draw from ``code`` and
    ``seed`` (:mod:`catalog.synthesis.nature`: the leg a joint-nature step or a
    move to another configuration left); ``code`` is then the code of those axes,
    every leg has them (``own_geometry`` is off) and ``seed`` only seeds a
    coupling's closure. ``scale`` scales the leg's points about the drawing's
    origin before it is placed (:func:`leg_scale`: the drawing's unit cube made to
    fit the requirement's size); the relations of its axes do not change.
    """

    legs: int
    code: SerialCode
    seed: int
    radius: float
    actuated: int = 0
    aligned: bool = False
    centred: bool = False
    aligned_joint: int = 0
    coupling: CouplingGenes | None = None
    own_geometry: bool = False
    axes: LegAxes | None = None
    scale: float = 1.0

    def as_dict(self) -> dict[str, Any]:
        return {
            "legs": self.legs,
            "code": self.code.as_dict(),
            "seed": self.seed,
            "radius": self.radius,
            "actuated": self.actuated,
            "aligned": self.aligned,
            "aligned_joint": self.aligned_joint,
            "centred": self.centred,
            "coupling": None if self.coupling is None else self.coupling.as_dict(),
            "own_geometry": self.own_geometry,
            "axes": None if self.axes is None else self.axes.as_dict(),
            "scale": self.scale,
        }


def decode_genome(genome: Genome, name: str | None = None) -> dict[str, Any]:
    """The design document of ``genome`` (``legs:`` form, legs repeated about z).

    Raises :class:`~catalog.errors.CodeError` for a code that cannot be realised
    (or, coupled, legs that do not close).
    """
    if genome.coupling is not None:
        problem = _problem(genome)
        return _coupled(genome, problem, close_problems([problem])[0], name)
    code = genome.code
    label = f"({code.n}, {code.x0}, {code.x1}, {code.x2}, {code.x3}, {code.x4})"
    legs: list[dict[str, Any]]
    if genome.own_geometry and genome.axes is None:
        legs = [
            {"name": _LEG_NAMES[k], "joints": _leg_joints(genome, genome.seed + k, k)}
            for k in range(genome.legs)
        ]
        drawn = f"each leg drawn with its own seed from {genome.seed}"
    else:
        legs = [
            {
                "name": "A",
                "repeat": {"count": genome.legs, "axis": [0, 0, 1], "point": [0, 0, 0]},
                "joints": _leg_joints(genome, genome.seed, 0),
            }
        ]
        drawn = (
            f"geometry drawn with seed {genome.seed}"
            if genome.axes is None
            else f"geometry drawn with seed {genome.seed}, then moved"
        )
    return {
        "format": "manipcat/1",
        "name": name or f"{genome.legs}-{code.types()} {label} seed {genome.seed}",
        "description": (
            f"{genome.legs} identical legs of serial code {label} ({code.types()}), "
            f"{drawn}, {genome.radius:g} m off the axis"
        ),
        "base": "base",
        "end_effector": "platform",
        "end_effector_point": [0.0, 0.0, 0.0],
        "legs": legs,
        "metadata": {"synthesis": {"genome": genome.as_dict()}},
    }


def decode_genomes(genomes: Sequence[Genome]) -> list[dict[str, Any] | ManipcatError]:
    """:func:`decode_genome` of each genome, or the error it raises; the loops of
    the coupled ones closed together (:func:`~catalog.synthesis.coupled.close_problems`:
    the same designs as one by one, to the bit, at a fraction of the array work)."""
    out: list[dict[str, Any] | ManipcatError | None] = [None] * len(genomes)
    coupled: list[tuple[int, CouplingProblem]] = []
    for k, genome in enumerate(genomes):
        try:
            if genome.coupling is None:
                out[k] = decode_genome(genome)
            else:
                coupled.append((k, _problem(genome)))
        except ManipcatError as exc:
            out[k] = exc
        except np.linalg.LinAlgError as exc:
            out[k] = CodeError(f"degenerate geometry: {exc}")
    closed = close_problems([problem for _, problem in coupled])
    for (k, problem), result in zip(coupled, closed, strict=True):
        try:
            out[k] = _coupled(genomes[k], problem, result, None)
        except ManipcatError as exc:
            out[k] = exc
    return [x for x in out if x is not None]


def _problem(genome: Genome) -> CouplingProblem:
    assert genome.coupling is not None
    return coupling_problem(
        genome.code,
        genome.seed,
        genome.coupling,
        genome.legs,
        genome.actuated,
        genome.axes,
        genome.scale,
    )


def _coupled(
    genome: Genome, problem: CouplingProblem, closed: Closed, name: str | None
) -> dict[str, Any]:
    document = closed_document(problem, closed, name)
    document["metadata"]["synthesis"]["genome"] = genome.as_dict()  # the closure's kept
    return document


_LEG_NAMES = "ABCDEFGHIJKLMNOPQRSTUVWXYZ"


def _leg_joints(genome: Genome, seed: int, k: int) -> list[dict[str, Any]]:
    """The joints of leg ``k`` (0-based) of ``genome``: the leg's geometry drawn with
    ``seed`` within the code, turned onto the axis or centred as the genome says,
    off the axis by the radius, then turned by ``k`` parts of a full turn about z."""
    types, directions, points = (genome.axes or drawn_axes(genome.code, seed)).arrays()
    points = points * genome.scale
    if genome.aligned:
        turn = rotation_onto(directions[genome.aligned_joint], np.array([0.0, 0.0, 1.0]))
        directions, points = directions @ turn.T, points @ turn.T
    concurrent = [i - 1 for i in genome.code.concurrent()]
    if genome.centred and len(concurrent) >= 2:
        n = directions[concurrent]
        m = np.cross(points[concurrent], n)
        centre, _ = concurrency_point(n, m)
        points = points - centre
    else:
        points = points + np.array([genome.radius, 0.0, 0.0])
    if k:
        angle = 2.0 * math.pi * k / genome.legs
        c, s = math.cos(angle), math.sin(angle)
        about_z = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        directions, points = directions @ about_z.T, points @ about_z.T
    joints = []
    for i, kind in enumerate(types):
        entry: dict[str, Any] = {
            "type": kind,
            "axis": {"direction": [round(float(c), 12) + 0.0 for c in directions[i]]},
        }
        if kind == "R":
            entry["axis"]["point"] = [round(float(c), 12) + 0.0 for c in points[i]]
        if i == genome.actuated:
            entry["actuated"] = True
        joints.append(entry)
    return joints


def random_code(
    rng: np.random.Generator, joints: int, types: frozenset[str] = frozenset({"R", "P"})
) -> SerialCode:
    """A meaningful serial code of ``joints`` joints, its types among ``types``
    (``R``, ``P``) with at most :data:`MAX_PRISMATIC` P joints, each pair's
    intersection and orientation drawn from the meaningful ones."""
    revolute = _joint_types(rng, joints, types)
    x0 = sum(1 << k for k, r in enumerate(revolute) if r)
    x1 = x2 = 0
    for k in range(1, joints):
        options = pair_options(revolute[k - 1], revolute[k])
        bit, orientation = options[int(rng.integers(0, len(options)))]
        x1 |= bit << (k - 1)
        x2 |= orientation << (2 * (k - 1))
    x3 = x4 = 0
    if rng.random() < SET_CHANCE:  # a concurrent set of revolute axes
        members = [k for k, r in enumerate(revolute) if r and rng.random() < 0.7]
        if len(members) >= 2:
            x3 = sum(1 << k for k in members)
            x1, x2 = concurrent_pairs(joints, x1, x2, set(members))
    elif rng.random() < SET_CHANCE:  # a parallel set
        members = [k for k in range(joints) if rng.random() < 0.6]
        if len(members) >= 2:
            x4 = sum(1 << k for k in members)
    return SerialCode(joints, x0, x1, x2, x3, x4)


#: the chance that a drawn code has a concurrent set (x3), and then a parallel set (x4)
SET_CHANCE = 0.25
#: direction groups of :func:`grouped_code`, the chance that a joint's axis joins the
#: group of the one before, and that two consecutive axes of different groups are
#: perpendicular (else general), and that two such revolute axes meet
GROUPS = 3
SAME_GROUP = 0.35
PERPENDICULAR = 0.8
MEET = 0.3


def _joint_types(rng: np.random.Generator, joints: int, types: frozenset[str]) -> list[bool]:
    """Revolute (True) or prismatic for each joint, among ``types``, at most
    :data:`MAX_PRISMATIC` prismatic."""
    while True:
        revolute = [
            bool(rng.integers(0, 2)) if len(types) > 1 else "R" in types for _ in range(joints)
        ]
        if joints - sum(revolute) <= MAX_PRISMATIC:
            return revolute


def grouped_code(
    rng: np.random.Generator,
    joints: int,
    types: frozenset[str] = frozenset({"R", "P"}),
    revolute: list[bool] | None = None,
) -> SerialCode:
    """A serial code of ``joints`` joints whose axes fall into direction groups, as
    the legs of structure synthesis do (ParRobLib's ``Gelenkgruppen``): each axis
    joins the group of the one before (parallel to it) or another of
    :data:`GROUPS` (each two groups perpendicular, mostly, or in general
    directions; two consecutive revolute axes of two groups meet now and then);
    the members of one group that are not a run of consecutive joints are the
    code's parallel set (x4). ``revolute`` gives the joint types (True for R)
    instead of drawing them."""
    if revolute is None:
        revolute = _joint_types(rng, joints, types)
    labels = [0]
    for k in range(1, joints):
        two_p = not revolute[k] and not revolute[k - 1]  # no two consecutive parallel P
        if not two_p and rng.random() < SAME_GROUP:
            labels.append(labels[-1])
        else:
            others = [g for g in range(GROUPS) if g != labels[-1]]
            labels.append(others[int(rng.integers(0, len(others)))])
    # one orientation for each two groups, so that the axes of a group agree
    between = {
        (g, h): 1 if rng.random() < PERPENDICULAR else 2
        for g in range(GROUPS)
        for h in range(g + 1, GROUPS)
    }
    x0 = sum(1 << k for k, r in enumerate(revolute) if r)
    x1 = x2 = 0
    for k in range(1, joints):
        if labels[k] == labels[k - 1]:
            continue  # parallel: orientation 00, no meeting
        pair = (min(labels[k - 1], labels[k]), max(labels[k - 1], labels[k]))
        x2 |= between[pair] << (2 * (k - 1))
        if revolute[k] and revolute[k - 1] and rng.random() < MEET:
            x1 |= 1 << (k - 1)
    spread = [
        members
        for g in range(GROUPS)
        if len(members := [k for k in range(joints) if labels[k] == g]) >= 2
        and members[-1] - members[0] + 1 != len(members)  # not one run of joints
    ]
    x4 = 0
    if spread:
        x4 = sum(1 << k for k in spread[int(rng.integers(0, len(spread)))])
    return SerialCode(joints, x0, x1, x2, 0, x4)


def concurrent_pairs(joints: int, x1: int, x2: int, members: set[int]) -> tuple[int, int]:
    """``x1``, ``x2`` made to agree with a concurrent set of ``members`` (0-based):
    two consecutive members intersect and are not parallel (a parallel pair would
    be coaxial), the other pairs keep what was drawn."""
    for k in range(1, joints):
        if k - 1 in members and k in members:
            x1 |= 1 << (k - 1)
            if x2 >> (2 * (k - 1)) & 3 == 0:
                x2 |= 2 << (2 * (k - 1))  # parallel (00) -> general (10)
    return x1, x2


def allowed_types(requirement: Requirement) -> frozenset[str]:
    """The single-axis joint types a leg's code may use under ``requirement``: its R
    and P, R for U and S (groupings of revolute axes), R and P for C."""
    types = set(requirement.joint_types)
    allowed = types & {"R", "P"}
    if types & {"U", "S", "C"}:
        allowed.add("R")  # their axes are revolute ones grouped
    if "C" in types:
        allowed.add("P")
    return frozenset(allowed or {"R"})


#: the chance that a drawn genome turns its leg onto the symmetry axis (``aligned``)
ALIGN_CHANCE = 0.3


#: how far across (metres) a design of unit-scale legs is, about: coupled designs of
#: ParRobLib's Schoenflies leg codes drawn at the decoding's scale measure 2.8 to
#: 6.2 m across (10th to 90th percentile), their median 4.3 m, legs of points within
#: a 2 m cube on a base circle of 0.5 m radius
UNIT_LEG_ACROSS = 7.5


def leg_scale(requirement: Requirement) -> float:
    """The scale of the legs drawn for ``requirement``: 1 (the decoding's unit cube)
    unless it bounds the size, else ``size.max /`` :data:`UNIT_LEG_ACROSS`, at most 1,
    so that most designs fall within the bound (1.5 m: 0.2; scaling keeps the
    relations of the axes, so the same topologies are drawn)."""
    bounds = requirement.size
    if bounds is None or bounds.max is None:
        return 1.0
    return min(1.0, bounds.max / UNIT_LEG_ACROSS)


def random_genome(rng: np.random.Generator, requirement: Requirement) -> Genome:
    """A genome within ``requirement``: its number of legs (3 when free), a number
    of joints in its ``leg_joints`` range, joint types among its R and P (U, S and
    C joints are groupings of R axes and come out of the relations), the actuated
    joint at the base when the requirement says so, else anywhere; the leg turned
    onto the symmetry axis now and then, and a concurrent set always centred on it."""
    legs = requirement.legs or 3
    low, high = requirement.leg_joints or DEFAULT_LEG_JOINTS
    joints = int(rng.integers(low, high + 1))
    draw = grouped_code if rng.random() < GROUPED_CHANCE else random_code
    code = draw(rng, joints, allowed_types(requirement))
    base = requirement.actuator_placement == "base"
    seed = int(rng.integers(0, 2**31))
    radius = float(rng.uniform(*RADIUS))
    actuated = 0 if base else int(rng.integers(0, joints))
    aligned = bool(rng.random() < ALIGN_CHANCE)
    coupling = random_coupling(rng, requirement) if rng.random() < COUPLED_CHANCE else None
    own = bool(rng.random() < OWN_GEOMETRY_CHANCE)
    return Genome(
        legs=legs,
        code=code,
        seed=seed,
        radius=radius,
        actuated=actuated,
        aligned=aligned,
        centred=bool(code.x3),
        aligned_joint=aligned_joint(rng, joints) if aligned else 0,
        coupling=coupling,
        own_geometry=own,
        scale=leg_scale(requirement),
    )


#: the chance that a drawn genome's code is drawn by direction groups (:func:`grouped_code`)
GROUPED_CHANCE = 0.5
#: the chance that a drawn genome draws each leg its own way (``own_geometry``)
OWN_GEOMETRY_CHANCE = 0.5
#: the chance that a drawn genome couples its legs by ParRobLib's methods
COUPLED_CHANCE = 0.5
#: the rotations of a leg about its first axis on its base frame a coupling draws
#: (None: the drawing's; 0 and pi/2 the tangential and radial second axes on G1)
TURNS: tuple[float | None, ...] = (None, 0.0, math.pi / 2)


def random_coupling(rng: np.random.Generator, requirement: Requirement) -> CouplingGenes:
    """Coupling genes: a base method (G1-G4, G9) and a platform method, a turn of the leg
    about its first axis, the closure moving the pose coordinates of the
    requirement's motion (all six when the core's table has no entry for it); the
    sizes are ParRobLib's defaults."""
    bases, platforms = sorted(BASE_METHODS), sorted(PLATFORM_METHODS)
    return CouplingGenes(
        base=bases[int(rng.integers(0, len(bases)))],
        platform=platforms[int(rng.integers(0, len(platforms)))],
        motion=requirement.motion if requirement.motion in POSE_COORDINATES else "3T3R",
        turn=TURNS[int(rng.integers(0, len(TURNS)))],
    )


def aligned_joint(rng: np.random.Generator, joints: int) -> int:
    """The joint of a leg of ``joints`` joints to align with the symmetry axis: the
    first one half the time, else any."""
    return 0 if rng.random() < 0.5 else int(rng.integers(0, joints))
