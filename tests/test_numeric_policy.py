"""The numeric core's one rank and tolerance policy, its determinism and the actuation rule."""

from __future__ import annotations

import copy
from pathlib import Path

import numpy as np
import pytest
import yaml

from catalog.errors import DesignError
from catalog.geometry import ANGLE_TOL
from catalog.kinematics import linalg
from catalog.kinematics.mechanism import build_mechanism
from catalog.kinematics.mobility import probe_directions, project, state
from catalog.kinematics.motion import analyze_mobility
from catalog.model import parse_design

SEEDS = Path(__file__).resolve().parents[1] / "seeds"


def document(stem: str) -> dict:
    return yaml.safe_load((SEEDS / f"{stem}.yaml").read_text())


def with_singular_values(values: list[float], rows: int = 6, cols: int = 5) -> np.ndarray:
    """A matrix ``(rows, cols)`` with the given singular values (fixed orthogonal factors)."""
    rng = np.random.default_rng(7)
    u, _ = np.linalg.qr(rng.normal(size=(rows, rows)))
    v, _ = np.linalg.qr(rng.normal(size=(cols, cols)))
    s = np.zeros((rows, cols))
    s[: len(values), : len(values)] = np.diag(values)
    return u @ s @ v.T


def test_the_rank_threshold_sits_at_ten_times_the_geometry_angle():
    assert pytest.approx(10 * ANGLE_TOL) == linalg.RANK_RTOL
    # a geometry off by the angle tolerance gives singular values of that order: null
    assert linalg.rank(with_singular_values([2.0, 1.0, 3 * ANGLE_TOL])) == 2
    # a singular value a hundred times the threshold is a real freedom
    assert linalg.rank(with_singular_values([2.0, 1.0, 100 * linalg.RANK_RTOL * 2.0])) == 3
    # the threshold is relative to the largest singular value
    assert linalg.rank(with_singular_values([2e6, 1e6, 1.0])) == 2


def test_a_set_of_rounding_noise_has_rank_zero_against_a_unit_reference():
    noise = with_singular_values([1e-9, 5e-10])
    assert linalg.rank(noise) == 2  # relative to itself it has two directions
    assert linalg.rank(noise, reference=1.0) == 0  # against unit twists it is no motion


def test_null_space_and_rank_agree():
    M = with_singular_values([1.0, 0.5, 1e-9], rows=4, cols=6)
    N = linalg.null_space(M, 6)
    assert N.shape == (6, 6 - linalg.rank(M))
    assert np.allclose(N.T @ N, np.eye(N.shape[1]))
    assert np.max(np.abs(M @ N)) < 1e-8


def test_least_squares_damps_what_the_rank_drops():
    """A singular value of 1e-13 would send an unguarded least-squares step 1e13 times
    too far along a direction the rank calls null; the policy's solve damps it to
    ``σ / μ`` (here 0.08), and solves the directions the rank keeps as they are."""
    M = with_singular_values([1.0, 0.5, 1e-13], rows=3, cols=3)
    u = np.linalg.svd(M)[0]
    along_null = u[:, 2]  # all along the smallest singular direction
    assert np.linalg.norm(np.linalg.lstsq(M, along_null, rcond=None)[0]) > 1e12
    mu = linalg.RANK_RTOL**2 * 1.25  # (RANK_RTOL)² trace(M Mᵀ)
    assert np.linalg.norm(linalg.solve(M, along_null)) == pytest.approx(1e-13 / mu, rel=1e-3)
    kept = u[:, 0] + u[:, 1]
    exact = np.linalg.lstsq(M[:, :], kept, rcond=1e-6)[0]
    assert np.allclose(linalg.solve(M, kept), exact, atol=1e-10)
    many = linalg.solve_many(np.stack([M, 2 * M]), np.stack([kept, kept]))
    assert np.allclose(many[0], exact, atol=1e-10)
    assert np.allclose(many[1], exact / 2, atol=1e-10)


