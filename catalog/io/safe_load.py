"""The one safe way from JSON or YAML text to document data.

Every reader of design documents (files, request bodies, bulk imports) decodes
its text here, so that no input can crash, hang or bloat the process that reads
it. The bounds are those of :class:`~catalog.limits.Limits` (docs/DOCUMENTS.md,
"Limits"):

- text is UTF-8 (a leading byte order mark is dropped); other bytes are an error
  naming the position (:func:`decode_text`, :func:`text_chunks`);
- the text of one document is at most ``limits.max_document_text`` characters
  (four times ``max_document_bytes``), and is refused as soon as it runs past
  them, before the rest is read;
- mappings and lists nest at most ``max_depth`` levels: the brackets of each JSON
  value are counted (a value too deep for the decoder, or one cut short, is
  scanned for where it goes too deep), YAML is counted while it is scanned and
  composed;
- JSON: ``NaN``, ``Infinity`` and ``-Infinity`` are refused, and so are a key
  given twice in one object and an integer of more digits than Python converts;
- YAML: at most ``max_aliases`` alias uses per document, no alias inside the
  node it names (a recursive structure), a document at most
  ``max_document_bytes`` as JSON with every alias expanded (measured while
  composing, never by expanding), no key given twice in one mapping; booleans
  are ``true`` and ``false`` only (YAML 1.2): ``yes``, ``no``, ``on`` and
  ``off`` are text.

What a document's values may be (text without lone surrogates or control
characters, finite numbers) is checked by
:func:`catalog.model.check_document_value`, which every design goes through.

Every error is an :class:`~catalog.errors.InputFormatError` whose message
starts with the position and whose single problem has the position as its
``field`` (:func:`input_error`).
"""

from __future__ import annotations

import codecs
import json
import re
from collections.abc import Iterator, Mapping
from itertools import accumulate
from typing import IO, Any

import yaml
from yaml.constructor import ConstructorError
from yaml.error import MarkedYAMLError
from yaml.events import AliasEvent, MappingStartEvent, SequenceStartEvent
from yaml.nodes import MappingNode, Node, ScalarNode, SequenceNode

from catalog.errors import InputFormatError, LimitExceededError, Problem
from catalog.limits import DEFAULT_LIMITS, Limits
from catalog.model import field_name

__all__ = [
    "CHUNK_SIZE",
    "JsonDecoder",
    "JsonRefusedError",
    "decode_text",
    "input_error",
    "load_json",
    "load_yaml",
    "load_yaml_documents",
    "text_chunks",
]

#: characters (text streams) or bytes (binary streams) read at a time
CHUNK_SIZE = 64 * 1024

_BOM = "\ufeff"
_WHITESPACE = re.compile(r"[ \t\n\r]*")


def _skip_whitespace(text: str, pos: int) -> int:
    """Where the JSON white space at ``pos`` ends."""
    found = _WHITESPACE.match(text, pos)
    return found.end() if found is not None else pos


def input_error(position: str, message: str) -> InputFormatError:
    """An :class:`InputFormatError` at ``position``: ``"<position>: <message>"``."""
    return InputFormatError(f"{position}: {message}", [Problem(position, message)])


# --- text ------------------------------------------------------------------------------


def decode_text(body: bytes, field: str = "body") -> str:
    """``body`` as UTF-8 text, a leading byte order mark dropped.

    Raises :class:`InputFormatError` at ``field`` for bytes that are not UTF-8
    (Latin-1, UTF-16, binary), naming the offending byte.
    """
    try:
        text = body.decode("utf-8")
    except UnicodeDecodeError as exc:
        if body.startswith((codecs.BOM_UTF16_LE, codecs.BOM_UTF16_BE)):
            raise input_error(field, "not UTF-8 text: the text is UTF-16") from None
        raise input_error(field, f"not UTF-8 text: {exc.reason} at byte {exc.start}") from None
    return text.removeprefix(_BOM)


