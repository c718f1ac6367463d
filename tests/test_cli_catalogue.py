"""The catalogue commands of ``manipcat`` on SQLite and PostgreSQL.

Every test that takes ``database_url`` runs twice: on a new SQLite file and on a
PostgreSQL database made for this module through the ``postgres`` database at
``MANIPCAT_TEST_POSTGRES_URL`` (default
``postgresql+psycopg://postgres@127.0.0.1:5432/postgres``), emptied before each
test and dropped at the end. When the server cannot be reached the PostgreSQL
half is skipped, unless ``MANIPCAT_TEST_REQUIRE_POSTGRES`` is set, which makes
it a failure. The finite-mobility check is off (``MANIPCAT_FINITE_CHECK``): it
is not what these tests are about.
"""

from __future__ import annotations

import copy
import csv
import io
import json
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest
import yaml
from databases import postgres_admin, postgres_database
from sqlalchemy import create_engine, text, update
from typer.testing import CliRunner, Result

from catalog.cli import app
from catalog.resources import serroblib_dir
from catalog.store import Repository, head_revision, make_engine
from catalog.store.models import DesignRow

ROOT = Path(__file__).resolve().parents[1]
SEEDS = ROOT / "seeds"
SERROBLIB_3DOF = serroblib_dir() / "mdl_3dof"
POSTGRES_URL = os.environ.get(
    "MANIPCAT_TEST_POSTGRES_URL", "postgresql+psycopg://postgres@127.0.0.1:5432/postgres"
)
ENV = {"MANIPCAT_FINITE_CHECK": "false"}
SEED_COUNT = 33

__all__ = ["postgres_admin", "postgres_database"]  # fixtures from tests/databases.py


# --- databases ---------------------------------------------------------------------------


@pytest.fixture(params=["sqlite", "postgresql"])
def database_url(request: pytest.FixtureRequest, tmp_path: Path) -> str:
    """An empty database: a new SQLite file, or the module's PostgreSQL database emptied."""
    if request.param == "sqlite":
        return f"sqlite:///{tmp_path / 'catalog.db'}"
    url: str = request.getfixturevalue("postgres_database")
    engine = create_engine(url)
    try:
        with engine.begin() as connection:
            connection.execute(text("DROP SCHEMA public CASCADE"))
            connection.execute(text("CREATE SCHEMA public"))
    finally:
        engine.dispose()
    return url


def run(*args: str | Path, env: dict[str, str] | None = None) -> Result:
    return CliRunner().invoke(app, [str(a) for a in args], env={**ENV, **(env or {})})


def run_json(*args: str | Path, code: int = 0) -> Any:
    result = run(*args, "--json")
    assert result.exit_code == code, result.output
    lines = result.stdout.splitlines()
    assert len(lines) == 1, result.stdout
    return json.loads(lines[0])


def count(url: str) -> int:
    engine = make_engine(url)
    try:
        return Repository(engine).count()
    finally:
        engine.dispose()


def seed_document(name: str) -> dict[str, Any]:
    data = yaml.safe_load((SEEDS / f"{name}.yaml").read_text(encoding="utf-8"))
    assert isinstance(data, dict)
    return data


def variants(n: int) -> list[dict[str, Any]]:
    """``n`` distinct valid designs (the planar 3R arm, renamed)."""
    base = seed_document("planar_3r_arm")
    return [{**copy.deepcopy(base), "name": f"Arm {i}"} for i in range(n)]


def write_jsonl(path: Path, docs: list[dict[str, Any]]) -> Path:
    path.write_text("".join(json.dumps(d) + "\n" for d in docs), encoding="utf-8")
    return path


def relabelled(doc: dict[str, Any], prefix: str) -> tuple[dict[str, Any], dict[str, str]]:
    """The document with every link and joint renamed; also the joint renaming."""
    links = {name: f"{prefix}link{i}" for i, name in enumerate(doc["links"])}
    joints = {j["id"]: f"{prefix}joint{i}" for i, j in enumerate(doc["joints"])}
    out = copy.deepcopy(doc)
    out["name"] = f"{doc['name']} (renamed)"
    out["links"] = [links[name] for name in doc["links"]]
    out["base"] = links[doc["base"]]
    out["end_effector"] = links[doc["end_effector"]]
    for joint in out["joints"]:
        joint["id"] = joints[joint["id"]]
        joint["links"] = [links[name] for name in joint["links"]]
    for constraint in out.get("constraints", []):
        constraint["axes"] = [joints[axis] for axis in constraint["axes"]]
    return out, joints


