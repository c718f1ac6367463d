"""The store on both databases: migrations, the repository, bulk imports, rekey, seeds.

Every test that takes a backend runs on SQLite (a temporary file) and on
PostgreSQL (a temporary database created through the ``postgres`` database and
dropped at the end). PostgreSQL is found at ``MANIPCAT_TEST_POSTGRES_URL``
(default ``postgresql+psycopg://postgres@127.0.0.1:5432/postgres``); when it
cannot be reached its half is skipped, unless ``MANIPCAT_TEST_REQUIRE_POSTGRES``
is set, which turns the skip into a failure (CI sets it).
"""

from __future__ import annotations

import copy
import json
import threading
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
import yaml
from databases import DatabaseFactory, new_database, postgres_admin
from sqlalchemy import Engine, inspect, text, update

from catalog.analysis import analyze
from catalog.catalogue import Catalogue
from catalog.errors import DesignError, LimitExceededError, ManipcatError
from catalog.io.documents import load_design
from catalog.isomorphism import classes, design_keys, level_graph
from catalog.kinematics.motion import MobilityOptions
from catalog.limits import Limits
from catalog.model import canonical_json, content_hash
from catalog.parallel import LocalExecutor
from catalog.store import (
    ConflictError,
    InvalidQueryError,
    NotFoundError,
    Repository,
    check,
    default_url,
    make_engine,
    upgrade,
)
from catalog.store.database import current_revision, downgrade, head_revision, normalise_url
from catalog.store.models import DesignRow
from catalog.topology.graph import composition

ROOT = Path(__file__).resolve().parents[1]
SEEDS = ROOT / "seeds"
FAST = MobilityOptions(finite=False)
__all__ = ["new_database", "postgres_admin"]  # fixtures shared with the other database tests


def seed_document(name: str) -> dict[str, Any]:
    data = yaml.safe_load((SEEDS / f"{name}.yaml").read_text(encoding="utf-8"))
    assert isinstance(data, dict)
    return data


def seed_documents() -> Iterator[tuple[str, dict[str, Any]]]:
    for path in sorted(SEEDS.glob("*.yaml")):
        yield path.name, yaml.safe_load(path.read_text(encoding="utf-8"))


def broken_document() -> dict[str, Any]:
    doc = seed_document("planar_2r_arm")
    doc["name"] = "Broken arm"
    doc["joints"][0]["axis"]["direction"] = [0, 0, 0]
    return doc


# --- databases ---------------------------------------------------------------------


@pytest.fixture(scope="session")
def scratch_engine(new_database: DatabaseFactory) -> Iterator[Engine]:
    url = new_database()
    upgrade(url)
    engine = make_engine(url)
    yield engine
    engine.dispose()


@pytest.fixture
def repo(scratch_engine: Engine) -> Catalogue:
    """An empty catalogue (the scratch database, emptied before each test)."""
    with scratch_engine.begin() as connection:
        connection.execute(text("DELETE FROM designs"))
        connection.execute(text("DELETE FROM jobs"))
    return Catalogue(Repository(scratch_engine), workers=1, options=FAST, batch_size=10)


@pytest.fixture(scope="session")
def seeded(new_database: DatabaseFactory) -> Iterator[Catalogue]:
    """A catalogue holding the seeds, shared by the tests that only read."""
    url = new_database()
    upgrade(url)
    engine = make_engine(url)
    repository = Catalogue(Repository(engine), workers=1, options=FAST)
    assert repository.seed(SEEDS) == 33
    yield repository
    engine.dispose()


@pytest.fixture(scope="session")
def seed_facts() -> dict[str, dict[str, Any]]:
    """What the library says of each seed, by name (the expected filter values)."""
    facts = {}
    for _, doc in seed_documents():
        design = load_design(doc)
        comp = composition(design)
        analysis = analyze(design, FAST)
        over = analysis["overconstraint"]
        facts[design.name] = {
            "architecture": comp.architecture,
            "legs": len(comp.legs),
            "notation": comp.notation,
            "dof": analysis["dof"],
            "dom": analysis["dom"],
            "motion": analysis["motion"],
            "overconstrained": None if over is None else over > 0,
            "text": "\n".join([design.name, *design.references]).lower(),
            "keys": design_keys(design),
        }
    return facts


# --- migrations and engines ------------------------------------------------------


