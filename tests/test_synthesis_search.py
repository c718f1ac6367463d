"""Genomes of symmetric parallel designs, their evaluation, and the random search.

The hand-derived cases: a leg P-R-R-R with all four axes parallel to one direction
u generates the Schoenflies group X(u) (three translations and the rotation about
u); three copies of it turned about z by 120 degrees have three different
directions unless u is the z axis itself, and the intersection of X(u1), X(u2),
X(u3) for two or more different directions is the translations T3: DOF 3,
3T0R translational, and the three base prismatic joints hold the platform.
"""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

from catalog.analysis import analyze
from catalog.cli import app
from catalog.errors import CodeError
from catalog.io.documents import load_design, read_designs
from catalog.kinematics.motion import MobilityOptions
from catalog.synthesis.coupled import CouplingGenes
from catalog.synthesis.evolve import crossover, genetic_search, mutate
from catalog.synthesis.genome import (
    MAX_PRISMATIC,
    Genome,
    decode_genome,
    grouped_code,
    leg_scale,
    random_code,
    random_genome,
)
from catalog.synthesis.requirement import (
    describes,
    design_size,
    load_requirement,
    meets,
    read_requirement,
)
from catalog.synthesis.search import evaluate, evaluate_batch, random_search
from catalog.synthesis.sweep import coupling_variants
from catalog.topology.serial_code import SerialCode, decode

ROOT = Path(__file__).resolve().parents[1]
TRANSLATIONAL = read_requirement(ROOT / "examples" / "requirements" / "3t0r_translational.yaml")
#: P-R-R-R, every consecutive pair parallel, none intersecting
PRRR_PARALLEL = SerialCode(4, 0b1110, 0, 0)


def test_a_leg_of_four_parallel_axes_copied_three_times_is_a_translational_platform() -> None:
    genome = Genome(legs=3, code=PRRR_PARALLEL, seed=1, radius=0.5)
    document = decode_genome(genome)
    design = load_design(document)
    assert len(design.joints) == 12
    assert describes(TRANSLATIONAL, design) == []
    scored = evaluate(genome, TRANSLATIONAL)
    assert scored.distance == 0.0
    assert scored.analysis is not None
    assert (scored.analysis["dof"], scored.analysis["motion"]) == (3, "3T0R")
    assert scored.analysis["motion_qualifier"]["type"] == "translational"
    assert scored.analysis["actuation"]["holds_end_effector"] is True
    assert document["metadata"]["synthesis"]["genome"]["code"]["x0"] == 0b1110


def test_generic_legs_are_scored_by_how_far_they_are() -> None:
    """Five revolute joints a leg with no relation between consecutive axes: the
    Grübler count is 3 but nothing makes the motion translational."""
    generic = SerialCode(5, 0b11111, 0, 0b10101010)  # every pair "general" (bits 10)
    assert generic.problems() == []
    scored = evaluate(Genome(legs=3, code=generic, seed=3, radius=0.5), TRANSLATIONAL)
    assert scored.analysis is not None
    assert scored.distance > 0.0
    assert scored.analysis["motion"] != "3T0R"


def test_random_codes_are_meaningful_and_keep_to_the_joint_types() -> None:
    rng = np.random.default_rng(5)
    for _ in range(300):
        code = random_code(rng, int(rng.integers(2, 7)))
        assert code.problems() == []
        assert code.types().count("P") <= MAX_PRISMATIC
    revolute = [random_code(rng, 5, frozenset({"R"})) for _ in range(50)]
    assert {c.types() for c in revolute} == {"RRRRR"}


def test_a_random_search_is_a_function_of_its_seed() -> None:
    fast = MobilityOptions(finite=False)
    first = random_search(TRANSLATIONAL, 60, seed=14, options=fast)
    again = random_search(TRANSLATIONAL, 60, seed=14, options=fast)
    other = random_search(TRANSLATIONAL, 60, seed=13, options=fast)
    assert first.evaluated == 60
    assert first.classes >= 1
    assert [e.genome for e in first.found] == [e.genome for e in again.found]
    assert [e.genome for e in first.found] != [e.genome for e in other.found]
    assert first.best == sorted(first.best, reverse=True)  # the best never gets worse
    keys = [e.topology_key for e in first.found]
    assert len(keys) == len(set(keys)) == first.classes
    for found in first.found:
        assert found.distance == 0.0
        assert found.analysis is not None
        assert found.analysis["locked"] == []  # every joint of a design kept moves
        assert describes(TRANSLATIONAL, load_design(found.document)) == []
    with pytest.raises(ValueError, match="evaluations must be 0 or more"):
        random_search(TRANSLATIONAL, -1, seed=1)