# --- migrations ----------------------------------------------------------------------------


def test_upgrade_then_check_is_clean(database_url: str) -> None:
    before = run_json("db", "check", "--database-url", database_url, code=1)
    assert before["ok"] is False
    assert before["differences"]
    assert run_json("db", "upgrade", "--database-url", database_url) == {
        "revision": head_revision()
    }
    assert run_json("db", "check", "--database-url", database_url) == {
        "ok": True,
        "differences": [],
    }
    text_mode = run("db", "check", "--database-url", database_url)
    assert text_mode.exit_code == 0
    assert "agrees with the models" in text_mode.stdout
    again = run("db", "upgrade", "--database-url", database_url)
    assert again.exit_code == 0
    assert str(head_revision()) in again.stdout


def test_check_lists_the_differences(database_url: str) -> None:
    run_json("db", "upgrade", "--database-url", database_url)
    engine = make_engine(database_url)
    try:
        with engine.begin() as connection:
            connection.execute(text("DROP INDEX ix_designs_motion"))
    finally:
        engine.dispose()
    result = run("db", "check", "--database-url", database_url)
    assert result.exit_code == 1
    assert "ix_designs_motion" in result.stdout


# --- seeds ---------------------------------------------------------------------------------


def test_seed_is_idempotent(database_url: str, tmp_path: Path) -> None:
    elsewhere = tmp_path / "elsewhere.db"
    env = {"MANIPCAT_DATABASE_URL": f"sqlite:///{elsewhere}"}
    first = run("seed", "--database-url", database_url, "--json", env=env)
    assert first.exit_code == 0, first.output
    assert json.loads(first.stdout) == {"seeded": SEED_COUNT}
    assert run_json("seed", "--database-url", database_url) == {"seeded": 0}
    assert count(database_url) == SEED_COUNT
    assert not elsewhere.exists()  # --database-url overrides MANIPCAT_DATABASE_URL
    # the URL from the environment when no option is given
    from_env = run("seed", SEEDS, "--json", env={"MANIPCAT_DATABASE_URL": database_url})
    assert from_env.exit_code == 0
    assert json.loads(from_env.stdout) == {"seeded": 0}


# --- imports -------------------------------------------------------------------------------


def test_import_per_item_and_all_or_nothing(database_url: str, tmp_path: Path) -> None:
    docs = variants(5)
    docs[2]["joints"][1]["axis"]["direction"] = [0, 0, 0]
    path = write_jsonl(tmp_path / "designs.jsonl", docs)

    whole = run_json("import", path, "--database-url", database_url, code=2)
    assert whole["mode"] == "all-or-nothing"
    assert whole["committed"] is False
    assert (whole["stored"], whole["failed"]) == (0, 1)
    assert count(database_url) == 0

    result = run("import", path, "--mode", "per-item", "--database-url", database_url, "--json")
    assert result.exit_code == 2, result.output
    report = json.loads(result.stdout)
    assert set(report) == {
        "mode",
        "dedup",
        "committed",
        "total",
        "stored",
        "duplicates",
        "failed",
        "stored_items",
        "duplicate_items",
        "errors",
    }
    assert (report["total"], report["stored"], report["failed"]) == (5, 4, 1)
    (error,) = report["errors"]
    assert error["position"] == f"{path}:3"
    assert error["field"] == "joints[1].axis.direction"
    assert [item["position"] for item in report["stored_items"]] == [
        f"{path}:{line}" for line in (1, 2, 4, 5)
    ]
    assert count(database_url) == 4

    text_mode = run("import", path, "--mode", "per-item", "--database-url", database_url)
    assert text_mode.exit_code == 2
    assert "joints[1].axis.direction" in text_mode.stdout
    assert "stored 0, duplicates 4, failed 1" in text_mode.stdout


def test_per_item_import_goes_on_after_an_unreadable_record(
    database_url: str, tmp_path: Path
) -> None:
    lines = [json.dumps(d) for d in variants(3)]
    lines.insert(1, '{"name": "truncated')
    path = tmp_path / "designs.jsonl"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    report = run_json("import", path, "--mode", "per-item", "--database-url", database_url, code=2)
    assert (report["stored"], report["failed"]) == (3, 1)
    assert report["errors"][0]["position"] == f"{path}:2"
    assert report["errors"][0]["kind"] == "invalid-input"
    # all or nothing, an unreadable input ends the import and stores nothing
    more = tmp_path / "more.jsonl"
    more.write_text(json.dumps(variants(4)[3]) + "\n{oops\n", encoding="utf-8")
    failed = run_json("import", more, "--database-url", database_url, code=2)
    assert f"{more}:2" in failed["error"]["message"]
    assert count(database_url) == 3


