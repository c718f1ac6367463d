"""The service's request and response schemas, as the OpenAPI document declares them.

Responses are pydantic models, so the spec says what each route returns and
FastAPI checks it. Analysis results keep the open form of
:func:`catalog.analysis.analyze` (named keys plus whatever a design adds, such as
``serial_code`` or ``characteristic``). Request bodies are read by the routes
themselves (JSON or YAML, within the configured limits), so their schemas are
declared here and attached with ``openapi_extra``: the design document's schema
is the validation schema of :class:`catalog.model.Document`.
"""

from __future__ import annotations

import dataclasses
import typing
from collections.abc import Mapping
from datetime import datetime
from typing import Any, Literal, TypeVar

from pydantic import BaseModel, ConfigDict, Field, ValidationError, create_model

from catalog import catalogue, store
from catalog.catalogue.synthesis import MAX_SEED
from catalog.errors import InputFormatError
from catalog.model import Document, problems_from_pydantic
from catalog.synthesis.requirement import Requirement
from catalog.synthesis.runs import Method

Query = TypeVar("Query", bound=BaseModel)

# --- problems ---------------------------------------------------------------------


class FieldProblem(BaseModel):
    """One failing field: its dotted path (empty for the request as a whole)."""

    field: str
    message: str


class ProblemDetails(BaseModel):
    """An ``application/problem+json`` error (RFC 9457)."""

    type: str = Field(description="``/problems/<kind>``")
    title: str
    status: int
    detail: str
    errors: list[FieldProblem] = []
    request_id: str | None = Field(None, description="the request's id, as in the logs")
    report: dict[str, Any] | None = Field(
        None, description="what a failed import committed before it stopped"
    )


PROBLEM = "application/problem+json"


def problem_responses(*statuses: int) -> dict[int | str, dict[str, Any]]:
    """OpenAPI ``responses`` entries for the error replies ``statuses``."""
    described = {
        400: "the request is malformed (a parameter or the body names the field)",
        401: "a valid X-API-Key is required",
        403: "the catalogue is read-only",
        404: "no such design or job",
        405: "method not allowed (see Allow)",
        409: "conflict",
        413: "the body or a design is larger than a configured limit",
        415: "the body's media type is not accepted",
        422: "the document is invalid (every failing field named)",
        500: "an unexpected error (logged with the request id)",
        503: "over the time budget, or the job queue is full",
    }
    return {
        status: {
            "description": described[status],
            "content": {PROBLEM: {"schema": {"$ref": "#/components/schemas/ProblemDetails"}}},
        }
        for status in statuses
    }


# --- request bodies -------------------------------------------------------------------


def document_schema() -> dict[str, Any]:
    """The JSON schema of a design document, with ``$defs`` for its parts."""
    return Document.model_json_schema(
        mode="validation", ref_template="#/components/schemas/{model}"
    )


def document_body(description: str) -> dict[str, Any]:
    """``requestBody`` for a route that takes one design document (JSON or YAML)."""
    return {
        "requestBody": {
            "required": True,
            "description": description,
            "content": {
                "application/json": {"schema": {"$ref": "#/components/schemas/DesignDocument"}},
                "application/yaml": {"schema": {"type": "string"}},
            },
        }
    }


def json_body(schema_ref: str, description: str) -> dict[str, Any]:
    return {
        "requestBody": {
            "required": True,
            "description": description,
            "content": {"application/json": {"schema": {"$ref": schema_ref}}},
        }
    }


IMPORT_BODY: dict[str, Any] = {
    "requestBody": {
        "required": True,
        "description": "designs as a JSON array, JSON Lines or multi-document YAML",
        "content": {
            "application/json": {
                "schema": {
                    "type": "array",
                    "items": {"$ref": "#/components/schemas/DesignDocument"},
                }
            },
            "application/x-ndjson": {"schema": {"type": "string"}},
            "application/yaml": {"schema": {"type": "string"}},
        },
    }
}


class IsomorphismQuery(BaseModel):
    """A query: a document or a stored design's id, and the level."""

    model_config = ConfigDict(extra="forbid")

    design: dict[str, Any] | None = Field(None, description="a design document")
    design_id: str | None = Field(None, description="a stored design's id")
    level: Literal["composition", "topology"] = "topology"
    ignore_actuation: bool = False


