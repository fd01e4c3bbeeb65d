"""An admin makes clips from text in the browser; a real worker process renders them; a
participant sees them in the survey (live server, Chromium, ``manage.py db_worker``)."""

import pytest
from playwright.sync_api import expect

from django.urls import reverse

from evaluation.models import ConditionMotion, Stimulus
from tests.evaluation.browser.survey_steps import wait_for_end
from tests.evaluation.clips.tasks.helpers import experiment_with_models, start_worker, stop

pytestmark = [pytest.mark.browser, pytest.mark.slow, pytest.mark.engine_independent]


@pytest.fixture
def worker(transactional_db, live_server, settings):
    settings.STIMULUS_RENDER = {"size_px": 64}
    process = start_worker()
    yield process
    stop(process)


def test_an_admin_makes_clips_from_text_and_a_participant_sees_them(
    page, browser, live_server, worker, django_user_model
):
    django_user_model.objects.create_superuser("boss", password="a-long-pass-phrase")
    experiment = experiment_with_models(recording=False)
    experiment.phrases_per_participant = 2
    experiment.save()
    # Both conditions start on the recording: the models are chosen in the form that makes
    # the clips, in one pass.
    ConditionMotion.objects.filter(condition__experiment=experiment).update(model_name="")

    page.goto(live_server.url + reverse("admin:login"))
    page.get_by_label("Username").fill("boss")
    page.get_by_label("Password").fill("a-long-pass-phrase")
    page.get_by_role("button", name="Log in").click()
    page.goto(live_server.url + reverse("admin:evaluation_experiment_change", args=[experiment.pk]))
    page.get_by_role("link", name="Make clips from text or motion files").click()
    page.get_by_label("Phrases").fill("Yes, I think so.\nNo, not today.")
    page.get_by_label("rnn:", exact=True).select_option("rnn:rnn.pt")
    page.get_by_label("encoder_decoder:", exact=True).select_option("encdec:encdec.pt")
    page.get_by_role("button", name="Make clips from text").click()
    expect(page.get_by_text("4 clip tasks queued.")).to_be_visible()
    expect(page.get_by_label("rnn:", exact=True)).to_have_value("rnn:rnn.pt")  # kept
    rows = page.locator("#clip-tasks tbody tr")
    expect(rows).to_have_count(4)
    expect(rows.first).to_contain_text("No, not today.")  # the newest phrase first
    expect(rows.last).to_contain_text("Yes, I think so.")

    # The page reloads itself every 3 s while tasks run; expect() retries across the reloads.
    expect(page.locator('#clip-tasks tr[data-status="done"]')).to_have_count(4, timeout=240_000)
    assert worker.poll() is None, "the worker exited"
    expect(page.locator("#clip-tasks")).not_to_contain_text("Rendering")
    assert Stimulus.objects.filter(phrase__experiment=experiment).count() == 4

    participant = browser.new_context().new_page()
    participant.goto(live_server.url + experiment.get_absolute_url())
    participant.get_by_label("I have read the information above").check()
    participant.get_by_role("button", name="Agree and continue").click()
    participant.get_by_role("button", name="Start").click()
    expect(participant.locator("#progress")).to_contain_text("Phrase 1 / 2")
    expect(participant.locator("video")).to_have_count(2)
    for letter in ("A", "B"):
        participant.get_by_role("button", name=f"Play clip {letter}").click()
        wait_for_end(participant, letter)
    participant.context.close()