def text_chunks(stream: IO[Any], source: str, chunk_size: int = CHUNK_SIZE) -> Iterator[str]:
    """The stream's text, chunk by chunk (a binary stream decoded as UTF-8), its leading
    byte order mark dropped. Raises :class:`InputFormatError` at ``source`` for bytes
    that are not UTF-8, naming the offending byte."""
    decoder: codecs.IncrementalDecoder | None = None
    first = True
    read = 0  # bytes read
    while True:
        chunk = stream.read(chunk_size)
        if isinstance(chunk, bytes | bytearray | memoryview):
            if decoder is None:
                decoder = codecs.getincrementaldecoder("utf-8")()
            final = not chunk
            pending = len(decoder.getstate()[0])  # bytes of a character begun before
            try:
                text = decoder.decode(bytes(chunk), final=final)
            except UnicodeDecodeError as exc:
                if first and bytes(chunk).startswith((codecs.BOM_UTF16_LE, codecs.BOM_UTF16_BE)):
                    raise input_error(source, "not UTF-8 text: the text is UTF-16") from None
                at = read - pending + exc.start
                raise input_error(source, f"not UTF-8 text: {exc.reason} at byte {at}") from None
            read += len(chunk)
        elif isinstance(chunk, str):
            final = not chunk
            text = chunk
        else:
            raise TypeError(f"{source}: the stream returned {type(chunk).__name__}, not text")
        if first and text:
            text = text.removeprefix(_BOM)
            first = False
        if text:
            yield text
        if final:
            return


def _too_long(limits: Limits) -> str:
    return f"the document's text is longer than the limit of {limits.max_document_text} characters"


def _too_large(source: str, message: str) -> LimitExceededError:
    """A single document past its size: ``"<source>: <message>"`` at ``source``."""
    return LimitExceededError(f"{source}: {message}", [Problem(source, message)])


# --- JSON ------------------------------------------------------------------------------

# what the depth scan looks at: brackets, and strings (skipped whole; group 1 is empty
# when a string runs past the end of the text) and the constants JSON does not have
_JSON_TOKEN = re.compile(r'[\[\]{}]|"[^"\\]*(?:\\.[^"\\]*)*("?)|(-?Infinity|NaN)', re.DOTALL)
_JSON_STRING = re.compile(r'"[^"\\]*(?:\\.[^"\\]*)*"', re.DOTALL)
_NOT_BRACKET = re.compile(r"[^\[\]{}]+")
_BRACKET_DEPTH = {"[": 1, "{": 1, "]": -1, "}": -1}


def _depth(text: str, start: int, end: int) -> int:
    """How deep the brackets of the well-formed JSON value ``text[start:end]`` nest."""
    value = text[start:end]
    if value[:1] not in ("[", "{"):
        return 0
    brackets = _NOT_BRACKET.sub("", _JSON_STRING.sub("", value))
    return max(accumulate(map(_BRACKET_DEPTH.__getitem__, brackets)))


class JsonRefusedError(json.JSONDecodeError):
    """JSON text that is well formed but refused (too deep, ``NaN``, a key given
    twice): reading more of the input would not make it acceptable."""


class _Refused:
    """What the decoder's hooks leave where a refused value was."""

    __slots__ = ("key", "message")

    def __init__(self, message: str, key: str | None = None) -> None:
        self.message = message
        self.key = key