def parse_query(model: type[Query], data: Mapping[str, Any]) -> Query:
    """A query body as ``model``; refused naming each failing member."""
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        problems = problems_from_pydantic(exc)
        listed = "; ".join(str(p) for p in problems)
        raise InputFormatError(f"invalid query: {listed}", problems) from None


class SynthesisRequest(BaseModel):
    """A synthesis run asked of the service: a requirement, the search, when it stops
    (``evaluations`` done or ``budget`` passed: one of them or both), and whether the
    designs found are stored."""

    model_config = ConfigDict(extra="forbid")

    requirement: Requirement = Field(
        description="a requirement document (manipcat-requirement/1, docs/SYNTHESIS.md)"
    )
    method: Method = "genetic"
    seed: int = Field(0, ge=0, le=MAX_SEED, description="the seed of the search's random draws")
    evaluations: int | None = Field(
        None, ge=1, description="how many designs to evaluate (MANIPCAT_SYNTHESIS_MAX_EVALUATIONS)"
    )
    budget: float | str | None = Field(
        None,
        description="how long to search: seconds, or with a unit (90s, 10m, 1h); "
        "at most MANIPCAT_SYNTHESIS_MAX_BUDGET",
    )
    store: bool = Field(True, description="store the designs found in the catalogue")


class CompareQuery(BaseModel):
    """Two designs, each a document or a stored design's id."""

    model_config = ConfigDict(extra="forbid")

    a: dict[str, Any] | str
    b: dict[str, Any] | str


# --- responses --------------------------------------------------------------------------

#: the columns of a stored design that its response groups under ``keys`` or leaves out
KEY_COLUMNS = (
    "canonical",
    "composition_key",
    "composition_unactuated_key",
    "topology_key",
    "key_algorithm",
    "forms",
)


def record_schema(
    name: str,
    record: type[Any],
    *,
    doc: str,
    exclude: tuple[str, ...] = (),
    **fields: Any,
) -> type[BaseModel]:
    """The response schema of a record the catalogue hands out (a dataclass with an
    ``as_dict``): its fields, but ``exclude``, with their types, timestamps as ISO
    8601 text, and ``fields`` (name -> type) added or replaced. The record is the
    one spelling of what a response holds."""
    hints = typing.get_type_hints(record)
    definitions: dict[str, Any] = {}
    for item in dataclasses.fields(record):
        if item.name in exclude or item.name in fields:
            continue
        kind = hints[item.name]
        if kind is datetime:
            kind = str
        elif kind == datetime | None:
            kind = str | None
        definitions[item.name] = (kind, ...)
    definitions.update({key: (kind, ...) for key, kind in fields.items()})
    model: type[BaseModel] = create_model(name, __doc__=doc, **definitions)
    return model


DesignSummary = record_schema(
    "DesignSummary", store.DesignSummary, doc="A design in a list (the summary columns)."
)


class DesignPage(BaseModel):
    items: list[DesignSummary]  # type: ignore[valid-type]
    next_cursor: str | None = Field(description="give it as ``cursor`` for the next page")


class Analysis(BaseModel):
    """What ``manipcat analyze`` says of a design (null mobility without geometry)."""

    model_config = ConfigDict(extra="allow")

    name: str
    content_hash: str
    notation: str | None
    architecture: str
    composition: dict[str, Any]
    geometry: bool
    relations: list[dict[str, Any]]
    sets: list[dict[str, Any]]
    metric: list[dict[str, Any]]
    constraints_source: str
    motion_space: str
    grubler: int
    grubler_reduced: dict[str, Any] | None
    dof: int | None
    dof_instantaneous: int | None
    singular: bool | None
    ee_singular: bool | None = None
    dom: int | None
    dom_instantaneous: int | None = None
    motion: str | None
    motion_qualifier: dict[str, Any] | None
    overconstraint: int | None
    idle: int | None
    locked: list[str] | None
    actuation: dict[str, Any] | None


class DesignKeys(BaseModel):
    composition: str
    composition_unactuated: str
    topology: str
    algorithm: str


StoredDesign = record_schema(
    "StoredDesign",
    store.DesignRecord,
    doc="A stored design: the document as given, its keys, analysis and classes.",
    exclude=KEY_COLUMNS,
    keys=DesignKeys,
    analysis=Analysis,
)


