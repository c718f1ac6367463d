"""Composition graph, legs and notation, Grübler-Kutzbach, annotations, eq. 8/10 matrices."""

from __future__ import annotations

import math

import numpy as np
import pytest

from catalog.errors import DesignError
from catalog.model import parse_design
from catalog.topology.constraints import annotate
from catalog.topology.graph import composition, composition_graph, grubler
from catalog.topology.matrices import design_from_matrices, leg_matrices
from catalog.topology.space import motion_space


def four_bar(points, directions) -> dict:
    links = ["L0", "L1", "L2", "L3"]
    joints = []
    for i, (p, d) in enumerate(zip(points, directions, strict=True)):
        joints.append(
            {
                "id": f"J{i + 1}",
                "type": "R",
                "links": [links[i], links[(i + 1) % 4]],
                "axis": {"direction": d, "point": p},
            }
        )
    joints[0]["actuated"] = True
    return {"name": "four-bar", "base": "L0", "end_effector": "L2", "joints": joints}


PLANAR = four_bar([[0, 0, 0], [0.3, 0, 0], [0.8, 0.4, 0], [1, 0, 0]], [[0, 0, 1]] * 4)


def test_composition_graph_is_bipartite_with_roles_and_sides():
    design = parse_design(PLANAR)
    g = composition_graph(design)
    assert g.number_of_nodes() == 8
    assert g.number_of_edges() == 8
    assert g.nodes["link", "L0"]["role"] == "base"
    assert g.nodes["link", "L2"]["role"] == "ee"
    assert g.nodes["link", "L1"]["role"] == "link"
    assert g.nodes["joint", "J1"] == {
        "kind": "joint",
        "type": "R",
        "actuated": True,
        "label": "joint:R*",
    }
    assert g.nodes["link", "L0"]["label"] == "link:base"
    unactuated = composition_graph(design, actuation=False)
    assert unactuated.nodes["joint", "J1"]["label"] == "joint:R"
    assert unactuated.nodes["joint", "J1"]["actuated"] is True
    assert g.edges[("joint", "J4"), ("link", "L3")]["side"] == 0
    assert g.edges[("joint", "J4"), ("link", "L0")]["side"] == 1
    kinds = {g.nodes[n]["kind"] for e in g.edges for n in e}
    assert kinds == {"link", "joint"}
    assert all(g.nodes[a]["kind"] != g.nodes[b]["kind"] for a, b in g.edges)


def test_four_bar_with_coupler_as_end_effector_has_two_legs():
    comp = composition(parse_design(PLANAR))
    assert comp.architecture == "parallel"
    assert [leg.notation for leg in comp.legs] == ["_R_R", "RR"]
    assert comp.legs[1].joints == ("J4", "J3")  # from the base outwards
    assert comp.notation == "_R_R+RR"
    assert comp.loops == 1


def test_closed_loop_without_end_effector_is_named_around_the_loop():
    doc = dict(PLANAR)
    doc.pop("end_effector")
    comp = composition(parse_design(doc))
    assert comp.architecture == "closed"
    assert comp.legs == ()
    assert comp.notation == "_R_RRR"


def test_notation_groups_identical_legs():
    assert composition(parse_design({"name": "x", "notation": "3-_R_RR"})).notation == "3-_R_RR"
    assert composition(parse_design({"name": "x", "notation": "6-U_P_S"})).notation == "6-U_P_S"
    mixed = composition(parse_design({"name": "x", "notation": "2-RRR+RPR"}))
    assert mixed.notation == "2-RRR+RPR"
    assert mixed.architecture == "parallel"
    serial = composition(parse_design({"name": "x", "notation": "RRPRRR"}))
    assert serial.architecture == "serial"
    assert serial.notation == "RRPRRR"
    assert serial.joints_by_type == {"R": 5, "P": 1}


def delta_leg_links() -> dict:
    """A Delta-style leg: R, R, a parallelogram of four R, R (links only, no geometry)."""
    joints = [
        {"id": "J1", "type": "R", "links": ["base", "arm"], "actuated": True},
        {"id": "J2", "type": "R", "links": ["arm", "top"]},
        {"id": "J3", "type": "R", "links": ["top", "rod1"]},
        {"id": "J4", "type": "R", "links": ["rod1", "bottom"]},
        {"id": "J5", "type": "R", "links": ["top", "rod2"]},
        {"id": "J6", "type": "R", "links": ["rod2", "bottom"]},
        {"id": "J7", "type": "R", "links": ["bottom", "ee"]},
        {"id": "K1", "type": "R", "links": ["base", "k"]},
        {"id": "K2", "type": "S", "links": ["k", "ee"]},
    ]
    return {"name": "leg with a loop", "base": "base", "end_effector": "ee", "joints": joints}


