"""Symmetric designs coupled to the base and the platform by ParRobLib's methods and
closed: the placement on the base frames, the loop closure, the document, and the
classes of ParRobLib's robots found again by their topology keys."""

from __future__ import annotations

import json
import math
import re
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from catalog.analysis import analyze
from catalog.errors import CodeError
from catalog.geometry import Relation, pair_relations, plucker
from catalog.io import parroblib as pl
from catalog.io.documents import load_design, read_designs
from catalog.io.parroblib import step_pose
from catalog.io.serroblib import read_tables
from catalog.isomorphism import design_keys, leg_designs
from catalog.resources import parroblib_dir, serroblib_dir
from catalog.synthesis import coupled, nature
from catalog.synthesis.coupled import CouplingGenes, coupled_document, place_leg
from catalog.topology.constraints import annotate
from catalog.topology.serial_code import SerialCode, decode, encode

SEEDS = Path(__file__).resolve().parents[1] / "seeds"

#: Fig. 3b's leg P-R-R-R, every axis parallel to the prismatic direction:
#: x0 = 0b1110 (joints 2-4 revolute), no pair intersects, every pair parallel
PRRR_PARALLEL = SerialCode(4, 14, 0, 0)


def leg_axes(leg: dict[str, Any]) -> tuple[list[str], np.ndarray, np.ndarray]:
    """A document leg's joint types, directions and points (zeros for P) ``(n, 3)``."""
    types = [j["type"] for j in leg["joints"]]
    directions = np.array([j["axis"]["direction"] for j in leg["joints"]])
    points = np.array([j["axis"].get("point", [0.0, 0.0, 0.0]) for j in leg["joints"]])
    return types, directions, points


def consecutive_relations(
    types: list[str], directions: np.ndarray, points: np.ndarray, tol: Any
) -> list[str]:
    """The relation of each consecutive pair of axes (:func:`pair_relations`)."""
    moments = np.cross(points, directions)
    pairs = [(k, k + 1) for k in range(len(types) - 1)]
    prismatic = [t == "P" for t in types]
    return [r.value for r in pair_relations(directions, moments, pairs, tol, prismatic)]


