"""The screen of a leg: whether it alone can carry the platform's translations.

Every leg of a parallel design moves the platform only within the leg's own
motion: at any configuration the platform's twists lie in the span of each leg's
joint twists. For a requirement whose motion holds the three translations (3T0R,
3T1R, 3T2R, 3T3R), a leg that cannot translate its end in every direction at its
drawn configuration (the one where the axes have exactly the relations of its
serial code, as a leg of structure synthesis is listed) meets the requirement in
no coupling; and a leg whose joints are not independent leaves the design an
idle motion, a DOF above the requirement's; and when the leg's actuated joint is
held, the rest of the leg must not still translate its end in every direction,
or the actuator would hold no translation of the platform. The screen is the leg's alone, six
twists by a few joints, so it costs a fraction of a design's evaluation, and the
genetic search (:mod:`catalog.synthesis.evolve`) sweeps the couplings of the legs
it passes before any design of them has been evaluated.

The numbers are the numeric core's: the leg's unit twists
(:func:`catalog.kinematics.mechanism.build_mechanism`, angular part first, lengths
divided by the leg's length scale) and the one rank policy of
:mod:`catalog.kinematics.linalg`.
"""

from __future__ import annotations

import numpy as np

from catalog.errors import ManipcatError
from catalog.kinematics import linalg
from catalog.kinematics.mechanism import build_mechanism
from catalog.synthesis.genome import (
    DEFAULT_LEG_JOINTS,
    RADIUS,
    Genome,
    allowed_types,
    grouped_code,
    leg_scale,
)
from catalog.synthesis.nature import LegAxes
from catalog.synthesis.requirement import Requirement
from catalog.topology.serial_code import SerialCode, decode

__all__ = ["carries_translations", "draw_leg", "screen_task", "screens"]

#: the three unit translations ``(6, 3)`` in the core's twist order (angular part first)
_TRANSLATIONS = np.vstack([np.zeros((3, 3)), np.eye(3)])


def screens(requirement: Requirement) -> bool:
    """Whether :func:`carries_translations` says anything of legs for ``requirement``:
    a parallel design whose motion holds the three translations."""
    return requirement.architecture == "parallel" and requirement.translations == 3


def carries_translations(
    code: SerialCode,
    seed: int,
    requirement: Requirement,
    actuated: int | None = None,
    axes: LegAxes | None = None,
) -> bool:
    """Whether the leg that ``code`` and ``seed`` draw (as the genome draws it,
    :func:`catalog.topology.serial_code.decode`; or ``axes``, the leg given
    explicitly) passes the screen for
    ``requirement``: at its drawn configuration its joint twists are independent,
    their span holds the three translations, its rank is at least the
    requirement's DOM, and (with ``actuated``, the 0-based actuated joint) the
    span of the other joints' twists does not hold them all. False for a code that
    cannot be drawn."""
    try:
        leg = decode(code, seed=seed, verify=True) if axes is None else axes.design()
        mechanism = build_mechanism(leg)
    except ManipcatError:
        return False
    twists = mechanism.twists.T.copy()  # (6, J): each joint's unit twist, at q = 0
    twists[:3] *= mechanism.scale  # dimensionless, as every rank of the core
    joints = twists.shape[1]
    rank = linalg.rank(twists, reference=1.0)
    if rank < joints or rank < requirement.dom:
        return False
    if linalg.rank(np.hstack([twists, _TRANSLATIONS]), reference=1.0) > rank:
        return False
    if actuated is None:
        return True
    others = np.delete(twists, actuated, axis=1)
    held = linalg.rank(others, reference=1.0)
    return linalg.rank(np.hstack([others, _TRANSLATIONS]), reference=1.0) > held


def screen_task(
    task: tuple[SerialCode, int, Requirement, int | None, LegAxes | None],
) -> bool:
    """:func:`carries_translations` of ``(code, seed, requirement, actuated, axes)``:
    a module-level function of plain data, so that an executor's workers run it."""
    return carries_translations(*task)


def draw_leg(rng: np.random.Generator, requirement: Requirement) -> Genome:
    """A genome whose leg is drawn as structure synthesis lists legs, for the screen:
    revolute joints with at most one prismatic one (none, or at any one place, each
    as likely, where the requirement allows P), the axes in direction groups
    (:func:`catalog.synthesis.genome.grouped_code`), a number of joints in the
    requirement's range, the actuated joint at the base when the requirement says
    so; uncoupled (the sweep couples it)."""
    low, high = requirement.leg_joints or DEFAULT_LEG_JOINTS
    joints = int(rng.integers(low, high + 1))
    types = allowed_types(requirement)
    revolute = [True] * joints if "R" in types else [False] * joints
    if "P" in types and "R" in types:
        place = int(rng.integers(0, joints + 1))  # joints: no prismatic joint
        if place < joints:
            revolute[place] = False
    code = grouped_code(rng, joints, types, revolute)
    base = requirement.actuator_placement == "base"
    return Genome(
        legs=requirement.legs or 3,
        code=code,
        seed=int(rng.integers(0, 2**31)),
        radius=float(rng.uniform(*RADIUS)),
        actuated=0 if base else int(rng.integers(0, joints)),
        scale=leg_scale(requirement),
    )
