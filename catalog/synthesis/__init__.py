"""Synthesis: searching for designs that meet a requirement.

- :mod:`catalog.synthesis.requirement`: the requirement document
  (``manipcat-requirement/1``), its reader and checks, and how far a design is from
  it (:func:`describes` before the analysis, :func:`differences`, :func:`distance`
  and :func:`meets` on the analysis).
- :mod:`catalog.synthesis.genome`: the genome of a symmetric parallel design and
  its decoding into a design document.
- :mod:`catalog.synthesis.search`: a genome evaluated against a requirement; the
  random search (imported from its module: it needs the numeric core).
"""

from catalog.synthesis.requirement import (
    FORMAT,
    GROUPED_AXES,
    JOINT_TYPES,
    QUALIFIER_MOTIONS,
    QUALIFIERS,
    Difference,
    Requirement,
    RequirementError,
    SizeBounds,
    describes,
    design_size,
    differences,
    distance,
    load_requirement,
    meets,
    read_requirement,
)

__all__ = [
    "FORMAT",
    "GROUPED_AXES",
    "JOINT_TYPES",
    "QUALIFIERS",
    "QUALIFIER_MOTIONS",
    "Difference",
    "Requirement",
    "RequirementError",
    "SizeBounds",
    "describes",
    "design_size",
    "differences",
    "distance",
    "load_requirement",
    "meets",
    "read_requirement",
]
