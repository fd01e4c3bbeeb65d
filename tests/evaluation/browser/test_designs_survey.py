"""The designs beyond MUSHRA in Chromium: pairwise preference, speech appropriateness and
single-stimulus ratings, each taken to its end page with the mouse, and each refusing a page
whose reports a script posted at once (evaluation/models/viewing.py)."""

import pytest
from playwright.sync_api import expect

from evaluation.models import (
    PageView,
    PairAnswer,
    Participant,
    Rating,
    Response,
    SliderValue,
)
from tests.evaluation.browser.conftest import FIRST_PK
from tests.evaluation.browser.survey_steps import clip_state, open_survey, wait_for_empty_outbox
from tests.evaluation.browser.test_accessibility import AXE, violations
from tests.evaluation.factories import add_mismatched_twins, build_experiment

pytestmark = [pytest.mark.browser, pytest.mark.slow, pytest.mark.engine_independent]


@pytest.fixture(params=["pairwise", "appropriateness", "acr"])
def designed(request, transactional_db, clips, live_server):
    """An open experiment of each design on the live server (two phrases; one for ACR, whose
    four clips of it are four pages)."""
    design = request.param
    experiment = build_experiment(
        clips, phrase_count=1 if design == "acr" else 2, first_pk=FIRST_PK, design=design,
        completion_url="https://app.prolific.com/submissions/complete?cc={code}",
    )  # fmt: skip
    if design == "appropriateness":
        add_mismatched_twins(experiment, clips)
    return experiment


def consent_and_start(page) -> None:
    page.get_by_label("I have read the information above").check()
    page.get_by_role("button", name="Agree and continue").click()
    page.get_by_role("button", name="Start").click()
    expect(page.locator("#progress")).to_contain_text("Page 1 /")


def watch(page, letter: str) -> None:
    page.get_by_role("button", name=f"Play clip {letter}").click()
    try:
        page.locator(f".clip.played[data-letter='{letter}']").wait_for()
    except Exception:
        raise AssertionError(f"clip {letter} never ended: {clip_state(page, letter)}") from None


def test_each_design_is_taken_to_its_end_page_with_the_mouse(page, live_server, designed):
    """With axe-core's check of the consent, instructions and first page, before and after."""
    assert AXE.exists(), f"{AXE} is missing: run `npm ci --no-audit --no-fund` (make test does)"
    found = {}
    open_survey(page, live_server, designed, "?PROLIFIC_PID=design-1&STUDY_ID=s&SESSION_ID=x")
    found["consent"] = violations(page)
    consent_and_start(page)
    found["page, before playing"] = violations(page)
    pages = designed.pages_per_participant()
    submit = page.get_by_role("button", name="Submit")
    for position in range(1, pages + 1):
        expect(page.locator("#progress")).to_have_text(f"Page {position} / {pages}")
        letters = page.eval_on_selector_all(".clip", "cs => cs.map(c => c.dataset.letter)")
        if designed.design_kind.sides:
            assert letters == ["A", "B"]
            better = "Clip A better" if designed.design == "pairwise" else "Clip A fits better"
            expect(page.get_by_label(better)).to_be_disabled()
            watch(page, "A")
            expect(submit).to_be_disabled()
            watch(page, "B")
            expect(submit).to_be_disabled()  # played, not yet answered
            page.get_by_label(better).check()
        else:
            assert letters == ["A"]
            expect(page.get_by_label("Good")).to_be_disabled()
            watch(page, "A")
            page.get_by_label("Good").check()
            expect(page.locator("#value-A")).to_have_text("Rating: Good")
        expect(submit).to_be_enabled()
        if position == 1:
            found["page, answered"] = violations(page)
        with page.expect_navigation():
            submit.click()
    assert found == {name: [] for name in found}
    person = Participant.objects.get(prolific_pid="design-1")
    expect(page.locator("#completion-code")).to_have_text(person.completion_code)
    assert person.is_complete and Response.objects.count() == pages
    if designed.design_kind.sides:
        answers = PairAnswer.objects.all()
        assert [a.answer for a in answers] == [1] * pages
        assert all(a.left_play_count == a.right_play_count == 1 for a in answers)
        assert all(a.left_seconds_played > 0.75 for a in answers)
    else:
        assert [r.score for r in Rating.objects.all()] == [4] * pages
        assert all(r.play_count == 1 for r in Rating.objects.all())


