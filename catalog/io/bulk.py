"""Streaming readers of bulk inputs: ``(position, document)`` pairs, never the whole input.

The CLI's ``manipcat import`` and the service's ``POST /designs/import`` read
through these functions, so both accept the same inputs and name the same
positions:

- :func:`iter_stream` reads one stream (an uploaded body, an open file, a zip
  member): a JSON array element by element, JSON Lines line by line, YAML
  document by document. Memory stays flat in the size of the input: only the
  document being decoded (and one read chunk) is held.
- :func:`iter_paths` reads files, folders (recursively, sorted by path), zip
  archives of design files (member by member, never extracted), SerRobLib
  tables and URDF files (:mod:`catalog.io.urdf`, one design per file).
- :func:`sniff` tells the format of a request body from its content type, or
  from its first bytes when the content type says nothing.

Positions: ``source#n`` for the n-th document (from 1) of a JSON or YAML
input, ``source:line`` for a JSON Lines record or a SerRobLib row, the path
of a URDF file;
``archive.zip/member`` is the source of a zip member. Malformed input raises
:class:`~catalog.errors.InputFormatError`, whose message starts with the
position and whose single problem has the position as its ``field``. With an
``on_error`` callback, an input that cannot be read any further (a malformed
JSON Lines record, a file of a folder, a zip member, a table) is passed to it
and skipped, and reading continues with the next one.

Text is decoded by :mod:`catalog.io.safe_load` within ``limits``
(:class:`~catalog.limits.Limits`): a document (an element of the JSON array, a
JSON Lines record, a YAML document) whose text is longer than
``max_document_text`` characters is refused before the rest of it is read, and
so is one nested deeper than ``max_depth``; a YAML document is also held to
``max_aliases`` and to ``max_document_bytes`` with every alias expanded. Each
of these is malformed input at the document's position: the stream is not read
past it. (The size of a document's data, ``max_document_bytes``, is checked by
``load_design`` document by document.)
"""

from __future__ import annotations

import io
import json
import zipfile
import zlib
from collections.abc import Callable, Iterable, Iterator
from pathlib import Path, PurePosixPath
from typing import IO, TYPE_CHECKING, Any, Literal, get_args

from catalog.errors import InputFormatError
from catalog.io.safe_load import (
    CHUNK_SIZE,
    JsonDecoder,
    JsonRefusedError,
    input_error,
    load_json,
    load_yaml_documents,
    text_chunks,
)
from catalog.io.urdf import URDF_FILE_SUFFIXES
from catalog.limits import DEFAULT_LIMITS, Limits

if TYPE_CHECKING:
    from catalog.io.urdf import UrdfOptions

__all__ = [
    "CHUNK_SIZE",
    "DESIGN_SUFFIXES",
    "PATH_FORMATS",
    "STREAM_FORMATS",
    "ErrorHandler",
    "PathFormat",
    "StreamFormat",
    "format_of",
    "input_error",
    "is_zip",
    "iter_archive",
    "iter_paths",
    "iter_stream",
    "position_of",
    "read_bytes",
    "sniff",
]

StreamFormat = Literal["json", "jsonl", "yaml"]
PathFormat = Literal["auto", "json", "jsonl", "yaml", "serroblib", "parroblib", "urdf"]
STREAM_FORMATS: tuple[str, ...] = get_args(StreamFormat)
PATH_FORMATS: tuple[str, ...] = get_args(PathFormat)

#: suffixes of design files, by format
DESIGN_SUFFIXES: dict[str, StreamFormat] = {
    ".yaml": "yaml",
    ".yml": "yaml",
    ".json": "json",
    ".jsonl": "jsonl",
    ".ndjson": "jsonl",
}
_ARCHIVE_SUFFIXES = (".zip",)
_URDF_SUFFIXES = URDF_FILE_SUFFIXES

#: ``on_error(position, error)``: an input that could not be read, skipped
ErrorHandler = Callable[[str, InputFormatError], None]

_WHITESPACE = " \t\n\r"
_BOM = "\ufeff"


def position_of(error: InputFormatError) -> str:
    """The position an error of this module (or of the SerRobLib reader) names."""
    return error.problems[0].field if error.problems else ""


# --- lines of text ------------------------------------------------------------------