def test_import_twice_with_exact_dedup_adds_nothing(database_url: str, tmp_path: Path) -> None:
    path = tmp_path / "designs.json"
    path.write_text(json.dumps(variants(3)), encoding="utf-8")
    first = run_json("import", path, "--dedup", "exact", "--database-url", database_url)
    assert (first["stored"], first["duplicates"]) == (3, 0)
    second = run_json("import", path, "--dedup", "exact", "--database-url", database_url)
    assert (second["stored"], second["duplicates"], second["failed"]) == (0, 3, 0)
    ids = {item["id"] for item in first["stored_items"]}
    assert {d["duplicate_of"] for d in second["duplicate_items"]} == ids
    assert count(database_url) == 3
    # without deduplication the copies are stored
    third = run_json("import", path, "--dedup", "none", "--database-url", database_url)
    assert third["stored"] == 3
    assert count(database_url) == 6


def test_import_serroblib_tables(database_url: str) -> None:
    result = run("import", "--format", "serroblib", SERROBLIB_3DOF, "--database-url", database_url)
    assert result.exit_code == 0, result.output
    assert "stored 8" in result.stdout
    report = run_json(
        "import", "--format", "serroblib", SERROBLIB_3DOF, "--database-url", database_url
    )
    assert (report["total"], report["stored"], report["duplicates"]) == (8, 0, 8)
    assert all(d["position"].endswith(".csv:3") for d in report["duplicate_items"])
    engine = make_engine(database_url)
    try:
        rows, _ = Repository(engine).list(architecture="serial", limit=100)
    finally:
        engine.dispose()
    assert sorted(r.name for r in rows) == [
        f"S3{t}1" for t in ("PPP", "PPR", "PRP", "PRR", "RPP", "RPR", "RRP", "RRR")
    ]


# --- search, reports, rekey ------------------------------------------------------------------


def test_find_a_renamed_seed(database_url: str, tmp_path: Path) -> None:
    run_json("seed", "--database-url", database_url)
    engine = make_engine(database_url)
    try:
        (stored,), _ = Repository(engine).list(text="planar 3r arm")
    finally:
        engine.dispose()
    renamed, joints = relabelled(seed_document("planar_3r_arm"), "q")
    query = tmp_path / "renamed.yaml"
    query.write_text(yaml.safe_dump(renamed), encoding="utf-8")

    result = run("find", query, "--database-url", database_url, "--json")
    assert result.exit_code == 0, result.output
    hits = [json.loads(line) for line in result.stdout.splitlines()]
    assert [hit["id"] for hit in hits] == [stored.id]
    (hit,) = hits
    assert hit["name"] == "Planar 3R arm"
    assert hit["level"] == "topology"
    assert hit["mapping"]["joints"] == {new: old for old, new in joints.items()}
    assert hit["mapping"]["links"]["qlink0"] == "L0"

    text_mode = run("find", query, "--database-url", database_url)
    assert text_mode.exit_code == 0
    assert f"{stored.id}  (Planar 3R arm)" in text_mode.stdout
    assert "qjoint0->J1" in text_mode.stdout

    # composition without actuation: every serial chain of three R joints
    loose = run("find", query, "--level", "composition", "--ignore-actuation", "--json",
                "--database-url", database_url)  # fmt: skip
    assert loose.exit_code == 0
    assert stored.id in {json.loads(line)["id"] for line in loose.stdout.splitlines()}
    loose_topology = run("find", query, "--ignore-actuation", "--json",
                         "--database-url", database_url)  # fmt: skip
    assert stored.id in {json.loads(line)["id"] for line in loose_topology.stdout.splitlines()}

    # --in searches files instead of the catalogue
    files = run("find", query, "--in", SEEDS, "--json")
    assert files.exit_code == 0, files.output
    assert [json.loads(line)["id"] for line in files.stdout.splitlines()] == [
        str(SEEDS / "planar_3r_arm.yaml")
    ]


def test_find_with_no_match(database_url: str, tmp_path: Path) -> None:
    run_json("db", "upgrade", "--database-url", database_url)
    query = tmp_path / "arm.yaml"
    query.write_text(yaml.safe_dump(seed_document("ur5")), encoding="utf-8")
    result = run("find", query, "--database-url", database_url)
    assert result.exit_code == 0
    assert "no isomorphic design" in result.stdout


