"""Hostile input: no document text can crash, hang or bloat the readers.

Every reader goes through catalog.io.safe_load: request bodies (``load_json``,
``load_yaml``), files and texts (``read_documents``, ``parse_text``) and bulk
imports (``iter_stream``, ``iter_paths``). Each attack is tried on each path.
"""

from __future__ import annotations

import io
import itertools
import json
import re
import tracemalloc
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest

from catalog.errors import DesignError, InputFormatError, LimitExceededError, ManipcatError
from catalog.io.bulk import iter_paths, iter_stream, position_of
from catalog.io.documents import load_design, parse_text, read_documents
from catalog.io.safe_load import decode_text, load_json, load_yaml, load_yaml_documents
from catalog.limits import Limits
from catalog.model import canonical_json
from catalog.topology.constraints import annotate


def design(**extra: Any) -> dict[str, Any]:
    return {"name": "arm", "notation": "RRR", **extra}


def billion_laughs(levels: int = 9) -> str:
    """The YAML alias bomb: nine lists of nine aliases, each to the list before."""
    lines = ['a: &a ["lol","lol","lol","lol","lol","lol","lol","lol","lol"]']
    for previous, name in itertools.pairwise("abcdefghijklmnopqrstuvwxyz"[:levels]):
        lines.append(f"{name}: &{name} [{','.join([f'*{previous}'] * 9)}]")
    return "\n".join(lines) + "\n"


def wide_bomb() -> str:
    """A few hundred bytes that expand to 3 MB of JSON with only 40 aliases."""
    lines = ['a: &a "' + "x" * 300 + '"']
    for previous, name in zip("abcd", "bcde", strict=True):
        lines.append(f"{name}: &{name} [{','.join([f'*{previous}'] * 10)}]")
    return "\n".join(lines) + "\n"


class CountingStream(io.BytesIO):
    """Bytes that count how many were read."""

    def __init__(self, data: bytes) -> None:
        super().__init__(data)
        self.total = len(data)
        self.read_bytes = 0

    def read(self, size: int | None = -1, /) -> bytes:
        chunk = super().read(size)
        self.read_bytes += len(chunk)
        return chunk


def peak_memory(action: Callable[[], object]) -> int:
    """Peak bytes allocated while ``action`` runs (and raises)."""
    tracemalloc.start()
    try:
        with pytest.raises(ManipcatError):
            action()
        return tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


def every_yaml_path(text: str, tmp_path: Path, limits: Limits | None = None) -> Iterator[Any]:
    """A callable per way a YAML text is read: a single body (``load_yaml``), then
    streams and files."""
    lim = limits or Limits()
    path = tmp_path / "doc.yaml"
    path.write_text(text, encoding="utf-8")
    yield lambda: load_yaml(text, limits=lim)
    yield from every_yaml_stream(text, tmp_path, lim)


def every_yaml_stream(text: str, tmp_path: Path, limits: Limits | None = None) -> Iterator[Any]:
    """A callable per way a YAML stream or file is read."""
    lim = limits or Limits()
    path = tmp_path / "doc.yaml"
    path.write_text(text, encoding="utf-8")
    yield lambda: list(load_yaml_documents(text, limits=lim))
    yield lambda: list(iter_stream(io.BytesIO(text.encode()), "yaml", "body", limits=lim))
    yield lambda: list(iter_paths([path], limits=lim))
    yield lambda: list(parse_text(text, "yaml", "pasted", limits=lim))
    yield lambda: list(read_documents(path, limits=lim))


# --- text that is not UTF-8 ---------------------------------------------------------------


@pytest.mark.parametrize(
    ("data", "fragment"),
    [
        ('{"name": "café"}'.encode("latin-1"), "invalid continuation byte at byte 13"),
        ('{"name": "café"}'.encode("utf-16"), "the text is UTF-16"),
        (b"\x80binary", "invalid start byte at byte 0"),
    ],
)
def test_bytes_that_are_not_utf8_name_the_body(data: bytes, fragment: str) -> None:
    for read in (decode_text, load_json, load_yaml):
        with pytest.raises(InputFormatError) as info:
            read(data)
        assert position_of(info.value) == "body"
        assert fragment in str(info.value)


