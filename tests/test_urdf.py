"""URDF in and out (catalog.io.urdf): real robots, loop files, round trips, errors,
the CLI and the REST API.

The robots are the plain URDF files of two packages of the dev extra, found
through their installed metadata (never downloaded, never a fixed path):
``rtb-data`` (MIT; ABB IRB140, KUKA KR16 / KR120 / KR210 / LBR iiwa 14 R820,
Puma 560, Lynxmotion AL5D; its ``.xacro`` sources are not read) and
``example-robot-data`` (BSD-3; UR3 / UR5 / UR10, Panda, Kinova, xArm7, Z1,
SO-100 / SO-101, Talos's left arm).

The seeds are the literature's idealised models at generic configurations, so
the URDFs are read at a generic configuration too (the URDF's zero is a
singular pose for several of them: a stretched arm has extra parallel axes).
Two URDFs differ from their seeds by what their files say: rtb-data's Puma 560
moves the forearm offset a3 = 20.3 mm from between axes 3 and 4 to between axes
2 and 3 (which it puts hypot(0.4318, 0.0203) m apart), and the ROS-Industrial
iiwa offsets axes 2 and 4 by 0.436 mm, so its shoulder and elbow axes do not
meet; with those offsets removed the iiwa's topology is the seed's.
"""

from __future__ import annotations

import importlib.metadata
import json
import math
import time
from collections.abc import Iterator
from functools import cache
from pathlib import Path
from typing import Any

import httpx
import pytest
import yaml
from databases import DatabaseFactory, new_database, postgres_admin
from servers import serving
from typer.testing import CliRunner, Result

from catalog import geometry
from catalog.analysis import analyze
from catalog.cli import app
from catalog.errors import InputFormatError
from catalog.io.bulk import iter_paths, position_of
from catalog.io.documents import load_design, read_designs
from catalog.io.urdf import (
    UrdfExportError,
    UrdfOptions,
    design_to_urdf,
    parse_configuration,
    read_loops,
    read_urdf,
    read_urdf_file,
    urdf_document,
)
from catalog.isomorphism import compare, design_forms
from catalog.kinematics.motion import MobilityOptions
from catalog.limits import Limits
from catalog.model import Design
from catalog.settings import Settings
from catalog.topology.constraints import annotate

__all__ = ["new_database", "postgres_admin"]

ROOT = Path(__file__).resolve().parents[1]
SEEDS = ROOT / "seeds"
OPTIONS = MobilityOptions()
GENERIC = UrdfOptions(generic=True)


# --- the packaged robots -----------------------------------------------------------------


@cache
def _package_files(distribution: str) -> dict[str, Path]:
    dist = importlib.metadata.distribution(distribution)  # the dev extra installs it
    return {
        str(f): Path(str(dist.locate_file(f))) for f in dist.files or () if str(f).endswith(".urdf")
    }


def robot_file(distribution: str, tail: str) -> Path:
    """The installed URDF of ``distribution`` whose path ends with ``tail``."""
    found = [p for name, p in _package_files(distribution).items() if name.endswith(tail)]
    assert len(found) == 1, (distribution, tail, found)
    assert found[0].is_file()
    return found[0]


def rtb(tail: str) -> Path:
    return robot_file("rtb-data", tail)


def erd(tail: str) -> Path:
    return robot_file("example-robot-data", tail)


def seed(stem: str) -> Design:
    return next(read_designs(SEEDS / f"{stem}.yaml"))


def design_of(path: Path, options: UrdfOptions = GENERIC, **kw: Any) -> Design:
    return load_design(read_urdf_file(path, options=options, **kw), source=str(path))


def keys(design: Design) -> dict[str, str]:
    return {name: form.key for name, form in design_forms(design).items()}


def axis_distance(design: Design, a: str, b: str) -> float:
    ja, jb = design.joint(a).axis, design.joint(b).axis
    assert ja is not None
    assert jb is not None
    assert ja.point is not None
    assert jb.point is not None
    la, lb = geometry.plucker(ja.direction, ja.point), geometry.plucker(jb.direction, jb.point)
    return geometry.line_distance(la[:3], la[3:], lb[:3], lb[3:])


def relations(design: Design) -> dict[tuple[str, ...], str]:
    return {r.axes: r.relation for r in annotate(design).relations}


# --- the seeds' robots -------------------------------------------------------------------


@pytest.mark.parametrize(
    ("path", "stem", "end_effector"),
    [
        (lambda: erd("ur_description/urdf/ur5_robot.urdf"), "ur5", None),
        (lambda: erd("panda_description/urdf/panda.urdf"), "franka_panda", "panda_hand"),
    ],
    ids=["ur5", "panda"],
)
def test_ur5_and_panda_are_their_seeds_at_a_generic_configuration(
    path: Any, stem: str, end_effector: str | None
) -> None:
    imported = design_of(path(), UrdfOptions(end_effector=end_effector, generic=True))
    reference = seed(stem)
    assert keys(imported) == keys(reference)  # composition and topology, with actuation
    report = analyze(imported, OPTIONS)
    assert reference.expected is not None
    assert (report["dof"], report["dom"], report["idle"]) == (
        reference.expected.dof,
        reference.expected.dom,
        reference.expected.idle,
    )


def test_the_urdf_zero_of_the_ur5_is_a_singular_pose() -> None:
    # the stretched arm: axes 1 and 5 parallel, and 6 with the elbow's three
    zero = design_of(erd("ur_description/urdf/ur5_robot.urdf"), UrdfOptions())
    sets = {(s.relation, s.axes) for s in annotate(zero).sets}
    assert ("parallel", ("shoulder_pan_joint", "wrist_2_joint")) in sets
    assert (
        "parallel",
        ("shoulder_lift_joint", "elbow_joint", "wrist_1_joint", "wrist_3_joint"),
    ) in sets
    assert keys(zero)["topology"] != keys(seed("ur5"))["topology"]
    assert keys(zero)["composition"] == keys(seed("ur5"))["composition"]
    report = analyze(zero, OPTIONS)
    assert report["ee_singular"] is True
    assert report["dom_instantaneous"] == 5


