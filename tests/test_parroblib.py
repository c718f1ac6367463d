"""ParRobLib's symmetric parallel robots: the tables, the couplings, the assembly,
and what the numeric core finds of the assembled designs.

The counts are those of the library's own tables (the README beside the vendored
copy gives them); the frames are the toolbox's formulas; the motions are derived
by hand in each test.
"""

from __future__ import annotations

import json
import math
from collections import Counter
from pathlib import Path

import httpx
import numpy as np
import pytest
from databases import DatabaseFactory, new_database, postgres_admin
from servers import serving
from typer.testing import CliRunner

from catalog.cli import app
from catalog.errors import InputFormatError
from catalog.io import parroblib as pl
from catalog.io.documents import load_design
from catalog.io.serroblib import read_tables
from catalog.kinematics.motion import Mobility, MobilityOptions, analyze_mobility
from catalog.resources import parroblib_dir, serroblib_dir
from catalog.settings import Settings
from catalog.store import Repository, make_engine

ROOT = parroblib_dir()

__all__ = ["new_database", "postgres_admin"]  # fixtures from tests/databases.py


@pytest.fixture(scope="module")
def legs() -> dict[str, object]:
    return {row.name: row for row in read_tables(serroblib_dir())}


def robot(name: str) -> pl.Robot:
    motion = next(
        folder.name
        for folder in ROOT.iterdir()
        if folder.is_dir()
        and (folder / f"{folder.name}_list.csv").is_file()
        and any(r.name == name for r in pl.read_robots(folder))
    )
    return next(r for r in pl.read_robots(ROOT / motion) if r.name == name)


def documents(name: str) -> list[tuple[str, dict[str, object]]]:
    """The designs of one robot, read through the library's own tables."""
    found = robot(name)
    family = Path(found.file).parent / found.family
    return [
        (p, d) for p, d in pl.iter_documents(family) if p.startswith(f"{found.file}:{found.line}")
    ]


def analysed(document: dict[str, object]) -> Mobility:
    return analyze_mobility(load_design(document))


# ---------------------------------------------------------------------------
# Tables


def test_every_list_and_actuation_table_reads_with_the_published_counts() -> None:
    robots = Counter(r.motion for r in pl.read_robots(ROOT))
    assert robots == {"2T0R": 1, "2T1R": 7, "3T0R": 774, "3T1R": 338, "3T2R": 54, "3T3R": 14672}
    actuations: Counter[str] = Counter()
    valid: Counter[str] = Counter()
    for table in sorted(ROOT.glob("sym_*/*/actuation.csv")):
        motion = table.parent.parent.name.removeprefix("sym_")
        for act in pl.read_actuations(table):
            actuations[motion] += 1
            valid[motion] += act.rank_loss == 0
    assert actuations == {
        "2T0R": 2,
        "2T1R": 14,
        "3T0R": 921,
        "3T1R": 421,
        "3T2R": 70,
        "3T3R": 15874,
    }
    assert valid == {"2T0R": 0, "2T1R": 14, "3T0R": 604, "3T1R": 251, "3T2R": 38, "3T3R": 13832}


def test_a_robot_row_is_read_into_its_parts() -> None:
    found = robot("P3PRRRR10G1P9")
    assert (found.family, found.legs, found.leg_chain) == ("P3PRRRR10", 3, "S5PRRRR10")
    assert (found.base_method, found.platform_method, found.motion) == (1, 9, "3T0R")
    assert found.groups == (1, 2, 2, 3, 2)
    assert found.flags == (1, 1, 1, 0, 0, 0)
    acts = list(pl.read_actuations(ROOT / "sym_3T0R" / "P3PRRR1" / "actuation.csv"))
    first = next(a for a in acts if a.name == "P3PRRR1G4P7A1")
    assert first.actuated == ((0,), (0,), (0,))
    assert first.rank_loss == 0
    assert first.angles == ("a",)


