"""The streaming readers of bulk inputs: formats, folders, archives, SerRobLib, positions."""

from __future__ import annotations

import io
import json
import tracemalloc
import zipfile
from pathlib import Path
from typing import Any

import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from catalog.errors import InputFormatError
from catalog.io.bulk import iter_paths, iter_stream, position_of, read_bytes, sniff
from catalog.resources import serroblib_dir

ROOT = Path(__file__).resolve().parents[1]
SERROBLIB = serroblib_dir()
MDL_3DOF = SERROBLIB / "mdl_3dof"


def doc(name: str, **extra: Any) -> dict[str, Any]:
    return {"format": "manipcat/1", "name": name, "notation": "RRR", **extra}


def write(path: Path, text: str) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text, encoding="utf-8")
    return path


def read(path: Path, fmt: Any = "auto", **kwargs: Any) -> list[tuple[str, Any]]:
    return list(iter_paths([path], fmt, **kwargs))


def names(items: list[tuple[str, Any]]) -> list[str]:
    return [d["name"] for _, d in items]


# --- the formats -------------------------------------------------------------------------


def test_json_array(tmp_path: Path) -> None:
    docs = [doc("a"), doc("b", references=["x"]), doc("c")]
    path = write(tmp_path / "many.json", json.dumps(docs, indent=2))
    items = read(path)
    assert [p for p, _ in items] == [f"{path}#1", f"{path}#2", f"{path}#3"]
    assert [d for _, d in items] == docs


def test_json_single_object_and_empty_array(tmp_path: Path) -> None:
    one = write(tmp_path / "one.json", json.dumps(doc("solo")))
    assert read(one) == [(f"{one}#1", doc("solo"))]
    empty = write(tmp_path / "empty.json", " [ ] \n")
    assert read(empty) == []


def test_json_lines_positions_are_lines(tmp_path: Path) -> None:
    text = json.dumps(doc("a")) + "\n\n" + json.dumps(doc("b")) + "\r\n" + json.dumps(doc("c"))
    path = write(tmp_path / "many.jsonl", text)
    items = read(path)
    assert [p for p, _ in items] == [f"{path}:1", f"{path}:3", f"{path}:4"]
    assert names(items) == ["a", "b", "c"]


def test_json_lines_keeps_a_line_separator_inside_a_string(tmp_path: Path) -> None:
    # U+2028 is a line break to str.splitlines but may stand raw in a JSON string
    record = doc("a\u2028b")
    path = tmp_path / "sep.jsonl"
    path.write_text(json.dumps(record, ensure_ascii=False) + "\n", encoding="utf-8")
    assert read(path) == [(f"{path}:1", record)]


def test_multi_document_yaml(tmp_path: Path) -> None:
    text = "---\n" + yaml.safe_dump(doc("a")) + "---\n---\n" + yaml.safe_dump(doc("b"))
    path = write(tmp_path / "many.yaml", text)
    items = read(path)
    # the empty document between them keeps its number
    assert [p for p, _ in items] == [f"{path}#1", f"{path}#3"]
    assert names(items) == ["a", "b"]


def test_the_format_option_overrides_the_suffix(tmp_path: Path) -> None:
    path = write(tmp_path / "designs.txt", json.dumps(doc("a")) + "\n" + json.dumps(doc("b")))
    with pytest.raises(InputFormatError, match="suffix"):
        read(path)
    assert names(read(path, "jsonl")) == ["a", "b"]


def test_binary_and_text_streams_agree() -> None:
    text = json.dumps([doc("a"), doc("ü")])
    from_bytes = list(iter_stream(io.BytesIO(text.encode()), "json", "body"))
    from_text = list(iter_stream(io.StringIO(text), "json", "body"))
    with_bom = list(iter_stream(io.BytesIO(b"\xef\xbb\xbf" + text.encode()), "json", "body"))
    assert from_bytes == from_text == with_bom == [("body#1", doc("a")), ("body#2", doc("ü"))]
    assert list(read_bytes(b"a: 1\n---\nb: 2\n", "yaml", "body")) == [
        ("body#1", {"a": 1}),
        ("body#2", {"b": 2}),
    ]


# --- folders, archives, SerRobLib ----------------------------------------------------------