def _lines(
    stream: IO[Any], source: str, chunk_size: int, max_length: int
) -> Iterator[tuple[int, str | None]]:
    """``(line number, line)`` from 1, split on ``\\n`` only (as JSON Lines is); a line
    longer than ``max_length`` characters is ``None``, and is not kept while it is read."""
    pending = ""
    skipping = False  # in a line already too long
    number = 0
    for chunk in text_chunks(stream, source, chunk_size):
        pending += chunk
        *complete, pending = pending.split("\n")
        for line in complete:
            number += 1
            yield number, None if skipping or len(line) > max_length else line
            skipping = False
        if len(pending) > max_length:
            pending = ""
            skipping = True
    if pending or skipping:
        yield number + 1, None if skipping else pending


# --- JSON ------------------------------------------------------------------------------


class _JsonArrayReader:
    """The values of a JSON text: each element of a top-level array, or the one value.

    The text is read chunk by chunk into a buffer; each value is decoded with
    :meth:`catalog.io.safe_load.JsonDecoder.raw_decode` where it starts (which
    refuses a value nested too deep, ``NaN`` and a key given twice), and the
    consumed part of the buffer is dropped. A value that
    does not fit in the buffer yet is retried after reading as much again as is
    pending (so a large value costs linear time, not quadratic), up to
    ``limits.max_document_text`` characters: past them it is refused unread.
    """

    def __init__(self, stream: IO[Any], source: str, chunk_size: int, limits: Limits) -> None:
        self.chunks = text_chunks(stream, source, chunk_size)
        self.source = source
        self.chunk_size = chunk_size
        self.limits = limits
        self.decoder = JsonDecoder(limits)
        self.buffer = ""
        self.pos = 0
        self.eof = False
        self.offset = 0  # where the buffer starts in the whole text
        self.dropped_lines = 0  # newlines in the part of the text already dropped
        self.line_start = 0  # where the line holding the buffer's start begins
        self.count = 0

    # buffer

    def _fill(self, at_least: int = 1) -> bool:
        """Read at least ``at_least`` more characters (fewer at the end); False when
        nothing more could be read. The buffer is never compacted here, so offsets
        into it stay valid."""
        if self.eof:
            return False
        parts = [self.buffer]
        added = 0
        while added < at_least:
            chunk = next(self.chunks, None)
            if chunk is None:
                self.eof = True
                break
            parts.append(chunk)
            added += len(chunk)
        if added:
            self.buffer = "".join(parts)
        return added > 0

    def _compact(self) -> None:
        """Drop the consumed part of the buffer."""
        if self.pos:
            newlines = self.buffer.count("\n", 0, self.pos)
            if newlines:
                self.dropped_lines += newlines
                self.line_start = self.offset + self.buffer.rfind("\n", 0, self.pos) + 1
            self.offset += self.pos
            self.buffer = self.buffer[self.pos :]
            self.pos = 0

    def _skip_whitespace(self) -> str:
        """The next non-whitespace character (consumed up to it), or "" at the end."""
        while True:
            while self.pos < len(self.buffer) and self.buffer[self.pos] in _WHITESPACE:
                self.pos += 1
            if self.pos < len(self.buffer):
                return self.buffer[self.pos]
            self.pos = len(self.buffer)
            self._compact()
            if not self._fill():
                return ""

    # errors

    def _where(self, index: int) -> str:
        line = self.dropped_lines + self.buffer.count("\n", 0, index) + 1
        newline = self.buffer.rfind("\n", 0, index)
        start = self.offset + newline + 1 if newline >= 0 else self.line_start
        return f"line {line} column {self.offset + index - start + 1}"

    def _error(self, position: str, message: str, index: int) -> InputFormatError:
        return input_error(position, f"not valid JSON: {message} ({self._where(index)})")

    def _too_long(self, position: str) -> InputFormatError:
        limit = self.limits.max_document_text
        return input_error(
            position,
            f"the document's text is longer than the limit of {limit} characters "
            f"({self._where(self.pos)})",
        )

    # values

    def _value(self, position: str) -> Any:
        """Decode the value starting at ``pos``, reading more text while it is incomplete."""
        limit = self.limits.max_document_text
        while True:
            try:
                value, end = self.decoder.raw_decode(self.buffer, self.pos)
            except JsonRefusedError as exc:
                raise input_error(position, f"{exc.msg} ({self._where(exc.pos)})") from None
            except json.JSONDecodeError as exc:
                pending = len(self.buffer) - self.pos
                if pending > limit:
                    raise self._too_long(position) from None
                if self._fill(min(max(self.chunk_size, pending), limit + 1 - pending)):
                    continue
                raise self._error(position, exc.msg, exc.pos) from None
            if end - self.pos > limit:
                raise self._too_long(position)
            # A number may continue in text not read yet ("1" of "1e5", "1.5" of
            # "1.5e-3"): it is final once three more characters (or the end) are
            # buffered, the longest continuation the decoder could have left out.
            lookahead = 3 if _is_number(value) else 1
            if len(self.buffer) - end < lookahead and self._fill(self.chunk_size):
                continue
            self.pos = end
            return value

    def __iter__(self) -> Iterator[tuple[str, Any]]:
        first = self._skip_whitespace()
        if not first:
            raise self._error(f"{self.source}#1", "the input is empty", self.pos)
        if first != "[":
            yield f"{self.source}#1", self._value(f"{self.source}#1")
            self._expect_end(f"{self.source}#1")
            return
        self.pos += 1
        if self._skip_whitespace() == "]":
            self.pos += 1
            self._expect_end(f"{self.source}#1")
            return
        while True:
            self.count += 1
            position = f"{self.source}#{self.count}"
            if self._skip_whitespace() == "":
                raise self._error(position, "the array is not closed", self.pos)
            yield position, self._value(position)
            if self.pos > self.chunk_size:
                self._compact()
            delimiter = self._skip_whitespace()
            if delimiter == ",":
                self.pos += 1
                if self._skip_whitespace() == "]":
                    raise self._error(
                        f"{self.source}#{self.count + 1}", "a comma before ']'", self.pos
                    )
                continue
            if delimiter == "]":
                self.pos += 1
                self._expect_end(position)
                return
            if delimiter == "":
                raise self._error(position, "the array is not closed", self.pos)
            raise self._error(
                f"{self.source}#{self.count + 1}", "expected ',' or ']' after an element", self.pos
            )

    def _expect_end(self, position: str) -> None:
        if self._skip_whitespace():
            raise self._error(position, "extra data after the top-level value", self.pos)


