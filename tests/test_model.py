"""Tests of catalog.model: design documents, their validation and their canonical form."""

from __future__ import annotations

import copy
import hashlib
import json
import math
from typing import Any

import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from catalog.errors import DesignError, LimitExceededError, Problem
from catalog.limits import Limits
from catalog.model import Design, JointType, canonical_json, content_hash, parse_design

SQRT3 = math.sqrt(3.0)


# --------------------------------------------------------------------------- helpers


def four_bar() -> dict[str, Any]:
    """The planar four-bar of docs/DOCUMENTS.md (form 1), as a fresh mapping."""
    return {
        "format": "manipcat/1",
        "name": "Planar four-bar",
        "references": ["Hartenberg & Denavit 1964"],
        "base": "L0",
        "end_effector": "L2",
        "links": ["L0", "L1", "L2", "L3"],
        "joints": [
            {
                "id": "J1",
                "type": "R",
                "links": ["L0", "L1"],
                "actuated": True,
                "axis": {"direction": [0, 0, 1], "point": [0, 0, 0]},
            },
            {
                "id": "J2",
                "type": "R",
                "links": ["L1", "L2"],
                "axis": {"direction": [0, 0, 1], "point": [0.3, 0, 0]},
            },
            {
                "id": "J3",
                "type": "R",
                "links": ["L2", "L3"],
                "axis": {"direction": [0, 0, 1], "point": [0.8, 0.4, 0]},
            },
            {
                "id": "J4",
                "type": "R",
                "links": ["L3", "L0"],
                "axis": {"direction": [0, 0, 1], "point": [1, 0, 0]},
            },
        ],
    }


def mixed_chain() -> dict[str, Any]:
    """A serial R-U-P-S chain with geometry: one joint of each kind constraints care about."""
    return {
        "name": "R-U-P-S chain",
        "end_effector": "ee",
        "joints": [
            {
                "id": "J1",
                "type": "R",
                "links": ["base", "a"],
                "axis": {"direction": [0, 0, 1], "point": [0, 0, 0]},
            },
            {
                "id": "J2",
                "type": "U",
                "links": ["a", "b"],
                "axes": [
                    {"direction": [1, 0, 0], "point": [0, 0, 1]},
                    {"direction": [0, 1, 0], "point": [0, 0, 1]},
                ],
            },
            {"id": "J3", "type": "P", "links": ["b", "c"], "axis": {"direction": [0, 0, 1]}},
            {"id": "J4", "type": "S", "links": ["c", "ee"], "centre": [0, 0, 2]},
        ],
        "constraints": [{"relation": "perpendicular", "axes": ["J1", "J2#1"]}],
    }


