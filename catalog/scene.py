"""The 3-D scene of a design at its initial configuration, for drawing it.

:func:`design_scene` gathers, as one JSON-ready mapping (lengths in metres, base frame):

- ``joints``: every joint (legs with ``repeat`` already expanded by the model) with its
  ``id``, ``leg`` (index into ``legs``, null for a joint on no leg), ``type``,
  ``actuated``, ``point`` (where it is drawn: the axis point of R, H, C; the crossing of
  a U's axes; an S's centre; an E's point; for a P, see below), ``centre`` (U and S: the
  point every axis of the joint passes through, else null) and ``axes``: its elementary
  axes as the numeric core expands them (:mod:`catalog.kinematics.mechanism`: R, P, H
  one; C an R and a P on one line; U two R; S three R through the centre; E two P and an
  R), each ``{id, kind, direction, point, located, actuated}``; ``direction`` is a unit
  vector (3,), ``point`` (3,) a point of the line. A prismatic axis has a direction
  only (``located`` false): its ``point`` is where it is drawn, between the located
  joints of the links it couples (a quarter of the length scale back along its
  direction from the carriage's side when only that side is located).
- ``axes``: the ids of every elementary axis, in the order of the joints: the order of
  the ``axes`` rows of every motion frame;
- ``legs``: ``{label, joints}`` per leg (``catalog.topology.graph.legs``);
- ``links``: per link ``{id, leg, role, points, closed}`` (``role`` ``base``, ``ee`` or
  ``link``; ``leg`` null for the base and the end-effector): the points (k, 3) of its
  joints (as drawn) in outline order; ``closed`` when they span a plane (a polygon:
  the base and the platform of a parallel design, a ternary link), else an open
  polyline (a binary link is one segment);
- ``relations``: the characteristic relations of :func:`catalog.topology.constraints.
  annotate` (adjacent pairs, parallel and concurrent sets, metric conditions), each
  ``{kind, relation, elements, axes, joints, declared}``: ``elements`` as the analysis
  names them (``A.J1``, ``U#2``), ``axes`` the elementary axes they stand for (a C's
  line is both its axes, an E's normal its R axis, an S's centre its three axes),
  ``joints`` their joints;
- ``motion``: sampled configurations along the finite motion (below).

The motion is sampled rather than linearised: at the initial configuration the null
space of the closure Jacobian (:func:`catalog.kinematics.mobility.state`) gives one
mode per instantaneous DOF. When the actuators are as many as the DOF and drive the
motion, mode k moves actuator k alone (the others held), else the modes are the null
space's orthonormal basis. Each mode is scaled so that the fastest drawn point (a
joint's point on either of its links, an end of an axis' segment) moves at unit
speed, and followed both ways in ``STEPS`` steps that move that point by about
``STEP`` times the length scale, every step projected back onto the closure equations
(Gauss-Newton, :func:`~catalog.kinematics.mobility.project`, holding the other
actuators where the modes are the actuators'): a few dozen small
decompositions,
cheaper than the finite check of the analysis, and on the loops where a first-order
motion would drift off them. A side that cannot be followed as far (a
step that does not close or stalls: a singularity, or the edge of the workspace with
the other actuators held) keeps the frames reached (``finite`` false). Per
mode: ``label``, ``actuated`` (the modes are the actuators'), ``rates`` (J,) (the
tangent at the start, per metre of the fastest point's travel: rad/m for R and H, m/m
for P), ``ee_twist`` (the end-effector point's velocity ``v`` (3,), m/m, and angular
velocity ``w`` (3,), rad/m, along that tangent; null without an end-effector),
``finite``, ``start`` and ``frames``: ``2 * STEPS + 1`` at most, in order along the
motion, the initial configuration among them (its index is ``start``), each ``{s, q,
axes, points, links}``: ``s`` the nominal travel of the fastest point from the start
(m, negative one way), ``q`` (J,) the joint variables (m), ``axes`` (J, 6) each axis'
``[point, direction]``, ``points`` (N, 3) each joint's drawn point, ``links`` each
link's points (as in ``links``).
Every body moves with its displacement from the initial configuration
(:func:`~catalog.kinematics.mobility.body_motions`): an axis with the body on its
``links[0]`` side (for P, the carriage's side), a link's points with the link.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from catalog import geometry
from catalog.errors import DesignError, ManipcatError, Problem
from catalog.kinematics import linalg
from catalog.kinematics.linalg import CLOSURE_TOL
from catalog.kinematics.mechanism import Mechanism, build_mechanism
from catalog.kinematics.mobility import (
    State,
    body_motions,
    closure_jacobian,
    closure_residual,
    current_twists,
    ee_point_twists,
    project,
    state,
)
from catalog.model import Design, Joint, JointType
from catalog.topology.constraints import annotate
from catalog.topology.graph import legs as design_legs

FloatArray = NDArray[np.float64]

#: steps each way along a mode of the motion, and each step's joint-space arc
#: relative to the length scale
STEPS = 5
STEP = 0.03
#: how far back along its direction a prismatic joint is drawn from its carriage's side,
#: relative to the length scale
_SLIDER = 0.25
#: each axis is drawn as a segment this long either side of its point, relative to the
#: length scale
AXIS_HALF_LENGTH = 0.35
#: decimals of every number written (micrometres, and 1e-6 of a unit vector)
_DIGITS = 6


class NoGeometryError(DesignError):
    """A design without geometry (its joints not located) has no scene."""

    def __init__(self, name: str, source: str | None = None) -> None:
        problem = Problem(
            "joints",
            f"the design {name!r} has no geometry (its joints are not located), "
            "so it has no 3-D scene",
        )
        ManipcatError.__init__(self, f"{name!r} has no geometry: {problem.message}", [problem])
        self.source = source


def _r(x: float) -> float:
    return round(float(x), _DIGITS) + 0.0


def _vec(v: FloatArray | tuple[float, ...]) -> list[float]:
    return [_r(c) for c in v]


def _leg_label(joint_ids: tuple[str, ...], index: int) -> str:
    prefixes = {jid.split(".", 1)[0] for jid in joint_ids if "." in jid}
    if len(prefixes) == 1 and all("." in jid for jid in joint_ids):
        return prefixes.pop()
    return str(index + 1)


def _u_centre(joint: Joint) -> FloatArray:
    """The point where a U joint's two axes cross (the midpoint of their common normal)."""
    assert joint.axes is not None
    (a, b) = joint.axes
    assert a.point is not None and b.point is not None
    p1, d1 = np.asarray(a.point, float), geometry.unit(np.asarray(a.direction, float))
    p2, d2 = np.asarray(b.point, float), geometry.unit(np.asarray(b.direction, float))
    n = np.cross(d1, d2)
    nn = float(n @ n)
    if nn < 1e-24:  # parallel axes (an invalid U): the first axis' point
        return p1
    w = p2 - p1
    t1 = float(np.cross(w, d2) @ n) / nn
    t2 = float(np.cross(w, d1) @ n) / nn
    out: FloatArray = 0.5 * ((p1 + t1 * d1) + (p2 + t2 * d2))
    return out


