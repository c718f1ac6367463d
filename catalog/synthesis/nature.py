"""A leg's axes given explicitly, and the moves the paper's geometric representation
allows on them: a joint's nature ``w`` stepped continuously between revolute and
prismatic, and the leg moved to another configuration.

A genome draws its leg from its serial code and a seed
(:func:`catalog.topology.serial_code.decode`). Once a search has found a leg worth
keeping, redrawing it for every change of topology would lose its geometry; the
paper's representation (section 4, eq. 9-10) instead gives every joint a location
``(n̂, m̂, w)`` about the origin of the leg's frame, continuous in ``w``: a revolute
axis at distance ``r = 1/w`` from the origin, its moment's direction ``m̂``; as
``w`` goes to 0 the axis goes off to infinity along ``n̂ × m̂`` and its normalised
twist ``[w n̂; m̂]`` becomes the prismatic joint's ``[0; m̂]``, sliding along ``m̂``.
:func:`with_nature` sets a joint's ``w`` keeping ``n̂`` and ``m̂``;
:func:`nature_step` steps it by a log-normal factor, a revolute axis further than
:data:`FAR` leg sizes from the origin becoming prismatic and a prismatic joint
becoming a revolute one that far away, so that the rest of the leg keeps its
geometry while the joint's type changes (the "migration channel" between
topologies that the paper's joint nature opens to a genetic search).

:func:`moved` puts the leg at other joint values, every axis carried by the joints
before it: the relations that hold at every configuration (the characteristic
constraints of the leg, among them every relation of two consecutive axes) hold
after it, accidental ones are generally lost.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.typing import NDArray

from catalog.errors import ManipcatError
from catalog.geometry import closest_point, cross, joint_nature
from catalog.kinematics.lie import TwistParts, exp_parts, twist_parts
from catalog.model import Design, parse_design
from catalog.topology.serial_code import SerialCode, decode, encode

__all__ = [
    "FAR",
    "LegAxes",
    "axes_at",
    "drawn_axes",
    "leg_twists",
    "moved",
    "nature_step",
    "with_nature",
]

FloatArray = NDArray[np.float64]

#: how many leg sizes from the leg frame's origin a revolute axis may lie before
#: :func:`nature_step` makes it prismatic (and where a prismatic joint's new
#: revolute axis is placed, at most)
FAR = 5.0
#: the spread of the log-normal factor of one :func:`nature_step` on ``w``
NATURE_STEP = 1.5


def _triples(values: FloatArray) -> tuple[tuple[float, float, float], ...]:
    return tuple((float(a), float(b), float(c)) for a, b, c in values)


@dataclass(frozen=True)
class LegAxes:
    """The axes of a serial leg at its initial configuration, in the leg's frame.

    ``types`` the joints' types (``R``, ``P``) from the base; ``directions`` their
    unit axis directions (a P joint's sliding direction); ``points`` a point of each
    revolute axis (metres; a P joint's is the origin and unused).
    """

    types: tuple[str, ...]
    directions: tuple[tuple[float, float, float], ...]
    points: tuple[tuple[float, float, float], ...]

    @classmethod
    def of(
        cls, types: list[str] | tuple[str, ...], directions: FloatArray, points: FloatArray
    ) -> LegAxes:
        """The leg of these types, unit directions ``(n, 3)`` and points ``(n, 3)``
        (metres; a prismatic joint's set to the origin)."""
        revolute = np.array([t == "R" for t in types])[:, None]
        p = np.where(revolute, np.asarray(points, dtype=np.float64), 0.0)
        return cls(tuple(types), _triples(np.asarray(directions, dtype=np.float64)), _triples(p))

    @property
    def n(self) -> int:
        return len(self.types)

    def arrays(self) -> tuple[list[str], FloatArray, FloatArray]:
        """Types, directions ``(n, 3)`` and points ``(n, 3)`` as arrays."""
        return list(self.types), np.array(self.directions), np.array(self.points)

    def design(self) -> Design:
        """The leg as a serial design (joints ``J1`` .. from ``base`` to ``ee``)."""
        joints = []
        for i, (kind, d, p) in enumerate(
            zip(self.types, self.directions, self.points, strict=True)
        ):
            axis: dict[str, list[float]] = {"direction": list(d)}
            if kind == "R":
                axis["point"] = list(p)
            joints.append(
                {
                    "id": f"J{i + 1}",
                    "type": kind,
                    "links": [
                        "base" if i == 0 else f"L{i}",
                        "ee" if i == self.n - 1 else f"L{i + 1}",
                    ],
                    "axis": axis,
                }
            )
        return parse_design({"name": "leg", "base": "base", "end_effector": "ee", "joints": joints})

    def code(self) -> SerialCode | None:
        """The leg's serial code, None when its relations give no complete one."""
        try:
            code = encode(self.design())
        except ManipcatError:
            return None
        if code is None or code.partial:
            return None
        return code

    def reach(self, without: int | None = None) -> float:
        """The leg's size about its frame's origin (metres): the distance of the
        farthest revolute axis from the origin, ``without`` joint ``without``
        (0-based); 1 m when no other revolute axis is there."""
        _, directions, points = self.arrays()
        far = [
            float(np.linalg.norm(np.cross(points[k], directions[k])))
            for k, kind in enumerate(self.types)
            if kind == "R" and k != without
        ]
        return max(far, default=0.0) or 1.0

    def as_dict(self) -> dict[str, list[object]]:
        return {
            "types": list(self.types),
            "directions": [list(d) for d in self.directions],
            "points": [list(p) for p in self.points],
        }


@lru_cache(maxsize=4096)
def drawn_axes(code: SerialCode, seed: int) -> LegAxes:
    """The leg that ``code`` and ``seed`` draw (:func:`catalog.topology.serial_code.decode`).

    Raises :class:`~catalog.errors.CodeError` for a code that cannot be realised.
    Remembered per process (the legs are immutable): a search couples one drawn leg
    many ways, and the draw checks its relations against the code each time.
    """
    leg = decode(code, seed=seed, verify=True)
    types, directions, points = [], [], []
    for joint in leg.joints:
        assert joint.axis is not None
        types.append(str(joint.type))
        directions.append(joint.axis.direction)
        points.append(joint.axis.point if joint.axis.point is not None else (0.0, 0.0, 0.0))
    return LegAxes.of(
        types, np.array(directions, dtype=np.float64), np.array(points, dtype=np.float64)
    )


def natures(axes: LegAxes) -> tuple[FloatArray, FloatArray, FloatArray]:
    """The joints' locations ``(n̂, m̂, w)`` about the leg frame's origin
    (:func:`catalog.geometry.joint_nature`): ``(n, 3)``, ``(n, 3)``, ``(n,)`` (1/m).

    Raises ``ValueError`` when a revolute axis passes through the origin."""
    types, directions, points = axes.arrays()
    return joint_nature(directions, points, [t == "P" for t in types])


def with_nature(axes: LegAxes, joint: int, w: float) -> LegAxes:
    """The leg with joint ``joint`` (0-based) at nature ``w`` (1/m, ``>= 0``), its
    ``n̂`` and ``m̂`` kept: a revolute axis along ``n̂`` through ``n̂ × m̂ / w`` for
    ``w > 0``, a prismatic joint sliding along ``m̂`` for ``w = 0``.

    Raises ``ValueError`` for a negative ``w`` or a revolute axis of the leg through
    the origin (whose ``w`` is infinite)."""
    if not (math.isfinite(w) and w >= 0.0):
        raise ValueError(f"a joint's nature w must be finite and >= 0, got {w!r}")
    n_hat, m_hat, _ = natures(axes)
    types, directions, points = axes.arrays()
    if w == 0.0:
        types[joint] = "P"
        directions[joint] = m_hat[joint]
        points[joint] = 0.0
    else:
        types[joint] = "R"
        directions[joint] = n_hat[joint]
        points[joint] = closest_point(n_hat[joint], m_hat[joint] / w)
    return LegAxes.of(types, directions, points)


def nature_step(rng: np.random.Generator, axes: LegAxes, joint: int) -> LegAxes:
    """Joint ``joint`` (0-based) of the leg with its nature ``w`` multiplied by
    ``exp(N(0, NATURE_STEP))``; a revolute axis that this puts further than
    :data:`FAR` times the leg's reach from the origin (the farthest of its other
    revolute axes, :meth:`LegAxes.reach`) becomes prismatic (``w = 0``), and a
    prismatic joint becomes a revolute axis between half that distance and that
    distance away (``w`` from ``1 / (FAR L)`` to twice it).

    Raises ``ValueError`` when a revolute axis of the leg passes through the origin."""
    _, _, w = natures(axes)
    floor = 1.0 / (FAR * axes.reach(without=joint))
    if w[joint] == 0.0:
        return with_nature(axes, joint, floor * float(rng.uniform(1.0, 2.0)))
    stepped = float(w[joint]) * math.exp(float(rng.normal(0.0, NATURE_STEP)))
    return with_nature(axes, joint, 0.0 if stepped < floor else stepped)


def leg_twists(types: Sequence[str], directions: FloatArray, points: FloatArray) -> FloatArray:
    """Unit twists ``[ω; v]`` ``(..., n, 6)`` of the axes ``(..., n, 3)`` of legs of
    joint ``types``: ``[d; p × d]`` for R, ``[0; d]`` for P."""
    revolute = np.array([t == "R" for t in types])[:, None]
    omega = np.where(revolute, directions, 0.0)
    v = np.where(revolute, cross(points, directions), directions)
    out: FloatArray = np.concatenate([omega, v], axis=-1)
    return out


def axes_at(
    types: Sequence[str],
    directions: FloatArray,
    points: FloatArray,
    qs: FloatArray,
    parts: TwistParts | None = None,
) -> tuple[FloatArray, FloatArray]:
    """Every leg's axes at the joint values ``qs`` ``(..., legs, n)`` from the axes at
    zero (``(..., legs, n, 3)``, or ``(legs, n, 3)`` for all): axis k moved by
    ``exp(ξ1 q1) ... exp(ξ(k-1) q(k-1))``; ``(..., legs, n, 3)`` each. ``parts``:
    :func:`~catalog.kinematics.lie.twist_parts` of the axes' twists at zero, when
    the caller moves the same axes many times."""
    n = qs.shape[-1]
    if parts is None:
        parts = twist_parts(leg_twists(types, directions, points))
    steps = exp_parts(parts, qs)  # (..., legs, n, 4, 4): every joint's motion at once
    T = np.broadcast_to(np.eye(4), (*qs.shape[:-1], 4, 4))
    moved_d = np.empty((*qs.shape, 3))
    moved_p = np.empty((*qs.shape, 3))
    for k in range(n):
        R = T[..., :3, :3]
        moved_d[..., k, :] = np.einsum("...ij,...j->...i", R, directions[..., k, :])
        moved_p[..., k, :] = np.einsum("...ij,...j->...i", R, points[..., k, :]) + T[..., :3, 3]
        T = T @ steps[..., k, :, :]
    return moved_d, moved_p


def moved(axes: LegAxes, q: FloatArray) -> LegAxes:
    """The leg at joint values ``q`` ``(n,)`` (radians for R, metres for P) from its
    initial configuration (:func:`axes_at`: axis ``k`` carried by ``exp(ξ1 q1) ...
    exp(ξ(k-1) q(k-1))``, the unit twists those of :func:`leg_twists`)."""
    types, directions, points = axes.arrays()
    d, p = axes_at(types, directions[None], points[None], np.asarray(q, dtype=np.float64)[None])
    return LegAxes.of(types, d[0], p[0])