def test_manipcat_synthesize_writes_each_class_once_and_repeats_itself(tmp_path: Path) -> None:
    requirement = ROOT / "examples" / "requirements" / "3t0r_translational.yaml"
    env = {"MANIPCAT_FINITE_CHECK": "false"}

    def run(*args: str | Path) -> tuple[int, str]:
        result = CliRunner().invoke(app, [str(a) for a in args], env=env)
        return result.exit_code, result.output

    code, output = run(
        "synthesize",
        requirement,
        "--evaluations",
        "40",
        "--seed",
        "6",
        "--out",
        tmp_path / "a",
        "--workers",
        "1",
        "--json",
    )
    assert code == 0, output
    summary = json.loads(output.splitlines()[-1])
    assert summary["evaluated"] == 40
    assert summary["classes"] == len(summary["files"]) >= 1
    assert summary["valid"] >= summary["classes"]
    for path in summary["files"]:
        [design] = list(read_designs(Path(path)))
        assert meets(TRANSLATIONAL, analyze(design, MobilityOptions(finite=False)))
    code, _ = run(
        "synthesize",
        requirement,
        "--evaluations",
        "40",
        "--seed",
        "6",
        "--out",
        tmp_path / "b",
        "--workers",
        "2",
        "--json",
    )
    assert code == 0
    written = sorted(p.name for p in (tmp_path / "a").iterdir())
    assert written == sorted(p.name for p in (tmp_path / "b").iterdir())
    assert {"run.json", "report.md", "report.html"} <= set(written)
    page = (tmp_path / "a" / "report.html").read_text()
    assert page.count("<svg") == 1 + summary["classes"]  # the convergence plot, a diagram a class
    for name in written:
        if name.endswith(".yaml"):  # the same designs, byte for byte, on 1 or 2 processes
            assert (tmp_path / "a" / name).read_text() == (tmp_path / "b" / name).read_text()
    records = [json.loads((tmp_path / d / "run.json").read_text()) for d in "ab"]
    assert [r["where"] for r in records] == ["local (1 process)", "local (2 processes)"]
    for record in records:
        record.pop("seconds"), record.pop("where")
    assert records[0] == records[1]
    assert records[0]["evaluated"] == 40
    assert records[0]["seed"] == 6
    assert [f["evaluation"] for f in records[0]["found"]] == sorted(
        f["evaluation"] for f in records[0]["found"]
    )
    code, output = run("synthesize", requirement, "--budget", "1s", "--evaluations", "3")
    assert code == 2
    assert "give one of --budget and --evaluations" in output
    code, output = run("synthesize", requirement, "--budget", "ten")
    assert code == 2
    assert "is not a duration" in output
    code, output = run(
        "synthesize", requirement, "--evaluations", "1", "--scheduler", "tcp://127.0.0.1:9"
    )
    assert code == 2
    assert "cannot reach the Dask scheduler at tcp://127.0.0.1:9" in output


def test_mutations_and_crossovers_keep_to_meaningful_codes_within_the_requirement() -> None:
    rng = np.random.default_rng(9)
    spherical = read_requirement(ROOT / "examples" / "requirements" / "0t3r_spherical.yaml")
    for requirement in (TRANSLATIONAL, spherical):
        low, high = requirement.leg_joints or (3, 6)
        genomes = [random_genome(rng, requirement) for _ in range(20)]
        for _ in range(300):
            a, b = (genomes[int(i)] for i in rng.integers(0, len(genomes), 2))
            child = mutate(rng, crossover(rng, a, b, requirement), requirement, 0.3)
            assert child.code.problems() == []
            assert low <= child.code.n <= high
            assert child.code.types().count("P") <= MAX_PRISMATIC
            if requirement is spherical:
                assert "P" not in child.code.types()  # R only
            assert 0 <= child.actuated < child.code.n
            genomes[int(rng.integers(0, len(genomes)))] = child