# The answer chosen on each design's page, its label and the value the server stores.
CHOSEN = {"pairwise": ("Clip B better", -1), "appropriateness": ("Clip B fits better", -1),
          "acr": ("Poor", 2)}  # fmt: skip


def recorded_answer(experiment) -> int | None:
    """What the server recorded as the first page's answer: a pair page's answer, or the
    single-stimulus clip's category (kept as its slider value)."""
    if experiment.design_kind.sides:
        return PageView.objects.get(position=1).answer
    kept = SliderValue.objects.first()
    return None if kept is None else kept.value


def test_each_designs_answer_survives_a_reload(page, live_server, designed):
    """The server's record restores it: the tab's outbox is empty and its storage cleared before
    the reload, so nothing but the page the server renders can show the answer chosen."""
    label, value = CHOSEN[designed.design]
    open_survey(page, live_server, designed)
    consent_and_start(page)
    for letter in ("A", "B") if designed.design_kind.sides else ("A",):
        watch(page, letter)
    page.get_by_label(label).check()
    wait_for_empty_outbox(page)
    assert recorded_answer(designed) == value
    page.evaluate("() => sessionStorage.clear()")
    page.reload()
    expect(page.get_by_label(label)).to_be_checked()
    expect(page.locator("input[type=radio]:checked")).to_have_count(1)
    submit = page.get_by_role("button", name="Submit")
    expect(submit).to_be_enabled()
    with page.expect_navigation():
        submit.click()
    expect(page.locator("#progress")).to_contain_text("Page 2 /")
    stored = (
        PairAnswer.objects.get().answer
        if designed.design_kind.sides
        else Rating.objects.get().score
    )
    assert stored == value


def test_a_pair_answer_lost_on_the_way_shows_after_a_reload_and_is_delivered(
    page, live_server, transactional_db, clips
):
    """An answer the server has, then a newer one whose report is lost: the reloaded page shows
    the newer one from its outbox, and the outbox's retry brings the server's record up to it."""
    experiment = build_experiment(clips, phrase_count=2, design="pairwise")
    open_survey(page, live_server, experiment)
    consent_and_start(page)
    watch(page, "A")
    watch(page, "B")
    page.get_by_label("Clip A better").check()
    wait_for_empty_outbox(page)
    page.route("**/answer/", lambda route: route.abort("connectionreset"))
    page.get_by_label("Clip B much better").check()
    page.wait_for_timeout(300)
    page.reload()
    expect(page.get_by_label("Clip B much better")).to_be_checked()
    assert PageView.objects.get(position=1).answer == 1  # the lost report has not arrived
    page.unroute("**/answer/")
    wait_for_empty_outbox(page)
    assert PageView.objects.get(position=1).answer == -2


# A script posts, for every clip of the page, a play's start and end with a consistent browser
# account (1.1 viewing seconds a play at the clock's scale, the argument) and (single stimulus) a
# rating, then submits with an answer: all at once.
REPORT_AT_ONCE = """async (scale) => {
  const form = document.getElementById('rating-form');
  const token = form.elements.csrfmiddlewaretoken.value;
  let seq = 0, now = performance.timeOrigin + performance.now();
  for (const clip of document.querySelectorAll('.clip')) {
    const post = (fields) => fetch(clip.dataset.reportUrl, {method: 'POST',
      body: new URLSearchParams({...fields, seq: ++seq, csrfmiddlewaretoken: token})});
    await post({event: 'start', play: 1, client_ms: now});
    now += 1100 / scale;
    await post({event: 'end', play: 1, client_ms: now, covered_s: 1.0});
    const radios = clip.querySelectorAll('input[type=radio]');
    if (radios.length) {
      await post({event: 'slider', value: 5});
      form.elements['seq_' + clip.dataset.letter].value = seq;
      radios.forEach((r) => { r.disabled = false; r.checked = r.value === '5'; });
    }
  }
  const answer = document.getElementById('answer');
  if (answer) {
    answer.disabled = false;
    answer.querySelector('input[value="2"]').checked = true;
  }
  HTMLFormElement.prototype.submit.call(form);
}"""


def test_each_design_refuses_a_page_reported_at_once(page, live_server, designed, slow_clock):
    open_survey(page, live_server, designed)
    consent_and_start(page)
    with page.expect_navigation():
        page.evaluate(REPORT_AT_ONCE, slow_clock)
    expect(page.get_by_role("alert")).to_contain_text("sooner after the page was shown")
    assert Response.objects.count() == PairAnswer.objects.count() == Rating.objects.count() == 0
