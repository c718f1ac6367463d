"""Tests of catalog.synthesis.requirement: the requirement document of a synthesis, its
checks, and how far the seed designs are from the example requirements."""

from __future__ import annotations

import json
import math
from functools import cache
from pathlib import Path
from typing import Any

import pytest
import yaml

from catalog.analysis import analyze
from catalog.errors import DesignError, InputFormatError, LimitExceededError, ManipcatError
from catalog.io.documents import load_design, read_designs
from catalog.kinematics.motion import MobilityOptions
from catalog.limits import DEFAULT_LIMITS, Limits
from catalog.model import Design
from catalog.synthesis import (
    Requirement,
    RequirementError,
    describes,
    design_size,
    differences,
    distance,
    load_requirement,
    meets,
    read_requirement,
)
from catalog.synthesis.requirement import (
    ACTUATION_STEP,
    DOF_WEIGHT,
    DOM_WEIGHT,
    LEG_JOINT_WEIGHT,
    LOCKED_STEP,
    NO_GEOMETRY_DISTANCE,
    PARASITIC_STEP,
    QUALIFIER_STEP,
    TRANSLATION_WEIGHT,
)

ROOT = Path(__file__).resolve().parents[1]
SEEDS = ROOT / "seeds"
EXAMPLES = ROOT / "examples" / "requirements"
FAST = MobilityOptions(finite=False)


@cache
def seed(stem: str) -> Design:
    return next(read_designs(SEEDS / f"{stem}.yaml"))


@cache
def analysis(stem: str, finite: bool = False) -> dict[str, Any]:
    return analyze(seed(stem), MobilityOptions(finite=finite))


@cache
def example(stem: str) -> Requirement:
    return read_requirement(EXAMPLES / f"{stem}.yaml")


def variant(stem: str, **changes: Any) -> Requirement:
    """An example requirement with some fields changed (validated again)."""
    data = yaml.safe_load((EXAMPLES / f"{stem}.yaml").read_text(encoding="utf-8"))
    data.update(changes)
    return load_requirement(data, f"{stem} (variant)")


def fields(req: Requirement, stem: str) -> set[str]:
    return {d.field for d in differences(req, analysis(stem))}


def problem_fields(data: dict[str, Any], limits: Limits = DEFAULT_LIMITS) -> list[str]:
    """The fields the problems of an invalid requirement name, in order."""
    with pytest.raises(RequirementError) as info:
        load_requirement(data, "req.yaml", limits=limits)
    return [p.field for p in info.value.problems]


BASE: dict[str, Any] = {
    "format": "manipcat-requirement/1",
    "dof": 3,
    "dom": 3,
    "motion": "3T0R",
    "architecture": "parallel",
}

# --------------------------------------------------------------------------- documents


@pytest.mark.parametrize("path", sorted(EXAMPLES.glob("*.yaml")), ids=lambda p: p.stem)
def test_each_example_loads(path: Path):
    req = read_requirement(path)
    assert req.format == "manipcat-requirement/1"
    assert req.dom == req.translations + req.rotations
    assert req.architecture == "parallel"


def test_the_examples_say_what_their_names_say():
    translational = example("3t0r_translational")
    assert (translational.motion, translational.qualifier) == ("3T0R", "translational")
    assert (translational.legs, translational.identical_legs) == (3, True)
    assert translational.leg_joints == (4, 5)
    assert translational.joint_types == ("R", "P")
    assert (translational.actuators, translational.actuator_placement) == (3, "base")
    schoenflies = example("3t1r_schoenflies")
    assert (schoenflies.motion, schoenflies.qualifier, schoenflies.legs) == (
        "3T1R",
        "Schoenflies",
        4,
    )
    assert schoenflies.size is not None
    assert schoenflies.size.max == 1.5
    spherical = example("0t3r_spherical")
    assert (spherical.motion, spherical.qualifier, spherical.joint_types) == (
        "0T3R",
        "spherical",
        ("R",),
    )