def _located_point(joint: Joint) -> FloatArray | None:
    """Where a joint is, when its geometry says (every type but P)."""
    t = joint.type
    if t is JointType.P:
        return None
    if t is JointType.U:
        return _u_centre(joint)
    if t is JointType.S:
        assert joint.centre is not None
        return np.asarray(joint.centre, float)
    if t is JointType.E:
        assert joint.point is not None
        return np.asarray(joint.point, float)
    assert joint.axis is not None and joint.axis.point is not None
    return np.asarray(joint.axis.point, float)


def _drawn_points(design: Design, scale: float) -> list[FloatArray]:
    """Each joint's drawn point: its located point, or for a P joint a point between
    the located joints of the links it couples (resolved as the neighbours are)."""
    joints = design.joints
    points: list[FloatArray | None] = [_located_point(j) for j in joints]
    on_link: dict[str, list[int]] = {}
    for i, j in enumerate(joints):
        for link in j.links:
            on_link.setdefault(link, []).append(i)

    def side(i: int, link: str) -> FloatArray | None:
        found = [p for k in on_link[link] if k != i and (p := points[k]) is not None]
        return np.mean(found, axis=0) if found else None

    while any(p is None for p in points):
        progress = False
        for i, j in enumerate(joints):
            if points[i] is not None:
                continue
            assert j.axis is not None
            d = geometry.unit(np.asarray(j.axis.direction, float))
            tail, head = side(i, j.links[0]), side(i, j.links[1])
            if tail is not None and head is not None:
                points[i] = 0.5 * (tail + head)
            elif head is not None:
                points[i] = head - _SLIDER * scale * d
            elif tail is not None:
                points[i] = tail + _SLIDER * scale * d
            else:
                continue
            progress = True
        if not progress:  # nothing located around: the first one from the origin
            i = next(k for k, p in enumerate(points) if p is None)
            axis = joints[i].axis
            assert axis is not None
            points[i] = _SLIDER * scale * geometry.unit(np.asarray(axis.direction, float))
    return [p for p in points if p is not None]