def test_migrations_apply_to_an_empty_database_and_agree_with_the_models(
    new_database: DatabaseFactory,
) -> None:
    url = new_database()
    assert current_revision(url) is None
    upgrade(url)
    assert current_revision(url) == head_revision() == "0004"
    assert check(url) == []
    engine = make_engine(url)
    try:
        tables = set(inspect(engine).get_table_names())
        assert {"designs", "jobs", "alembic_version"} <= tables
        indexes = {ix["name"] for ix in inspect(engine).get_indexes("designs")}
        assert {"ix_designs_content_hash", "ix_designs_topology_key"} <= indexes
        upgrade(url)  # again: nothing to do
        with engine.begin() as connection:
            connection.execute(text("DROP INDEX ix_designs_motion"))
        assert any("ix_designs_motion" in d for d in check(engine))
        with engine.begin() as connection:
            connection.execute(text("CREATE INDEX ix_designs_motion ON designs (motion)"))
        assert check(engine) == []
    finally:
        engine.dispose()
    downgrade(url)
    assert current_revision(url) is None
    assert any(d.startswith("revision") for d in check(url))


def test_revision_0004_keeps_the_sources_stored_as_text(new_database: DatabaseFactory) -> None:
    """Before 0004 a source was text; after it JSON, the old texts JSON strings, and a
    downgrade gives the texts back."""
    url = new_database()
    upgrade(url, "0003")
    engine = make_engine(url)
    try:
        with engine.begin() as connection:
            connection.execute(
                text(
                    "INSERT INTO designs (id, name, document, canonical, content_hash, "
                    "composition_key, composition_unactuated_key, topology_key, key_algorithm, "
                    "analysis, architecture, legs, has_geometry, search_text, source, created_at) "
                    "VALUES ('old', 'old', '{}', '{}', 'h', 'c', 'u', 't', 'a', '{}', 'serial', 1, "
                    "false, '', 'upload.yaml#2', '2026-12-01 00:00:00')"
                )
            )
        upgrade(url)
        assert check(url) == []
        with engine.connect() as connection:
            assert connection.execute(text("SELECT source FROM designs")).scalar_one() in (
                '"upload.yaml#2"',  # SQLite: the JSON text
                "upload.yaml#2",  # PostgreSQL: jsonb decoded by the driver
            )
        with engine.begin() as connection:
            stored = connection.execute(update(DesignRow).values(source={"library": "x"}))
            assert stored.rowcount == 1
        downgrade(url, "0003")
        with engine.connect() as connection:
            assert json.loads(
                connection.execute(text("SELECT source FROM designs")).scalar_one()
            ) == {"library": "x"}
        upgrade(url)
        with engine.begin() as connection:
            connection.execute(update(DesignRow).values(source="upload.yaml#2"))
        downgrade(url, "0003")
        with engine.connect() as connection:
            assert connection.execute(text("SELECT source FROM designs")).scalar_one() == (
                "upload.yaml#2"
            )
    finally:
        engine.dispose()


def test_sqlite_engine_pragmas(tmp_path: Path) -> None:
    engine = make_engine(f"sqlite:///{tmp_path / 'x.db'}")
    try:
        with engine.connect() as connection:
            pragma = connection.exec_driver_sql
            assert pragma("PRAGMA journal_mode").scalar() == "wal"
            assert pragma("PRAGMA busy_timeout").scalar() == 30_000
            assert pragma("PRAGMA foreign_keys").scalar() == 1
    finally:
        engine.dispose()
    engine = make_engine(f"sqlite:///{tmp_path / 'x.db'}", busy_timeout=2.5)
    try:
        with engine.connect() as connection:
            assert connection.exec_driver_sql("PRAGMA busy_timeout").scalar() == 2500
    finally:
        engine.dispose()
    with pytest.raises(ValueError, match="busy_timeout"):
        make_engine(f"sqlite:///{tmp_path / 'x.db'}", busy_timeout=0)
    assert default_url() == "sqlite:///manipcat.db"
    assert normalise_url("postgresql://u@h/db").drivername == "postgresql+psycopg"


