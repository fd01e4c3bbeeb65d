"""The survey over a network that delays, loses and reorders the page's reports, and goes offline
for a while: no honest play is refused, every stored score is the last value set on screen, and a
page reported at once without playback is still refused (evaluation/models/viewing.py)."""

import random

import pytest
from playwright.sync_api import expect

from evaluation.models import Participant, Rating, Response
from tests.evaluation.browser.survey_steps import (
    LETTERS,
    OUTBOX_SIZE,
    consent_and_start_with_mouse,
    open_survey,
    outbox_size,
    rate_clip_with_mouse,
    submit_and_wait,
    wait_for_empty_outbox,
    wait_for_script,
    watch_clip_with_mouse,
    watch_every_clip_with_mouse,
)
from tests.evaluation.factories import build_experiment

pytestmark = [pytest.mark.browser, pytest.mark.slow, pytest.mark.engine_independent]

REPORTS = "**/clips/*/"


# The lossy network's study: PEOPLE participants side by side, PAGES pages each.
PEOPLE, PAGES = 4, 3


@pytest.fixture
def lossy_survey(transactional_db, clips, live_server):
    """An open experiment of ``PAGES`` phrases."""
    return build_experiment(clips, phrase_count=PAGES, slug="lossy")


class LossyNetwork:
    """A ``page.route`` handler for the clip reports: ``loss`` of them aborted (the request
    fails), the rest held 0 to ``max_delay_s`` before they go on, so they also overtake each
    other. Seeded: a failure replays."""

    def __init__(self, page, seed: int, loss: float = 0.1, max_delay_s: float = 2.0):
        self.page, self.rng = page, random.Random(seed)
        self.loss, self.max_delay_s = loss, max_delay_s
        self.aborted = self.delayed = 0

    def __call__(self, route):
        if self.rng.random() < self.loss:
            self.aborted += 1
            route.abort("connectionreset")
            return
        self.delayed += 1
        # Each handler runs in a greenlet of its own: this wait holds this request only.
        self.page.wait_for_timeout(self.rng.uniform(0, self.max_delay_s) * 1000)
        route.continue_()


def last_values_on_screen(page) -> dict[str, int]:
    return {x: int(page.get_by_label(f"Clip {x} rating").input_value()) for x in LETTERS}


def stored_scores(participant) -> dict[tuple[int, str], int]:
    """``{(position, letter): score}`` of every stored rating."""
    scores = {}
    for response in Response.objects.filter(participant=participant):
        letters = {clip.pk: x for x, clip in participant.clips_at(response.position)}
        for rating in Rating.objects.filter(response=response):
            scores[(response.position, letters[rating.stimulus_id])] = rating.score
    return scores


def rate_twice(page, rng) -> None:
    """Set every slider, then set two of them again at once: the later value must win."""
    for letter in LETTERS:
        rate_clip_with_mouse(page, letter, rng.uniform(0.05, 0.95))
    for letter in rng.sample(LETTERS, 2):
        rate_clip_with_mouse(page, letter, rng.uniform(0.05, 0.95))


def refusal_text(page) -> str:
    alert = page.get_by_role("alert")
    return alert.inner_text() if alert.count() else ""


def test_pages_over_a_lossy_slow_network_are_all_taken_as_set(browser, live_server, lossy_survey):
    """Four participants, three pages each, side by side (their reports' delays overlap); every
    page is submitted and stored with the values last set on screen, none refused.

    Twelve pages take every path twenty did (until 2026-12-25 it was four participants of five
    pages): a first page, a middle page, the last page whose Submit waits on the outbox, reports
    aborted and retried, held and overtaken, across participants at once; the test asserts
    that reports were both lost and delayed, so a seed that stopped losing any would fail."""
    rng = random.Random(20)
    people = []
    for index in range(PEOPLE):
        context = browser.new_context(viewport={"width": 1280, "height": 900})
        context.set_default_timeout(30_000)
        page = context.new_page()
        open_survey(page, live_server, lossy_survey)
        consent_and_start_with_mouse(page)
        network = LossyNetwork(page, seed=index)
        page.route(REPORTS, network)
        person = Participant.objects.order_by("-pk").first()
        people.append((page, network, person, {}))
    for position in range(1, PAGES + 1):
        for page, _, person, expected in people:
            try:
                expect(page.locator("#progress")).to_have_text(f"Phrase {position} / {PAGES}")
            except AssertionError:  # the last page was refused: say why, with the server's record
                raise AssertionError(
                    f"page {position - 1} refused: {refusal_text(page)!r}; recorded: "
                    f"{recorded_plays(person, position - 1)}"
                ) from None
            assert not refusal_text(page), (position, refusal_text(page))
            watch_every_clip_with_mouse(page)
            rate_twice(page, rng)
            expected.update({(position, x): v for x, v in last_values_on_screen(page).items()})
            page.get_by_role("button", name="Submit").click()  # goes on once the outbox is empty
    for page, network, person, expected in people:
        # The last Submit goes on once the outbox is empty: over this network its retries can
        # take longer than expect's 5 s on a loaded machine (CI, 2026-12-25), so the wait is the
        # context's, as every action's here.
        expect(page.get_by_role("heading", name="Thank you!")).to_be_visible(timeout=30_000)
        assert stored_scores(person) == expected
        assert network.aborted > 0 and network.delayed > 0
        page.context.close()


def recorded_plays(person, position) -> list[tuple]:
    """``(clip, play, kind, seq, browser ms, covered s, arrived at)`` of every report the server
    stored for the page, in the browser's order."""
    view = person.page_views.get(position=position)
    return [
        (e.stimulus_id or f"check {e.attention_check_id}", e.play, e.kind, e.seq, e.client_ms,
         e.covered_s, e.at.isoformat(timespec="milliseconds"))
        for e in view.clip_events.order_by("seq")
    ]  # fmt: skip