class CreatedDesign(StoredDesign):  # type: ignore[misc,valid-type]
    created: bool = Field(description="false when deduplication found it stored")
    duplicate_of: str | None


ImportReport = record_schema(
    "ImportReport", catalogue.ImportReport, doc="The outcome of a bulk import."
)


class JobAccepted(BaseModel):
    job: str
    url: str


Job = record_schema(
    "Job",
    store.JobRecord,
    doc="A bulk-import job: its status, counts and report.",
    exclude=("owner", "heartbeat_at"),
)


SynthesisJob = record_schema(
    "SynthesisJob",
    store.JobRecord,
    doc="A synthesis job: its status, the run's figures so far and its report (the "
    "spec and figures while it runs; the run's record, each class found, when done).",
    exclude=("owner", "heartbeat_at"),
    url=str,
    evaluated=int,
    classes=int,
    valid=int,
    best_distance=float | None,
    seconds=float,
)


class NamedDesign(BaseModel):
    id: str | None
    name: str


class IsomorphismResult(BaseModel):
    id: str
    name: str
    mapping: dict[str, Any]


class IsomorphismAnswer(BaseModel):
    level: str
    ignore_actuation: bool
    results: list[IsomorphismResult]


class Comparison(BaseModel):
    """Levels that are equal, the mapping, the differences and the similarity."""

    model_config = ConfigDict(extra="allow")

    composition: bool
    topology: bool
    geometry: bool | None
    mapping: dict[str, Any] | None
    differences: list[Any]
    similarity: float
    a: NamedDesign
    b: NamedDesign


class ClassTree(BaseModel):
    total: int
    classes: dict[str, dict[str, Any]]


class TopologyMember(BaseModel):
    id: str
    name: str
    notation: str | None


class TopologyClass(BaseModel):
    key: str
    count: int
    designs: list[TopologyMember]


class TopologyClasses(BaseModel):
    total: int
    classes: list[TopologyClass]


class Health(BaseModel):
    status: Literal["ok"]
    version: str
    database: str
    revision: str | None
    designs: int
    read_only: bool
    api_key_required: bool


# --- the 3-D scene of a design (catalog.scene) ------------------------------------

Vector = list[float]


class SceneAxis(BaseModel):
    id: str
    kind: Literal["R", "P", "H"]
    direction: Vector = Field(description="unit vector")
    point: Vector = Field(description="a point of the axis, m (where a P is drawn)")
    located: bool = Field(description="false for a prismatic axis (a direction only)")
    actuated: bool


class SceneJoint(BaseModel):
    id: str
    leg: int | None
    type: str
    actuated: bool
    links: list[str]
    point: Vector
    centre: Vector | None
    axes: list[SceneAxis]


class SceneLeg(BaseModel):
    label: str
    joints: list[str]


class SceneLink(BaseModel):
    id: str
    leg: int | None
    role: Literal["base", "ee", "link"]
    points: list[Vector]
    closed: bool


class SceneRelation(BaseModel):
    model_config = ConfigDict(extra="allow")

    kind: Literal["pair", "set", "metric"]
    relation: str
    elements: list[str]
    axes: list[str]
    joints: list[str]
    declared: bool


class SceneFrame(BaseModel):
    s: float
    q: Vector
    axes: list[Vector] = Field(description="per axis [px, py, pz, dx, dy, dz]")
    points: list[Vector]
    links: list[list[Vector]]


class SceneMode(BaseModel):
    label: str
    actuated: bool
    rates: Vector
    ee_twist: dict[str, Vector] | None
    finite: bool
    start: int
    frames: list[SceneFrame]


class SceneMotion(BaseModel):
    kind: Literal["sampled"]
    dof_instantaneous: int
    steps: int
    step: float
    modes: list[SceneMode]


class Scene(BaseModel):
    """A design's joints, axes, links, relations and sampled motion at its initial
    configuration, in metres (``catalog.scene.design_scene``)."""

    name: str
    units: Literal["m"]
    base: str
    end_effector: str | None
    ee_point: Vector
    scale: float
    axis_half_length: float
    bounds: dict[str, Vector]
    joints: list[SceneJoint]
    axes: list[str]
    legs: list[SceneLeg]
    links: list[SceneLink]
    relations: list[SceneRelation]
    motion: SceneMotion
