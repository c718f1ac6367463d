"""Configured limits.

The library reads no environment itself: callers (CLI, service) build a
:class:`Limits` from their settings and pass it down. The defaults here are the
documented defaults (docs/DOCUMENTS.md, "Limits").
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Limits:
    """Size limits applied to every design document.

    ``max_joints`` counts joints as written (a U joint is one joint).
    ``max_links`` counts links including the base.

    ``max_document_bytes`` bounds one document's data as compact JSON (UTF-8),
    after YAML aliases are expanded; the readers hold the text of one document
    as written to :attr:`max_document_text` characters.
    ``max_depth`` bounds the nesting of mappings and lists in a document (a
    document ``{}`` has depth 1).
    ``max_aliases`` bounds the YAML alias uses (``*name``, ``<<: *name``) in
    one document.
    ``max_magnitude`` bounds every coordinate and every other number of the
    geometry (vector components, pitch, constant quantities): ``|x| <=
    max_magnitude`` in the document's units (metres, m/rad, rad).
    """

    max_joints: int = 256
    max_links: int = 256
    max_document_bytes: int = 1024 * 1024
    max_depth: int = 64
    max_aliases: int = 100
    max_magnitude: float = 1e9

    def __post_init__(self) -> None:
        if not 1 <= self.max_depth <= MAX_DEPTH_CEILING:
            raise ValueError(
                f"max_depth must be between 1 and {MAX_DEPTH_CEILING}, got {self.max_depth}"
            )
        if self.max_document_bytes < 1 or self.max_aliases < 0:
            raise ValueError("max_document_bytes must be positive and max_aliases not negative")
        if not 0 < self.max_magnitude < float("inf"):
            raise ValueError(f"max_magnitude must be positive and finite, got {self.max_magnitude}")

    @property
    def max_document_text(self) -> int:
        """Characters of one document's text as written (a body, a JSON array element,
        a JSON Lines record, a YAML document): ``TEXT_SLACK`` times
        ``max_document_bytes``, room for indentation, white space and comments."""
        return TEXT_SLACK * self.max_document_bytes


#: how much longer than its data as compact JSON a document's text may be
TEXT_SLACK = 4

#: the deepest ``Limits.max_depth``: deeper documents are past what the YAML reader
#: (recursive) and pydantic's serialiser (255 levels) can take
MAX_DEPTH_CEILING = 200


DEFAULT_LIMITS = Limits()


#: the limits of a design read back from a catalogue: it was checked against the
#: catalogue's limits when it was stored, so reading it again checks nothing more
STORED_LIMITS = Limits(
    max_joints=10**9, max_links=10**9, max_document_bytes=1 << 40, max_magnitude=1e300
)
