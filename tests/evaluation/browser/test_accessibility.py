"""axe-core finds no accessibility violation on any kind of page the survey shows."""

from pathlib import Path

import pytest
from playwright.sync_api import expect

from evaluation.models import Experiment
from tests.evaluation.browser.survey_steps import (
    force_submit,
    rate_clip_with_mouse,
    submit_and_wait,
    wait_for_empty_outbox,
    watch_every_clip_with_mouse,
)
from tests.evaluation.factories import build_experiment

pytestmark = [pytest.mark.browser, pytest.mark.slow, pytest.mark.engine_independent]

AXE = Path(__file__).resolve().parents[3] / "node_modules" / "axe-core" / "axe.min.js"
# Each violation as "rule (impact): the elements it found", so a failure says what to fix.
RUN_AXE = """async () => (await axe.run(document, {resultTypes: ["violations"]})).violations.map(
  v => `${v.id} (${v.impact}): ${v.nodes.map(n => n.target.join(" ")).join(", ")}`)"""


def violations(page) -> list[str]:
    # Evaluated through the DevTools protocol, which the page's content-security policy does not
    # govern (an injected <script> tag would be refused by it, as it should be).
    page.evaluate(AXE.read_text())
    return page.evaluate(RUN_AXE)


@pytest.fixture
def one_page_survey(transactional_db, clips, live_server):
    if not AXE.exists():
        pytest.fail(f"{AXE} is missing: run `npm ci --no-audit --no-fund` (make test does)")
    return build_experiment(
        clips,
        phrase_count=1,
        completion_url="https://app.prolific.com/submissions/complete?cc={code}",
    )


def test_no_page_of_the_survey_has_an_axe_violation(page, live_server, one_page_survey):
    found = {}
    page.goto(live_server.url + "/")
    found["home"] = violations(page)
    page.goto(live_server.url + one_page_survey.get_absolute_url())
    found["consent"] = violations(page)
    page.get_by_label("I have read the information above").check()
    page.get_by_role("button", name="Agree and continue").click()
    expect(page.get_by_role("heading", name="Instructions")).to_be_visible()
    found["instructions"] = violations(page)
    page.get_by_role("button", name="Start").click()
    expect(page.locator("#progress")).to_have_text("Phrase 1 / 1")
    found["phrase, before playing"] = violations(page)
    watch_every_clip_with_mouse(page)
    for letter, fraction in (("A", 0.2), ("B", 0.5), ("C", 0.9)):
        rate_clip_with_mouse(page, letter, fraction)
    found["phrase, played, D not rated"] = violations(page)
    wait_for_empty_outbox(page)
    force_submit(page)  # Submit is disabled; a refusal page all the same
    expect(page.get_by_role("alert")).to_contain_text("Clip D: please rate it")
    found["phrase, refused (400)"] = violations(page)
    page.set_viewport_size({"width": 390, "height": 844})
    found["phrase, refused, phone width"] = violations(page)
    page.set_viewport_size({"width": 1280, "height": 900})
    rate_clip_with_mouse(page, "D", 0.6)
    found["phrase, every clip rated"] = violations(page)
    submit_and_wait(page)
    expect(page.get_by_role("heading", name="Thank you!")).to_be_visible()
    found["end"] = violations(page)
    assert page.goto(live_server.url + "/no/such/page/").status == 404
    found["error (404)"] = violations(page)
    Experiment.objects.filter(pk=one_page_survey.pk).update(status="closed")
    page.context.clear_cookies()  # a new visitor: the closed page, not this one's end page
    assert page.goto(live_server.url + one_page_survey.get_absolute_url()).status == 410
    found["closed (410)"] = violations(page)
    print("axe-core violations per page:", found)
    assert found == {name: [] for name in found}
