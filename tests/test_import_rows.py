"""Rows prepared for an import, with their JSON columns as text, on both databases.

A worker of an import hands back each row with ``document``, ``analysis``,
``classification`` and ``forms`` already encoded (``prepare_rows``), so that the
importing process neither decodes nor encodes them again. That must change
nothing stored: each text is ``json.dumps`` of the value the entry holds, the
failures are those of ``prepare_batch``, and a row inserted as texts is stored
with the same text (and reads back the same) as the row inserted as values.
"""

from __future__ import annotations

import itertools
import json
from pathlib import Path
from typing import Any

import pytest
import yaml
from databases import engine, new_database, postgres_admin
from sqlalchemy import Engine, text

from catalog.catalogue.entry import (
    Failure,
    encoded_row_values,
    make_entry,
    prepare_batch,
    prepare_rows,
    row_values,
)
from catalog.io.serroblib import read_tables, row_to_document
from catalog.kinematics.motion import MobilityOptions
from catalog.limits import DEFAULT_LIMITS
from catalog.model import design_dict
from catalog.resources import serroblib_dir
from catalog.store import Repository
from catalog.topology.serial_code import decode, enumerate_codes

__all__ = ["engine", "new_database", "postgres_admin"]

SEEDS = Path(__file__).resolve().parents[1] / "seeds"
JSON_COLUMNS = ("document", "analysis", "classification", "forms")


def documents() -> list[dict[str, Any]]:
    """The seeds, every 25th SerRobLib row, 60 generated serial chains, and two
    invalid documents."""
    seeds = [yaml.safe_load(p.read_text(encoding="utf-8")) for p in sorted(SEEDS.glob("*.yaml"))]
    rows = [row_to_document(row) for row in list(read_tables(serroblib_dir()))[::25]]
    codes = itertools.chain(enumerate_codes(5), enumerate_codes(6))
    generated = [
        json.loads(json.dumps(design_dict(decode(code, verify=False))))
        for code in itertools.islice(codes, 60)
    ]
    broken = [{"name": "no joints", "links": ["base"], "joints": []}, {"name": 3}]
    return seeds + rows + generated + broken


@pytest.fixture(scope="module")
def items() -> list[tuple[int, dict[str, Any]]]:
    return list(enumerate(documents()))


@pytest.mark.parametrize("finite", [True, False])
def test_rows_are_the_entries_values_as_json_text(
    items: list[tuple[int, dict[str, Any]]], finite: bool
) -> None:
    options = MobilityOptions(finite=finite)
    rows = prepare_rows(items, "file", options, DEFAULT_LIMITS)
    entries = prepare_batch(items, "file", options, DEFAULT_LIMITS)
    assert [p for p, _ in rows] == [p for p, _ in entries] == [p for p, _ in items]
    failed = 0
    for (_, row), (_, entry) in zip(rows, entries, strict=True):
        if isinstance(entry, Failure):
            assert row == entry
            failed += 1
            continue
        assert isinstance(row, dict)
        values = row_values(entry)
        assert set(row) == set(values)
        for column in JSON_COLUMNS:
            assert row[column] == json.dumps(values[column])
            assert json.loads(row[column]) == values[column]
        assert {k: v for k, v in row.items() if k not in JSON_COLUMNS} == {
            k: v for k, v in values.items() if k not in JSON_COLUMNS
        }
    assert failed == 2  # the two invalid documents


def test_an_entry_made_apart_encodes_the_same() -> None:
    """An entry without its kept texts (one read back, one sent by a worker) is
    encoded by ``json.dumps`` of its values: the same texts."""
    document = yaml.safe_load((SEEDS / "delta_clavel.yaml").read_text(encoding="utf-8"))
    entry = make_entry(document, source="0", options=MobilityOptions(), limits=DEFAULT_LIMITS)
    assert entry.texts_  # kept while prepared
    kept = encoded_row_values(entry)
    (_, bare), *_ = prepare_batch([(0, document)], None, MobilityOptions(), DEFAULT_LIMITS)
    assert not isinstance(bare, Failure)
    assert not bare.texts_
    assert encoded_row_values(bare) == kept


def stored_texts(engine: Engine, ident: str) -> tuple[Any, ...]:
    columns = ", ".join(f"CAST({c} AS TEXT)" for c in JSON_COLUMNS)
    with engine.connect() as connection:
        found = connection.execute(
            text(f"SELECT {columns} FROM designs WHERE id = :id"), {"id": ident}
        ).one()
    return tuple(found)


def test_rows_as_text_are_stored_as_rows_as_values(
    engine: Engine, items: list[tuple[int, dict[str, Any]]]
) -> None:
    store = Repository(engine)
    options = MobilityOptions()
    chosen = items[:40:4] + items[-10:]
    entries = [
        (p, e)
        for p, e in prepare_batch(chosen, "file", options, DEFAULT_LIMITS)
        if not isinstance(e, Failure)
    ]
    as_values = [(p, row_values(e)) for p, e in entries]
    as_texts = [(p, r) for p, r in prepare_rows(chosen, "file", options, DEFAULT_LIMITS)]
    as_texts = [(p, r) for p, r in as_texts if not isinstance(r, Failure)]
    assert len(as_texts) == len(as_values) > 10
    # one batch mixing both forms, and one of each
    mixed = [as_values[k] if k % 2 else as_texts[k] for k in range(len(as_values))]
    with store.writing() as session:
        first, _ = store.insert_rows(session, as_values, "none")
        second, _ = store.insert_rows(session, as_texts, "none")
        third, _ = store.insert_rows(session, mixed, "none")
    postgres = engine.dialect.name == "postgresql"
    for (_, a), (_, b), (_, c), (_, values) in zip(first, second, third, as_values, strict=True):
        texts = stored_texts(engine, a)
        assert stored_texts(engine, b) == texts == stored_texts(engine, c)
        # the document is kept as given (json on PostgreSQL), jsonb is normalised
        assert texts[0] == json.dumps(values["document"])
        if not postgres:
            assert texts == tuple(json.dumps(values[k]) for k in JSON_COLUMNS)
        record, again = store.get(a), store.get(b)
        assert record.document == again.document == values["document"]
        assert record.analysis == again.analysis == values["analysis"]
        assert record.classification == again.classification == values["classification"]


def test_duplicates_found_among_rows_as_text(
    engine: Engine, items: list[tuple[int, dict[str, Any]]]
) -> None:
    """Deduplication reads the key columns, which stay plain values."""
    with engine.begin() as connection:
        connection.execute(text("DELETE FROM designs"))
    store = Repository(engine)
    rows = [
        (p, r)
        for p, r in prepare_rows(items[:3], "file", MobilityOptions(), DEFAULT_LIMITS)
        if not isinstance(r, Failure)
    ]
    with store.writing(lock=True) as session:
        stored, duplicates = store.insert_rows(session, rows + rows, "exact")
    assert [p for p, _ in stored] == [p for p, _ in rows]
    assert [(p, i) for p, i in duplicates] == stored