def test_a_byte_order_mark_is_dropped() -> None:
    assert decode_text(b"\xef\xbb\xbf{}") == "{}"
    assert load_json(b"\xef\xbb\xbf{}") == {}


def test_utf16_yaml_in_a_bulk_import_is_refused() -> None:
    """PyYAML decoded a UTF-16 stream by its byte order mark; documents are UTF-8."""
    body = "name: arm\nnotation: RRR\n".encode("utf-16")
    with pytest.raises(InputFormatError, match="not UTF-8 text"):
        list(iter_stream(io.BytesIO(body), "yaml", "body"))


def test_a_file_that_is_not_utf8_is_an_input_error(tmp_path: Path) -> None:
    path = tmp_path / "latin.yaml"
    path.write_bytes("name: café\nnotation: RRR\n".encode("latin-1"))
    with pytest.raises(InputFormatError, match=r"latin\.yaml: not UTF-8 text"):
        list(read_documents(path))


# --- depth ----------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("read", "text"),
    [
        (load_json, "[" * 100_000 + "]" * 100_000),
        (load_json, '{"a":' * 100_000 + "1" + "}" * 100_000),
        (load_yaml, "[" * 100_000 + "]" * 100_000),
        (load_yaml, "{a: " * 100_000 + "1" + "}" * 100_000),
    ],
)
def test_nesting_100000_deep_is_refused(read: Callable[..., Any], text: str) -> None:
    """Such a body raised RecursionError."""
    with pytest.raises(InputFormatError) as info:
        read(text)
    assert position_of(info.value) == "body"
    assert "nested deeper than the limit of 64 levels (line 1 column" in str(info.value)


def test_json_depth_limit_is_exact_and_names_the_place() -> None:
    nested: list[Any] = []
    for _ in range(63):
        nested = [nested]
    assert load_json("[" * 64 + "]" * 64) == nested
    with pytest.raises(InputFormatError) as info:
        load_json("[" * 65 + "]" * 65)
    assert str(info.value).endswith("nested deeper than the limit of 64 levels (line 1 column 65)")
    text = '{"name": "arm", "metadata": {"a": ' + "[" * 63 + "]" * 63 + "}}"
    with pytest.raises(InputFormatError, match="line 1 column 97"):
        load_json(text)
    assert load_json(text, limits=Limits(max_depth=65))["name"] == "arm"


def test_brackets_inside_strings_are_not_nesting() -> None:
    text = json.dumps({"name": "[" * 500, "metadata": {"note": "{[" * 500 + '"\\'}})
    assert load_json(text)["name"] == "[" * 500


@pytest.mark.parametrize(
    "text",
    [
        "[" * 65 + "]" * 65,
        "- " * 65 + "x\n",
        "".join(" " * i + "a:\n" for i in range(65)) + " " * 65 + "b\n",
    ],
)
def test_yaml_depth_limit(text: str) -> None:
    with pytest.raises(InputFormatError, match="nested deeper than the limit of 64 levels"):
        load_yaml(text)
    assert load_yaml(text, limits=Limits(max_depth=65)) is not None


def test_yaml_alias_counts_the_depth_it_expands_to() -> None:
    deep = "[" * 40 + "]" * 40
    text = f"a: &a {deep}\nb: {'[' * 30}*a{']' * 30}\n"
    with pytest.raises(InputFormatError, match="nested deeper than the limit of 64 levels"):
        load_yaml(text)


def test_the_deepest_limit_is_readable_end_to_end() -> None:
    limits = Limits(max_depth=200)
    deep: Any = "x"
    for _ in range(198):  # the document is level 1, metadata level 2
        deep = [deep]
    text = json.dumps(design(metadata={"deep": deep}))
    for read in (load_json, load_yaml):
        data = read(text, limits=limits)
        assert canonical_json(load_design(data, limits=limits)).count("[") > 198
    with pytest.raises(ValueError, match="max_depth must be between 1 and 200"):
        Limits(max_depth=201)


