"""Tests of catalog.io.documents: reading design files and loading designs from them."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from catalog.errors import DesignError, InputFormatError, LimitExceededError
from catalog.io.documents import (
    format_of,
    load_design,
    parse_text,
    read_designs,
    read_documents,
)
from catalog.limits import Limits
from catalog.model import parse_design

TWO_R_YAML = """\
name: {name}
end_effector: ee
joints:
  - {{id: J1, type: R, links: [base, L1], axis: {{direction: [0, 0, 1], point: [0, 0, 0]}}}}
  - {{id: J2, type: R, links: [L1, ee], axis: {{direction: [1, 0, 0], point: [0, 1, 1]}}}}
"""


def two_r(name: str = "2R", constraints: list[dict[str, Any]] | None = None) -> dict[str, Any]:
    """A 2R chain whose axes are perpendicular and do not meet (J1 along z, J2 along x)."""
    doc: dict[str, Any] = {
        "name": name,
        "end_effector": "ee",
        "joints": [
            {
                "id": "J1",
                "type": "R",
                "links": ["base", "L1"],
                "axis": {"direction": [0, 0, 1], "point": [0, 0, 0]},
            },
            {
                "id": "J2",
                "type": "R",
                "links": ["L1", "ee"],
                "axis": {"direction": [1, 0, 0], "point": [0, 1, 1]},
            },
        ],
    }
    if constraints is not None:
        doc["constraints"] = constraints
    return doc


def write(path: Path, text: str) -> Path:
    path.write_text(text, encoding="utf-8")
    return path


# --------------------------------------------------------------------------- reading files


def test_single_yaml_document(tmp_path: Path) -> None:
    path = write(tmp_path / "arm.yaml", TWO_R_YAML.format(name="arm"))
    docs = list(read_documents(path))
    assert len(docs) == 1
    source, data = docs[0]
    assert source == str(path)
    assert data == two_r("arm")


def test_multi_document_yaml(tmp_path: Path) -> None:
    text = "---\n" + TWO_R_YAML.format(name="one") + "---\n" + TWO_R_YAML.format(name="two")
    path = write(tmp_path / "arms.yml", text + "---\n")  # a trailing empty document is skipped
    docs = list(read_documents(path))
    assert [source for source, _ in docs] == [f"{path}#1", f"{path}#2"]
    assert [data["name"] for _, data in docs] == ["one", "two"]


def test_json_object(tmp_path: Path) -> None:
    path = write(tmp_path / "arm.json", json.dumps(two_r("arm")))
    assert list(read_documents(path)) == [(str(path), two_r("arm"))]


def test_json_array(tmp_path: Path) -> None:
    path = write(tmp_path / "arms.json", json.dumps([two_r("a"), two_r("b"), two_r("c")]))
    docs = list(read_documents(path))
    assert [source for source, _ in docs] == [f"{path}#1", f"{path}#2", f"{path}#3"]
    assert [data["name"] for _, data in docs] == ["a", "b", "c"]


def test_json_lines(tmp_path: Path) -> None:
    lines = [json.dumps(two_r("a")), "", "   ", json.dumps(two_r("b"))]
    path = write(tmp_path / "arms.jsonl", "\n".join(lines) + "\n")
    docs = list(read_documents(path))
    assert [source for source, _ in docs] == [f"{path}#1", f"{path}#2"]
    assert [data["name"] for _, data in docs] == ["a", "b"]


def test_ndjson_with_one_line_has_no_position(tmp_path: Path) -> None:
    path = write(tmp_path / "arm.ndjson", json.dumps(two_r("only")) + "\n")
    assert [source for source, _ in read_documents(path)] == [str(path)]


@pytest.mark.parametrize(
    ("name", "fmt"),
    [
        ("a.yaml", "yaml"),
        ("a.YML", "yaml"),
        ("a.json", "json"),
        ("a.jsonl", "jsonl"),
        ("a.NDJSON", "jsonl"),
    ],
)
def test_format_of(name: str, fmt: str) -> None:
    assert format_of(Path(name)) == fmt


def test_folder_is_read_in_sorted_order(tmp_path: Path) -> None:
    write(tmp_path / "b.yaml", TWO_R_YAML.format(name="b"))
    write(tmp_path / "a.json", json.dumps([two_r("a1"), two_r("a2")]))
    write(tmp_path / "c.jsonl", json.dumps(two_r("c")) + "\n")
    write(tmp_path / "README.md", "# not a design\n")
    write(tmp_path / "notes.txt", "name: not a design\n")
    docs = list(read_documents(tmp_path))
    assert [data["name"] for _, data in docs] == ["a1", "a2", "b", "c"]
    assert [source for source, _ in docs] == [
        f"{tmp_path / 'a.json'}#1",
        f"{tmp_path / 'a.json'}#2",
        str(tmp_path / "b.yaml"),
        str(tmp_path / "c.jsonl"),
    ]


def test_unknown_suffix(tmp_path: Path) -> None:
    path = write(tmp_path / "design.toml", 'name = "x"\n')
    with pytest.raises(InputFormatError, match=r"design\.toml") as info:
        list(read_documents(path))
    assert "'.toml'" in str(info.value)


@pytest.mark.parametrize(
    ("name", "text", "position", "fmt"),
    [
        ("broken.yaml", "name: [unclosed\njoints: x\n", "#1", "YAML"),
        ("tabs.yml", "name: x\n\tjoints: []\n", "#1", "YAML"),
        ("broken.json", '{"name": "x",}', "#1", "JSON"),
        ("broken.jsonl", '{"name": "a"}\n{"name": \n', ":2", "JSON"),
    ],
)
def test_malformed_file(tmp_path: Path, name: str, text: str, position: str, fmt: str) -> None:
    path = write(tmp_path / name, text)
    with pytest.raises(InputFormatError) as info:
        list(read_documents(path))
    message = str(info.value)
    assert message.startswith(f"{path}{position}: not valid {fmt}")
    assert info.value.problems[0].field == f"{path}{position}"


def test_missing_file(tmp_path: Path) -> None:
    path = tmp_path / "absent.yaml"
    with pytest.raises(InputFormatError, match=r"absent\.yaml: cannot read"):
        list(read_documents(path))


def test_parse_text_with_unknown_format() -> None:
    with pytest.raises(InputFormatError, match=r"^pasted: unknown format 'toml'"):
        list(parse_text('name = "x"', "toml", "pasted"))


@pytest.mark.parametrize(
    ("fmt", "text", "position"),
    [
        ("json", "[" * 5000 + "]" * 5000, "pasted#1"),
        ("jsonl", '{"name": "a"}\n' + "[" * 5000 + "]" * 5000 + "\n", "pasted:2"),
        ("yaml", "name: a\n---\nx: " + "[" * 5000 + "]" * 5000 + "\n", "pasted#2"),
    ],
)
def test_parse_text_refuses_a_document_nested_too_deep(fmt: str, text: str, position: str) -> None:
    """JSON nested thousands deep raised RecursionError out of parse_text."""
    with pytest.raises(InputFormatError) as info:
        list(parse_text(text, fmt, "pasted"))
    assert info.value.problems[0].field == position
    assert "nested deeper than the limit of 64 levels" in str(info.value)


def test_the_size_limit_is_per_document_not_per_file(tmp_path: Path) -> None:
    docs = [two_r(f"arm {i}") for i in range(40)]
    size = len(json.dumps(docs[0]))
    path = write(tmp_path / "arms.json", json.dumps(docs))
    limits = Limits(max_document_bytes=2 * size)
    assert len(list(read_designs(path, limits=limits))) == 40
    big = two_r("big")
    big["metadata"] = {"notes": ["x" * 100] * (size // 50)}
    write(tmp_path / "big.json", json.dumps([two_r("small"), big]))
    designs = read_designs(tmp_path / "big.json", limits=limits)
    assert next(designs).name == "small"
    with pytest.raises(LimitExceededError) as info:
        next(designs)
    assert str(info.value).startswith(f"{tmp_path / 'big.json'}#2: the document is larger")
    assert info.value.problems[0].field == "metadata"


def test_read_documents_passes_its_limits_on(tmp_path: Path) -> None:
    path = write(tmp_path / "alias.yaml", "a: &a [1, 2]\nb: [*a, *a, *a]\n")
    assert list(read_documents(path)) == [(str(path), {"a": [1, 2], "b": [[1, 2]] * 3})]
    with pytest.raises(InputFormatError, match=r"alias\.yaml#1: more than the limit of 2 aliases"):
        list(read_documents(path, limits=Limits(max_aliases=2)))


def test_a_file_holding_a_yaml_alias_bomb_is_refused(tmp_path: Path) -> None:
    levels = ['a: &a ["lol","lol","lol","lol","lol","lol","lol","lol","lol"]']
    for previous, name in zip("abcdefgh", "bcdefghi", strict=True):
        levels.append(f"{name}: &{name} [{','.join([f'*{previous}'] * 9)}]")
    path = write(tmp_path / "bomb.yaml", "\n".join(levels) + "\n")
    with pytest.raises(InputFormatError, match="larger than the limit of 1048576 bytes"):
        list(read_designs(path))


# --------------------------------------------------------------------------- loading designs


def test_read_designs(tmp_path: Path) -> None:
    write(tmp_path / "one.yaml", TWO_R_YAML.format(name="one"))
    write(tmp_path / "two.json", json.dumps(two_r("two")))
    designs = list(read_designs(tmp_path))
    assert [d.name for d in designs] == ["one", "two"]
    assert [j.id for j in designs[0].joints] == ["J1", "J2"]
    axis = designs[0].joint("J2").axis
    assert axis is not None
    assert axis.point == (0.0, 1.0, 1.0)


def test_read_designs_names_the_failing_document(tmp_path: Path) -> None:
    bad = two_r("bad")
    bad["joints"][1]["type"] = "X"
    path = write(tmp_path / "arms.json", json.dumps([two_r("good"), bad]))
    designs = read_designs(path)
    assert next(designs).name == "good"
    with pytest.raises(DesignError) as info:
        next(designs)
    assert info.value.source == f"{path}#2"
    assert str(info.value).startswith(f"{path}#2: invalid design: joints[1].type: ")


def test_load_design_prefixes_the_source() -> None:
    doc = two_r()
    doc["joints"][0]["axis"]["direction"] = [0, 0, 0]
    with pytest.raises(DesignError) as info:
        load_design(doc, source="arm.yaml")
    assert str(info.value) == (
        "arm.yaml: invalid design: joints[0].axis.direction: the vector must not be zero"
    )
    assert info.value.source == "arm.yaml"
    assert [p.field for p in info.value.problems] == ["joints[0].axis.direction"]


def test_load_design_without_source() -> None:
    doc = two_r()
    doc["end_effector"] = "base"
    with pytest.raises(DesignError) as info:
        load_design(doc)
    assert str(info.value).startswith("invalid design: end_effector: ")
    assert info.value.source is None


def test_load_design_applies_the_limits() -> None:
    with pytest.raises(LimitExceededError, match=r"^arm\.yaml: the design has 2 joints"):
        load_design(two_r(), limits=Limits(max_joints=1), source="arm.yaml")


def test_declared_constraint_contradicted_by_the_geometry() -> None:
    doc = two_r(constraints=[{"relation": "parallel", "axes": ["J1", "J2"]}])
    parse_design(doc)  # well formed: only the geometry contradicts it
    with pytest.raises(DesignError) as info:
        load_design(doc, source="arm.yaml")
    err = info.value
    assert len(err.problems) == 1
    assert err.problems[0].field == "constraints[0]"
    assert "declared parallel" in err.problems[0].message
    assert "J1 and J2 perpendicular" in err.problems[0].message
    assert str(err).startswith("arm.yaml: invalid design: constraints[0]: ")


def test_declared_constraint_that_holds() -> None:
    doc = two_r(constraints=[{"relation": "perpendicular", "axes": ["J1", "J2"]}])
    design = load_design(doc, source="arm.yaml")
    assert [(c.relation, c.axes) for c in design.constraints] == [("perpendicular", ["J1", "J2"])]


def test_second_declared_constraint_contradicted() -> None:
    doc = two_r(
        constraints=[
            {"relation": "perpendicular", "axes": ["J1", "J2"]},
            {"relation": "intersecting", "axes": ["J2", "J1"]},
        ]
    )
    with pytest.raises(DesignError) as info:
        load_design(doc)
    assert [p.field for p in info.value.problems] == ["constraints[1]"]
    assert "declared intersecting" in info.value.problems[0].message


def test_declared_constraint_without_geometry_is_taken_as_given() -> None:
    doc = two_r(constraints=[{"relation": "parallel", "axes": ["J1", "J2"]}])
    for joint in doc["joints"]:
        del joint["axis"]
    design = load_design(doc)
    assert not design.has_geometry
    assert design.constraints[0].relation == "parallel"


def test_pair_relation_between_axes_sharing_no_link() -> None:
    doc = {
        "name": "3R",
        "notation": "RRR",
        "constraints": [{"relation": "perpendicular", "axes": ["J1", "J3"]}],
    }
    with pytest.raises(DesignError) as info:
        load_design(doc)
    assert [p.field for p in info.value.problems] == ["constraints[0]"]
    assert "share no link" in info.value.problems[0].message