def test_the_contract_form_of_design_section_10_loads():
    # the fields DESIGN.md section 10 names, and only those
    req = load_requirement(
        {
            "format": "manipcat-requirement/1",
            "dof": 4,
            "dom": 4,
            "motion": "3T1R",
            "qualifier": "Schoenflies",
            "architecture": "parallel",
            "legs": 4,
            "identical_legs": True,
            "leg_joints": [4, 6],
            "joint_types": ["R", "P", "U", "S"],
            "actuators": 4,
            "size": {"min": 0.2, "max": 2.0},
        }
    )
    assert req.leg_joints == (4, 6)
    assert req.size is not None
    assert (req.size.min, req.size.max) == (0.2, 2.0)
    assert req.name is None
    assert req.parasitic_motion_allowed is False
    assert req.actuator_placement == "anywhere"


def test_defaults_leave_fields_free():
    req = load_requirement({**BASE, "architecture": "serial"})
    assert req.leg_count == 1
    assert req.joint_types == ("R", "P", "U", "S", "C")
    assert (req.qualifier, req.legs, req.leg_joints, req.actuators, req.size) == (None,) * 5
    assert load_requirement(BASE).leg_count is None  # parallel: any number of legs


def test_size_bounds_may_be_a_pair():
    req = load_requirement({**BASE, "size": [None, 0.8]})
    assert req.size is not None
    assert (req.size.min, req.size.max) == (None, 0.8)


def test_joint_types_are_read_as_the_design_letters_are():
    assert load_requirement({**BASE, "joint_types": ["r", "p"]}).joint_types == ("R", "P")


def test_a_json_requirement_reads_through_the_safe_loader(tmp_path: Path):
    path = tmp_path / "req.json"
    path.write_text(json.dumps({**BASE, "qualifier": "translational"}), encoding="utf-8")
    assert read_requirement(path).qualifier == "translational"
    path.write_text('{"dof": 3, "dof": 4}', encoding="utf-8")
    with pytest.raises(InputFormatError, match="twice"):
        read_requirement(path)


def test_a_requirement_file_holds_one_document(tmp_path: Path):
    path = tmp_path / "two.yaml"
    path.write_text(yaml.safe_dump(BASE) + "---\n" + yaml.safe_dump(BASE), encoding="utf-8")
    with pytest.raises(InputFormatError, match="one document"):
        read_requirement(path)
    with pytest.raises(InputFormatError, match="not a folder"):
        read_requirement(tmp_path)


def test_errors_belong_to_the_family_and_name_the_source():
    with pytest.raises(RequirementError) as info:
        load_requirement({**BASE, "motion": "3T4R"}, "req.yaml")
    error = info.value
    assert isinstance(error, DesignError)
    assert isinstance(error, ManipcatError)
    assert error.kind == "invalid-requirement"
    assert str(error).startswith("req.yaml: invalid requirement: motion: ")
    assert error.as_dict()["problems"][0]["field"] == "motion"


@pytest.mark.parametrize(
    ("change", "field"),
    [
        ({"motion": "3T4R"}, "motion"),
        ({"motion": "3t0r"}, "motion"),
        ({"dom": 2}, "dom"),
        ({"leg_joints": [5, 4]}, "leg_joints"),
        ({"leg_joints": [0, 4]}, "leg_joints[0]"),
        ({"leg_joints": [4, 4, 4]}, "leg_joints"),
        ({"leg_joints": [2, 300]}, "leg_joints[1]"),
        ({"legs": 3, "leg_joints": [90, 90]}, "leg_joints[0]"),
        ({"leg_joints": [1, 2]}, "leg_joints[1]"),  # a leg of 2 freedoms gives no DOM 3
        ({"joint_types": ["R", "H"]}, "joint_types[1]"),
        ({"joint_types": ["R", "R"]}, "joint_types"),
        ({"joint_types": []}, "joint_types"),
        ({"qualifier": "cylindrical"}, "qualifier"),
        ({"qualifier": "parasitic"}, "qualifier"),
        ({"qualifier": "spherical"}, "qualifier"),  # spherical motions do not translate
        ({"legz": 3}, "legz"),
        ({"format": "manipcat/1"}, "format"),
        ({"dof": 2}, "dof"),
        ({"dof": "3"}, "dof"),
        ({"identical_legs": "yes"}, "identical_legs"),
        ({"legs": 1}, "legs"),
        ({"actuators": 2}, "actuators"),
        ({"actuators": True}, "actuators"),
        ({"actuator_placement": "platform"}, "actuator_placement"),
        # three joints at the base: at most nine actuated axes (three S joints)
        ({"legs": 3, "actuators": 10, "actuator_placement": "base"}, "actuator_placement"),
        (
            {"legs": 3, "actuators": 4, "joint_types": ["P"], "actuator_placement": "base"},
            "actuator_placement",
        ),
        ({"size": {"min": 0.5, "max": 0.1}}, "size"),
        ({"size": {}}, "size"),
        ({"size": {"max": -1.0}}, "size.max"),
        ({"size": {"max": math.nan}}, "size.max"),
        ({"size": {"max": 1e12}}, "size.max"),
    ],
)
def test_errors_name_the_field(change: dict[str, Any], field: str):
    assert field in problem_fields({**BASE, **change})