def test_a_malformed_row_names_its_file_and_line(tmp_path: Path) -> None:
    folder = tmp_path / "sym_3T0R"
    folder.mkdir()
    table = folder / "sym_3T0R_list.csv"
    table.write_text("Name;Beinkette;Gelenkgruppen\nP3PRRR1G1P1;S4PRRR1;1-1-1-1\nP3XYZ;S4PRRR1;1\n")
    with pytest.raises(InputFormatError, match=r"sym_3T0R_list.csv:3: 'P3XYZ' is not"):
        list(pl.read_robots(folder))
    table.write_text("Name;Beinkette;Gelenkgruppen\nP3PRRR1G1P1;S4PRRR1;1-1-1\n")
    with pytest.raises(InputFormatError, match=r":2: joint groups '1-1-1': one per joint"):
        list(pl.read_robots(folder))


# ---------------------------------------------------------------------------
# Couplings


def test_base_couplings_follow_the_toolbox_formulas() -> None:
    dims = pl.Dimensions()
    betas = [2 * math.pi * i / 3 for i in range(3)]
    for method, z_of in {
        1: lambda b: [0, 0, 1],
        2: lambda b: [-math.sin(b), math.cos(b), 0],  # tangential
        3: lambda b: [-math.cos(b), -math.sin(b), 0],  # radial, inward
        4: lambda b: [
            -math.sin(math.radians(30)) * math.cos(b),
            -math.sin(math.radians(30)) * math.sin(b),
            math.cos(math.radians(30)),
        ],  # tilted inward by 30 degrees
        9: lambda b: [0, -1, 0],
        10: lambda b: [0, 0, 1],
    }.items():
        frames = pl.base_frames(method, 3, dims)
        for frame, beta in zip(frames, betas, strict=True):
            np.testing.assert_allclose(frame[:3, 2], z_of(beta), atol=1e-15)
            np.testing.assert_allclose(
                frame[:3, 3], [0.5 * math.cos(beta), 0.5 * math.sin(beta), 0], atol=1e-15
            )
            np.testing.assert_allclose(frame[:3, :3].T @ frame[:3, :3], np.eye(3), atol=1e-15)


def test_pair_couplings_place_six_legs_half_a_radius_apart() -> None:
    frames = pl.base_frames(5, 6, pl.Dimensions())
    points = frames[:, :3, 3]
    for k in range(3):
        gap = np.linalg.norm(points[2 * k] - points[2 * k + 1])
        assert gap == pytest.approx(0.25)
        middle = (points[2 * k] + points[2 * k + 1]) / 2
        angle = 2 * math.pi * k / 3
        np.testing.assert_allclose(
            middle, [0.5 * math.cos(angle), 0.5 * math.sin(angle), 0], atol=1e-15
        )
    with pytest.raises(pl.AssemblyError, match="6 legs in pairs, not 3"):
        pl.base_frames(5, 3, pl.Dimensions())


def test_p9_and_p10_at_phi_zero_are_p3_and_p2() -> None:
    flat = pl.Dimensions(platform_phi=0.0)
    np.testing.assert_allclose(
        pl.platform_frames(9, 3, flat), pl.platform_frames(3, 3, flat), atol=1e-15
    )
    np.testing.assert_allclose(
        pl.platform_frames(10, 3, flat), pl.platform_frames(2, 3, flat), atol=1e-15
    )
    tilted = pl.platform_frames(9, 3, pl.Dimensions())
    assert not np.allclose(tilted, pl.platform_frames(3, 3, flat))


# ---------------------------------------------------------------------------
# Legs


