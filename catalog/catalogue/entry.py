"""A design as the catalogue keeps it: an :class:`Entry`, computed once from its document.

An entry holds everything a catalogue row stores and every search reads: the
document as given, the canonical JSON and its hash, the canonical forms of the
design's level graphs (their keys, indexed, and their canonical orders, which
map one design onto another with no graph rebuilt), the analysis of
``manipcat analyze`` (DESIGN.md section 9), the classes, and the figures the
listings filter on, typed.

:func:`make_entry` validates, keys and analyses a document in one call; the
pieces are :func:`keyed_entry` (validation and keys) and :func:`analysed`.
:func:`prepare_batch` prepares a batch of documents for an import, the errors
as :class:`Failure` values (plain data, so that a worker process can hand them
back); :func:`prepare_rows` hands out the rows to insert instead (the JSON
columns as text), and :class:`Preparer` runs it in a pool of processes.
"""

from __future__ import annotations

import itertools
import json
from collections import deque
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from concurrent.futures import Future, ProcessPoolExecutor
from dataclasses import asdict, dataclass, field, replace
from datetime import date, datetime
from typing import Any

from catalog.analysis import analyze
from catalog.classify import classes_of
from catalog.errors import DesignError, ManipcatError, Problem
from catalog.io.documents import load_design
from catalog.io.parroblib import provenance
from catalog.isomorphism import INDEXED, KEY_ALGORITHM, LevelForm, design_forms
from catalog.kinematics.motion import MobilityOptions
from catalog.limits import STORED_LIMITS, Limits
from catalog.model import Design, canonical_json, content_hash
from catalog.parallel import pool_size, process_pool
from catalog.synthesis.runs import provenance as synthesis_provenance

Position = int | str


@dataclass(frozen=True)
class Figures:
    """What a listing shows and filters on, read off the analysis once."""

    architecture: str
    notation: str | None
    legs: int
    dof: int | None
    dom: int | None
    motion: str | None
    overconstrained: bool | None

    @classmethod
    def of(cls, analysis: Mapping[str, Any]) -> Figures:
        overconstraint = analysis.get("overconstraint")
        return cls(
            architecture=analysis["architecture"],
            notation=analysis["notation"],
            legs=len(analysis["composition"]["legs"]),
            dof=analysis.get("dof"),
            dom=analysis.get("dom"),
            motion=analysis.get("motion"),
            overconstrained=None if overconstraint is None else overconstraint > 0,
        )


@dataclass(frozen=True)
class Entry:
    """A validated, keyed (and, once :func:`analysed`, analysed) design.

    ``forms`` maps each name of :data:`catalog.isomorphism.FORMS` to the design's
    :class:`~catalog.isomorphism.LevelForm` there; ``keys`` are the indexed ones.
    ``analysis``, ``classification`` and ``figures`` are None until analysed.
    ``source`` says where the document came from (``file#position``, ``api``).
    """

    name: str
    document: dict[str, Any]
    canonical: str
    content_hash: str
    forms: dict[str, LevelForm]
    has_geometry: bool
    search_text: str
    source: str | None
    analysis: dict[str, Any] | None = None
    classification: dict[str, Any] | None = None
    figures: Figures | None = None
    #: the design itself, kept while the entry is being prepared (never serialised)
    design_: Design | None = field(default=None, compare=False, repr=False)
    #: the JSON text of ``document``, ``analysis`` and ``classification`` as
    #: :func:`json.dumps` gives it, kept while the entry is being prepared
    texts_: Mapping[str, str] = field(default_factory=dict, compare=False, repr=False)

    @property
    def keys(self) -> dict[str, str]:
        """The indexed keys, as :func:`catalog.isomorphism.design_keys` gives them."""
        return {name: self.forms[name].key for name in INDEXED} | {"algorithm": KEY_ALGORITHM}

    def design(self) -> Design:
        """The design (rebuilt from the canonical JSON when not kept)."""
        if self.design_ is not None:
            return self.design_
        return load_design(json.loads(self.canonical), limits=STORED_LIMITS, source=self.source)


@dataclass(frozen=True)
class Failure:
    """Why an item was not prepared: the fields of an import report's error."""

    kind: str
    message: str
    problems: list[dict[str, Any]]

    @classmethod
    def of(cls, exc: ManipcatError) -> Failure:
        return cls(exc.kind, str(exc), [p.as_dict() for p in exc.problems])


def _json_default(value: Any) -> Any:
    if isinstance(value, datetime | date):
        return value.isoformat()
    raise TypeError(f"{type(value).__name__} is not representable in JSON")


def as_json(data: Any, what: str, source: str | None) -> Any:
    """``data`` after a round trip through JSON (dates become ISO 8601 text); a
    ``DesignError`` when it has no JSON form."""
    return _json_and_text(data, what, source)[0]