def rate_a_to_c(page) -> dict[str, int]:
    return {
        x: rate_clip_with_mouse(page, x, f) for x, f in zip("ABC", (0.1, 0.5, 0.9), strict=True)
    }


@pytest.mark.parametrize("rated_before", [True, False])
def test_an_offline_spell_at_a_clips_end_loses_nothing(page, live_server, survey, rated_before):
    """The connection drops as the last clip ends and comes back 3 s later; Submit, pressed while
    offline (or the sliders set then), says so and goes on by itself once it is back."""
    open_survey(page, live_server, survey)
    consent_and_start_with_mouse(page)
    for position in (1, 2):
        for letter in LETTERS[:3]:
            watch_clip_with_mouse(page, letter)
        if rated_before:
            values = rate_a_to_c(page)
        wait_for_script(
            page, "() => [...document.querySelectorAll('video')].every(v => v.readyState >= 3)"
        )
        page.context.set_offline(True)
        watch_clip_with_mouse(page, "D")
        if not rated_before:
            values = rate_a_to_c(page)
        values["D"] = rate_clip_with_mouse(page, "D", 0.3)
        page.get_by_role("button", name="Submit").click()
        expect(page.locator("#submit-hint")).to_contain_text("Your connection seems to be down")
        assert outbox_size(page) >= 2  # D's end and its slider at least
        page.wait_for_timeout(3000)
        with page.expect_navigation():
            page.context.set_offline(False)
        expect(page.locator("#progress")).to_have_text(f"Phrase {position + 1} / 3")
        person = Participant.objects.get()
        assert {x: v for (p, x), v in stored_scores(person).items() if p == position} == values


def test_a_page_reported_at_once_without_playback_is_still_refused(
    page, live_server, survey, slow_clock
):
    """A script in the page posts every report a whole page needs, with a consistent browser
    account, and submits at once: the server's bound refuses it."""
    open_survey(page, live_server, survey)
    consent_and_start_with_mouse(page)
    page.evaluate(
        """async (scale) => {
             const form = document.getElementById('rating-form');
             const token = form.elements.csrfmiddlewaretoken.value;
             let seq = 0, now = performance.timeOrigin + performance.now();
             for (const clip of document.querySelectorAll('.clip')) {
               const post = (fields) => fetch(clip.dataset.reportUrl, {method: 'POST',
                 body: new URLSearchParams({...fields, seq: ++seq, csrfmiddlewaretoken: token})});
               await post({event: 'start', play: 1, client_ms: now});
               now += 1100 / scale;
               await post({event: 'end', play: 1, client_ms: now, covered_s: 1.0});
               await post({event: 'slider', value: 70});
               form.elements['seq_' + clip.dataset.letter].value = seq;
             }
             form.querySelectorAll('input[type=range]').forEach((s) => { s.disabled = false; s.value = 70; });
             HTMLFormElement.prototype.submit.call(form);
           }""",
        slow_clock,
    )
    expect(page.get_by_role("alert")).to_contain_text("sooner after the page was shown")
    assert Response.objects.count() == 0


def test_a_reload_in_the_middle_of_a_lossy_page_resends_what_was_lost(page, live_server, survey):
    open_survey(page, live_server, survey)
    consent_and_start_with_mouse(page)
    page.route(REPORTS, lambda route: route.abort("connectionreset"))
    watch_clip_with_mouse(page, "A")
    value_a = rate_clip_with_mouse(page, "A", 0.8)
    wait_for_script(page, "() => document.getElementById('seq-A').value > 0")
    assert outbox_size(page) == 3  # A's start, end and slider: none reached the server
    page.reload()  # still lost ...
    # ... the reloaded page shows what the participant did, from its outbox.
    expect(page.locator("#value-A")).to_have_text(f"Rating: {value_a}")
    expect(page.get_by_label("Clip A rating")).to_be_enabled()
    page.unroute(REPORTS)  # ... until the network is back: the retries deliver them
    wait_for_empty_outbox(page)
    for letter in "BCD":
        watch_clip_with_mouse(page, letter)
    values = {"A": value_a} | {x: rate_clip_with_mouse(page, x, 0.3) for x in "BCD"}
    submit_and_wait(page)
    expect(page.locator("#progress")).to_have_text("Phrase 2 / 3")
    assert stored_scores(Participant.objects.get()) == {(1, x): v for x, v in values.items()}


def test_a_reload_after_a_clips_end_arrived_but_its_start_did_not_shows_it_played(
    page, live_server, survey
):
    """The server has the end of clip A's play but not its start (lost, still in the outbox): the
    reloaded page still shows A played, and the start's retry lets the page be taken."""
    open_survey(page, live_server, survey)
    consent_and_start_with_mouse(page)

    def lose_starts(route):
        if "event=start" in (route.request.post_data or ""):
            route.abort("connectionreset")
        else:
            route.continue_()

    page.route(REPORTS, lose_starts)
    watch_clip_with_mouse(page, "A")
    wait_for_script(page, f"() => ({OUTBOX_SIZE})() === 1")  # only the start is left
    page.reload()
    expect(page.get_by_label("Clip A rating")).to_be_enabled()
    page.unroute(REPORTS)
    wait_for_empty_outbox(page)
    values = {"A": rate_clip_with_mouse(page, "A", 0.7)}
    for letter in "BCD":
        watch_clip_with_mouse(page, letter)
        values[letter] = rate_clip_with_mouse(page, letter, 0.3)
    submit_and_wait(page)
    expect(page.locator("#progress")).to_have_text("Phrase 2 / 3")
    assert stored_scores(Participant.objects.get()) == {(1, x): v for x, v in values.items()}
