"""Budgets and limits of the expensive paths, and the parallel and concurrent sets in
time that grows with what they find.

- comparison: every step checks its deadline; the axis invariants, the similarity and
  the search for congruent axes no longer grow past the budget;
- serial codes: counted without listing them, the listing stopped by a budget;
- classification reports: pieces of text, designs built only for the diagrams, a
  limit on the number of designs;
- parallel and concurrent sets: the same sets as comparing everything with everything
  (the former algorithms are kept below as the reference), with work that grows with
  the crossings found rather than with their square.
"""

from __future__ import annotations

import itertools
import json
import math
import random
import time
import tracemalloc
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import networkx as nx
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from catalog import geometry
from catalog import isomorphism as iso
from catalog.analysis import analyze
from catalog.classify import iter_report, report
from catalog.cli import app
from catalog.errors import DesignError, LimitExceededError, TimeBudgetExceededError
from catalog.geometry import Tolerance
from catalog.io.documents import load_design, read_designs, read_documents
from catalog.model import Design, canonical_json, design_dict, parse_design
from catalog.topology.constraints import annotate, axis_elements
from catalog.topology.serial_code import code_counts, enumerate_codes

SEEDS = Path(__file__).resolve().parents[1] / "seeds"
STEMS = sorted(p.stem for p in SEEDS.glob("*.yaml"))
NO_POINTS = np.zeros((0, 3))


def seed(stem: str) -> Design:
    return next(read_designs(SEEDS / f"{stem}.yaml"))


def chain(directions: Any, points: Any, name: str = "chain", prefix: str = "J") -> Design:
    """A serial chain of R joints along the given axes."""
    n = len(directions)
    joints = [
        {
            "id": f"{prefix}{i}",
            "type": "R",
            "links": ["base" if i == 1 else f"L{i - 1}", "ee" if i == n else f"L{i}"],
            "axis": {"direction": [float(c) for c in d], "point": [float(c) for c in p]},
        }
        for i, (d, p) in enumerate(zip(directions, points, strict=True), start=1)
    ]
    return parse_design({"name": name, "base": "base", "end_effector": "ee", "joints": joints})


def random_chain(n: int, salt: int) -> Design:
    rng = np.random.default_rng(salt)
    return chain(rng.normal(size=(n, 3)), rng.normal(size=(n, 3)), f"random {n}")


def rotation(salt: int) -> np.ndarray:
    q, _ = np.linalg.qr(np.random.default_rng(salt).normal(size=(3, 3)))
    return q * np.sign(np.linalg.det(q))


def moved(design: Design, salt: int = 3, scale: float = 1.0, mirror: bool = False) -> Design:
    """The design under a rigid motion (a scale, a reflection) of every axis and centre."""
    r = rotation(salt) @ (np.diag([-1.0, 1.0, 1.0]) if mirror else np.eye(3))
    t = np.random.default_rng(salt + 1).normal(size=3)
    data = design_dict(design)
    for j in data["joints"]:
        for axis in ([j["axis"]] if "axis" in j else []) + list(j.get("axes") or []):
            axis["direction"] = (r @ np.array(axis["direction"])).tolist()
            if "point" in axis:
                axis["point"] = (scale * (r @ np.array(axis["point"])) + t).tolist()
        if "centre" in j:
            j["centre"] = (scale * (r @ np.array(j["centre"])) + t).tolist()
    data["constraints"] = [c for c in data["constraints"] if c["relation"] != "metric"]
    data.pop("end_effector_point", None)
    return parse_design(data)


def renamed(design: Design, salt: int | None = None) -> Design:
    """The same design with other joint ids, its joints listed backwards; with
    ``salt``, its joints and links renamed at random and both lists shuffled."""
    data = design_dict(design)
    data["constraints"] = []
    if salt is None:
        data["joints"] = [{**j, "id": f"q{k}"} for k, j in enumerate(reversed(data["joints"]))]
        return parse_design(data)
    rng = random.Random(salt)
    ids = [j["id"] for j in data["joints"]] + [link["id"] for link in data["links"]]
    fresh = [f"n{k}" for k in range(len(ids))]
    rng.shuffle(fresh)
    rename = dict(zip(ids, fresh, strict=True))
    for j in data["joints"]:
        j["id"] = rename[j["id"]]
        j["links"] = [rename[x] for x in j["links"]]
    data["links"] = [{"id": rename[link["id"]]} for link in data["links"]]
    rng.shuffle(data["joints"])
    rng.shuffle(data["links"])
    data["base"] = rename[data["base"]]
    if data.get("end_effector"):
        data["end_effector"] = rename[data["end_effector"]]
    return parse_design(data)


