"""The leg screen and the coupling sweep of the genetic search.

The screen's answers are derived by hand from the legs' twists (a prismatic
joint a translation, revolute axes parallel to one direction u a rotation about u
and the translations normal to u); the ParRobLib legs are the first legs of the
library's translational robots, as the catalogue encodes them.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from catalog.synthesis import read_requirement
from catalog.synthesis.genome import Genome
from catalog.synthesis.legs import carries_translations, draw_leg, screen_task, screens
from catalog.synthesis.search import Evaluation
from catalog.synthesis.sweep import PATIENCE, CouplingSweep, coupling_variants, leg_of
from catalog.topology.serial_code import SerialCode

ROOT = Path(__file__).resolve().parents[1]
TRANSLATIONAL = read_requirement(ROOT / "examples/requirements/3t0r_translational.yaml")
SCHOENFLIES = read_requirement(ROOT / "examples/requirements/3t1r_schoenflies.yaml")
SPHERICAL = read_requirement(ROOT / "examples/requirements/0t3r_spherical.yaml")

#: P, then three revolute axes parallel to it (Wang & Baron's 3-PRRR leg)
PRRR_PARALLEL = SerialCode(4, 0b1110, 0, 0, 0, 0)
#: four revolute axes in general directions, consecutive pairs skew
RRRR_GENERAL = SerialCode(4, 0b1111, 0, 0b101010, 0, 0)
#: three prismatic joints, each two perpendicular, then a revolute one
PPPR = SerialCode(4, 0b1000, 0, 0b010101, 0, 0)


def test_a_leg_that_translates_its_end_every_way_passes() -> None:
    """P-R-R-R, all parallel to u: the twists are the translation u, the rotation
    about u and two translations normal to u, four independent twists spanning
    the three translations. Holding the P leaves no translation along u: the
    base actuator carries one."""
    for seed in range(5):
        assert carries_translations(PRRR_PARALLEL, seed, TRANSLATIONAL, actuated=0)
        assert screen_task((PRRR_PARALLEL, seed, TRANSLATIONAL, 0, None))


def test_a_leg_of_general_revolute_axes_does_not() -> None:
    """Four skew revolute axes span four generic screws: no pure translation lies
    among their combinations (three would need the rotations to cancel)."""
    assert not any(carries_translations(RRRR_GENERAL, s, TRANSLATIONAL) for s in range(5))


def test_an_actuator_the_leg_translates_without_does_not() -> None:
    """P-P-P-R: the three prismatic joints alone span the translations. Actuated at
    the P at the base, holding it leaves the other two and the R, which cannot
    translate along the first P: it passes. Actuated at the R, holding it leaves
    the three translations: the actuator holds nothing, and the leg fails."""
    assert carries_translations(PPPR, 3, TRANSLATIONAL, actuated=0)
    assert not carries_translations(PPPR, 3, TRANSLATIONAL, actuated=3)
    assert carries_translations(PPPR, 3, TRANSLATIONAL)  # no actuator to ask about


def test_a_leg_below_the_requirement_s_dom_fails() -> None:
    """The 3-PRRR leg has rank 4: it may carry a Schoenflies platform (DOM 4), and a
    DOM above it needs more joints."""
    assert carries_translations(PRRR_PARALLEL, 1, SCHOENFLIES, actuated=0)
    five = TRANSLATIONAL.model_copy(update={"dom": 5, "dof": 5})
    assert not carries_translations(PRRR_PARALLEL, 1, five, actuated=0)


@pytest.mark.parametrize(
    "code",
    [(5, 30, 0, 69, 0, 18), (5, 31, 0, 68, 0, 19), (5, 30, 4, 17, 0, 25), (5, 31, 0, 4, 0, 0)],
)
def test_parroblib_s_translational_legs_pass(code: tuple[int, ...]) -> None:
    """Legs of ParRobLib's 3T0R robots (P-U-U, R-U-U and kin: a P or R at the base,
    then two pairs of parallel axes): each passes for every geometry drawn."""
    leg = SerialCode(*code)
    assert all(carries_translations(leg, s, TRANSLATIONAL, actuated=0) for s in range(4))


def test_the_screen_speaks_of_requirements_with_three_translations_only() -> None:
    assert screens(TRANSLATIONAL)
    assert screens(SCHOENFLIES)
    assert not screens(SPHERICAL)


def test_legs_are_drawn_as_structure_synthesis_lists_them() -> None:
    """At most one prismatic joint, a number of joints in the requirement's range,
    the actuated joint at the base, uncoupled; the same generator seed draws the
    same legs."""
    legs = [draw_leg(np.random.default_rng(4), TRANSLATIONAL) for _ in range(2)]
    assert legs[0] == legs[1]
    rng = np.random.default_rng(5)
    drawn = [draw_leg(rng, TRANSLATIONAL) for _ in range(300)]
    prismatic = {g.code.prismatic for g in drawn}
    assert prismatic == {0, 1}
    assert {g.code.n for g in drawn} == {4, 5}
    assert all(g.actuated == 0 and g.coupling is None and g.legs == 3 for g in drawn)


# ---------------------------------------------------------------------------
# The sweep


def _genome(code: SerialCode, seed: int = 1) -> Genome:
    return Genome(legs=3, code=code, seed=seed, radius=0.5, actuated=0)


def _evaluated(genome: Genome, met: bool) -> Evaluation:
    key = f"class-{leg_of(genome)}-{genome.coupling}" if met else None
    return Evaluation(genome, {}, 0.0 if met else 3.0, None, key)


def test_a_leg_is_swept_once_over_every_coupling() -> None:
    variants = coupling_variants(_genome(PRRR_PARALLEL), TRANSLATIONAL)
    assert len(variants) == 90
    assert len({(v.coupling.base, v.coupling.platform, v.coupling.turn) for v in variants}) == 90
    sweep = CouplingSweep(TRANSLATIONAL)
    sweep.add(_genome(PRRR_PARALLEL))
    sweep.add(_genome(PRRR_PARALLEL, seed=9))  # the same leg: its code and actuator
    assert _genome(PRRR_PARALLEL, seed=3) in sweep
    taken: list[Genome] = []
    while batch := sweep.take(10):
        taken += batch
        sweep.report([_evaluated(g, met=True) for g in batch])
    assert len(taken) == 90
    assert {leg_of(g) for g in taken} == {leg_of(_genome(PRRR_PARALLEL))}


def test_legs_of_fewer_prismatic_joints_are_swept_first() -> None:
    sweep = CouplingSweep(TRANSLATIONAL)
    sweep.add(_genome(PPPR))
    sweep.add(_genome(PRRR_PARALLEL))
    batch = sweep.take(PATIENCE)
    assert {g.code for g in batch} == {PRRR_PARALLEL}


def test_a_leg_none_of_whose_first_couplings_works_is_given_up() -> None:
    """PATIENCE couplings tried, none met: the leg is dropped and the next leg's
    turn comes; a leg of which one met goes on to every coupling."""
    sweep = CouplingSweep(TRANSLATIONAL)
    failing, working = _genome(RRRR_GENERAL), _genome(PRRR_PARALLEL)
    sweep.add(failing)
    first = sweep.take(100)
    assert len(first) == PATIENCE  # the rest waits for the verdict
    sweep.report([_evaluated(g, met=False) for g in first])
    assert sweep.take(100) == []
    sweep.add(working)
    second = sweep.take(100)
    assert len(second) == PATIENCE
    sweep.report([_evaluated(g, met=k == 0) for k, g in enumerate(second)])
    rest = sweep.take(100)
    assert len(rest) == 90 - PATIENCE


def test_the_couplings_that_worked_are_tried_first_on_the_next_leg() -> None:
    sweep = CouplingSweep(TRANSLATIONAL)
    sweep.add(_genome(PRRR_PARALLEL))
    first = sweep.take(PATIENCE)
    # untried couplings rank alike, in the variants' order
    assert first == coupling_variants(_genome(PRRR_PARALLEL), TRANSLATIONAL)[:PATIENCE]
    worked = {id(first[5]), id(first[-1])}
    sweep.report([_evaluated(g, met=id(g) in worked) for g in first])
    sweep.add(_genome(RRRR_GENERAL))  # no prismatic joint: its turn comes first
    nxt = sweep.take(2)
    couplings = [(g.coupling.base, g.coupling.platform, g.coupling.turn) for g in nxt]
    expected = [
        (g.coupling.base, g.coupling.platform, g.coupling.turn) for g in (first[5], first[-1])
    ]
    assert couplings == expected