def test_the_genetic_search_is_a_function_of_its_seed_and_finds_valid_designs() -> None:
    fast = MobilityOptions(finite=False)
    first = genetic_search(TRANSLATIONAL, 80, seed=6, options=fast)
    again = genetic_search(TRANSLATIONAL, 80, seed=6, options=fast)
    assert first.evaluated == 80
    assert [e.genome for e in first.found] == [e.genome for e in again.found]
    assert first.classes >= 1
    for found in first.found:
        assert found.distance == 0.0
        assert found.analysis is not None
        assert found.analysis["motion"] == "3T0R"
    keys = [e.topology_key for e in first.found]
    assert len(keys) == len(set(keys))


def test_legs_turned_onto_the_axis_or_centred_on_it_give_schoenflies_and_spherical() -> None:
    """Turned onto the symmetry axis, the four P-R-R-R legs all generate X(z): the
    platform is Schoenflies (3T1R, DOF 4); drawn as they come, their directions
    differ and leave the translations. Three R-R-R legs whose axes meet at one point
    (a concurrent set) centred on the axis all turn about that point: a spherical
    platform (0T3R, DOF 3); off the axis the three centres differ and the legs
    lock one another (DOF 0)."""
    schoenflies = read_requirement(ROOT / "examples" / "requirements" / "3t1r_schoenflies.yaml")
    aligned = evaluate(Genome(4, PRRR_PARALLEL, seed=1, radius=0.5, aligned=True), schoenflies)
    assert aligned.analysis is not None
    assert (aligned.analysis["dof"], aligned.analysis["motion"]) == (4, "3T1R")
    assert aligned.analysis["motion_qualifier"]["type"] == "Schoenflies"
    drawn = evaluate(Genome(4, PRRR_PARALLEL, seed=1, radius=0.5), schoenflies)
    assert drawn.analysis is not None
    assert drawn.analysis["motion"] == "3T0R"
    spherical = read_requirement(ROOT / "examples" / "requirements" / "0t3r_spherical.yaml")
    concurrent = SerialCode(3, 0b111, 0b11, 0b1010, 0b111)  # R-R-R meeting at one point
    centred = evaluate(Genome(3, concurrent, seed=2, radius=0.5, centred=True), spherical)
    assert centred.distance == 0.0
    assert centred.analysis is not None
    assert (centred.analysis["dof"], centred.analysis["motion"]) == (3, "0T3R")
    apart = evaluate(Genome(3, concurrent, seed=2, radius=0.5), spherical)
    assert apart.analysis is not None
    assert apart.analysis["dof"] == 0


def test_a_later_joint_on_the_axis_lays_the_base_axes_across_and_copies_cannot_be_held() -> None:
    """Four R-R-R-R-R legs, the first three axes parallel and the last two parallel
    to one another and perpendicular to them, the fourth axis turned onto the
    symmetry axis: each leg's one constraint is a couple normal to both directions,
    and four such couples across the vertical leave the Schoenflies motion (3T1R,
    DOF 4) with every base axis horizontal, each leg's its own way. Holding the four
    base actuators does not hold the platform at a configuration where the legs are
    rotated copies: each leg's actuation is one linear condition on the platform's
    (v, w_z), and rotated copies share its (v_z, w_z) part, so four conditions span
    at most three dimensions and a screw about the vertical stays free."""
    schoenflies = read_requirement(ROOT / "examples" / "requirements" / "3t1r_schoenflies.yaml")
    uuu_zz = SerialCode(5, 0b11111, 0, 0b01 << 4, 0, 0)  # 3-4 perpendicular, others parallel
    genome = Genome(4, uuu_zz, seed=1, radius=0.5, aligned=True, aligned_joint=3)
    document = decode_genome(genome)
    first = document["legs"][0]["joints"][0]["axis"]["direction"]
    assert first[2] == 0.0  # the base axis lies across the vertical
    scored = evaluate(genome, schoenflies)
    assert scored.analysis is not None
    assert (scored.analysis["dof"], scored.analysis["motion"]) == (4, "3T1R")
    assert scored.analysis["motion_qualifier"]["type"] == "Schoenflies"
    assert scored.analysis["actuation"]["holds_end_effector"] is False
    assert scored.distance == 1.0  # the actuation alone misses the requirement