# --- 1. comparison ------------------------------------------------------------------


@pytest.mark.parametrize("case", ["moved", "renamed", "other"])
def test_a_comparison_of_200_joint_chains_answers_or_stops_at_its_budget(case: str):
    a = random_chain(200, 1)
    b = {"moved": moved(a), "renamed": renamed(moved(a)), "other": random_chain(200, 2)}[case]
    start = time.perf_counter()
    try:
        result: dict[str, Any] | None = iso.compare(a, b, time_budget=0.5)
    except TimeBudgetExceededError:
        result = None
    # the point is that the budget stops it: 0.5 s asked, 5 s is generous
    assert time.perf_counter() - start < 5.0
    if result is not None:
        assert result["topology"]
        assert result["geometry"] is (case != "other")


def test_a_comparison_past_its_deadline_raises_instead_of_answering_in_part():
    design = seed("gough_stewart_6ups")
    with pytest.raises(TimeBudgetExceededError, match="the comparison ran past its time budget"):
        iso.compare(design, moved(design), time_budget=0.0)


def test_a_symmetric_parallel_design_renamed_is_found_congruent_within_the_budget():
    # 409 topology isomorphisms were tried in turn before; the angles between the
    # axes now rule out the ones that cannot make the axes congruent
    design = seed("gough_stewart_6ups")
    other = renamed(design, salt=1)
    result = iso.compare(design, other)
    assert result["topology"]
    assert result["geometry"]
    assert result["geometry_up_to_scale"]
    joints = result["mapping"]["joints"]
    assert sorted(joints) == sorted(j.id for j in design.joints)
    assert sorted(joints.values()) == sorted(j.id for j in other.joints)


def test_isomorphic_topologies_have_similarity_one():
    design = seed("puma560")
    result = iso.compare(design, renamed(design))
    assert result["topology"]
    assert (result["similarity"], result["similarity_method"]) == (1.0, "ged")


def test_the_bound_of_a_known_mapping_is_an_edit_path():
    """The similarity of graphs too large for the search is the cost of the edit path of
    a mapping: never below the exact edit distance, which small graphs check."""
    a, b = seed("fig2a_planar_four_bar"), seed("fig2b_spherical_four_bar")
    ga, gb = iso.topology_graph(a), iso.topology_graph(b)
    exact = nx.graph_edit_distance(ga, gb, node_match=iso._same_label, edge_match=iso._same_label)
    mapping = iso._isomorphism(iso.composition_graph(a), iso.composition_graph(b), None)
    assert mapping is not None
    bound = iso._edit_cost(ga, gb, mapping)
    assert exact is not None
    assert bound >= exact
    # identical names, nothing else known: the bound of the identity of names
    assert iso._edit_cost(ga, ga, {n: n for n in ga}) == 0
    big_a, big_b = random_chain(120, 4), random_chain(120, 5)
    ta, tb = iso.topology_graph(big_a), iso.topology_graph(big_b)
    size = sum(g.number_of_nodes() + g.number_of_edges() for g in (ta, tb))
    similarity, method = iso.similarity(ta, tb, 10.0)
    assert method == "ged-bounded"
    assert similarity == pytest.approx(1.0 - iso._edit_cost(ta, tb, {n: n for n in ta}) / size)


# the former mapping-free invariants, as the reference of the new ones


