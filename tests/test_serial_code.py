"""The serial topology code: counts, encoding of known arms, decode/encode round trip."""

from __future__ import annotations

import json
import multiprocessing
from concurrent.futures import ProcessPoolExecutor

import pytest
from typer.testing import CliRunner

from catalog.cli import app
from catalog.errors import CodeError
from catalog.isomorphism import design_key, match
from catalog.model import parse_design
from catalog.topology.constraints import annotate
from catalog.topology.graph import composition_graph
from catalog.topology.serial_code import (
    SerialCode,
    code_counts,
    decode,
    encode,
    enumerate_codes,
)


def round_trip(code: SerialCode) -> tuple[SerialCode | None, str, str]:
    """Decode ``code``, then encode the design again and key it (a self-check).

    Returns the code encoded from the decoded design (equal to ``code`` when the
    decoded geometry has exactly the coded relations), the design's topology key
    and its composition key without actuation.
    """
    design = decode(code, verify=False)
    annotations = annotate(design)
    return (
        encode(design, annotations),
        design_key(design, "topology", annotations=annotations),
        design_key(design, "composition", actuation=False),
    )


def chain(types: str, axes: list[tuple[list[float], list[float] | None]]) -> dict:
    joints = []
    n = len(types)
    for i, (t, (d, p)) in enumerate(zip(types, axes, strict=True), start=1):
        axis = {"direction": d} if p is None else {"direction": d, "point": p}
        joints.append(
            {
                "id": f"J{i}",
                "type": t,
                "links": ["base" if i == 1 else f"L{i - 1}", "ee" if i == n else f"L{i}"],
                "axis": axis,
            }
        )
    return {"name": types, "base": "base", "end_effector": "ee", "joints": joints}


def test_six_joint_counts_match_hand_count():
    # x0: C(6,0)+C(6,1)+C(6,2)+C(6,3) = 1+6+15+20 = 42 words with at most 3 P joints.
    # x1: 2^5 = 32 (the paper prints 31); x2: 3^5 = 243; raw = 42*32*243 = 326592.
    counts = code_counts(6)
    assert counts == {
        "joints": 6,
        "x0_values": 42,
        "x1_values": 32,
        "x2_values": 243,
        "raw": 326592,
        "distinct": 44064,
    }
    assert counts["raw"] == 42 * 32 * 243


def test_enumeration_yields_exactly_the_counted_distinct_codes():
    codes = list(enumerate_codes(6))
    assert len(codes) == 44064
    assert len(set(codes)) == 44064
    assert all(not c.problems() for c in codes)


@pytest.mark.parametrize(
    ("n", "distinct"),
    [
        # n=1: R or P, no pairs.
        (1, 2),
        # n=2: RR 6, RP 3, PR 3, PP 2 (perpendicular or general) = 14.
        (2, 14),
        # n=3 (all words allowed): RRR 36, RRP 18, RPR 9, PRR 18, RPP 6, PRP 9, PPR 6, PPP 4
        (3, 36 + 18 + 9 + 18 + 6 + 9 + 6 + 4),
    ],
)
def test_small_counts_by_hand(n: int, distinct: int):
    assert code_counts(n)["distinct"] == distinct
    assert sum(1 for _ in enumerate_codes(n)) == distinct


def test_cli_prints_the_counts():
    result = CliRunner().invoke(app, ["enumerate", "serial", "--joints", "6", "--count", "--json"])
    assert result.exit_code == 0, result.output
    data = json.loads(result.stdout)
    assert data["x0_values"] == 42
    assert data["x1_values"] == 32
    assert data["x2_values"] == 243
    assert data["raw"] == 326592
    assert data["distinct"] == 44064