def test_folder_recursively_sorted(tmp_path: Path) -> None:
    root = tmp_path / "designs"
    write(root / "b.yaml", yaml.safe_dump(doc("b")))
    write(root / "a.json", json.dumps([doc("a1"), doc("a2")]))
    write(root / "sub" / "c.jsonl", json.dumps(doc("c")))
    write(root / "notes.txt", "not a design")
    with zipfile.ZipFile(root / "z.zip", "w") as archive:
        archive.writestr("inner.yaml", yaml.safe_dump(doc("z")))
    items = read(root)
    assert names(items) == ["a1", "a2", "b", "c", "z"]
    assert [p for p, _ in items] == [
        f"{root / 'a.json'}#1",
        f"{root / 'a.json'}#2",
        f"{root / 'b.yaml'}#1",
        f"{root / 'sub' / 'c.jsonl'}:1",
        f"{root / 'z.zip'}/inner.yaml#1",
    ]


def test_zip_archive_member_by_member(tmp_path: Path) -> None:
    path = tmp_path / "designs.zip"
    with zipfile.ZipFile(path, "w", compression=zipfile.ZIP_DEFLATED) as archive:
        archive.writestr("sub/", "")
        archive.writestr("sub/two.yaml", yaml.safe_dump_all([doc("t1"), doc("t2")]))
        archive.writestr("one.json", json.dumps([doc("o")]))
        archive.writestr("lines.ndjson", json.dumps(doc("l")) + "\n")
        archive.writestr("__MACOSX/._one.json", b"\x00\x05\x16\x07")
        archive.writestr("README.md", "# not a design")
    items = read(path)
    assert [p for p, _ in items] == [
        f"{path}/lines.ndjson:1",
        f"{path}/one.json#1",
        f"{path}/sub/two.yaml#1",
        f"{path}/sub/two.yaml#2",
    ]
    assert names(items) == ["l", "o", "t1", "t2"]


def test_serroblib_tables(tmp_path: Path) -> None:
    items = read(MDL_3DOF, "serroblib")
    assert len(items) == 8
    assert all(p.startswith(str(MDL_3DOF)) and p.endswith(".csv:3") for p, _ in items)
    assert [d["name"] for _, d in items] == sorted(d["name"] for _, d in items)
    assert all(d["format"] == "manipcat/1" and len(d["joints"]) == 3 for _, d in items)
    single = read(MDL_3DOF / "S3RRR.csv", "serroblib")
    assert [(p, d["name"]) for p, d in single] == [(f"{MDL_3DOF / 'S3RRR.csv'}:3", "S3RRR1")]


# --- malformed input ---------------------------------------------------------------------


@pytest.mark.parametrize(
    ("name", "text", "position", "detail"),
    [
        ("bad.json", '[{"name": "a"},\n {"name": }]', "#2", "line 2 column 11"),
        ("bad.json", '[{"name": "a"}, {"name": "b"},]', "#3", "comma"),
        ("bad.json", '[{"name": "a"}', "#1", "not closed"),
        ("bad.json", '[{"name": "a"}] []', "#1", "extra data"),
        ("bad.json", "", "#1", "empty"),
        ("bad.jsonl", '{"name": "a"}\n{"name": \n', ":2", "not valid JSON"),
        ("bad.yaml", "name: a\n---\nname: [b\n", "#2", "not valid YAML"),
    ],
)
def test_malformed_input_names_the_position(
    tmp_path: Path, name: str, text: str, position: str, detail: str
) -> None:
    path = write(tmp_path / name, text)
    with pytest.raises(InputFormatError) as caught:
        read(path)
    where = f"{path}{position}"
    assert str(caught.value).startswith(f"{where}: ")
    assert detail in str(caught.value)
    assert position_of(caught.value) == where
    assert caught.value.kind == "invalid-input"


def test_documents_before_an_error_are_read(tmp_path: Path) -> None:
    path = write(tmp_path / "bad.json", '[{"name": "a"}, {"name": "b"}, oops]')
    items = iter_paths([path])
    assert next(items) == (f"{path}#1", {"name": "a"})
    assert next(items) == (f"{path}#2", {"name": "b"})
    with pytest.raises(InputFormatError, match=r"#3: not valid JSON"):
        next(items)