def _outline(points: FloatArray, tol: float) -> tuple[list[int], bool]:
    """The order of points (k, 3) around their outline, and whether it is closed (they
    span a plane); collinear points in order along their line."""
    k = len(points)
    if k <= 2:
        return list(range(k)), False
    centred = points - points.mean(axis=0)
    _, s, vt = np.linalg.svd(centred)
    u = centred @ vt[0]
    if s[1] <= tol:  # on one line: a polyline along it
        return [int(i) for i in np.argsort(u, kind="stable")], False
    v = centred @ vt[1]
    angles = np.arctan2(v, u)
    return [int(i) for i in np.argsort(angles, kind="stable")], True


def _element_axes(design: Design, mech: Mechanism) -> dict[str, list[str]]:
    """The elementary axes each annotation element stands for."""
    by_joint: dict[str, list[str]] = {}
    for name, jid in zip(mech.names, mech.joints, strict=True):
        by_joint.setdefault(jid, []).append(name)
    out: dict[str, list[str]] = {}
    for j in design.joints:
        names = by_joint[j.id]
        if j.type is JointType.U:
            out[f"{j.id}#1"], out[f"{j.id}#2"] = [names[0]], [names[1]]
        elif j.type is JointType.E:
            out[j.id] = [names[2]]  # the plane's normal: its rotation axis
        else:
            out[j.id] = list(names)
    return out


def _relations(design: Design, mech: Mechanism) -> list[dict[str, Any]]:
    annotations = annotate(design)
    axes_of = _element_axes(design, mech)
    joint_of = dict(zip(mech.names, mech.joints, strict=True))

    def entry(kind: str, relation: str, elements: list[str], declared: bool) -> dict[str, Any]:
        axes = [a for e in elements for a in axes_of.get(e, [])]
        joints = list(dict.fromkeys(joint_of[a] for a in axes))
        return {
            "kind": kind,
            "relation": relation,
            "elements": elements,
            "axes": axes,
            "joints": joints,
            "declared": declared,
        }

    out = [entry("pair", r.relation, list(r.axes), r.declared) for r in annotations.relations]
    for s in annotations.sets:
        item = entry("set", s.relation, list(s.axes), s.declared)
        if s.point is not None:
            item["point"] = _vec(s.point)
        out.append(item)
    for m in annotations.metric:
        elements = list(dict.fromkeys(a for _, axes, _ in m.quantities for a in axes))
        out.append(entry("metric", "metric", elements, True))
    return out


def _modes(mech: Mechanism, st: State) -> tuple[FloatArray, list[str], bool]:
    """Unit tangents (J, d) of the modes at a state, their labels, and whether they are
    the actuators' (mode k moving actuator k alone)."""
    null = st.null
    d = null.shape[1]
    actuated = np.flatnonzero(mech.actuated)
    if d and len(actuated) == d:
        A = null[actuated]
        if linalg.rank(A, reference=1.0) == d:
            U = null @ np.linalg.inv(A)
            U /= np.linalg.norm(U, axis=0)
            labels = [f"{mech.names[a]} driven, the other actuators held" for a in actuated]
            return U, labels, True
    return null.copy(), [f"motion {k + 1} of {d}" for k in range(d)], False


def _frame(
    mech: Mechanism,
    q: FloatArray,
    s: float,
    anchors: FloatArray,
    anchor_body: NDArray[np.int64],
    joint_points: FloatArray,
    joint_body: NDArray[np.int64],
    link_vertices: list[tuple[int, list[int]]],
) -> dict[str, Any]:
    """One configuration's drawing: every axis, joint point and link moved with its body."""
    D = body_motions(mech, q) if q.any() else np.broadcast_to(np.eye(4), (len(mech.bodies), 4, 4))
    R = D[:, :3, :3]
    t = D[:, :3, 3]
    dirs = np.einsum("jab,jb->ja", R[mech.tail], mech.directions)
    pts = np.einsum("jab,jb->ja", R[anchor_body], anchors) + t[anchor_body]
    jp = np.einsum("jab,jb->ja", R[joint_body], joint_points) + t[joint_body]
    links = [
        [_vec(R[body] @ joint_points[k] + t[body]) for k in members]
        for body, members in link_vertices
    ]
    return {
        "s": _r(s),
        "q": _vec(q),
        "axes": [_vec(np.concatenate([p, n])) for p, n in zip(pts, dirs, strict=True)],
        "points": [_vec(p) for p in jp],
        "links": links,
    }


