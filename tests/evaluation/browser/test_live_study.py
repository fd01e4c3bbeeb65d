"""A phrase added to an open MUSHRA study that participants have answered, while others are
part-way (docs/running-a-study.md, "Changing a live study"): the phrase added as the clip tasks
add one (its row first, its clips rendered, then published by ``publish_phrase``); the one who
had answered took the survey through its submit view, the others take it in Chromium. Nobody
meets a server error; those enrolled before finish the pages they were drawn; those who enrol
after the phrase's clips are published get it."""

import pytest
from playwright.sync_api import expect

from evaluation.clips.publishing import publish_phrase
from evaluation.models import Participant
from tests.evaluation.browser.survey_steps import (
    consent_and_start_with_mouse,
    open_survey,
    rate_with_mouse,
    submit_and_wait,
    tokens_on_page,
    watch_every_clip_with_mouse,
)
from tests.evaluation.factories import finish_participants
from tests.evaluation.live_study import new_phrase, render_jobs

pytestmark = [pytest.mark.browser, pytest.mark.slow, pytest.mark.engine_independent]


class Person:
    """One participant in a browser context of their own, with every answer it received."""

    def __init__(self, browser, live_server, survey, name: str):
        self.context = browser.new_context(viewport={"width": 1280, "height": 900})
        self.context.set_default_timeout(15_000)
        self.statuses = []
        self.context.on("response", lambda r: self.statuses.append((r.status, r.url)))
        self.tab = self.context.new_page()
        self.seen: list[str] = []  # clip tokens, page after page
        open_survey(self.tab, live_server, survey, f"?PROLIFIC_PID={name}&STUDY_ID=s&SESSION_ID=x")
        consent_and_start_with_mouse(self.tab)
        self.participant = Participant.objects.get(prolific_pid=name)

    def take_page(self, position: int, pages: int) -> None:
        expect(self.tab.locator("#progress")).to_have_text(f"Phrase {position} / {pages}")
        self.seen += tokens_on_page(self.tab)
        watch_every_clip_with_mouse(self.tab)
        rate_with_mouse(self.tab, [0.2, 0.4, 0.6, 0.8])
        submit_and_wait(self.tab)

    def server_errors(self) -> list:
        return [(status, url) for status, url in self.statuses if status >= 500]


def test_a_phrase_added_to_an_answered_study_reaches_only_who_enrols_after_it(
    browser, live_server, survey, clips, transactional_db, client
):
    """The participant who answered before the change does so through the survey's submit view
    without a browser (finish_participants): their part is the answers already stored; the three
    who meet the change take their pages in Chromium."""
    survey.phrases_per_participant = 9  # everyone gets every phrase ready when they enrol
    survey.save()
    (first,) = finish_participants(client, survey, 1)
    assert first.is_complete and first.page_count == 3
    people = []
    try:
        midway = Person(browser, live_server, survey, "midway")
        people.append(midway)
        midway.take_page(1, 3)

        # The researcher types one more phrase: its row exists at once, its clips render.
        phrase = new_phrase(survey, clips, "added")
        render_jobs(phrase, clips)
        during = Person(browser, live_server, survey, "during")
        people.append(during)
        during.take_page(1, 3)
        midway.take_page(2, 3)

        assert publish_phrase(phrase.pk)  # the last clip rendered: all of them published
        new = {s.token for s in phrase.stimuli.all()}
        assert len(new) == 4
        after = Person(browser, live_server, survey, "after")
        people.append(after)
        for position in (1, 2, 3, 4):
            after.take_page(position, 4)
        expect(after.tab.locator("#completion-code")).to_be_visible()
        assert new <= set(after.seen)

        for person, done in ((midway, 2), (during, 1)):
            for position in range(done + 1, 4):
                person.take_page(position, 3)
            expect(person.tab.locator("#completion-code")).to_be_visible()
            assert not new & set(person.seen)
            assert len(person.seen) == 12

        for person in people:
            person.participant.refresh_from_db()
            assert person.participant.is_complete
            assert person.server_errors() == []
        assert phrase.pk not in during.participant.phrase_order
        first.refresh_from_db()
        assert first.is_complete and phrase.pk not in first.phrase_order
        assert phrase.pk in after.participant.phrase_order
    finally:
        for person in people:
            person.tab.wait_for_timeout(400)  # a slider's last report goes 300 ms after it
            person.context.close()
