"""The one family of domain errors.

Every error that manipcat raises on purpose derives from :class:`ManipcatError`.
The service maps the family to HTTP in one handler; the CLI prints it and exits
with status 2. Each error carries a machine-readable list of problems, each
naming the field (a dotted path such as ``joints[2].axis.direction``) it is about.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True)
class Problem:
    """One thing wrong with an input: where (``field``) and what (``message``)."""

    field: str
    message: str

    def __str__(self) -> str:
        return f"{self.field}: {self.message}" if self.field else self.message

    def as_dict(self) -> dict[str, str]:
        return {"field": self.field, "message": self.message}


class ManipcatError(Exception):
    """Base of every domain error."""

    kind = "error"

    def __init__(self, message: str, problems: list[Problem] | None = None) -> None:
        self.problems: list[Problem] = list(problems or [])
        super().__init__(message)

    def __reduce__(self) -> tuple[Any, ...]:
        """Pickled as its class, message and attributes, whatever its ``__init__``
        takes: an error raised in a worker process reaches the parent as it was."""
        return (_restored, (type(self), self.args, self.__dict__))

    def as_dict(self) -> dict[str, object]:
        return {
            "kind": self.kind,
            "message": str(self),
            "problems": [p.as_dict() for p in self.problems],
        }


def _restored(
    cls: type[ManipcatError], args: tuple[Any, ...], state: dict[str, Any]
) -> ManipcatError:
    error = cls.__new__(cls)
    Exception.__init__(error, *args)
    error.__dict__.update(state)
    return error


class DesignError(ManipcatError):
    """A design document is invalid. ``problems`` names every failing field."""

    kind = "invalid-design"

    def __init__(self, problems: list[Problem], source: str | None = None) -> None:
        where = f"{source}: " if source else ""
        if len(problems) == 1:
            message = f"{where}invalid design: {problems[0]}"
        else:
            listed = "; ".join(str(p) for p in problems)
            message = f"{where}invalid design ({len(problems)} problems): {listed}"
        super().__init__(message, problems)
        self.source = source


class LimitExceededError(ManipcatError):
    """An input is larger than a configured limit (joints per design, ...)."""

    kind = "limit-exceeded"


class CodeError(ManipcatError):
    """A serial topology code is malformed or cannot be realised by a geometry."""

    kind = "invalid-code"


class InputFormatError(ManipcatError):
    """A file could not be read as the format it claims to be."""

    kind = "invalid-input"


class TimeBudgetExceededError(ManipcatError):
    """A computation (mobility analysis, search) ran past its configured time budget."""

    kind = "time-budget-exceeded"


def deadline_after(time_budget: float | None) -> float | None:
    """The ``time.perf_counter()`` value ``time_budget`` seconds from now (None: no limit)."""
    return None if time_budget is None else time.perf_counter() + time_budget


def check_deadline(deadline: float | None, what: str, step: str = "") -> None:
    """Raise :class:`TimeBudgetExceededError` once ``deadline`` (a
    ``time.perf_counter()`` value) has passed, naming what ran past it (and where)."""
    if deadline is not None and time.perf_counter() > deadline:
        where = f" ({step})" if step else ""
        raise TimeBudgetExceededError(f"{what} ran past its time budget{where}")


class BusyError(ManipcatError):
    """The catalogue cannot take the work now: the database's write lock stayed
    taken past the busy timeout, or the job queue is full. Trying again later
    may succeed; ``retry_after`` is a suggested wait in seconds."""

    kind = "busy"

    def __init__(
        self, message: str, problems: list[Problem] | None = None, *, retry_after: float = 1.0
    ) -> None:
        super().__init__(message, problems)
        self.retry_after = retry_after


class NotMigratedError(ManipcatError):
    """The catalogue database is missing, empty, or not at the newest migration."""

    kind = "not-migrated"


class ReadOnlyError(ManipcatError):
    """A write was asked of a catalogue opened read-only."""

    kind = "read-only"
