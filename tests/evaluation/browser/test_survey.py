"""A participant's whole way through the survey in Chromium."""

import pytest
from playwright.sync_api import expect

from evaluation.models import Participant, Rating, Response, Stimulus
from tests.evaluation.browser.survey_steps import (
    LETTERS,
    consent_and_start_with_keyboard,
    consent_and_start_with_mouse,
    open_survey,
    rate_and_submit_with_mouse,
    rate_with_mouse,
    tokens_on_page,
    watch_and_rate_with_keyboard,
    watch_clip_with_mouse,
    watch_every_clip_with_mouse,
)

pytestmark = [pytest.mark.browser, pytest.mark.slow, pytest.mark.engine_independent]


def stored_scores(participant) -> dict[tuple[int, str], int]:
    """``{(page, token): score}`` as stored in the database."""
    return {
        (r.response.position, r.stimulus.token): r.score
        for r in Rating.objects.filter(response__participant=participant).select_related(
            "response", "stimulus"
        )
    }


def test_a_participant_does_the_whole_survey_with_the_mouse(page, live_server, survey):
    open_survey(page, live_server, survey, "?PROLIFIC_PID=mouse-1&STUDY_ID=s&SESSION_ID=x")
    consent_and_start_with_mouse(page)
    entered = {}
    for position, fractions in enumerate(
        [[0.1, 0.4, 0.7, 0.95], [0.2, 0.5, 0.8, 0.3], [0.9, 0.6, 0.05, 0.5]], 1
    ):
        expect(page.locator("#progress")).to_have_text(f"Phrase {position} / 3")
        watch_every_clip_with_mouse(page)
        values = rate_with_mouse(page, fractions)
        entered |= {
            (position, token): v for token, v in zip(tokens_on_page(page), values, strict=True)
        }
        page.get_by_role("button", name="Submit").click()
    participant = Participant.objects.get(prolific_pid="mouse-1")
    expect(page.locator("#completion-code")).to_have_text(participant.completion_code)
    expect(page.get_by_role("link", name="Return to the study site")).to_have_attribute(
        "href", f"https://app.prolific.com/submissions/complete?cc={participant.completion_code}"
    )
    assert stored_scores(participant) == entered
    assert len(set(entered.values())) > 4
    assert all(r.play_count == 1 and r.seconds_played > 0.75 for r in Rating.objects.all())
    assert all(r.time_on_page_s > 4 * 0.75 for r in Response.objects.all())  # 4 clips, in turn


def test_a_participant_does_the_whole_survey_with_the_keyboard_alone(page, live_server, survey):
    open_survey(page, live_server, survey)
    consent_and_start_with_keyboard(page)
    entered = {}
    for position, steps in enumerate([[5, -7, 0, 12], [-20, 3, 1, -1], [30, -30, 2, 0]], 1):
        expect(page.locator("#progress")).to_have_text(f"Phrase {position} / 3")
        values = watch_and_rate_with_keyboard(page, steps)
        assert values == [50 + step for step in steps]
        entered |= {
            (position, token): v for token, v in zip(tokens_on_page(page), values, strict=True)
        }
        page.keyboard.press("Enter")
        page.wait_for_load_state()
    expect(page.get_by_role("heading", name="Thank you!")).to_be_visible()
    assert stored_scores(Participant.objects.get()) == entered


def test_sliders_stay_disabled_until_their_clip_has_ended(page, live_server, survey, real_time):
    # Real time: at the sped-up clock clip B could end before the test looks at it playing.
    open_survey(page, live_server, survey)
    consent_and_start_with_mouse(page)
    sliders = [page.get_by_label(f"Clip {letter} rating") for letter in LETTERS]
    for slider in sliders:
        expect(slider).to_be_disabled()
    expect(page.get_by_role("button", name="Submit")).to_be_disabled()
    page.get_by_role("button", name="Play clip B").click()
    assert page.evaluate("document.getElementById('video-B').ended") is False
    expect(sliders[1]).to_be_disabled()
    expect(sliders[1]).to_be_enabled()
    assert page.evaluate("document.getElementById('video-B').ended") is True
    expect(page.locator("#status-B")).to_have_text(
        "Clip B has been played to its end; its slider is enabled."
    )
    for index in (0, 2, 3):
        expect(sliders[index]).to_be_disabled()
    expect(page.get_by_role("button", name="Submit")).to_be_disabled()
    for letter in ("A", "C", "D"):
        watch_clip_with_mouse(page, letter)
    expect(page.get_by_role("button", name="Submit")).to_be_disabled()  # until rated
    rate_with_mouse(page, [0.2, 0.4, 0.6, 0.8])
    expect(page.get_by_role("button", name="Submit")).to_be_enabled()


def test_a_reload_mid_survey_resumes_on_the_same_phrase(page, live_server, survey):
    open_survey(page, live_server, survey)
    consent_and_start_with_mouse(page)
    watch_every_clip_with_mouse(page)
    rate_and_submit_with_mouse(page, [0.5, 0.5, 0.5, 0.5])
    expect(page.locator("#progress")).to_have_text("Phrase 2 / 3")
    order = tokens_on_page(page)
    page.reload()
    expect(page.locator("#progress")).to_have_text("Phrase 2 / 3")
    assert tokens_on_page(page) == order
    open_survey(page, live_server, survey)  # the original link, again
    expect(page.locator("#progress")).to_have_text("Phrase 2 / 3")
    assert tokens_on_page(page) == order
    assert Stimulus.objects.filter(token__in=order).values("phrase").distinct().count() == 1


def test_a_double_submit_stores_one_response(page, live_server, survey):
    open_survey(page, live_server, survey)
    consent_and_start_with_mouse(page)
    watch_every_clip_with_mouse(page)
    entered = rate_with_mouse(page, [0.3, 0.3, 0.6, 0.6])
    action, form = page.evaluate(
        "() => { const f = document.getElementById('rating-form');"
        " return [f.action, Object.fromEntries(new FormData(f))]; }"
    )
    page.get_by_role("button", name="Submit").click()
    expect(page.locator("#progress")).to_have_text("Phrase 2 / 3")
    form |= {f"score_{letter}": "99" for letter in LETTERS}
    again = page.request.post(action, form=form)
    assert again.ok and "This page was already submitted; nothing was changed." in again.text()
    assert Response.objects.count() == 1
    assert sorted(Rating.objects.values_list("score", flat=True)) == sorted(entered)
    page.reload()
    expect(page.locator("#progress")).to_have_text("Phrase 2 / 3")