def test_report_in_each_format(database_url: str, tmp_path: Path) -> None:
    run_json("seed", "--database-url", database_url)
    as_json = run("report", "--format", "json", "--database-url", database_url)
    assert as_json.exit_code == 0, as_json.output
    data = json.loads(as_json.stdout)
    assert data["total"] == SEED_COUNT
    assert len(data["designs"]) == SEED_COUNT

    as_csv = run("report", "--format", "csv", "--database-url", database_url)
    assert as_csv.exit_code == 0
    rows = list(csv.reader(io.StringIO(as_csv.stdout)))
    assert len(rows) == SEED_COUNT + 1

    as_md = run("report", "--format", "md", "--database-url", database_url)
    assert as_md.exit_code == 0
    assert as_md.stdout.startswith("# Classification report")

    page = tmp_path / "report.html"
    written = run_json("report", "--format", "html", "-o", page, "--database-url", database_url)
    assert written == {"output": str(page), "format": "html", "designs": SEED_COUNT}
    html = page.read_text(encoding="utf-8")
    assert html.lstrip().lower().startswith("<!doctype html")
    assert "<svg" in html

    serial = run("report", "--architecture", "serial", "--database-url", database_url)
    serial_data = json.loads(serial.stdout)
    assert 0 < serial_data["total"] < SEED_COUNT
    assert {d["classes"]["architecture"] for d in serial_data["designs"]} == {"serial"}
    planar = run("report", "--text", "planar", "--dof", "3", "--title", "Planar",
                 "--database-url", database_url)  # fmt: skip
    assert json.loads(planar.stdout)["title"] == "Planar"


def test_rekey(database_url: str) -> None:
    run_json("seed", "--database-url", database_url)
    assert run_json("db", "rekey", "--database-url", database_url) == {"rekeyed": 0}
    engine = make_engine(database_url)
    try:
        (row,), _ = Repository(engine).list(text="ur5")
        with engine.begin() as connection:
            connection.execute(
                update(DesignRow)
                .where(DesignRow.id == row.id)
                .values(topology_key="stale", dof=None)
            )
    finally:
        engine.dispose()
    result = run("db", "rekey", "--database-url", database_url)
    assert result.exit_code == 0, result.output
    assert "rekeyed 1 design" in result.stdout
    assert run_json("db", "rekey", "--database-url", database_url) == {"rekeyed": 0}
    engine = make_engine(database_url)
    try:
        assert Repository(engine).get(row.id).topology_key == row.topology_key
    finally:
        engine.dispose()


# --- errors ---------------------------------------------------------------------------------


def test_error_paths(database_url: str, tmp_path: Path) -> None:
    missing = tmp_path / "missing.yaml"
    result = run("import", missing, "--database-url", database_url)
    assert result.exit_code == 2
    assert f"{missing}: no such file or directory" in result.stderr
    error = run_json("import", missing, "--database-url", database_url, code=2)["error"]
    assert error["kind"] == "invalid-input"

    invalid = seed_document("planar_3r_arm")
    invalid["joints"][0]["type"] = "Q"
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump(invalid), encoding="utf-8")
    result = run("import", bad, "--database-url", database_url)
    assert result.exit_code == 2
    assert "joints[0].type" in result.stdout
    report = run_json("import", bad, "--database-url", database_url, code=2)
    assert report["errors"][0]["field"] == "joints[0].type"
    assert report["errors"][0]["position"] == f"{bad}#1"

    urdf = run("import", bad, "--format", "urdf", "--database-url", database_url)
    assert urdf.exit_code == 2
    assert "not well-formed XML" in urdf.stderr

    fresh = f"sqlite:///{tmp_path / 'new.db'}"
    for command in (["report"], ["db", "rekey"]):
        result = run(*command, "--database-url", fresh)
        assert result.exit_code == 2, command
        assert "manipcat db upgrade" in result.stderr
    assert not (tmp_path / "new.db").exists()

    design_error = run("find", bad, "--database-url", database_url, "--json")
    assert design_error.exit_code == 2
    assert json.loads(design_error.stdout)["error"]["problems"][0]["field"] == "joints[0].type"

    unreachable = run("report", "--database-url", "postgresql://nobody@127.0.0.1:1/none")
    assert unreachable.exit_code == 2
    assert "database error" in unreachable.stderr

    bad_setting = run("seed", "--database-url", database_url, env={"MANIPCAT_MAX_JOINTS": "0"})
    assert bad_setting.exit_code == 2
    assert "MANIPCAT_MAX_JOINTS" in bad_setting.stderr