def test_the_puma_of_rtb_data_puts_the_forearm_offset_between_axes_2_and_3() -> None:
    imported = design_of(rtb("unimation_puma560_description/urdf/puma560_robot.urdf"))
    reference = seed("puma560")
    assert keys(imported)["composition"] == keys(reference)["composition"]
    assert keys(imported)["topology"] != keys(reference)["topology"]
    # Corke's DH table: a2 = 0.4318 between axes 2 and 3, a3 = 0.0203 between 3 and 4
    assert axis_distance(reference, "J2", "J3") == pytest.approx(0.4318, abs=1e-9)
    assert axis_distance(reference, "J3", "J4") == pytest.approx(0.0203, abs=1e-9)
    assert relations(reference)[("J3", "J4")] == "perpendicular"
    # the URDF: the offset in joint 3's origin (0.4318, -0.0203, 0.1501), axes 3 and 4 meet
    assert axis_distance(imported, "j2", "j3") == pytest.approx(math.hypot(0.4318, 0.0203))
    assert axis_distance(imported, "j3", "j4") == pytest.approx(0.0, abs=1e-12)
    assert relations(imported)[("j3", "j4")] == "perpendicular-intersecting"
    others = {k: v for k, v in relations(imported).items() if k != ("j3", "j4")}
    seeded = {
        tuple(a.replace("J", "j") for a in k): v
        for k, v in relations(reference).items()
        if k != ("J3", "J4")
    }
    assert others == seeded
    report = analyze(imported, OPTIONS)
    assert (report["dof"], report["dom"], report["motion"]) == (6, 6, "3T3R")


def test_the_iiwa_of_rtb_data_has_its_shoulder_and_elbow_axes_0_436_mm_apart() -> None:
    path = rtb("kuka_lbr_iiwa/urdf/lbr_iiwa_14_r820.urdf")
    imported = design_of(path)
    reference = seed("kuka_lbr_iiwa14")
    assert keys(imported)["composition"] == keys(reference)["composition"]
    assert keys(imported)["topology"] != keys(reference)["topology"]
    assert axis_distance(imported, "joint_a1", "joint_a2") == pytest.approx(0.00043624, rel=1e-6)
    assert axis_distance(imported, "joint_a3", "joint_a4") == pytest.approx(0.00043624, rel=1e-6)
    assert relations(imported)[("joint_a1", "joint_a2")] == "perpendicular"
    report = analyze(imported, OPTIONS)
    assert (report["dof"], report["dom"], report["idle"]) == (7, 6, 1)
    # the same file without the two offsets is the seed's S-R-S topology
    text = path.read_text(encoding="utf-8")
    assert text.count('xyz="-0.00043624 0 0.36"') == 1
    assert text.count('xyz="0.00043624 0 0.42"') == 1
    ideal = text.replace('xyz="-0.00043624 0 0.36"', 'xyz="0 0 0.36"').replace(
        'xyz="0.00043624 0 0.42"', 'xyz="0 0 0.42"'
    )
    idealised = load_design(urdf_document(read_urdf(ideal, source="iiwa"), options=GENERIC))
    assert keys(idealised) == keys(reference)


def test_snapping_the_sub_millimetre_offsets_makes_the_iiwa_the_seed_s_topology() -> None:
    """``snap``: the iiwa's two 0.436 mm offsets read as zero, its shoulder and elbow
    axes meet and the file is the seed's S-R-S arm; the Puma's 20.3 mm forearm
    offset is a real length, past any snap a user would choose, and stays."""
    path = rtb("kuka_lbr_iiwa/urdf/lbr_iiwa_14_r820.urdf")
    snapped = UrdfOptions(generic=True, snap=0.001)
    imported = design_of(path, snapped)
    assert keys(imported) == keys(seed("kuka_lbr_iiwa14"))
    document = urdf_document(
        read_urdf(path.read_text(encoding="utf-8"), source="iiwa"), options=snapped
    )
    assert document["metadata"]["urdf"]["snap"] == {
        "length": 0.001,
        "joints": ["joint_a2", "joint_a4"],
    }
    assert (
        keys(design_of(path, UrdfOptions(generic=True, snap=1e-5)))["topology"]
        != keys(seed("kuka_lbr_iiwa14"))["topology"]
    )
    puma = design_of(rtb("unimation_puma560_description/urdf/puma560_robot.urdf"), snapped)
    assert keys(puma)["topology"] != keys(seed("puma560"))["topology"]
    with pytest.raises(InputFormatError, match="snap must be a length of 0 m or more"):
        design_of(path, UrdfOptions(snap=-1.0))
    result = CliRunner().invoke(
        app, ["analyze", str(path), "--configuration", "generic", "--snap", "0.001", "--json"]
    )
    assert result.exit_code == 0, result.output
    assert (
        json.loads(result.stdout)["serial_code"] == analyze(seed("kuka_lbr_iiwa14"))["serial_code"]
    )


# --- every plain URDF of the named robots --------------------------------------------------

#: (package, file, end-effector link or None, movable joints kept, DOM, idle)
ROBOTS = [
    ("rtb-data", "abb_irb140_description/urdf/irb140.urdf", None, 6, 6, 0),
    ("rtb-data", "abb_irb140_description/urdf/irb140QT.urdf", None, 6, 6, 0),
    ("rtb-data", "kuka_kr16/urdf/kr16_2.urdf", None, 6, 6, 0),
    ("rtb-data", "kuka_kr120/urdf/kr120r2500pro.urdf", None, 6, 6, 0),
    ("rtb-data", "kuka_kr210/urdf/kr210l150.urdf", None, 6, 6, 0),
    ("rtb-data", "kuka_lbr_iiwa/urdf/lbr_iiwa_14_r820.urdf", None, 7, 6, 1),
    ("rtb-data", "unimation_puma560_description/urdf/puma560_robot.urdf", None, 6, 6, 0),
    # base yaw and three parallel pitch axes: two translations and two rotations
    ("rtb-data", "lynxmotion_al5d_description/urdf/al5d_robot.urdf", None, 4, 4, 0),
    ("example-robot-data", "ur_description/urdf/ur3_robot.urdf", None, 6, 6, 0),
    ("example-robot-data", "ur_description/urdf/ur3_joint_limited_robot.urdf", None, 6, 6, 0),
    ("example-robot-data", "ur_description/urdf/ur3_gripper.urdf", None, 6, 6, 0),
    ("example-robot-data", "ur_description/urdf/ur5_robot.urdf", None, 6, 6, 0),
    ("example-robot-data", "ur_description/urdf/ur5_joint_limited_robot.urdf", None, 6, 6, 0),
    ("example-robot-data", "ur_description/urdf/ur5_gripper.urdf", None, 6, 6, 0),
    ("example-robot-data", "ur_description/urdf/ur10_robot.urdf", None, 6, 6, 0),
    ("example-robot-data", "ur_description/urdf/ur10_joint_limited_robot.urdf", None, 6, 6, 0),
    ("example-robot-data", "panda_description/urdf/panda.urdf", "panda_hand", 7, 6, 1),
    ("example-robot-data", "panda_description/urdf/panda.urdf", "panda_hand_tcp", 7, 6, 1),
    ("example-robot-data", "panda_description/urdf/panda_collision.urdf", "panda_hand", 7, 6, 1),
    ("example-robot-data", "kinova_description/robots/kinova.urdf", None, 6, 6, 0),
    ("example-robot-data", "xarm_description/urdf/xarm7.urdf", None, 7, 6, 1),
    ("example-robot-data", "z1_description/urdf/z1.urdf", "link06", 6, 6, 0),
    # the Z1's only leaf is its gripper's moving jaw: the arm and the jaw's axis
    ("example-robot-data", "z1_description/urdf/z1.urdf", None, 7, 6, 1),
    # the SO arms: pan, three parallel pitch axes and the wrist roll, to the gripper
    ("example-robot-data", "so_arm_description/urdf/so100.urdf", "gripper", 5, 5, 0),
    ("example-robot-data", "so_arm_description/urdf/so101.urdf", "gripper_link", 5, 5, 0),
    ("example-robot-data", "talos_data/robots/talos_left_arm.urdf", None, 7, 6, 1),
]