@pytest.mark.parametrize("text", ["&a [*a]", "a: &a {b: *a}", "&a [1, [2, *a]]"])
def test_recursive_yaml_alias_is_refused(text: str, tmp_path: Path) -> None:
    """A recursive structure was built and crashed whatever walked it."""
    for read in every_yaml_path(text, tmp_path):
        with pytest.raises(InputFormatError, match=r"the alias \*a is inside the node it names"):
            read()


def test_deep_element_of_a_json_array_is_refused_before_the_rest_is_read() -> None:
    rest = ",".join([json.dumps(design())] * 20_000)  # about 900 kB after the deep element
    body = f"[{json.dumps(design())},{'[' * 100_000}{']' * 100_000},{rest}]".encode()
    stream = CountingStream(body)
    items = iter_stream(stream, "json", "body", chunk_size=4096)
    assert next(items)[0] == "body#1"
    with pytest.raises(InputFormatError) as info:
        next(items)
    assert position_of(info.value) == "body#2"
    assert "nested deeper than the limit of 64 levels (line 1 column" in str(info.value)
    assert stream.read_bytes < stream.total // 2


def test_deep_json_lines_record_is_skipped_with_on_error() -> None:
    lines = [json.dumps(design(name="a")), "[" * 5000 + "]" * 5000, json.dumps(design(name="b"))]
    errors: list[tuple[str, InputFormatError]] = []
    body = io.BytesIO("\n".join(lines).encode())
    items = list(iter_stream(body, "jsonl", "body", on_error=lambda p, e: errors.append((p, e))))
    assert [d["name"] for _, d in items] == ["a", "b"]
    assert [p for p, _ in errors] == ["body:2"]
    assert "nested deeper than the limit of 64 levels" in str(errors[0][1])


# --- text: surrogates and control characters ------------------------------------------------


def test_lone_surrogate_in_a_json_key_is_refused_naming_the_field() -> None:
    """JSON "\\ud800" gave a key that was stored and could not be read back."""
    data = load_json('{"name": "arm", "notation": "RRR", "metadata": {"\\ud800": 1}}')
    with pytest.raises(DesignError) as info:
        load_design(data, source="body")
    (problem,) = info.value.problems
    assert problem.field == "metadata.\\ud800"
    assert "lone surrogate U+D800" in problem.message
    json.dumps(info.value.as_dict(), ensure_ascii=False).encode("utf-8")


@pytest.mark.parametrize(
    ("text", "field"),
    [
        ('name: arm\nnotation: RRR\nmetadata: {a: "a\\0b"}\n', "metadata.a"),
        ('name: "arm\\e"\nnotation: RRR\n', "name"),
        ('name: arm\nnotation: RRR\nreferences: ["\\x01"]\n', "references[0]"),
    ],
)
def test_control_characters_from_yaml_escapes_are_refused(text: str, field: str) -> None:
    """PostgreSQL refused NUL: a document holding one failed when stored."""
    ((source, data),) = list(iter_stream(io.StringIO(text), "yaml", "body"))
    with pytest.raises(DesignError) as info:
        load_design(data, source=source)
    assert [p.field for p in info.value.problems] == [field]
    assert "control character" in info.value.problems[0].message


# --- YAML aliases ---------------------------------------------------------------------------


def test_billion_laughs_is_refused_at_once_with_flat_memory(tmp_path: Path) -> None:
    """A 483-byte document blocked for 11 s and took 1.4 GB."""
    text = billion_laughs()
    assert len(text.encode()) < 500
    for read in every_yaml_path(text, tmp_path):
        assert peak_memory(read) < 4 * 1024 * 1024
    message = re.escape("larger than the limit of 1048576 bytes (as JSON, aliases expanded)")
    with pytest.raises(LimitExceededError, match=message) as single:
        load_yaml(text)
    assert single.value.problems[0].field == "body"
    for read in every_yaml_stream(text, tmp_path):
        with pytest.raises(InputFormatError, match=message):
            read()


