"""Blinding: nothing the participant's browser receives names a condition or a database id."""

import re

import pytest
from playwright.sync_api import expect

from evaluation.models import Condition, Phrase, Response, Stimulus
from tests.evaluation.browser.survey_steps import (
    consent_and_start_with_mouse,
    open_survey,
    rate_and_submit_with_mouse,
    watch_every_clip_with_mouse,
)

pytestmark = [pytest.mark.browser, pytest.mark.slow, pytest.mark.engine_independent]

TEXT_TYPES = ("text/html", "text/css", "javascript", "json", "text/plain")
# Byte counts are numbers that may equal an id by chance; they name nothing.
SIZE_HEADERS = {"content-length", "content-range"}


def bounded(word: str) -> re.Pattern:
    """``word`` not inside a longer token (random tokens may contain any short letter run)."""
    return re.compile(rf"(?<![A-Za-z0-9_-]){re.escape(word)}(?![A-Za-z0-9_-])", re.IGNORECASE)


def test_nothing_the_browser_receives_names_a_condition_or_an_id(page, live_server, survey):
    received = []

    def record(response):
        content_type = response.headers.get("content-type", "")
        # The clip reports' answers (204) and redirects have no body; their headers are checked.
        has_body = response.status != 204 and not 300 <= response.status < 400
        body = response.text() if has_body and any(t in content_type for t in TEXT_TYPES) else ""
        headers = {k: v for k, v in response.headers.items() if k.lower() not in SIZE_HEADERS}
        received.append((response.url, str(headers), body))

    page.on("response", record)
    open_survey(page, live_server, survey)
    consent_and_start_with_mouse(page)
    for _ in range(3):
        watch_every_clip_with_mouse(page)
        rate_and_submit_with_mouse(page, [0.2, 0.4, 0.6, 0.8])
    expect(page.get_by_role("heading", name="Thank you!")).to_be_visible()
    page.remove_listener("response", record)

    kinds = {url.rsplit(".", 1)[-1] for url, _, _ in received}
    assert {"mp4", "css", "js"} <= kinds or {"webm", "css", "js"} <= kinds, kinds
    assert any("Phrase 3 / 3" in body for _, _, body in received)
    names = list(Condition.objects.values_list("name", flat=True)) + ["reference", "anchor"]
    ids = [
        *Condition.objects.values_list("pk", flat=True),
        *Phrase.objects.values_list("pk", flat=True),
        *Stimulus.objects.values_list("pk", flat=True),
    ]
    # The fixture's distinctive keys: no page number or score can be mistaken for one.
    assert min(ids) >= 9000 and Response.objects.count() == 3
    for url, headers, body in received:
        for word in names + [str(pk) for pk in ids]:
            for where, text in (("url", url), ("headers", headers), ("body", body)):
                assert not bounded(word).search(text), f"{word!r} in the {where} of {url}"