@pytest.mark.parametrize(
    ("package", "tail", "end_effector", "joints", "dom", "idle"),
    ROBOTS,
    ids=[f"{Path(r[1]).stem}-{r[2] or 'leaf'}" for r in ROBOTS],
)
def test_every_plain_urdf_of_the_named_robots(
    package: str, tail: str, end_effector: str | None, joints: int, dom: int, idle: int
) -> None:
    path = robot_file(package, tail)
    imported = design_of(path, UrdfOptions(end_effector=end_effector, generic=True))
    assert [j.type.value for j in imported.joints] == ["R"] * joints
    report = analyze(imported, OPTIONS)
    assert report["architecture"] == "serial"
    assert report["dof"] == joints  # one freedom per movable joint
    assert (report["dom"], report["idle"]) == (dom, idle)
    assert report["grubler"] == joints


def test_the_panda_fingers_and_their_mimic_joint() -> None:
    path = erd("panda_description/urdf/panda.urdf")
    with pytest.raises(InputFormatError, match=r"2 leaves \(panda_leftfinger, panda_rightfinger\)"):
        read_urdf_file(path)
    kept = design_of(path, UrdfOptions(end_effector="panda_hand", keep_branches=True, generic=True))
    assert len(kept.joints) == 9
    fingers = {j.id: j for j in kept.joints if "finger" in j.id}
    assert {j.type.value for j in fingers.values()} == {"P"}
    # the second finger mimics the first: not an actuator, its relation kept
    assert fingers["panda_finger_joint1"].actuated
    assert not fingers["panda_finger_joint2"].actuated
    info = kept.metadata["urdf"]["joints"]["panda_finger_joint2"]
    assert info["mimic"] == {"joint": "panda_finger_joint1", "multiplier": 1.0, "offset": 0.0}
    assert (info["lower"], info["upper"]) == (0.0, 0.04)
    report = analyze(kept, OPTIONS)
    # the core counts the mimic joint as a freedom: the design format has no coupling
    assert (report["dof"], report["dom"]) == (9, 6)
    pruned = design_of(path, UrdfOptions(end_effector="panda_hand", generic=True))
    dropped = pruned.metadata["urdf"]["dropped"]
    assert dropped["joints"] == ["panda_finger_joint1", "panda_finger_joint2"]
    assert dropped["links"] == ["panda_leftfinger", "panda_rightfinger"]
    # the welded links of the hand body, and the tool frame as the end-effector point
    assert pruned.end_effector == "panda_link7"
    assert pruned.metadata["urdf"]["links"]["panda_link7"] == [
        "panda_link7",
        "panda_link8",
        "panda_hand",
        "panda_hand_tcp",
    ]
    tcp = design_of(path, UrdfOptions(end_effector="panda_hand_tcp", generic=True))
    hand = pruned.end_effector_point
    assert hand is not None
    assert tcp.end_effector_point is not None
    # the TCP is 0.1034 m beyond the hand along the flange axis (the last axis)
    gap = [t - h for t, h in zip(tcp.end_effector_point, hand, strict=True)]
    assert math.dist(tcp.end_effector_point, hand) == pytest.approx(0.1034)
    last = pruned.joint("panda_joint7").axis
    assert last is not None
    assert abs(sum(g * d for g, d in zip(gap, last.direction, strict=True))) == pytest.approx(
        0.1034
    )


def test_joint_limits_names_and_the_configuration_go_into_the_metadata() -> None:
    path = erd("ur_description/urdf/ur5_joint_limited_robot.urdf")
    imported = design_of(path, UrdfOptions(configuration={"elbow_joint": 0.5}))
    info = imported.metadata["urdf"]
    assert info["robot"] == "ur5"
    assert info["file"] == "ur5_joint_limited_robot.urdf"
    assert info["configuration"] == {"elbow_joint": 0.5}
    lift = info["joints"]["shoulder_lift_joint"]
    assert lift["type"] == "revolute"
    assert (lift["lower"], lift["upper"]) == pytest.approx((-math.pi, math.pi))
    assert lift["effort"] == 150.0
    # the six transmissions say the six joints are actuated
    assert all(j.actuated for j in imported.joints)


def test_the_configuration_moves_the_axes_as_the_urdf_says() -> None:
    text = """<robot name="two">
      <link name="a"/><link name="b"/><link name="c"/>
      <joint name="j1" type="continuous"><parent link="a"/><child link="b"/>
        <axis xyz="0 0 1"/></joint>
      <joint name="j2" type="prismatic"><parent link="b"/><child link="c"/>
        <origin xyz="1 0 0" rpy="0 1.5707963267948966 0"/><axis xyz="0 0 1"/>
        <limit lower="0" upper="2" effort="1" velocity="1"/></joint>
    </robot>"""
    robot = read_urdf(text, source="two")
    zero = urdf_document(robot)
    assert zero["joints"][0]["axis"] == {"direction": [0.0, 0.0, 1.0], "point": [0.0, 0.0, 0.0]}
    # pitch pi/2 turns z into x
    assert zero["joints"][1]["axis"] == {"direction": [1.0, 0.0, 0.0]}
    assert zero["end_effector_point"] == [1.0, 0.0, 0.0]
    turned = urdf_document(robot, options=UrdfOptions(configuration={"j1": math.pi / 2, "j2": 0.5}))
    assert turned["joints"][1]["axis"] == {"direction": [0.0, 1.0, 0.0]}
    assert turned["end_effector_point"] == [0.0, 1.5, 0.0]
    values, generic = parse_configuration("generic, j1=0.25")
    assert (values, generic) == ({"j1": 0.25}, True)
    generic_doc = urdf_document(robot, options=UrdfOptions(configuration=values, generic=True))
    # j2 generic within its limits [0, 2]; j1 as given
    assert generic_doc["metadata"]["urdf"]["configuration"]["j1"] == 0.25
    assert 0.0 <= generic_doc["metadata"]["urdf"]["configuration"]["j2"] <= 2.0
    with pytest.raises(InputFormatError, match="no joint 'j9'"):
        urdf_document(robot, options=UrdfOptions(configuration={"j9": 1.0}))
    with pytest.raises(InputFormatError, match="'j1=x' is neither 'generic' nor JOINT=VALUE"):
        parse_configuration("j1=x")