@pytest.mark.parametrize(
    ("motion", "qualifier", "fits"),
    [
        ("3T0R", "translational", True),
        ("1T0R", "translational", True),
        ("3T1R", "translational", False),
        ("0T3R", "spherical", True),
        ("0T2R", "spherical", True),
        ("1T2R", "spherical", False),
        ("3T1R", "Schoenflies", True),
        ("2T1R", "Schoenflies", True),  # the cylindrical RPP arm of the seeds
        ("3T2R", "Schoenflies", False),
        ("2T1R", "planar", True),
        ("1T1R", "planar", True),  # the planar 2R arm of the seeds
        ("3T1R", "planar", False),
    ],
)
def test_a_qualifier_must_fit_the_motion(motion: str, qualifier: str, fits: bool):
    t, r = int(motion[0]), int(motion[2])
    data = {**BASE, "dof": t + r, "dom": t + r, "motion": motion, "qualifier": qualifier}
    if fits:
        assert load_requirement(data).qualifier == qualifier
    else:
        assert problem_fields(data) == ["qualifier"]


def test_the_qualifiers_fit_the_seeds_the_core_names_so():
    # every qualified motion of the seeds makes a valid requirement
    for stem in ("cylindrical_rpp_arm", "planar_2r_arm", "scara_rrpr", "spherical_wrist"):
        found = analysis(stem)
        load_requirement(
            {
                "dof": found["dof"],
                "dom": found["dom"],
                "motion": found["motion"],
                "qualifier": found["motion_qualifier"]["type"],
                "architecture": "serial",
            }
        )


def test_a_serial_requirement_is_one_leg_of_its_dof():
    serial = {**BASE, "architecture": "serial"}
    assert problem_fields({**serial, "legs": 3}) == ["legs"]
    # a serial chain's DOF is its joints' freedoms
    assert problem_fields({**serial, "leg_joints": [4, 6]}) == ["leg_joints"]
    # one joint at the base holds at most three actuators (an S)
    assert problem_fields(
        {**serial, "dof": 4, "dom": 4, "motion": "3T1R", "actuator_placement": "base"}
    ) == ["actuator_placement"]


def test_a_turning_motion_needs_a_turning_joint():
    assert problem_fields({**BASE, "motion": "0T3R", "joint_types": ["P"]}) == ["joint_types"]
    assert load_requirement({**BASE, "joint_types": ["P"]}).joint_types == ("P",)


def test_every_problem_is_reported_at_once():
    found = problem_fields({**BASE, "motion": "3T4R", "legz": 1, "joint_types": ["X"]})
    assert sorted(found) == ["joint_types[0]", "legz", "motion"]
    found = problem_fields({**BASE, "dom": 4, "leg_joints": [6, 5], "actuators": 1})
    assert sorted(found) == ["actuators", "dof", "dom", "leg_joints"]


def test_a_requirement_is_checked_within_the_limits():
    with pytest.raises(LimitExceededError):
        load_requirement({**BASE, "description": "x" * 200}, limits=Limits(max_document_bytes=100))
    small = Limits(max_joints=8)
    assert "leg_joints[1]" in problem_fields({**BASE, "leg_joints": [3, 9]}, small)
    with pytest.raises(RequirementError, match=r"^invalid requirement: a requirement is a mapping"):
        load_requirement([BASE])


# --------------------------------------------------------------------------- seeds