def rz(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


# ---------------------------------------------------------------------------
# The leg on its base frame


def test_a_leg_goes_onto_its_base_frame_and_turns_as_asked() -> None:
    """First axis along x through (5, 1, 2), the second along y through (3, 1, 2).
    G3's frame at angle 0 is Rx(-pi/2) Ry(-pi/2): its x the base's y, its y the
    base's -z, its z the base's -x (radial, inward) at (0.5, 0, 0). The first axis's
    point nearest the origin, (0, 1, 2), goes to (0.5, 0, 0) and the axis onto -x, so
    (5, 1, 2), 5 m along it, goes to (-4.5, 0, 0). With ``turn = pi/2`` the second
    axis, seen along the first, points along the frame's y, the base's -z, and meets
    the first 3 m along it, at (-2.5, 0, 0)."""
    directions = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    points = np.array([[5.0, 1.0, 2.0], [3.0, 1.0, 2.0]])
    frame = pl.base_frames(3, 3, pl.Dimensions())[0]
    assert np.allclose(frame[:3, :3], [[0.0, 0.0, -1.0], [1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])
    assert np.allclose(frame[:3, 3], [0.5, 0.0, 0.0])
    d, p = place_leg(directions, points, frame, turn=math.pi / 2)
    assert np.allclose(d[0], [-1.0, 0.0, 0.0])
    assert np.allclose(p[0], [-4.5, 0.0, 0.0])
    assert np.allclose(d[1], [0.0, 0.0, -1.0])
    assert np.allclose(p[1], [-2.5, 0.0, 0.0])
    # turned by 0 instead: along the frame's x, the base's y
    d_x, _ = place_leg(directions, points, frame, turn=0.0)
    assert np.allclose(d_x[1], [0.0, 1.0, 0.0])
    # rigid: the angle and the distance between the axes are kept
    assert math.isclose(float(d[0] @ d[1]), 0.0, abs_tol=1e-12)
    # the drawing's own turn is kept without ``turn``: the first axis still on z
    d0, p0 = place_leg(directions, points, frame)
    assert np.allclose(d0[0], frame[:3, 2])
    assert math.isclose(float(np.linalg.norm(np.cross(p0[0] - frame[:3, 3], d0[0]))), 0.0,
                        abs_tol=1e-12)  # fmt: skip


def test_genes_out_of_range_name_their_fields() -> None:
    with pytest.raises(CodeError, match=r"platform: P4 is not one of P1, P2, P3, P7, P9, P10"):
        CouplingGenes(platform=4)
    with pytest.raises(CodeError) as caught:
        CouplingGenes(base=5, base_radius=-1.0, motion="4T0R")
    assert [p.field for p in caught.value.problems] == ["base", "base_radius", "motion"]


# ---------------------------------------------------------------------------
# The loop closure


def test_the_closure_s_jacobian_is_the_derivative_of_its_residual() -> None:
    """Columns of the analytic Jacobian against central differences, over the joint
    values of a generic R-P-R-R leg and all six pose coordinates."""
    code = SerialCode(4, 13, 0, 2 | 2 << 2 | 2 << 4)
    types = code.types()
    leg = decode(code, seed=3)
    d = np.array([j.axis.direction for j in leg.joints if j.axis is not None])
    p = np.array([j.axis.point or (0.0, 0.0, 0.0) for j in leg.joints if j.axis is not None])
    genes = CouplingGenes(base=4, platform=9)
    bases = pl.base_frames(4, 3, genes.dimensions())
    placed = [place_leg(d, p, frame) for frame in bases]
    D, P = np.stack([a for a, _ in placed]), np.stack([b for _, b in placed])
    couplings = pl.platform_frames(9, 3, genes.dimensions())
    rng = np.random.default_rng(0)
    qs = rng.uniform(-1.0, 1.0, (3, 4))
    position = np.array([0.1, -0.2, 0.6])
    rotation = coupled._rotation(2, 0.3) @ coupled._rotation(0, 0.2)
    pose = (0, 1, 2, 3, 4, 5)
    args = (types, D[None], P[None], couplings[None, :, :3, 3], couplings[None, :, :3, 2])

    def residual_and_jacobian(
        q: np.ndarray, x: np.ndarray, R: np.ndarray, pose: tuple[int, ...]
    ) -> tuple[np.ndarray, np.ndarray]:
        r, J = coupled._residuals_and_jacobians(*args, q[None], x[None], R[None], pose)
        return r[0], J[0]

    _, J = residual_and_jacobian(qs, position, rotation, pose)
    h = 1e-6
    for col in range(J.shape[1]):
        step = np.zeros(J.shape[1])
        step[col] = h
        plus = step_pose(qs, position, rotation, step, pose)
        minus = step_pose(qs, position, rotation, -step, pose)
        r_plus, _ = residual_and_jacobian(*plus, pose)
        r_minus, _ = residual_and_jacobian(*minus, pose)
        assert np.allclose((r_plus - r_minus) / (2 * h), J[:, col], atol=1e-7), col


@pytest.mark.parametrize("iterations", [4, 30])
def test_guesses_solved_together_close_as_each_does_alone(iterations: int) -> None:
    """The closure from four guesses at once (one batch, each guess its own
    Levenberg-Marquardt) ends where each guess alone ends, to the bit (so that a
    design does not depend on the batch it was closed in): all still open after 4
    steps, all closed after 30 (at most)."""
    code = SerialCode(4, 13, 0, 2 | 2 << 2 | 2 << 4)
    leg = decode(code, seed=3)
    d = np.array([j.axis.direction for j in leg.joints if j.axis is not None])
    p = np.array([j.axis.point or (0.0, 0.0, 0.0) for j in leg.joints if j.axis is not None])
    genes = CouplingGenes(base=1, platform=1)
    placed = [place_leg(d, p, frame) for frame in pl.base_frames(1, 3, genes.dimensions())]
    D, P = np.stack([a for a, _ in placed]), np.stack([b for _, b in placed])
    couplings = pl.platform_frames(1, 3, genes.dimensions())
    rng = np.random.default_rng(2)
    qs = rng.uniform(-np.pi, np.pi, (4, 3, 4))
    positions = np.array([0.0, 0.0, genes.height]) + rng.normal(0.0, 0.1, (4, 3))
    steps = {"tol": 1e-10, "iterations": iterations, "level": False}
    each = [np.stack([a] * 4) for a in (D, P, couplings[:, :3, 3])]
    together = coupled._attempts(code.types(), *each, None, "3T0R", qs, positions, **steps)
    one = [a[:1] for a in each]
    alone = [
        coupled._attempts(
            code.types(), *one, None, "3T0R", qs[b : b + 1], positions[b : b + 1], **steps
        )[0]
        for b in range(4)
    ]
    assert [a.residual < 1e-10 for a in alone] == [iterations == 30] * 4
    for a, b in zip(together, alone, strict=True):
        assert a.residual == b.residual
        assert np.array_equal(a.joint_values, b.joint_values)
        assert np.array_equal(a.platform_position, b.platform_position)
        assert np.array_equal(a.platform_rotation, b.platform_rotation)


def test_the_closed_legs_pass_through_their_platform_couplings() -> None:
    """Recomputed from the returned axes and platform pose: each leg's last axis
    passes within the tolerance of its coupling point and lies along its coupling
    direction (P9: radial, tilted by 20 degrees); the axes are the placed ones moved
    by the returned joint values."""
    code = SerialCode(5, 31, 0b0101, 2 | 1 << 2 | 2 << 4 | 1 << 6)  # R-R-R-R-R, two pairs meet
    types = code.types()
    leg = decode(code, seed=7)
    d = np.array([j.axis.direction for j in leg.joints if j.axis is not None])
    p = np.array([j.axis.point for j in leg.joints if j.axis is not None])
    genes = CouplingGenes(base=2, platform=9)
    dims = genes.dimensions()
    placed = [place_leg(d, p, frame) for frame in pl.base_frames(2, 3, dims)]
    D, P = np.stack([a for a, _ in placed]), np.stack([b for _, b in placed])
    couplings = pl.platform_frames(9, 3, dims)
    b, t = couplings[:, :3, 3], couplings[:, :3, 2]
    tol = 1e-12 * coupled.design_size(genes, p)
    rng = np.random.default_rng(1)
    found = None
    for _ in range(4):
        qs = rng.uniform(-math.pi, math.pi, (3, 5))
        found = coupled.close_coupled(
            types, D, P, b, t, "3T3R", qs, np.array([0.0, 0.0, 0.5]), tol=tol
        )
        if found is not None:
            break
    assert found is not None
    R, x = found.platform_rotation, found.platform_position
    assert np.allclose(R @ R.T, np.eye(3), atol=1e-12)
    for i in range(3):
        last_d, last_p = found.directions[i, -1], found.points[i, -1]
        c = x + R @ b[i]
        assert float(np.linalg.norm(np.cross(c - last_p, last_d))) < tol
        assert float(np.linalg.norm(np.cross(last_d, R @ t[i]))) < tol
    # every leg's own joint values, and the axes are the placed ones moved by them
    assert not np.allclose(found.joint_values[0], found.joint_values[1])
    first = found.directions[:, 0]
    assert np.allclose(first, D[:, 0])  # nothing moves the first axis
    for i in range(3):
        moved = nature.axes_at(types, D[i : i + 1], P[i : i + 1], found.joint_values[i : i + 1])
        assert np.allclose(moved[0][0], found.directions[i])
        assert np.allclose(moved[1][0], found.points[i])


# ---------------------------------------------------------------------------
# The document


def fig3b_code() -> SerialCode:
    design = next(read_designs(SEEDS / "fig3b_3prrr_translational.yaml"))
    code = encode(leg_designs(design)[0])
    assert code is not None
    return code


@pytest.mark.parametrize(
    ("base", "platform", "holds"), [(3, 3, False), (2, 2, False), (4, 7, True)]
)
def test_fig3b_s_leg_on_three_directions_is_translational(
    base: int, platform: int, holds: bool
) -> None:
    """Fig. 3b's leg (P with three R axes parallel to it) on G3/P3 (every axis of leg
    i radial at 120 i degrees), G2/P2 (tangential) or G4/P7 (on a cone tilted 30
    degrees from the vertical, the platform coupled at a point): each leg generates
    the Schoenflies group of its direction, and two of three non-parallel directions
    leave the translations only: 3T0R, DOF 3. A leg's slider moves the platform
    along its direction only (its planar RRR takes the rest), so three horizontal
    sliders cannot hold the vertical translation, three on the cone can: ParRobLib's
    rank losses 1, 1 and 0 for P3PRRR1G3P3, G2P2 and G4P7."""
    code = fig3b_code()
    assert code == PRRR_PARALLEL
    genes = CouplingGenes(base=base, platform=platform, motion="3T0R")
    document = coupled_document(code, 0, genes, 3, 0)
    found = analyze(load_design(document))
    assert (found["dof"], found["motion"]) == (3, "3T0R")
    assert found["ee_flags"] == [1, 1, 1, 0, 0, 0]
    assert found["actuation"]["holds_end_effector"] is holds


def test_fig3b_s_leg_all_vertical_is_schoenflies() -> None:
    """The same leg on G1/P1: every axis of every leg vertical, all three legs
    generate X(z), so the platform keeps it: 3T1R, DOF 4 (ParRobLib's P3PRRR1G1P1)."""
    document = coupled_document(PRRR_PARALLEL, 0, CouplingGenes(base=1, platform=1), 3, 0)
    found = analyze(load_design(document))
    assert (found["dof"], found["motion"]) == (4, "3T1R")


def test_the_document_has_the_legs_form_and_the_genome() -> None:
    genes = CouplingGenes(base=3, platform=3, motion="3T0R")
    document = coupled_document(PRRR_PARALLEL, 0, genes, 3, 0)
    assert document["format"] == "manipcat/1"
    assert (document["base"], document["end_effector"]) == ("base", "platform")
    assert [leg["name"] for leg in document["legs"]] == ["A", "B", "C"]
    assert all("repeat" not in leg for leg in document["legs"])
    for leg in document["legs"]:
        assert [j["type"] for j in leg["joints"]] == ["P", "R", "R", "R"]
        assert [bool(j.get("actuated")) for j in leg["joints"]] == [True, False, False, False]
        assert "point" not in leg["joints"][0]["axis"]
        for joint in leg["joints"]:
            assert math.isclose(float(np.linalg.norm(joint["axis"]["direction"])), 1.0)
    genome = document["metadata"]["synthesis"]["genome"]
    assert genome["code"] == PRRR_PARALLEL.as_dict()
    assert (genome["seed"], genome["legs"], genome["actuated"]) == (0, 3, 0)
    assert genome["coupling"] == genes.as_dict()
    # the platform held level (3T0R): the last axes of leg i radial at 120 i degrees
    rotation = document["metadata"]["synthesis"]["closure"]["platform_rotation"]
    assert np.allclose(rotation, np.eye(3))
    centre = np.array(document["end_effector_point"])
    for i, leg in enumerate(document["legs"]):
        _, directions, points = leg_axes(leg)
        radial = rz(2 * math.pi * i / 3) @ np.array([1.0, 0.0, 0.0])
        assert float(np.linalg.norm(np.cross(directions[-1], radial))) < 1e-12
        coupling = centre + 0.25 * radial
        assert float(np.linalg.norm(np.cross(coupling - points[-1], directions[-1]))) < 1e-9


def test_the_same_inputs_give_the_same_bytes() -> None:
    genes = CouplingGenes(base=4, platform=7)
    first = json.dumps(coupled_document(PRRR_PARALLEL, 5, genes, 3, 0), sort_keys=True)
    again = json.dumps(coupled_document(PRRR_PARALLEL, 5, genes, 3, 0), sort_keys=True)
    assert first == again
    other = json.dumps(coupled_document(PRRR_PARALLEL, 6, genes, 3, 0), sort_keys=True)
    assert other != first


def test_legs_that_cannot_reach_the_platform_say_so() -> None:
    """Three parallel radial R axes (G3) move the last one in the vertical plane
    normal to it, never farther from the first than the two distances between
    consecutive axes; with the platform centre held 100 m up (0T3R) its coupling
    points are at least 99.75 m up, so each leg misses by 99.75 m less those
    distances (a residual component at least that over sqrt 2). With the centre
    free (3T0R) the closure brings the platform down to the legs."""
    code = SerialCode(3, 7, 0, 0)
    leg = decode(code, seed=0)
    points = np.array([j.axis.point for j in leg.joints if j.axis is not None])
    directions = np.array([j.axis.direction for j in leg.joints if j.axis is not None])
    gaps = [
        float(np.linalg.norm(np.cross(points[k + 1] - points[k], directions[k]))) for k in range(2)
    ]
    genes = CouplingGenes(base=3, platform=7, height=100.0, motion="0T3R")
    with pytest.raises(CodeError, match="do not reach their platform couplings") as caught:
        coupled_document(code, 0, genes, 3, 0)
    message = str(caught.value)
    assert "platform 100 m above the base" in message
    left = re.search(r"leaves a residual of ([0-9.e+-]+)", message)
    assert left is not None
    assert float(left.group(1)) >= (99.75 - sum(gaps)) / math.sqrt(2)
    free = CouplingGenes(base=3, platform=7, height=100.0, motion="3T0R")
    closed = coupled_document(code, 0, free, 3, 0)
    assert closed["end_effector_point"][2] < sum(gaps) + 0.25


def test_every_leg_has_its_own_axes_and_the_code_s_relations() -> None:
    """A P-R-R-R-R leg (ParRobLib's S5PRRRR8V1 code: perpendicular pairs, the second
    and third axes meeting, the third and fourth parallel) on G1/P3: every leg keeps
    the code's consecutive relations (rigid links), and no leg is a turned copy of
    another (each has its own joint values)."""
    code = SerialCode(5, 30, 10, 69, 0, 18)
    genes = CouplingGenes(base=1, platform=3, motion="3T0R", turn=math.pi / 2)
    document = coupled_document(code, 0, genes, 3, 0)
    design = load_design(document)
    tol = design.tolerance()
    wanted = [code.situation(i) for i in range(2, code.n + 1)]
    assert wanted == [
        Relation.PERPENDICULAR,
        Relation.PERPENDICULAR_INTERSECTING,
        Relation.PARALLEL,
        Relation.PERPENDICULAR_INTERSECTING,
    ]
    legs = [leg_axes(leg) for leg in document["legs"]]
    for types, directions, points in legs:
        assert consecutive_relations(types, directions, points, tol) == wanted
    for leg in leg_designs(design):  # the same through the annotations
        found = encode(leg)
        assert found is not None
        assert (found.x0, found.x1, found.x2) == (code.x0, code.x1, code.x2)
    # leg B turned back by 120 degrees about z is not leg A
    _, d_a, p_a = legs[0]
    for i in (1, 2):
        _, d_i, p_i = legs[i]
        back = rz(-2 * math.pi * i / 3)
        lines_a = np.concatenate([plucker(d, p) for d, p in zip(d_a, p_a, strict=True)])
        lines_i = np.concatenate(
            [plucker(back @ d, back @ p) for d, p in zip(d_i, p_i, strict=True)]
        )
        assert float(np.max(np.abs(lines_a - lines_i))) > 1e-3


# ---------------------------------------------------------------------------
# ParRobLib's classes found again


def parroblib_document(name: str) -> dict[str, Any]:
    """ParRobLib's robot ``name`` of the vendored ``sym_3T0R`` list, assembled (its
    first actuation)."""
    root = parroblib_dir() / "sym_3T0R"
    robot = next(r for r in pl.read_robots(root) if r.name == name)
    table = Path(robot.file).parent / robot.family / "actuation.csv"
    actuations = [a for a in pl.read_actuations(table) if a.robot == name]
    row = next(r for r in read_tables(serroblib_dir()) if r.name == robot.leg_chain)
    return next(pl.robot_documents(robot, row, actuations))


def sets_of(document: dict[str, Any]) -> tuple[list[Any], list[Any]]:
    found = annotate(load_design(document))
    return (
        sorted((r.axes, r.relation) for r in found.relations),
        sorted((s.relation, s.axes) for s in found.sets),
    )


@pytest.mark.parametrize(
    ("name", "turn"),
    [
        ("P3PRRRR8G1P3", math.pi / 2),  # angle code 'op': the second axis radial
        ("P3PRRRR6G1P3", 0.0),  # angle code 'o': the second axis tangential
        ("P3PRRRR6V1G3P3", None),  # the drawing's turn
    ],
)
def test_a_coupled_leg_falls_in_the_class_of_parroblib_s_robot(
    name: str, turn: float | None
) -> None:
    """The leg's code read from ParRobLib's assembled robot (its first leg), drawn
    anew, coupled by the robot's methods and closed: the same topology key (the same
    actuated prismatic joint, the same relations and sets)."""
    reference = parroblib_document(name)
    design = load_design(reference)
    code = encode(leg_designs(design)[0])
    assert code is not None
    info = reference["metadata"]["parroblib"]
    base, platform = int(info["base_coupling"][1:]), int(info["platform_coupling"][1:])
    actuated = [k for k, j in enumerate(reference["legs"][0]["joints"]) if j.get("actuated")]
    assert actuated == [0]
    genes = CouplingGenes(base=base, platform=platform, motion="3T0R", turn=turn)
    document = coupled_document(code, 1, genes, 3, 0)
    assert design_keys(load_design(document))["topology"] == design_keys(design)["topology"]
    assert sets_of(document) == sets_of(reference)


def test_the_drawing_s_turn_misses_a_class_that_needs_the_second_axis_radial() -> None:
    """P3PRRRR8G1P3's leg (P vertical, second axis parallel to the fifth, which P3
    makes radial): with the drawing's turn the second axis is horizontal but not
    radial, so the closure turns the third and fourth axes vertical to bring the
    fifth radial. The consecutive relations are the same; the sets differ: the
    second and fifth axes are no longer parallel, the first, third and fourth are."""
    reference = parroblib_document("P3PRRRR8G1P3")
    code = encode(leg_designs(load_design(reference))[0])
    assert code == SerialCode(5, 30, 0, 69, 0, 18)
    genes = CouplingGenes(base=1, platform=3, motion="3T0R")
    document = coupled_document(code, 1, genes, 3, 0)
    keys = design_keys(load_design(document))["topology"]
    assert keys != design_keys(load_design(reference))["topology"]
    relations, sets = sets_of(document)
    reference_relations, reference_sets = sets_of(reference)
    assert relations == reference_relations
    assert ("parallel", ("A.J2", "A.J5")) in reference_sets
    assert ("parallel", ("A.J2", "A.J5")) not in sets
    assert any(s[0] == "parallel" and {"A.J1", "A.J3", "A.J4"} <= set(s[1]) for s in sets)
