"""The 3-D scene of a design (catalog.scene) and its route, GET /designs/{id}/scene."""

from __future__ import annotations

import math
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import httpx
import numpy as np
import pytest
import yaml
from servers import serving

from catalog.errors import DesignError
from catalog.io.documents import load_design
from catalog.model import Design
from catalog.scene import AXIS_HALF_LENGTH, STEP, STEPS, NoGeometryError, design_scene
from catalog.settings import Settings

SEEDS = Path(__file__).resolve().parents[1] / "seeds"


def seed(stem: str) -> Design:
    return load_design(yaml.safe_load((SEEDS / f"{stem}.yaml").read_text(encoding="utf-8")))


@pytest.fixture(scope="module")
def prrr() -> dict[str, Any]:
    return design_scene(seed("fig3b_3prrr_translational"))


def axes_by_id(scene: dict[str, Any]) -> dict[str, dict[str, Any]]:
    return {a["id"]: a for j in scene["joints"] for a in j["axes"]}


def test_the_3prrr_has_its_twelve_axes_where_the_document_puts_them(prrr: dict[str, Any]):
    axes = axes_by_id(prrr)
    assert prrr["axes"] == [f"{leg}.J{k}" for leg in "ABC" for k in (1, 2, 3, 4)]
    assert len(axes) == 12
    # leg A as written; legs B and C turned by 120 and 240 degrees about (1, 1, 1), which
    # takes (x, y, z) to (z, x, y) and then to (y, z, x)
    assert axes["A.J2"]["point"] == [0.25, -0.1, 0.02]
    assert axes["B.J2"]["point"] == pytest.approx([0.02, 0.25, -0.1], abs=1e-6)
    assert axes["C.J4"]["point"] == pytest.approx([0.18, 0.33, 0.25], abs=1e-6)
    for leg, direction in zip("ABC", ([1, 0, 0], [0, 1, 0], [0, 0, 1]), strict=True):
        for k in (1, 2, 3, 4):
            assert axes[f"{leg}.J{k}"]["direction"] == pytest.approx(direction, abs=1e-6)
    # the actuated prismatic joints: a direction only, drawn a quarter of the length
    # scale back from the carriage's revolute axis
    p = axes["A.J1"]
    assert (p["kind"], p["located"], p["actuated"]) == ("P", False, True)
    assert p["point"] == pytest.approx([0.25 - 0.25 * prrr["scale"], -0.1, 0.02], abs=1e-6)
    assert [a["actuated"] for a in axes.values()].count(True) == 3
    assert prrr["axis_half_length"] == pytest.approx(AXIS_HALF_LENGTH * prrr["scale"], abs=1e-6)
    joints = {j["id"]: j for j in prrr["joints"]}
    assert [joints[f"{leg}.J1"]["leg"] for leg in "ABC"] == [0, 1, 2]
    assert [leg["label"] for leg in prrr["legs"]] == ["A", "B", "C"]


def test_links_join_consecutive_joints_and_outline_base_and_platform(prrr: dict[str, Any]):
    links = {link["id"]: link for link in prrr["links"]}
    assert len(links) == 11  # base, platform and three links in each of three legs
    assert links["A.L2"]["points"] == [[0.25, -0.1, 0.02], [0.25, 0.06, 0.21]]
    assert not links["A.L2"]["closed"]
    assert links["A.L2"]["leg"] == 0
    platform = links["platform"]
    assert (platform["role"], platform["closed"], platform["leg"]) == ("ee", True, None)
    # the legs' last axis points: (0.25, 0.18, 0.33) and its two turned copies
    expected = {(0.25, 0.18, 0.33), (0.33, 0.25, 0.18), (0.18, 0.33, 0.25)}
    assert {tuple(round(c, 6) for c in p) for p in platform["points"]} == expected
    base = links["base"]
    assert (base["role"], base["closed"], len(base["points"])) == ("base", True, 3)


def test_relations_name_the_axes_they_involve(prrr: dict[str, Any]):
    relations = prrr["relations"]
    # per leg: its four parallel axes give 6 parallel pairs of adjacent axes ... but
    # only the pairs sharing a link are adjacent: J1-J2, J2-J3, J3-J4 (3 per leg); the
    # three P joints share the base (3 perpendicular pairs), the three last R axes the
    # platform (3 perpendicular pairs): 9 + 3 + 3 = 15 pairs
    pairs = [r for r in relations if r["kind"] == "pair"]
    assert len(pairs) == 15
    first = pairs[0]
    assert (first["relation"], first["axes"], first["joints"]) == (
        "parallel",
        ["A.J1", "A.J2"],
        ["A.J1", "A.J2"],
    )
    perpendicular = {tuple(r["axes"]) for r in pairs if r["relation"] == "perpendicular"}
    assert {("A.J1", "B.J1"), ("A.J4", "B.J4")} <= perpendicular
    sets = [r for r in relations if r["kind"] == "set"]
    # each leg's four axes are one parallel set (declared for leg A)
    leg_sets = [r for r in sets if r["relation"] == "parallel" and len(r["axes"]) == 4]
    assert sorted(tuple(r["axes"]) for r in leg_sets) == [
        tuple(f"{leg}.J{k}" for k in (1, 2, 3, 4)) for leg in "ABC"
    ]