def test_leg_with_a_parallelogram_gets_a_grouped_notation():
    comp = composition(parse_design(delta_leg_links()))
    assert comp.architecture == "parallel"
    notations = sorted(leg.notation for leg in comp.legs)
    assert notations == ["RS", "_R_R(RR)2R"]
    loop_leg = next(leg for leg in comp.legs if not leg.serial)
    assert set(loop_leg.joints) == {f"J{i}" for i in range(1, 8)}
    assert comp.loops == 2


def test_grubler_kutzbach_counts():
    planar = parse_design(PLANAR)
    # spatial: 6 (4 - 1 - 4) + 4 = -2; planar: 3 (4 - 1 - 4) + 4 = 1
    assert grubler(planar, 6) == -2
    assert grubler(planar, 3) == 1
    assert motion_space(planar) == "planar"
    stewart = parse_design({"name": "x", "notation": "6-U_P_S"})
    # 14 links, 18 joints, freedoms 6*(2+1+3) = 36: 6 (14 - 1 - 18) + 36 = 6
    assert grubler(stewart, 6) == 6
    assert motion_space(stewart) == "spatial"


def test_spherical_four_bar_is_spherical():
    c = np.array([0.1, 0.2, 0.3])
    dirs = [[0, 0, 1], [0.6, 0, 0.8], [0, 0.6, 0.8], [0.5, 0.5, 0.70710678118654757]]
    design = parse_design(four_bar([c.tolist()] * 4, dirs))
    assert motion_space(design) == "spherical"
    ann = annotate(design)
    assert {r.relation for r in ann.relations} == {"intersecting"}
    assert [s.relation for s in ann.sets] == ["concurrent"]
    assert ann.sets[0].axes == ("J1", "J2", "J3", "J4")
    assert ann.sets[0].point == pytest.approx(tuple(c), abs=1e-12)


def test_generic_four_bar_relations_are_general_and_it_is_spatial():
    design = parse_design(
        four_bar(
            [[0, 0, 0], [0.5, 0.1, 0.2], [0.7, 0.6, -0.1], [0.1, 0.8, 0.3]],
            [[0, 0, 1], [0.3, 0.5, 0.8], [0.9, -0.1, 0.4], [-0.2, 0.7, 0.6]],
        )
    )
    ann = annotate(design)
    assert {r.relation for r in ann.relations} == {"general"}
    assert ann.sets == ()
    assert motion_space(design) == "spatial"


def ups_leg_design() -> dict:
    return {
        "name": "UPS",
        "legs": [
            {
                "joints": [
                    {
                        "type": "U",
                        "axes": [
                            {"direction": [1, 0, 0], "point": [0, 0, 0]},
                            {"direction": [0, 1, 0], "point": [0, 0, 0]},
                        ],
                    },
                    {"type": "P", "actuated": True, "axis": {"direction": [0.1, 0.2, 1]}},
                    {"type": "S", "centre": [0.1, 0.2, 1.0]},
                ]
            },
            {
                "joints": [
                    {"type": "R", "axis": {"direction": [0, 0, 1], "point": [0.5, 0, 0]}},
                    {"type": "R", "axis": {"direction": [1, 0, 0], "point": [0.1, 0.2, 1.0]}},
                ]
            },
        ],
    }


def test_u_axes_and_spherical_centres_in_annotations():
    design = parse_design(ups_leg_design())
    ann = annotate(design)
    assert ann.relation("A.J1#1", "A.J1#2") == "perpendicular-intersecting"
    assert ann.relation("A.J1#2", "A.J2") == "general"
    assert ann.relation("A.J2", "A.J3") is None  # an S is a point: only in concurrent sets
    # B.J2 passes through the S centre: a concurrent set of a line and a point
    concurrent = [s for s in ann.sets if s.relation == "concurrent"]
    assert [s.axes for s in concurrent] == [("A.J3", "B.J2")]
    assert concurrent[0].point == pytest.approx((0.1, 0.2, 1.0), abs=1e-12)
    # the U's own pair is an adjacent pair already, so no concurrent set repeats it
    assert all("A.J1#1" not in s.axes for s in concurrent)


def test_declared_constraints_without_geometry_are_the_topology():
    doc = {
        "name": "declared",
        "notation": "RRR",
        "constraints": [
            {"relation": "parallel", "axes": ["J1", "J2"]},
            {"relation": "concurrent", "axes": ["J1", "J3"], "point": [0, 0, 1]},
        ],
    }
    ann = annotate(parse_design(doc))
    assert not ann.derived
    assert ann.relation("J1", "J2") == "parallel"
    assert ann.sets[0].axes == ("J1", "J3")
    assert ann.sets[0].point == (0.0, 0.0, 1.0)
    assert ann.sets[0].declared


def test_declared_pair_relation_between_non_adjacent_axes_is_refused():
    doc = {
        "name": "declared",
        "notation": "RRR",
        "constraints": [{"relation": "perpendicular", "axes": ["J1", "J3"]}],
    }
    with pytest.raises(DesignError) as info:
        annotate(parse_design(doc))
    assert info.value.problems[0].field == "constraints[0]"
    assert "share no link" in info.value.problems[0].message


