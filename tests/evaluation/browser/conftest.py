"""Chromium through Playwright's sync API against pytest-django's live server."""

import os

import pytest

from tests.evaluation.factories import build_experiment

# Playwright's sync API runs an event loop in this thread; Django's ORM calls from the test are
# still synchronous and safe here.
os.environ["DJANGO_ALLOW_ASYNC_UNSAFE"] = "true"

# Distinctive primary keys (conditions 9000+, phrases 9100+, stimuli 9200+) for the blinding crawl.
FIRST_PK = 9000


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
    _settle(tab)
    context.close()
    assert not refused, f"the content-security policy refused: {refused}"


# A phrase page keeps its reports in sessionStorage until the server acknowledges them
# (static/js/phrase.js): how many outboxes the tab has, and how many reports wait in them.
_OUTBOXES = "Object.keys(sessionStorage).filter(k => k.startsWith('headmotion-outbox:'))"
_HAS_OUTBOX = f"() => {{ try {{ return {_OUTBOXES}.length > 0; }} catch (e) {{ return false; }} }}"
_UNSENT = (
    f"() => {{ try {{ return {_OUTBOXES}.map(k => JSON.parse(sessionStorage.getItem(k))"
    ".reports.length).reduce((a, b) => a + b, 0); } catch (e) { return 0; } }"
)


def _settle(tab, timeout_s: float = 3.0) -> None:
    """Before the tab closes, let the reports it made reach the server (a slider's goes 300 ms
    after its last move): closing a tab does not stop a request the server is already running,
    and on PostgreSQL that report's row locks and the flush's TRUNCATE deadlocked (CI,
    2026-12-24: test_one_live_region_speaks_and_a_slider_move_is_not_announced_twice ended with
    a slider move; pytest-django issue 454 describes the collision). A page that cannot send (a test took it offline) gives up after
    ``timeout_s``; its requests never reach the server."""
    from playwright.sync_api import Error

    try:
        if tab.is_closed() or not tab.evaluate(_HAS_OUTBOX):
            return
        tab.wait_for_timeout(400)
        for _ in range(int(timeout_s * 20)):
            if tab.evaluate(_UNSENT) == 0:
                return
            tab.wait_for_timeout(50)
    except Error:  # the page crashed or navigated away mid-check: nothing left to wait for
        return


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


# The viewing clock's scale in the tests that a page reported at once is refused. At real time the
# server's bound is the clips' length (1 s on a single-stimulus page, 2 s on a pair page), which a
# loaded machine's page load and sequential report posts can outlast, and the page is then rightly
# accepted (CI, 2026-12-25: two of four such tests). At a tenth, ten real seconds of latency count
# as one: the scripts' browser account is stretched by the same factor (SLOW_CLOCK's inverse).
SLOW_CLOCK = 0.1


@pytest.fixture
def slow_clock(settings):
    """The viewing clock at :data:`SLOW_CLOCK` times real time; returns the scale."""
    settings.SURVEY_VIEWING_CLOCK_SCALE = SLOW_CLOCK
    return SLOW_CLOCK


@pytest.fixture
def survey(transactional_db, clips, live_server):
    """An open 3-phrase experiment on the live server."""
    return build_experiment(
        clips, phrase_count=3, first_pk=FIRST_PK,
        completion_url="https://app.prolific.com/submissions/complete?cc={code}",
    )  # fmt: skip
