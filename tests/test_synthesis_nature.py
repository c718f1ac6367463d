"""A leg's joint natures and configurations moved (catalog/synthesis/nature.py), and
the genetic search's mutation that moves them, against hand-derived answers."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from catalog.analysis import analyze
from catalog.geometry import joint_nature, normalised_line
from catalog.io.documents import load_design
from catalog.synthesis import read_requirement
from catalog.synthesis.evolve import mutate
from catalog.synthesis.genome import Genome, decode_genome
from catalog.synthesis.nature import FAR, LegAxes, drawn_axes, moved, nature_step, with_nature
from catalog.topology.serial_code import SerialCode

ROOT = Path(__file__).resolve().parents[1]

#: a planar 3R leg: three axes along z through (0, 1, 0), (1, 1, 0), (2, 0.5, 0)
PLANAR = LegAxes.of(
    ["R", "R", "R"],
    np.array([[0.0, 0.0, 1.0]] * 3),
    np.array([[0.0, 1.0, 0.0], [1.0, 1.0, 0.0], [2.0, 0.5, 0.0]]),
)


def test_a_revolute_axis_moves_off_along_its_perpendicular_and_becomes_prismatic() -> None:
    # axis z through (0, 1, 0): m = p x n = (1, 0, 0), r = 1, so n = z, m^ = x, w = 1
    n_hat, m_hat, w = joint_nature([[0, 0, 1.0]], [[0, 1.0, 0]], [False])
    assert np.allclose(n_hat, [[0, 0, 1]])
    assert np.allclose(m_hat, [[1, 0, 0]])
    assert w == pytest.approx([1.0])
    half = with_nature(PLANAR, 0, 0.5)  # r = 2 along n x m^ = y
    assert half.types == ("R", "R", "R")
    assert half.points[0] == pytest.approx((0.0, 2.0, 0.0))
    assert half.directions[0] == pytest.approx((0.0, 0.0, 1.0))
    assert half.points[1:] == PLANAR.points[1:]  # the rest of the leg stays
    prismatic = with_nature(PLANAR, 0, 0.0)  # at infinity: sliding along m^ = x
    assert prismatic.types == ("P", "R", "R")
    assert prismatic.directions[0] == pytest.approx((1.0, 0.0, 0.0))


def test_the_normalised_line_is_continuous_in_the_nature() -> None:
    """[w n; m^] of the moved axis tends to the prismatic joint's [0; m^] as w -> 0."""
    p_line = normalised_line(*[a[0] for a in _natures(with_nature(PLANAR, 0, 0.0))])
    assert p_line == pytest.approx([0, 0, 0, 1, 0, 0])
    for w in (1e-2, 1e-4, 1e-6):
        n_hat, m_hat, got = (a[0] for a in _natures(with_nature(PLANAR, 0, w)))
        assert got == pytest.approx(w)  # the round trip gives w back
        assert np.max(np.abs(normalised_line(n_hat, m_hat, got) - p_line)) <= 1.01 * w


def _natures(axes: LegAxes) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    types, directions, points = axes.arrays()
    return joint_nature(directions, points, [t == "P" for t in types])


def test_a_prismatic_joint_at_infinity_keeps_the_planar_motion() -> None:
    """RRR with parallel axes and PRR with the P across them both move their end in
    the plane (2T1R, DOF 3); the code says P perpendicular to R2, R2 parallel to R3."""
    prr = with_nature(PLANAR, 0, 0.0)
    assert PLANAR.code() == SerialCode(3, 0b111, 0, 0, 0, 0)
    assert prr.code() == SerialCode(3, 0b110, 0, 0b0001, 0, 0)
    for leg in (PLANAR, prr):
        report = analyze(leg.design())
        assert (report["dof"], report["dom"], report["motion"]) == (3, 3, "2T1R")