class JsonDecoder:
    """Decodes JSON values within ``limits``.

    :meth:`raw_decode` is :meth:`json.JSONDecoder.raw_decode` that refuses
    (:class:`JsonRefusedError`) a value nested deeper than ``limits.max_depth``,
    the constants ``NaN``, ``Infinity`` and ``-Infinity``, a key given twice in an
    object and an integer of too many digits; the refusal names the field inside
    the value where it is known (``metadata.x``).
    """

    def __init__(self, limits: Limits = DEFAULT_LIMITS) -> None:
        self.limits = limits
        self._refused = False
        self._decoder = json.JSONDecoder(
            object_pairs_hook=self._object, parse_constant=self._constant
        )

    def _object(self, pairs: list[tuple[str, Any]]) -> Any:
        value = dict(pairs)
        if len(value) == len(pairs):
            return value
        self._refused = True
        seen: set[str] = set()
        for key, _ in pairs:
            if key in seen:
                return _Refused("the key is given twice in the object", key)
            seen.add(key)
        raise AssertionError("a key given twice was not found")  # pragma: no cover

    def _constant(self, name: str) -> Any:
        self._refused = True
        return _Refused(f"{name} is not a number of JSON (write a finite number, or null)")

    def depth_error(self, text: str, start: int = 0) -> int | None:
        """Where the value at ``start`` goes deeper than ``limits.max_depth`` (the index
        of the opening bracket), else None. Reads only the value (and no further than
        the text goes, for a value not complete yet)."""
        if text[start : start + 1] not in ("[", "{"):
            return None
        depth = 0
        for token in _JSON_TOKEN.finditer(text, start):
            first = text[token.start()]
            if first in "[{":
                depth += 1
                if depth > self.limits.max_depth:
                    return token.start()
            elif first in "]}":
                depth -= 1
                if depth == 0:
                    return None
            elif first == '"' and not token.group(1):
                return None  # a string not complete yet
        return None

    def raw_decode(self, text: str, start: int = 0) -> tuple[Any, int]:
        """The JSON value at ``start`` (no white space before it) and where it ends.

        Raises :class:`json.JSONDecodeError` for malformed text (or text that ends
        before the value does) and :class:`JsonRefusedError` for a refused value.
        The depth is checked on the decoded value's text (in C, from a count of its
        brackets), and scanned bracket by bracket only to say where a value too deep
        goes past the limit: a value deep enough to stop the decoder (Python's
        recursion limit) and a value that ended early or went wrong are scanned
        before they are reported, so a deep value is refused before more is read.
        """
        self._refused = False
        try:
            value, end = self._decoder.raw_decode(text, start)
        except RecursionError:
            raise self._too_deep(text, start, self.depth_error(text, start)) from None
        except json.JSONDecodeError:
            at = self.depth_error(text, start)
            if at is not None:
                raise self._too_deep(text, start, at) from None
            raise
        except ValueError:  # an integer longer than Python converts (4300 digits)
            raise JsonRefusedError("an integer has too many digits", text, start) from None
        if _depth(text, start, end) > self.limits.max_depth:
            raise self._too_deep(text, start, self.depth_error(text, start))
        if self._refused:
            self._refused = False
            raise self._refusal(value, text, start, end)
        return value, end

    def _too_deep(self, text: str, start: int, at: int | None) -> JsonRefusedError:
        message = f"nested deeper than the limit of {self.limits.max_depth} levels"
        return JsonRefusedError(message, text, start if at is None else at)

    @staticmethod
    def _refusal(value: Any, text: str, start: int, end: int) -> JsonRefusedError:
        loc, refused = _find_refused(value)
        if refused.key is not None:
            loc = [*loc, refused.key]
        where = start
        if refused.key is None:  # a constant: find it in the text, outside strings
            for token in _JSON_TOKEN.finditer(text, start, end):
                if token.group(2):
                    where = token.start()
                    break
        field = field_name(loc)
        return JsonRefusedError(f"{field + ': ' if field else ''}{refused.message}", text, where)


def _find_refused(value: Any) -> tuple[list[str | int], _Refused]:
    """Where the first refused value in ``value`` is (its keys and indexes), and it."""
    stack: list[tuple[list[str | int], Any]] = [([], value)]
    while stack:
        loc, item = stack.pop()
        if isinstance(item, _Refused):
            return loc, item
        if isinstance(item, Mapping):
            stack.extend(([*loc, k], v) for k, v in reversed(list(item.items())))
        elif isinstance(item, list):
            stack.extend(([*loc, i], v) for i, v in reversed(list(enumerate(item))))
    raise AssertionError("no refused value found")  # pragma: no cover


def _json_message(exc: json.JSONDecodeError) -> str:
    """``not valid JSON: <what> (line L column C)``; a refused value without the prefix."""
    what = exc.msg if isinstance(exc, JsonRefusedError) else f"not valid JSON: {exc.msg}"
    return f"{what} (line {exc.lineno} column {exc.colno})"


