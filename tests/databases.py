"""Temporary databases for the tests: SQLite files and PostgreSQL databases.

PostgreSQL is the server at ``MANIPCAT_TEST_POSTGRES_URL`` (default
``postgresql+psycopg://postgres@127.0.0.1:5432/postgres``); each test session
creates its databases through it and drops them at the end. When the server
cannot be reached the PostgreSQL half is skipped, unless
``MANIPCAT_TEST_REQUIRE_POSTGRES`` is set (as CI does), which makes it a failure.
"""

from __future__ import annotations

import itertools
import os
import secrets
from collections.abc import Callable, Iterator

import pytest
from sqlalchemy import Engine, create_engine, text
from sqlalchemy.exc import OperationalError

from catalog.store.database import normalise_url

POSTGRES_URL = os.environ.get(
    "MANIPCAT_TEST_POSTGRES_URL", "postgresql+psycopg://postgres@127.0.0.1:5432/postgres"
)
BACKENDS = ["sqlite", "postgresql"]


@pytest.fixture(scope="session")
def postgres_admin() -> Iterator[Engine]:
    engine = create_engine(normalise_url(POSTGRES_URL), isolation_level="AUTOCOMMIT")
    try:
        with engine.connect():
            pass
    except OperationalError as exc:
        engine.dispose()
        message = f"PostgreSQL is not reachable at {POSTGRES_URL}: {exc}"
        if os.environ.get("MANIPCAT_TEST_REQUIRE_POSTGRES"):
            pytest.fail(message)
        pytest.skip(message)
    yield engine
    engine.dispose()


DatabaseFactory = Callable[[], str]


@pytest.fixture(scope="session", params=BACKENDS)
def new_database(
    request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory
) -> Iterator[DatabaseFactory]:
    """Makes empty databases of one backend; they are dropped at the end of the session."""
    backend: str = request.param
    made: list[str] = []

    if backend == "sqlite":
        folder = tmp_path_factory.mktemp("sqlite")
        numbers = itertools.count()

        def make() -> str:
            return f"sqlite:///{folder / f'catalog_{next(numbers)}.db'}"

        yield make
        return

    admin: Engine = request.getfixturevalue("postgres_admin")

    def make_pg() -> str:
        name = f"manipcat_test_{secrets.token_hex(6)}"
        with admin.connect() as connection:
            connection.execute(text(f'CREATE DATABASE "{name}"'))
        made.append(name)
        return normalise_url(POSTGRES_URL).set(database=name).render_as_string(False)

    yield make_pg
    with admin.connect() as connection:
        for name in made:
            connection.execute(text(f'DROP DATABASE IF EXISTS "{name}" WITH (FORCE)'))


@pytest.fixture(scope="module")
def postgres_database(postgres_admin: Engine) -> Iterator[str]:
    """One empty PostgreSQL database for a test module, dropped after it."""
    name = f"manipcat_test_{secrets.token_hex(6)}"
    with postgres_admin.connect() as connection:
        connection.execute(text(f'CREATE DATABASE "{name}"'))
    yield normalise_url(POSTGRES_URL).set(database=name).render_as_string(False)
    with postgres_admin.connect() as connection:
        connection.execute(text(f'DROP DATABASE IF EXISTS "{name}" WITH (FORCE)'))


@pytest.fixture(scope="module")
def engine(new_database: DatabaseFactory) -> Iterator[Engine]:
    """An engine on a new database of each backend, migrated to the head revision."""
    from catalog.store import make_engine, upgrade

    url = new_database()
    upgrade(url)
    made = make_engine(url)
    yield made
    made.dispose()