def reference_invariants(design: Design) -> tuple[np.ndarray, np.ndarray]:
    elements = axis_elements(design)
    dirs = [geometry.unit(np.asarray(e.direction)) for e in elements if e.kind != "point"]
    located = [e for e in elements if e.kind != "direction"]
    angles = sorted(
        float(np.arctan2(np.linalg.norm(geometry.cross(u, v)), abs(float(u @ v))))
        for i, u in enumerate(dirs)
        for v in dirs[i + 1 :]
    )
    distances = []
    for i, e in enumerate(located):
        for f in located[i + 1 :]:
            p, q = np.asarray(e.point, dtype=float), np.asarray(f.point, dtype=float)
            if e.kind == "line" and f.kind == "line":
                n1 = geometry.unit(np.asarray(e.direction))
                n2 = geometry.unit(np.asarray(f.direction))
                distances.append(
                    geometry.line_distance(n1, geometry.cross(p, n1), n2, geometry.cross(q, n2))
                )
            elif e.kind == "line" or f.kind == "line":
                line, point = (e, q) if e.kind == "line" else (f, p)
                n = geometry.unit(np.asarray(line.direction))
                base = np.asarray(line.point, dtype=float)
                distances.append(float(np.linalg.norm(geometry.cross(point - base, n))))
            else:
                distances.append(float(np.linalg.norm(p - q)))
    return np.array(angles), np.sort(np.array(distances))


def reference_invariants_agree(a: Design, b: Design, allow_scale: bool) -> bool:
    angles_a, dist_a = reference_invariants(a)
    angles_b, dist_b = reference_invariants(b)
    if angles_a.shape != angles_b.shape or dist_a.shape != dist_b.shape:
        return False
    tol = a.tolerance()
    if angles_a.size and float(np.max(np.abs(angles_a - angles_b))) > 1e3 * tol.angle:
        return False
    if dist_a.size:
        if allow_scale:
            top_a, top_b = float(dist_a[-1]), float(dist_b[-1])
            if top_a > tol.length and top_b > tol.length:
                dist_a, dist_b = dist_a / top_a, dist_b / top_b
            limit = 1e3 * tol.angle
        else:
            limit = 1e3 * tol.length
        if float(np.max(np.abs(dist_a - dist_b))) > limit:
            return False
    return True


def nudged(design: Design, by: float) -> Design:
    """The design with the point of its first located axis moved by ``by`` metres."""
    data = design_dict(design)
    for j in data["joints"]:
        axis = j.get("axis") or {}
        if "point" in axis:
            axis["point"] = (np.array(axis["point"]) + np.array([by, 0.0, 0.0])).tolist()
            break
    data["constraints"] = []
    return parse_design(data)


def test_the_axis_invariants_decide_as_before():
    decisions = []
    for stem in STEMS:
        design = seed(stem)
        if not design.has_geometry:
            continue
        others = [
            moved(design),
            moved(design, scale=2.5),
            moved(design, mirror=True),
            nudged(design, 1e-3),
            nudged(design, 1e-9),
            seed(STEMS[(STEMS.index(stem) + 1) % len(STEMS)]),
        ]
        for other in others:
            if not other.has_geometry:
                continue
            for scale in (False, True):
                before = reference_invariants_agree(design, other, scale)
                now = iso._invariants_agree(
                    iso._invariants(design), iso._invariants(other), design.tolerance(), scale
                )
                assert now == before, (stem, scale)
                decisions.append(now)
    assert any(decisions)
    assert not all(decisions)


def test_large_designs_compare_per_axis_invariants(monkeypatch: pytest.MonkeyPatch):
    monkeypatch.setattr(iso, "PAIRWISE_ELEMENTS", 10)
    design = random_chain(30, 6)
    inv = iso._invariants(design)
    assert not inv.pairwise
    assert inv.angles.shape == (30,)
    tol = design.tolerance()
    assert iso._invariants_agree(inv, iso._invariants(moved(design)), tol, False)
    assert not iso._invariants_agree(inv, iso._invariants(random_chain(30, 7)), tol, False)


# --- 2. serial codes -------------------------------------------------------------------


def reference_codes(n: int, max_prismatic: int) -> Iterator[tuple[int, int, int]]:
    """The former listing: every word of n bits, then the pair options."""
    for x0 in range(1 << n):
        if n - bin(x0).count("1") > max_prismatic:
            continue
        rev = [bool(x0 >> k & 1) for k in range(n)]
        options = []
        for k in range(1, n):
            a, b = rev[k - 1], rev[k]
            if a and b:
                options.append([(bit, o) for bit in (0, 1) for o in (0, 1, 2)])
            elif not a and not b:
                options.append([(0, 1), (0, 2)])
            else:
                options.append([(0, 0), (0, 1), (0, 2)])
        for choice in itertools.product(*options):
            x1 = sum(bit << k for k, (bit, _) in enumerate(choice))
            x2 = sum(o << (2 * k) for k, (_, o) in enumerate(choice))
            yield x0, x1, x2