def load_json(text: str | bytes, *, limits: Limits = DEFAULT_LIMITS, source: str = "body") -> Any:
    """The one JSON value of ``text`` (one document: a request body, a JSON Lines record).

    Bytes are decoded as UTF-8 (:func:`decode_text`). Raises
    :class:`InputFormatError` at ``source`` for text that is not UTF-8, not valid
    JSON, nested deeper than ``limits.max_depth``, or holding ``NaN``/``Infinity``,
    a key given twice or an integer of too many digits; and
    :class:`~catalog.errors.LimitExceededError` at ``source`` for a text longer
    than ``limits.max_document_text`` characters (the size of the data itself is
    for :func:`catalog.model.check_document_value`).
    """
    if isinstance(text, bytes | bytearray):
        text = decode_text(bytes(text), source)
    if len(text) > limits.max_document_text:
        raise _too_large(source, _too_long(limits))
    decoder = JsonDecoder(limits)
    start = _skip_whitespace(text, 1 if text.startswith(_BOM) else 0)
    try:
        value, end = decoder.raw_decode(text, start)
        end = _skip_whitespace(text, end)
        if end != len(text):
            raise json.JSONDecodeError("Extra data", text, end)
    except json.JSONDecodeError as exc:
        raise input_error(source, _json_message(exc)) from None
    return value


# --- YAML ------------------------------------------------------------------------------

_BOOL_TAG = "tag:yaml.org,2002:bool"
_INT_TAG = "tag:yaml.org,2002:int"
_MERGE_TAG = "tag:yaml.org,2002:merge"
_STR_TAG = "tag:yaml.org,2002:str"
#: longest integer literal read (Python converts no more digits; a longer
#: sexagesimal integer would cost quadratic time)
_MAX_INTEGER_TEXT = 4300


class _LimitError(MarkedYAMLError):
    """A YAML document past a limit (at ``problem_mark``, when known); ``size`` when
    the limit is the document's size (its text, or its data with aliases expanded)."""

    def __init__(self, problem: str, problem_mark: Any = None, *, size: bool = False) -> None:
        super().__init__(problem=problem, problem_mark=problem_mark)
        self.size = size


class _YamlText:
    """The text of a YAML stream for the loader (``read``), holding each document to
    ``limits.max_document_text`` characters: a read past them raises, so a long
    document is refused within a few chunks of its limit, before the rest is read.

    PyYAML reads up to two chunks ahead of what it has scanned (on its first reads),
    so the text up to the last two chunks read is the part known to be scanned.
    """

    def __init__(self, chunks: Iterator[str], limits: Limits, name: str) -> None:
        self.chunks = chunks
        self.limits = limits
        self.name = name  # what PyYAML's messages call the text
        self.scanned = 0  # characters read before the last two chunks
        self.last = (0, 0)  # the lengths of the last two chunks read
        self.document_start = 0  # where the document being read starts

    def read(self, size: int = -1, /) -> str:
        if self.scanned - self.document_start > self.limits.max_document_text:
            raise _LimitError(problem=_too_long(self.limits), size=True)
        chunk = next(self.chunks, "")
        self.scanned += self.last[0]
        self.last = (self.last[1], len(chunk))
        return chunk