@pytest.mark.slow
def test_every_six_joint_code_round_trips_and_is_its_own_topology_class():
    """All 44 064 codes: decode then encode gives the code back, and the engine's keys
    put their graphs into 44 064 topology classes and 42 composition classes.

    Encoding derives the relations from the decoded geometry, so the round trip also
    checks that the geometry has exactly the coded relations and no other set. Keys
    that differ prove different classes; the composition buckets are confirmed with
    VF2 below.
    """
    codes = list(enumerate_codes(6))
    with ProcessPoolExecutor(2, mp_context=multiprocessing.get_context("spawn")) as pool:
        results = list(pool.map(round_trip, codes, chunksize=1000))
    mismatches = [(c, r[0]) for c, r in zip(codes, results, strict=True) if r[0] != c]
    assert mismatches == []
    topology_keys = {r[1] for r in results}
    assert len(topology_keys) == 44064
    buckets: dict[str, set[int]] = {}
    for code, (_, _, composition_key) in zip(codes, results, strict=True):
        buckets.setdefault(composition_key, set()).add(code.x0)
    assert len(buckets) == 42
    assert all(len(words) == 1 for words in buckets.values())  # one joint-type word each
    # confirm each composition bucket: two members with the same word are isomorphic
    for words in buckets.values():
        (x0,) = words
        members = [c for c in codes if c.x0 == x0][:2]
        if len(members) == 2:
            graphs = [composition_graph(decode(c, verify=False), actuation=False) for c in members]
            assert match(graphs[0], graphs[1]) is not None


def test_decoded_relations_equal_the_coded_situations():
    for code in list(enumerate_codes(4))[::7]:
        design = decode(code)
        ann = annotate(design)
        for i in range(2, code.n + 1):
            assert ann.relation(f"J{i - 1}", f"J{i}") == code.situation(i)
        # the only sets are those the adjacent relations imply: runs of consecutive joints
        for s in ann.sets:
            members = sorted(int(a[1:]) for a in s.axes)
            assert members == list(range(members[0], members[-1] + 1))


def test_puma_like_wrist_is_a_concurrent_set_in_x3():
    # RRRRRR: J1 vertical, J2 perpendicular-intersecting J1, J3 parallel to J2,
    # J4 perpendicular to J3, J5 and J6 through one wrist centre with J4 (wrist bent).
    c = [0.2, 0.5, 0.6]
    doc = chain(
        "RRRRRR",
        [
            ([0, 0, 1], [0, 0, 0]),
            ([0, 1, 0], [0, 0, 0.3]),
            ([0, 1, 0], [0.4, 0, 0.3]),
            ([0, 0, 1], c),
            ([1, 0, 0], c),
            ([0, 0.6, 0.8], c),
        ],
    )
    design = parse_design(doc)
    code = encode(design)
    assert code is not None
    assert code.types() == "RRRRRR"
    assert code.situation(2) == "perpendicular-intersecting"
    assert code.situation(3) == "parallel"
    assert code.situation(4) == "perpendicular"
    assert code.situation(5) == "perpendicular-intersecting"
    assert code.situation(6) == "perpendicular-intersecting"
    assert code.concurrent() == [4, 5, 6]
    # J1 and J4 are both vertical: a parallel set that no adjacent pair implies
    assert code.parallel() == [1, 4]
    assert code.partial is False
    again = decode(code)
    assert encode(again) == code


def test_non_adjacent_parallel_set_goes_to_x4():
    # J1 parallel to J3 across a perpendicular J2: not implied by the adjacent pairs.
    design = parse_design(
        chain(
            "RRR",
            [([0, 0, 1], [0, 0, 0]), ([1, 0, 0], [0, 0.5, 0.2]), ([0, 0, 1], [0.7, 0.3, 0])],
        )
    )
    code = encode(design)
    assert code is not None
    assert code.situation(2) == "perpendicular"
    assert code.situation(3) == "perpendicular"
    assert code.parallel() == [1, 3]
    assert encode(decode(code)) == code