@pytest.mark.parametrize("n", range(1, 7))
def test_counts_agree_with_the_listing(n: int):
    for max_prismatic in range(n + 2):
        listed = [(c.x0, c.x1, c.x2) for c in enumerate_codes(n, max_prismatic)]
        assert listed == list(reference_codes(n, max_prismatic))
        counts = code_counts(n, max_prismatic)
        assert counts["distinct"] == len(listed)
        assert counts["x0_values"] == len({x0 for x0, _, _ in listed})
        assert counts["raw"] == counts["x0_values"] * 2 ** (n - 1) * 3 ** (n - 1)
    assert code_counts(6)["x0_values"] == 42
    assert code_counts(6)["x1_values"] == 32
    assert code_counts(6)["x2_values"] == 243
    assert code_counts(6)["raw"] == 326_592
    assert code_counts(6)["distinct"] == 44_064


def thirty_joint_distinct() -> int:
    """The distinct codes of 30 joints with at most 3 P joints, word by word (4526 words)."""
    total = 0
    for k in range(4):
        for prismatic in itertools.combinations(range(30), k):
            rev = [i not in prismatic for i in range(30)]
            product = 1
            for a, b in itertools.pairwise(rev):
                product *= 6 if a and b else 2 if not a and not b else 3
            total += product
    return total


def test_the_counts_of_30_joints_come_at_once_from_the_cli():
    result = CliRunner().invoke(
        app, ["enumerate", "serial", "--joints", "30", "--count", "--json", "--budget", "5"]
    )
    assert result.exit_code == 0, result.output
    counts = json.loads(result.stdout)
    assert counts["x0_values"] == sum(math.comb(30, k) for k in range(4)) == 4526
    assert counts["distinct"] == thirty_joint_distinct()
    assert counts["raw"] == 4526 * 2**29 * 3**29


def test_a_listing_stops_at_its_budget_with_an_error_naming_it():
    start = time.perf_counter()
    result = CliRunner().invoke(
        app, ["enumerate", "serial", "--joints", "30", "--budget", "0.3", "--json"]
    )
    assert time.perf_counter() - start < 10.0
    assert result.exit_code == 2
    error = json.loads(result.stdout.splitlines()[-1])["error"]
    assert error["kind"] == "time-budget-exceeded"
    assert "time budget of 0.3 s" in error["message"]
    assert "--budget" in error["message"]
    assert error["problems"][0]["field"] == "budget"
    assert json.loads(result.stdout.splitlines()[0])["n"] == 30  # codes came first


def test_the_number_of_joints_is_bounded_with_an_error_naming_it():
    result = CliRunner().invoke(app, ["enumerate", "serial", "--joints", "31", "--json"])
    assert result.exit_code == 2
    error = json.loads(result.stdout)["error"]
    assert error["kind"] == "limit-exceeded"
    assert error["problems"] == [{"field": "joints", "message": "must be between 1 and 30, got 31"}]
    helps = CliRunner().invoke(app, ["enumerate", "serial", "--help"], env={"COLUMNS": "240"})
    assert "Number of joints, 1 to 30." in helps.stdout


def test_enumerate_codes_honours_its_time_budget():
    codes = enumerate_codes(12, time_budget=0.0)
    with pytest.raises(TimeBudgetExceededError, match="serial code enumeration"):
        next(codes)


def test_the_chain_enumeration_has_a_budget_option_with_a_default():
    result = CliRunner().invoke(
        app, ["enumerate", "chains", "--links", "14", "--count", "--budget", "0.2", "--json"]
    )
    assert result.exit_code == 2
    error = json.loads(result.stdout)["error"]
    assert error["kind"] == "time-budget-exceeded"
    assert "--budget 0.2 s" in error["message"]
    helps = CliRunner().invoke(app, ["enumerate", "chains", "--help"], env={"COLUMNS": "240"})
    assert "--budget" in helps.stdout
    assert "[default: 60.0]" in helps.stdout


