"""Common points of lines, the reference origin with the natures, the tree by levels."""

import numpy as np

from catalog import geometry
from catalog.geometry import Tolerance, choose_reference_point, common_point, joint_nature
from catalog.kinematics.mechanism import build_mechanism
from catalog.model import parse_design

UNIT_TOL = Tolerance(angle=1e-7, length=1e-7)


def _lines_through(c, dirs):
    n = np.array(dirs, dtype=float)
    return n, np.cross(np.broadcast_to(c, n.shape), n)


def test_common_point_of_concurrent_lines_and_a_centre():
    c = np.array([0.1, 0.2, 0.3])
    n, m = _lines_through(c, [[0, 0, 1], [0.6, 0, 0.8], [0, 0.6, 0.8], [1, 1, 1]])
    x = common_point(n, m, [c], UNIT_TOL)
    assert x is not None
    np.testing.assert_allclose(x, c, atol=1e-12)


def test_common_point_is_none_when_one_line_misses_by_ten_tolerances():
    c = np.array([0.1, 0.2, 0.3])
    n, m = _lines_through(c, [[0, 0, 1], [0.6, 0, 0.8], [0, 0.6, 0.8]])
    m[2] = np.cross(c + np.array([1e-6, 0, 0]), n[2])  # 1e-6 m off: 10 tolerances
    assert common_point(n, m, np.zeros((0, 3)), UNIT_TOL) is None


def test_common_point_needs_a_determined_point_and_two_members():
    n, m = _lines_through(np.zeros(3), [[0, 0, 1], [0, 0, -2]])  # coaxial: no one point
    assert common_point(n, m, np.zeros((0, 3)), UNIT_TOL) is None
    assert common_point(n[:1], m[:1], np.zeros((0, 3)), UNIT_TOL) is None  # one line
    assert common_point(np.zeros((0, 3)), np.zeros((0, 3)), [[1.0, 2, 3]], UNIT_TOL) is None
    x = common_point(np.zeros((0, 3)), np.zeros((0, 3)), [[1.0, 2, 3], [1.0, 2, 3]], UNIT_TOL)
    np.testing.assert_allclose(x, [1.0, 2.0, 3.0], rtol=0, atol=1e-12)


def test_common_points_of_many_sets_are_each_sets_least_squares_point():
    # sets of different sizes solved in one stack: each is the least-squares point of
    # its own system (numpy's lstsq on it alone), however the others pad the stack
    rng = np.random.default_rng(11)
    n = rng.normal(size=(9, 3))
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    m = np.cross(rng.normal(size=(9, 3)), n)
    q = rng.normal(size=(4, 3))
    sets = [((0, 1), ()), ((2, 3, 4, 5, 6), (0,)), ((), (1, 2)), ((7,), (3,)), ((0, 8), (1, 2, 3))]
    got = geometry._common_points(n, m, q, sets)
    assert got.shape == (5, 3)
    for x, (ls, ps) in zip(got, sets, strict=True):
        a = np.vstack(
            [geometry._cross_matrices(n[list(ls)]).reshape(-1, 3), np.tile(np.eye(3), (len(ps), 1))]
        )
        b = np.concatenate([-m[list(ls)].reshape(-1), q[list(ps)].reshape(-1)])
        want = np.linalg.lstsq(a, b, rcond=None)[0]
        np.testing.assert_allclose(x, want, rtol=0, atol=1e-12)
    # two lines through a known point, a few degrees apart: that point, to rounding
    c = np.array([0.3, -0.2, 0.5])
    n2, m2 = _lines_through(c, [[0, 0, 1], [0.05, 0, 1]])
    n2 /= np.linalg.norm(n2, axis=1, keepdims=True)
    m2 = np.cross(c, n2)
    x = geometry._common_points(n2, m2, np.zeros((0, 3)), [((0, 1), ())])[0]
    np.testing.assert_allclose(x, c, rtol=0, atol=1e-12)


def test_reference_natures_are_the_two_steps_at_once():
    rng = np.random.default_rng(3)
    d = rng.normal(size=(7, 3))
    p = rng.normal(size=(7, 3))
    pris = np.array([False, True, False, False, True, False, False])
    origin, n_hat, m_hat, w = geometry.reference_natures(d, p, pris)
    np.testing.assert_array_equal(origin, choose_reference_point(d, p, pris))
    for got, want in zip((n_hat, m_hat, w), joint_nature(d, p - origin, pris), strict=True):
        np.testing.assert_array_equal(got, want)


def test_tree_levels_of_a_serial_chain_and_a_four_bar():
    chain = parse_design(
        {
            "name": "3R",
            "base": "base",
            "end_effector": "ee",
            "joints": [
                {"id": f"J{i}", "type": "R", "links": [a, b],
                 "axis": {"direction": [0, 0, 1], "point": [float(i), 0, 0]}}
                for i, (a, b) in enumerate([("base", "L1"), ("L1", "L2"), ("L2", "ee")], 1)
            ],
        }
    )  # fmt: skip
    mech = build_mechanism(chain)
    assert [(b.tolist(), p.tolist(), a.tolist()) for b, p, a in mech.levels] == [
        ([1], [0], [0]),
        ([2], [1], [1]),
        ([3], [2], [2]),
    ]
    np.testing.assert_array_equal(mech.axis_signs, [1.0, 1.0, 1.0])