def test_a_nature_step_stays_revolute_near_and_becomes_prismatic_far() -> None:
    reach = PLANAR.reach(without=0)  # the farthest other axis: (2, 0.5, 0), r = 2.06
    assert reach == pytest.approx(math.hypot(2.0, 0.5))
    kinds = set()
    for seed in range(200):
        stepped = nature_step(np.random.default_rng(seed), PLANAR, 0)
        kinds.add(stepped.types[0])
        if stepped.types[0] == "R":
            r = float(np.linalg.norm(stepped.points[0]))
            assert r <= FAR * reach * (1 + 1e-12)
            assert stepped.directions[0] == pytest.approx((0.0, 0.0, 1.0))
        else:
            assert stepped.directions[0] == pytest.approx((1.0, 0.0, 0.0))
    assert kinds == {"R", "P"}
    prr = with_nature(PLANAR, 0, 0.0)
    for seed in range(20):  # a prismatic joint becomes a far revolute axis
        back = nature_step(np.random.default_rng(seed), prr, 0)
        assert back.types[0] == "R"
        r = float(np.linalg.norm(back.points[0]))
        assert FAR * reach / 2 * (1 - 1e-12) <= r <= FAR * reach * (1 + 1e-12)


def test_moving_a_leg_keeps_its_characteristic_constraints_and_not_the_accidental() -> None:
    rng = np.random.default_rng(3)
    kept = [
        SerialCode(3, 0b111, 0, 0, 0, 0),  # planar: parallel consecutive axes
        SerialCode(3, 0b111, 0b11, 0b1010, 0b111, 0),  # a spherical wrist: one centre
        SerialCode(5, 0b11111, 0b0001, 0b00100100, 0, 0),
    ]
    for code in kept:
        leg = drawn_axes(code, 7)
        assert leg.code() == code
        for _ in range(5):
            assert moved(leg, rng.normal(0.0, 0.7, code.n)).code() == code
    # R1 parallel to R3 across a perpendicular R2: turning R2 turns R3 off R1
    accidental = SerialCode(3, 0b111, 0, 0b0101, 0, 0b101)
    leg = drawn_axes(accidental, 1)
    assert leg.code() == accidental
    after = moved(leg, np.array([0.0, 0.4, 0.0])).code()
    assert after is not None
    assert after.x4 == 0


def test_the_mutation_moves_the_geometry_and_reads_the_code_off_it() -> None:
    requirement = read_requirement(ROOT / "examples/requirements/3t0r_translational.yaml")
    genome = Genome(
        legs=3, code=SerialCode(5, 0b11111, 0b0001, 0b00100100, 0, 0), seed=5, radius=0.5
    )
    moved_genomes = [
        mutate(np.random.default_rng(s), genome, requirement, 0.3, move=1.0) for s in range(12)
    ]
    assert sum(g.axes is not None for g in moved_genomes) >= 6
    for child in moved_genomes:
        if child.axes is None:
            continue
        assert child.code == child.axes.code()
        assert not child.own_geometry
        document = decode_genome(child)
        load_design(document)  # a valid design
        first = document["legs"][0]["joints"]
        assert [j["type"] for j in first] == list(child.axes.types)
        if child.coupling is None and not child.aligned and not child.centred:
            # the first leg is the explicit axes offset by the radius along x
            for joint, d, p in zip(first, child.axes.directions, child.axes.points, strict=True):
                assert joint["axis"]["direction"] == pytest.approx(d, abs=1e-12)
                if joint["type"] == "R":
                    offset = np.add(p, [child.radius, 0.0, 0.0])
                    assert joint["axis"]["point"] == pytest.approx(offset, abs=1e-12)
    again = [
        mutate(np.random.default_rng(s), genome, requirement, 0.3, move=1.0) for s in range(12)
    ]
    assert again == moved_genomes  # a function of the generator's seed
    assert all(
        mutate(np.random.default_rng(s), genome, requirement, 0.3).axes is None for s in range(12)
    )
