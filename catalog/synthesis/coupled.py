"""A symmetric parallel design whose legs are coupled as ParRobLib couples them.

:func:`catalog.synthesis.genome.decode_genome` copies a drawn leg about the z axis
and closes no loop, so the legs meet the base and the platform wherever the
drawing puts them. Here the drawn leg (its serial code and seed,
:func:`catalog.topology.serial_code.decode`) is coupled instead by ParRobLib's
methods (:func:`catalog.io.parroblib.base_frames`,
:func:`catalog.io.parroblib.platform_frames`):

1. **The base.** Each leg is moved rigidly so that its first axis is the z axis of
   its base frame (``G1`` vertical, ``G2`` tangential in the base plane, ``G3``
   radial, ``G4`` on a cone): :func:`place_leg`.
2. **The platform.** Each leg's last axis must pass through its coupling point of
   the platform and, for a method with a direction, lie along the platform's
   direction for that leg (the z axis of ParRobLib's coupling frame):
   :data:`PLATFORM_METHODS` are those that make sense for legs spaced by equal
   angles on one circle.
3. **The loop closure** (:func:`close_coupled`) solves for every leg's own joint
   values and the platform pose coordinates the motion type allows, by damped
   minimum-norm Gauss-Newton (Levenberg-Marquardt) as
   :func:`catalog.io.parroblib.close_loops` does, but on axis lines moved by
   products of exponentials, with the analytic Jacobian (its columns are the moved
   joint twists).

Rigid links keep the relations of consecutive axes, so the closed design's legs
have their code's relations; the couplings add the relations between legs that
ParRobLib's robots have (the first axes of the base, the last axes of the
platform). :func:`coupled_document` writes the design document, legs ``A``,
``B``, ... each with its own joint values.

Lengths in metres, angles in radians; every function is pure.
"""

from __future__ import annotations

import math
import string
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from catalog.errors import CodeError, Problem
from catalog.geometry import cross
from catalog.io.parroblib import (
    _POSE_COORDINATES,
    POINT_ONLY,
    Dimensions,
    base_frames,
    platform_frames,
    step_pose,
)
from catalog.kinematics.lie import TwistParts, exp_twist, rotation_onto, twist_parts
from catalog.kinematics.linalg import DAMPING_LIMIT, DAMPING_START, damped_step, next_damping
from catalog.synthesis.nature import LegAxes, axes_at, drawn_axes, leg_twists
from catalog.topology.serial_code import SerialCode

__all__ = [
    "BASE_METHODS",
    "ITERATIONS",
    "PLATFORM_METHODS",
    "POSE_COORDINATES",
    "STARTS",
    "Closure",
    "CouplingGenes",
    "close_coupled",
    "coupled_document",
    "design_size",
    "place_leg",
]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]

#: the base coupling methods: the leg's first axis vertical (G1), tangential in the
#: base plane (G2), radial (G3), on a cone tilted by ``base_tilt`` (G4), every first
#: axis along one direction of the base plane (G9: no rotation about the symmetry
#: axis keeps it, but legs closed each at their own joint values need none, and 7 of
#: ParRobLib's 55 Schoenflies robots that meet the example requirement are on it)
BASE_METHODS = frozenset({1, 2, 3, 4, 9})
#: the platform coupling methods for legs spaced by equal angles on one circle: the
#: last axis vertical (P1), tangential (P2), radial (P3), through the point only
#: (P7), radial tilted by ``platform_phi`` (P9), tangential tilted by it (P10).
#: P4-P6 place six legs in pairs; P8 gives every leg one direction, which no
#: rotation about the symmetry axis keeps.
PLATFORM_METHODS = frozenset({1, 2, 3, 7, 9, 10})
#: the platform pose coordinates each motion type lets the closure move (x y z,
#: then rotations about the base's x y z at the platform centre): ParRobLib's, and
#: the spherical ``0T3R`` (rotations only, the centre held where it is guessed)
POSE_COORDINATES: dict[str, tuple[int, ...]] = {**_POSE_COORDINATES, "0T3R": (3, 4, 5)}
#: the guesses :func:`coupled_document` closes from, and the most steps from each
STARTS = 4
ITERATIONS = 30
#: the spread of the guessed joint values about zero: radians for R, and metres
#: for P as a share of the design's size
_SPREAD_R = math.pi
_SPREAD_P = 0.3
#: the spread of the guessed platform centre about its place above the base,
#: as a share of the design's size
_SPREAD_POSITION = 0.1
_LEG_NAMES = string.ascii_uppercase
_DECIMALS = 12