# --- 3. reports ----------------------------------------------------------------------


@pytest.fixture(scope="module")
def analysed() -> list[tuple[str, Design, Mapping[str, Any]]]:
    out = []
    for path in sorted(SEEDS.glob("*.yaml")):
        ((source, data),) = list(read_documents(path))
        design = load_design(data, source=source)
        out.append((path.stem, design, analyze(design)))
    return out


@dataclass(frozen=True)
class Record:
    """A stored design as the catalogue hands it out: id, analysis, design()."""

    id: str
    canonical: str
    analysis: Mapping[str, Any]

    def design(self) -> Design:
        return load_design(json.loads(self.canonical), source=self.id)


@pytest.mark.parametrize("fmt", ["json", "csv", "md", "html"])
def test_a_report_comes_in_pieces_that_make_the_whole(analysed, fmt):
    many = [(f"{i}-{k}", d, a) for k in range(8) for i, d, a in analysed]
    pieces = list(iter_report(many, fmt))
    assert all(isinstance(p, str) for p in pieces)
    assert len(pieces) > 1 or fmt == "csv"
    whole = "".join(pieces)
    assert whole == report(many, fmt)
    assert report(list(reversed(many)), fmt) == whole
    records = [Record(i, canonical_json(d), a) for i, d, a in many]
    assert "".join(iter_report(records, fmt)) == whole


@pytest.mark.parametrize("fmt", ["json", "csv", "md", "html"])
def test_designs_are_built_for_the_html_diagrams_only(analysed, fmt):
    built: list[str] = []

    def builder(ident: str, design: Design) -> Callable[[], Design]:
        def build() -> Design:
            built.append(ident)
            return design

        return build

    items = [(i, builder(i, d), a) for i, d, a in analysed]
    text = "".join(iter_report(items, fmt))
    assert text == report(analysed, fmt)
    assert sorted(built) == (sorted(i for i, _, _ in analysed) if fmt == "html" else [])


def test_a_report_over_its_limit_stops_reading_and_names_the_limit(analysed):
    taken = 0

    def items() -> Iterator[tuple[str, Design, Mapping[str, Any]]]:
        nonlocal taken
        for item in itertools.cycle(analysed):
            taken += 1
            yield (f"{item[0]}-{taken}", item[1], item[2])

    with pytest.raises(LimitExceededError) as caught:
        next(iter_report(items(), "csv", max_designs=5))
    assert taken == 6
    assert [p.field for p in caught.value.problems] == ["limit"]
    assert "5 designs" in str(caught.value)
    assert report(analysed, "csv", max_designs=len(analysed)) == report(analysed, "csv")


def test_an_html_report_holds_far_less_than_its_text(analysed):
    many = [(f"{i}-{k}", d, a) for k in range(6) for i, d, a in analysed]
    for _, design, _ in many:
        annotate(design)  # the designs' own caches are not the report's
    tracemalloc.start()
    try:
        size = sum(len(piece) for piece in iter_report(many, "html"))
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert size > 2_000_000
    assert peak < size / 2


# --- 4. parallel and concurrent sets -------------------------------------------------
# The former algorithms, compared here with every representative and every cluster.


def reference_parallel_groups(directions: Any, angle: float) -> list[list[int]]:
    if np.size(directions) == 0:
        return []
    d = geometry.unit(np.asarray(directions, dtype=float).reshape(-1, 3))
    reps: list[int] = []
    classes: list[list[int]] = []
    for i in range(len(d)):
        if reps:
            s = np.linalg.norm(geometry.cross(d[reps], d[i]), axis=1)
            k = int(np.argmin(s))
            if s[k] <= angle:
                classes[k].append(i)
                continue
        reps.append(i)
        classes.append([i])
    return [sorted(c) for c in classes if len(c) >= 2]


def _reference_cross_matrices(n: np.ndarray) -> np.ndarray:
    z = np.zeros(len(n))
    return np.stack(
        [
            np.stack([z, -n[:, 2], n[:, 1]], axis=1),
            np.stack([n[:, 2], z, -n[:, 0]], axis=1),
            np.stack([-n[:, 1], n[:, 0], z], axis=1),
        ],
        axis=1,
    )


