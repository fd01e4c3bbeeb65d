"""A survey with an attention check: the check is one more clip on one page, watched and set like
the others; its answer is stored apart from the ratings."""

import pytest
from playwright.sync_api import expect

from evaluation.models import AttentionAnswer, AttentionCheck, Participant, Rating
from tests.evaluation.browser.survey_steps import (
    consent_and_start_with_mouse,
    open_survey,
    rate_clip_with_mouse,
    submit_and_wait,
    watch_clip_with_mouse,
)
from tests.evaluation.factories import build_experiment

pytestmark = [pytest.mark.browser, pytest.mark.slow, pytest.mark.engine_independent]


@pytest.fixture
def checked_survey(transactional_db, clips, live_server):
    """An open 3-phrase experiment with one attention check asking for 20."""
    return build_experiment(clips, phrase_count=3, attention_scores=[20], slug="checked")


def set_slider_with_keyboard(page, letter: str, value: int) -> None:
    slider = page.get_by_label(f"Clip {letter} rating")
    slider.focus()
    page.keyboard.press("Home")
    for _ in range(value):
        page.keyboard.press("ArrowRight")
    expect(page.locator(f"#value-{letter}")).to_have_text(f"Rating: {value}")


def test_a_participant_answers_the_check_and_completes(page, live_server, checked_survey):
    open_survey(page, live_server, checked_survey)
    consent_and_start_with_mouse(page)
    person = Participant.objects.get()
    (check_position,) = [int(p) for p in person.attention_pages]
    for position in range(1, 4):
        expect(page.locator("#progress")).to_contain_text(f"Phrase {position} / 3")
        clips = dict(person.clips_at(position))
        letters = page.locator("section.clip").evaluate_all("els => els.map(e => e.dataset.letter)")
        assert letters == sorted(clips)
        attributes = page.locator("section.clip").evaluate_all(
            "els => els.map(e => e.getAttributeNames().sort().join(' '))"
        )
        assert len(set(attributes)) == 1  # the check's markup is that of any clip
        for letter in letters:
            watch_clip_with_mouse(page, letter)
            if isinstance(clips[letter], AttentionCheck):
                set_slider_with_keyboard(page, letter, 20)
            else:
                rate_clip_with_mouse(page, letter, 0.6)
        submit_and_wait(page)
    expect(page.get_by_role("heading", name="Thank you!")).to_be_visible()
    answer = AttentionAnswer.objects.get()
    assert answer.score == 20 and answer.response.position == check_position
    assert answer.play_count >= 1
    assert Rating.objects.count() == 12
