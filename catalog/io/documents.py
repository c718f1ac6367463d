"""Reading design documents from YAML and JSON files and turning them into designs.

:func:`load_design` is the one way from input data to a valid
:class:`~catalog.model.Design`: the document checks of :mod:`catalog.model`
(every value first, then the schema and the structure) plus the constraint
checks of :func:`catalog.topology.annotate`. Files and texts are read through
:mod:`catalog.io.bulk` and :mod:`catalog.io.safe_load`, within the limits given.
"""

from __future__ import annotations

import io
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import IO, Any, cast

from catalog.errors import DesignError, InputFormatError
from catalog.io.bulk import STREAM_FORMATS, StreamFormat, iter_stream
from catalog.io.safe_load import input_error
from catalog.limits import DEFAULT_LIMITS, Limits
from catalog.model import Design, parse_design
from catalog.topology.constraints import annotate


def load_design(
    data: Mapping[str, Any], *, limits: Limits = DEFAULT_LIMITS, source: str | None = None
) -> Design:
    """Validate a document completely and return its design.

    Raises :class:`~catalog.errors.DesignError` (every failing field named) or
    :class:`~catalog.errors.LimitExceededError` (``limits``: the document's size as
    JSON and its depth, joints, links).
    """
    design = parse_design(data, limits=limits, source=source)
    try:
        annotate(design)
    except DesignError as exc:
        raise DesignError(exc.problems, source) from None
    return design


def parse_text(
    text: str, fmt: str, source: str, *, limits: Limits = DEFAULT_LIMITS
) -> Iterator[tuple[str, Any]]:
    """Documents in a text: ``(source#position, data)`` for each (``source`` alone for
    a single one).

    ``fmt`` is ``yaml`` (one or more ``---`` documents), ``json`` (an object or an
    array of objects) or ``jsonl`` (one object per line). The text is read as
    :func:`catalog.io.bulk.iter_stream` reads it, within ``limits``; malformed
    input raises :class:`~catalog.errors.InputFormatError` naming its position.
    """
    return _documents(io.StringIO(text), fmt, source, limits)


def _documents(stream: IO[Any], fmt: str, source: str, limits: Limits) -> Iterator[tuple[str, Any]]:
    if fmt not in STREAM_FORMATS:
        raise input_error(
            source, f"unknown format {fmt!r} (expected one of {', '.join(STREAM_FORMATS)})"
        )
    docs = [doc for _, doc in iter_stream(stream, cast(StreamFormat, fmt), source, limits=limits)]
    single = len(docs) == 1
    for i, doc in enumerate(docs):
        yield (source if single else f"{source}#{i + 1}"), doc


def format_of(path: Path) -> str:
    suffix = path.suffix.lower()
    if suffix in (".yaml", ".yml"):
        return "yaml"
    if suffix == ".json":
        return "json"
    if suffix in (".jsonl", ".ndjson"):
        return "jsonl"
    raise InputFormatError(f"{path}: cannot tell the format from the suffix {suffix!r}")


def read_documents(
    path: Path, fmt: str | None = None, *, limits: Limits = DEFAULT_LIMITS
) -> Iterator[tuple[str, Any]]:
    """The documents of a file (or, for a folder, of every design file in it, sorted).

    ``fmt`` (``yaml``, ``json``, ``jsonl``) overrides the format told by the suffix.
    The file is read as UTF-8 within ``limits`` (:func:`parse_text`).
    """
    if path.is_dir():
        for child in sorted(path.iterdir()):
            if child.suffix.lower() in (".yaml", ".yml", ".json", ".jsonl", ".ndjson"):
                yield from read_documents(child, fmt, limits=limits)
        return
    fmt = fmt or format_of(path)
    try:
        handle = open(path, "rb")  # noqa: SIM115 - closed below, also on early exit
    except OSError as exc:
        raise InputFormatError(f"{path}: cannot read: {exc.strerror}") from None
    with handle:
        yield from _documents(handle, fmt, str(path), limits)


def read_designs(path: Path, *, limits: Limits = DEFAULT_LIMITS) -> Iterator[Design]:
    """Every design in a file or folder; raises on the first invalid one."""
    for source, data in read_documents(path, limits=limits):
        yield load_design(data, limits=limits, source=source)