def test_angle_codes_bind_the_free_angles_in_alphabetical_order(legs: dict[str, object]) -> None:
    row = legs["S5PRRRR10"]
    assert pl.free_angles(row) == ["alpha2", "alpha3", "theta1"]
    joints = pl.leg_joints(row, "app")  # alpha2 any, alpha3 = 0, theta1 = 0
    assert joints[0].theta == 0.0
    assert joints[2].alpha == 0.0
    assert 0.2 <= joints[1].alpha <= 1.3  # the generic angle
    assert pl.leg_joints(row, "oop")[1].alpha == pytest.approx(math.pi / 2)
    with pytest.raises(InputFormatError, match="4 angle codes 'appp' for 3 free angles"):
        pl.leg_joints(row, "appp")


def test_the_synthesis_zeroed_lengths_stay_zero(legs: dict[str, object]) -> None:
    joints = pl.leg_joints(legs["S4PRRR1"], "a")  # P first: a1 = d1 = a2 = d2 = 0
    assert (joints[0].a, joints[0].d, joints[1].a, joints[1].d) == (0.0, 0.0, 0.0, 0.0)
    assert joints[2].a > 0.0
    assert joints[2].d > 0.0
    revolute_first = pl.leg_joints(legs["S5RPRRR8"], "")
    assert (revolute_first[0].a, revolute_first[0].d) == (0.0, 0.0)
    assert revolute_first[1].a != 0.0 or revolute_first[1].d != 0.0


# ---------------------------------------------------------------------------
# Assembly and what the core finds


def closure_error(document: dict[str, object], found: pl.Robot) -> float:
    """The largest distance between a leg's last axis and its platform point, metres."""
    centre = np.array(document["end_effector_point"])
    info = document["metadata"]["parroblib"]
    rotation = np.array(info["platform_rotation"])
    radius = info["dimensions"]["platform_radius"]
    points = pl.platform_frames(
        found.platform_method, found.legs, pl.Dimensions(platform_radius=radius)
    )
    worst = 0.0
    for leg, point in zip(document["legs"], points[:, :3, 3], strict=True):
        last = leg["joints"][-1]["axis"]
        if "point" not in last:
            continue
        offset = centre + rotation @ point - np.array(last["point"])
        worst = max(worst, float(np.linalg.norm(np.cross(offset, last["direction"]))))
    return worst


def test_every_planar_robot_assembles_with_three_dof_in_the_plane() -> None:
    """2T1R: three planar legs (all R axes vertical, P directions horizontal) on a
    platform moving in its plane: DOF 3, motion 2T1R, flags vx vy wz; every
    actuation the library calls valid holds the platform."""
    designs = list(pl.iter_documents(ROOT / "sym_2T1R"))
    assert len(designs) == 14
    for _, document in designs:
        found = analysed(document)
        assert (found.dof, found.motion, tuple(found.ee_flags)) == (3, "2T1R", (1, 1, 0, 0, 0, 1))
        assert document["metadata"]["parroblib"]["rank_loss"] == 0
        assert closure_error(document, robot(document["metadata"]["parroblib"]["robot"])) < 1e-9


def test_a_translational_3prrr_is_held_by_its_three_prismatic_actuators() -> None:
    """P3PRRR1G4P7: three P-RRR legs, each P tilted inward on a cone and its RRR
    parallel to it, so each leg generates the Schoenflies group of its direction;
    three non-parallel directions leave the translations: 3T0R, DOF 3, rank loss 0."""
    [(position, document)] = documents("P3PRRR1G4P7")
    assert position.endswith("#A1")
    found = analysed(document)
    assert (found.dof, found.motion, found.singular) == (3, "3T0R", False)
    assert tuple(found.ee_flags) == (1, 1, 1, 0, 0, 0)
    assert found.actuation["holds_end_effector"] is True
    groups = [
        pl.leg_groups(np.array([j["axis"]["direction"] for j in leg["joints"]]))
        for leg in document["legs"]
    ]
    assert groups == [(1, 1, 1, 1)] * 3