def test_a_mimic_joint_follows_its_leader() -> None:
    text = """<robot name="gripper">
      <link name="palm"/><link name="left"/><link name="right"/>
      <joint name="l" type="prismatic"><parent link="palm"/><child link="left"/>
        <axis xyz="0 1 0"/><limit lower="0" upper="0.04" effort="1" velocity="1"/></joint>
      <joint name="r" type="revolute"><parent link="palm"/><child link="right"/>
        <origin xyz="0 0 0.1"/><axis xyz="1 0 0"/>
        <limit lower="-1" upper="1" effort="1" velocity="1"/>
        <mimic joint="l" multiplier="20" offset="0.5"/></joint>
      <link name="tip"/>
      <joint name="t" type="fixed"><parent link="right"/><child link="tip"/>
        <origin xyz="0 0 0.05"/></joint>
    </robot>"""
    robot = read_urdf(text, source="gripper")
    doc = urdf_document(robot, options=UrdfOptions(end_effector="tip", configuration={"l": 0.01}))
    # r = 20 * 0.01 + 0.5 = 0.7 rad about x: the tip 0.05 m off the axis turns with it
    assert doc["metadata"]["urdf"]["configuration"] == {"l": 0.01, "r": pytest.approx(0.7)}
    tip = doc["end_effector_point"]
    assert tip == pytest.approx([0.0, -0.05 * math.sin(0.7), 0.1 + 0.05 * math.cos(0.7)])
    # the branch of the left finger leads nowhere: dropped; the mimic joint stays
    assert [j["id"] for j in doc["joints"]] == ["r"]
    assert doc["joints"][0]["actuated"] is False
    with pytest.raises(InputFormatError, match="'r' mimics 'l' \\(give its leader\\)"):
        urdf_document(robot, options=UrdfOptions(end_effector="tip", configuration={"r": 1.0}))
    cycle = text.replace('<axis xyz="0 1 0"/>', '<axis xyz="0 1 0"/><mimic joint="r"/>')
    with pytest.raises(InputFormatError, match="the mimic joints 'l', 'r' form a cycle"):
        urdf_document(read_urdf(cycle, source="gripper"))


# --- closed loops ----------------------------------------------------------------------

#: a planar four-bar cut open at the rocker's pin: the coupler ends in a frame that the
#: loop file welds to a frame of the rocker (both at (1, 0.5, 0) at zero)
FOUR_BAR = """<?xml version="1.0"?>
<robot name="four-bar">
  <link name="ground"/><link name="crank"/><link name="coupler"/><link name="rocker"/>
  <link name="coupler_end"/><link name="rocker_pin"/>
  <joint name="A" type="continuous"><parent link="ground"/><child link="crank"/>
    <axis xyz="0 0 1"/></joint>
  <joint name="B" type="continuous"><parent link="crank"/><child link="coupler"/>
    <origin xyz="0 0.5 0"/><axis xyz="0 0 1"/></joint>
  <joint name="C" type="continuous"><parent link="coupler"/><child link="coupler_end"/>
    <origin xyz="1 0 0"/><axis xyz="0 0 1"/></joint>
  <joint name="D" type="continuous"><parent link="ground"/><child link="rocker"/>
    <origin xyz="1.2 0 0"/><axis xyz="0 0 1"/></joint>
  <joint name="pin" type="fixed"><parent link="rocker"/><child link="rocker_pin"/>
    <origin xyz="-0.2 0.5 0"/></joint>
</robot>
"""
FOUR_BAR_LOOPS = """closed_loop: [['coupler_end', 'rocker_pin']]
type: ['6d']
name_mot: ['A']
"""


def test_a_planar_four_bar_from_a_urdf_and_its_loop_file(tmp_path: Path) -> None:
    (tmp_path / "robot.urdf").write_text(FOUR_BAR, encoding="utf-8")
    (tmp_path / "robot.yaml").write_text(FOUR_BAR_LOOPS, encoding="utf-8")
    four_bar = design_of(tmp_path / "robot.urdf", UrdfOptions())  # the loop file beside it
    assert [link.id for link in four_bar.links] == ["ground", "crank", "coupler", "rocker"]
    assert [(j.id, j.links) for j in four_bar.joints] == [
        ("A", ("ground", "crank")),
        ("B", ("crank", "coupler")),
        ("C", ("coupler", "rocker")),
        ("D", ("ground", "rocker")),
    ]
    assert [j.actuated for j in four_bar.joints] == [True, False, False, False]
    assert four_bar.end_effector is None  # a closed mechanism with no leaf
    report = analyze(four_bar, OPTIONS)
    assert report["dof"] == 1
    assert report["composition"]["loops"] == 1
    # with the coupler as its end-effector it is the seed's planar four-bar (names and
    # lengths apart)
    coupler = design_of(tmp_path / "robot.urdf", UrdfOptions(end_effector="coupler"))
    assert keys(coupler) == keys(seed("fig2a_planar_four_bar"))
    assert keys(four_bar) != keys(coupler)
    # the frames must meet where the loop is read: the rocker turned a quarter turn
    # takes its pin from (1, 0.5) to (1.2 - 0.5, -0.2), hypot(0.3, 0.7) m from the coupler's
    with pytest.raises(InputFormatError, match=r"0\.761577 m apart at the configuration read"):
        design_of(tmp_path / "robot.urdf", UrdfOptions(configuration={"D": math.pi / 2}))


