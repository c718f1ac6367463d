"""DOF, DOM and the motion type of a design: the figures ``manipcat analyze`` reports.

:func:`analyze_mobility` runs the numeric core on a design with geometry:
instantaneous DOF at the initial configuration, the finite DOF from following
the motion, the end-effector's DOM and motion type ``tTrR`` (r = rank of the
angular part of its twist space, t = DOM - r) with a qualifier checked along the
sampled motion, Grübler-Kutzbach, overconstraint, idle motions, locked joints,
actuation, and the six end-effector flags of SerRobLib's convention.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any

import numpy as np
from numpy.typing import NDArray

from catalog.errors import TimeBudgetExceededError
from catalog.kinematics import lie, linalg
from catalog.kinematics.linalg import MOTION_TOL
from catalog.kinematics.mechanism import Mechanism, build_mechanism
from catalog.kinematics.mobility import (
    FiniteMotion,
    State,
    ee_point_twists,
    follow_motion,
    row_norms,
    state,
    twist_rank,
    twist_ranks,
)
from catalog.model import Design
from catalog.topology.graph import grubler
from catalog.topology.space import SPACE_ORDER, motion_space

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class MobilityOptions:
    """How far the analysis may go: finite check on or off, time budget, size limit."""

    finite: bool = True
    time_budget: float = 10.0  # seconds per design
    max_axes: int = 600  # elementary axes per design


@dataclass(frozen=True)
class Mobility:
    """The numeric core's figures for one design (keys of DESIGN.md section 9)."""

    dof: int
    dof_instantaneous: int
    singular: bool  # the initial configuration is singular (either kind below)
    dom: int | None
    motion: str | None
    motion_qualifier: dict[str, Any] | None
    grubler: int  # spatial Grübler-Kutzbach count
    grubler_reduced: dict[str, Any] | None  # {"space": planar|spherical, "mobility": n}
    overconstraint: int  # dof - spatial count
    idle: int | None
    locked: list[str]
    actuation: dict[str, Any]
    ee_flags: list[int] | None
    finite_checked: bool
    #: the end-effector's DOM at the initial configuration itself
    dom_instantaneous: int | None = None
    #: the initial configuration is an end-effector singularity (DOM below the motion's)
    ee_singular: bool = False
    details: dict[str, Any] = field(default_factory=dict)

    def as_dict(self) -> dict[str, Any]:
        return {
            "dof": self.dof,
            "dof_instantaneous": self.dof_instantaneous,
            "singular": self.singular,
            "ee_singular": self.ee_singular,
            "dom": self.dom,
            "dom_instantaneous": self.dom_instantaneous,
            "motion": self.motion,
            "motion_qualifier": self.motion_qualifier,
            "grubler": self.grubler,
            "grubler_reduced": self.grubler_reduced,
            "overconstraint": self.overconstraint,
            "idle": self.idle,
            "locked": self.locked,
            "actuation": self.actuation,
            "ee_flags": self.ee_flags,
            "finite_checked": self.finite_checked,
        }


def _basis(mech: Mechanism, twists: FloatArray) -> FloatArray:
    """An orthonormal basis (6, k) of the span of twists (6, d), in scaled coordinates."""
    scaled = twists.copy()
    scaled[:3] *= mech.scale
    return linalg.span(scaled, reference=1.0)


def _closed(mech: Mechanism, twists: FloatArray) -> bool:
    """Whether the span of the twists is closed under the Lie bracket (a subalgebra)."""
    B = _basis(mech, twists)
    k = B.shape[1]
    if k < 2:
        return True
    real = B.copy()
    real[:3] /= mech.scale  # back to physical twists for the bracket
    first, second = _pairs(k)  # the pairs a < b, in order
    brackets = lie.bracket(real[:, first].T, real[:, second].T)  # (pairs, 6)
    brackets[:, :3] *= mech.scale
    brackets = brackets * mech.scale  # a bracket carries one more 1/length
    for br in brackets:
        residual = br - B @ (B.T @ br)
        if _norm(residual) > MOTION_TOL * max(1.0, _norm(br)):
            return False
    return True


@lru_cache(maxsize=64)
def _pairs(k: int) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    """``np.triu_indices(k, 1)``, kept (read-only): the index pairs ``a < b`` of ``k``."""
    first, second = np.triu_indices(k, 1)
    first.flags.writeable = False
    second.flags.writeable = False
    return first, second


def _norm(v: FloatArray) -> float:
    """``np.linalg.norm`` of a vector (the same number), without its dispatch."""
    return math.sqrt(float(v.dot(v)))