def test_a_wide_alias_bomb_is_refused(tmp_path: Path) -> None:
    """A 427-byte document was stored as a 72 MB row."""
    text = wide_bomb()
    assert len(text.encode()) < 500
    with pytest.raises(LimitExceededError, match=r"\(as JSON, aliases expanded\)"):
        load_yaml(text)
    for read in every_yaml_stream(text, tmp_path):
        with pytest.raises(InputFormatError, match=r"\(as JSON, aliases expanded\)"):
            read()
    with pytest.raises(InputFormatError, match=r"doc\.yaml#1: the document is larger"):
        list(iter_paths([tmp_path / "doc.yaml"]))


def test_expanded_size_is_the_limit() -> None:
    text = 'a: &a "' + "x" * 1000 + '"\nb: [*a, *a, *a, *a, *a, *a, *a, *a, *a, *a]\n'
    assert len(load_yaml(text)["b"]) == 10
    with pytest.raises(LimitExceededError, match="larger than the limit of 10000 bytes"):
        load_yaml(text, limits=Limits(max_document_bytes=10_000))
    with pytest.raises(InputFormatError, match=r"^body#1: the document is larger than the limit"):
        list(load_yaml_documents(text, limits=Limits(max_document_bytes=10_000)))


def test_alias_count_is_limited_per_document() -> None:
    uses = ", ".join(["*a"] * 100)
    assert len(load_yaml(f"a: &a 1\nb: [{uses}]\n")["b"]) == 100
    with pytest.raises(InputFormatError) as info:
        load_yaml(f"a: &a 1\nb: [{uses}, *a]\n")
    assert str(info.value) == (
        "body: more than the limit of 100 aliases in the document (line 2 column 405)"
    )
    # the count starts again with each document of a stream
    stream = f"a: &a 1\nb: [{uses}]\n---\na: &a 2\nb: [{uses}]\n"
    assert [d["a"] for d in load_yaml_documents(stream)] == [1, 2]
    with pytest.raises(InputFormatError, match=r"^body#1: more than the limit of 3 aliases"):
        list(load_yaml_documents(stream, limits=Limits(max_aliases=3)))


def test_anchors_aliases_and_merge_keys_within_the_limits_still_read() -> None:
    text = (
        "axis: &z {direction: [0, 0, 1]}\n"
        "base: &b {type: R, axis: {direction: [0, 0, 1], point: [0, 0, 0]}}\n"
        "joints:\n"
        "  - {<<: *b, id: J1}\n"
        "  - {<<: *b, id: J2, axis: {direction: [0, 0, 1], point: [1, 0, 0]}}\n"
        "other: *z\n"
    )
    data = load_yaml(text)
    assert data["joints"][0] == {"type": "R", "axis": data["base"]["axis"], "id": "J1"}
    assert data["joints"][1]["axis"]["point"] == [1, 0, 0]
    assert data["other"] == {"direction": [0, 0, 1]}


# --- the size of one document's text ---------------------------------------------------------


#: the text of one document at most 1 MiB (four times its data)
SMALL = Limits(max_document_bytes=256 * 1024)


def test_json_array_element_longer_than_the_limit_is_refused_unread() -> None:
    huge = json.dumps(design(description="x" * 3_000_000))
    body = f"[{json.dumps(design())},{huge}]".encode()
    stream = CountingStream(body)
    items = iter_stream(stream, "json", "body", chunk_size=16 * 1024, limits=SMALL)
    next(items)
    with pytest.raises(InputFormatError) as info:
        next(items)
    assert position_of(info.value) == "body#2"
    assert "the document's text is longer than the limit of 1048576 characters" in str(info.value)
    assert stream.read_bytes < 1_200_000