def _is_number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def _iter_json(
    stream: IO[Any], source: str, chunk_size: int, limits: Limits
) -> Iterator[tuple[str, Any]]:
    return iter(_JsonArrayReader(stream, source, chunk_size, limits))


def _iter_jsonl(
    stream: IO[Any],
    source: str,
    chunk_size: int,
    on_error: ErrorHandler | None,
    limits: Limits,
) -> Iterator[tuple[str, Any]]:
    limit = limits.max_document_text
    for number, line in _lines(stream, source, chunk_size, limit):
        if line is not None and not line.strip():
            continue
        position = f"{source}:{number}"
        try:
            if line is None:
                raise input_error(
                    position, f"the record is longer than the limit of {limit} characters"
                )
            document = load_json(line, limits=limits, source=position)
        except InputFormatError as error:
            if on_error is None:
                raise
            on_error(position, error)
            continue
        yield position, document


# --- YAML ------------------------------------------------------------------------------


def _iter_yaml(
    stream: IO[Any], source: str, chunk_size: int, limits: Limits
) -> Iterator[tuple[str, Any]]:
    count = 0
    for document in load_yaml_documents(
        stream, limits=limits, source=source, chunk_size=chunk_size
    ):
        count += 1
        if document is None:  # an empty document (a stray '---')
            continue
        yield f"{source}#{count}", document


# --- streams -------------------------------------------------------------------------


def iter_stream(
    stream: IO[bytes] | IO[str],
    fmt: StreamFormat,
    source: str,
    *,
    chunk_size: int = CHUNK_SIZE,
    on_error: ErrorHandler | None = None,
    limits: Limits = DEFAULT_LIMITS,
) -> Iterator[tuple[str, Any]]:
    """``(position, document)`` for each document of a binary (UTF-8) or text stream.

    ``fmt``: ``json`` (an array of documents, element by element, or a single
    document), ``jsonl`` (one document per non-blank line) or ``yaml`` (one or
    more ``---`` documents; empty ones are skipped). Positions are
    ``source#n`` (json, yaml) and ``source:line`` (jsonl). Raises
    :class:`~catalog.errors.InputFormatError` naming the position of malformed
    input; with ``on_error``, a malformed JSON Lines record is passed to it and
    skipped (the other formats cannot be read past an error). A document past
    ``limits`` (its text, depth, YAML aliases and size) is malformed input.
    """
    if chunk_size < 1:
        raise ValueError("chunk_size must be at least 1")
    if fmt == "json":
        return _iter_json(stream, source, chunk_size, limits)
    if fmt == "jsonl":
        return _iter_jsonl(stream, source, chunk_size, on_error, limits)
    if fmt == "yaml":
        return _iter_yaml(stream, source, chunk_size, limits)
    raise input_error(
        source, f"unknown format {fmt!r} (expected one of {', '.join(STREAM_FORMATS)})"
    )