def test_declared_constraints_must_hold_in_the_geometry():
    doc = dict(PLANAR)
    doc["constraints"] = [
        {"relation": "parallel", "axes": ["J1", "J2"]},
        {"relation": "parallel", "axes": ["J1", "J3"]},
        {"relation": "concurrent", "axes": ["J1", "J2"]},
    ]
    with pytest.raises(DesignError) as info:
        annotate(parse_design(doc))
    fields = [p.field for p in info.value.problems]
    assert fields == ["constraints[2]"]
    good = dict(PLANAR)
    good["constraints"] = [{"relation": "parallel", "axes": ["J1", "J3", "J4"]}]
    ann = annotate(parse_design(good))
    assert ann.sets[0].declared
    assert not any(r.declared for r in ann.relations)


def test_leg_matrices_eq8_eq10_for_a_serial_chain():
    doc = {
        "name": "RPR",
        "legs": [
            {
                "joints": [
                    {"type": "R", "axis": {"direction": [0, 0, 1], "point": [1, 0, 0]}},
                    {"type": "P", "axis": {"direction": [0, 0, 2]}},
                    {"type": "R", "axis": {"direction": [0, 1, 0], "point": [0, 0, 2]}},
                ]
            }
        ],
    }
    exported = leg_matrices(parse_design(doc))
    assert exported["origin"] == [0.0, 0.0, 0.0]
    (leg,) = exported["legs"]
    # k: J1 and the P are both along z (class 1), J3 along y (class 2)
    assert leg["k"] == [1, 1, 2]
    # w = 1/r: J1 is 1 m from the origin, the P has w = 0, J3 passes 2 m from it
    assert leg["w"] == pytest.approx([1.0, 0.0, 0.5])
    # moment of J1: p x n = (1,0,0) x (0,0,1) = (0,-1,0)
    assert leg["m"][0] == pytest.approx([0, -1, 0])
    # the P column: m_hat is the sliding direction, n_hat perpendicular to it
    assert leg["m"][1] == pytest.approx([0, 0, 1])
    assert abs(np.dot(leg["n"][1], leg["m"][1])) < 1e-15
    rebuilt = design_from_matrices("again", exported["legs"], exported["origin"])
    assert [j.type.value for j in rebuilt.joints] == ["R", "P", "R"]
    assert rebuilt.joints[0].axis.point == pytest.approx((1.0, 0.0, 0.0))
    assert rebuilt.joints[2].axis.point == pytest.approx((0.0, 0.0, 2.0))


def test_leg_matrices_move_the_frame_when_an_axis_passes_through_the_origin():
    doc = {
        "name": "RR",
        "legs": [
            {
                "joints": [
                    {"type": "R", "axis": {"direction": [0, 0, 1], "point": [0, 0, 0]}},
                    {"type": "R", "axis": {"direction": [1, 0, 0], "point": [0, 0.5, 0.5]}},
                ]
            }
        ],
    }
    design = parse_design(doc)
    exported = leg_matrices(design)
    origin = np.array(exported["origin"])
    assert np.linalg.norm(origin[:2]) > 0.1  # away from the z axis through the old origin
    (leg,) = exported["legs"]
    # w is 1 / the distance of each axis from the new origin
    assert leg["w"][0] == pytest.approx(1.0 / float(np.linalg.norm(origin[:2])))
    rebuilt = design_from_matrices("again", exported["legs"], exported["origin"])
    ann_a = annotate(design)
    ann_b = annotate(rebuilt)
    assert [r.relation for r in ann_a.relations] == [r.relation for r in ann_b.relations]
    p = np.array(rebuilt.joints[0].axis.point)
    assert np.linalg.norm(p[:2]) < 1e-12  # the rebuilt first axis is the z axis again


def test_repeat_makes_three_legs_120_degrees_apart():
    doc = {
        "name": "3-RRR",
        "legs": [
            {
                "repeat": {"count": 3, "axis": [0, 0, 1], "point": [0, 0, 0]},
                "joints": [
                    {
                        "type": "R",
                        "actuated": True,
                        "axis": {"direction": [0, 0, 1], "point": [1, 0, 0]},
                    },
                    {"type": "R", "axis": {"direction": [0, 0, 1], "point": [1, 0.6, 0]}},
                    {"type": "R", "axis": {"direction": [0, 0, 1], "point": [0.3, 0.4, 0]}},
                ],
            }
        ],
    }
    design = parse_design(doc)
    comp = composition(design)
    assert comp.notation == "3-_R_RR"
    b1 = design.joint("B.J1").axis.point
    assert b1 == pytest.approx((math.cos(2 * math.pi / 3), math.sin(2 * math.pi / 3), 0.0))
    assert motion_space(design) == "planar"
    assert grubler(design, 3) == 3