def test_projection_converges_to_the_closure_tolerance_not_to_machine_precision():
    """A four-bar with its axes rounded to 8 digits still moves: the projection
    accepts a residual under ``CLOSURE_TOL`` rather than drifting in the null space."""
    data = document("fig2a_planar_four_bar")
    for joint in data["joints"]:
        joint["axis"]["direction"] = [round(c, 8) for c in joint["axis"]["direction"]]
        joint["axis"]["point"] = [float(f"{c:.8g}") for c in joint["axis"]["point"]]
    mech = build_mechanism(parse_design(data))
    start = state(mech, np.zeros(mech.n_axes))
    step = start.null[:, 0] * 0.03 * mech.scale
    reached, ok = project(mech, step)
    assert ok
    assert np.linalg.norm(reached) > 0.01 * mech.scale


def test_probe_directions_follow_the_axes_names_not_their_order():
    data = document("delta_clavel")
    mech = build_mechanism(parse_design(data))
    shuffled = copy.deepcopy(data)
    shuffled["joints"].reverse()
    shuffled["links"].reverse()
    other = build_mechanism(parse_design(shuffled))
    where = [other.names.index(name) for name in mech.names]
    first = probe_directions(mech, 4)
    again = probe_directions(other, 4)
    assert np.array_equal(first, again[:, where])
    assert np.array_equal(first, probe_directions(mech, 4))


@pytest.mark.parametrize(
    "stem", ["delta_clavel", "tripteron", "fig2c_bennett_linkage", "rssr_four_bar"]
)
def test_the_analysis_does_not_depend_on_the_order_of_the_document(stem: str):
    data = document(stem)
    shuffled = copy.deepcopy(data)
    shuffled["joints"].reverse()
    shuffled["links"] = shuffled["links"][::-1]
    a = analyze_mobility(parse_design(data)).as_dict()
    b = analyze_mobility(parse_design(shuffled)).as_dict()
    a.pop("locked"), b.pop("locked")  # listed in the document's order
    assert a == b


def crr_leg_document() -> dict:
    """A 3-CRR translational robot (Kong & Gosselin 2002): per leg a C and two R, all
    parallel to the leg's direction; the three directions orthogonal."""
    links = ["base", "platform"]
    joints = []
    for name, k in (("X", 0), ("Y", 1), ("Z", 2)):
        d, e1, e2 = np.eye(3)[k], np.eye(3)[(k + 1) % 3], np.eye(3)[(k + 2) % 3]
        p0 = 0.3 * d + 0.05 * e1 - 0.1 * e2
        p1 = p0 + 0.3 * e1 + 0.05 * e2 - 0.2 * d
        p2 = p1 - 0.05 * e1 + 0.3 * e2 + 0.1 * d
        links += [f"{name}.l1", f"{name}.l2"]
        chain = ["base", f"{name}.l1", f"{name}.l2", "platform"]
        for i, (jid, kind, p) in enumerate(((f"{name}.C", "C", p0), (f"{name}.R1", "R", p1),
                                            (f"{name}.R2", "R", p2))):  # fmt: skip
            joint = {"id": jid, "type": kind, "links": chain[i : i + 2],
                     "axis": {"direction": d.tolist(), "point": p.tolist()}}  # fmt: skip
            if kind == "C":
                joint["actuated"] = True
            joints.append(joint)
    return {"format": "manipcat/1", "name": "3-CRR", "base": "base",
            "end_effector": "platform", "links": links, "joints": joints}  # fmt: skip


def test_an_actuated_c_joint_is_one_actuator_on_its_translation():
    m = analyze_mobility(parse_design(crr_leg_document()))
    assert (m.dof, m.dom, m.motion) == (3, 3, "3T0R")
    assert m.actuation == {"actuators": 3, "dom": 3, "status": "fully",
                           "holds_end_effector": True}  # fmt: skip