def test_all_vertical_axes_leave_a_schoenflies_motion_and_the_rank_loss_the_library_lists() -> None:
    """P3PRRR1G1P1: every P and R axis vertical, so all three legs generate the same
    Schoenflies group X(z): 3T1R with DOF 4, and three actuators cannot hold a
    4-DOF platform (the library's rank loss is 2)."""
    [(_, document)] = documents("P3PRRR1G1P1")
    assert document["metadata"]["parroblib"]["rank_loss"] == 2
    found = analysed(document)
    assert (found.dof, found.motion) == (4, "3T1R")
    assert found.actuation["holds_end_effector"] is False


def test_a_listed_translational_3puu_is_found_schoenflies() -> None:
    """P3PRRRR1G3P1 (listed 3T0R, rank loss 0): P-U-U legs whose first and last
    revolute axes are all vertical (groups 1-2-3-3-2, P1). Each leg's constraint is
    a couple normal to the vertical, so the three couples leave the rotation about
    the vertical free: Schoenflies 3T1R, DOF 4. ParRobLib's model enforces all six
    closure components and cannot see that rotation; the catalogue can."""
    [(_, document)] = documents("P3PRRRR1G3P1")
    found = analysed(document)
    assert (found.dof, found.motion) == (4, "3T1R")
    assert found.motion_qualifier is not None
    assert tuple(found.ee_flags) == (1, 1, 1, 0, 0, 1)


def test_an_actuation_singular_at_the_first_configuration_is_assembled_where_it_holds() -> None:
    """P4RRRRR6G3P1 (3T1R, four R-R-R-R-R legs, groups 1-1-2-2-2): the first regular
    closed configuration is an actuation singularity of A4 (the fourth joints of
    the planar 3R part), where holding them leaves the platform a motion; at the
    next regular one it holds, so the actuation holds generically, as the library's
    rank loss 0 says. A1 and A2 (the first two axes, rank loss 3) hold at none:
    their documents keep the first configuration, which A3 shares."""
    found = {
        d["metadata"]["parroblib"]["actuation"]: (d, analysed(d))
        for _, d in documents("P4RRRRR6G3P1")
    }
    assert {a: (m.motion, m.actuation["holds_end_effector"]) for a, (_, m) in found.items()} == {
        1: ("3T1R", False),
        2: ("3T1R", False),
        3: ("3T1R", True),
        4: ("3T1R", True),
    }
    joints = {
        a: [j["axis"] for leg in d["legs"] for j in leg["joints"]] for a, (d, _) in found.items()
    }
    assert joints[1] == joints[2] == joints[3] != joints[4]
    # at A3's configuration, A4 does not hold: the one the retry stepped past
    at_first = json.loads(json.dumps(found[3][0]))
    for leg in at_first["legs"]:
        for k, joint in enumerate(leg["joints"]):
            joint.pop("actuated", None)
            if k == 3:
                joint["actuated"] = True
    assert analysed(at_first).actuation["holds_end_effector"] is False


def test_a_robot_is_assembled_in_the_operation_mode_where_its_platform_moves_most(
    legs: dict[str, object],
) -> None:
    """P6PRRRRR2G8P5 (3T3R, six P-R-R-R-R-R legs, groups 1-2-3-3-4-4, pairs at base
    and platform): its first regular closed configuration lies in a mode where the
    platform moves in four directions only (3T1R) with two idle motions, DOF 6
    there too, the finite check confirming it. Other starts close in the 3T3R mode
    the library lists, and the design is assembled there."""
    found = robot("P6PRRRRR2G8P5")
    check = pl._Regular(found, MobilityOptions())
    configurations = pl.closed_configurations(
        found, legs[found.leg_chain], "", pl.Dimensions(), accept=check
    )
    next(assembly for accepted, _, _, assembly in configurations if accepted)
    assert check.last is not None
    assert (check.last.dof, check.last.dom, check.last.motion) == (6, 4, "3T1R")
    [(_, document)] = documents("P6PRRRRR2G8P5")
    mobility = analysed(document)
    assert (mobility.dof, mobility.dom, mobility.motion, mobility.singular) == (6, 6, "3T3R", False)
    assert mobility.actuation["holds_end_effector"] is True  # rank loss 0