# --- content sniffing --------------------------------------------------------------------

_MEDIA_TYPES: dict[str, StreamFormat] = {
    "application/json": "json",
    "text/json": "json",
    "application/x-ndjson": "jsonl",
    "application/ndjson": "jsonl",
    "application/jsonl": "jsonl",
    "application/x-jsonl": "jsonl",
    "application/jsonlines": "jsonl",
    "application/x-jsonlines": "jsonl",
    "application/json-seq": "jsonl",
    "application/yaml": "yaml",
    "application/x-yaml": "yaml",
    "text/yaml": "yaml",
    "text/x-yaml": "yaml",
}


def sniff(content_type: str | None, first_bytes: bytes) -> StreamFormat:
    """The format of a request body: by its content type, else by its first bytes.

    ``application/json`` (and ``+json`` types) is ``json``;
    ``application/x-ndjson`` (and the other JSON Lines names) ``jsonl``;
    ``application/yaml``, ``text/yaml`` (and ``+yaml`` types) ``yaml``. Any other
    type (none, ``text/plain``, ``application/octet-stream``) is told from the
    content: ``[`` starts a JSON array; after ``{``, a first line that is a
    complete JSON value with more lines after it, or a first line longer than
    the sample, is JSON Lines (a record is often longer than a small sample; a
    single compact object reads the same either way), and an object spread over
    several lines is JSON; anything else is YAML. The content type is the
    reliable signal.
    """
    if content_type:
        media = content_type.split(";", 1)[0].strip().lower()
        if media in _MEDIA_TYPES:
            return _MEDIA_TYPES[media]
        if media.endswith("+json"):
            return "json"
        if media.endswith("+yaml"):
            return "yaml"
    text = first_bytes.decode("utf-8", errors="replace").lstrip(_BOM + _WHITESPACE)
    if not text or text.startswith("["):
        return "json"
    if text.startswith("{"):
        first, newline, rest = text.partition("\n")
        if not newline:
            # the first line runs past the sample: a long JSON Lines record, or one
            # compact object, which JSON Lines reads as well
            return "jsonl"
        try:
            json.loads(first)
        except json.JSONDecodeError:
            return "json"  # an object over several lines
        return "jsonl" if rest.strip() else "json"
    return "yaml"


# --- paths -----------------------------------------------------------------------------


def format_of(name: str | PurePosixPath | Path) -> StreamFormat:
    """The format of a design file by its suffix (``.yaml``/``.yml``, ``.json``,
    ``.jsonl``/``.ndjson``); raises :class:`InputFormatError` for any other."""
    suffix = PurePosixPath(str(name)).suffix.lower()
    if suffix in DESIGN_SUFFIXES:
        return DESIGN_SUFFIXES[suffix]
    if suffix in _URDF_SUFFIXES:
        raise input_error(
            str(name), "a URDF file holds one robot, not design documents: read it as urdf"
        )
    raise input_error(
        str(name),
        f"cannot tell the format from the suffix {suffix!r} (expected "
        f"{', '.join(DESIGN_SUFFIXES)} or .zip; or give the format)",
    )


def _is_input_file(path: Path) -> bool:
    suffix = path.suffix.lower()
    return suffix in DESIGN_SUFFIXES or suffix in _ARCHIVE_SUFFIXES


def _is_archive_member(name: str) -> bool:
    pure = PurePosixPath(name)
    if name.endswith("/") or pure.parts[:1] == ("__MACOSX",) or pure.name.startswith("._"):
        return False
    return pure.suffix.lower() in DESIGN_SUFFIXES


def _guarded(
    items: Iterator[tuple[str, Any]], on_error: ErrorHandler | None, where: str
) -> Iterator[tuple[str, Any]]:
    """``items``; with ``on_error``, an error ends them after passing it on (at its own
    position, else at ``where``)."""
    if on_error is None:
        yield from items
        return
    try:
        yield from items
    except InputFormatError as exc:
        on_error(position_of(exc) or where, exc)


def _is_archive(path: Path) -> bool:
    return path.suffix.lower() in _ARCHIVE_SUFFIXES