def test_the_translational_seeds_meet_the_3t0r_requirement():
    req = example("3t0r_translational")
    # the 3-PRRR of Fig. 3b and the Tripteron: legs _P_RRR, four joints, actuated at the base
    assert meets(req, analysis("fig3b_3prrr_translational"))
    assert meets(req, analysis("tripteron"))
    assert distance(req, analysis("fig3b_3prrr_translational")) == 0.0
    # and with the finite check on
    assert meets(req, analysis("fig3b_3prrr_translational", finite=True))


def test_the_tsai_3upu_meets_3t0r_once_actuators_may_be_anywhere():
    # its actuated joints are the P joints in the middle of its U_P_U legs (5 R/P axes)
    req = example("3t0r_translational")
    assert fields(req, "tsai_3upu") == {"actuator_placement"}
    assert [p.field for p in describes(req, seed("tsai_3upu"))] == ["actuator_placement"]
    anywhere = variant("3t0r_translational", actuator_placement="anywhere")
    assert meets(anywhere, analysis("tsai_3upu"))
    assert describes(anywhere, seed("tsai_3upu")) == []


def test_the_delta_meets_3t0r_once_its_legs_of_seven_joints_are_admitted():
    # each leg is R, R, a 4R parallelogram and R: seven joints, two more than five
    req = example("3t0r_translational")
    (only,) = differences(req, analysis("delta_clavel"))
    assert only.field == "leg_joints"
    assert only.weight == 3 * 2 * LEG_JOINT_WEIGHT
    admitted = variant("3t0r_translational", leg_joints=[4, 7])
    assert meets(admitted, analysis("delta_clavel"))
    assert meets(admitted, analysis("linear_delta"))
    assert distance(admitted, analysis("delta_clavel")) == 0.0


def test_the_spherical_seeds_meet_0t3r():
    req = example("0t3r_spherical")
    for stem in ("agile_eye", "fig5_spherical_3rrr"):
        assert meets(req, analysis(stem))
        assert describes(req, seed(stem)) == []
    # the serial spherical wrist has the motion but not the architecture
    assert fields(req, "spherical_wrist") == {"architecture", "legs", "actuator_placement"}
    # the planar 3-RRR has the composition but not the motion
    assert describes(req, seed("fig4_planar_3rrr")) == []
    assert {"motion", "qualifier"} <= fields(req, "fig4_planar_3rrr")


def test_the_scara_does_not_meet_a_parallel_requirement():
    parallel = example("3t1r_schoenflies")
    assert not meets(parallel, analysis("scara_rrpr"))
    # its motion is right (DOF 4, 3T1R Schoenflies); its composition is not
    assert fields(parallel, "scara_rrpr") == {"architecture", "legs", "actuator_placement"}
    serial = load_requirement(
        {
            "dof": 4,
            "dom": 4,
            "motion": "3T1R",
            "qualifier": "Schoenflies",
            "architecture": "serial",
            "leg_joints": [4, 4],
            "joint_types": ["R", "P"],
            "actuators": 4,
        }
    )
    assert meets(serial, analysis("scara_rrpr"))


def test_no_seed_meets_the_schoenflies_example():
    for path in sorted(SEEDS.glob("*.yaml")):
        assert not meets(example("3t1r_schoenflies"), analysis(path.stem)), path.stem


@pytest.mark.parametrize("stem", [p.stem for p in sorted(SEEDS.glob("*.yaml"))])
def test_distance_is_zero_exactly_when_a_seed_meets(stem: str):
    found = analysis(stem)
    for path in sorted(EXAMPLES.glob("*.yaml")):
        req = example(path.stem)
        d = distance(req, found)
        assert math.isfinite(d)
        assert d >= 0.0
        assert (d == 0.0) == meets(req, found)
        assert all(diff.weight > 0 for diff in differences(req, found))
        # the composition checks before the analysis agree with those after it
        before = {(p.field, p.message) for p in describes(req, seed(stem)) if p.field != "size"}
        after = {(x.field, x.message) for x in differences(req, found)}
        assert before <= after
        if meets(req, found):
            assert describes(req, seed(stem)) == []


