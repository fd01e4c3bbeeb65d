"""Fixtures shared by every test package."""

import os
import random

import numpy as np
import pytest

# Offscreen rendering on Mesa's software rasteriser; set before anything imports OpenGL.
os.environ.setdefault("PYOPENGL_PLATFORM", "egl")


CHROMIUM_PATH = "/usr/bin/chromium"
CHROMIUM_ARGS = [
    "--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
    "--disable-component-update", "--no-first-run", "--autoplay-policy=no-user-gesture-required",
]  # fmt: skip


@pytest.fixture(scope="session")
def browser():
    """Debian's Chromium through Playwright's sync API, one per test process: the sync API runs
    an event loop in its thread and cannot be started twice there, so every test that drives a
    browser (the survey's and the renderer's) shares this one."""
    from playwright.sync_api import sync_playwright

    with sync_playwright() as playwright:
        chromium = playwright.chromium.launch(executable_path=CHROMIUM_PATH, args=CHROMIUM_ARGS)
        yield chromium
        chromium.close()


@pytest.fixture
def seed():
    """Seed Python, NumPy and (when installed) PyTorch; returns the seed."""
    value = 1234
    random.seed(value)
    np.random.seed(value)
    try:
        import torch

        torch.manual_seed(value)
    except ImportError:
        pass
    return value


@pytest.fixture(scope="session")
def django_db_modify_db_settings(django_db_modify_db_settings_parallel_suffix, testrun_uid):
    """Test databases named for this run too (``test_test_gw0_<run>``), not only for the xdist
    worker: two runs at once in one checkout, or on one PostgreSQL server, used the same SQLite
    file or database and broke each other ("disk I/O error", refused connections). A run that is
    killed leaves its database behind (``var/test-db.sqlite3_*``, or ``test_test_*`` on
    PostgreSQL); a later run no longer reuses the name, so delete those by hand."""
    from pytest_django.fixtures import _set_suffix_to_test_databases

    _set_suffix_to_test_databases(suffix=testrun_uid[:8])


# What a test needs to touch the database: pytest-django's fixtures (through any fixture that
# depends on them, since ``fixturenames`` is the closure), its marker, or the subprocess tests'
# ``database_url``. Every test that touches it must say so, or pytest-django refuses the query.
DATABASE_FIXTURES = {
    "db", "transactional_db", "django_db_reset_sequences", "django_db_serialized_rollback",
    "live_server", "database_url",
}  # fmt: skip


def pytest_addoption(parser):
    parser.addoption(
        "--database-only",
        action="store_true",
        help="run only the tests that touch the database and are not marked engine_independent "
        "(make test's second pass, on DATABASE_URL: the synthesis, renderer, pure-logic and "
        "engine-independent tests already ran on the first)",
    )


def touches_database(item) -> bool:
    names = set(getattr(item, "fixturenames", ()))
    return bool(names & DATABASE_FIXTURES) or item.get_closest_marker("django_db") is not None


def runs_on_each_database(item) -> bool:
    """The rule of make test's second pass (docs/development.md, "On both databases"): a test
    runs again on PostgreSQL when it touches the database and is not marked
    ``engine_independent``, the mark of a test whose subject no database engine can change (a
    page's script, a rendering, a statistic) and that uses the database only to set its scene."""
    return touches_database(item) and item.get_closest_marker("engine_independent") is None


def pytest_collection_modifyitems(config, items):
    if not config.getoption("--database-only"):
        return
    others = [item for item in items if not runs_on_each_database(item)]
    if others:
        config.hook.pytest_deselected(items=others)
        items[:] = [item for item in items if runs_on_each_database(item)]