def test_not_utf8(tmp_path: Path) -> None:
    path = tmp_path / "latin.json"
    path.write_bytes('[{"name": "caf\u00e9"}]'.encode("latin-1"))
    with pytest.raises(InputFormatError, match="not UTF-8"):
        read(path)


def test_missing_paths_bad_archives_and_urdf(tmp_path: Path) -> None:
    with pytest.raises(InputFormatError, match="no such file"):
        read(tmp_path / "nowhere.yaml")
    with pytest.raises(InputFormatError, match="no such file"):
        read(tmp_path / "nowhere", "serroblib")
    fake = write(tmp_path / "fake.zip", "not an archive")
    with pytest.raises(InputFormatError, match="not a readable zip archive"):
        read(fake)
    urdf = write(tmp_path / "arm.urdf", "<robot name='arm'/>")
    with pytest.raises(InputFormatError, match="the robot has no <link>"):
        read(urdf)
    with pytest.raises(InputFormatError, match="the robot has no <link>"):
        read(tmp_path, "urdf")
    with pytest.raises(InputFormatError, match="unknown format"):
        read(tmp_path, "xml")


def test_damaged_archive_member(tmp_path: Path) -> None:
    path = tmp_path / "damaged.zip"
    with zipfile.ZipFile(path, "w", compression=zipfile.ZIP_STORED) as archive:
        archive.writestr("a.json", json.dumps([doc("a")]))
    data = bytearray(path.read_bytes())
    offset = data.index(b'"a"')
    data[offset + 1] = ord("b")  # the stored bytes no longer match their CRC
    path.write_bytes(bytes(data))
    with pytest.raises(InputFormatError, match=r"damaged.zip/a.json: cannot read"):
        read(path)


def test_serroblib_errors_name_file_and_line(tmp_path: Path) -> None:
    table = (MDL_3DOF / "S3RRR.csv").read_text(encoding="utf-8").splitlines()
    cells = table[2].split(";")
    cells[1] = "X"  # joint 1 of unknown type
    path = write(tmp_path / "S3RRR.csv", "\n".join([*table[:2], ";".join(cells)]) + "\n")
    with pytest.raises(InputFormatError) as caught:
        read(path, "serroblib")
    assert position_of(caught.value) == f"{path}:3"
    assert "unknown joint type" in str(caught.value)


def test_on_error_skips_to_the_next_input(tmp_path: Path) -> None:
    root = tmp_path / "designs"
    write(root / "a.yaml", yaml.safe_dump(doc("a")))
    write(root / "b.json", '[{"name": "b1"}, {"name": ')
    write(root / "c.jsonl", '{"name": "c1"}\nnot json\n{"name": "c3"}\n')
    write(root / "d.yaml", yaml.safe_dump(doc("d")))
    errors: list[tuple[str, InputFormatError]] = []
    items = list(
        iter_paths([root, tmp_path / "missing"], on_error=lambda p, e: errors.append((p, e)))
    )
    assert [d["name"] for _, d in items] == ["a", "b1", "c1", "c3", "d"]
    assert [p for p, _ in errors] == [
        f"{root / 'b.json'}#2",
        f"{root / 'c.jsonl'}:2",
        str(tmp_path / "missing"),
    ]
    assert all(isinstance(e, InputFormatError) for _, e in errors)


# --- the JSON array, streamed --------------------------------------------------------------


def test_json_array_larger_than_the_chunk(tmp_path: Path) -> None:
    docs = [
        doc(f"design {i}", description="x" * (i % 50) * 40, values=[i, i / 7, -i * 1e-5])
        for i in range(400)
    ]
    docs.append(doc("big", description="y" * 20_000))  # one value many chunks long
    text = json.dumps(docs, indent=1)
    path = write(tmp_path / "big.json", text)
    assert len(text) > 100 * 1024
    for chunk_size in (1, 7, 1024, 64 * 1024):
        items = read(path, chunk_size=chunk_size)
        assert [d for _, d in items] == docs
        assert items[-1][0] == f"{path}#{len(docs)}"