def _fixed_point(mech: Mechanism, twists: FloatArray) -> FloatArray | None:
    """The one point (about the reference origin) that every twist leaves at rest.

    None when there is no such point, or when it is not unique (all the twists
    rotate about one line).
    """
    omega, v = twists[:3].T, twists[3:].T
    if omega.shape[0] == 0:
        return None
    # v = c x w  <=>  [w]x c = -v
    A = lie.skew(omega).reshape(-1, 3)
    b = -v.reshape(-1)
    if linalg.rank(A * mech.scale, reference=1.0) < 3:
        return None
    c, *_ = np.linalg.lstsq(A, b, rcond=None)
    residual = A @ c - b
    size = max(float(np.max(np.abs(twists[3:]))), float(np.max(np.abs(twists[:3]))) * mech.scale)
    if float(np.max(np.abs(residual))) > MOTION_TOL * max(size, 1e-300):
        return None
    return np.asarray(c, dtype=np.float64)


def _qualifier(
    mech: Mechanism, st: State, samples: tuple[State, ...], dom: int, r: int
) -> dict[str, Any] | None:
    """The subgroup the end-effector's motion stays in, checked along the samples.

    In this order: ``translational`` (orientation constant), ``planar`` (one rotation
    direction, every point moving in parallel planes), ``spherical`` (one point at
    rest), ``Schoenflies`` (one rotation direction), ``parasitic`` (a twist set that
    is not closed under the Lie bracket, so the motion drifts out of it); none for
    a full 3T3R, and none for a rotation about one fixed axis, which lies in every
    subgroup through that axis.
    """
    if dom == 0 or mech.ee is None:
        return None
    T = st.ee_twists
    L = mech.scale
    moved = [s.D[mech.ee] for s in samples]
    every = np.hstack([T, *(s.ee_twists for s in samples)])

    def rotation_ok(axis: FloatArray | None) -> bool:
        for D in moved:
            R = D[:3, :3]
            if axis is None:
                if float(np.max(np.abs(R - np.eye(3)))) > MOTION_TOL:
                    return False
            elif _norm(R @ axis - axis) > MOTION_TOL:
                return False
        return True

    if r == 0:
        return {"type": "translational"} if rotation_ok(None) else None
    if dom == 1 and twist_rank(mech, every)[0] == 1:
        return None  # a rotation (or screw) about one fixed axis
    p_rel = mech.ee_point - mech.origin
    axis: FloatArray | None = None
    if r == 1:
        omega = T[:3]
        k = int(np.argmax(np.linalg.norm(omega, axis=0)))
        axis = omega[:, k] / np.linalg.norm(omega[:, k])
        if not rotation_ok(axis):
            axis = None
    if axis is not None:
        flat = float(np.max(np.abs(axis @ every[3:]))) <= MOTION_TOL * max(
            1.0, float(np.max(np.abs(every[3:])))
        )
        if flat and all(
            abs(float(axis @ (D[:3, :3] @ p_rel + D[:3, 3] - p_rel))) <= MOTION_TOL * L
            for D in moved
        ):
            return {"type": "planar", "normal": _vec(_canonical_direction(axis))}
    centre = _fixed_point(mech, every) if dom == r else None
    if centre is not None and all(
        _norm(D[:3, :3] @ centre + D[:3, 3] - centre) <= MOTION_TOL * L for D in moved
    ):
        return {"type": "spherical", "centre": _vec(centre + mech.origin)}
    if axis is not None:
        return {"type": "Schoenflies", "axis": _vec(_canonical_direction(axis))}
    if dom < 6 and not _closed(mech, T):
        return {"type": "parasitic"}
    return None


def _canonical_direction(d: FloatArray) -> FloatArray:
    """The unit vector with its largest component positive (a direction's sign is free)."""
    u = d / np.linalg.norm(d)
    k = int(np.argmax(np.abs(u)))
    result: FloatArray = u if u[k] > 0 else -u
    return result


def _vec(v: FloatArray) -> list[float]:
    return [float(round(c, 12)) + 0.0 for c in v]


