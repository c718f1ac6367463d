"""A design as arrays for the numeric core: elementary one-DOF axes on a body graph.

Every joint is expanded into elementary axes, each one degree of freedom with
its own normalised variable (paper section 4 and DESIGN.md section 5):

- R, P, H: one axis (H: a screw of the given pitch);
- C: an R then a P along the same line;
- U: two R, the first on the side of ``links[0]`` (names ``J#1``, ``J#2``);
- S: three R through the centre along the base x, y, z axes (``J#1..#3``);
- E: two P in the plane and an R along its normal (``J#1..#3``).

Multi-axis joints get virtual bodies between their axes (``J#cross``,
``J#s1`` ...). Each axis couples a ``tail`` body to a ``head`` body (the joint's
``links[0]`` and ``links[1]`` sides). The unit twist of axis j at the initial
configuration is the paper's normalised line ``l = [w n̂; m̂]`` (eq. 9) measured
from a reference origin chosen by rule 1 of section 5 (no axis through it), so
all joint variables are lengths (q = r θ) and a prismatic joint is w = 0.

A spanning tree of the body graph rooted at the base gives every body a path
from the base; every axis outside the tree (a chord) closes one independent
loop, and ``loops`` holds, per loop, the signs with which the axes' twists add
up to zero (the structure equations of eq. 34, for any graph).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from itertools import pairwise
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from catalog import geometry
from catalog.errors import DesignError, LimitExceededError, Problem
from catalog.kinematics import lie
from catalog.model import JOINT_FREEDOM, Design, Joint, JointType

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

_BASIS = np.eye(3)


@dataclass(frozen=True)
class Mechanism:
    """Arrays of a design's elementary axes and its body graph (see module docstring).

    Shapes: ``J`` axes, ``B`` bodies, ``L`` independent loops.
    """

    names: tuple[str, ...]  # (J,) axis names: "J1", "J3#2"
    joints: tuple[str, ...]  # (J,) the design joint of each axis
    kinds: tuple[str, ...]  # (J,) "R", "P" or "H"
    twists: FloatArray  # (J, 6) unit twists [w n; m_hat] at the initial configuration
    w: FloatArray  # (J,) joint natures, 1/m (0 for P)
    directions: FloatArray  # (J, 3) unit axis directions (sliding direction for P)
    points: FloatArray  # (J, 3) a point of each R/H axis, base frame (zeros for P)
    pitch: FloatArray  # (J,) m/rad, 0 but for H
    tail: IntArray  # (J,) body on the links[0] side
    head: IntArray  # (J,) body on the links[1] side
    actuated: NDArray[np.bool_]  # (J,)
    bodies: tuple[str, ...]  # (B,)
    base: int
    ee: int | None
    order: IntArray  # bodies in breadth-first order from the base
    parent_axis: IntArray  # (B,) tree axis reaching each body (-1 for the base)
    parent_body: IntArray  # (B,)
    tree_sign: FloatArray  # (B,) +1 when the tree axis is traversed tail -> head
    paths: FloatArray  # (B, J) signs of the axes on each body's tree path
    loops: FloatArray  # (L, J) signs of the axes around each independent loop
    chords: IntArray  # (L,) the axis closing each loop
    origin: FloatArray  # (3,) reference origin (base frame), no axis through it
    scale: float  # length scale of the design, m
    ee_point: FloatArray  # (3,) end-effector point, base frame (origin when none)
    #: (J,) the sign of each axis as the tree runs along it: ``tree_sign`` of the body a
    #: tree axis reaches, +1 for chords
    axis_signs: FloatArray
    #: the tree by depth from the base: per level the bodies, their parent bodies and the
    #: tree axes reaching them (``IntArray`` each), so that poses along the tree are one
    #: stacked product per level
    levels: tuple[tuple[IntArray, IntArray, IntArray], ...]

    @cached_property
    def twist_parts(self) -> lie.TwistParts:
        """The parts of :attr:`twists` that every pose along the tree reads
        (:func:`catalog.kinematics.lie.twist_parts`), taken apart once."""
        return lie.twist_parts(self.twists)

    @cached_property
    def tree_levels(self) -> tuple[tuple[IntArray | int, IntArray | int, IntArray | int], ...]:
        """:attr:`levels`, with a level of one body as plain indices (the same poses,
        read as views rather than copies)."""
        return tuple(
            (int(b[0]), int(p[0]), int(a[0])) if len(b) == 1 else (b, p, a)
            for b, p, a in self.levels
        )

    @property
    def n_axes(self) -> int:
        return len(self.names)

    @property
    def n_loops(self) -> int:
        return int(self.loops.shape[0])


class _Axis(NamedTuple):
    name: str
    joint: str
    kind: str
    direction: tuple[float, float, float]  # as given (normalised later, all at once)
    point: tuple[float, float, float]
    pitch: float
    tail: str
    head: str
    actuated: bool


_ZERO = (0.0, 0.0, 0.0)
_BASIS_ROWS = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))


def _expand(joint: Joint) -> list[_Axis]:
    """The joint's elementary axes, each actuated when the joint's actuator drives it
    (``joint.actuators``, numbered as the axes ``J#1``, ``J#2`` ...)."""
    a, b = joint.links
    jid = joint.id
    driven = joint.actuators
    t = joint.type
    if t is JointType.R or t is JointType.H or t is JointType.P:
        assert joint.axis is not None
        p = _ZERO if joint.axis.point is None else joint.axis.point
        pitch = float(joint.pitch or 0.0) if t is JointType.H else 0.0
        return [_Axis(jid, jid, t.value, joint.axis.direction, p, pitch, a, b, 1 in driven)]
    if t is JointType.C:
        assert joint.axis is not None and joint.axis.point is not None
        d, p = joint.axis.direction, joint.axis.point
        mid = f"{jid}#c"
        return [
            _Axis(f"{jid}#1", jid, "R", d, p, 0.0, a, mid, 1 in driven),
            _Axis(f"{jid}#2", jid, "P", d, _ZERO, 0.0, mid, b, 2 in driven),
        ]
    if t is JointType.U:
        assert joint.axes is not None
        mid = f"{jid}#cross"
        (u1, u2) = joint.axes
        assert u1.point is not None and u2.point is not None
        return [
            _Axis(f"{jid}#1", jid, "R", u1.direction, u1.point, 0.0, a, mid, 1 in driven),
            _Axis(f"{jid}#2", jid, "R", u2.direction, u2.point, 0.0, mid, b, 2 in driven),
        ]
    if t is JointType.S:
        assert joint.centre is not None
        c = joint.centre
        chain = (a, f"{jid}#s1", f"{jid}#s2", b)
        return [
            _Axis(f"{jid}#{k + 1}", jid, "R", _BASIS_ROWS[k], c, 0.0, chain[k], chain[k + 1],
                  k + 1 in driven)
            for k in range(3)
        ]  # fmt: skip
    assert joint.normal is not None and joint.point is not None
    normal = geometry.unit(np.asarray(joint.normal, dtype=float))
    e = _BASIS[int(np.argmin(np.abs(normal)))]
    u = geometry.unit(geometry.cross(normal, e))
    v = geometry.cross(normal, u)
    chain = (a, f"{jid}#e1", f"{jid}#e2", b)
    c = joint.point
    n_t, u_t, v_t = (_triple(x) for x in (normal, u, v))
    return [
        _Axis(f"{jid}#1", jid, "P", u_t, _ZERO, 0.0, chain[0], chain[1], 1 in driven),
        _Axis(f"{jid}#2", jid, "P", v_t, _ZERO, 0.0, chain[1], chain[2], 2 in driven),
        _Axis(f"{jid}#3", jid, "R", n_t, c, 0.0, chain[2], chain[3], 3 in driven),
    ]


def _triple(x: FloatArray) -> tuple[float, float, float]:
    a, b, c = x.tolist()
    return (a, b, c)


def unit_twists(
    directions: FloatArray,
    points: FloatArray,
    prismatic: NDArray[np.bool_],
    pitch: FloatArray,
    origin: FloatArray,
) -> tuple[FloatArray, FloatArray]:
    """Normalised unit twists ``(J, 6)`` and natures ``w`` ``(J,)`` about ``origin``.

    R: ``[w n̂; m̂]`` with ``m = (p - origin) × n̂``, ``w = 1/|m|`` (eq. 5, 9);
    P: ``[0; ŝ]``; H: ``[w n̂; m̂ + pitch w n̂]`` (the screw's translation per unit q).
    """  # fmt: skip
    n_hat, m_hat, w = geometry.joint_nature(directions, points - origin, prismatic)
    return _twists(n_hat, m_hat, w, prismatic, pitch), w


def _twists(
    n_hat: FloatArray,
    m_hat: FloatArray,
    w: FloatArray,
    prismatic: NDArray[np.bool_],
    pitch: FloatArray,
) -> FloatArray:
    """The unit twists ``(J, 6)`` of :func:`unit_twists` from the joint locations."""
    out = np.empty((len(w), 6))
    np.multiply(w[:, None], n_hat, out=out[:, :3])
    np.add(m_hat, (pitch * w)[:, None] * n_hat, out=out[:, 3:])
    if prismatic.any():
        out[prismatic, 3:] = m_hat[prismatic]
    return out


def build_mechanism(design: Design, *, max_axes: int = 600) -> Mechanism:
    """Expand a design with geometry into a :class:`Mechanism`.

    Raises :class:`DesignError` for a design without geometry and
    :class:`LimitExceededError` past ``max_axes`` elementary axes.
    """
    if not design.has_geometry:
        raise DesignError(
            [Problem("joints", "the design has no geometry: its mobility cannot be computed")]
        )
    n_axes = sum(JOINT_FREEDOM[joint.type] for joint in design.joints)  # one axis a freedom
    if n_axes > max_axes:
        raise LimitExceededError(
            f"the design expands into {n_axes} elementary axes, more than the limit of {max_axes}",
            [Problem("joints", f"{n_axes} elementary axes exceed the limit of {max_axes}")],
        )
    axes = [ax for joint in design.joints for ax in _expand(joint)]
    index = {link.id: i for i, link in enumerate(design.links)}
    tail: list[int] = []
    head: list[int] = []
    for ax in axes:
        tail.append(index.setdefault(ax.tail, len(index)))
        head.append(index.setdefault(ax.head, len(index)))
    body_names = tuple(index)
    names, joints, kinds, raw_directions, raw_points, pitches, _, _, actuated = zip(
        *axes, strict=True
    )
    directions = geometry.unit(np.array(raw_directions, dtype=np.float64))
    points = np.array(raw_points, dtype=np.float64)
    prismatic = np.array([kind == "P" for kind in kinds], dtype=bool)
    pitch = np.array(pitches, dtype=np.float64)
    origin, n_hat, m_hat, w = geometry.reference_natures(directions, points, prismatic)
    twists = _twists(n_hat, m_hat, w, prismatic, pitch)

    tree = _spanning_tree(len(body_names), index[design.base], tail, head)
    ee = index[design.end_effector] if design.end_effector is not None else None
    if design.end_effector_point is not None:
        ee_point = np.asarray(design.end_effector_point, dtype=float)
    elif ee is not None:
        near = [j for j in range(n_axes) if ee in (tail[j], head[j]) and kinds[j] != "P"]
        ee_point = points[near].mean(axis=0) if near else origin.copy()
    else:
        ee_point = origin.copy()
    return Mechanism(
        names=names,
        joints=joints,
        kinds=kinds,
        twists=twists,
        w=w,
        directions=directions,
        points=points,
        pitch=pitch,
        tail=np.array(tail, dtype=np.int64),
        head=np.array(head, dtype=np.int64),
        actuated=np.array(actuated, dtype=bool),
        bodies=body_names,
        base=index[design.base],
        ee=ee,
        order=tree.order,
        parent_axis=tree.parent_axis,
        parent_body=tree.parent_body,
        tree_sign=tree.tree_sign,
        paths=tree.paths,
        loops=tree.loops,
        chords=tree.chords,
        origin=origin,
        scale=design.length_scale(),
        ee_point=ee_point,
        axis_signs=tree.axis_signs,
        levels=tree.levels,
    )


class _Tree(NamedTuple):
    order: IntArray
    parent_axis: IntArray
    parent_body: IntArray
    tree_sign: FloatArray
    paths: FloatArray
    loops: FloatArray
    chords: IntArray
    axis_signs: FloatArray
    levels: tuple[tuple[IntArray, IntArray, IntArray], ...]


def _spanning_tree(n_bodies: int, base: int, tail: list[int], head: list[int]) -> _Tree:
    """The breadth-first spanning tree of the body graph from ``base`` and its loops
    (the fields of :class:`Mechanism` of the same names); axes are taken in order."""
    n_axes = len(tail)
    incident: list[list[int]] = [[] for _ in range(n_bodies)]
    for j in range(n_axes):
        incident[tail[j]].append(j)
        incident[head[j]].append(j)
    parent_axis = [-1] * n_bodies
    parent_body = [-1] * n_bodies
    tree_sign = [0.0] * n_bodies
    depth = [0] * n_bodies
    axis_signs = [1.0] * n_axes
    in_tree = [False] * n_axes
    seen = [False] * n_bodies
    seen[base] = True
    order = [base]
    rows = [[0.0] * n_axes for _ in range(n_bodies)]  # the rows of ``paths``
    k = 0
    while k < len(order):  # order grows as the queue of the breadth-first search
        body = order[k]
        k += 1
        for j in incident[body]:
            forward = tail[j] == body
            other = head[j] if forward else tail[j]
            if seen[other]:
                continue
            seen[other] = True
            in_tree[j] = True
            sign = 1.0 if forward else -1.0
            parent_axis[other], parent_body[other], tree_sign[other] = j, body, sign
            axis_signs[j] = sign
            depth[other] = depth[body] + 1
            row = rows[other] = rows[body][:]
            row[j] = sign
            order.append(other)
    paths = np.array(rows, dtype=np.float64).reshape(n_bodies, n_axes)
    chords = [j for j in range(n_axes) if not in_tree[j]]
    if chords:
        loops = paths[[tail[j] for j in chords]] - paths[[head[j] for j in chords]]
        loops[range(len(chords)), chords] += 1.0
    else:  # a tree (a serial chain): no loop
        loops = np.zeros((0, n_axes))
    # breadth-first order runs level by level: each level is a slice of it
    order_array = np.array(order, dtype=np.int64)
    parent_body_array = np.array(parent_body, dtype=np.int64)
    parent_axis_array = np.array(parent_axis, dtype=np.int64)
    reached = order_array[1:]
    reached_parents = parent_body_array[reached]
    reached_axes = parent_axis_array[reached]
    bounds = [0]
    for k in range(1, len(order) - 1):
        if depth[order[k + 1]] != depth[order[k]]:
            bounds.append(k)
    bounds.append(len(order) - 1)
    levels = tuple(
        (reached[a:b], reached_parents[a:b], reached_axes[a:b])
        for a, b in pairwise(bounds)
        if b > a
    )
    return _Tree(
        order=order_array,
        parent_axis=parent_axis_array,
        parent_body=parent_body_array,
        tree_sign=np.array(tree_sign),
        paths=paths,
        loops=loops,
        chords=np.array(chords, dtype=np.int64),
        axis_signs=np.array(axis_signs),
        levels=levels,
    )
