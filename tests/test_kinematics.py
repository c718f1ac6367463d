"""The numeric core: unified R/P model, closure, DOF (instantaneous and finite), DOM, motion."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from catalog import geometry
from catalog.errors import LimitExceededError, TimeBudgetExceededError
from catalog.io.documents import load_design
from catalog.kinematics import lie
from catalog.kinematics.mechanism import build_mechanism
from catalog.kinematics.mobility import (
    body_motions,
    closure_residual,
    follow_motion,
    nullities,
    state,
    states,
)
from catalog.kinematics.motion import MobilityOptions, analyze_mobility
from catalog.kinematics.unified import leg_model, leg_pose, link_transform, structure_residual


def rodrigues(n: np.ndarray, theta: float) -> np.ndarray:
    K = np.array([[0, -n[2], n[1]], [n[2], 0, -n[0]], [-n[1], n[0], 0]])
    return np.eye(3) + math.sin(theta) * K + (1 - math.cos(theta)) * K @ K


def plain_poe(slides, points, prismatic, thetas) -> np.ndarray:
    """Textbook product of exponentials: rotation by theta about (n, p), or slide along n."""
    T = np.eye(4)
    for n, p, pris, th in zip(slides, points, prismatic, thetas, strict=True):
        M = np.eye(4)
        if pris:
            M[:3, 3] = n * th
        else:
            R = rodrigues(n, th)
            M[:3, :3] = R
            M[:3, 3] = p - R @ p
        T = T @ M
    return T


def random_rotation(rng: np.random.Generator) -> np.ndarray:
    Q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    return Q * np.sign(np.linalg.det(Q))


@pytest.mark.parametrize("seed", range(40))
def test_unified_leg_pose_equals_plain_product_of_exponentials(seed: int):
    rng = np.random.default_rng(seed)
    m = int(rng.integers(1, 9))
    dirs = geometry.unit(rng.normal(size=(m, 3)))
    pts = rng.normal(size=(m, 3))
    pris = rng.random(m) < 0.35
    n_hat, m_hat, w = geometry.joint_nature(dirs, pts, pris)
    Q, rho = random_rotation(rng), rng.normal(size=3) * 2.0 + 3.0
    model = leg_model(n_hat, m_hat, w, Q, rho)
    q = rng.normal(size=m)
    He0 = np.eye(4)
    He0[:3, :3], He0[:3, 3] = Q, rho
    # q = r theta with r measured from the end-effector frame's origin (eq. 4, 18)
    slides = np.where(pris[:, None], m_hat, dirs)
    expected = plain_poe(slides, pts, pris, model.w * q + np.where(pris, q, 0.0)) @ He0
    assert np.max(np.abs(leg_pose(model, q) - expected)) < 1e-12


def test_link_transform_at_zero_nature_is_the_prismatic_joint_exactly():
    G = random_rotation(np.random.default_rng(3))
    C = link_transform(0.0, 0.7, G)
    assert np.array_equal(C[:3, :3], G)  # eq. 27
    assert np.array_equal(C[:3, 3], [0.0, 0.7, 0.0])  # eq. 28
    # and the revolute form at a tiny nature agrees to first order
    C_small = link_transform(1e-9, 0.7, G)
    assert np.max(np.abs(C_small - C)) < 1e-9


@settings(max_examples=60, deadline=None)
@given(
    st.floats(min_value=0.0, max_value=2.0),
    st.floats(min_value=-2.0, max_value=2.0),
    st.floats(min_value=1e-12, max_value=1e-3),
)
def test_link_transform_is_continuous_in_the_nature(w: float, q: float, dw: float):
    G = np.eye(3)
    a = link_transform(w, q, G)
    b = link_transform(w + dw, q, G)
    # |d Rz(wq) / dw| <= |q| and |d/dw [sin(wq)/w, (1 - cos wq)/w]| <= q^2
    assert np.max(np.abs(a - b)) <= 1.01 * dw * (abs(q) + q * q) + 1e-15


@settings(max_examples=60, deadline=None)
@given(
    st.lists(st.floats(min_value=-3, max_value=3), min_size=6, max_size=6),
    st.floats(min_value=-2, max_value=2),
    st.floats(min_value=0.0, max_value=1e-6),
)
def test_exponential_is_exact_at_zero_nature_and_continuous(v, q, w):
    omega_dir = np.array([0.0, 0.6, 0.8])
    twist0 = np.array([0.0, 0.0, 0.0, *v[3:]])
    T0 = lie.exp_twist(twist0, q)
    assert np.array_equal(T0[:3, :3], np.eye(3))
    assert np.allclose(T0[:3, 3], np.array(v[3:]) * q, rtol=0, atol=1e-15)
    twist = np.concatenate([w * omega_dir, v[3:]])
    Tw = lie.exp_twist(twist, q)
    assert np.max(np.abs(Tw - T0)) <= 4.0 * w * (q * q + abs(q)) * (1 + np.linalg.norm(v)) + 1e-15


def serial_design(rng: np.random.Generator, m: int) -> dict:
    joints = []
    for i in range(1, m + 1):
        d = rng.normal(size=3).tolist()
        kind = "P" if rng.random() < 0.3 else "R"
        axis = (
            {"direction": d}
            if kind == "P"
            else {"direction": d, "point": rng.normal(size=3).tolist()}
        )
        joints.append(
            {
                "id": f"J{i}",
                "type": kind,
                "links": ["base" if i == 1 else f"L{i - 1}", "ee" if i == m else f"L{i}"],
                "axis": axis,
            }
        )
    return {"name": "random chain", "base": "base", "end_effector": "ee", "joints": joints}


@pytest.mark.parametrize("seed", range(10))
def test_core_body_motion_equals_plain_poe_for_serial_chains(seed: int):
    rng = np.random.default_rng(100 + seed)
    design = load_design(serial_design(rng, int(rng.integers(2, 8))))
    mech = build_mechanism(design)
    q = rng.normal(size=mech.n_axes) * 0.5
    D = body_motions(mech, q)[mech.ee]
    thetas = np.where(mech.w > 0, mech.w * q, q)
    shift = np.eye(4)
    shift[:3, 3] = mech.origin
    expected = (
        np.linalg.inv(shift) @ plain_poe(mech.directions, mech.points, mech.w == 0, thetas) @ shift
    )
    assert np.max(np.abs(D - expected)) < 1e-12


def four_bar(points, directions, **extra) -> dict:
    links = ["L0", "L1", "L2", "L3"]
    joints = [
        {
            "id": f"J{i + 1}",
            "type": "R",
            "links": [links[i], links[(i + 1) % 4]],
            "axis": {"direction": d, "point": p},
        }
        for i, (p, d) in enumerate(zip(points, directions, strict=True))
    ]
    return {"name": "four-bar", "base": "L0", "end_effector": "L2", "joints": joints, **extra}


PLANAR = four_bar([[0, 0, 0], [0.3, 0, 0], [0.8, 0.4, 0], [1, 0, 0]], [[0, 0, 1]] * 4)


def test_planar_four_bar():
    m = analyze_mobility(load_design(PLANAR))
    assert (m.dof, m.dof_instantaneous, m.singular) == (1, 1, False)
    assert m.dom == 1
    assert m.motion == "0T1R"
    assert m.motion_qualifier == {"type": "planar", "normal": [0.0, 0.0, 1.0]}
    assert m.grubler == -2  # spatial count 6 (4 - 1 - 4) + 4
    assert m.grubler_reduced == {"space": "planar", "mobility": 1}  # 3 (4 - 1 - 4) + 4
    assert m.overconstraint == 3  # the parallel axes make it mobile in space


def test_flat_parallelogram_is_a_singular_configuration():
    # a parallelogram four-bar folded flat: two branches (parallelogram and
    # anti-parallelogram) cross here, so the Jacobian loses rank
    flat = four_bar([[0, 0, 0], [1, 0, 0], [3, 0, 0], [2, 0, 0]], [[0, 0, 1]] * 4)
    m = analyze_mobility(load_design(flat))
    assert m.dof_instantaneous == 2
    assert m.dof == 1
    assert m.singular is True


def test_shaky_truss_has_no_finite_motion():
    # three links pinned in a straight line: infinitesimally mobile, finitely rigid
    doc = {
        "name": "flat triangle",
        "base": "base",
        "joints": [
            {"id": "J1", "type": "R", "links": ["base", "L1"],
             "axis": {"direction": [0, 0, 1], "point": [0, 0, 0]}},
            {"id": "J2", "type": "R", "links": ["L1", "L2"],
             "axis": {"direction": [0, 0, 1], "point": [1, 0, 0]}},
            {"id": "J3", "type": "R", "links": ["L2", "base"],
             "axis": {"direction": [0, 0, 1], "point": [2.5, 0, 0]}},
        ],
    }  # fmt: skip
    m = analyze_mobility(load_design(doc))
    assert m.dof_instantaneous == 1
    assert m.dof == 0
    assert m.singular is True
    assert m.locked == ["J1", "J2", "J3"]
    assert m.dom is None  # no end-effector


def test_generic_spatial_four_bar_cannot_move():
    generic = four_bar(
        [[0, 0, 0], [0.5, 0.1, 0.2], [0.7, 0.6, -0.1], [0.1, 0.8, 0.3]],
        [[0, 0, 1], [0.3, 0.5, 0.8], [0.9, -0.1, 0.4], [-0.2, 0.7, 0.6]],
    )
    m = analyze_mobility(load_design(generic))
    assert (m.dof, m.dof_instantaneous, m.dom, m.motion) == (0, 0, 0, "0T0R")
    assert m.grubler == -2
    assert m.overconstraint == 2
    assert m.locked == ["J1", "J2", "J3", "J4"]


def test_twist_parts_taken_apart_once_give_the_poses_of_the_twists():
    rng = np.random.default_rng(11)
    omega = rng.normal(size=(7, 3))
    omega[[1, 4]] = 0.0  # two translations
    twists = np.concatenate([omega, rng.normal(size=(7, 3))], axis=1)
    q = rng.normal(size=(4, 7))
    q[1] *= 1e-7  # inside the series forms for every revolute twist
    q[2, ::2] *= 1e-7  # some inside, some not
    parts = lie.twist_parts(twists)
    poses = lie.exp_parts(parts, q)
    assert np.array_equal(poses, lie.exp_twist(twists, q))
    chosen = np.array([5, 1, 3])
    assert np.array_equal(
        lie.exp_parts(parts.take(chosen), q[:, chosen]), lie.exp_twist(twists[chosen], q[:, chosen])
    )
    # against Rodrigues' formula: a rotation by w q about the line, a slide for w = 0
    for k, j in [(0, 0), (2, 1), (3, 6)]:
        w = float(np.linalg.norm(omega[j]))
        if w == 0.0:
            expected = np.eye(4)
            expected[:3, 3] = twists[j, 3:] * q[k, j]
        else:
            n, v = omega[j] / w, twists[j, 3:]
            R = rodrigues(n, w * q[k, j])
            p = np.cross(n, v) / w  # the point of the line nearest the origin (|m| = 1 / w)
            expected = np.eye(4)
            expected[:3, :3] = R
            expected[:3, 3] = p - R @ p + n * float(n @ v) * q[k, j]
        assert np.allclose(poses[k, j], expected, rtol=0, atol=1e-12)


@pytest.mark.parametrize("closed", [True, False])
def test_nullities_are_the_dof_of_the_states(closed: bool):
    rng = np.random.default_rng(5)
    design = load_design(PLANAR if closed else serial_design(rng, 5))
    mech = build_mechanism(design)
    q = rng.normal(size=(6, mech.n_axes)) * 0.2
    q[2] = 0.0
    found = states(mech, q)
    dofs = [s.dof for s in found]
    assert dofs == ([1] * 6 if closed else [mech.n_axes] * 6)
    assert nullities(mech, q) == dofs
    assert nullities(mech, np.zeros((2, mech.n_axes))) == dofs[2:3] * 2
    # the stacked states are those taken one at a time
    for k, stacked in enumerate(found):
        alone = state(mech, q[k])
        for field in ("q", "D", "twists", "null", "ee_twists"):
            assert np.array_equal(getattr(stacked, field), getattr(alone, field)), field


def test_serial_planar_two_r_arm():
    doc = {
        "name": "2R",
        "base": "base",
        "end_effector": "ee",
        "end_effector_point": [0.9, 0.1, 0.0],
        "joints": [
            {"id": "J1", "type": "R", "links": ["base", "L1"], "actuated": True,
             "axis": {"direction": [0, 0, 1], "point": [0, 0, 0]}},
            {"id": "J2", "type": "R", "links": ["L1", "ee"], "actuated": True,
             "axis": {"direction": [0, 0, 1], "point": [0.5, 0, 0]}},
        ],
    }  # fmt: skip
    m = analyze_mobility(load_design(doc))
    assert (m.dof, m.dom, m.motion) == (2, 2, "1T1R")
    assert m.motion_qualifier == {"type": "planar", "normal": [0.0, 0.0, 1.0]}
    assert m.ee_flags == [1, 1, 0, 0, 0, 1]
    assert m.actuation["status"] == "fully"


def test_structure_equations_hold_along_the_followed_motion():
    """Closure residual zero at the reached points, and eq. 34 through the paper's leg model.

    Coordinates are taken about the core's reference origin (rule 1: no axis passes
    through it), where the end-effector frame sits with the base orientation; a leg
    traversing a joint against its links' order turns its axis the other way.
    """
    design = load_design(PLANAR)
    mech = build_mechanism(design)
    start = state(mech, np.zeros(mech.n_axes))
    motion = follow_motion(mech, start)
    assert motion.points
    legs = [["J1", "J2"], ["J4", "J3"]]
    models = []
    for leg in legs:
        idx = [mech.names.index(j) for j in leg]
        sign, body = [], mech.base
        for i in idx:  # walk from the base: +1 when a joint is crossed from tail to head
            forward = int(mech.tail[i]) == body
            sign.append(1.0 if forward else -1.0)
            body = int(mech.head[i]) if forward else int(mech.tail[i])
        sign = np.array(sign)
        dirs = mech.directions[idx] * sign[:, None]
        n_hat, m_hat, w = geometry.joint_nature(
            dirs, mech.points[idx] - mech.origin, np.zeros(len(idx), dtype=bool)
        )
        models.append((idx, leg_model(n_hat, m_hat, w)))
    for reached in motion.points:
        assert np.max(np.abs(closure_residual(mech, reached.q))) < 1e-10
        poses = [leg_pose(model, reached.q[idx]) for idx, model in models]
        assert (
            np.max(
                np.abs(
                    structure_residual([m for _, m in models], [reached.q[i] for i, _ in models])
                )
            )
            < 1e-10
        )
        assert np.max(np.abs(poses[0] - reached.D[mech.ee])) < 1e-10


def moved(doc: dict, R: np.ndarray, t: np.ndarray) -> dict:
    out = {**doc, "joints": []}
    for j in doc["joints"]:
        axis = j["axis"]
        new = {"direction": (R @ np.array(axis["direction"], float)).tolist()}
        if "point" in axis:
            new["point"] = (R @ np.array(axis["point"], float) + t).tolist()
        out["joints"].append({**j, "axis": new})
    return out


def test_a_design_moved_to_another_frame_gives_the_same_answers():
    rng = np.random.default_rng(7)
    R, t = random_rotation(rng), np.array([5.0, -3.0, 2.0])
    for doc in (PLANAR, serial_design(np.random.default_rng(11), 5)):
        a = analyze_mobility(load_design(doc))
        b = analyze_mobility(load_design(moved(doc, R, t)))
        assert (a.dof, a.dof_instantaneous, a.dom, a.motion) == (
            b.dof, b.dof_instantaneous, b.dom, b.motion
        )  # fmt: skip
        if a.motion_qualifier and "normal" in a.motion_qualifier:
            na = R @ np.array(a.motion_qualifier["normal"])
            nb = np.array(b.motion_qualifier["normal"])
            assert abs(abs(float(na @ nb)) - 1.0) < 1e-9


def test_time_budget_and_size_limit():
    design = load_design(PLANAR)
    with pytest.raises(TimeBudgetExceededError):
        analyze_mobility(design, MobilityOptions(time_budget=0.0))
    with pytest.raises(LimitExceededError) as info:
        analyze_mobility(design, MobilityOptions(max_axes=3))
    assert info.value.problems[0].field == "joints"


def one_joint(joint: dict, ee_point: list[float]) -> dict:
    return {
        "name": f"one {joint['type']}",
        "base": "base",
        "end_effector": "ee",
        "end_effector_point": ee_point,
        "joints": [{"id": "J1", "links": ["base", "ee"], **joint}],
    }


def test_helical_joint_is_a_screw_of_its_pitch():
    doc = one_joint(
        {"type": "H", "pitch": 0.01, "axis": {"direction": [0, 0, 1], "point": [0, 0, 0]}},
        [0.0, 0.0, 0.5],
    )
    m = analyze_mobility(load_design(doc))
    assert (m.dof, m.dom, m.motion) == (1, 1, "0T1R")
    assert m.ee_flags == [0, 0, 1, 0, 0, 1]  # on the axis: v = pitch * w along z
    assert m.motion_qualifier is None  # a screw about one fixed axis
    mech = build_mechanism(load_design(doc))
    omega, v = mech.twists[0, :3], mech.twists[0, 3:]
    along = v @ omega / (omega @ omega)  # translation per radian along the axis
    assert along == pytest.approx(0.01, rel=1e-12)


def test_cylindrical_joint_turns_and_slides_on_one_axis():
    doc = one_joint({"type": "C", "axis": {"direction": [0, 0, 1], "point": [0.2, 0, 0]}},
                    [0.2, 0.0, 0.3])  # fmt: skip
    m = analyze_mobility(load_design(doc))
    assert (m.dof, m.dom, m.motion) == (2, 2, "1T1R")
    assert m.ee_flags == [0, 0, 1, 0, 0, 1]
    assert m.motion_qualifier == {"type": "Schoenflies", "axis": [0.0, 0.0, 1.0]}


def test_planar_joint_gives_planar_motion():
    doc = one_joint({"type": "E", "normal": [0, 0, 2], "point": [0.1, 0.2, 0.3]}, [0.4, 0.1, 0.3])
    m = analyze_mobility(load_design(doc))
    assert (m.dof, m.dom, m.motion) == (3, 3, "2T1R")
    assert m.motion_qualifier == {"type": "planar", "normal": [0.0, 0.0, 1.0]}
    assert m.ee_flags == [1, 1, 0, 0, 0, 1]


def test_spherical_and_universal_joints():
    s = analyze_mobility(load_design(one_joint({"type": "S", "centre": [0, 0, 1]}, [0, 0, 1])))
    assert (s.dof, s.dom, s.motion) == (3, 3, "0T3R")
    assert s.motion_qualifier == {"type": "spherical", "centre": [0.0, 0.0, 1.0]}
    u_joint = {
        "type": "U",
        "axes": [
            {"direction": [1, 0, 0], "point": [0, 0, 1]},
            {"direction": [0, 1, 0], "point": [0, 0, 1]},
        ],
    }
    u = analyze_mobility(load_design(one_joint(u_joint, [0, 0, 1.5])))
    assert (u.dof, u.dom, u.motion) == (2, 2, "0T2R")
    assert u.motion_qualifier == {"type": "spherical", "centre": [0.0, 0.0, 1.0]}