def _iter_file(
    path: Path,
    fmt: StreamFormat | None,
    chunk_size: int,
    on_error: ErrorHandler | None,
    limits: Limits,
) -> Iterator[tuple[str, Any]]:
    """One design file or zip archive (``fmt``: the format of every document in it)."""
    source = str(path)
    if _is_archive(path):
        yield from _iter_archive(path, source, fmt, chunk_size, on_error, limits)
        return
    stream_format = fmt or format_of(path)
    try:
        handle = open(path, "rb")  # noqa: SIM115 - closed below, also on early exit
    except OSError as exc:
        raise input_error(source, f"cannot read: {exc.strerror}") from None
    with handle:
        yield from iter_stream(
            handle, stream_format, source, chunk_size=chunk_size, on_error=on_error, limits=limits
        )


def _member_error(
    where: str, exc: Exception, on_error: ErrorHandler | None
) -> InputFormatError | None:
    """The error for a damaged archive member, or None once ``on_error`` has it."""
    error = input_error(where, f"cannot read the archive member: {exc}")
    if on_error is None:
        return error
    on_error(where, error)
    return None


def iter_archive(
    stream: IO[bytes],
    source: str,
    *,
    fmt: StreamFormat | None = None,
    chunk_size: int = CHUNK_SIZE,
    on_error: ErrorHandler | None = None,
    limits: Limits = DEFAULT_LIMITS,
) -> Iterator[tuple[str, Any]]:
    """``(position, document)`` for each document of the design files in a zip
    archive read from a seekable binary ``stream`` (an uploaded body), members in
    the order of their names, each read by its suffix (or as ``fmt``); positions
    ``source/member#n``. Errors as :func:`iter_paths` gives them for an archive."""
    return _iter_archive(stream, source, fmt, chunk_size, on_error, limits)


def is_zip(first_bytes: bytes) -> bool:
    """Whether a body starting with ``first_bytes`` is a zip archive (its signature)."""
    return first_bytes[:4] in (b"PK\x03\x04", b"PK\x05\x06")


def _iter_archive(
    path: Path | IO[bytes],
    source: str,
    fmt: StreamFormat | None,
    chunk_size: int,
    on_error: ErrorHandler | None,
    limits: Limits,
) -> Iterator[tuple[str, Any]]:
    try:
        archive = zipfile.ZipFile(path)
    except (zipfile.BadZipFile, OSError) as exc:
        message = exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc)
        raise input_error(source, f"not a readable zip archive: {message}") from None
    with archive:
        members = sorted(
            (info for info in archive.infolist() if _is_archive_member(info.filename)),
            key=lambda info: info.filename,
        )
        for info in members:
            where = f"{source}/{info.filename}"
            member_format = fmt or DESIGN_SUFFIXES[PurePosixPath(info.filename).suffix.lower()]
            try:
                member = archive.open(info)
            except (zipfile.BadZipFile, NotImplementedError, RuntimeError) as exc:
                error = _member_error(where, exc, on_error)
                if error is not None:
                    raise error from None
                continue
            with member:
                documents = iter_stream(
                    member,
                    member_format,
                    where,
                    chunk_size=chunk_size,
                    on_error=on_error,
                    limits=limits,
                )
                try:
                    yield from _guarded(documents, on_error, where)
                except (zipfile.BadZipFile, EOFError, zlib.error) as exc:
                    error = _member_error(where, exc, on_error)
                    if error is not None:
                        raise error from None


def _iter_serroblib(path: Path, on_error: ErrorHandler | None) -> Iterator[tuple[str, Any]]:
    from catalog.io.serroblib import ExpressionError, read_table, row_to_document

    if not path.exists():
        raise input_error(str(path), "no such file or directory")
    tables = sorted(p for p in path.rglob("*.csv") if p.is_file()) if path.is_dir() else [path]
    for table in tables:

        def rows(table: Path = table) -> Iterator[tuple[str, Any]]:
            for row in read_table(table):
                position = f"{row.file}:{row.line}"
                try:
                    document = row_to_document(row)
                except ExpressionError as exc:
                    raise input_error(position, str(exc)) from None
                yield position, document

        yield from _guarded(rows(), on_error, str(table))


def _iter_urdf(
    path: Path, on_error: ErrorHandler | None, limits: Limits, options: UrdfOptions | None
) -> Iterator[tuple[str, Any]]:
    """A URDF file (or ``.xacro``, refused), or each ``*.urdf`` of a folder
    (recursively, sorted by path): one document per file, at the file's path."""
    from catalog.io.urdf import read_urdf_file, urdf_files

    for file in urdf_files(path):

        def one(file: Path = file) -> Iterator[tuple[str, Any]]:
            yield str(file), read_urdf_file(file, options=options, limits=limits)

        yield from _guarded(one(), on_error, str(file))