def test_a_spherical_override_and_a_3d_closure_make_an_rssr() -> None:
    # R (ground-crank) S (crank-coupler, a revolute read as SPHERICAL) S (a 3d closure
    # of the coupler's end with the rocker's pin) R (ground-rocker), spatial
    text = """<robot name="rssr">
      <link name="ground"/><link name="crank"/><link name="coupler"/><link name="rocker"/>
      <link name="end"/><link name="pin"/>
      <joint name="R1" type="revolute"><parent link="ground"/><child link="crank"/>
        <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
      <joint name="S2" type="revolute"><parent link="crank"/><child link="coupler"/>
        <origin xyz="0.3 0 0"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
      <joint name="end_fixed" type="fixed"><parent link="coupler"/><child link="end"/>
        <origin xyz="0.7 0.4 0.5"/></joint>
      <joint name="R4" type="revolute"><parent link="ground"/><child link="rocker"/>
        <origin xyz="1 0 0.5"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
      <joint name="pin_fixed" type="fixed"><parent link="rocker"/><child link="pin"/>
        <origin xyz="0 0.4 0"/></joint>
    </robot>"""
    loops = read_loops(
        "closed_loop: [[end, pin]]\ntype: [3D]\nname_mot: [R1]\n"
        "joint_name: [S2]\njoint_type: [SPHERICAL]\nend_effector: rocker\n"
    )
    doc = urdf_document(read_urdf(text, source="rssr"), loops=loops)
    design = load_design(doc)
    assert [(j.id, j.type.value, j.actuated) for j in design.joints] == [
        ("R1", "R", True),
        ("S2", "S", False),
        ("R4", "R", False),
        ("end", "S", False),
    ]
    assert design.joint("end").centre == (1.0, 0.4, 0.5)
    report = analyze(design, OPTIONS)
    # Grübler-Kutzbach 6 (4 - 4 - 1) + 1 + 3 + 3 + 1 = 2: the output and the coupler's spin
    assert (report["grubler"], report["dof"], report["dom"], report["idle"]) == (2, 2, 1, 1)


def test_the_gepetto_loop_file_keys_and_their_errors() -> None:
    spec = read_loops(
        "closed_loop: [['a', 'b'], ['c', 'd']]\ntype: ['6d', '3D']\nname_mot: ['m']\n"
        "joint_name: []\njoint_type: []\n"
    )
    assert [(c.a, c.b, c.kind) for c in spec.closures] == [("a", "b", "6d"), ("c", "d", "3d")]
    assert spec.actuated == ("m",)
    assert read_loops({"closed_loop": [["a", "b"]]}).closures[0].kind == "6d"
    for text, message in [
        ("closed_loop: [[a]]", r"closed_loop\[0\]: expected a pair of frame names"),
        ("closed_loop: [[a, b]]\ntype: [4d]", r"type\[0\]: expected 6d or 3d"),
        ("closed_loop: [[a, b]]\ntype: [6d, 6d]", "one of 6d, 3d for each pair"),
        ("closed_loop: []\nloops: 1", "unknown key loops"),
        ("closed_loop: []\njoint_name: [x]\njoint_type: [BALL]", "'BALL' for 'x'"),
    ]:
        with pytest.raises(InputFormatError, match=message):
            read_loops(text, source="robot.yaml")
    robot = read_urdf(FOUR_BAR, source="four-bar")
    with pytest.raises(InputFormatError, match="'nowhere' is neither a link nor a joint"):
        urdf_document(robot, loops=read_loops("closed_loop: [[nowhere, rocker]]"))
    with pytest.raises(InputFormatError, match="name_mot: 'E' is not a movable joint"):
        urdf_document(robot, loops=read_loops("closed_loop: []\nname_mot: [E]"))


# --- design -> URDF -> design ------------------------------------------------------------

SERIAL_SEEDS = [
    "cartesian_gantry_ppp",
    "cylindrical_rpp_arm",
    "franka_panda",
    "kuka_lbr_iiwa14",
    "planar_2r_arm",
    "planar_3r_arm",
    "puma560",
    "scara_rrpr",
    "spherical_wrist",
    "stanford_arm",
    "ur5",
]
LOOP_SEEDS = [
    "agile_eye",
    "delta_clavel",
    "fig2a_planar_four_bar",
    "fig2b_spherical_four_bar",
    "fig2c_bennett_linkage",
    "fig2d_spatial_4r_locked",
    "fig3a_3prrr_zero_mobility",
    "fig3b_3prrr_translational",
    "fig3c_3prrr_generic",
    "fig4_planar_3rrr",
    "fig5_spherical_3rrr",
    "linear_delta",
    "planar_3rpr",
    "sarrus_linkage",
    "slider_crank",
    "tripteron",
]
#: seeds with joints URDF lacks: the first joint refused, and how many URDF joints the
#: expansion writes
EXPANDED_SEEDS = {
    "gough_stewart_6ups": "A.J1: a universal joint",
    "hexa_6rus": "A.J2: a universal joint",
    "lee_shah_3rps": "A.J3: a spherical joint that closes no loop",
    "rccc_four_bar": "J2: a cylindrical joint",
    "rssr_four_bar": "J2: a spherical joint that closes no loop",
    "tsai_3upu": "A.J1: a universal joint",
}


def test_every_seed_is_a_serial_loop_or_expanded_case() -> None:
    stems = {p.stem for p in SEEDS.glob("*.yaml")}
    assert stems == set(SERIAL_SEEDS) | set(LOOP_SEEDS) | set(EXPANDED_SEEDS)


def round_trip(design: Design, tmp_path: Path, *, expand: bool = False) -> Design:
    """The design written as URDF (and its loop file) in ``tmp_path``, read back."""
    written = design_to_urdf(design, expand=expand)
    path = tmp_path / "robot.urdf"
    path.write_text(written.urdf, encoding="utf-8")
    if written.needs_loops:
        (tmp_path / "robot.yaml").write_text(written.loops, encoding="utf-8")
    return design_of(path, UrdfOptions())


@pytest.mark.parametrize("stem", SERIAL_SEEDS + LOOP_SEEDS)
def test_a_round_trip_keeps_the_topology_and_the_geometry(stem: str, tmp_path: Path) -> None:
    original = seed(stem)
    written = design_to_urdf(original)
    assert written.needs_loops == (stem in LOOP_SEEDS)
    back = round_trip(original, tmp_path)
    assert keys(back) == keys(original)
    assert [link.id for link in back.links] == [link.id for link in original.links]
    assert [(j.id, j.type, j.links, j.actuated) for j in back.joints] == [
        (j.id, j.type, j.links, j.actuated) for j in original.joints
    ]
    tol = original.tolerance()
    for j, k in zip(original.joints, back.joints, strict=True):
        assert j.axis is not None
        assert k.axis is not None
        # a direction is written as a unit vector (a seed's may be a few 1e-4 off unit)
        unit = geometry.unit(j.axis.direction)
        assert k.axis.direction == pytest.approx(unit, abs=1e-11)
        if j.axis.point is not None:
            assert k.axis.point == pytest.approx(j.axis.point, abs=1e-11 + tol.length)
    assert back.end_effector == original.end_effector
    if original.end_effector_point is not None:
        assert back.end_effector_point == pytest.approx(original.end_effector_point, abs=1e-11)
    assert compare(original, back)["geometry"] is True