def _reference_common_point(n: np.ndarray, m: np.ndarray, q: np.ndarray) -> np.ndarray:
    a = np.vstack([_reference_cross_matrices(n).reshape(-1, 3), np.tile(np.eye(3), (len(q), 1))])
    b = np.concatenate([-m.reshape(-1), q.reshape(-1)])
    x, *_ = np.linalg.lstsq(a, b, rcond=None)
    return np.asarray(x)


def _reference_has_crossing(n: np.ndarray, angle: float) -> bool:
    if len(n) < 2:
        return False
    s = np.linalg.norm(geometry.cross(n[:, None, :], n[None, :, :]), axis=2)
    return bool(np.any(s > angle))


def _reference_crossing_points(n: np.ndarray, m: np.ndarray, tol: Tolerance) -> list[np.ndarray]:
    count = len(n)
    if count < 2:
        return []
    i, j = np.triu_indices(count, k=1)
    s, _, d, parallel = geometry._pair_measures(n[i], m[i], n[j], m[j], tol.angle)
    keep = ~parallel & (d <= tol.length)
    i, j = i[keep], j[keep]
    if len(i) == 0:
        return []
    a, b = n[i], n[j]
    pa, pb = geometry.cross(a, m[i]), geometry.cross(b, m[j])
    w0 = pa - pb
    cos = np.sum(a * b, axis=1)
    da = np.sum(a * w0, axis=1)
    db = np.sum(b * w0, axis=1)
    denom = s[keep] ** 2
    ta = (cos * db - da) / denom
    tb = (db - cos * da) / denom
    mid = 0.5 * ((pa + ta[:, None] * a) + (pb + tb[:, None] * b))
    return list(mid)


def reference_concurrent_groups(
    line_n: Any, line_m: Any, points: Any, tol: Tolerance
) -> list[tuple[list[int], list[int], np.ndarray]]:
    if np.size(line_n):
        n, m = geometry._normalise_lines(line_n, line_m)
        n, m = n.reshape(-1, 3), m.reshape(-1, 3)
    else:
        n, m = np.zeros((0, 3)), np.zeros((0, 3))
    q = geometry._as_points(points)
    candidates = _reference_crossing_points(n, m, tol) + list(q)
    clusters: list[list[np.ndarray]] = []
    for x in candidates:
        for cluster in clusters:
            if float(np.linalg.norm(x - cluster[0])) <= tol.length:
                cluster.append(x)
                break
        else:
            clusters.append([x])

    def members(x: np.ndarray) -> tuple[tuple[int, ...], tuple[int, ...]]:
        gaps = np.linalg.norm(geometry.cross(x, n) - m, axis=1)
        on_lines = np.flatnonzero(gaps <= tol.length)
        at_points = np.flatnonzero(np.linalg.norm(q - x, axis=1) <= tol.length)
        return tuple(int(k) for k in on_lines), tuple(int(k) for k in at_points)

    def determined(ls: tuple[int, ...], ps: tuple[int, ...]) -> bool:
        return len(ps) >= 1 or _reference_has_crossing(n[list(ls)], tol.angle)

    found: dict[tuple[tuple[int, ...], tuple[int, ...]], np.ndarray] = {}
    for cluster in clusters:
        x = np.mean(cluster, axis=0)
        ls, ps = members(x)
        for _ in range(8):
            if not determined(ls, ps):
                break
            x = _reference_common_point(n[list(ls)], m[list(ls)], q[list(ps)])
            new = members(x)
            if new == (ls, ps):
                break
            ls, ps = new
        if len(ls) + len(ps) >= 2 and determined(ls, ps) and (ls, ps) not in found:
            found[(ls, ps)] = x
    keys = list(found)
    sets = [(set(ls), set(ps)) for ls, ps in keys]
    maximal = [
        key
        for key, (la, pa) in zip(keys, sets, strict=True)
        if not any((la <= lb and pa <= pb) and (la, pa) != (lb, pb) for lb, pb in sets)
    ]
    maximal.sort()
    return [(list(ls), list(ps), found[(ls, ps)]) for ls, ps in maximal]


