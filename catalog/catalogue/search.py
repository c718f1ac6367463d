"""The catalogue's isomorphism search: the library's one search over the store's index.

The query's key selects the candidates through the index (the one way the
catalogue answers "is this design already here?", for the CLI and the API);
the keys are exact, and the mapping of each candidate pairs the canonical
orders kept in its row (:func:`catalog.isomorphism.matches`), so no stored
design is parsed or annotated. A row stored before the forms were kept has
them derived from its design (``manipcat db rekey`` stores them).
"""

from __future__ import annotations

from collections.abc import Iterator

from catalog.errors import Problem, deadline_after
from catalog.isomorphism import (
    LEVELS,
    Level,
    LevelForm,
    Mapping_,
    design_forms,
    matches,
    search_query,
)
from catalog.model import Design
from catalog.store.errors import InvalidQueryError
from catalog.store.repository import Candidate, Repository


def _form(candidate: Candidate, name: str) -> LevelForm:
    forms = candidate.forms
    if forms is not None and name in forms:
        form = forms[name]
        return LevelForm(form["key"], tuple(form["order"]))
    return design_forms(candidate.design(), [name])[name]


def find_isomorphic(
    store: Repository,
    design: Design,
    level: str = "topology",
    *,
    actuation: bool = True,
    time_budget: float = 5.0,
) -> list[tuple[Candidate, Mapping_]]:
    """Stored designs isomorphic to ``design`` at ``level``, oldest first, with the
    mappings (query -> stored).

    ``time_budget`` (seconds) bounds the query's canonical labelling and the
    search. A catalogue holding keys of another algorithm is refused
    (:meth:`Repository.require_current_keys`).
    """
    if level not in LEVELS:
        raise InvalidQueryError(
            f"unknown level {level!r}", [Problem("level", f"expected one of {', '.join(LEVELS)}")]
        )
    lvl: Level = "topology" if level == "topology" else "composition"
    store.require_current_keys()
    deadline = deadline_after(time_budget)
    query = search_query(design, lvl, actuation=actuation, deadline=deadline)

    def candidates() -> Iterator[tuple[Candidate, LevelForm]]:
        for candidate in store.candidates(query.bucket, query.bucket_key):
            yield candidate, _form(candidate, query.name)

    return matches(query, candidates(), deadline=deadline)