def design_scene(design: Design) -> dict[str, Any]:
    """The scene of a design with geometry (module docstring); raises
    :class:`NoGeometryError` for a design without."""
    if not design.has_geometry:
        raise NoGeometryError(design.name)
    mech = build_mechanism(design)
    scale = mech.scale
    body = {name: i for i, name in enumerate(mech.bodies)}
    drawn = _drawn_points(design, scale)
    index = {j.id: i for i, j in enumerate(design.joints)}

    leg_list, _ = design_legs(design)
    leg_of: dict[str, int] = {}
    link_leg: dict[str, int] = {}
    legs_out = []
    for n, leg in enumerate(leg_list):
        legs_out.append({"label": _leg_label(leg.joints, n), "joints": list(leg.joints)})
        for jid in leg.joints:
            leg_of.setdefault(jid, n)
        for link_id in leg.links:
            link_leg.setdefault(link_id, n)

    # the elementary axes, where each is drawn and which body carries it
    anchors = np.empty((mech.n_axes, 3))
    anchor_body = np.empty(mech.n_axes, dtype=np.int64)
    joints_out: list[dict[str, Any]] = []
    by_joint: dict[str, list[int]] = {}
    for a, jid in enumerate(mech.joints):
        by_joint.setdefault(jid, []).append(a)
    for j in design.joints:
        i = index[j.id]
        axes = []
        for a in by_joint[j.id]:
            prismatic = mech.kinds[a] == "P"
            anchors[a] = drawn[i] if prismatic else mech.points[a]
            anchor_body[a] = mech.head[a] if prismatic else mech.tail[a]
            axes.append(
                {
                    "id": mech.names[a],
                    "kind": mech.kinds[a],
                    "direction": _vec(mech.directions[a]),
                    "point": _vec(anchors[a]),
                    "located": not prismatic,
                    "actuated": bool(mech.actuated[a]),
                }
            )
        centre = drawn[i] if j.type in (JointType.U, JointType.S) else None
        joints_out.append(
            {
                "id": j.id,
                "leg": leg_of.get(j.id),
                "type": j.type.value,
                "actuated": j.actuated,
                "links": list(j.links),
                "point": _vec(drawn[i]),
                "centre": None if centre is None else _vec(centre),
                "axes": axes,
            }
        )

    # links: the drawn points of their joints, in outline order
    tol = design.tolerance().length
    links_out: list[dict[str, Any]] = []
    link_vertices: list[tuple[int, list[int]]] = []
    for link in design.links:
        members = [index[j.id] for j in design.joints if link.id in j.links]
        members = list(dict.fromkeys(members))
        pts = np.array([drawn[k] for k in members]).reshape(-1, 3)
        order, closed = _outline(pts, tol)
        ordered = [members[k] for k in order]
        role = design.role(link.id)
        links_out.append(
            {
                "id": link.id,
                "leg": None if role != "link" else link_leg.get(link.id),
                "role": role,
                "points": [_vec(drawn[k]) for k in ordered],
                "closed": closed,
            }
        )
        link_vertices.append((body[link.id], ordered))

    joint_points = np.array(drawn).reshape(-1, 3)
    # a joint's drawn point moves with the body on its links[1] side (a P's carriage)
    joint_body = np.array([body[j.links[1]] for j in design.joints], dtype=np.int64)

    start = state(mech, np.zeros(mech.n_axes))
    U, labels, driven = _modes(mech, start)
    ee_tw = ee_point_twists(mech, start) if mech.ee is not None else None
    rate_unit = np.where(np.array(mech.kinds) == "P", 1.0, mech.w)
    # what is drawn, each on the body carrying it: the joints' points on both their links,
    # and the ends of the axes' segments
    half = AXIS_HALF_LENGTH * scale
    sides = [[body[j.links[side]] for j in design.joints] for side in (0, 1)]
    carriers = np.concatenate([*sides, anchor_body, anchor_body]).astype(np.int64)
    marks = np.concatenate(
        [joint_points, joint_points, anchors + half * mech.directions,
         anchors - half * mech.directions]
    ) - mech.origin  # fmt: skip
    modes = []
    for k in range(U.shape[1]):
        speed = _fastest(mech, start.twists, U[:, k], carriers, marks)
        if not speed > 1e-9:  # a mode that moves nothing drawn
            speed = 1.0
        tangent = U[:, k] / speed  # the fastest drawn point moves at unit speed
        frames, finite = _follow(mech, start, k, driven, STEP * scale / speed)
        ee = None
        if ee_tw is not None:
            tw = ee_tw @ (start.null.T @ tangent)
            ee = {"v": _vec(tw[:3]), "w": _vec(tw[3:])}
        modes.append(
            {
                "label": labels[k],
                "actuated": driven,
                "rates": _vec(tangent * rate_unit),
                "ee_twist": ee,
                "finite": finite,
                "start": next(n for n, (x, _) in enumerate(frames) if x == 0.0),
                "frames": [
                    _frame(
                        mech,
                        q,
                        x * speed,
                        anchors,
                        anchor_body,
                        joint_points,
                        joint_body,
                        link_vertices,
                    )
                    for x, q in frames
                ],
            }
        )

    return {
        "name": design.name,
        "units": "m",
        "base": design.base,
        "end_effector": design.end_effector,
        "ee_point": _vec(mech.ee_point),
        "scale": _r(scale),
        "axis_half_length": _r(half),
        "bounds": {
            "min": _vec(joint_points.min(axis=0)),
            "max": _vec(joint_points.max(axis=0)),
        },
        "joints": joints_out,
        "axes": list(mech.names),
        "legs": legs_out,
        "links": links_out,
        "relations": _relations(design, mech),
        "motion": {
            "kind": "sampled",
            "dof_instantaneous": start.dof,
            "steps": STEPS,
            "step": _r(STEP * scale),
            "modes": modes,
        },
    }