def test_json_array_memory_is_flat(tmp_path: Path) -> None:
    record = doc("d", joints=[{"id": f"J{k}", "axis": [0.5, 1.5, k]} for k in range(10)])
    path = tmp_path / "large.json"
    with path.open("w", encoding="utf-8") as handle:
        handle.write("[")
        for i in range(12_000):
            handle.write(("," if i else "") + json.dumps({**record, "name": f"d{i}"}))
        handle.write("]")
    size = path.stat().st_size
    assert size > 3_000_000
    tracemalloc.start()
    try:
        count = sum(1 for _ in iter_paths([path], chunk_size=16 * 1024))
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert count == 12_000
    assert peak < size / 20  # a few chunks and one document, not the file


def test_numbers_split_across_chunks() -> None:
    text = "[1e5, -0.5e-3, 12345678901234567890, 7, true, null, 2.5E+2]"
    for chunk_size in range(1, 8):
        values = [v for _, v in iter_stream(io.StringIO(text), "json", "s", chunk_size=chunk_size)]
        assert values == json.loads(text)


json_scalars = (
    st.none()
    | st.booleans()
    | st.integers(min_value=-(10**20), max_value=10**20)
    | st.floats(allow_nan=False, allow_infinity=False)
    | st.text(max_size=12)
)
json_values = st.recursive(
    json_scalars,
    lambda inner: (
        st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=6), inner, max_size=4)
    ),
    max_leaves=12,
)
json_objects = st.dictionaries(st.text(max_size=8), json_values, max_size=5)


@settings(max_examples=150, deadline=None)
@given(
    docs=st.lists(json_objects, max_size=8),
    indent=st.sampled_from([None, 0, 2]),
    ascii_only=st.booleans(),
    chunk_size=st.integers(min_value=1, max_value=40),
    binary=st.booleans(),
)
def test_json_array_streaming_equals_json_loads(
    docs: list[dict[str, Any]], indent: int | None, ascii_only: bool, chunk_size: int, binary: bool
) -> None:
    text = json.dumps(docs, indent=indent, ensure_ascii=ascii_only)
    stream: io.IOBase = io.BytesIO(text.encode()) if binary else io.StringIO(text)
    items = list(iter_stream(stream, "json", "s", chunk_size=chunk_size))  # type: ignore[arg-type]
    assert [d for _, d in items] == json.loads(text)
    assert [p for p, _ in items] == [f"s#{i}" for i in range(1, len(docs) + 1)]


# --- sniffing --------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("content_type", "first_bytes", "expected"),
    [
        ("application/json", b"", "json"),
        ("application/json; charset=utf-8", b"a: 1", "json"),
        ("application/x-ndjson", b"[1]", "jsonl"),
        ("application/yaml", b"{}", "yaml"),
        ("text/yaml; charset=utf-8", b"[]", "yaml"),
        ("application/vnd.manipcat+json", b"", "json"),
        (None, b'  \n[{"name": 1}]', "json"),
        ("text/plain", b'{"name": "a"}\n{"name": "b"}\n', "jsonl"),
        ("application/octet-stream", b'{\n  "name": "a"\n}\n', "json"),
        (None, b'{"name": "a"}\n', "json"),
        (None, b'{"name": "a", "description": "longer than the sample', "jsonl"),
        (None, b"\xef\xbb\xbfname: a\n", "yaml"),
        (None, b"---\nname: a\n", "yaml"),
        (None, b"", "json"),
    ],
)
def test_sniff(content_type: str | None, first_bytes: bytes, expected: str) -> None:
    assert sniff(content_type, first_bytes) == expected


def test_a_sniffed_body_with_long_records_reads_whole() -> None:
    records = [doc(f"d{i}", description="z" * 2000) for i in range(3)]
    body = "".join(json.dumps(r) + "\n" for r in records).encode()
    fmt = sniff(None, body[:512])
    assert fmt == "jsonl"
    items = list(iter_stream(io.BytesIO(body), fmt, "body"))
    assert items == [(f"body:{i + 1}", r) for i, r in enumerate(records)]
    single = json.dumps(records[0]).encode()
    fmt = sniff("application/octet-stream", single[:512])
    assert [d for _, d in iter_stream(io.BytesIO(single), fmt, "body")] == [records[0]]