def test_json_lines_record_longer_than_the_limit_is_skipped_unkept() -> None:
    lines = [json.dumps(design(name="a")), "x" * 3_000_000, json.dumps(design(name="b"))]
    errors: list[str] = []
    body = io.BytesIO("\n".join(lines).encode())
    tracemalloc.start()
    try:
        items = list(
            iter_stream(
                body,
                "jsonl",
                "body",
                chunk_size=4096,
                on_error=lambda p, e: errors.append(p),
                limits=SMALL,
            )
        )
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert [d["name"] for _, d in items] == ["a", "b"]
    assert errors == ["body:2"]
    assert peak < 2_500_000  # the 3 MB line is never held whole


def test_yaml_document_longer_than_the_limit_is_refused_unread() -> None:
    text = "name: a\nnotation: RRR\n---\nname: b\ndescription: " + "x" * 3_000_000 + "\n"
    stream = CountingStream(text.encode())
    items = iter_stream(stream, "yaml", "body", chunk_size=4096, limits=SMALL)
    assert next(items)[0] == "body#1"
    with pytest.raises(InputFormatError) as info:
        next(items)
    assert position_of(info.value) == "body#2"
    assert "the document's text is longer than the limit of 1048576 characters" in str(info.value)
    assert stream.read_bytes < 1_200_000


def test_a_single_body_longer_than_the_limit_is_refused() -> None:
    text = json.dumps(design(description="x" * 400))
    assert load_json(text, limits=Limits(max_document_bytes=len(text) // 4 + 1))["name"] == "arm"
    with pytest.raises(LimitExceededError, match="longer than the limit of 400 characters"):
        load_json(text, limits=Limits(max_document_bytes=100))
    with pytest.raises(LimitExceededError, match="longer than the limit of 400 characters"):
        load_yaml("description: " + "x" * 500, limits=Limits(max_document_bytes=100))


def test_indented_text_has_room_within_the_limit() -> None:
    """The text may be longer than the data (indentation): the data is what counts."""
    doc = design(metadata={"notes": {f"n{i}": f"note {i}" for i in range(200)}})
    compact = len(json.dumps(doc, separators=(",", ":")))
    indented = json.dumps(doc, indent=4)
    assert len(indented) > 1.5 * compact
    limits = Limits(max_document_bytes=compact)
    assert load_design(load_json(indented, limits=limits), limits=limits).name == "arm"
    ((_, data),) = list(iter_stream(io.StringIO(f"[{indented}]"), "json", "b", limits=limits))
    assert data == doc
    with pytest.raises(LimitExceededError, match=f"larger than the limit of {compact - 1} bytes"):
        load_design(data, limits=Limits(max_document_bytes=compact - 1))


# --- strict JSON and YAML --------------------------------------------------------------------


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (
            '{"name": "arm", "metadata": {"x": NaN}}',
            "body: metadata.x: NaN is not a number of JSON",
        ),
        (
            '{"name": "arm", "metadata": {"x": [1, -Infinity]}}',
            "body: metadata.x[1]: -Infinity is not a number of JSON",
        ),
        (
            '{"name": "arm", "metadata": {"x": 1, "x": 2}}',
            "body: metadata.x: the key is given twice in the object",
        ),
        ('{"name": "arm", "name": "arm"}', "body: name: the key is given twice"),
        ('{"count": ' + "9" * 5000 + "}", "body: an integer has too many digits"),
    ],
)
def test_json_refuses_what_json_does_not_have(text: str, message: str) -> None:
    with pytest.raises(InputFormatError) as info:
        load_json(text)
    assert str(info.value).startswith(message)
    with pytest.raises(InputFormatError) as streamed:
        list(iter_stream(io.StringIO(f"[{text}]"), "json", "body"))
    assert str(streamed.value).startswith(message.replace("body:", "body#1:"))
    with pytest.raises(InputFormatError) as line:
        list(iter_stream(io.StringIO(text), "jsonl", "body"))
    assert str(line.value).startswith(message.replace("body:", "body:1:"))