def test_the_mode_where_the_platform_moves_most_may_have_another_dof() -> None:
    """P4PRRRR7G3P2 (3T1R): its first regular configuration has DOF 5 and moves the
    platform along one line (1T0R, four idle motions); the next ones have DOF 4
    and the Schoenflies motion the library lists, where it is assembled. The
    library's rank loss 1 for A1 holds there too: the actuators do not hold it."""
    [(_, document)] = documents("P4PRRRR7G3P2")
    mobility = analysed(document)
    assert (mobility.dof, mobility.dom, mobility.motion) == (4, 4, "3T1R")
    assert mobility.actuation["holds_end_effector"] is False


def test_the_same_robot_gives_the_same_bytes() -> None:
    first = documents("P3RRR1G1P1")
    again = documents("P3RRR1G1P1")
    assert first == again
    assert len(first) == 2


def test_a_robot_whose_leg_is_not_in_serroblib_is_reported_not_stored(tmp_path: Path) -> None:
    folder = tmp_path / "sym_3T0R"
    folder.mkdir()
    (folder / "sym_3T0R_list.csv").write_text(
        "Name;Beinkette;Gelenkgruppen\nP3PRRR9G1P1;S4PRRR9;1-1-1-1\nP3PRRR1G4P7;S4PRRR1;1-1-1-1\n"
    )
    errors: list[tuple[str, InputFormatError]] = []
    read = list(pl.iter_documents(folder, on_error=lambda p, e: errors.append((p, e))))
    assert [d["metadata"]["parroblib"]["robot"] for _, d in read] == ["P3PRRR1G4P7"]
    [(position, error)] = errors
    assert position.endswith("sym_3T0R_list.csv:2")
    assert "S4PRRR9 is not in the SerRobLib tables" in str(error)
    with pytest.raises(pl.AssemblyError):
        list(pl.iter_documents(folder))


# ---------------------------------------------------------------------------
# Import


def import_json(*args: str | Path) -> dict[str, object]:
    import json

    result = CliRunner().invoke(
        app, [str(a) for a in args] + ["--json"], env={"MANIPCAT_FINITE_CHECK": "false"}
    )
    assert result.exit_code in (0, 2), result.output
    report: dict[str, object] = json.loads(result.stdout.splitlines()[-1])
    return report