@pytest.mark.parametrize("stem", sorted(EXPANDED_SEEDS))
def test_joints_urdf_lacks_are_refused_or_expanded(stem: str, tmp_path: Path) -> None:
    original = seed(stem)
    with pytest.raises(UrdfExportError, match=EXPANDED_SEEDS[stem]) as refused:
        design_to_urdf(original)
    assert refused.value.kind == "invalid-design"
    assert refused.value.problems[0].field.startswith("joints[")
    back = round_trip(original, tmp_path, expand=True)
    assert {j.type.value for j in back.joints} <= {"R", "P", "S"}
    expected = analyze(original, OPTIONS)
    got = analyze(back, OPTIONS)
    assert (got["dof"], got["dom"], got["motion"]) == (
        expected["dof"],
        expected["dom"],
        expected["motion"],
    )


def test_the_end_effector_and_its_point_survive_a_closed_loop(tmp_path: Path) -> None:
    document = yaml.safe_load((SEEDS / "fig4_planar_3rrr.yaml").read_text(encoding="utf-8"))
    document["end_effector_point"] = [0.25, 0.3, 0.0]
    original = load_design(document)
    written = design_to_urdf(original)
    loops = yaml.safe_load(written.loops)
    assert loops["end_effector"] == f"{original.end_effector}.tool"
    back = round_trip(original, tmp_path)
    assert back.end_effector == original.end_effector
    assert back.end_effector_point == pytest.approx((0.25, 0.3, 0.0), abs=1e-12)
    assert keys(back) == keys(original)


def test_a_helical_joint_and_a_design_without_geometry_are_refused() -> None:
    helical = yaml.safe_load((SEEDS / "planar_2r_arm.yaml").read_text(encoding="utf-8"))
    helical["joints"][1]["type"] = "H"
    helical["joints"][1]["pitch"] = 0.01
    with pytest.raises(UrdfExportError, match="J2: URDF has no helical joint"):
        design_to_urdf(load_design(helical))
    notation = load_design({"name": "3R", "notation": "RRR"})
    with pytest.raises(UrdfExportError, match="has no geometry"):
        design_to_urdf(notation)


def test_an_imported_robot_is_written_with_its_limits(tmp_path: Path) -> None:
    imported = design_of(erd("ur_description/urdf/ur5_joint_limited_robot.urdf"))
    written = design_to_urdf(imported)
    robot = read_urdf(written.urdf, source="ur5 again")
    lift = robot.joint("shoulder_lift_joint")
    assert lift.type == "revolute"
    assert (lift.limit["lower"], lift.limit["upper"]) == pytest.approx((-math.pi, math.pi))
    assert sorted(robot.transmissions) == sorted(j.id for j in imported.joints)
    back = round_trip(imported, tmp_path)
    assert keys(back) == keys(imported)
    assert back.end_effector_point == pytest.approx(imported.end_effector_point)


# --- malformed and refused input -------------------------------------------------------

ARM = """<robot name="arm">
  <link name="base"/><link name="l1"/><link name="l2"/>
  <joint name="j1" type="{type}"><parent link="base"/><child link="l1"/>
    <axis xyz="0 0 1"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>
    <origin xyz="0 0 1" rpy="{rpy}"/><axis xyz="0 1 0"/></joint>
</robot>"""


def arm(type: str = "revolute", rpy: str = "0 0 0") -> str:
    return ARM.format(type=type, rpy=rpy)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (arm("floating"), r"joint 'j1' \(line 3\) is floating: a floating joint"),
        (arm("planar"), r"joint 'j1' \(line 3\) is planar: a planar joint is not read"),
        (arm("ball"), r"joint 'j1' \(line 3\): the type 'ball' is not a URDF joint type"),
        (
            arm(rpy="0 ${pi/2} 0"),
            r"joint 'j2': <origin rpy='0 \$\{pi/2\} 0'> \(line 6\): '\$\{pi/2\}' is not a "
            r"number \(a xacro expression: expand the xacro first\)",
        ),
        (arm(rpy="0 0"), r"joint 'j2': <origin rpy='0 0'> \(line 6\): expected 3 numbers"),
        (arm(rpy="0 nan 0"), r"'nan' is not a finite number"),
        (arm(rpy="0 1_000 0"), r"'1_000' is not a number"),
        (arm().replace('<child link="l1"/>', ""), r"joint 'j1' \(line 3\): no <child link"),
        (arm().replace('child link="l2"', 'child link="l9"'), "names the link 'l9'"),
        (
            arm().replace(
                '<parent link="l1"/><child link="l2"/>', '<parent link="base"/><child link="l1"/>'
            ),
            "'l1' is the child of two joints, 'j1' and 'j2'",
        ),
        (arm().replace('<link name="l2"/>', ""), "names the link 'l2', which is not declared"),
        (arm().replace('<link name="base"/>', '<link name="base"/><link name="x"/>'), "2 trees"),
        (arm().replace('name="j2"', 'name="j1"'), r"joint 'j1' is declared twice \(lines 3 and"),
        (arm().replace("</robot>", ""), r"not well-formed XML: no element found \(line 7"),
        (arm().replace("<robot", "<robo").replace("</robot>", "</robo>"), "not <robot>"),
        (
            arm().replace('<link name="l2"/>', '<xacro:macro name="m"/><link name="l2"/>'),
            r"a xacro file: <xacro:macro> \(line 2\)",
        ),
        ('<?xml version="1.0" encoding="latin-1"?>' + arm(), "the encoding 'latin-1'"),
        ("", "not well-formed XML: no element found"),
    ],
    ids=[
        "floating",
        "planar",
        "unknown-type",
        "xacro-expression",
        "two-numbers",
        "nan",
        "underscore",
        "no-child",
        "unknown-link",
        "two-parents",
        "undeclared",
        "two-roots",
        "duplicate",
        "unclosed",
        "not-robot",
        "xacro-macro",
        "latin-1",
        "empty",
    ],
)
def test_malformed_and_refused_urdf_names_the_element(text: str, message: str) -> None:
    with pytest.raises(InputFormatError, match=message) as caught:
        read_urdf(text, source="arm.urdf")
    assert str(caught.value).startswith("arm.urdf: ")
    assert position_of(caught.value) == "arm.urdf"


def test_document_types_and_entities_are_refused_unexpanded() -> None:
    laughs = (
        '<?xml version="1.0"?>\n<!DOCTYPE lolz [<!ENTITY lol "lol">'
        + "".join(f'<!ENTITY lol{i} "{"&lol;" * 10}">' for i in range(1, 10))
        + ']>\n<robot name="&lol9;"/>'
    )
    started = time.perf_counter()
    with pytest.raises(InputFormatError, match=r"a document type declaration .* \(line 2\)"):
        read_urdf(laughs, source="lolz.urdf")
    assert time.perf_counter() - started < 0.5
    external = '<?xml version="1.0"?><!DOCTYPE r SYSTEM "file:///etc/passwd"><robot name="r"/>'
    with pytest.raises(InputFormatError, match="document type declaration"):
        read_urdf(external, source="r.urdf")
    with pytest.raises(InputFormatError, match="undefined entity"):
        read_urdf('<robot name="&x;"/>', source="r.urdf")