def test_each_actuator_alone_translates_the_platform_along_its_own_direction(
    prrr: dict[str, Any],
):
    motion = prrr["motion"]
    assert motion["dof_instantaneous"] == 3
    modes = motion["modes"]
    assert [m["label"].split()[0] for m in modes] == ["A.J1", "B.J1", "C.J1"]
    index = {name: i for i, name in enumerate(prrr["axes"])}
    platform = [link["role"] for link in prrr["links"]].index("ee")
    for k, (mode, actuator) in enumerate(zip(modes, ("A.J1", "B.J1", "C.J1"), strict=True)):
        assert mode["actuated"]
        rates = mode["rates"]
        # the other actuators are held; the driving slider moves
        held = [rates[index[a]] for a in ("A.J1", "B.J1", "C.J1") if a != actuator]
        assert held == [0.0, 0.0]
        drive = rates[index[actuator]]
        assert drive > 0
        # a translational design: the platform moves as the slider does, along its axis
        v = [0.0, 0.0, 0.0]
        v[k] = drive
        assert mode["ee_twist"]["v"] == pytest.approx(v, abs=1e-6)
        assert mode["ee_twist"]["w"] == pytest.approx([0, 0, 0], abs=1e-6)
        frames = mode["frames"]
        # the legs start close to stretched: beyond about half a millimetre the slider
        # cannot push the platform on with the other two held, so the motion is followed
        # all the way on one side only
        assert mode["start"] == STEPS
        assert STEPS + 2 <= len(frames) <= 2 * STEPS + 1
        assert frames[mode["start"]]["s"] == 0.0
        assert frames[0]["s"] == pytest.approx(-STEPS * STEP * prrr["scale"], abs=1e-6)
        start = np.array(frames[mode["start"]]["links"][platform])
        moved = 0.0
        for frame in frames:
            corners = np.array(frame["links"][platform])
            shift = corners - start
            # a pure translation: every corner of the platform moves by one vector,
            # along the driving slider's direction
            assert np.allclose(shift, shift[0], atol=1e-5)
            off_axis = np.delete(shift[0], k)
            assert np.allclose(off_axis, 0.0, atol=2e-4)
            moved = max(moved, abs(float(shift[0][k])))
            # every axis keeps its direction (nothing rotates off the leg's direction)
            dirs = np.array(frame["axes"])[:, 3:]
            assert np.allclose(np.linalg.norm(dirs, axis=1), 1.0, atol=1e-5)
            assert np.allclose(dirs[index["A.J3"]], [1, 0, 0], atol=1e-5)
        assert moved > 1e-2  # visibly: more than a centimetre
        # the held sliders do not move
        for frame in frames:
            assert [frame["q"][index[a]] for a in ("A.J1", "B.J1", "C.J1") if a != actuator] == [
                0.0,
                0.0,
            ]


def test_frames_close_the_loops_of_the_delta():
    scene = design_scene(seed("delta_clavel"))
    assert len(scene["axes"]) == 21
    mode = scene["motion"]["modes"][0]
    joints = {j["id"]: n for n, j in enumerate(scene["joints"])}
    links = {link["id"]: n for n, link in enumerate(scene["links"])}
    for frame in mode["frames"]:
        # the rod of a parallelogram keeps its length (0.6 m between its two axes)
        rod = frame["links"][links["A.rod1"]]
        assert math.dist(*rod) == pytest.approx(
            math.dist(*scene["links"][links["A.rod1"]]["points"]), abs=1e-5
        )
        # the joint A.J7 on the platform moves with the platform
        p7 = frame["points"][joints["A.J7"]]
        assert p7 in frame["links"][links["platform"]]


def test_spherical_and_universal_joints_have_their_centres():
    scene = design_scene(seed("gough_stewart_6ups"))
    joints = {j["id"]: j for j in scene["joints"]}
    u, s = joints["A.J1"], joints["A.J3"]
    assert (u["type"], s["type"]) == ("U", "S")
    assert [a["id"] for a in u["axes"]] == ["A.J1#1", "A.J1#2"]
    assert [a["id"] for a in s["axes"]] == ["A.J3#1", "A.J3#2", "A.J3#3"]
    assert (u["centre"], s["centre"]) == (u["point"], s["point"])
    for a in s["axes"]:
        assert a["point"] == s["centre"]
    # six legs of U P S: 2 + 1 + 3 elementary axes each
    assert len(scene["axes"]) == 36
    assert len(scene["motion"]["modes"]) == 6


def test_a_design_without_geometry_is_refused_by_name():
    design = load_design(
        {"format": "manipcat/1", "name": "3-RRR, no geometry", "notation": "3-_R_RR"}
    )
    with pytest.raises(NoGeometryError, match="3-RRR, no geometry") as caught:
        design_scene(design)
    assert isinstance(caught.value, DesignError)
    assert caught.value.problems[0].field == "joints"


@pytest.fixture(scope="module")
def api(tmp_path_factory: pytest.TempPathFactory) -> Iterator[httpx.Client]:
    database = tmp_path_factory.mktemp("scene") / "catalog.db"
    settings = Settings(database_url=f"sqlite:///{database}", finite_check=False)
    with serving(settings) as url, httpx.Client(base_url=url, timeout=60) as client:
        yield client


def test_the_route_returns_the_scene_of_a_stored_design(api: httpx.Client):
    items = api.get("/designs", params={"q": "Delta robot", "limit": 100}).json()["items"]
    delta = next(d for d in items if d["name"] == "Delta robot (Clavel)")
    answer = api.get(f"/designs/{delta['id']}/scene")
    assert answer.status_code == 200, answer.text
    scene = answer.json()
    assert scene == design_scene(seed("delta_clavel"))
    assert api.get("/designs/no-such-design/scene").status_code == 404


def test_the_route_refuses_a_design_without_geometry(api: httpx.Client):
    stored = api.post(
        "/designs",
        json={"format": "manipcat/1", "name": "3-RRR sketch", "notation": "3-_R_RR"},
    )
    assert stored.status_code in (200, 201), stored.text
    answer = api.get(f"/designs/{stored.json()['id']}/scene")
    assert answer.status_code == 422
    assert answer.headers["content-type"].startswith("application/problem+json")
    assert "3-RRR sketch" in answer.json()["detail"]
