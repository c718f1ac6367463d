"""The catalogue's storage: SQLAlchemy models, Alembic migrations and the repository.

All SQL of the project lives in this package, and nothing else: what the rows
mean is :mod:`catalog.catalogue`'s. ``database`` makes engines and
migrates; ``models`` holds the tables; ``repository`` reads and writes them;
``jobs`` runs import jobs on a bounded pool of threads.
"""

from catalog.errors import BusyError, NotMigratedError, ReadOnlyError
from catalog.store.database import (
    check,
    current_revision,
    default_url,
    downgrade,
    head_revision,
    make_engine,
    require_migrated,
    seeds_dir,
    upgrade,
)
from catalog.store.errors import ConflictError, InvalidQueryError, NotFoundError
from catalog.store.jobs import JobRunner
from catalog.store.repository import (
    Candidate,
    DesignRecord,
    DesignSummary,
    JobRecord,
    Repository,
)

__all__ = [
    "BusyError",
    "Candidate",
    "ConflictError",
    "DesignRecord",
    "DesignSummary",
    "InvalidQueryError",
    "JobRecord",
    "JobRunner",
    "NotFoundError",
    "NotMigratedError",
    "ReadOnlyError",
    "Repository",
    "check",
    "current_revision",
    "default_url",
    "downgrade",
    "head_revision",
    "make_engine",
    "require_migrated",
    "seeds_dir",
    "upgrade",
]