def planar_3rrr() -> dict[str, Any]:
    """The planar 3-RRR of docs/DOCUMENTS.md (form 2)."""
    return {
        "format": "manipcat/1",
        "name": "Planar 3-RRR",
        "base": "base",
        "end_effector": "platform",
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


def design_error(doc: Any, **kwargs: Any) -> DesignError:
    with pytest.raises(DesignError) as info:
        parse_design(doc, **kwargs)
    return info.value


def assert_problem(err: DesignError | LimitExceededError, field: str, fragment: str) -> Problem:
    """The one problem of ``err`` at ``field``; its message must contain ``fragment``."""
    at_field = [p for p in err.problems if p.field == field]
    assert at_field, f"no problem at {field!r}; got {err.problems}"
    matching = [p for p in at_field if fragment in p.message]
    assert matching, f"no message with {fragment!r} at {field!r}; got {at_field}"
    return matching[0]


def only_problem(doc: Any, field: str, fragment: str) -> Problem:
    err = design_error(doc)
    assert len(err.problems) == 1, err.problems
    return assert_problem(err, field, fragment)


# --------------------------------------------------------------------------- fields and types


def test_unknown_joint_type() -> None:
    doc = four_bar()
    doc["joints"][2]["type"] = "X"
    problem = only_problem(doc, "joints[2].type", "unknown joint type 'X'")
    assert "R, P, H, C, U, S, E" in problem.message


@pytest.mark.parametrize(
    ("edit", "field"),
    [
        (lambda d: d.update(colour="red"), "colour"),
        (lambda d: d["joints"][2].update(foo=1), "joints[2].foo"),
        (lambda d: d["joints"][1]["axis"].update(origin=[0, 0, 0]), "joints[1].axis.origin"),
        (lambda d: d.update(links=[{"id": "L0", "mass": 1}, "L1", "L2", "L3"]), "links[0].mass"),
    ],
)
def test_unknown_field(edit: Any, field: str) -> None:
    doc = four_bar()
    edit(doc)
    only_problem(doc, field, "unknown field")


def test_unknown_field_in_a_leg() -> None:
    doc = planar_3rrr()
    doc["legs"][0]["joints"][1]["bogus"] = 1
    only_problem(doc, "legs[0].joints[1].bogus", "unknown field")


@pytest.mark.parametrize("vector", [[0, 1], [0, 1, 0, 0], []])
@pytest.mark.parametrize("name", ["direction", "point"])
def test_wrong_vector_length(vector: list[float], name: str) -> None:
    doc = four_bar()
    doc["joints"][2]["axis"][name] = vector
    problem = only_problem(doc, f"joints[2].axis.{name}", "exactly 3 components")
    assert f"got {len(vector)}" in problem.message


def test_wrong_length_of_a_centre() -> None:
    doc = mixed_chain()
    doc["joints"][3]["centre"] = [0, 0]
    only_problem(doc, "joints[3].centre", "exactly 3 components")


@pytest.mark.parametrize(
    ("edit", "field"),
    [
        (lambda d: d["joints"][2]["axis"].update(direction=[0, 0, 0]), "joints[2].axis.direction"),
        (
            lambda d: d["joints"][0]["axis"].update(direction=[0.0, -0.0, 0]),
            "joints[0].axis.direction",
        ),
        (
            lambda d: d["joints"][1]["axes"][1].update(direction=[0, 0, 0]),
            "joints[1].axes[1].direction",
        ),
        (
            lambda d: d["joints"][2]["axis"].update(direction=[1e-13, 0, 0]),
            "joints[2].axis.direction",
        ),
    ],
)
def test_zero_vector(edit: Any, field: str) -> None:
    doc = mixed_chain()
    doc["constraints"] = []
    edit(doc)
    only_problem(doc, field, "must not be zero")


def test_zero_normal_of_a_planar_joint() -> None:
    doc = {
        "name": "E",
        "joints": [
            {
                "id": "J1",
                "type": "E",
                "links": ["base", "ee"],
                "normal": [0, 0, 0],
                "point": [0, 0, 0],
            }
        ],
    }
    only_problem(doc, "joints[0].normal", "must not be zero")


def test_zero_repeat_axis() -> None:
    doc = planar_3rrr()
    doc["legs"][0]["repeat"]["axis"] = [0, 0, 0]
    only_problem(doc, "legs[0].repeat.axis", "must not be zero")


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
@pytest.mark.parametrize(("name", "index"), [("direction", 0), ("point", 2)])
def test_non_finite_component(bad: float, name: str, index: int) -> None:
    doc = four_bar()
    vector = [0.5, 0.5, 0.5]
    vector[index] = bad
    doc["joints"][2]["axis"][name] = vector
    only_problem(doc, f"joints[2].axis.{name}[{index}]", "finite")


def test_non_finite_component_read_from_yaml() -> None:
    doc = four_bar()
    doc["joints"][3]["axis"]["point"] = yaml.safe_load("[1, .nan, 0]")
    only_problem(doc, "joints[3].axis.point[1]", "finite")


def test_non_finite_pitch() -> None:
    doc = four_bar()
    doc["joints"][1].update(type="H", pitch=math.nan)
    only_problem(doc, "joints[1].pitch", "finite")


@pytest.mark.parametrize(
    ("edit", "field", "fragment"),
    [
        (lambda d: d["joints"][2]["axis"].update(point=["0", 0, 0]), "joints[2].axis.point[0]",
         "expected a number, got the text '0'"),
        (lambda d: d["joints"][2]["axis"].update(direction=[0, True, 0]),
         "joints[2].axis.direction[1]", "expected a number, got the boolean true"),
        (lambda d: d["joints"][0].update(actuated="yes"), "joints[0].actuated",
         "expected true or false, got the text 'yes'"),
        (lambda d: d["joints"][0].update(actuated=1), "joints[0].actuated",
         "expected true or false, got the integer 1"),
        (lambda d: d.update(name=7), "name", "expected text, got the integer 7"),
        (lambda d: d.update(references="Hunt 1978"), "references",
         "expected a list, got the text 'Hunt 1978'"),
        (lambda d: d.update(expected={"dof": "1", "source": "x"}), "expected.dof",
         "expected an integer, got the text '1'"),
        (lambda d: d.update(expected={"dof": 1.0, "source": "x"}), "expected.dof",
         "expected an integer, got the number 1.0"),
        (lambda d: d["joints"][1].update(type="H", pitch="0.1"), "joints[1].pitch",
         "expected a number, got the text '0.1'"),
    ],
)  # fmt: skip
def test_types_are_strict(edit: Any, field: str, fragment: str) -> None:
    """Numbers are numbers and booleans true or false: nothing is coerced from text."""
    doc = four_bar()
    edit(doc)
    only_problem(doc, field, fragment)


def test_repeat_count_written_as_text_is_refused() -> None:
    doc = planar_3rrr()
    doc["legs"][0]["repeat"]["count"] = "3"
    only_problem(doc, "legs[0].repeat.count", "expected an integer, got the text '3'")


def test_lists_and_tuples_are_both_accepted_where_a_fixed_length_is_meant() -> None:
    as_lists = mixed_chain()
    as_tuples = mixed_chain()
    as_tuples["joints"][1]["axes"] = tuple(as_tuples["joints"][1]["axes"])
    as_tuples["joints"][0]["links"] = ("base", "a")
    assert canonical_json(parse_design(as_lists)) == canonical_json(parse_design(as_tuples))


@pytest.mark.parametrize(
    ("edit", "field"),
    [
        (lambda d: d["joints"][2]["axis"].update(direction=[1e200, 0, 0]),
         "joints[2].axis.direction"),
        (lambda d: d["joints"][2]["axis"].update(direction=[-1e200, 1e200, 1e200]),
         "joints[2].axis.direction"),
        (lambda d: d["joints"][3]["axis"].update(point=[0, 0, 1e200]), "joints[3].axis.point"),
        (lambda d: d["joints"][1].update(type="H", pitch=1e200), "joints[1].pitch"),
        (lambda d: d["joints"][0]["axis"].update(point=[0, 0, 10**400]),
         "joints[0].axis.point[2]"),
    ],
)  # fmt: skip
def test_huge_numbers_are_refused_without_overflow(edit: Any, field: str) -> None:
    """A component of 1e200 used to overflow squaring a direction; warnings are errors."""
    doc = four_bar()
    edit(doc)
    problem = only_problem(doc, field, "out of")
    assert "out of range" in problem.message or "out of the range" in problem.message


def test_magnitude_bound_is_the_limit() -> None:
    doc = four_bar()
    doc["joints"][3]["axis"]["point"] = [1e9, 0, 0]
    assert parse_design(doc).joints[3].axis.point == (1e9, 0.0, 0.0)  # type: ignore[union-attr]
    doc["joints"][3]["axis"]["point"] = [1.001e9, 0, 0]
    problem = only_problem(doc, "joints[3].axis.point", "1.001e+09")
    assert "at most 1e+09" in problem.message
    assert parse_design(doc, limits=Limits(max_magnitude=1e10)).name == "Planar four-bar"


def test_magnitude_bound_applies_to_the_copies_of_a_repeated_leg() -> None:
    doc = planar_3rrr()
    # the written leg is within the bound; its copy turned by 120 degrees about a far
    # point lands past it
    doc["legs"][0]["repeat"]["point"] = [9e8, 0, 0]
    doc["legs"][0]["joints"][0]["axis"]["point"] = [-9e8, 0, 0]
    err = design_error(doc)
    assert_problem(err, "legs[0].joints[0].axis.point", "out of range")


def test_metric_constant_past_the_bound() -> None:
    doc = four_bar()
    doc["constraints"] = [
        {"relation": "metric", "equal": [{"distance": ["J1", "J3"]}, {"value": 1e300}]}
    ]
    only_problem(doc, "constraints[0].equal[1].value", "out of range")


@pytest.mark.parametrize(
    ("edit", "field", "fragment"),
    [
        (lambda d: d.update(metadata={"x": math.nan}), "metadata.x", "nan is not a finite"),
        (lambda d: d.update(metadata={"x": [1, {"y": -math.inf}]}), "metadata.x[1].y",
         "-inf is not a finite"),
        (lambda d: d.update(metadata={"\ud800": 1}), "metadata.\\ud800",
         "the key: a lone surrogate U+D800"),
        (lambda d: d.update(metadata={"a": "a\u0000b"}), "metadata.a",
         "the control character U+0000 (character 2)"),
        (lambda d: d.update(metadata={"tags": ["ok", "bell\u0007"]}), "metadata.tags[1]",
         "control character U+0007"),
        (lambda d: d.update(name="four\u001bbar"), "name", "control character U+001B"),
        (lambda d: d["joints"][0].update(id="J\udfff"), "joints[0].id", "lone surrogate"),
        (lambda d: d.update(references=["Hunt\x00"]), "references[0]", "U+0000"),
        (lambda d: d.update(metadata={1: "one"}), "metadata.1",
         "a key is text, not the integer 1"),
        (lambda d: d.update(metadata={"raw": b"bytes"}), "metadata.raw",
         "a bytes is not a value of a document"),
    ],
)  # fmt: skip
def test_every_value_of_the_document_is_checked(edit: Any, field: str, fragment: str) -> None:
    """Lone surrogates were stored and could not be read back; NUL was refused by
    PostgreSQL; NaN in metadata failed with no field named."""
    doc = four_bar()
    edit(doc)
    problem = only_problem(doc, field, fragment)
    json.dumps(problem.as_dict(), ensure_ascii=False).encode("utf-8")  # printable as given


def test_tab_newline_and_carriage_return_are_text() -> None:
    doc = four_bar()
    doc["description"] = "line one\r\n\tline two"
    doc["metadata"] = {"note": "a\tb\nc", "dates": "2024-01-01"}
    assert parse_design(doc).description == "line one\r\n\tline two"


def test_value_problems_are_reported_together() -> None:
    doc = four_bar()
    doc["metadata"] = {"a": math.nan, "b": "x\x00", "c": [math.inf]}
    err = design_error(doc)
    assert [p.field for p in err.problems] == ["metadata.a", "metadata.b", "metadata.c[0]"]


def test_document_nested_deeper_than_the_limit() -> None:
    deep: Any = "bottom"
    for _ in range(63):  # the document itself is level 1, metadata level 2
        deep = [deep]
    doc = four_bar()
    doc["metadata"] = {"deep": deep}
    with pytest.raises(LimitExceededError) as info:
        parse_design(doc)
    problem = assert_problem(info.value, "metadata.deep" + "[0]" * 62, "limit of 64 levels")
    assert problem.field.endswith("[0]")
    doc["metadata"] = {"deep": deep[0]}  # 64 levels
    assert parse_design(doc).metadata["deep"] == deep[0]


def test_a_cycle_is_refused_by_its_depth() -> None:
    loop: list[Any] = []
    loop.append(loop)
    doc = four_bar()
    doc["metadata"] = {"loop": loop}
    with pytest.raises(LimitExceededError, match="nested deeper than 64 levels"):
        parse_design(doc)


def test_document_larger_than_the_limit_counts_shared_values_each_time() -> None:
    """A value shared many times (as YAML aliases make) counts at its expanded size."""
    doc = four_bar()
    chunk = "x" * 1000
    doc["metadata"] = {"copies": [chunk] * 2000}  # 2 MB as JSON, 2000 references in memory
    with pytest.raises(LimitExceededError) as info:
        parse_design(doc, source="bomb.yaml")
    assert str(info.value).startswith("bomb.yaml: the document is larger than the limit of")
    assert_problem(info.value, "metadata", "exceeds the limit of 1048576 bytes")
    doc["metadata"] = {"copies": [chunk] * 900}
    assert len(parse_design(doc).metadata["copies"]) == 900


def test_document_size_is_its_compact_json() -> None:
    doc = four_bar()
    size = len(json.dumps(doc, separators=(",", ":"), ensure_ascii=False).encode("utf-8"))
    assert parse_design(doc, limits=Limits(max_document_bytes=size)).name == "Planar four-bar"
    with pytest.raises(LimitExceededError):
        parse_design(doc, limits=Limits(max_document_bytes=size - 1))


# --------------------------------------------------------------------------- geometry per type


def test_point_on_a_prismatic_axis() -> None:
    doc = four_bar()
    doc["joints"][2]["type"] = "P"
    only_problem(doc, "joints[2].axis.point", "direction only")


def test_point_on_a_prismatic_axis_in_a_repeated_leg_is_reported_once() -> None:
    doc = planar_3rrr()
    doc["legs"][0]["joints"][1]["type"] = "P"
    only_problem(doc, "legs[0].joints[1].axis.point", "direction only")


@pytest.mark.parametrize("joint_type", ["R", "P", "C"])
def test_pitch_on_a_joint_that_is_not_helical(joint_type: str) -> None:
    doc = four_bar()
    doc["joints"][2].update(type=joint_type, pitch=0.01)
    if joint_type == "P":
        doc["joints"][2]["axis"].pop("point")
    only_problem(doc, "joints[2].pitch", f"a {joint_type} joint takes no 'pitch'")


def test_pitch_on_a_spherical_joint() -> None:
    doc = mixed_chain()
    doc["joints"][3]["pitch"] = 0.01
    assert_problem(design_error(doc), "joints[3].pitch", "a S joint takes no 'pitch'")


def test_helical_joint_without_pitch() -> None:
    doc = four_bar()
    doc["joints"][2]["type"] = "H"
    only_problem(doc, "joints[2].pitch", "needs its pitch")


def test_helical_joint_with_zero_pitch() -> None:
    doc = four_bar()
    doc["joints"][2].update(type="H", pitch=0)
    only_problem(doc, "joints[2].pitch", "must not be zero")


def test_helical_joint_with_pitch_is_valid() -> None:
    doc = four_bar()
    doc["joints"][2].update(type="H", pitch=0.005)
    design = parse_design(doc)
    assert design.joint("J3").type is JointType.H
    assert design.joint("J3").pitch == 0.005


@pytest.mark.parametrize("joint_type", ["R", "H", "C"])
def test_axis_without_point(joint_type: str) -> None:
    doc = four_bar()
    doc["joints"][2]["type"] = joint_type
    if joint_type == "H":
        doc["joints"][2]["pitch"] = 0.01
    del doc["joints"][2]["axis"]["point"]
    only_problem(doc, "joints[2].axis.point", f"a {joint_type} joint's axis needs a point")


def test_universal_axis_without_point() -> None:
    doc = mixed_chain()
    del doc["joints"][1]["axes"][1]["point"]
    only_problem(doc, "joints[1].axes[1].point", "a U joint's axis needs a point")


def test_geometry_field_of_another_type() -> None:
    doc = four_bar()
    doc["joints"][2]["centre"] = [0, 0, 0]
    only_problem(doc, "joints[2].centre", "a R joint takes no 'centre'")


def test_missing_geometry_on_some_joints_only() -> None:
    doc = four_bar()
    del doc["joints"][2]["axis"]
    problem = only_problem(doc, "joints[2]", "no geometry while others have")
    assert "'J3'" in problem.message


def test_no_geometry_at_all_is_valid() -> None:
    doc = four_bar()
    for joint in doc["joints"]:
        del joint["axis"]
    design = parse_design(doc)
    assert not design.has_geometry
    assert [j.id for j in design.joints] == ["J1", "J2", "J3", "J4"]


def test_universal_joint_with_intersecting_perpendicular_axes_is_valid() -> None:
    design = parse_design(mixed_chain())
    assert design.joint("J2").axis_names() == ["J2#1", "J2#2"]
    assert design.has_geometry


@pytest.mark.parametrize(
    ("second", "situation"),
    [
        ({"direction": [0, 1, 0], "point": [0, 0, 1.5]}, "(they are perpendicular)"),
        ({"direction": [0.5, SQRT3 / 2, 0], "point": [0, 0, 1]}, "(they are intersecting)"),
        ({"direction": [1, 0, 0], "point": [0, 0, 1]}, "(they are coaxial)"),
    ],
    ids=["skew", "sixty-degrees", "coaxial"],
)
def test_universal_joint_axes_must_intersect_at_right_angles(
    second: dict[str, Any], situation: str
) -> None:
    doc = mixed_chain()
    doc["joints"][1]["axes"][1] = second
    problem = only_problem(doc, "joints[1].axes", "must intersect at right angles")
    assert situation in problem.message
    assert "'J2'" in problem.message


def test_universal_joint_in_a_leg() -> None:
    doc = {
        "name": "one U leg",
        "legs": [
            {
                "joints": [
                    {
                        "type": "U",
                        "axes": [
                            {"direction": [1, 0, 0], "point": [0, 0, 0]},
                            {"direction": [0, 1, 0], "point": [0, 0, 1]},
                        ],
                    }
                ]
            }
        ],
    }
    only_problem(doc, "legs[0].joints[0].axes", "must intersect at right angles")


# --------------------------------------------------------------------------- ids and links


def test_duplicate_joint_ids() -> None:
    doc = four_bar()
    doc["joints"][2]["id"] = "J1"
    problem = only_problem(doc, "joints[2].id", "duplicate joint id 'J1'")
    assert "joints[0]" in problem.message


def test_duplicate_link_ids() -> None:
    doc = four_bar()
    doc["links"].append("L0")
    only_problem(doc, "links[4].id", "duplicate link id 'L0'")


def test_id_of_both_a_joint_and_a_link() -> None:
    doc = four_bar()
    doc["joints"][2]["id"] = "L3"
    only_problem(doc, "joints[2].id", "'L3' names both a joint and a link")


def test_id_of_both_a_joint_and_an_implied_link() -> None:
    doc = four_bar()
    del doc["links"]
    doc["joints"][0]["id"] = "L2"
    only_problem(doc, "joints[0].id", "'L2' names both a joint and a link")


def test_joint_coupling_a_link_to_itself() -> None:
    doc = four_bar()
    doc["joints"][2]["links"] = ["L2", "L2"]
    assert_problem(design_error(doc), "joints[2].links", "couples 'L2' to itself")


def test_joint_with_three_links() -> None:
    doc = four_bar()
    doc["joints"][1]["links"] = ["L1", "L2", "L3"]
    only_problem(doc, "joints[1].links", "exactly two links, got 3")


def test_declared_link_never_connected() -> None:
    doc = four_bar()
    doc["links"].insert(1, "L9")
    only_problem(doc, "links[1]", "'L9' is never connected")


def test_joint_naming_a_link_not_declared() -> None:
    doc = four_bar()
    doc["joints"][3]["links"] = ["L3", "L9"]
    err = design_error(doc)
    assert_problem(err, "joints[3].links[1]", "'L9' is not in 'links'")


def test_base_not_touched_by_any_joint() -> None:
    doc = four_bar()
    doc["base"] = "ground"
    only_problem(doc, "base", "'ground' is not coupled by any joint")


def test_default_base_not_touched_by_any_joint() -> None:
    doc = four_bar()
    del doc["base"]
    only_problem(doc, "base", "'base' is not coupled by any joint")


def test_end_effector_not_touched_by_any_joint() -> None:
    doc = four_bar()
    doc["end_effector"] = "tool"
    only_problem(doc, "end_effector", "'tool' is not coupled by any joint")


def test_end_effector_is_the_base() -> None:
    doc = four_bar()
    doc["end_effector"] = "L0"
    only_problem(doc, "end_effector", "cannot be the base")


def test_disconnected_graph() -> None:
    doc = four_bar()
    del doc["links"]
    doc["end_effector"] = "L1"
    doc["joints"][2]["links"] = ["L4", "L3"]
    doc["joints"][3]["links"] = ["L3", "L4"]
    problem = only_problem(doc, "joints", "falls apart into 2 pieces")
    assert "links L3, L4 are not connected" in problem.message


def test_not_a_mapping() -> None:
    only_problem(["joints"], "", "a design document is a mapping")


# --------------------------------------------------------------------------- limits


def _joints_form(n: int) -> dict[str, Any]:
    links = ["base", *(f"L{i}" for i in range(1, n)), "ee"]
    return {
        "name": "chain",
        "joints": [
            {"id": f"J{i + 1}", "type": "R", "links": [links[i], links[i + 1]]} for i in range(n)
        ],
    }


def _legs_form(n: int) -> dict[str, Any]:
    # two joints written, repeated n // 2 times: the written leg alone is under the limit
    return {"name": "legs", "legs": [{"repeat": {"count": n // 2}, "joints": [{"type": "R"}] * 2}]}


def _notation_form(n: int) -> dict[str, Any]:
    return {"name": "notation", "notation": f"{n // 3}-_U_PS"}


@pytest.mark.parametrize("form", [_joints_form, _legs_form, _notation_form])
def test_more_joints_than_the_limit(form: Any) -> None:
    doc = form(6)
    assert len(parse_design(doc, limits=Limits(max_joints=6)).joints) == 6
    with pytest.raises(LimitExceededError) as info:
        parse_design(doc, limits=Limits(max_joints=5))
    assert "6 joints" in str(info.value)
    assert_problem(info.value, "joints", "6 joints exceed the limit of 5")


def test_joint_limit_is_checked_before_anything_else() -> None:
    doc = _joints_form(4)
    doc["joints"][0]["type"] = "X"
    with pytest.raises(LimitExceededError):
        parse_design(doc, limits=Limits(max_joints=3), source="big.yaml")


def test_joint_limit_message_names_the_source() -> None:
    with pytest.raises(LimitExceededError, match=r"^big\.yaml: the design has 4 joints"):
        parse_design(_joints_form(4), limits=Limits(max_joints=3), source="big.yaml")


def test_more_links_than_the_limit() -> None:
    with pytest.raises(LimitExceededError) as info:
        parse_design(four_bar(), limits=Limits(max_links=3))
    assert_problem(info.value, "links", "4 links exceed the limit of 3")
    assert len(parse_design(four_bar(), limits=Limits(max_links=4)).links) == 4


# --------------------------------------------------------------------------- forms


@pytest.mark.parametrize(
    ("extra", "got"),
    [
        ({"legs": [{"joints": [{"type": "R"}]}]}, "(got joints, legs)"),
        ({"notation": "RR"}, "(got joints, notation)"),
    ],
)
def test_more_than_one_form(extra: dict[str, Any], got: str) -> None:
    doc = four_bar()
    doc.update(extra)
    problem = only_problem(doc, "", "exactly one of 'joints', 'legs' or 'notation'")
    assert got in problem.message


def test_legs_and_notation() -> None:
    doc = planar_3rrr()
    doc["notation"] = "3-RRR"
    problem = only_problem(doc, "", "exactly one of")
    assert "(got legs, notation)" in problem.message


def test_no_form() -> None:
    doc = {"name": "nothing", "base": "base"}
    problem = only_problem(doc, "", "exactly one of 'joints', 'legs' or 'notation'")
    assert "(got" not in problem.message


def test_links_with_the_legs_form() -> None:
    doc = planar_3rrr()
    doc["links"] = ["base", "platform"]
    only_problem(doc, "", "'links' goes with the 'joints' form only")


@pytest.mark.parametrize(
    ("notation", "fragment"),
    [
        ("3-", "cannot read '3-'"),
        ("3-RXR", "unknown joint type 'X' in '3-RXR'"),
        ("0-RRR", "leg count 0 in '0-RRR' is out of range"),
        ("65-RRR", "leg count 65"),
        ("", "the notation is empty"),
        ("   ", "the notation is empty"),
        ("RR++RR", "cannot read ''"),
        ("3-R_R", "cannot read '3-R_R'"),
    ],
)
def test_notation_syntax_errors(notation: str, fragment: str) -> None:
    only_problem({"name": "bad", "notation": notation}, "notation", fragment)


# --------------------------------------------------------------------------- constraints


@pytest.mark.parametrize(
    ("constraint", "field", "fragment"),
    [
        ({"relation": "parallel", "axes": ["J1", "J9"]}, "constraints[1].axes[1]", "'J9'"),
        ({"relation": "parallel", "axes": ["J2", "J1"]}, "constraints[1].axes[0]", "J2#1 or J2#2"),
        ({"relation": "parallel", "axes": ["J1#1", "J3"]}, "constraints[1].axes[0]", "single axis"),
        ({"relation": "parallel", "axes": ["J3", "J4"]}, "constraints[1].axes[1]", "is a point"),
        (
            {"relation": "perpendicular", "axes": ["J4", "J3"]},
            "constraints[1].axes[0]",
            "concurrent set",
        ),
        (
            {"relation": "intersecting", "axes": ["J2#2", "J3"]},
            "constraints[1].axes[1]",
            "'J3' is a direction only (P joint): 'intersecting' does not apply",
        ),
        (
            {"relation": "concurrent", "axes": ["J3", "J2#1"]},
            "constraints[1].axes[0]",
            "'concurrent' does not apply",
        ),
        (
            {"relation": "parallel", "axes": ["J1", "J3"], "point": [0, 0, 0]},
            "constraints[1]",
            "only a concurrent set takes a 'point'",
        ),
        (
            {"relation": "intersecting", "axes": ["J1", "J2#1", "J2#2"]},
            "constraints[1]",
            "exactly two axes",
        ),
        ({"relation": "parallel", "axes": ["J1", "J1"]}, "constraints[1]", "named twice"),
        ({"relation": "parallel", "axes": ["J1"]}, "constraints[1].axes", "at least 2"),
        ({"relation": "skew", "axes": ["J1", "J3"]}, "constraints[1].relation", "'concurrent'"),
    ],
    ids=[
        "unknown-axis",
        "U-without-index",
        "index-on-R",
        "S-in-parallel-set",
        "S-in-pair",
        "P-intersecting",
        "P-concurrent",
        "point-on-parallel",
        "pair-of-three",
        "same-axis-twice",
        "one-axis",
        "unknown-relation",
    ],
)
def test_bad_constraint(constraint: dict[str, Any], field: str, fragment: str) -> None:
    doc = mixed_chain()
    doc["constraints"].append(constraint)
    only_problem(doc, field, fragment)


def test_valid_constraints_are_kept() -> None:
    doc = mixed_chain()
    doc["constraints"] += [
        {"relation": "concurrent", "axes": ["J2#1", "J2#2", "J4"], "point": [0, 0, 1]},
        {"relation": "parallel", "axes": ["J1", "J3"]},
    ]
    design = parse_design(doc)
    assert [(c.relation, c.axes) for c in design.constraints] == [
        ("perpendicular", ["J1", "J2#1"]),
        ("concurrent", ["J2#1", "J2#2", "J4"]),
        ("parallel", ["J1", "J3"]),
    ]
    assert design.constraints[1].point == (0.0, 0.0, 1.0)


# --------------------------------------------------------------------------- many problems


def test_several_structural_problems_are_reported_together() -> None:
    doc = four_bar()
    doc["base"] = "ground"
    doc["joints"][1]["id"] = "J1"
    doc["joints"][2]["pitch"] = 0.1
    doc["links"].append("L9")
    err = design_error(doc, source="four-bar.yaml")
    assert len(err.problems) == 4
    assert_problem(err, "joints[1].id", "duplicate joint id 'J1'")
    assert_problem(err, "joints[2].pitch", "takes no 'pitch'")
    assert_problem(err, "links[4]", "'L9' is never connected")
    assert_problem(err, "base", "'ground' is not coupled")
    assert str(err).startswith("four-bar.yaml: invalid design (4 problems): ")
    assert err.source == "four-bar.yaml"


def test_several_field_problems_are_reported_together() -> None:
    doc = four_bar()
    doc["joints"][0]["type"] = "Q"
    doc["joints"][1]["axis"]["direction"] = [0, 0, 0]
    doc["joints"][3]["axis"]["point"] = [1, 2]
    doc["colour"] = "red"
    err = design_error(doc)
    assert sorted(p.field for p in err.problems) == [
        "colour",
        "joints[0].type",
        "joints[1].axis.direction",
        "joints[3].axis.point",
    ]


# --------------------------------------------------------------------------- positive side


def test_links_and_joints_form() -> None:
    design = parse_design(four_bar())
    assert isinstance(design, Design)
    assert design.name == "Planar four-bar"
    assert design.references == ["Hartenberg & Denavit 1964"]
    assert (design.base, design.end_effector) == ("L0", "L2")
    assert [link.id for link in design.links] == ["L0", "L1", "L2", "L3"]
    assert [j.id for j in design.joints] == ["J1", "J2", "J3", "J4"]
    assert [j.actuated for j in design.joints] == [True, False, False, False]
    assert design.joint("J3").links == ("L2", "L3")
    axis = design.joint("J3").axis
    assert axis is not None
    assert axis.point == (0.8, 0.4, 0.0)
    assert design.has_geometry
    assert [design.role(x) for x in ("L0", "L1", "L2")] == ["base", "link", "ee"]


def test_links_and_joints_form_without_links_list_and_defaults() -> None:
    doc = four_bar()
    del doc["links"], doc["end_effector"]
    doc["base"] = "L1"
    design = parse_design(doc)
    assert design.end_effector is None
    assert [link.id for link in design.links] == ["L0", "L1", "L2", "L3"]


def test_links_as_strings_or_as_mappings() -> None:
    as_strings = four_bar()
    as_mappings = four_bar()
    as_mappings["links"] = [{"id": x} for x in as_strings["links"]]
    assert canonical_json(parse_design(as_strings)) == canonical_json(parse_design(as_mappings))

    named = four_bar()
    named["links"] = [{"id": "L0", "name": "ground"}, "L1", {"id": "L2", "name": "coupler"}, "L3"]
    design = parse_design(named)
    assert [(link.id, link.name) for link in design.links] == [
        ("L0", "ground"),
        ("L1", None),
        ("L2", "coupler"),
        ("L3", None),
    ]
    assert '{"id":"L0","name":"ground"}' in canonical_json(design)


def test_legs_form_with_repeat() -> None:
    design = parse_design(planar_3rrr())
    assert [j.id for j in design.joints] == [f"{leg}.J{k}" for leg in "ABC" for k in (1, 2, 3)]
    assert [j.id for j in design.joints if j.actuated] == ["A.J1", "B.J1", "C.J1"]
    assert design.joint("B.J1").links == ("base", "B.L1")
    assert design.joint("B.J2").links == ("B.L1", "B.L2")
    assert design.joint("B.J3").links == ("B.L2", "platform")
    assert {link.id for link in design.links} == {
        "base",
        "platform",
        *(f"{leg}.L{k}" for leg in "ABC" for k in (1, 2)),
    }
    assert len(design.links) == 8


def test_legs_form_rotates_the_copies() -> None:
    design = parse_design(planar_3rrr())
    h = SQRT3 / 2  # sin 120 degrees; cos 120 degrees = -1/2
    expected = {
        "A.J1": (1.0, 0.0),
        "A.J2": (1.0, 0.6),
        "A.J3": (0.3, 0.4),
        # copy B turned by 120 degrees: (x, y) -> (-x/2 - h y, h x - y/2)
        "B.J1": (-0.5, h),
        "B.J2": (-0.5 - 0.6 * h, h - 0.3),
        "B.J3": (-0.15 - 0.4 * h, 0.3 * h - 0.2),
        # copy C turned by 240 degrees: (x, y) -> (-x/2 + h y, -h x - y/2)
        "C.J1": (-0.5, -h),
        "C.J2": (-0.5 + 0.6 * h, -h - 0.3),
        "C.J3": (-0.15 + 0.4 * h, -0.3 * h - 0.2),
    }
    for joint_id, (x, y) in expected.items():
        axis = design.joint(joint_id).axis
        assert axis is not None
        assert axis.point is not None
        assert axis.point == pytest.approx((x, y, 0.0), abs=1e-12), joint_id
        assert axis.direction == pytest.approx((0.0, 0.0, 1.0), abs=1e-12), joint_id


def test_repeat_about_an_axis_off_the_origin() -> None:
    doc = {
        "name": "two legs",
        "legs": [
            {
                "repeat": {"count": 2, "axis": [0, 0, 2], "point": [1, 0, 0]},
                "joints": [
                    {"type": "R", "axis": {"direction": [1, 0, 0], "point": [2, 0, 0]}},
                    {"type": "S", "centre": [1, 1, 1]},
                ],
            }
        ],
    }
    design = parse_design(doc)
    b1, b2 = design.joint("B.J1"), design.joint("B.J2")
    assert b1.axis is not None
    assert b1.axis.point == pytest.approx((0.0, 0.0, 0.0), abs=1e-12)
    assert b1.axis.direction == pytest.approx((-1.0, 0.0, 0.0), abs=1e-12)
    assert b2.centre == pytest.approx((1.0, -1.0, 1.0), abs=1e-12)


def test_leg_names() -> None:
    doc = {
        "name": "named legs",
        "end_effector": "top",
        "legs": [
            {"name": "N", "repeat": {"count": 2}, "joints": [{"type": "R"}, {"type": "S"}]},
            {"joints": [{"type": "P"}]},
            {"name": "M", "joints": [{"type": "R"}, {"type": "R"}]},
        ],
    }
    design = parse_design(doc)
    assert [(j.id, j.links) for j in design.joints] == [
        ("N1.J1", ("base", "N1.L1")),
        ("N1.J2", ("N1.L1", "top")),
        ("N2.J1", ("base", "N2.L1")),
        ("N2.J2", ("N2.L1", "top")),
        ("C.J1", ("base", "top")),
        ("M.J1", ("base", "M.L1")),
        ("M.J2", ("M.L1", "top")),
    ]
    assert not design.has_geometry


def test_legs_form_default_end_effector() -> None:
    doc = planar_3rrr()
    del doc["end_effector"], doc["base"]
    design = parse_design(doc)
    assert (design.base, design.end_effector) == ("base", "ee")
    assert design.joint("C.J3").links == ("C.L2", "ee")


def test_notation_with_actuated_base_joints() -> None:
    design = parse_design({"name": "3-RRR", "notation": "3-_R_RR"})
    assert len(design.joints) == 9
    assert [j.id for j in design.joints if j.actuated] == ["A.J1", "B.J1", "C.J1"]
    assert {j.type for j in design.joints} == {JointType.R}
    assert (design.base, design.end_effector) == ("base", "ee")
    assert design.joint("C.J3").links == ("C.L2", "ee")
    assert not design.has_geometry


def test_notation_gough_stewart() -> None:
    design = parse_design({"name": "Gough-Stewart", "notation": "6-U_P_S"})
    assert len(design.joints) == 18
    assert [j.id for j in design.joints if j.actuated] == [f"{leg}.J2" for leg in "ABCDEF"]
    assert [j.type.value for j in design.joints[:3]] == ["U", "P", "S"]
    assert design.joint("F.J1").links == ("base", "F.L1")
    assert design.joint("F.J3").links == ("F.L2", "ee")
    assert len(design.links) == 2 + 6 * 2


def test_notation_single_chain() -> None:
    design = parse_design({"name": "6R arm", "notation": "RRRRRR"})
    assert [j.id for j in design.joints] == ["J1", "J2", "J3", "J4", "J5", "J6"]
    assert not any(j.actuated for j in design.joints)
    assert design.joints[0].links[0] == "base"
    assert design.joints[-1].links[1] == "ee"
    for before, after in zip(design.joints, design.joints[1:], strict=False):
        assert before.links[1] == after.links[0]
    assert [link.id for link in design.links] == ["base", "L1", "L2", "L3", "L4", "L5", "ee"]
    assert design.joint("J3").links == ("L2", "L3")


def test_notation_with_two_kinds_of_legs() -> None:
    design = parse_design({"name": "2-RRR+RPR", "notation": "2-RRR+_R_PR"})
    assert [j.id for j in design.joints] == [f"{leg}.J{k}" for leg in "ABC" for k in (1, 2, 3)]
    assert [j.type.value for j in design.joints[6:]] == ["R", "P", "R"]
    assert [j.id for j in design.joints if j.actuated] == ["C.J1"]


def test_notation_equals_the_legs_form_without_geometry() -> None:
    from_notation = parse_design({"name": "x", "notation": "3-_R_RR"})
    leg = [{"type": "R", "actuated": True}, {"type": "R"}, {"type": "R"}]
    from_legs = parse_design({"name": "x", "legs": [{"repeat": {"count": 3}, "joints": leg}]})
    assert canonical_json(from_notation) == canonical_json(from_legs)


def test_has_geometry() -> None:
    assert parse_design(four_bar()).has_geometry
    assert parse_design(planar_3rrr()).has_geometry
    assert parse_design(mixed_chain()).has_geometry
    assert not parse_design({"name": "x", "notation": "RRR"}).has_geometry
    assert not parse_design(_joints_form(3)).has_geometry


# --------------------------------------------------------------------------- canonical JSON

FOUR_BAR_YAML = """
name: Planar four-bar
references: [Hartenberg & Denavit 1964]
base: L0
end_effector: L2
links: [L0, L1, L2, L3]
joints:
  - {id: J1, type: R, links: [L0, L1], actuated: true,
     axis: {direction: [0, 0, 1], point: [0, 0, 0]}}
  - {id: J2, type: R, links: [L1, L2], axis: {direction: [0, 0, 1], point: [2, 0, 0]}}
  - {id: J3, type: R, links: [L2, L3], axis: {direction: [0, 0, 1], point: [3, 1, 0]}}
  - {id: J4, type: R, links: [L3, L0], axis: {direction: [0, 0, 1], point: [4, 0, 0]}}
"""

FOUR_BAR_JSON = """
{"joints": [
  {"axis": {"point": [0.0, 0.0, 0.0], "direction": [0.0, 0.0, 1.0]}, "actuated": true,
   "links": ["L0", "L1"], "type": "R", "id": "J1"},
  {"type": "R", "id": "J2", "links": ["L1", "L2"],
   "axis": {"point": [2.0, 0.0, 0.0], "direction": [0.0, 0.0, 1.0]}},
  {"links": ["L2", "L3"], "id": "J3", "type": "R", "actuated": false,
   "axis": {"direction": [0.0, 0.0, 1.0], "point": [3.0, 1.0, 0.0]}},
  {"id": "J4", "axis": {"direction": [0.0, 0.0, 1.0], "point": [4.0, 0.0, 0.0]},
   "links": ["L3", "L0"], "type": "R"}],
 "links": [{"id": "L0"}, "L1", {"id": "L2"}, "L3"],
 "end_effector": "L2", "base": "L0", "format": "manipcat/1",
 "references": ["Hartenberg & Denavit 1964"], "name": "Planar four-bar"}
"""


def test_yaml_with_ints_and_json_with_floats_give_the_same_bytes() -> None:
    from_yaml = parse_design(yaml.safe_load(FOUR_BAR_YAML))
    from_json = parse_design(json.loads(FOUR_BAR_JSON))
    text = canonical_json(from_yaml)
    assert text == canonical_json(from_json)
    assert content_hash(from_yaml) == content_hash(from_json)
    assert content_hash(from_yaml) == hashlib.sha256(text.encode("utf-8")).hexdigest()
    # sorted keys, no white space, numbers as floats
    assert text.startswith('{"base":"L0","constraints":[],"end_effector":"L2","format":')
    assert " " not in text.replace("Hartenberg & Denavit 1964", "").replace("Planar four-bar", "")
    assert '"point":[3.0,1.0,0.0]' in text
    assert json.loads(text)["joints"][1] == {
        "actuated": False,
        "axis": {"direction": [0.0, 0.0, 1.0], "point": [2.0, 0.0, 0.0]},
        "id": "J2",
        "links": ["L1", "L2"],
        "type": "R",
    }


def test_a_changed_coordinate_changes_the_hash() -> None:
    original = four_bar()
    moved = copy.deepcopy(original)
    moved["joints"][2]["axis"]["point"][1] = 0.4000001
    assert content_hash(parse_design(original)) != content_hash(parse_design(moved))
    renamed = copy.deepcopy(original)
    renamed["name"] = "Another four-bar"
    assert content_hash(parse_design(original)) != content_hash(parse_design(renamed))


def test_negative_zero_gives_the_same_bytes() -> None:
    positive = four_bar()
    negative = four_bar()
    negative["joints"][0]["axis"] = {"direction": [-0.0, 0.0, 1.0], "point": [-0.0, -0.0, -0.0]}
    negative["joints"][3]["axis"]["point"] = [1.0, -0.0, 0.0]
    text = canonical_json(parse_design(negative))
    assert text == canonical_json(parse_design(positive))
    assert "-0.0" not in text


def test_canonical_json_is_written_once_per_design() -> None:
    design = parse_design(four_bar())
    text = canonical_json(design)
    assert text == json.dumps(
        design.model_dump(mode="json", exclude_none=True),
        sort_keys=True,
        separators=(",", ":"),
        ensure_ascii=False,
        allow_nan=False,
    )
    assert canonical_json(design) is text  # kept with the (immutable) design
    assert content_hash(design) == hashlib.sha256(text.encode("utf-8")).hexdigest()
    again = parse_design(four_bar())
    assert canonical_json(again) == text
    assert again.derived is not design.derived


def test_legs_form_and_explicit_form_give_the_same_bytes() -> None:
    legs = {
        "name": "two RS legs",
        "end_effector": "platform",
        "legs": [
            {
                "name": "L",
                "joints": [
                    {
                        "type": "R",
                        "actuated": True,
                        "axis": {"direction": [0, 0, 1], "point": [1, 0, 0]},
                    },
                    {"type": "S", "centre": [1, 0, 1]},
                ],
            },
            {
                "joints": [
                    {
                        "type": "R",
                        "actuated": True,
                        "axis": {"direction": [0, 0, 1], "point": [-1, 0, 0]},
                    },
                    {"type": "S", "centre": [-1, 0, 1]},
                ],
            },
        ],
    }
    explicit = {
        "name": "two RS legs",
        "base": "base",
        "end_effector": "platform",
        "links": ["base", "L.L1", "platform", "B.L1"],
        "joints": [
            {
                "id": "L.J1",
                "type": "R",
                "actuated": True,
                "links": ["base", "L.L1"],
                "axis": {"direction": [0, 0, 1], "point": [1, 0, 0]},
            },
            {"id": "L.J2", "type": "S", "links": ["L.L1", "platform"], "centre": [1, 0, 1]},
            {
                "id": "B.J1",
                "type": "R",
                "actuated": True,
                "links": ["base", "B.L1"],
                "axis": {"direction": [0, 0, 1], "point": [-1, 0, 0]},
            },
            {"id": "B.J2", "type": "S", "links": ["B.L1", "platform"], "centre": [-1, 0, 1]},
        ],
    }
    assert canonical_json(parse_design(legs)) == canonical_json(parse_design(explicit))
    assert content_hash(parse_design(legs)) == content_hash(parse_design(explicit))


def test_repeated_legs_and_explicit_form_give_the_same_bytes() -> None:
    legs = {
        "name": "3-RPS",
        "legs": [{"repeat": {"count": 3}, "joints": [{"type": "R"}, {"type": "P"}, {"type": "S"}]}],
    }
    joints = []
    for leg in "ABC":
        chain = ["base", f"{leg}.L1", f"{leg}.L2", "ee"]
        joints += [
            {"id": f"{leg}.J{k + 1}", "type": t, "links": [chain[k], chain[k + 1]]}
            for k, t in enumerate("RPS")
        ]
    explicit = {"name": "3-RPS", "end_effector": "ee", "joints": joints}
    assert canonical_json(parse_design(legs)) == canonical_json(parse_design(explicit))


# --------------------------------------------------------------------------- property

_component = st.floats(min_value=-10.0, max_value=10.0, allow_nan=False, allow_infinity=False)
_vector = st.tuples(_component, _component, _component)
_direction = _vector.filter(lambda v: math.sqrt(v[0] ** 2 + v[1] ** 2 + v[2] ** 2) > 1e-3)


@st.composite
def serial_chains(draw: st.DrawFn) -> dict[str, Any]:
    n = draw(st.integers(min_value=1, max_value=8))
    links = ["base", *(f"L{i}" for i in range(1, n)), "tool"]
    joints = []
    for i in range(n):
        joint_type = draw(st.sampled_from(["R", "P"]))
        axis: dict[str, Any] = {"direction": list(draw(_direction))}
        if joint_type == "R":
            axis["point"] = list(draw(_vector))
        joints.append(
            {
                "id": f"J{i + 1}",
                "type": joint_type,
                "links": [links[i], links[i + 1]],
                "actuated": draw(st.booleans()),
                "axis": axis,
            }
        )
    return {"name": "random chain", "end_effector": "tool", "joints": joints}


@settings(max_examples=60, deadline=None)
@given(serial_chains())
def test_random_serial_chains_parse_and_round_trip(doc: dict[str, Any]) -> None:
    design = parse_design(doc)
    assert [j.id for j in design.joints] == [j["id"] for j in doc["joints"]]
    assert design.has_geometry
    assert len(design.links) == len(doc["joints"]) + 1
    for written, parsed in zip(doc["joints"], design.joints, strict=True):
        assert parsed.type.value == written["type"]
        assert parsed.axis is not None
        assert list(parsed.axis.direction) == [float(c) for c in written["axis"]["direction"]]
    text = canonical_json(design)
    again = parse_design(json.loads(text))
    assert canonical_json(again) == text
    assert content_hash(again) == content_hash(design)


def test_a_constraint_names_the_relations_of_the_one_vocabulary():
    import typing

    from catalog.geometry import Relation
    from catalog.model import PAIR_RELATIONS, SET_RELATIONS, RelationName

    assert set(PAIR_RELATIONS) == {r.value for r in Relation}
    assert set(typing.get_args(RelationName)) == {*PAIR_RELATIONS, *SET_RELATIONS, "metric"}