def test_migrations_work_from_another_working_directory(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    upgrade("sqlite:///relative.db")
    assert (tmp_path / "relative.db").is_file()
    assert check("sqlite:///relative.db") == []


# --- single designs ----------------------------------------------------------------


def test_add_get_delete_round_trip(repo: Catalogue) -> None:
    doc = seed_document("tsai_3upu")
    design = load_design(doc)
    added = repo.add(doc, source="test")
    assert added.duplicate_of is None
    record = repo.store.get(added.id)
    assert len(record.id) == 12
    assert record.name == design.name
    assert record.document == doc
    assert record.canonical == canonical_json(design)
    assert record.content_hash == content_hash(design)
    assert record.keys == design_keys(design)
    assert record.analysis == json.loads(json.dumps(analyze(design, FAST)))
    assert record.source == "test"
    assert (record.architecture, record.legs, record.notation) == ("parallel", 3, "3-U_P_U")
    assert (record.dof, record.dom, record.motion) == (3, 3, "3T0R")
    assert record.has_geometry is True
    assert record.created_at.utcoffset() is not None
    assert record.created_at.utcoffset().total_seconds() == 0  # type: ignore[union-attr]
    assert canonical_json(record.design()) == record.canonical
    assert json.dumps(record.as_dict())
    repo.store.delete(added.id)
    with pytest.raises(NotFoundError) as caught:
        repo.store.get(added.id)
    assert caught.value.kind == "not-found"
    with pytest.raises(NotFoundError):
        repo.store.delete(added.id)


def test_invalid_document_raises_and_writes_nothing(repo: Catalogue) -> None:
    with pytest.raises(DesignError) as caught:
        repo.add(broken_document())
    assert caught.value.problems[0].field == "joints[0].axis.direction"
    with pytest.raises(DesignError):
        repo.add({"name": "no composition"})
    assert repo.store.count() == 0


def test_limits_are_enforced(repo: Catalogue, scratch_engine: Engine) -> None:
    with pytest.raises(LimitExceededError):
        repo.add(seed_document("puma560"), limits=Limits(max_joints=3))
    small = Catalogue(
        Repository(scratch_engine), workers=1, options=FAST, limits=Limits(max_joints=3)
    )
    with pytest.raises(LimitExceededError):
        small.add(seed_document("puma560"))
    assert small.add(seed_document("planar_2r_arm")).duplicate_of is None
    report = small.import_items([(1, seed_document("ur5"))], mode="per-item")
    assert report.failed == 1
    assert report.errors[0]["kind"] == "limit-exceeded"
    assert report.errors[0]["field"] == "joints"
    assert repo.store.count() == 1


def test_each_row_keeps_its_classes_and_the_canonical_forms_of_its_level_graphs(
    repo: Catalogue,
) -> None:
    """The classes are those of ``classes_of`` on the stored analysis; the forms
    are the design's, so a search reads them instead of rebuilding the graphs."""
    from catalog.classify import classes_of
    from catalog.isomorphism import FORMS, design_forms

    doc = seed_document("ur5")
    record = repo.store.get(repo.add(doc).id)
    assert record.classification == classes_of(record.analysis)
    assert record.classification["architecture"] == "serial"
    assert record.classification["dof"] == 6
    forms = design_forms(load_design(doc))
    assert record.forms is not None
    assert set(record.forms) == set(FORMS)
    for name, form in forms.items():
        assert record.forms[name] == {"key": form.key, "order": list(form.order)}
    assert record.forms["topology"]["key"] == record.topology_key
    # the six joints and seven links of the UR5 are in its canonical topology order
    named = [n for n in record.forms["topology"]["order"] if n is not None]
    assert len(named) == 13
    assert len(set(named)) == 13


# --- queries -----------------------------------------------------------------------


@pytest.mark.parametrize(
    "filters",
    [
        {"architecture": "serial"},
        {"architecture": "parallel"},
        {"legs": 3},
        {"legs": 6},
        {"notation": "3-_R_RR"},
        {"dof": 6},
        {"dom": 3},
        {"motion": "3T0R"},
        {"overconstrained": True},
        {"overconstrained": False},
        {"architecture": "parallel", "dof": 3, "motion": "3T0R"},
        {"text": "clavel"},
        {"text": "GOSSELIN"},
        {"text": "100%"},
    ],
    ids=lambda f: ",".join(f"{k}={v}" for k, v in f.items()),
)
def test_list_filters(
    seeded: Catalogue, seed_facts: dict[str, dict[str, Any]], filters: dict[str, Any]
) -> None:
    def wanted(facts: dict[str, Any]) -> bool:
        for name, value in filters.items():
            if name == "text":
                if value.lower() not in facts["text"]:
                    return False
            elif facts[name] != value:
                return False
        return True

    expected = {name for name, facts in seed_facts.items() if wanted(facts)}
    rows, cursor = seeded.store.list(**filters, limit=100)
    assert cursor is None
    assert {r.name for r in rows} == expected
    assert seeded.store.count(**filters) == len(expected)
    if "text" not in filters:
        assert expected  # every other filter picks something from the seeds


def test_pagination_visits_every_row_once_in_a_stable_order(seeded: Catalogue) -> None:
    def walk(**filters: Any) -> list[str]:
        seen: list[str] = []
        cursor = None
        while True:
            rows, cursor = seeded.store.list(cursor=cursor, limit=7, **filters)
            assert len(rows) <= 7
            seen += [r.id for r in rows]
            if cursor is None:
                return seen

    first = walk()
    assert len(first) == len(set(first)) == 33
    assert first == walk()
    everything = seeded.store.list(limit=100)[0]
    assert first == [r.id for r in sorted(everything, key=lambda r: (r.created_at, r.id))]
    assert [r.id for r in seeded.store.iter_all(batch_size=5)] == first
    parallel = walk(architecture="parallel")
    assert parallel == [i for i in first if seeded.store.get(i).architecture == "parallel"]
    with pytest.raises(InvalidQueryError):
        seeded.store.list(cursor="not a cursor")
    with pytest.raises(InvalidQueryError):
        seeded.store.list(limit=0)


def test_pagination_is_stable_under_inserts(repo: Catalogue) -> None:
    docs = [doc for _, doc in seed_documents()]
    for doc in docs[:10]:
        repo.add(doc)
    before = [r.id for r in repo.store.list(limit=100)[0]]
    seen: list[str] = []
    added: list[str] = []
    cursor: str | None = None
    while True:
        rows, cursor = repo.store.list(limit=4, cursor=cursor)
        seen += [r.id for r in rows]
        if cursor is None:
            break
        added.append(repo.add(docs[10 + len(added)]).id)  # a design added between pages
    assert len(seen) == len(set(seen))
    assert seen[:10] == before
    assert seen[10:] == added  # the new designs come after every older one


def test_by_key_returns_the_candidates(
    seeded: Catalogue, seed_facts: dict[str, dict[str, Any]]
) -> None:
    for level in ("composition", "composition_unactuated", "topology"):
        key = seed_facts["Planar 3-RRR parallel manipulator"]["keys"][level]
        expected = {n for n, f in seed_facts.items() if f["keys"][level] == key}
        assert {r.name for r in seeded.store.by_key(level, key)} == expected
        assert {r.name for r in seeded.store.by_key(f"{level}_key", key)} == expected
    composition_key = seed_facts["Agile Eye"]["keys"]["composition"]
    assert len(seeded.store.by_key("composition", composition_key)) == 3  # the three 3-_R_RR
    assert seeded.store.by_key("topology", "no such key") == []
    with pytest.raises(InvalidQueryError):
        seeded.store.by_key("geometry", "x")


# --- deduplication -------------------------------------------------------------------


def relabelled(doc: dict[str, Any]) -> dict[str, Any]:
    """The same design with every link and joint renamed and the joints reordered."""
    data = json.loads(canonical_json(load_design(doc)))
    links = {link["id"]: f"body{i}" for i, link in enumerate(reversed(data["links"]))}
    joints = {joint["id"]: f"pair{i}" for i, joint in enumerate(reversed(data["joints"]))}

    def rename(value: Any) -> Any:
        if isinstance(value, str):
            head, sep, tail = value.partition("#")
            if head in joints:
                return joints[head] + sep + tail
            return links.get(value, value)
        if isinstance(value, list):
            return [rename(v) for v in value]
        if isinstance(value, dict):
            return {k: rename(v) for k, v in value.items()}
        return value

    out = copy.deepcopy(data)
    out["name"] = data["name"] + " (relabelled)"
    out["base"] = links[data["base"]]
    out["end_effector"] = links[data["end_effector"]]
    out["links"] = [{**link, "id": links[link["id"]]} for link in reversed(data["links"])]
    out["joints"] = [
        {**joint, "id": joints[joint["id"]], "links": [links[x] for x in joint["links"]]}
        for joint in reversed(data["joints"])
    ]
    out["constraints"] = rename(data.get("constraints", []))
    return out


def test_exact_deduplication(repo: Catalogue) -> None:
    doc = seed_document("scara_rrpr")
    first = repo.add(doc, dedup="exact")
    assert first.duplicate_of is None
    assert repo.add(doc, dedup="exact") == (first.id, first.id)
    reordered = dict(reversed(list(doc.items())))  # same design, keys in another order
    assert repo.add(reordered, dedup="exact").duplicate_of == first.id
    other = repo.add(doc, dedup="none")
    assert other.duplicate_of is None
    assert other.id != first.id
    assert repo.store.count() == 2
    assert [r.id for r in repo.store.by_hash(content_hash(load_design(doc)))] == [
        first.id,
        other.id,
    ]
    with pytest.raises(InvalidQueryError):
        repo.add(doc, dedup="geometry")  # type: ignore[arg-type]


def test_topology_deduplication_finds_a_relabelled_copy(repo: Catalogue) -> None:
    assert repo.seed(SEEDS) == 33
    original = repo.store.list(text="tsai 3-upu")[0]
    assert len(original) == 1
    copy_ = relabelled(seed_document("tsai_3upu"))
    design = load_design(copy_)
    assert content_hash(design) != original[0].content_hash
    assert design_keys(design)["topology"] == original[0].topology_key
    assert repo.add(copy_, dedup="topology") == (original[0].id, original[0].id)
    assert repo.add(copy_, dedup="exact").duplicate_of is None  # not an exact copy
    # unactuated legs: another topology, not a duplicate
    changed = copy.deepcopy(copy_)
    changed["name"] = "3-UPU, nothing actuated"
    for joint in changed["joints"]:
        joint["actuated"] = False
    assert repo.add(changed, dedup="topology").duplicate_of is None
    assert repo.store.count() == 35


# --- bulk imports ------------------------------------------------------------------


def three_items() -> Iterator[tuple[int, dict[str, Any]]]:
    yield 1, seed_document("ur5")
    yield 2, broken_document()
    yield 3, seed_document("planar_3rpr")


def test_all_or_nothing_import_with_a_bad_item_stores_nothing(repo: Catalogue) -> None:
    report = repo.import_items(three_items(), mode="all-or-nothing")
    assert (report.total, report.stored, report.failed) == (3, 0, 1)
    assert not report.committed
    assert report.errors[0]["position"] == 2
    assert report.errors[0]["field"] == "joints[0].axis.direction"
    assert repo.store.count() == 0


def test_per_item_import_stores_the_good_items(repo: Catalogue) -> None:
    report = repo.import_items(three_items(), mode="per-item", source="upload")
    assert (report.total, report.stored, report.failed, report.duplicates) == (3, 2, 1, 0)
    assert report.committed
    assert [e["position"] for e in report.errors] == [2]
    assert report.errors[0]["field"] == "joints[0].axis.direction"
    assert report.errors[0]["kind"] == "invalid-design"
    assert [s["position"] for s in report.stored_items] == [1, 3]
    assert repo.store.count() == 2
    assert {repo.store.get(s["id"]).source for s in report.stored_items} == {"upload#1", "upload#3"}
    assert json.dumps(report.as_dict())


#: a dozen seeds, two of them (the Tripteron and the translational 3-PRRR) of one topology
SOME_SEEDS = (
    "agile_eye.yaml",
    "delta_clavel.yaml",
    "fig2a_planar_four_bar.yaml",
    "fig3b_3prrr_translational.yaml",
    "fig4_planar_3rrr.yaml",
    "gough_stewart_6ups.yaml",
    "planar_2r_arm.yaml",
    "rssr_four_bar.yaml",
    "scara_rrpr.yaml",
    "tripteron.yaml",
    "tsai_3upu.yaml",
    "ur5.yaml",
)


def some_seeds() -> Iterator[tuple[str, dict[str, Any]]]:
    return ((name, doc) for name, doc in seed_documents() if name in SOME_SEEDS)


@pytest.mark.parametrize("mode", ["all-or-nothing", "per-item"])
@pytest.mark.parametrize("dedup", ["exact", "topology"])
def test_importing_twice_adds_nothing(repo: Catalogue, mode: Any, dedup: Any) -> None:
    first = repo.import_items(some_seeds(), mode=mode, dedup=dedup)
    assert first.committed
    assert first.failed == 0
    stored = {s["position"]: s["id"] for s in first.stored_items}
    # seeds of one topology are stored once under topology deduplication
    assert first.stored == (12 if dedup == "exact" else 11)
    assert first.stored + first.duplicates == 12
    if dedup == "topology":
        assert first.duplicate_items == [
            {"position": "tripteron.yaml", "duplicate_of": stored["fig3b_3prrr_translational.yaml"]}
        ]
    again = repo.import_items(some_seeds(), mode=mode, dedup=dedup)
    assert (again.stored, again.duplicates, again.failed) == (0, 12, 0)
    for item in again.duplicate_items:
        if item["position"] in stored:
            assert item["duplicate_of"] == stored[item["position"]]
    assert repo.store.count() == first.stored


def test_seeds_of_one_topology() -> None:
    graphs = [(n, level_graph(load_design(d), "topology")) for n, d in seed_documents()]
    shared = [c for c in classes(graphs) if len(c) > 1]
    assert shared == [["fig3b_3prrr_translational.yaml", "tripteron.yaml"]]


@pytest.mark.parametrize("mode", ["all-or-nothing", "per-item"])
def test_duplicates_within_one_import(repo: Catalogue, mode: Any) -> None:
    doc = seed_document("stanford_arm")
    report = repo.import_items([(1, doc), (2, doc), (3, relabelled(doc))], mode=mode)
    assert (report.stored, report.duplicates) == (2, 1)
    first = report.stored_items[0]["id"]
    assert report.duplicate_items == [{"position": 2, "duplicate_of": first}]
    again = repo.import_items([(1, relabelled(doc)), (2, doc)], mode=mode, dedup="topology")
    assert again.duplicate_items == [
        {"position": 1, "duplicate_of": first},
        {"position": 2, "duplicate_of": first},
    ]
    assert repo.store.count() == 2


def test_all_or_nothing_import_is_invisible_until_it_commits(
    repo: Catalogue, scratch_engine: Engine
) -> None:
    reader = Repository(scratch_engine)
    seen: list[int] = []
    report = repo.import_items(
        seed_documents(), mode="all-or-nothing", progress=lambda r: seen.append(reader.count())
    )
    assert report.stored == 33
    assert seen
    assert set(seen) == {0}
    assert reader.count() == 33


def test_per_item_import_commits_batch_by_batch(repo: Catalogue, scratch_engine: Engine) -> None:
    reader = Repository(scratch_engine)
    seen: list[int] = []
    repo.import_items(
        seed_documents(), mode="per-item", progress=lambda r: seen.append(reader.count())
    )
    assert seen == [10, 20, 30, 33]


def test_import_reads_its_input_lazily(repo: Catalogue) -> None:
    read: list[int] = []

    def items() -> Iterator[tuple[int, dict[str, Any]]]:
        for i, (_, doc) in enumerate(seed_documents(), start=1):
            read.append(i)
            yield i, doc

    at_progress: list[int] = []
    repo.import_items(
        items(), mode="all-or-nothing", progress=lambda r: at_progress.append(len(read))
    )
    assert at_progress[:3] == [10, 20, 30]


def test_import_job_records_progress_and_report(repo: Catalogue) -> None:
    job = repo.store.create_job("import", total=3)
    assert repo.store.get_job(job).status == "queued"
    counts: list[int] = []
    repo.import_items(
        three_items(),
        mode="per-item",
        job_id=job,
        progress=lambda r: counts.append(r.total),
    )
    record = repo.store.get_job(job)
    assert record.status == "done"
    assert (record.total, record.done, record.stored, record.failed) == (3, 3, 2, 1)
    assert record.finished_at is not None
    assert record.finished_at >= record.created_at
    assert record.report is not None
    assert record.report["errors"][0]["position"] == 2
    assert record.report["errors"][0]["field"] == "joints[0].axis.direction"
    assert json.dumps(record.as_dict())
    with pytest.raises(ConflictError):
        repo.store.update_job(job, status="running")
    with pytest.raises(ConflictError):
        repo.import_items(three_items(), job_id=job)
    with pytest.raises(NotFoundError):
        repo.store.get_job("000000000000")

    failing = repo.store.create_job()
    repo.import_items(three_items(), mode="all-or-nothing", job_id=failing)
    assert repo.store.get_job(failing).status == "failed"
    assert repo.store.get_job(failing).report["committed"] is False  # type: ignore[index]


def test_concurrent_imports_store_each_design_once(scratch_engine: Engine) -> None:
    with scratch_engine.begin() as connection:
        connection.execute(text("DELETE FROM designs"))
    docs = list(seed_documents())[:8]
    errors: list[BaseException] = []

    def run() -> None:
        try:
            Catalogue(
                Repository(scratch_engine), workers=1, options=FAST, batch_size=2
            ).import_items(iter(docs), mode="per-item", dedup="exact")
        except BaseException as exc:  # reported below
            errors.append(exc)

    threads = [threading.Thread(target=run) for _ in range(3)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert errors == []
    assert Repository(scratch_engine).count() == 8


# --- rekey and seeds -------------------------------------------------------------------


def test_rekey_repairs_tampered_rows(repo: Catalogue, scratch_engine: Engine) -> None:
    assert repo.seed(SEEDS) == 33
    rows = repo.store.list(limit=3)[0]
    with scratch_engine.begin() as connection:
        connection.execute(
            update(DesignRow)
            .where(DesignRow.id == rows[0].id)
            .values(topology_key="wl-nx-0:stale", key_algorithm="wl-nx-0")
        )
        connection.execute(
            update(DesignRow)
            .where(DesignRow.id == rows[1].id)
            .values(analysis={"stale": True}, dof=99, canonical="{}", content_hash="0" * 64)
        )
    progress: list[tuple[int, int]] = []
    assert repo.rekey(lambda done, total: progress.append((done, total))) == 2
    assert progress[-1] == (33, 33)
    for row in rows:
        fresh = repo.store.get(row.id)
        assert fresh.topology_key == row.topology_key
        assert fresh.key_algorithm == row.key_algorithm
        assert fresh.analysis == row.analysis
        assert (fresh.canonical, fresh.content_hash, fresh.dof) == (
            row.canonical,
            row.content_hash,
            row.dof,
        )
    assert repo.rekey() == 0


def test_rekey_reports_documents_the_library_rejects(
    repo: Catalogue, scratch_engine: Engine
) -> None:
    ident = repo.add(seed_document("ur5")).id
    with scratch_engine.begin() as connection:
        connection.execute(
            update(DesignRow).where(DesignRow.id == ident).values(document=broken_document())
        )
    with pytest.raises(DesignError):
        repo.rekey()
    rejected: list[str] = []
    assert repo.rekey(on_error=lambda i, exc: rejected.append(i)) == 0
    assert rejected == [ident]


def test_rekey_on_a_process_pool_repairs_the_same_rows_and_names_the_rejected(
    repo: Catalogue, scratch_engine: Engine
) -> None:
    """The pages worked out by two processes: the tampered rows repaired as in this
    process, a rejected document's error crossing back whole; ``reanalyse=False``
    keys again and keeps the stored analysis (one it can still read)."""
    assert repo.seed(SEEDS) == 33
    first, second, third = repo.store.list(limit=3)[0]
    broken = repo.add(seed_document("ur5"), dedup="none").id
    noted = {**second.analysis, "note": "stale"}
    with scratch_engine.begin() as connection:
        connection.execute(
            update(DesignRow).where(DesignRow.id == first.id).values(topology_key="stale")
        )
        connection.execute(
            update(DesignRow).where(DesignRow.id == second.id).values(analysis=noted)
        )
        connection.execute(
            update(DesignRow).where(DesignRow.id == third.id).values(analysis={"stale": True})
        )
        connection.execute(
            update(DesignRow).where(DesignRow.id == broken).values(document=broken_document())
        )
    rejected: list[tuple[str, ManipcatError]] = []
    with LocalExecutor(2) as pool:
        kept = repo.rekey(
            on_error=lambda i, exc: rejected.append((i, exc)), reanalyse=False, executor=pool
        )
        assert kept == 2  # the key repaired, the unreadable analysis made again
        assert repo.store.get(first.id).topology_key == first.topology_key
        assert repo.store.get(second.id).analysis == noted  # kept
        assert repo.store.get(third.id).analysis == third.analysis
        assert repo.rekey(on_error=lambda i, exc: None, executor=pool) == 1
    assert repo.store.get(second.id).analysis == second.analysis
    assert [i for i, _ in rejected] == [broken]
    error = rejected[0][1]
    assert isinstance(error, DesignError)
    assert error.problems
    assert error.source == broken


def test_seed_loads_the_whole_folder_once(repo: Catalogue) -> None:
    assert repo.seed(SEEDS) == 33
    assert repo.store.count() == 33
    assert {r.name for r in repo.store.iter_all()} == {
        load_design(doc).name for _, doc in seed_documents()
    }
    assert {r.source for r in repo.store.iter_all()} == {
        f"seeds/{name}" for name, _ in seed_documents()
    }
    assert repo.seed(SEEDS) == 0
    assert repo.seed(SEEDS, only_if_empty=True) == 0
    assert repo.store.count() == 33


def test_seed_refuses_a_broken_folder(repo: Catalogue, tmp_path: Path) -> None:
    (tmp_path / "good.yaml").write_text(yaml.safe_dump(seed_document("ur5")))
    (tmp_path / "bad.yaml").write_text(yaml.safe_dump(broken_document()))
    with pytest.raises(DesignError) as caught:
        repo.seed(tmp_path)
    assert caught.value.problems[0].field == "seeds/bad.yaml:joints[0].axis.direction"
    assert repo.store.count() == 0


def test_topology_deduplication_needs_no_confirmation(
    repo: Catalogue, scratch_engine: Engine
) -> None:
    """The keys are exact: an equal topology key is the duplicate, found without a
    search (so even with no time budget at all)."""
    ident = repo.add(seed_document("gough_stewart_6ups")).id
    hasty = Catalogue(Repository(scratch_engine), workers=1, options=FAST, time_budget=-1.0)
    report = hasty.import_items(
        [(1, relabelled(seed_document("gough_stewart_6ups")))], mode="per-item", dedup="topology"
    )
    assert (report.stored, report.duplicates, report.failed) == (0, 1, 0)
    assert report.duplicate_items == [{"position": 1, "duplicate_of": ident}]
    assert repo.store.count() == 1


def test_a_catalogue_keyed_by_another_algorithm_is_refused_until_rekeyed(
    repo: Catalogue, scratch_engine: Engine
) -> None:
    from catalog.errors import NotMigratedError
    from catalog.isomorphism import KEY_ALGORITHM

    doc = seed_document("tsai_3upu")
    ident = repo.add(doc).id
    repo.add(seed_document("ur5"))
    with scratch_engine.begin() as connection:  # as a catalogue of the former library
        connection.execute(
            update(DesignRow)
            .where(DesignRow.id == ident)
            .values(topology_key="wl-nx-1:53:78:5c0e", key_algorithm="wl-nx-1")
        )
    stale = Catalogue(Repository(scratch_engine), workers=1, options=FAST)
    query = load_design(relabelled(doc))
    with pytest.raises(NotMigratedError, match=r"wl-nx-1 \(1\).*manipcat db rekey") as caught:
        stale.find(query)
    assert caught.value.problems[0].field == "key_algorithm"
    report = stale.import_items([(1, relabelled(doc))], mode="per-item", dedup="topology")
    assert (report.stored, report.failed) == (0, 1)
    assert report.errors[0]["kind"] == "not-migrated"
    assert stale.rekey() == 1
    assert stale.store.get(ident).key_algorithm == KEY_ALGORITHM
    assert [record.id for record, _ in stale.find(query)] == [ident]


def test_a_row_stored_before_the_forms_were_kept_is_found_and_rekeyed(
    repo: Catalogue, scratch_engine: Engine
) -> None:
    """Revision 0003 leaves the forms of older rows null: a search derives them from
    the design (the same mapping), and ``rekey`` stores them."""
    doc = seed_document("gough_stewart_6ups")
    ident = repo.add(doc).id
    query = load_design(relabelled(doc))
    ((found, mapping),) = repo.find(query)
    with scratch_engine.begin() as connection:
        connection.execute(update(DesignRow).where(DesignRow.id == ident).values(forms=None))
    assert repo.store.get(ident).forms is None
    ((again, derived),) = repo.find(query)
    assert (found.id, again.id) == (ident, ident)
    assert derived == mapping
    assert len(mapping.joints) == 18  # six U, six P, six S
    assert repo.rekey() == 1
    assert repo.store.get(ident).forms is not None
    assert repo.find(query)[0][1] == mapping