def test_run_of_parallel_axes_is_implied_not_in_x4():
    # planar 3R: three parallel axes, each pair adjacent-parallel: x4 stays 0.
    design = parse_design(
        chain("RRR", [([0, 0, 1], [0, 0, 0]), ([0, 0, 1], [1, 0, 0]), ([0, 0, 1], [1, 1, 0])])
    )
    code = encode(design)
    assert code == SerialCode(3, 0b111, 0, 0)


def test_prismatic_pairs_compare_by_direction():
    # P then R: the P direction only matters; the R axis placed anywhere.
    design = parse_design(
        chain("PRP", [([0, 0, 1], None), ([0, 0, 1], [0.2, 0.1, 0]), ([1, 0, 0], None)])
    )
    code = encode(design)
    assert code is not None
    assert code.x0 == 0b010
    assert code.x1 == 0
    assert code.situation(2) == "parallel"
    assert code.situation(3) == "perpendicular"


def test_two_concurrent_sets_make_the_code_partial():
    # two separate spherical groups of three axes: x3 holds one of them only
    a, b = [0.0, 0.0, 0.0], [2.0, 0.0, 0.0]
    design = parse_design(
        chain(
            "RRRRRR",
            [
                ([0, 0, 1], a),
                ([0, 1, 0], a),
                ([1, 0, 0], a),
                ([0.3, 0.4, 0.866], b),
                ([0.9, -0.2, 0.1], b),
                ([0.1, 0.9, -0.3], b),
            ],
        )
    )
    code = encode(design)
    assert code is not None
    assert code.partial is True
    assert code.concurrent() in ([1, 2, 3], [4, 5, 6])


@pytest.mark.parametrize(
    ("code", "fragment"),
    [
        (SerialCode(2, 0b01, 0b1, 0), "intersection bit means nothing"),
        (SerialCode(2, 0b00, 0, 0b00), "two consecutive parallel P joints"),
        (SerialCode(2, 0b11, 0, 0b11), "orientation bits 11"),
        (SerialCode(3, 0b111, 0, 0, x3=0b001), "single joint"),
        (SerialCode(3, 0b101, 0, 0b1010, x3=0b011), "prismatic joint has no location"),
        (SerialCode(3, 0b1000, 0, 0), "does not fit"),
        (SerialCode(0, 0, 0, 0), "out of range"),
    ],
)
def test_meaningless_codes_are_refused(code: SerialCode, fragment: str):
    with pytest.raises(CodeError, match=fragment):
        decode(code)


def test_contradictory_code_cannot_be_realised():
    # J1 and J2 coaxial (parallel + intersecting), yet J1, J2 concurrent with J3 while
    # J2-J3 do not intersect: impossible, since J3 passes through a point of J2's line.
    code = SerialCode(3, 0b111, 0b01, 0b1000, x3=0b111)
    with pytest.raises(CodeError, match="cannot be realised"):
        decode(code)


def test_decode_is_deterministic():
    code = SerialCode(4, 0b1111, 0b101, 0b010010)
    a, b = decode(code), decode(code)
    assert a == b


def test_code_decode_cli_prints_a_design_that_encodes_back():
    result = CliRunner().invoke(app, ["code", "decode", "3", "7", "1", "6", "--json"])
    assert result.exit_code == 0, result.output
    design = parse_design(json.loads(result.stdout))
    assert encode(design) == SerialCode(3, 7, 1, 6)


def test_non_serial_designs_have_no_code():
    design = parse_design({"name": "3-RRR", "notation": "3-RRR"})
    assert encode(design) is None


def test_a_code_counts_its_prismatic_joints() -> None:
    """x0 holds a 1 per revolute joint: 0b01110 of five joints is P-R-R-R-P."""
    code = SerialCode(5, 0b01110, 0, 0, 0, 0)
    assert code.types() == "PRRRP"
    assert code.prismatic == 2
    assert SerialCode(4, 0b1111, 0, 0, 0, 0).prismatic == 0