def test_a_document_says_which_freedoms_of_a_joint_are_actuated():
    both = crr_leg_document()
    for joint in both["joints"]:
        if joint["type"] == "C":
            joint["actuated_axes"] = [1, 2]
    m = analyze_mobility(parse_design(both))
    assert m.actuation["actuators"] == 6
    assert m.actuation["status"] == "redundant"
    rotations = crr_leg_document()
    for joint in rotations["joints"]:
        if joint["type"] == "C":
            joint["actuated_axes"] = [1]
    m = analyze_mobility(parse_design(rotations))
    assert m.actuation["actuators"] == 3
    # holding the C's rotations holds the platform too: with it translating, each leg's
    # two R angles must cancel, which leaves it one in-plane arc tangent t_i and its
    # slide d_i, and the three planes span(d_i, t_i) meet in the zero translation only
    assert m.actuation["holds_end_effector"] is True


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"actuated_axes": [3]}, "a C joint has axes 1 to 2"),
        ({"actuated_axes": [2, 2]}, "once"),
        ({"actuated": False, "actuated_axes": [2]}, "set actuated: true"),
    ],
)
def test_actuated_axes_are_checked_and_the_error_names_the_field(change: dict, message: str):
    data = crr_leg_document()
    data["joints"][0].update(change)
    with pytest.raises(DesignError) as info:
        parse_design(data)
    problem = info.value.problems[0]
    assert problem.field == "joints[0].actuated_axes"
    assert message in problem.message


def test_a_levenberg_marquardt_step_is_defined_where_its_damping_is_too_small():
    """Two equal rows of size 1e4: M Mᵀ + 1e-14 I is singular in floating point
    (1e-14 is lost against 1e8), so the step is taken at the rank threshold's
    damping: the minimum-norm solution of x1 = 1e-4 (both rows), x2 = 0. Where the
    damping suffices the step is the plain formula, to the bit."""
    M = np.array([[1e4, 0.0], [1e4, 0.0]])
    with pytest.raises(np.linalg.LinAlgError):
        np.linalg.solve(M @ M.T + 1e-14 * np.eye(2), np.ones(2))
    np.testing.assert_allclose(linalg.damped_step(M, np.ones(2), 1e-14), [1e-4, 0.0], rtol=1e-9)
    rng = np.random.default_rng(5)
    J, r = rng.normal(size=(6, 9)), rng.normal(size=6)
    plain = J.T @ np.linalg.solve(J @ J.T + 1e-3 * np.eye(6), r)
    assert np.array_equal(linalg.damped_step(J, r, 1e-3), plain)


def test_a_batch_of_levenberg_marquardt_steps_is_each_system_s_own_step():
    """Stacked systems, each with its damping: every step is that of its system
    alone, the singular one of the test above included (its fallback taken alone)."""
    rng = np.random.default_rng(6)
    J, r = rng.normal(size=(4, 6, 9)), rng.normal(size=(4, 6))
    damping = np.array([1e-3, 1e-1, 1.0, 1e-6])
    steps = linalg.damped_step(J, r, damping)
    assert steps.shape == (4, 9)
    for k in range(4):
        np.testing.assert_allclose(steps[k], linalg.damped_step(J[k], r[k], damping[k]), rtol=1e-12)
    M = np.zeros((2, 2, 2))
    M[0] = [[1e4, 0.0], [1e4, 0.0]]
    M[1] = [[1.0, 2.0], [0.0, 1.0]]
    both = linalg.damped_step(M, np.ones((2, 2)), np.array([1e-14, 1e-3]))
    np.testing.assert_allclose(both[0], [1e-4, 0.0], rtol=1e-9)
    np.testing.assert_allclose(both[1], linalg.damped_step(M[1], np.ones(2), 1e-3), rtol=1e-12)


def test_the_damping_shrinks_after_a_better_step_and_grows_after_a_worse_one():
    """One schedule for every loop that closes a design: five times smaller after a
    step that lowered the residual, never below 1e-14, ten times larger after one
    that did not; a number gives a number, and from the start a problem that
    never improves passes the limit (1e8) after eleven worse steps."""
    damping = np.array([1e-2, 1e-14, 3e-14, 1e-2])
    better = np.array([True, True, True, False])
    np.testing.assert_array_equal(linalg.next_damping(damping, better), [2e-3, 1e-14, 1e-14, 1e-1])
    assert linalg.next_damping(1e-2, True).shape == ()
    assert float(linalg.next_damping(1e-2, False)) == 1e-1
    mu, worse_steps = linalg.DAMPING_START, 0
    while mu <= linalg.DAMPING_LIMIT:
        mu = float(linalg.next_damping(mu, False))
        worse_steps += 1
    assert worse_steps == 11
