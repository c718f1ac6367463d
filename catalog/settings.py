"""The catalogue's settings, from ``MANIPCAT_*`` environment variables (or a .env).

One class serves the CLI and the service, so that both analyse with the same
options and open the same database. Nothing is read at import time: call
:func:`load_settings`.

| variable | meaning | default |
| --- | --- | --- |
| ``MANIPCAT_DATABASE_URL`` | SQLAlchemy URL of the catalogue | ``sqlite:///manipcat.db`` |
| ``MANIPCAT_API_KEY`` | when set, writes need ``X-API-Key`` equal to it | none |
| ``MANIPCAT_READ_ONLY`` | refuse every write | false |
| ``MANIPCAT_MAX_BODY_BYTES`` | largest request body | 10 MiB |
| ``MANIPCAT_MAX_IMPORT_BYTES`` | largest bulk-import body | 200 MiB |
| ``MANIPCAT_MAX_JOINTS`` / ``MANIPCAT_MAX_LINKS`` | per design | 256 / 256 |
| ``MANIPCAT_MAX_DOCUMENT_BYTES`` | one document as compact JSON, aliases expanded | 1 MiB |
| ``MANIPCAT_MAX_DEPTH`` | nesting of mappings and lists in a document | 64 |
| ``MANIPCAT_MAX_ALIASES`` | YAML alias uses in one document | 100 |
| ``MANIPCAT_MAX_MAGNITUDE`` | largest absolute coordinate or other number of the geometry | 1e9 |
| ``MANIPCAT_BUSY_TIMEOUT`` | seconds a write waits for the database's write lock | 30 |
| ``MANIPCAT_SEARCH_TIME_BUDGET`` | seconds for an isomorphism search or comparison | 5 |
| ``MANIPCAT_ANALYSIS_TIME_BUDGET`` | seconds for one design's mobility analysis | 10 |
| ``MANIPCAT_FINITE_CHECK`` | run the finite-mobility check when storing designs | true |
| ``MANIPCAT_SEED_ON_START`` | fill a new, empty database from seeds/ on start | true |
| ``MANIPCAT_WORKERS`` | threads that parse, validate and analyse request bodies | 4 |
| ``MANIPCAT_JOB_WORKERS`` / ``MANIPCAT_JOB_QUEUE`` | import jobs run at once / waiting | 2 / 16 |
| ``MANIPCAT_REPORT_MAX_DESIGNS`` | designs in one classification report | 20 000 |
| ``MANIPCAT_IMPORT_WORKERS`` | processes preparing a bulk import's batches (1: none) | 1 a core |
| ``MANIPCAT_IMPORT_BATCH`` | items a batch of a bulk import or rekey | 100 |
| ``MANIPCAT_SYNTHESIS_WORKERS`` | processes evaluating a synthesis's designs (1: none) | 1 a core |
| ``MANIPCAT_DASK_SCHEDULER`` | Dask scheduler of synthesis runs and rekeys | none (local) |
| ``MANIPCAT_SYNTHESIS_MAX_BUDGET`` | longest time budget of one synthesis job, seconds | 3 600 |
| ``MANIPCAT_SYNTHESIS_MAX_EVALUATIONS`` | most evaluations of one synthesis job | 1 000 000 |
"""

from __future__ import annotations

from pydantic import Field
from pydantic_settings import BaseSettings, SettingsConfigDict

from catalog.kinematics.motion import MobilityOptions
from catalog.limits import Limits


class Settings(BaseSettings):
    """Settings of a catalogue (CLI and service)."""

    model_config = SettingsConfigDict(env_prefix="MANIPCAT_", env_file=".env", extra="ignore")

    database_url: str = "sqlite:///manipcat.db"
    api_key: str | None = None
    read_only: bool = False
    max_body_bytes: int = Field(default=10 * 1024 * 1024, ge=1024)
    max_import_bytes: int = Field(default=200 * 1024 * 1024, ge=1024)
    max_joints: int = Field(default=256, ge=1, le=10_000)
    max_links: int = Field(default=256, ge=2, le=10_000)
    max_document_bytes: int = Field(default=1024 * 1024, ge=1024)
    max_depth: int = Field(default=64, ge=8, le=200)
    max_aliases: int = Field(default=100, ge=0)
    max_magnitude: float = Field(default=1e9, gt=0, le=1e15)
    busy_timeout: float = Field(default=30.0, gt=0)
    search_time_budget: float = Field(default=5.0, gt=0)
    analysis_time_budget: float = Field(default=10.0, gt=0)
    finite_check: bool = True
    seed_on_start: bool = True
    workers: int = Field(default=4, ge=1, le=64)
    job_workers: int = Field(default=2, ge=1, le=64)
    job_queue: int = Field(default=16, ge=0, le=10_000)
    report_max_designs: int = Field(default=20_000, ge=1)
    import_workers: int | None = Field(default=None, ge=1, le=64)
    import_batch: int = Field(default=100, ge=1, le=10_000)
    synthesis_workers: int | None = Field(default=None, ge=1, le=64)
    dask_scheduler: str | None = Field(default=None, min_length=1, max_length=500)
    synthesis_max_budget: float = Field(default=3600.0, gt=0)
    synthesis_max_evaluations: int = Field(default=1_000_000, ge=1)

    @property
    def limits(self) -> Limits:
        return Limits(
            max_joints=self.max_joints,
            max_links=self.max_links,
            max_document_bytes=self.max_document_bytes,
            max_depth=self.max_depth,
            max_aliases=self.max_aliases,
            max_magnitude=self.max_magnitude,
        )

    @property
    def mobility_options(self) -> MobilityOptions:
        return MobilityOptions(finite=self.finite_check, time_budget=self.analysis_time_budget)


def load_settings(**overrides: object) -> Settings:
    """Settings from the environment, with explicit values taking precedence."""
    return Settings(**{k: v for k, v in overrides.items() if v is not None})  # type: ignore[arg-type]