class _Loader(yaml.SafeLoader):
    """PyYAML's safe loader, counting while it composes each document: nesting depth,
    alias uses and the document's size as JSON with every alias expanded (each node
    knows the size and height of what it expands to, so an alias costs one step).
    An alias inside the node it names (``&a [*a]``) and a key given twice in one
    mapping are refused; booleans are ``true``/``false`` only."""

    # YAML 1.2 booleans: yes/no/on/off stay text
    yaml_implicit_resolvers = {  # noqa: RUF012 - PyYAML's class-level table
        first: [(tag, regexp) for tag, regexp in resolvers if tag != _BOOL_TAG]
        for first, resolvers in yaml.SafeLoader.yaml_implicit_resolvers.items()
    }

    def __init__(self, text: _YamlText) -> None:
        super().__init__(text)
        self.text = text
        self.limits = text.limits
        # id(node) -> (bytes as JSON, height) of every node of the document composed
        self.measured: dict[int, tuple[int, int]] = {}
        self.depth = 0
        self.aliases = 0

    def compose_document(self) -> Node | None:
        self.measured = {}
        self.depth = 0
        self.aliases = 0
        self.text.document_start = self.index
        node = super().compose_document()
        self.measured = {}
        self.text.document_start = self.index
        return node

    def compose_node(self, parent: Node | None, index: Any) -> Node | None:
        limits = self.limits
        if self.check_event(AliasEvent):
            event = self.peek_event()  # type: ignore[no-untyped-call]
            self.aliases += 1
            if self.aliases > limits.max_aliases:
                raise _LimitError(
                    problem=f"more than the limit of {limits.max_aliases} aliases in the document",
                    problem_mark=event.start_mark,
                )
            anchor = getattr(event, "anchor", None)
            target = self.anchors.get(anchor) if anchor is not None else None
            if target is not None and id(target) not in self.measured:
                raise _LimitError(
                    problem=f"the alias *{anchor} is inside the node it names "
                    "(a recursive structure)",
                    problem_mark=event.start_mark,
                )
            node = super().compose_node(parent, index)
            assert node is not None
            _, height = self.measured[id(node)]
            if self.depth + height > limits.max_depth:
                raise self._too_deep(event.start_mark)
            return node
        event = self.peek_event()  # type: ignore[no-untyped-call]
        collection = isinstance(event, SequenceStartEvent | MappingStartEvent)
        if collection:
            self.depth += 1
            if self.depth > limits.max_depth:
                raise self._too_deep(event.start_mark)
        node = super().compose_node(parent, index)
        assert node is not None
        if collection:
            self.depth -= 1
        size, height = self._measure(node)
        self.measured[id(node)] = (size, height)
        if size > limits.max_document_bytes:
            raise _LimitError(
                problem=f"the document is larger than the limit of {limits.max_document_bytes} "
                "bytes (as JSON, aliases expanded)",
                problem_mark=node.start_mark,
                size=True,
            )
        return node

    def fetch_flow_collection_start(self, TokenClass: Any) -> None:
        # the scanner runs ahead of the composer, keeping a possible key for each open
        # bracket: refuse the depth here, before it scans far into deep flow brackets
        super().fetch_flow_collection_start(TokenClass)
        if self.flow_level > self.limits.max_depth:
            raise self._too_deep(self.tokens[-1].start_mark)

    def _too_deep(self, mark: Any) -> _LimitError:
        return _LimitError(
            problem=f"nested deeper than the limit of {self.limits.max_depth} levels",
            problem_mark=mark,
        )

    def _measure(self, node: Node) -> tuple[int, int]:
        """Bytes as JSON and height of the composed ``node`` (its children measured)."""
        if isinstance(node, ScalarNode):
            return len(node.value) + 2, 0
        measured = self.measured
        if isinstance(node, SequenceNode):
            size, height = 1 + len(node.value), 0
            for child in node.value:
                s, h = measured[id(child)]
                size += s
                height = max(height, h)
            return size, height + 1
        assert isinstance(node, MappingNode)
        size, height = 1 + 2 * len(node.value), 0
        keys: set[Any] = set()
        for key_node, value_node in node.value:
            for child in (key_node, value_node):
                s, h = measured[id(child)]
                size += s
                height = max(height, h)
            if isinstance(key_node, ScalarNode) and key_node.tag != _MERGE_TAG:
                # text is itself; other scalars are compared by value (1 and 0x1)
                tag = key_node.tag
                key = key_node.value if tag == _STR_TAG else self.construct_object(key_node)
                if key in keys:
                    raise ConstructorError(
                        "while composing a mapping",
                        node.start_mark,
                        f"found the key {key!r} twice",
                        key_node.start_mark,
                    )
                keys.add(key)
        return size, height + 1

    def construct_object(self, node: Node, deep: bool = False) -> Any:
        try:
            return super().construct_object(node, deep)
        except (ValueError, OverflowError) as exc:  # a date out of range, ...
            what = f" {node.value!r}" if isinstance(node, ScalarNode) else ""
            raise ConstructorError(
                None, None, f"cannot read the value{what}: {exc}", node.start_mark
            ) from None

    def construct_yaml_int(self, node: ScalarNode) -> int:
        if len(node.value) > _MAX_INTEGER_TEXT:
            raise ConstructorError(None, None, "an integer has too many digits", node.start_mark)
        return super().construct_yaml_int(node)