def test_legs_drawn_each_their_own_way_hold_the_schoenflies_platform() -> None:
    """The 4-PRRRR of ParRobLib's 3T1R list (P across the vertical, then R axes
    vertical, across, across, vertical: the first and last revolute axes parallel)
    with its second joint on the symmetry axis is Schoenflies; as rotated copies its
    four base actuators leave a screw free, with each leg drawn its own way within
    the code they hold the platform and the design meets the requirement (but its
    bound on size: the geometry drawn is over 1.5 m across)."""
    asked = yaml.safe_load(
        (ROOT / "examples" / "requirements" / "3t1r_schoenflies.yaml").read_text()
    )
    del asked["size"]
    schoenflies = load_requirement(asked)
    prrrr = SerialCode(5, 0b11110, 0b1010, 0b01000101, 0, 0b10010)
    copies = Genome(4, prrrr, seed=1, radius=0.5, aligned=True, aligned_joint=1)
    own = replace(copies, own_geometry=True)
    held = {}
    for genome in (copies, own):
        scored = evaluate(genome, schoenflies)
        assert scored.analysis is not None
        assert (scored.analysis["dof"], scored.analysis["motion"]) == (4, "3T1R")
        held[genome.own_geometry] = scored.analysis["actuation"]["holds_end_effector"]
        if genome.own_geometry:
            assert scored.distance == 0.0
            document = decode_genome(genome)
            assert [leg["name"] for leg in document["legs"]] == ["A", "B", "C", "D"]
            assert len({json.dumps(leg["joints"]) for leg in document["legs"]}) == 4
    assert held == {False: False, True: True}


def test_a_coupled_genome_is_closed_at_parroblibs_couplings() -> None:
    """The leg of Fig. 3b's 3-PRRR (P, then three parallel R axes across it) coupled
    radially at the base (G3) and the platform (P3) and closed: three legs each at
    its own joint values, translational (3T0R, DOF 3)."""
    prrr = SerialCode(4, 14, 0, 0)
    genome = Genome(3, prrr, seed=2, radius=0.5, coupling=CouplingGenes(3, 3, motion="3T0R"))
    document = decode_genome(genome)
    assert [leg["name"] for leg in document["legs"]] == ["A", "B", "C"]
    assert document["metadata"]["synthesis"]["genome"]["coupling"]["base"] == 3
    scored = evaluate(genome, TRANSLATIONAL)
    assert scored.analysis is not None
    assert (scored.analysis["dof"], scored.analysis["motion"]) == (3, "3T0R")


def test_codes_drawn_by_direction_groups_are_those_of_structure_synthesis() -> None:
    """Axes drawn in direction groups: every code is meaningful, nearly all can be
    realised, and the legs of ParRobLib's translational P-R-R-R-R robots (P across,
    then R axes a, b, b, a: the first and last parallel, a set of x4) come out of a
    few thousand draws, which the plain draw of relations almost never gives."""
    rng = np.random.default_rng(3)
    drawn = [grouped_code(rng, 5) for _ in range(4000)]
    assert all(code.problems() == [] for code in drawn)
    realised = 0
    for code in drawn[:200]:
        try:
            decode(code, seed=1, verify=True)
            realised += 1
        except CodeError:
            pass
    assert realised >= 170
    # the leg codes of ParRobLib's translational 3-PRRRR and 3-RRRRR (as the catalogue
    # encodes the legs of their imported designs): P or R, then groups a b b a, ...
    listed = {
        (5, 30, 0, 69, 0, 18),
        (5, 30, 8, 69, 0, 18),
        (5, 30, 10, 69, 0, 18),
        (5, 30, 0, 68, 0, 19),
        (5, 30, 0, 17, 0, 25),
        (5, 31, 0, 68, 0, 19),
        (5, 31, 0, 65, 0, 17),
        (5, 31, 0, 17, 0, 25),
    }

    def hits(codes: list[SerialCode]) -> int:
        return sum((c.n, c.x0, c.x1, c.x2, c.x3, c.x4) in listed for c in codes)

    plain_rng = np.random.default_rng(3)
    plain = [random_code(plain_rng, 5) for _ in range(4000)]
    assert hits(drawn) >= 10
    assert hits(plain) <= 2