def test_a_stored_analysis_gives_the_same_distance():
    found = analysis("delta_clavel")
    stored = json.loads(json.dumps(found))
    req = example("3t0r_translational")
    assert distance(req, stored) == distance(req, found)


# --------------------------------------------------------------------------- the distance


def test_the_generic_3prrr_is_farther_from_3t0r_than_the_translational_one():
    req = example("3t0r_translational")
    generic = analysis("fig3c_3prrr_generic")
    assert (generic["dof"], generic["dom"], generic["motion"]) == (0, 0, "0T0R")  # a structure
    far = distance(req, generic)
    assert far > distance(req, analysis("fig3b_3prrr_translational")) == 0.0
    # three DOF, three DOM and three translations away, no qualifier, nothing to
    # hold, and every joint of the structure locked
    assert far == (
        3 * DOF_WEIGHT
        + 3 * DOM_WEIGHT
        + 3 * TRANSLATION_WEIGHT
        + QUALIFIER_STEP
        + ACTUATION_STEP
        + LOCKED_STEP
    )
    # the zero-mobility 3-PRRR (DOF 3, DOM 0: idle motions only) lies between them
    between = distance(req, analysis("fig3a_3prrr_zero_mobility"))
    assert 0.0 < between < far


def test_a_design_off_by_one_dof_is_closer_than_one_off_by_three():
    # a serial planar 3R requirement: the 2R arm is one DOF short, the PUMA three over
    req = load_requirement(
        {
            "dof": 3,
            "dom": 3,
            "motion": "2T1R",
            "qualifier": "planar",
            "architecture": "serial",
            "joint_types": ["R"],
        }
    )
    assert meets(req, analysis("planar_3r_arm"))
    one = distance(req, analysis("planar_2r_arm"))
    three = distance(req, analysis("puma560"))
    assert 0.0 < one < three
    assert one == DOF_WEIGHT + DOM_WEIGHT + TRANSLATION_WEIGHT  # 1T1R planar, one short


def test_distance_grows_with_the_dof_away():
    # the same design against requirements further and further from its DOF 3
    design = analysis("fig3b_3prrr_translational")
    found = [
        distance(load_requirement({**BASE, "dof": dof, "dom": 3}), design) for dof in (3, 4, 5, 6)
    ]
    assert found == sorted(found)
    assert len(set(found)) == 4
    assert found[0] == 0.0


def test_parasitic_motion_counts_unless_allowed():
    # Lee & Shah's 3-RPS: 1T2R whose motion drifts (parasitic)
    req = {**BASE, "motion": "1T2R", "legs": 3, "identical_legs": True}
    strict = load_requirement(req)
    (only,) = differences(strict, analysis("lee_shah_3rps", finite=True))
    assert (only.field, only.weight) == ("parasitic_motion_allowed", PARASITIC_STEP)
    assert meets(
        load_requirement({**req, "parasitic_motion_allowed": True}),
        analysis("lee_shah_3rps", finite=True),
    )


def test_idle_motion_counts_unless_allowed():
    # the RSSR four-bar: DOF 2, DOM 1 (the coupler spins about the line of its S joints)
    req = {"dof": 1, "dom": 1, "motion": "0T1R", "architecture": "parallel", "legs": 2}
    strict = differences(load_requirement(req), analysis("rssr_four_bar"))
    assert sorted((d.field, d.weight) for d in strict) == [
        ("dof", DOF_WEIGHT),
        ("parasitic_motion_allowed", PARASITIC_STEP),
    ]
    allowed = load_requirement({**req, "parasitic_motion_allowed": True})
    assert meets(allowed, analysis("rssr_four_bar"))
    # allowing it does not excuse too little motion
    assert not meets(allowed, analysis("fig2d_spatial_4r_locked"))


def test_an_actuation_that_does_not_hold_the_end_effector_counts():
    # the Sarrus linkage: 1T0R, no actuator
    req = load_requirement(
        {
            "dof": 1,
            "dom": 1,
            "motion": "1T0R",
            "qualifier": "translational",
            "architecture": "parallel",
            "legs": 2,
        }
    )
    found = analysis("sarrus_linkage")
    assert found["actuation"]["holds_end_effector"] is None
    assert [(d.field, d.weight) for d in differences(req, found)] == [("actuators", ACTUATION_STEP)]