def analyze_mobility(design: Design, options: MobilityOptions | None = None) -> Mobility:
    """DOF, DOM, motion type and the other figures of a design with geometry.

    Raises :class:`~catalog.errors.DesignError` without geometry,
    :class:`~catalog.errors.LimitExceededError` past ``options.max_axes`` and
    :class:`TimeBudgetExceededError` past ``options.time_budget``.
    """
    opts = options or MobilityOptions()
    deadline = time.perf_counter() + opts.time_budget
    mech = build_mechanism(design, max_axes=opts.max_axes)
    start = state(mech, np.zeros(mech.n_axes))
    inst = start.dof
    if opts.finite:
        finite: FiniteMotion = follow_motion(mech, start, deadline=deadline)
    else:
        finite = FiniteMotion(inst, (start,))
    dof = finite.dof
    samples = finite.points if finite.points else (start,)

    gk = grubler(design, 6)
    space = motion_space(design)
    reduced = (
        None
        if space == "spatial"
        else {"space": space, "mobility": grubler(design, SPACE_ORDER[space])}
    )
    # the DOM and motion type are those of the motion: read at its regular point of
    # highest end-effector rank (the initial configuration when it is one of those)
    regular = start if start.dof == dof or not finite.points else finite.points[0]
    dom_start: int | None = None
    ee_singular = False
    if mech.ee is not None:
        candidates = [start] + [st for st in finite.points if st is not start]
        if start.dof == dof:
            doms, angular = twist_ranks(mech, np.stack([st.ee_twists for st in candidates]))
            dom_start = int(doms[0])
        else:  # a singular start is not a point of the motion (and has another nullity)
            dom_start = twist_rank(mech, start.ee_twists)[0]
            doms, angular = np.full(1, -1), np.zeros(1, dtype=np.int64)
            if len(candidates) > 1:
                more = twist_ranks(mech, np.stack([st.ee_twists for st in candidates[1:]]))
                doms = np.concatenate([doms, more[0]])
                angular = np.concatenate([angular, more[1]])
        if dof == 0:
            dom, r = 0, 0
        else:
            best = int(np.argmax(doms))  # the first of the highest
            dom, r, regular = int(doms[best]), int(angular[best]), candidates[best]
            ee_singular = start.dof == dof and dom_start < dom
        motion = f"{dom - r}T{r}R"
        qualifier = _qualifier(mech, regular, samples if dof else (), dom, r)
        flags_tw = ee_point_twists(mech, regular) if dof else np.zeros((6, 0))
        ee_flags = _flags(mech, flags_tw)
    else:
        dom, r, motion, qualifier, ee_flags = None, 0, None, None, None

    locked = _locked(mech, samples if dof else ())
    actuators = int(np.sum(mech.actuated))
    if time.perf_counter() > deadline:
        raise TimeBudgetExceededError("the mobility analysis ran past its time budget")
    return Mobility(
        dof=dof,
        dof_instantaneous=inst,
        singular=inst != dof or ee_singular,
        dom=dom,
        motion=motion,
        motion_qualifier=qualifier,
        grubler=gk,
        grubler_reduced=reduced,
        overconstraint=dof - gk,
        idle=None if dom is None else dof - dom,
        locked=locked,
        actuation=_actuation(mech, regular, actuators, dom, dof),
        ee_flags=ee_flags,
        finite_checked=opts.finite,
        dom_instantaneous=dom_start,
        ee_singular=ee_singular,
    )


def _flags(mech: Mechanism, twists: FloatArray) -> list[int]:
    """``vx vy vz wx wy wz``: which components of the end-effector twist can be non-zero."""
    if twists.size == 0:
        return [0] * 6
    scaled = twists.copy()
    scaled[3:] *= mech.scale  # angular rows (here last) times L
    norms = row_norms(scaled)
    cut = float(linalg.cutoff(np.array([float(np.max(norms))]), reference=1.0)[0])
    return [int(x > cut) for x in norms]


def _locked(mech: Mechanism, samples: tuple[State, ...]) -> list[str]:
    """Design joints none of whose axes moves along the finite motion."""
    moving = np.zeros(mech.n_axes, dtype=bool)
    seen: list[FloatArray] = []  # states often share one null space (one array)
    for st in samples:
        if st.null.size and not any(st.null is other for other in seen):
            seen.append(st.null)
            moving |= row_norms(st.null) > MOTION_TOL
    joint_moves: dict[str, bool] = {}
    for jid, moves in zip(mech.joints, moving.tolist(), strict=True):
        joint_moves[jid] = joint_moves.get(jid, False) or moves
    return [jid for jid, moves in joint_moves.items() if not moves]


def _actuation(
    mech: Mechanism, st: State, actuators: int, dom: int | None, dof: int
) -> dict[str, Any]:
    """Actuator count against the DOM, and whether holding the actuators holds the EE."""
    target = dom if dom is not None else dof
    if actuators == 0:
        status = "none"
    elif actuators == target:
        status = "fully"
    elif actuators < target:
        status = "under"
    else:
        status = "redundant"
    holds: bool | None = None
    if dof and mech.ee is not None and actuators:
        # motions with every actuated axis still: does the end-effector stay put?
        free = linalg.null_space(st.null[mech.actuated], dof, reference=1.0)
        holds = twist_rank(mech, st.ee_twists @ free)[0] == 0 if free.size else True
    return {"actuators": actuators, "dom": dom, "status": status, "holds_end_effector": holds}