@dataclass(frozen=True)
class CouplingGenes:
    """How the legs are coupled to the base and the platform, and where these are.

    ``base``: ParRobLib's base method ``G<base>`` (:data:`BASE_METHODS`);
    ``platform``: its platform method ``P<platform>`` (:data:`PLATFORM_METHODS`);
    ``base_radius``, ``platform_radius``: the circles of the couplings (metres);
    ``height``: the platform centre's place above the base centre, the closure's
    first guess (metres); ``base_tilt``: G4's cone angle, ``platform_phi``: P9's and
    P10's tilt (radians, the defaults of :class:`~catalog.io.parroblib.Dimensions`);
    ``motion``: the motion type whose pose coordinates the closure moves
    (:data:`POSE_COORDINATES`; a platform that may tilt is closed level first);
    ``turn``: the leg's rotation about its first axis on the base frame
    (:func:`place_leg`; radians, None keeps the drawing's). A leg whose first joint
    is P cannot turn about it, so its second axis keeps the direction ``turn``
    gives: on G1, 0 makes it tangential and pi/2 radial, as ParRobLib's angle codes
    (``theta`` 0 or pi/2) make its robots' second axes.
    Raises :class:`~catalog.errors.CodeError` naming each field out of range.
    """

    base: int = 1
    platform: int = 1
    base_radius: float = 0.5
    platform_radius: float = 0.25
    height: float = 0.5
    base_tilt: float = Dimensions.base_tilt
    platform_phi: float = Dimensions.platform_phi
    motion: str = "3T3R"
    turn: float | None = None

    def __post_init__(self) -> None:
        problems = []
        if self.base not in BASE_METHODS:
            listed = ", ".join(f"G{m}" for m in sorted(BASE_METHODS))
            problems.append(Problem("base", f"G{self.base} is not one of {listed}"))
        if self.platform not in PLATFORM_METHODS:
            listed = ", ".join(f"P{m}" for m in sorted(PLATFORM_METHODS))
            problems.append(Problem("platform", f"P{self.platform} is not one of {listed}"))
        for name in ("base_radius", "platform_radius"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                problems.append(Problem(name, f"must be a positive length, got {value}"))
        for name in ("height", "base_tilt", "platform_phi", "turn"):
            value = getattr(self, name)
            if value is not None and not math.isfinite(value):
                problems.append(Problem(name, "must be finite"))
        if self.motion not in POSE_COORDINATES:
            listed = ", ".join(sorted(POSE_COORDINATES))
            problems.append(Problem("motion", f"{self.motion!r} is not one of {listed}"))
        if problems:
            listed = "; ".join(str(p) for p in problems)
            raise CodeError(f"invalid coupling genes: {listed}", problems)

    def dimensions(self) -> Dimensions:
        """The sizes as :func:`~catalog.io.parroblib.base_frames` and
        :func:`~catalog.io.parroblib.platform_frames` read them."""
        return Dimensions(
            base_radius=self.base_radius,
            platform_radius=self.platform_radius,
            base_tilt=self.base_tilt,
            platform_phi=self.platform_phi,
            height=self.height,
        )

    def as_dict(self) -> dict[str, Any]:
        return {
            "base": self.base,
            "platform": self.platform,
            "base_radius": self.base_radius,
            "platform_radius": self.platform_radius,
            "height": self.height,
            "base_tilt": self.base_tilt,
            "platform_phi": self.platform_phi,
            "motion": self.motion,
            "turn": self.turn,
        }


def place_leg(
    directions: FloatArray,
    points: FloatArray,
    base_frame: FloatArray,
    turn: float | None = None,
) -> tuple[FloatArray, FloatArray]:
    """The leg's axis lines moved rigidly onto its base frame.

    ``directions`` and ``points`` ``(n, 3)`` are the drawn leg's axes (unit
    directions; points in metres, for a P joint any point of the line: the drawing's
    origin); ``base_frame`` ``(4, 4)``. The first axis's point nearest the drawing's
    origin goes to the frame's origin, and its direction onto the frame's z, turned
    about the common normal of the two directions: the rotation about the axis is
    the drawing's, unless ``turn`` (radians) gives it: the second axis, seen along
    the first, then points along the frame's x turned by ``turn`` about z (for a
    second axis parallel to the first, its offset does). Returns the moved
    directions and points ``(n, 3)``.
    """
    d = np.asarray(directions, dtype=np.float64)
    p = np.asarray(points, dtype=np.float64)
    first = d[0] / np.linalg.norm(d[0])
    foot = p[0] - (p[0] @ first) * first
    R = rotation_onto(first, np.array([0.0, 0.0, 1.0]))
    if turn is not None and len(d) > 1:
        R = _rotation(2, turn - _second_angle(d[1] @ R.T, (p[1] - foot) @ R.T)) @ R
    R = base_frame[:3, :3] @ R
    t = base_frame[:3, 3] - R @ foot
    return d @ R.T, p @ R.T + t


def _second_angle(direction: FloatArray, offset: FloatArray) -> float:
    """The angle about z (radians) of the second axis seen along the first (z):
    its direction's part normal to z, or, for a second axis parallel to the first,
    its offset from it (0 when it is coaxial)."""
    for v in (direction, offset):
        if math.hypot(v[0], v[1]) > 1e-9:
            return math.atan2(v[1], v[0])
    return 0.0


@dataclass(frozen=True)
class Closure:
    """A closed configuration: per leg its axes at its joint values, directions and
    points ``(legs, n, 3)`` (base coordinates, metres), the joint values ``(legs, n)``
    (radians for R, metres for P), the platform's centre ``(3,)`` and rotation
    ``(3, 3)``, and the largest residual component left (metres or unit-vector
    components)."""

    directions: FloatArray
    points: FloatArray
    joint_values: FloatArray
    platform_position: FloatArray
    platform_rotation: FloatArray
    residual: float


def _rotation(axis: int, angle: float) -> FloatArray:
    """The rotation ``(3, 3)`` by ``angle`` about the base axis ``axis`` (0-2)."""
    twist = np.zeros(6)
    twist[axis] = 1.0
    out: FloatArray = exp_twist(twist, angle)[:3, :3]
    return out


def _residuals_and_jacobians(
    types: Sequence[str],
    directions: FloatArray,
    points: FloatArray,
    platform_points: FloatArray,
    platform_directions: FloatArray | None,
    qs: FloatArray,
    position: FloatArray,
    rotation: FloatArray,
    pose: tuple[int, ...],
    parts: TwistParts | None = None,
) -> tuple[FloatArray, FloatArray]:
    """The closure residuals ``(B, m)`` and their Jacobians ``(B, m, legs n + len(pose))``
    over the joint values and ``pose`` of ``B`` configurations, each of its own legs
    of one shape: axes at zero ``directions``, ``points`` ``(B, legs, n, 3)``,
    couplings ``platform_points`` and ``platform_directions`` ``(B, legs, 3)``, joint
    values ``qs`` ``(B, legs, n)``, platform centres ``position`` ``(B, 3)`` and
    rotations ``rotation`` ``(B, 3, 3)`` (``parts`` as
    :func:`~catalog.synthesis.nature.axes_at` takes them, ``(B, legs, n)``).

    Per leg, with its last axis ``(d, p)`` at ``qs`` and its coupling point ``c =
    position + rotation b``: ``(p - c) × d`` (its length the distance of ``c`` from
    the axis, metres) and, unless ``platform_directions`` is None, ``d × rotation
    t`` (zero when the axis is along the coupling direction, either sense). Rows leg
    by leg, columns the joint values leg by leg, then the pose coordinates. Joint k
    moves the last axis by its moved twist ``[ω; v]``: ``dp = ω × p + v``, ``dd = ω
    × d``.
    """
    B, legs, n = qs.shape
    per_leg = 3 if platform_directions is None else 6
    moved_d, moved_p = axes_at(types, directions, points, qs, parts)
    twists = leg_twists(types, moved_d, moved_p)  # (B, legs, n, 6): the moved twists
    omega, v = twists[..., :3], twists[..., 3:]
    d, p = moved_d[:, :, -1], moved_p[:, :, -1]  # (B, legs, 3)
    arm = np.einsum("bij,blj->bli", rotation, platform_points)  # R b, (B, legs, 3)
    c = position[:, None] + arm
    residual = np.zeros((B, legs, per_leg))
    residual[..., :3] = cross(p - c, d)
    blocks = np.zeros((B, legs, per_leg, legs, n))
    dd = cross(omega, d[:, :, None])  # (B, legs, n, 3)
    dp = cross(omega, p[:, :, None]) + v
    point_rows = cross(dp, d[:, :, None]) + cross((p - c)[:, :, None], dd)
    each = np.arange(legs)
    blocks[:, each, :3, each] = point_rows.transpose(1, 0, 3, 2)
    pose_part = np.zeros((B, legs, per_leg, len(pose)))
    for col, coord in enumerate(pose):
        e = np.zeros(3)
        e[coord % 3] = 1.0
        dc = np.broadcast_to(e, arm.shape) if coord < 3 else cross(e, arm)
        pose_part[..., :3, col] = -cross(dc, d)
    if platform_directions is not None:
        t = np.einsum("bij,blj->bli", rotation, platform_directions)
        residual[..., 3:] = cross(d, t)
        direction_rows = cross(dd, t[:, :, None])
        blocks[:, each, 3:, each] = direction_rows.transpose(1, 0, 3, 2)
        for col, coord in enumerate(pose):
            if coord >= 3:
                e = np.zeros(3)
                e[coord - 3] = 1.0
                pose_part[..., 3:, col] = cross(d, cross(e, t))
    J = np.concatenate(
        [
            blocks.reshape(B, legs * per_leg, legs * n),
            pose_part.reshape(B, legs * per_leg, -1),
        ],
        axis=2,
    )
    return residual.reshape(B, -1), J


def _solve(
    types: Sequence[str],
    directions: FloatArray,
    points: FloatArray,
    platform_points: FloatArray,
    platform_directions: FloatArray | None,
    pose: tuple[int, ...],
    qs: FloatArray,
    position: FloatArray,
    tol: float | FloatArray,
    iterations: int,
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """Levenberg-Marquardt in its minimum-norm form from ``B`` guesses at once, each
    of its own legs (the arrays of :func:`_residuals_and_jacobians`; the rotations
    start at the identity), each on its own: the step ``-J^T (J J^T + mu I)^-1 r``,
    ``mu`` shrinking after a step that lowers ``|r|`` and growing otherwise, a guess
    left once its residual is below its ``tol`` (a number or ``(B,)``), its ``mu``
    past 1e8 or after ``iterations`` steps. The guesses share every array operation
    (a batch costs little more than one guess) and none depends on another. Returns
    the last joint values ``(B, legs, n)``, centres ``(B, 3)`` and rotations ``(B, 3,
    3)`` and the largest residual component ``(B,)`` there, closed or not."""
    count = len(qs)
    rotation = np.tile(np.eye(3), (count, 1, 1))
    damping = np.full(count, DAMPING_START)
    parts = twist_parts(leg_twists(types, directions, points))

    def evaluate(
        b: IntArray, q: FloatArray, x: FloatArray, R: FloatArray
    ) -> tuple[FloatArray, FloatArray]:
        return _residuals_and_jacobians(
            types,
            directions[b],
            points[b],
            platform_points[b],
            None if platform_directions is None else platform_directions[b],
            q,
            x,
            R,
            pose,
            parts.take(b),
        )

    qs, position = qs.copy(), position.copy()
    r, J = evaluate(np.arange(count), qs, position, rotation)
    cost = np.einsum("bi,bi->b", r, r)
    going = np.ones(count, dtype=bool)
    for _ in range(iterations):
        going &= np.max(np.abs(r), axis=1) >= tol
        which = np.flatnonzero(going)
        if not len(which):
            break
        steps = -damped_step(J[which], r[which], damping[which])
        trials = [
            step_pose(qs[b], position[b], rotation[b], step, pose)
            for b, step in zip(which, steps, strict=True)
        ]
        q_new = np.stack([t[0] for t in trials])
        x_new = np.stack([t[1] for t in trials])
        R_new = np.stack([t[2] for t in trials])
        r_new, J_new = evaluate(which, q_new, x_new, R_new)
        new_cost = np.einsum("bi,bi->b", r_new, r_new)
        better = new_cost < cost[which]
        taken = which[better]
        qs[taken], position[taken], rotation[taken] = q_new[better], x_new[better], R_new[better]
        r[taken], J[taken], cost[taken] = r_new[better], J_new[better], new_cost[better]
        damping[which] = next_damping(damping[which], better)
        going[which[damping[which] > DAMPING_LIMIT]] = False
    return qs, position, rotation, np.max(np.abs(r), axis=1)


def close_coupled(
    types: Sequence[str],
    directions: FloatArray,
    points: FloatArray,
    platform_points: FloatArray,
    platform_directions: FloatArray | None,
    motion: str,
    qs: FloatArray,
    position: FloatArray,
    *,
    tol: float,
    iterations: int = 200,
    level: bool = False,
) -> Closure | None:
    """Every leg closed at its platform coupling, or None when the residual does not
    fall below ``tol`` (metres; see :func:`design_size` for its scale).

    ``types`` ``(n,)`` the joint types ``R``/``P``; ``directions``, ``points``
    ``(legs, n, 3)`` each leg's axes at zero joint values, placed on its base frame
    (:func:`place_leg`; a P joint's point is any point of its line, used only when
    it is the last joint); ``platform_points`` ``(legs, 3)`` and
    ``platform_directions`` ``(legs, 3)`` (or None: the point only) the couplings
    in platform coordinates; ``qs`` ``(legs, n)`` the guessed joint values (radians
    for R, metres for P: give every leg its own, a symmetric guess is often
    singular) and ``position`` ``(3,)`` the guessed platform centre, the platform's
    rotation starting at the identity. The unknowns are the joint values and the
    pose coordinates ``motion`` allows (:data:`POSE_COORDINATES`; with ``level``
    the rotation is held; the coordinates not allowed keep the guess). A leg's
    residual: its last axis, moved by its joint values, through its coupling point
    moved by the platform pose, and along the coupling direction moved alike.
    """

    def one(a: FloatArray | None) -> FloatArray | None:
        return None if a is None else np.asarray(a, dtype=np.float64)[None]

    found = _attempts(
        types,
        np.asarray(directions, dtype=np.float64)[None],
        np.asarray(points, dtype=np.float64)[None],
        np.asarray(platform_points, dtype=np.float64)[None],
        one(platform_directions),
        motion,
        np.asarray(qs, dtype=np.float64)[None],
        np.asarray(position, dtype=np.float64)[None],
        tol=tol,
        iterations=iterations,
        level=level,
    )[0]
    return found if found.residual < tol else None


def _attempts(
    types: Sequence[str],
    directions: FloatArray,
    points: FloatArray,
    platform_points: FloatArray,
    platform_directions: FloatArray | None,
    motion: str,
    qs: FloatArray,
    positions: FloatArray,
    *,
    tol: float | FloatArray,
    iterations: int,
    level: bool,
) -> list[Closure]:
    """The last configurations of ``B`` closures solved together (:func:`_solve`),
    closed or not (their residuals say), each of
    its own legs: ``directions``, ``points`` ``(B, legs, n, 3)``, ``platform_points``,
    ``platform_directions`` ``(B, legs, 3)``, guesses ``qs`` ``(B, legs, n)`` and
    ``positions`` ``(B, 3)``, ``tol`` a number or ``(B,)``."""
    pose = tuple(c for c in POSE_COORDINATES[motion] if not level or c < 3)
    q, x, R, err = _solve(
        types,
        directions,
        points,
        platform_points,
        platform_directions,
        pose,
        qs,
        positions,
        tol,
        iterations,
    )
    moved_d, moved_p = axes_at(types, directions, points, q)
    return [Closure(moved_d[b], moved_p[b], q[b], x[b], R[b], float(err[b])) for b in range(len(q))]


def design_size(genes: CouplingGenes, points: FloatArray) -> float:
    """The length (metres) the closure's tolerance scales with: the two radii, the
    height, and the span of the drawn leg's axis points ``(n, 3)`` from its first."""
    span = float(np.max(np.linalg.norm(points - points[0], axis=1)))
    return genes.base_radius + genes.platform_radius + abs(genes.height) + span


def _clean(v: FloatArray) -> list[float]:
    return [round(float(c), _DECIMALS) + 0.0 for c in v]


def _tilting(motion: str) -> bool:
    """A platform that may tilt (two rotations or more and some translation) is
    closed level first, as ParRobLib closes its 3T2R and 3T3R robots."""
    coords = POSE_COORDINATES[motion]
    return sum(c >= 3 for c in coords) >= 2 and any(c < 3 for c in coords)


@dataclass(frozen=True)
class CouplingProblem:
    """The loop closure of one coupled design, set up: ``legs`` copies of a leg of
    joint ``types`` placed on their base frames, ``directions`` and ``points``
    ``(legs, n, 3)``; the couplings ``platform_points`` ``(legs, 3)`` and
    ``platform_directions`` ``(legs, 3)`` (None: the point only); the
    :data:`STARTS` guesses ``guess_q`` ``(STARTS, legs, n)`` and ``guess_x``
    ``(STARTS, 3)``; the tolerance ``tol`` (metres); and what the document says of
    it (``code``, ``seed``, ``genes``, ``actuated``)."""

    code: SerialCode
    seed: int
    genes: CouplingGenes
    actuated: int
    types: tuple[str, ...]
    directions: FloatArray
    points: FloatArray
    platform_points: FloatArray
    platform_directions: FloatArray | None
    guess_q: FloatArray
    guess_x: FloatArray
    tol: float

    @property
    def legs(self) -> int:
        return len(self.directions)

    def shape(self) -> tuple[object, ...]:
        """What problems solved in one batch share: joint types, legs, whether the
        couplings have directions, and the motion."""
        return (self.types, self.legs, self.platform_directions is None, self.genes.motion)


def coupling_problem(
    code: SerialCode,
    seed: int,
    genes: CouplingGenes,
    legs: int = 3,
    actuated: int = 0,
    axes: LegAxes | None = None,
    scale: float = 1.0,
) -> CouplingProblem:
    """The closure of ``legs`` copies of the leg that ``code`` and ``seed`` draw (or
    of ``axes``), its points scaled by ``scale`` about the drawing's origin (the
    relations of its axes kept), coupled by ``genes`` (see :func:`coupled_document`),
    set up. Raises :class:`~catalog.errors.CodeError` for a code that cannot be
    realised or an actuated joint the leg does not have."""
    if legs < 2 or legs > len(_LEG_NAMES):
        raise CodeError(f"a coupled design has 2 to {len(_LEG_NAMES)} legs, not {legs}")
    if not 0 <= actuated < code.n:
        raise CodeError(f"joint {actuated} is not one of the leg's {code.n} joints (0-based)")
    types, directions, points = (axes or drawn_axes(code, seed)).arrays()
    points = points * scale
    dims = genes.dimensions()
    bases = base_frames(genes.base, legs, dims)
    placed = [place_leg(directions, points, frame, genes.turn) for frame in bases]
    couplings = platform_frames(genes.platform, legs, dims)
    size = design_size(genes, points)
    spread = np.array([_SPREAD_R if t == "R" else _SPREAD_P * size for t in types])
    moving = [c for c in POSE_COORDINATES[genes.motion] if c < 3]
    rng = np.random.default_rng(seed)
    guess_q, guess_x = [], []
    for _ in range(STARTS):
        guess_q.append(rng.uniform(-1.0, 1.0, (legs, code.n)) * spread)
        position = np.array([0.0, 0.0, genes.height])
        position[moving] += rng.normal(0.0, _SPREAD_POSITION * size, len(moving))
        guess_x.append(position)
    return CouplingProblem(
        code=code,
        seed=seed,
        genes=genes,
        actuated=actuated,
        types=tuple(types),
        directions=np.stack([d for d, _ in placed]),
        points=np.stack([p for _, p in placed]),
        platform_points=couplings[:, :3, 3],
        platform_directions=None if genes.platform in POINT_ONLY else couplings[:, :3, 2],
        guess_q=np.stack(guess_q),
        guess_x=np.stack(guess_x),
        tol=1e-12 * size,
    )


@dataclass(frozen=True)
class Closed:
    """What the closure of a :class:`CouplingProblem` came to: the closure kept
    (None when no guess closed), the start it came from, and the smallest residual
    left over every attempt."""

    closure: Closure | None
    start: int
    closest: float


def close_problems(problems: Sequence[CouplingProblem]) -> list[Closed]:
    """Every problem closed, in one batch per :meth:`CouplingProblem.shape` and
    level: each problem's guesses, a tilting platform's level closures first; the
    closure kept is the first closed in the order start by start, level first. Each
    guess is its own Levenberg-Marquardt (:func:`_solve`): what a problem comes to
    does not depend on the others solved with it, to the bit."""
    found: list[dict[tuple[int, bool], Closure]] = [{} for _ in problems]
    wanted = [list(range(STARTS)) for _ in problems]
    groups: dict[tuple[object, ...], list[int]] = {}
    for i, problem in enumerate(problems):
        groups.setdefault(problem.shape(), []).append(i)
    for members in groups.values():
        motion = problems[members[0]].genes.motion
        for level in (True, False) if _tilting(motion) else (False,):
            jobs = [(i, s) for i in members for s in wanted[i]]
            if not jobs:
                break
            for (i, s), attempt in zip(jobs, _grouped_attempts(problems, jobs, level), strict=True):
                found[i][(s, level)] = attempt
            for i in members:
                closed = [s for s in wanted[i] if found[i][(s, level)].residual < problems[i].tol]
                wanted[i] = [s for s in wanted[i] if s < closed[0]] if closed else wanted[i]
    out = []
    for problem, attempts in zip(problems, found, strict=True):
        order = sorted(attempts, key=lambda k: (k[0], not k[1]))
        chosen = next((k for k in order if attempts[k].residual < problem.tol), None)
        out.append(
            Closed(
                closure=None if chosen is None else attempts[chosen],
                start=-1 if chosen is None else chosen[0],
                closest=min(a.residual for a in attempts.values()),
            )
        )
    return out


def _grouped_attempts(
    problems: Sequence[CouplingProblem], jobs: list[tuple[int, int]], level: bool
) -> list[Closure]:
    """The attempts of ``jobs`` (problem, start) of problems of one shape, solved in
    one batch; job by job when the batch's linear algebra fails, a job whose own
    fails left unclosed (an infinite residual)."""
    first = problems[jobs[0][0]]
    directions = [d for i, _ in jobs if (d := problems[i].platform_directions) is not None]
    try:
        return _attempts(
            first.types,
            np.stack([problems[i].directions for i, _ in jobs]),
            np.stack([problems[i].points for i, _ in jobs]),
            np.stack([problems[i].platform_points for i, _ in jobs]),
            np.stack(directions) if directions else None,
            first.genes.motion,
            np.stack([problems[i].guess_q[s] for i, s in jobs]),
            np.stack([problems[i].guess_x[s] for i, s in jobs]),
            tol=np.array([problems[i].tol for i, _ in jobs]),
            iterations=ITERATIONS,
            level=level,
        )
    except np.linalg.LinAlgError:
        if len(jobs) > 1:
            return [a for job in jobs for a in _grouped_attempts(problems, [job], level)]
        i, s = jobs[0]
        p = problems[i]
        return [Closure(p.directions, p.points, p.guess_q[s], p.guess_x[s], np.eye(3), math.inf)]


def coupled_document(
    code: SerialCode,
    seed: int,
    genes: CouplingGenes,
    legs: int = 3,
    actuated: int = 0,
    name: str | None = None,
    axes: LegAxes | None = None,
) -> dict[str, Any]:
    """The design document (``manipcat/1``, ``legs:`` form) of ``legs`` copies of the
    leg that ``code`` and ``seed`` draw (or of ``axes``, the leg given explicitly,
    whose code ``code`` is), coupled by ``genes`` and closed.

    Each leg goes onto its base frame (:func:`place_leg`); the closure
    (:func:`close_problems`) is tried from :data:`STARTS` guesses drawn from
    ``np.random.default_rng(seed)`` (every leg its own joint values, the platform
    centre about ``genes.height`` above the base), the first that closes kept.
    Legs ``A``, ``B``, ... with their own axes; joint ``actuated`` (0-based) of
    every leg actuated; the end-effector the platform, its point the platform's
    centre. Raises :class:`~catalog.errors.CodeError` for a code that cannot be
    realised, an actuated joint the leg does not have, or legs that close from no
    guess (naming the residual left).
    """
    problem = coupling_problem(code, seed, genes, legs, actuated, axes)
    return closed_document(problem, close_problems([problem])[0], name)


def closed_document(
    problem: CouplingProblem, closed: Closed, name: str | None = None
) -> dict[str, Any]:
    """:func:`coupled_document` of a problem closed by :func:`close_problems`.
    Raises :class:`~catalog.errors.CodeError` when it did not close."""
    code, seed, genes, legs = problem.code, problem.seed, problem.genes, problem.legs
    closure = closed.closure
    label = f"({code.n}, {code.x0}, {code.x1}, {code.x2}, {code.x3}, {code.x4})"
    if closure is None:
        raise CodeError(
            f"the {legs} legs of serial code {label} ({code.types()}), seed {seed}, do not "
            f"reach their platform couplings (G{genes.base}, P{genes.platform}, platform "
            f"{genes.height:g} m above the base, radii {genes.base_radius:g} m and "
            f"{genes.platform_radius:g} m, motion {genes.motion}): the closest of {STARTS} "
            f"starts leaves a residual of {closed.closest:.3g} (metres at a coupling point, "
            f"or a direction's unit-vector component), "
            f"above the tolerance {problem.tol:.3g}",
            [Problem("coupling", "the legs do not close at the platform couplings")],
        )
    out_legs = []
    for i in range(legs):
        joints = []
        for k, kind in enumerate(problem.types):
            d = closure.directions[i, k]
            axis: dict[str, Any] = {"direction": _clean(d / np.linalg.norm(d))}
            if kind == "R":
                axis["point"] = _clean(closure.points[i, k])
            entry: dict[str, Any] = {"type": kind, "axis": axis}
            if k == problem.actuated:
                entry["actuated"] = True
            joints.append(entry)
        out_legs.append({"name": _LEG_NAMES[i], "joints": joints})
    genome = {
        "code": code.as_dict(),
        "seed": seed,
        "legs": legs,
        "actuated": problem.actuated,
        "coupling": genes.as_dict(),
    }
    return {
        "format": "manipcat/1",
        "name": name or f"{legs}-{code.types()} {label} seed {seed} G{genes.base}P{genes.platform}",
        "description": (
            f"{legs} legs of serial code {label} ({code.types()}), geometry drawn with seed "
            f"{seed}, coupled to the base by G{genes.base} and to the platform by "
            f"P{genes.platform} (ParRobLib's methods) and closed"
        ),
        "base": "base",
        "end_effector": "platform",
        "end_effector_point": _clean(closure.platform_position),
        "legs": out_legs,
        "metadata": {
            "synthesis": {
                "genome": genome,
                "closure": {
                    "start": closed.start,
                    "platform_rotation": [_clean(r) for r in closure.platform_rotation],
                },
            }
        },
    }