def test_the_place_of_a_json_constant_is_given() -> None:
    with pytest.raises(InputFormatError) as info:
        load_json('{"name": "NaN",\n "metadata": {"x": NaN}}')
    assert str(info.value).endswith("(line 2 column 20)")


@pytest.mark.parametrize(
    "text",
    [
        "name: arm\nname: other\n",
        "metadata: {x: 1, x: 2}\n",
        "metadata: {1: a, 0x1: b}\n",
        "metadata: {true: a, True: b}\n",
    ],
)
def test_yaml_mapping_with_a_key_twice_is_refused(text: str) -> None:
    with pytest.raises(InputFormatError, match=r"found the key .* twice"):
        load_yaml(text)


def test_yaml_merge_key_may_be_overridden() -> None:
    assert load_yaml("a: &a {x: 1, y: 2}\nb: {<<: *a, x: 3}\n")["b"] == {"x": 3, "y": 2}


def test_yaml_booleans_are_true_and_false_only() -> None:
    data = load_yaml("a: yes\nb: on\nc: NO\nd: true\ne: False\n")
    assert data == {"a": "yes", "b": "on", "c": "NO", "d": True, "e": False}
    text = "name: arm\njoints:\n  - {id: J1, type: R, links: [base, ee], actuated: yes}\n"
    with pytest.raises(DesignError) as info:
        load_design(load_yaml(text))
    assert [(p.field, p.message) for p in info.value.problems] == [
        ("joints[0].actuated", "expected true or false, got the text 'yes'")
    ]


@pytest.mark.parametrize(
    ("text", "fragment"),
    [
        ("a: " + "9" * 5000 + "\n", "an integer has too many digits"),
        ("a: " + ":".join(["59"] * 3000) + "\n", "an integer has too many digits"),
        ("a: 2024-13-45\n", "cannot read the value '2024-13-45': month must be in 1..12"),
    ],
)
def test_yaml_values_python_cannot_hold_are_input_errors(text: str, fragment: str) -> None:
    """These raised ValueError (or took quadratic time) out of the reader."""
    with pytest.raises(InputFormatError, match=fragment):
        load_yaml(text)
    with pytest.raises(InputFormatError, match=fragment):
        list(iter_stream(io.StringIO(text), "yaml", "body"))


# --- numbers ---------------------------------------------------------------------------------


def test_a_huge_vector_component_is_a_design_error() -> None:
    """A component of 1e200 overflowed squaring the direction (an OverflowError)."""
    text = json.dumps(
        {
            "name": "arm",
            "joints": [
                {
                    "id": "J1",
                    "type": "R",
                    "links": ["base", "ee"],
                    "axis": {"direction": [1e200, 0, 0], "point": [0, 0, 0]},
                }
            ],
        }
    )
    with pytest.raises(DesignError) as info:
        load_design(load_json(text), source="body")
    (problem,) = info.value.problems
    assert problem.field == "joints[0].axis.direction"
    assert "the component 1e+200 is out of range" in problem.message


def test_a_design_at_the_magnitude_bound_is_analysed_without_overflow() -> None:
    def four_bar(scale: float) -> dict[str, Any]:
        points = [[0, 0, 0], [0.3, 0, 0], [0.8, 0.4, 0], [1, 0, 0]]
        joints = [
            {
                "id": f"J{i + 1}",
                "type": "R",
                "links": [f"L{i}", f"L{(i + 1) % 4}"],
                "axis": {"direction": [0, 0, 1], "point": [c * scale for c in p]},
            }
            for i, p in enumerate(points)
        ]
        return {"name": "four-bar", "base": "L0", "joints": joints}

    large, unit = load_design(four_bar(1e9)), load_design(four_bar(1.0))
    assert large.length_scale() == pytest.approx(1e9 * unit.length_scale(), rel=1e-12)
    assert annotate(large).as_dict() == annotate(unit).as_dict()