def _json_and_text(data: Any, what: str, source: str | None) -> tuple[Any, str]:
    """:func:`as_json`, and the JSON text it went through.

    The text is ``json.dumps`` of the value returned (what the store writes for
    it) when every mapping key in ``data`` is text: a round trip then loses no
    key, and dumps its numbers and strings back as they were. A document's keys
    are text once validated (:func:`catalog.model.check_document_value`), and so
    are those of the analysis and the classes.
    """
    try:
        text = json.dumps(data, default=_json_default, allow_nan=False)
        return json.loads(text), text
    except (TypeError, ValueError) as exc:
        problem = Problem("", f"the {what} is not representable in JSON: {exc}")
        raise DesignError([problem], source) from None


def keyed_entry(
    document: Mapping[str, Any],
    *,
    source: str | None,
    limits: Limits,
) -> Entry:
    """Validate and key a document (no analysis yet); raises the library's errors
    (the canonical labellings within :data:`~catalog.isomorphism.KEY_TIME_BUDGET`)."""
    design = load_design(document, limits=limits, source=source)
    forms = design_forms(design)
    value, text = _json_and_text(document, "document", source)
    return Entry(
        name=design.name,
        document=value,
        canonical=canonical_json(design),
        content_hash=content_hash(design),
        forms=forms,
        has_geometry=design.has_geometry,
        search_text="\n".join([design.name, *design.references]).lower(),
        source=source,
        design_=design,
        texts_={"document": text},
    )


def analysed(
    entry: Entry, options: MobilityOptions, analysis: Mapping[str, Any] | None = None
) -> Entry:
    """The entry with its analysis (the numeric core's, or ``analysis`` when given:
    one stored before), classes and figures."""
    found: Any = analyze(entry.design(), options) if analysis is None else analysis
    found, analysis_text = _json_and_text(found, "analysis", entry.source)
    classification, classes_text = _json_and_text(
        dict(classes_of(found)), "classification", entry.source
    )
    texts = {**entry.texts_, "analysis": analysis_text, "classification": classes_text}
    return replace(
        entry,
        analysis=found,
        classification=classification,
        figures=Figures.of(found),
        texts_=texts,
    )


def make_entry(
    document: Mapping[str, Any],
    *,
    source: str | None,
    options: MobilityOptions,
    limits: Limits,
) -> Entry:
    """Validate, key and analyse a document: every value of its catalogue row."""
    return analysed(keyed_entry(document, source=source, limits=limits), options)


RekeyTask = tuple[str, Mapping[str, Any], MobilityOptions, Limits, Mapping[str, Any] | None]


def rekeyed_row(task: RekeyTask) -> tuple[str, dict[str, Any] | None, ManipcatError | None]:
    """A stored design's row made again from its document: ``(id, document, options,
    limits, analysis)`` gives ``(id, row values, None)``, or ``(id, None, error)``
    when the library now rejects the document. With ``analysis`` (the stored one)
    the design is keyed again but not analysed again, unless that analysis cannot
    be read any more (then it is made again). A module-level function of plain
    data, so that an executor's workers run it."""
    ident, document, options, limits, analysis = task
    try:
        entry = keyed_entry(document, source=ident, limits=limits)
        if analysis is not None:
            try:
                return ident, row_values(analysed(entry, options, analysis)), None
            except (KeyError, TypeError, ValueError):  # an analysis of another shape
                pass
        return ident, row_values(analysed(entry, options)), None
    except ManipcatError as exc:
        return ident, None, exc


def where(source: str | None, position: Position) -> str:
    """The ``source`` of an imported item: ``source#position``, or the position."""
    return f"{source}#{position}" if source else str(position)


Prepared = list[tuple[Position, Entry | Failure]]
PreparedRows = list[tuple[Position, dict[str, Any] | Failure]]
Batch = Sequence[tuple[Position, Any]]


def _prepared(
    batch: Sequence[tuple[Position, Any]],
    source: str | None,
    options: MobilityOptions,
    limits: Limits,
    validate_only: bool,
) -> Iterator[tuple[Position, Entry | Failure]]:
    """Each item of a batch made an entry (the design and texts kept), or its failure."""
    for position, document in batch:
        at = where(source, position)
        try:
            if validate_only:
                load_design(document, limits=limits, source=at)
                continue
            entry = make_entry(document, source=at, options=options, limits=limits)
        except ManipcatError as exc:
            yield position, Failure.of(exc)
            continue
        yield position, entry


def prepare_batch(
    batch: Sequence[tuple[Position, Any]],
    source: str | None,
    options: MobilityOptions,
    limits: Limits,
    validate_only: bool = False,
) -> Prepared:
    """Each item of a batch made an entry (without the design, which a worker
    process would have to send back), or the :class:`Failure` that stopped it.
    ``validate_only``: validate the documents only (an all-or-nothing import that
    already failed); the valid items are then left out."""
    return [
        (
            position,
            result if isinstance(result, Failure) else replace(result, design_=None, texts_={}),
        )
        for position, result in _prepared(batch, source, options, limits, validate_only)
    ]


