"""Chromium through Playwright's sync API against pytest-django's live server."""

import os

import pytest

from tests.evaluation.factories import build_experiment

# Playwright's sync API runs an event loop in this thread; Django's ORM calls from the test are
# still synchronous and safe here.
os.environ["DJANGO_ALLOW_ASYNC_UNSAFE"] = "true"

CHROMIUM_PATH = "/usr/bin/chromium"
CHROMIUM_ARGS = [
    "--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
    "--disable-component-update", "--no-first-run", "--autoplay-policy=no-user-gesture-required",
]  # fmt: skip
# Distinctive primary keys (conditions 9000+, phrases 9100+, stimuli 9200+) for the blinding crawl.
FIRST_PK = 9000


@pytest.fixture(scope="session")
def browser():
    from playwright.sync_api import sync_playwright

    with sync_playwright() as playwright:
        chromium = playwright.chromium.launch(executable_path=CHROMIUM_PATH, args=CHROMIUM_ARGS)
        yield chromium
        chromium.close()


@pytest.fixture
def page(browser, transactional_db):
    """A fresh browser tab; the test fails if the page's content-security policy refused anything.

    It asks for ``transactional_db`` so that it closes before the database is flushed: a tab
    left open can still send a clip report (its outbox retries), and on PostgreSQL that report's
    query and the flush's TRUNCATE deadlocked."""
    context = browser.new_context(viewport={"width": 1280, "height": 900})
    context.set_default_timeout(15_000)
    tab = context.new_page()
    refused = []
    tab.on("console", lambda m: "Content Security Policy" in m.text and refused.append(m.text))
    yield tab
    context.close()
    assert not refused, f"the content-security policy refused: {refused}"


# The viewing clock's scale in browser tests whose subject is not timing: the page plays its
# clips this many times faster (playbackRate) and the server counts its seconds this much faster.
# The browser's measured plays stay whole at 8 (1.41 to 1.51 s for the 1 s clips, where real time
# gives 1.04 s); Chromium plays at most 16 times faster.
CLOCK_SCALE = 8.0


@pytest.fixture(autouse=True)
def headless_survey(settings):
    """Every browser test: clips muted for a headless browser, and the viewing clock
    ``CLOCK_SCALE`` times real time (``real_time`` sets it back to 1)."""
    settings.SURVEY_MUTE_CLIPS = True
    settings.SURVEY_VIEWING_CLOCK_SCALE = CLOCK_SCALE


@pytest.fixture
def real_time(settings):
    """The viewing clock at real time, for tests whose subject is timing."""
    settings.SURVEY_VIEWING_CLOCK_SCALE = 1.0


@pytest.fixture
def survey(transactional_db, clips, live_server):
    """An open 3-phrase experiment on the live server."""
    return build_experiment(
        clips, phrase_count=3, first_pk=FIRST_PK,
        completion_url="https://app.prolific.com/submissions/complete?cc={code}",
    )  # fmt: skip