def test_text_that_is_not_utf8() -> None:
    with pytest.raises(InputFormatError, match="not UTF-8 text"):
        read_urdf(arm().encode("utf-16"), source="a")
    with pytest.raises(InputFormatError, match="not UTF-8 text: surrogates not allowed"):
        read_urdf(arm().replace("arm", "\ud800"), source="a")


def test_the_limits_bound_the_text_and_the_nesting() -> None:
    small = Limits(max_document_bytes=1000, max_depth=5)
    with pytest.raises(InputFormatError, match="longer than the limit of 4000 characters"):
        read_urdf(arm() + " " * 4000, source="a", limits=small)
    deep = "<robot name='r'>" + "<a>" * 10 + "</a>" * 10 + "</robot>"
    with pytest.raises(InputFormatError, match="nested deeper than the limit of 5 levels"):
        read_urdf(deep, source="r", limits=small)


def test_what_a_robot_cannot_become() -> None:
    with pytest.raises(InputFormatError, match="no movable joint"):
        urdf_document(read_urdf(arm("fixed").replace("revolute", "fixed"), source="a"))
    robot = read_urdf(arm(), source="a")
    with pytest.raises(InputFormatError, match="has no link 'hand' \\(links: base, l1, l2\\)"):
        urdf_document(robot, options=UrdfOptions(end_effector="hand"))
    fixed = read_urdf(arm("fixed"), source="a")
    with pytest.raises(InputFormatError, match="the link 'l1' is fixed to the base 'base'"):
        urdf_document(fixed, options=UrdfOptions(end_effector="l1"))
    with pytest.raises(InputFormatError, match="xacro file: expand it"):
        read_urdf_file(Path("robot.urdf.xacro"))
    # ids: white space and '#' are not in ids; a name taken twice gets a suffix
    odd = read_urdf(
        arm().replace('name="l2"', 'name="the end#2"').replace('link="l2"', 'link="the end#2"'),
        source="a",
    )
    doc = urdf_document(odd)
    assert doc["end_effector"] == "the_end_2"
    clash = read_urdf(arm().replace('name="j2"', 'name="l1"'), source="a")
    assert [j["id"] for j in urdf_document(clash)["joints"]] == ["j1", "l1_2"]


# --- bulk reading ------------------------------------------------------------------------


def test_a_folder_of_urdf_files_in_bulk(tmp_path: Path) -> None:
    (tmp_path / "b").mkdir()
    (tmp_path / "a.urdf").write_text(arm(), encoding="utf-8")
    (tmp_path / "b" / "four_bar.urdf").write_text(FOUR_BAR, encoding="utf-8")
    (tmp_path / "b" / "four_bar.yaml").write_text(FOUR_BAR_LOOPS, encoding="utf-8")
    (tmp_path / "b" / "broken.urdf").write_text(arm("floating"), encoding="utf-8")
    (tmp_path / "b" / "arm.xacro").write_text("<robot/>", encoding="utf-8")
    errors: list[tuple[str, InputFormatError]] = []
    items = list(iter_paths([tmp_path], "urdf", on_error=lambda p, e: errors.append((p, e))))
    assert [position for position, _ in items] == [
        str(tmp_path / "a.urdf"),
        str(tmp_path / "b" / "four_bar.urdf"),
    ]
    assert items[1][1]["metadata"]["urdf"]["closures"] == [
        {"frames": ["coupler_end", "rocker_pin"], "type": "6d"}
    ]
    assert [p for p, _ in errors] == [str(tmp_path / "b" / "broken.urdf")]
    with pytest.raises(InputFormatError, match="is floating"):
        list(iter_paths([tmp_path], "urdf"))
    # a .urdf named is read as URDF by its suffix; a folder's URDF files only with urdf
    assert [p for p, _ in iter_paths([tmp_path / "a.urdf"])] == [str(tmp_path / "a.urdf")]
    assert [p for p, _ in iter_paths([tmp_path / "b"])] == [f"{tmp_path / 'b' / 'four_bar.yaml'}#1"]
    with pytest.raises(InputFormatError, match="a xacro file"):
        list(iter_paths([tmp_path / "b" / "arm.xacro"], "urdf"))


# --- the CLI ---------------------------------------------------------------------------


def run(*args: str | Path) -> Result:
    return CliRunner().invoke(app, [str(a) for a in args], env={"MANIPCAT_FINITE_CHECK": "false"})


def test_cli_analyze_compare_and_import_take_urdf(tmp_path: Path) -> None:
    ur5 = erd("ur_description/urdf/ur5_robot.urdf")
    result = run("analyze", ur5, "--configuration", "generic", "--json")
    assert result.exit_code == 0, result.output
    report = json.loads(result.stdout)
    assert (report["dof"], report["dom"], report["source"]) == (6, 6, str(ur5))
    panda = erd("panda_description/urdf/panda.urdf")
    refused = run("analyze", panda)
    assert refused.exit_code == 2
    assert "choose the end-effector link (--end-effector LINK)" in refused.stderr
    chosen = run("analyze", panda, "--end-effector", "panda_hand", "--json")
    assert json.loads(chosen.stdout)["notation"] == "_R__R__R__R__R__R__R_"
    compared = run("compare", ur5, SEEDS / "ur5.yaml", "--json")
    assert compared.exit_code == 0, compared.output
    assert json.loads(compared.stdout)["composition"] is True

    folder = tmp_path / "robots"
    folder.mkdir()
    (folder / "ur5.urdf").write_bytes(ur5.read_bytes())
    (folder / "broken.urdf").write_text(arm("planar"), encoding="utf-8")
    url = f"sqlite:///{tmp_path / 'c.db'}"
    imported = run(
        "import", folder, "--format", "urdf", "--mode", "per-item", "--database-url", url, "--json"
    )
    assert imported.exit_code == 2  # one item failed
    out = json.loads(imported.stdout)
    assert (out["stored"], out["failed"]) == (1, 1)
    assert "joint 'j1' (line 3) is planar" in out["errors"][0]["message"]
    again = run("import", folder / "ur5.urdf", "--database-url", url, "--json")
    assert json.loads(again.stdout)["duplicates"] == 1  # by its suffix, deduplicated


