"""The web page in a browser, for the tests that drive it: Debian's Chromium, driven by
Playwright, against the app served by uvicorn on a seeded SQLite catalogue.

CI installs the browser with ``apt-get install chromium``; without it these tests fail
(they are not skipped), so that a missing browser is never mistaken for a passing page.

A test module imports the fixtures ``browser`` and ``api`` by name and defines its own
module-scoped ``base_url`` fixture with :func:`serve_catalogue`; ``api`` talks to it.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import httpx
import pytest
from playwright.sync_api import Browser, Page, expect, sync_playwright
from servers import serving

from catalog.settings import Settings

CHROMIUM = Path("/usr/bin/chromium")
CHROMIUM_ARGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]
TIMEOUT_MS = 15_000


@contextmanager
def serve_catalogue(
    tmp_path_factory: pytest.TempPathFactory, name: str = "web", **settings: Any
) -> Iterator[str]:
    """The app on a fresh SQLite catalogue in a temporary folder ``name``; yield its URL.

    The catalogue is seeded on start (unless ``seed_on_start=False``); ``settings`` are
    added to the database URL and ``finite_check=False``.
    """
    database = tmp_path_factory.mktemp(name) / "catalog.db"
    configured = Settings(database_url=f"sqlite:///{database}", finite_check=False, **settings)
    with serving(configured) as url:
        yield url


@pytest.fixture(scope="module")
def api(base_url: str) -> Iterator[httpx.Client]:
    """A client of the test module's ``base_url``."""
    with httpx.Client(base_url=base_url, timeout=60) as client:
        yield client


@pytest.fixture(scope="module")
def browser() -> Iterator[Browser]:
    if not CHROMIUM.is_file():
        pytest.fail(
            f"{CHROMIUM} is missing: the browser tests need Debian's Chromium "
            "(apt-get install chromium)",
            pytrace=False,
        )
    expect.set_options(timeout=TIMEOUT_MS)
    with sync_playwright() as playwright:
        chromium = playwright.chromium.launch(executable_path=str(CHROMIUM), args=CHROMIUM_ARGS)
        yield chromium
        chromium.close()


@contextmanager
def opened(browser: Browser, url: str, width: int = 1280, height: int = 1000) -> Iterator[Page]:
    """The page at ``url`` in a fresh browser context; no script error may occur."""
    context = browser.new_context(viewport={"width": width, "height": height})
    page = context.new_page()
    page.set_default_timeout(TIMEOUT_MS)
    errors: list[Exception] = []
    page.on("pageerror", errors.append)
    page.goto(url)
    try:
        yield page
    finally:
        context.close()
    assert not errors, errors