_Loader.add_implicit_resolver(
    _BOOL_TAG, re.compile(r"^(?:true|True|TRUE|false|False|FALSE)$"), list("tTfF")
)
_Loader.add_constructor(_INT_TAG, _Loader.construct_yaml_int)


_TOO_DEEP_TO_READ = "nested too deep to read here"


def _yaml_message(exc: yaml.YAMLError) -> str:
    if isinstance(exc, _LimitError):
        mark = exc.problem_mark
        where = f" (line {mark.line + 1} column {mark.column + 1})" if mark is not None else ""
        return f"{exc.problem}{where}"
    lines = (line.strip() for line in str(exc).splitlines())
    return "not valid YAML: " + "; ".join(line for line in lines if line)


def _yaml_text(
    text: str | IO[Any], source: str, limits: Limits, chunk_size: int = CHUNK_SIZE
) -> _YamlText:
    if isinstance(text, str):
        text = text.removeprefix(_BOM)
        chunks: Iterator[str] = (text[i : i + chunk_size] for i in range(0, len(text), chunk_size))
    else:
        chunks = text_chunks(text, source, chunk_size)
    return _YamlText(chunks, limits, source)


def load_yaml_documents(
    text: str | IO[Any],
    *,
    limits: Limits = DEFAULT_LIMITS,
    source: str = "body",
    chunk_size: int = CHUNK_SIZE,
) -> Iterator[Any]:
    """Each document of a YAML text or stream, in order (None for an empty one).

    A stream is read ``chunk_size`` at a time, a binary one decoded as UTF-8; one
    document is composed at a time. Raises :class:`InputFormatError` at ``source#n`` (the
    n-th document, from 1, empty ones counted) for text that is not UTF-8 or not
    valid YAML and for a document past ``limits``.
    """
    count = 0
    try:
        loader = _Loader(_yaml_text(text, source, limits, chunk_size))  # reads the first chunk
    except yaml.YAMLError as exc:
        raise input_error(f"{source}#1", _yaml_message(exc)) from None
    try:
        while True:
            try:
                if not loader.check_data():  # type: ignore[no-untyped-call]
                    return
                document = loader.get_data()
            except yaml.YAMLError as exc:
                raise input_error(f"{source}#{count + 1}", _yaml_message(exc)) from None
            except RecursionError:  # only when called from deep down a stack
                raise input_error(f"{source}#{count + 1}", _TOO_DEEP_TO_READ) from None
            count += 1
            yield document
    finally:
        loader.dispose()


def load_yaml(text: str | bytes, *, limits: Limits = DEFAULT_LIMITS, source: str = "body") -> Any:
    """The one document of a YAML text (a request body; None for an empty one).

    Bytes are decoded as UTF-8 (:func:`decode_text`). Raises
    :class:`InputFormatError` at ``source`` as :func:`load_yaml_documents` does
    and for a text of more than one document, but
    :class:`~catalog.errors.LimitExceededError` at ``source`` for a document past
    its size: a text longer than ``limits.max_document_text`` characters, or data
    larger than ``limits.max_document_bytes`` with its aliases expanded.
    """
    if isinstance(text, bytes | bytearray):
        text = decode_text(bytes(text), source)
    if len(text) > limits.max_document_text:
        raise _too_large(source, _too_long(limits))
    try:
        loader = _Loader(_yaml_text(text, source, limits))  # reads the first chunk
        try:
            return loader.get_single_data()
        finally:
            loader.dispose()
    except _LimitError as exc:
        if exc.size:
            raise _too_large(source, _yaml_message(exc)) from None
        raise input_error(source, _yaml_message(exc)) from None
    except yaml.YAMLError as exc:
        raise input_error(source, _yaml_message(exc)) from None
    except RecursionError:  # only when called from deep down a stack
        raise input_error(source, _TOO_DEEP_TO_READ) from None