def test_import_stores_each_actuation_with_the_library_s_metadata(
    new_database: DatabaseFactory, tmp_path: Path
) -> None:
    """``manipcat import --format parroblib`` on a family folder and on a motion-type
    folder with an unbuildable robot: one design per actuation, the unbuildable
    robot reported at its list line, on SQLite and PostgreSQL."""
    url = new_database()
    family = ROOT / "sym_3T0R" / "P3PRRR1"
    report = import_json("import", family, "--format", "parroblib", "--database-url", url)
    assert (report["stored"], report["failed"]) == (5, 0)
    engine = make_engine(url)
    try:
        stored = {r.name: r for r in Repository(engine).iter_all()}
    finally:
        engine.dispose()
    assert sorted(stored) == [
        "P3PRRR1G1P1A1",
        "P3PRRR1G2P2A1",
        "P3PRRR1G3P3A1",
        "P3PRRR1G4P7A1",
        "P3PRRR1G9P7A1",
    ]
    held = stored["P3PRRR1G4P7A1"]
    info = held.document["metadata"]["parroblib"]
    assert (info["motion"], info["leg_chain"], info["rank_loss"]) == ("3T0R", "S4PRRR1", 0)
    assert (info["base_coupling"], info["platform_coupling"]) == ("G4", "P7")
    assert held.analysis["notation"] == "3-_P_RRR"  # the actuated P underlined
    assert (held.analysis["dof"], held.analysis["motion"]) == (3, "3T0R")
    assert held.analysis["actuation"]["holds_end_effector"] is True
    vertical = stored["P3PRRR1G1P1A1"].analysis
    assert (vertical["dof"], vertical["motion"]) == (4, "3T1R")
    # the provenance a stored ParRobLib design keeps (DESIGN.md section 10)
    source = held.source
    assert isinstance(source, dict)
    assert source["position"].endswith("sym_3T0R_list.csv:5#A1")
    assert {k: v for k, v in source.items() if k != "position"} == {
        "library": "parroblib",
        "robot": "P3PRRR1G4P7",
        "actuation": 1,
        "leg": "S4PRRR1",
        "motion_folder": "3T0R",
        "rank_loss": 0,
    }
    with serving(Settings(database_url=url)) as base, httpx.Client(base_url=base) as http:
        answer = http.get(f"/designs/{held.id}")
        assert answer.status_code == 200, answer.text
        assert answer.json()["source"] == source

    folder = tmp_path / "sym_3T0R"
    folder.mkdir()
    (folder / "sym_3T0R_list.csv").write_text(
        "Name;Beinkette;Gelenkgruppen\nP3PRRR9G1P1;S4PRRR9;1-1-1-1\n"
    )
    again = import_json(
        "import", folder, "--format", "parroblib", "--mode", "per-item", "--database-url", url
    )
    assert (again["stored"], again["failed"]) == (0, 1)
    [error] = again["errors"]
    assert error["position"].endswith("sym_3T0R_list.csv:2")
    assert "S4PRRR9 is not in the SerRobLib tables" in error["message"]


def test_a_pool_of_processes_builds_the_same_designs_in_the_same_order() -> None:
    alone = list(pl.iter_documents(ROOT / "sym_2T1R", workers=1))
    pooled = list(pl.iter_documents(ROOT / "sym_2T1R", workers=2))
    assert pooled == alone
    assert [p.rsplit(":", 1)[1] for p, _ in alone][:4] == ["2#A1", "2#A2", "3#A1", "3#A2"]


def test_the_agreement_report_names_the_library_s_planar_actuations_that_cannot_hold(
    new_database: DatabaseFactory,
) -> None:
    """The 2T1R folder: every motion is the folder's, and two actuations the library
    calls valid cannot hold the platform: the revolute joint of R-P-P and of P-R-P
    legs held, each leg keeps its two prismatic joints, so the platform still
    translates in its plane."""
    import json

    url = new_database()
    report = import_json(
        "import", ROOT / "sym_2T1R", "--format", "parroblib", "--database-url", url
    )
    assert report["stored"] == 14
    result = CliRunner().invoke(
        app, ["report", "--parroblib", "--format", "md", "--database-url", url]
    )
    assert result.exit_code == 0, result.output
    assert "| 2T1R | 14 | 14 | 0 | 0 | 0 | 0 of 0 | 12 of 14 |" in result.stdout
    section = result.stdout.split("## Actuation against the rank loss (2)")[1]
    assert "P3PRP1G1P1A2" in section
    assert "P3RPP1G1P1A1" in section
    as_json = CliRunner().invoke(
        app, ["report", "--parroblib", "--format", "json", "--database-url", url]
    )
    found = json.loads(as_json.stdout)
    assert found["summary"]["2T1R"]["actuation disagrees"] == 2
    assert {d["actuation_name"] for d in found["disagreements"]} == {"P3PRP1G1P1A2", "P3RPP1G1P1A1"}
    page = CliRunner().invoke(
        app, ["report", "--parroblib", "--format", "html", "--database-url", url]
    )
    assert page.exit_code == 0, page.output
    assert page.stdout.count("<svg") == 2  # each disagreeing design's composition
    assert "P3RPP1G1P1A1" in page.stdout