def test_cli_export_writes_the_urdf_and_its_loop_file(tmp_path: Path) -> None:
    four_bar = SEEDS / "fig2a_planar_four_bar.yaml"
    alone = run("export", four_bar)
    assert alone.exit_code == 2
    assert "needs its loop file" in alone.stderr
    out = tmp_path / "four_bar.urdf"
    written = run("export", four_bar, "--format", "urdf", "-o", out, "--json")
    assert written.exit_code == 0, written.output
    answer = json.loads(written.stdout)
    assert (answer["output"], answer["loops"]) == (str(out), str(tmp_path / "four_bar.yaml"))
    assert (answer["links"], answer["joints"]) == (6, 5)
    back = design_of(out, UrdfOptions())
    assert keys(back) == keys(seed("fig2a_planar_four_bar"))
    serial = run("export", SEEDS / "ur5.yaml")
    assert serial.exit_code == 0
    assert read_urdf(serial.stdout, source="stdout").name == "Universal Robots UR5"
    refused = run("export", SEEDS / "tsai_3upu.yaml", "-o", tmp_path / "tsai.urdf")
    assert refused.exit_code == 2
    assert "A.J1: a universal joint has no URDF counterpart" in refused.stderr
    expanded = run("export", SEEDS / "tsai_3upu.yaml", "--expand", "-o", tmp_path / "tsai.urdf")
    assert expanded.exit_code == 0, expanded.output
    assert (tmp_path / "tsai.yaml").is_file()
    # a stored design by its id
    url = f"sqlite:///{tmp_path / 'c.db'}"
    stored = run("import", SEEDS / "puma560.yaml", "--database-url", url, "--json")
    ident = json.loads(stored.stdout)["stored_items"][0]["id"]
    by_id = run("export", ident, "--database-url", url)
    assert by_id.exit_code == 0, by_id.output
    assert len(read_urdf(by_id.stdout, source="stdout").joints) == 6
    missing = run("export", "0123456789ab", "--database-url", url)
    assert missing.exit_code == 2


# --- the REST API ------------------------------------------------------------------------


@pytest.fixture(scope="module")
def api(new_database: DatabaseFactory) -> Iterator[httpx.Client]:
    settings = Settings(database_url=new_database(), finite_check=False)
    with serving(settings) as url, httpx.Client(base_url=url, timeout=60) as http:
        yield http


def problem(response: httpx.Response, status: int) -> dict[str, Any]:
    assert response.status_code == status, response.text
    assert response.headers["content-type"].startswith("application/problem+json")
    body: dict[str, Any] = response.json()
    return body


def test_rest_import_of_a_urdf_body_and_export(api: httpx.Client) -> None:
    ur5 = erd("ur_description/urdf/ur5_robot.urdf").read_bytes()
    answer = api.post(
        "/designs/import",
        content=ur5,
        headers={"content-type": "application/xml"},
        params={"configuration": "generic"},
    )
    assert answer.status_code == 200, answer.text
    report = answer.json()
    assert (report["stored"], report["failed"]) == (1, 0)
    ident = report["stored_items"][0]["id"]
    stored = api.get(f"/designs/{ident}").json()
    assert (stored["dof"], stored["dom"]) == (6, 6)
    assert stored["keys"]["topology"] == keys(seed("ur5"))["topology"]
    urdf = api.get(f"/designs/{ident}/urdf")
    assert urdf.status_code == 200
    assert urdf.headers["content-type"].startswith("application/xml")
    robot = read_urdf(urdf.content, source="answer")
    assert [j.name for j in robot.joints if j.type == "revolute"] == [
        "shoulder_pan_joint",
        "shoulder_lift_joint",
        "elbow_joint",
        "wrist_1_joint",
        "wrist_2_joint",
        "wrist_3_joint",
    ]
    loops = api.get(f"/designs/{ident}/urdf/loops")
    assert loops.headers["content-type"].startswith("application/yaml")
    assert yaml.safe_load(loops.text)["closed_loop"] == []
    # an untyped body that starts with '<' is URDF too; the panda needs its end-effector
    panda = erd("panda_description/urdf/panda.urdf").read_bytes()
    body = problem(api.post("/designs/import", content=panda), 400)
    assert "choose the end-effector link" in body["detail"]
    chosen = api.post(
        "/designs/import",
        content=panda,
        headers={"content-type": "text/xml"},
        params={"end_effector": "panda_hand", "async": "true"},
    )
    assert chosen.status_code == 202, chosen.text
    job = chosen.json()["job"]
    for _ in range(200):
        state = api.get(f"/jobs/{job}").json()
        if state["status"] in ("done", "failed"):
            break
        time.sleep(0.05)
    assert (state["status"], state["stored"]) == ("done", 1)
    iiwa = rtb("kuka_lbr_iiwa/urdf/lbr_iiwa_14_r820.urdf").read_bytes()
    snapped = api.post(
        "/designs/import",
        content=iiwa,
        headers={"content-type": "application/xml"},
        params={"configuration": "generic", "snap": "0.001"},
    ).json()
    stored = api.get(f"/designs/{snapped['stored_items'][0]['id']}").json()
    assert stored["keys"]["topology"] == keys(seed("kuka_lbr_iiwa14"))["topology"]
    too_far = api.post(
        "/designs/import",
        content=iiwa,
        headers={"content-type": "application/xml"},
        params={"snap": "2"},
    )
    assert too_far.status_code == 400, too_far.text
    assert "snap" in too_far.text


def test_rest_urdf_errors(api: httpx.Client) -> None:
    body = problem(
        api.post(
            "/designs/import",
            content=arm("floating").encode(),
            headers={"content-type": "application/xml"},
        ),
        400,
    )
    assert body["errors"][0]["field"] == "body"
    assert "joint 'j1' (line 3) is floating" in body["detail"]
    body = problem(
        api.post(
            "/designs/import",
            content=b"[]",
            headers={"content-type": "application/json"},
            params={"end_effector": "x"},
        ),
        400,
    )
    assert "for a URDF body" in body["detail"]
    tsai = next(
        item["id"]
        for item in api.get("/designs", params={"q": "tsai"}).json()["items"]
        if item["name"].startswith("Tsai")
    )
    body = problem(api.get(f"/designs/{tsai}/urdf"), 422)
    assert "A.J1: a universal joint has no URDF counterpart" in body["detail"]
    expanded = api.get(f"/designs/{tsai}/urdf", params={"expand": "true"})
    assert expanded.status_code == 200
    loops = yaml.safe_load(api.get(f"/designs/{tsai}/urdf/loops?expand=true").text)
    assert (len(loops["closed_loop"]), loops["end_effector"]) == (2, "platform")
    problem(api.get("/designs/0123456789ab/urdf"), 404)