def prepare_rows(
    batch: Sequence[tuple[Position, Any]],
    source: str | None,
    options: MobilityOptions,
    limits: Limits,
    validate_only: bool = False,
) -> PreparedRows:
    """:func:`prepare_batch`, each entry made the values of its catalogue row with
    the JSON columns as their text (:func:`encoded_row_values`): what a worker
    process hands back to an import, cheap to send and ready to insert."""
    return [
        (position, result if isinstance(result, Failure) else encoded_row_values(result))
        for position, result in _prepared(batch, source, options, limits, validate_only)
    ]


class Preparer:
    """Prepares the batches of an import (:func:`prepare_rows`), in order.

    With one worker the batches are prepared in the calling thread. With more, in
    a pool of that many processes (started on the first batch, with ``spawn``:
    the server's threads are not copied), which prepares up to ``ahead`` batches
    beyond the one being written. The pool is the machine's CPU: an import that
    holds it keeps other imports waiting for their batches, not failing.
    """

    def __init__(self, workers: int | None = None, *, ahead: int | None = None) -> None:
        self.workers = pool_size(workers)
        self.ahead = ahead if ahead is not None else 2 * self.workers
        self._pool: ProcessPoolExecutor | None = None

    def _executor(self) -> ProcessPoolExecutor:
        if self._pool is None:
            self._pool = process_pool(self.workers)
        return self._pool

    def map(
        self,
        batches: Iterable[Batch],
        source: str | None,
        options: MobilityOptions,
        limits: Limits,
        *,
        validate_only: Callable[[], bool] | None = None,
    ) -> Iterator[tuple[Batch, PreparedRows]]:
        """Each batch with its prepared items (row values ready to insert, or
        failures), in the order of ``batches``.

        ``validate_only()``, asked as each batch is sent, says whether to validate
        it only. A single batch is prepared in the calling thread (no pool is
        started for a small import). When reading ``batches`` raises, the batches
        read before are handed out first, then the error is raised.
        """
        stop = validate_only or (lambda: False)
        iterator = iter(batches)
        first = next(iterator, None)
        if first is None:
            return
        if self.workers == 1:
            for batch in itertools.chain([first], iterator):
                yield batch, prepare_rows(batch, source, options, limits, stop())
            return
        try:
            second = next(iterator, None)
        except BaseException:
            yield first, prepare_rows(first, source, options, limits, stop())
            raise
        if second is None:
            yield first, prepare_rows(first, source, options, limits, stop())
            return
        pool = self._executor()
        queue: deque[tuple[Batch, Future[PreparedRows]]] = deque()

        def send(batch: Batch) -> None:
            future = pool.submit(prepare_rows, batch, source, options, limits, stop())
            queue.append((batch, future))

        try:
            send(first)
            send(second)
            try:
                for batch in iterator:
                    while len(queue) > self.ahead:
                        done, future = queue.popleft()
                        yield done, future.result()
                    send(batch)
            finally:  # the batches read before an unreadable item are still handed out
                while queue:
                    done, future = queue.popleft()
                    yield done, future.result()
        finally:
            for _, future in queue:
                future.cancel()

    def close(self) -> None:
        """Stop the pool (the next import starts another)."""
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None


def encoded_row_values(entry: Entry) -> dict[str, Any]:
    """:func:`row_values` with the JSON columns (``document``, ``analysis``,
    ``classification``, ``forms``) as their JSON text, ``json.dumps`` of each value
    (:meth:`catalog.store.repository.Repository.insert_rows` takes either); the
    texts of an entry just prepared are reused."""
    values = row_values(entry)
    texts = entry.texts_
    for column in ("document", "analysis", "classification", "forms"):
        text = texts.get(column)
        values[column] = text if text is not None else json.dumps(values[column])
    return values


def row_values(entry: Entry) -> dict[str, Any]:
    """The column values of an analysed entry's catalogue row
    (:data:`catalog.store.repository.ROW_COLUMNS`)."""
    if entry.analysis is None or entry.figures is None:
        raise ValueError(f"{entry.name}: an entry is stored once analysed")
    keys = entry.keys
    return {
        "name": entry.name,
        "document": entry.document,
        "canonical": entry.canonical,
        "content_hash": entry.content_hash,
        "composition_key": keys["composition"],
        "composition_unactuated_key": keys["composition_unactuated"],
        "topology_key": keys["topology"],
        "key_algorithm": keys["algorithm"],
        "analysis": entry.analysis,
        "classification": entry.classification,
        **asdict(entry.figures),
        "has_geometry": entry.has_geometry,
        "forms": {
            name: {"key": form.key, "order": list(form.order)} for name, form in entry.forms.items()
        },
        "search_text": entry.search_text,
        "source": (
            provenance(entry.document, entry.source)
            or synthesis_provenance(entry.document, entry.source)
            or entry.source
        ),
    }
