"""The catalogue's work, between the store (SQL) and the front ends (CLI, service).

- :mod:`~catalog.catalogue.entry`: a document made an :class:`Entry` once
  (canonical JSON and hash, canonical forms and keys, analysis, classes,
  figures), and the pool of processes that prepares the batches of an import;
- :mod:`~catalog.catalogue.search`: the isomorphism search over the store's
  index (the library's one search, :func:`catalog.isomorphism.matches`);
- :mod:`~catalog.catalogue.imports`: bulk imports and their report;
- :mod:`~catalog.catalogue.catalogue`: :class:`Catalogue`, the operations the
  front ends call (add, import, rekey, seed, find).

Nothing here writes SQL or knows of HTTP: the store (:mod:`catalog.store`) does
the one, the service (:mod:`service`) the other.
"""

from catalog.catalogue.catalogue import Added, Catalogue
from catalog.catalogue.entry import Entry, Failure, Figures, Preparer, make_entry
from catalog.catalogue.imports import (
    IMPORT_MODES,
    ImportInterruptedError,
    ImportMode,
    ImportReport,
)
from catalog.catalogue.search import find_isomorphic
from catalog.store.repository import DEDUP_MODES, Dedup, DesignFilters

__all__ = [
    "DEDUP_MODES",
    "IMPORT_MODES",
    "Added",
    "Catalogue",
    "Dedup",
    "DesignFilters",
    "Entry",
    "Failure",
    "Figures",
    "ImportInterruptedError",
    "ImportMode",
    "ImportReport",
    "Preparer",
    "find_isomorphic",
    "make_entry",
]