def test_a_valid_leg_swept_over_its_couplings_gives_several_classes() -> None:
    """The leg of ParRobLib's translational P3PRRRR8 robots, valid as three rotated
    copies, coupled every way the genes allow (5 base methods x 6 platform methods x
    3 turns): a handful of placements meet the requirement, each its own topology
    class, as structure synthesis lists one leg with several couplings."""
    leg = Genome(3, SerialCode(5, 30, 0, 69, 0, 18), seed=1, radius=0.5)
    assert evaluate(leg, TRANSLATIONAL).distance == 0.0
    variants = coupling_variants(leg, TRANSLATIONAL)
    assert len(variants) == 90
    assert len({v.coupling for v in variants}) == 90
    assert {(v.code, v.seed, v.actuated) for v in variants} == {(leg.code, 1, 0)}
    scored = [evaluate(v, TRANSLATIONAL) for v in variants]
    valid = [e for e in scored if e.distance == 0.0]
    assert len(valid) >= 4
    assert len({e.topology_key for e in valid}) == len(valid)
    assert evaluate(leg, TRANSLATIONAL).topology_key not in {e.topology_key for e in valid}


def test_a_batch_evaluates_each_genome_as_it_is_evaluated_alone() -> None:
    """The batch path (the coupled variants' loops closed in shared arrays, several
    shapes and uncoupled genomes mixed in) gives every genome its own evaluation:
    the same document to the byte, the same distance and topology key."""
    rng = np.random.default_rng(11)
    genomes = [random_genome(rng, TRANSLATIONAL) for _ in range(6)]
    leg = Genome(legs=3, code=PRRR_PARALLEL, seed=0, radius=0.5)
    on_cone = CouplingGenes(base=4, platform=7, motion="3T0R")  # valid (ParRobLib's G4P7)
    genomes += [leg, replace(leg, coupling=on_cone), *coupling_variants(leg, TRANSLATIONAL)[:10]]
    genomes += coupling_variants(genomes[0], TRANSLATIONAL)[20:26]
    together = evaluate_batch(genomes, TRANSLATIONAL)
    alone = [evaluate(g, TRANSLATIONAL) for g in genomes]
    assert len(together) == len(genomes)
    assert alone[6].distance == alone[7].distance == 0.0  # valid designs among them
    assert any(e.problem and "do not reach" in e.problem for e in alone)  # and unclosed
    for a, b in zip(together, alone, strict=True):
        assert json.dumps(a.document) == json.dumps(b.document)
        assert (a.distance, a.topology_key, a.problem) == (b.distance, b.topology_key, b.problem)
    assert [e.genome for e in reversed(evaluate_batch(genomes[::-1], TRANSLATIONAL))] == genomes
    assert [e.distance for e in evaluate_batch(genomes[::-1], TRANSLATIONAL)][::-1] == [
        e.distance for e in alone
    ]


def test_legs_drawn_to_the_requirement_s_size_meet_the_schoenflies_requirement() -> None:
    """The leg of ParRobLib's P4PRRRR6G1P1A1 (P, then R axes: code (5, 30, 0, 17, 0,
    25)), four on G3/P1 (the first axes radial, as its P4PRRRR6G3P1 sibling's, the
    second tangential): at the decoding's unit scale the design meets the 3T1R
    motion but is 5.0 m across, past the requirement's 1.5 m; drawn at
    ``leg_scale`` (1.5 / 7.5 = 0.2: the same relations, a fifth of the lengths) it
    is 1.17 m across and meets the requirement, Schoenflies about the vertical, held
    by its four base actuators."""
    requirement = read_requirement(ROOT / "examples/requirements/3t1r_schoenflies.yaml")
    assert leg_scale(requirement) == pytest.approx(0.2)
    assert leg_scale(TRANSLATIONAL) == 1.0  # no size bound
    coupling = CouplingGenes(base=3, platform=1, motion="3T1R", turn=0.0)
    leg = Genome(legs=4, code=SerialCode(5, 30, 0, 17, 0, 25), seed=0, radius=0.5)
    unit = evaluate(replace(leg, coupling=coupling), requirement)
    assert unit.distance == 1.0  # the motion fits, the size does not
    assert unit.analysis is not None
    assert unit.analysis["motion"] == "3T1R"
    design = load_design(unit.document)
    assert [p.field for p in describes(requirement, design)] == ["size.max"]
    assert design_size(design) == pytest.approx(4.97, abs=0.01)
    drawn = evaluate(replace(leg, coupling=coupling, scale=leg_scale(requirement)), requirement)
    assert drawn.distance == 0.0
    assert drawn.analysis is not None
    assert (drawn.analysis["dof"], drawn.analysis["motion"]) == (4, "3T1R")
    assert drawn.analysis["motion_qualifier"]["type"] == "Schoenflies"
    assert drawn.analysis["actuation"]["holds_end_effector"] is True
    assert design_size(load_design(drawn.document)) == pytest.approx(1.17, abs=0.01)