def assert_same_groups(got: list[Any], expected: list[Any]) -> None:
    assert [(ls, ps) for ls, ps, _ in got] == [(ls, ps) for ls, ps, _ in expected]
    # the common points: the same least-squares points to rounding (the fast path
    # factors the sets' systems together, the reference solves each with lstsq),
    # a thousand times below the length tolerance's 1e-7 of the design's size
    for (_, _, x), (_, _, y) in zip(got, expected, strict=True):
        assert np.abs(x - y).max() <= 1e-10 * max(1.0, float(np.abs(y).max()))


def unit_rows(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=1, keepdims=True)


def off_line(rng: np.random.Generator, d: np.ndarray) -> np.ndarray:
    """Unit vectors normal to the rows of ``d``."""
    v = rng.normal(size=d.shape)
    v -= np.sum(v * d, axis=1, keepdims=True) * d
    return unit_rows(v)


#: offsets in tolerances: inside, at and outside the tolerance, and across grid cells
#: (cells are twice the tolerance)
JITTER = np.array([0.0, 0.3, 0.9, 0.999, 1.001, 1.1, 1.9, 2.0, 2.1, 3.5])


def line_set(kind: str, salt: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, Tolerance]:
    """Lines ``(n, m)``, points and a tolerance of one of the hard kinds."""
    rng = np.random.default_rng(salt)
    scale = float(10.0 ** rng.uniform(-2, 2))
    angle = float(rng.choice([1e-7, 1e-4]))
    tol = Tolerance(angle, angle * scale)
    points = np.zeros((0, 3))
    if kind == "coplanar":  # every pair meets
        count = int(rng.integers(0, 45))
        a = rng.uniform(0, np.pi, count)
        d = np.c_[np.cos(a), np.sin(a), np.zeros(count)]
        p = np.c_[rng.normal(size=(count, 2)) * scale, np.zeros(count)]
    elif kind == "centres":  # many meeting points, close to one another and to the cells
        centres = rng.integers(-6, 7, size=(int(rng.integers(1, 35)), 3)) * 2.0 * tol.length
        centres += rng.choice(JITTER, size=centres.shape) * tol.length + scale
        which = rng.integers(0, len(centres), size=3 * len(centres))
        d = unit_rows(rng.normal(size=(len(which), 3)))
        offset = rng.choice(JITTER, size=(len(which), 1)) * tol.length
        p = centres[which] + off_line(rng, d) * offset
        spheres = rng.integers(0, len(centres), size=int(rng.integers(0, 6)))
        points = centres[spheres] + rng.choice(JITTER, size=(len(spheres), 1)) * tol.length
    elif kind == "lattice":  # few directions through grid points: large sets, subsets
        count = int(rng.integers(2, 50))
        a = (np.arange(3) * np.pi / 3)[rng.integers(0, 3, count)]
        d = np.c_[np.cos(a), np.sin(a), np.zeros(count)]
        p = np.c_[rng.integers(-2, 3, (count, 2)) * scale, np.zeros(count)]
        spheres = int(rng.integers(0, 4))
        points = np.c_[rng.integers(-2, 3, (spheres, 2)) * scale, np.zeros(spheres)]
    else:  # many classes of nearly parallel axes, either sense
        base = unit_rows(rng.normal(size=(int(rng.integers(1, 40)), 3)))
        which = rng.integers(0, len(base), size=3 * len(base))
        tilt = rng.choice(JITTER, size=(len(which), 1)) * angle
        d = base[which] + off_line(rng, base[which]) * tilt
        d *= rng.choice([-1.0, 1.0], size=(len(which), 1))
        p = rng.normal(size=d.shape) * scale
    n = unit_rows(d) if len(d) else np.zeros((0, 3))
    return n, geometry.cross(p, n) if len(d) else np.zeros((0, 3)), points.reshape(-1, 3), tol


@settings(max_examples=60, deadline=None)
@given(st.sampled_from(["coplanar", "centres", "lattice", "parallel"]), st.integers(0, 2**32 - 1))
def test_sets_are_those_of_comparing_everything_with_everything(kind: str, salt: int):
    n, m, points, tol = line_set(kind, salt)
    assert_same_groups(
        geometry.concurrent_groups(n, m, points, tol),
        reference_concurrent_groups(n, m, points, tol),
    )
    directions = n if len(n) else NO_POINTS
    assert geometry.parallel_groups(directions, tol) == reference_parallel_groups(
        directions, tol.angle
    )