def test_joint_types_group_r_and_p_axes():
    gough = analysis("gough_stewart_6ups")  # 6-UPS
    base = {"dof": 6, "dom": 6, "motion": "3T3R", "architecture": "parallel"}
    # U and S are R axes grouped: R and P allow them; U, P and S name them
    for types in (["R", "P"], ["U", "P", "S"]):
        assert meets(load_requirement({**base, "joint_types": types}), gough)
    # without P the prismatic joints are refused; without R or S the spherical ones
    assert fields(load_requirement({**base, "joint_types": ["R"]}), "gough_stewart_6ups") == {
        "joint_types"
    }
    (refused,) = differences(load_requirement({**base, "joint_types": ["U", "P"]}), gough)
    assert refused.field == "joint_types"
    assert "S joints" in refused.message


def test_a_design_without_geometry_is_far_but_finite():
    design = load_design({"name": "3-PRRR by notation", "notation": "3-_P_RRR"})
    found = analyze(design, FAST)
    assert found["dof"] is None
    req = example("3t0r_translational")
    # its composition fits: only the missing analysis counts
    assert describes(req, design) == []
    assert distance(req, found) == NO_GEOMETRY_DISTANCE
    assert not meets(req, found)
    # a composition that does not fit adds to it
    other = analyze(load_design({"name": "3-RRR", "notation": "3-_R_RR"}), FAST)
    assert NO_GEOMETRY_DISTANCE < distance(req, other) < math.inf


def test_the_distance_separates_every_seed_from_the_3t0r_example():
    # the translational parallel seeds are the nearest; the serial arms are farther
    req = variant("3t0r_translational", leg_joints=[4, 7], actuator_placement="anywhere")
    met = {p.stem for p in SEEDS.glob("*.yaml") if meets(req, analysis(p.stem))}
    assert met == {
        "delta_clavel",
        "fig3b_3prrr_translational",
        "linear_delta",
        "tripteron",
        "tsai_3upu",
    }
    assert distance(req, analysis("cartesian_gantry_ppp")) < distance(req, analysis("ur5"))


# --------------------------------------------------------------------------- size


def test_the_size_is_the_largest_distance_between_located_points():
    # Tsai 3-UPU: base joints on a circle of radius 0.4 m (the platform's are nearer),
    # so the largest distance is a chord of that circle: 0.4 * sqrt(3)
    tsai = seed("tsai_3upu")
    assert design_size(tsai) == pytest.approx(0.4 * math.sqrt(3.0), rel=1e-12)
    anywhere = {"legs": 3, "actuator_placement": "anywhere"}
    fits = variant("3t0r_translational", **anywhere, size={"min": 0.5, "max": 0.7})
    assert describes(fits, tsai) == []
    small = variant("3t0r_translational", **anywhere, size={"max": 0.6})
    assert [p.field for p in describes(small, tsai)] == ["size.max"]
    large = variant("3t0r_translational", **anywhere, size={"min": 0.8})
    assert [p.field for p in describes(large, tsai)] == ["size.min"]


def test_the_size_of_a_design_without_geometry_cannot_be_checked():
    design = load_design({"name": "3-PRRR by notation", "notation": "3-_P_RRR"})
    req = variant("3t0r_translational", size={"max": 1.0})
    assert [p.field for p in describes(req, design)] == ["size"]


def test_the_zero_mobility_3prrr_misses_by_its_idle_motions():
    # Fig. 3a: DOF 3 all internal (DOM 0), so the platform stays put
    req = example("3t0r_translational")
    found = sorted(
        (d.field, d.weight) for d in differences(req, analysis("fig3a_3prrr_zero_mobility"))
    )
    assert found == [
        ("dom", 3 * DOM_WEIGHT),
        ("motion", 3 * TRANSLATION_WEIGHT),
        ("parasitic_motion_allowed", PARASITIC_STEP),
        ("qualifier", QUALIFIER_STEP),
    ]
    # the serial Cartesian gantry has the motion, not the composition
    assert fields(req, "cartesian_gantry_ppp") == {
        "architecture",
        "legs",
        "leg_joints",
        "actuator_placement",
    }
