"""The consent page's promise in Chromium: the pages it counts are the pages a participant then
goes through, attention checks' pages included (issue 29: it said 3 where the survey showed 4)."""

import re

import pytest
from playwright.sync_api import expect

from evaluation.models import Participant
from tests.evaluation.browser.conftest import FIRST_PK
from tests.evaluation.browser.survey_steps import open_survey
from tests.evaluation.browser.test_designs_survey import consent_and_start, watch
from tests.evaluation.factories import add_attention_check, build_experiment

pytestmark = [pytest.mark.browser, pytest.mark.slow, pytest.mark.engine_independent]


@pytest.fixture(params=["pairwise", "acr"])
def checked(request, transactional_db, clips, live_server):
    """An open experiment with an attention check, which is a page of its own in these designs."""
    design = request.param
    experiment = build_experiment(
        clips, phrase_count=3 if design == "pairwise" else 1, first_pk=FIRST_PK, design=design
    )
    add_attention_check(experiment, clips, 100 if design == "pairwise" else 25)
    return experiment


def test_the_consent_page_counts_the_pages_the_participant_goes_through(page, live_server, checked):
    open_survey(page, live_server, checked, "?PROLIFIC_PID=count-1&STUDY_ID=s&SESSION_ID=x")
    promise = page.locator("#workload").inner_text()
    (promised,) = re.findall(r"numbered .Page 1 / (\d+).", promise)
    expect(page.locator("#expected-time")).to_contain_text("It takes about")
    consent_and_start(page)
    seen = 0
    submit = page.get_by_role("button", name="Submit")
    while page.locator("#progress").count():
        seen += 1
        expect(page.locator("#progress")).to_have_text(f"Page {seen} / {promised}")
        letters = page.eval_on_selector_all(".clip", "cs => cs.map(c => c.dataset.letter)")
        for letter in letters:
            watch(page, letter)
        if checked.design_kind.sides:
            page.get_by_label("Clip A better").check()
        else:
            page.get_by_label("Good").check()
        with page.expect_navigation():
            submit.click()
    expect(page.get_by_role("heading", name="Thank you!")).to_be_visible()
    person = Participant.objects.get(prolific_pid="count-1")
    assert seen == int(promised) == person.page_count and person.is_complete
    assert len(person.attention_pages) == 1  # the check's page was among those counted