@pytest.mark.parametrize("stem", STEMS)
def test_the_sets_of_every_seed_are_those_of_before(stem: str):
    design = seed(stem)
    if not design.has_geometry:
        return
    elements = axis_elements(design)
    lines = [e for e in elements if e.kind == "line"]
    oriented = [e for e in elements if e.kind != "point"]
    spheres = np.array([e.point for e in elements if e.kind == "point"], dtype=float)
    n = geometry.unit(np.array([e.direction for e in lines], dtype=float).reshape(-1, 3))
    m = geometry.cross(np.array([e.point for e in lines], dtype=float).reshape(-1, 3), n)
    tol = design.tolerance()
    assert_same_groups(
        geometry.concurrent_groups(n, m, spheres.reshape(-1, 3), tol),
        reference_concurrent_groups(n, m, spheres.reshape(-1, 3), tol),
    )
    dirs = np.array([e.direction for e in oriented], dtype=float)
    assert geometry.parallel_groups(dirs, tol) == reference_parallel_groups(dirs, tol.angle)


def coplanar_lines(count: int, salt: int = 0) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(salt)
    a = rng.uniform(0, np.pi, count)
    n = np.c_[np.cos(a), np.sin(a), np.zeros(count)]
    p = np.c_[rng.normal(size=(count, 2)), np.zeros(count)]
    return n, geometry.cross(p, n)


def test_concurrent_sets_cost_a_few_operations_per_crossing(monkeypatch: pytest.MonkeyPatch):
    """Coplanar axes meet pairwise: 780 crossings for 40 axes, each its own set. The
    clusters were compared with every earlier cluster (about 300 000 distances); now
    each crossing costs a few array operations."""
    n, m = coplanar_lines(40)
    real = np.linalg.norm
    calls = 0

    def counting(*args: Any, **kwargs: Any) -> Any:
        nonlocal calls
        calls += 1
        return real(*args, **kwargs)

    monkeypatch.setattr(np.linalg, "norm", counting)
    groups = geometry.concurrent_groups(n, m, NO_POINTS, Tolerance(1e-7, 1e-7))
    crossings = 40 * 39 // 2
    assert len(groups) == crossings
    assert calls <= 12 * crossings


def test_parallel_sets_compare_each_direction_with_its_neighbours(
    monkeypatch: pytest.MonkeyPatch,
):
    """400 directions, all different: each was compared with every class found so far
    (80 000 cross products); now with the few classes near it."""
    directions = unit_rows(np.random.default_rng(1).normal(size=(400, 3)))
    real = geometry.cross
    rows = 0

    def counting(a: Any, b: Any) -> Any:
        nonlocal rows
        out = real(a, b)
        rows += out.size // 3
        return out

    monkeypatch.setattr(geometry, "cross", counting)
    assert geometry.parallel_groups(directions) == []
    assert rows <= 4 * len(directions)


def test_annotations_find_a_relation_in_either_order():
    ann = annotate(seed("puma560"))
    first = ann.relations[0]
    a, b = first.axes
    assert ann.relation(a, b) == ann.relation(b, a) == first.relation
    assert ann.relation(a, "nowhere") is None


def test_declared_sets_of_a_coplanar_chain_are_found_among_many():
    """A coplanar chain of 40 axes has 741 concurrent sets; each declared one is found
    by its axes (and a declared set that does not hold is still refused)."""
    rng = random.Random(2)
    count = 40
    n, m = coplanar_lines(count)
    points = geometry.cross(n, m)
    design = chain(n, points, "coplanar")
    sets = [s for s in annotate(design).sets if s.relation == "concurrent"]
    assert len(sets) == count * (count - 1) // 2 - (count - 1)
    picked = rng.sample(sets, 25)
    data = design_dict(design)
    data["constraints"] = [{"relation": "concurrent", "axes": list(s.axes)} for s in picked]
    declared = annotate(parse_design(data))
    assert sum(s.declared for s in declared.sets) == 25
    data["constraints"] = [{"relation": "concurrent", "axes": ["J1", "J3", "J5"]}]
    with pytest.raises(DesignError, match="does not make J1, J3, J5 concurrent"):
        annotate(parse_design(data))