def _fastest(
    mech: Mechanism,
    twists: FloatArray,
    u: FloatArray,
    bodies: NDArray[np.int64],
    points: FloatArray,
) -> float:
    """The largest speed of the points (N, 3, about the reference origin) carried by
    ``bodies`` (N,) along the joint rates ``u`` (J,)."""
    body_twists = mech.paths @ (u[:, None] * twists)  # (B, 6): [w; v at the origin]
    tw = body_twists[bodies]
    v = tw[:, 3:] + np.cross(tw[:, :3], points)
    return float(np.max(np.linalg.norm(v, axis=1), initial=0.0))


def _follow(
    mech: Mechanism, start: State, k: int, driven: bool, h: float
) -> tuple[list[tuple[float, FloatArray]], bool]:
    """Configurations ``(x, q)`` along mode ``k`` both ways from the start, ``STEPS``
    steps of ``h`` (m of joint-space arc) each way, in order of the arc ``x`` travelled,
    and whether every step closed."""
    finite = True
    held = mech.actuated.copy()
    held[np.flatnonzero(mech.actuated)[k]] = False
    sides: list[list[tuple[float, FloatArray]]] = []
    for sign in (-1.0, 1.0):
        reached: list[tuple[float, FloatArray]] = []
        st = start
        previous: FloatArray | None = None
        q = start.q
        for n in range(1, STEPS + 1):
            U, _, _ = _modes(mech, st) if driven else (st.null, [], False)
            if driven:
                tangent = U[:, k] * sign
            else:  # the tangent so far, carried onto this null space
                seed = start.null[:, k] * sign if previous is None else previous
                tangent = U @ (U.T @ seed)
            norm = math.sqrt(float(tangent @ tangent))
            if U.shape[1] != start.dof or norm < 1e-6:
                finite = False
                break
            tangent = tangent / norm
            if previous is not None and float(tangent @ previous) < 0.0:
                tangent = -tangent
            if driven:
                q_new, ok = _project_holding(mech, q + h * tangent, held)
            else:
                q_new, ok = project(mech, q + h * tangent)
            if not ok or float(np.linalg.norm(q_new - q)) < 0.5 * h:
                finite = False
                break
            q, previous = q_new, tangent
            reached.append((sign * n * h, q))
            if n < STEPS:
                st = state(mech, q)
        sides.append(reached)
    below, above = sides
    return [*reversed(below), (0.0, start.q), *above], finite


def _project_holding(
    mech: Mechanism, q: FloatArray, held: NDArray[np.bool_], max_iter: int = 30
) -> tuple[FloatArray, bool]:
    """Gauss-Newton back onto the closure equations from ``q`` (J,) moving only the
    axes not ``held`` (damped minimum-norm steps, as
    :func:`~catalog.kinematics.mobility.project_many`); the configuration reached and
    whether it closes."""
    q = q.copy()
    free = ~held
    if mech.n_loops == 0:
        return q, True
    previous = math.inf
    for _ in range(max_iter):
        D = body_motions(mech, q)
        r = closure_residual(mech, q, D)
        size = float(np.max(np.abs(r)))
        if not math.isfinite(size) or size > 1e3 * previous:
            return q, False
        if size < 1e-4 * CLOSURE_TOL or (size < CLOSURE_TOL and size > 0.25 * previous):
            return q, True
        previous = min(previous, size)
        J = closure_jacobian(mech, current_twists(mech, D))[:, free]
        q[free] += linalg.solve_many(J[None], -r[None])[0] * mech.scale
    return q, float(np.max(np.abs(closure_residual(mech, q)))) < CLOSURE_TOL