def _iter_parroblib(path: Path, on_error: ErrorHandler | None) -> Iterator[tuple[str, Any]]:
    from catalog.io.parroblib import iter_documents

    if not path.exists():
        raise input_error(str(path), "no such file or directory")

    def failed(position: str, error: InputFormatError) -> None:
        if on_error is None:
            raise error
        on_error(position, error)

    yield from iter_documents(path, on_error=failed)


def _iter_path(
    path: Path,
    fmt: PathFormat,
    chunk_size: int,
    on_error: ErrorHandler | None,
    limits: Limits,
    urdf: UrdfOptions | None = None,
) -> Iterator[tuple[str, Any]]:
    if fmt == "urdf" or (
        fmt == "auto" and not path.is_dir() and path.suffix.lower() in _URDF_SUFFIXES
    ):
        yield from _iter_urdf(path, on_error, limits, urdf)
        return
    if fmt == "serroblib":
        yield from _iter_serroblib(path, on_error)
        return
    if fmt == "parroblib":
        yield from _iter_parroblib(path, on_error)
        return
    stream_format: StreamFormat | None = None if fmt == "auto" else fmt
    if path.is_dir():
        children = sorted(p for p in path.rglob("*") if p.is_file() and _is_input_file(p))
        for child in children:
            files = _iter_file(child, stream_format, chunk_size, on_error, limits)
            yield from _guarded(files, on_error, str(child))
        return
    if not path.exists():
        raise input_error(str(path), "no such file or directory")
    yield from _iter_file(path, stream_format, chunk_size, on_error, limits)


def iter_paths(
    paths: Iterable[str | Path],
    fmt: PathFormat = "auto",
    *,
    chunk_size: int = CHUNK_SIZE,
    on_error: ErrorHandler | None = None,
    limits: Limits = DEFAULT_LIMITS,
    urdf: UrdfOptions | None = None,
) -> Iterator[tuple[str, Any]]:
    """``(position, document)`` for every document under ``paths``, streaming.

    Each path is a design file (format by suffix with ``fmt="auto"``, else
    ``fmt``), a folder (its design files and zip archives, recursively, sorted
    by path), or a zip archive (its design members, sorted by name, each read as
    a stream). ``fmt="parroblib"`` reads ParRobLib's robots (the library's root, a
    ``sym_<t>T<r>R`` folder, one family folder or one list file), one design per
    robot and actuation as :func:`catalog.io.parroblib.iter_documents` assembles
    them, at position ``list file:line#A<k>``; a robot that cannot be built is an
    unreadable input. ``fmt="serroblib"`` reads SerRobLib tables instead: a ``.csv``
    table or a folder of them, each row as :func:`catalog.io.serroblib.row_to_document`
    at position ``file:line``. ``fmt="urdf"`` reads URDF files instead: a file,
    or the ``*.urdf`` files of a folder, each one document at its path
    (:func:`catalog.io.urdf.read_urdf_file` with the options ``urdf``, a loop file
    beside it read too); with ``fmt="auto"`` a ``.urdf`` (or ``.xacro``, refused)
    file named is read so, while a folder's URDF files are read with ``urdf`` only.

    Raises :class:`~catalog.errors.InputFormatError` at the first unreadable
    input. With ``on_error``, an input that cannot be read on (a missing path, a
    file of a folder, a zip member, a table, a malformed JSON Lines record) is
    passed to ``on_error(position, error)`` and the next one is read; the
    documents read before the error are kept. Design files are read within
    ``limits`` as :func:`iter_stream` reads them.
    """
    if fmt not in PATH_FORMATS:
        raise input_error(
            "format", f"unknown format {fmt!r} (expected one of {', '.join(PATH_FORMATS)})"
        )
    if chunk_size < 1:
        raise ValueError("chunk_size must be at least 1")
    for path in paths:
        documents = _iter_path(Path(path), fmt, chunk_size, on_error, limits, urdf)
        yield from _guarded(documents, on_error, str(path))


def read_bytes(
    data: bytes, fmt: StreamFormat, source: str, *, limits: Limits = DEFAULT_LIMITS
) -> Iterator[tuple[str, Any]]:
    """:func:`iter_stream` over bytes in memory (a small request body, a test)."""
    return iter_stream(io.BytesIO(data), fmt, source, limits=limits)