def test_serve_runs_uvicorn_with_the_settings(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    import uvicorn

    calls: list[tuple[tuple[Any, ...], dict[str, Any], str | None]] = []

    def fake_run(*args: Any, **kwargs: Any) -> None:
        calls.append((args, kwargs, os.environ.get("MANIPCAT_DATABASE_URL")))

    monkeypatch.setattr(uvicorn, "run", fake_run)
    monkeypatch.setenv("MANIPCAT_DATABASE_URL", "sqlite:///unused.db")
    url = f"sqlite:///{tmp_path / 'served.db'}"
    result = run("serve", "--host", "0.0.0.0", "--port", "8123", "--database-url", url, "--json")
    assert result.exit_code == 0, result.output
    assert json.loads(result.stdout)["serving"] == "http://0.0.0.0:8123"
    assert calls == [
        (("service.app:create_app",), {"factory": True, "host": "0.0.0.0", "port": 8123}, url)
    ]


def test_serve_takes_the_compiled_http_parser_and_event_loop() -> None:
    """``manipcat serve`` leaves uvicorn's choices at auto: with the install's
    httptools and uvloop it parses HTTP with httptools and loops on uvloop (not the
    pure-Python h11 and asyncio's loop; uvloop is not installed on Windows)."""
    import uvicorn

    config = uvicorn.Config("service.app:create_app", factory=True)
    config.load()
    assert config.http_protocol_class.__name__ == "HttpToolsProtocol"
    loop = "asyncio" if sys.platform == "win32" else "uvloop"
    assert config.get_loop_factory().__module__.split(".")[0] == loop


def test_the_catalogue_imports_no_web_code() -> None:
    code = (
        "import sys, catalog.cli, catalog.io.bulk, catalog.store, catalog.settings\n"
        "web = sorted(m for m in sys.modules if m.split('.')[0] in ('fastapi', 'service', "
        "'starlette', 'uvicorn'))\n"
        "assert not web, web\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True, cwd=ROOT)


def test_import_every_serroblib_table(database_url: str) -> None:
    """The whole library: 1234 serial chains in 96 tables, each stored with its analysis."""
    folder = SERROBLIB_3DOF.parent
    report = run_json("import", "--format", "serroblib", folder, "--database-url", database_url)
    assert (report["total"], report["stored"], report["failed"]) == (1234, 1234, 0)
    assert count(database_url) == 1234
    engine = make_engine(database_url)
    try:
        repo = Repository(engine)
        # every chain is serial with one DOF per joint, as its name says
        for record in repo.iter_all():
            assert record.architecture == "serial"
            assert record.dof == int(record.name[1])
    finally:
        engine.dispose()


def test_analyze_reads_its_limits_and_budget_from_the_settings():
    """The CLI analyses as the service does: with the settings' limits and options."""
    ur5 = SEEDS / "ur5.yaml"
    within = run("analyze", ur5, "--json", "--instantaneous")
    assert within.exit_code == 0, within.output
    over = run("analyze", ur5, "--json", env={"MANIPCAT_MAX_JOINTS": "4"})
    assert over.exit_code == 2
    error = json.loads(over.output.strip().splitlines()[-1])["error"]
    assert error["kind"] == "limit-exceeded"
    assert error["problems"][0]["field"] == "joints"
    slow = run("analyze", ur5, "--json", env={"MANIPCAT_ANALYSIS_TIME_BUDGET": "1e-9"})
    assert slow.exit_code == 2
    assert json.loads(slow.output.strip().splitlines()[-1])["error"]["kind"] == (
        "time-budget-exceeded"
    )


def test_analyze_takes_the_finite_check_from_the_settings():
    """``MANIPCAT_FINITE_CHECK`` governs the CLI's analysis as it governs the service's;
    ``--instantaneous`` turns the check off for one call."""
    ur5 = SEEDS / "ur5.yaml"

    def finite_checked(*args: str, env: dict[str, str]) -> bool:
        result = run("analyze", ur5, "--json", *args, env=env)
        assert result.exit_code == 0, result.output
        return json.loads(result.output.strip().splitlines()[-1])["finite_checked"]

    assert finite_checked(env={"MANIPCAT_FINITE_CHECK": "true"}) is True
    assert finite_checked(env={"MANIPCAT_FINITE_CHECK": "false"}) is False
    assert finite_checked("--instantaneous", env={"MANIPCAT_FINITE_CHECK": "true"}) is False
