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

from dataclasses import dataclass
from typing import Any

import numpy as np

from catalog.synthesis.requirement import Requirement
from catalog.topology.serial_code import SerialCode, decode, pair_options

__all__ = ["Genome", "decode_genome", "random_code", "random_genome"]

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
    actuated joint of each leg (0: the joint at the base).
    """

    legs: int
    code: SerialCode
    seed: int
    radius: float
    actuated: int = 0

    def as_dict(self) -> dict[str, Any]:
        return {
            "legs": self.legs,
            "code": self.code.as_dict(),
            "seed": self.seed,
            "radius": self.radius,
            "actuated": self.actuated,
        }


def decode_genome(genome: Genome, name: str | None = None) -> dict[str, Any]:
    """The design document of ``genome`` (``legs:`` form, legs repeated about z).

    Raises :class:`~catalog.errors.CodeError` for a code that cannot be realised.
    """
    leg = decode(genome.code, seed=genome.seed, verify=True)
    shift = np.array([genome.radius, 0.0, 0.0])
    joints = []
    for k, joint in enumerate(leg.joints):
        axis = joint.axis
        assert axis is not None
        entry: dict[str, Any] = {
            "type": str(joint.type),
            "axis": {"direction": [round(float(c), 12) + 0.0 for c in axis.direction]},
        }
        if axis.point is not None and joint.type == "R":
            point = np.asarray(axis.point) + shift
            entry["axis"]["point"] = [round(float(c), 12) + 0.0 for c in point]
        if k == genome.actuated:
            entry["actuated"] = True
        joints.append(entry)
    code = genome.code
    label = f"({code.n}, {code.x0}, {code.x1}, {code.x2}, {code.x3}, {code.x4})"
    return {
        "format": "manipcat/1",
        "name": name or f"{genome.legs}-{code.types()} {label} seed {genome.seed}",
        "description": (
            f"{genome.legs} identical legs of serial code {label} ({code.types()}), "
            f"geometry drawn with seed {genome.seed}, {genome.radius:g} m off the axis"
        ),
        "base": "base",
        "end_effector": "platform",
        "end_effector_point": [0.0, 0.0, 0.0],
        "legs": [
            {
                "name": "A",
                "repeat": {"count": genome.legs, "axis": [0, 0, 1], "point": [0, 0, 0]},
                "joints": joints,
            }
        ],
        "metadata": {"synthesis": {"genome": genome.as_dict()}},
    }


def random_code(
    rng: np.random.Generator, joints: int, types: frozenset[str] = frozenset({"R", "P"})
) -> SerialCode:
    """A meaningful serial code of ``joints`` joints, its types among ``types``
    (``R``, ``P``) with at most :data:`MAX_PRISMATIC` P joints, each pair's
    intersection and orientation drawn from the meaningful ones."""
    while True:
        revolute = [
            bool(rng.integers(0, 2)) if len(types) > 1 else "R" in types for _ in range(joints)
        ]
        if joints - sum(revolute) <= MAX_PRISMATIC:
            break
    x0 = sum(1 << k for k, r in enumerate(revolute) if r)
    x1 = x2 = 0
    for k in range(1, joints):
        options = pair_options(revolute[k - 1], revolute[k])
        bit, orientation = options[int(rng.integers(0, len(options)))]
        x1 |= bit << (k - 1)
        x2 |= orientation << (2 * (k - 1))
    return SerialCode(joints, x0, x1, x2)


def random_genome(rng: np.random.Generator, requirement: Requirement) -> Genome:
    """A genome within ``requirement``: its number of legs (3 when free), a number
    of joints in its ``leg_joints`` range, joint types among its R and P (U, S and
    C joints are groupings of R axes and come out of the relations), the actuated
    joint at the base when the requirement says so, else anywhere."""
    legs = requirement.legs or 3
    low, high = requirement.leg_joints or DEFAULT_LEG_JOINTS
    types = set(requirement.joint_types)
    allowed = types & {"R", "P"}
    if types & {"U", "S", "C"}:
        allowed.add("R")  # their axes are revolute ones grouped
    if "C" in types:
        allowed.add("P")
    joints = int(rng.integers(low, high + 1))
    code = random_code(rng, joints, frozenset(allowed or {"R"}))
    base = requirement.actuator_placement == "base"
    return Genome(
        legs=legs,
        code=code,
        seed=int(rng.integers(0, 2**31)),
        radius=float(rng.uniform(*RADIUS)),
        actuated=0 if base else int(rng.integers(0, joints)),
    )
