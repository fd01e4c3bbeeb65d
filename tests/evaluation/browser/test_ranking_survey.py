"""The ranking design in Chromium: a participant takes it to its end page with the keyboard
alone (Tab, Space, the arrow keys; each clip's ranks a named radio group), with axe-core's check
of its pages; ranks given twice are refused with the page kept as chosen; a reload keeps them."""

import io

import pytest
from playwright.sync_api import expect

from django.core.management import call_command

from evaluation.analysis.population import Population
from evaluation.models import Participant, Rating, Response
from tests.evaluation.browser.conftest import FIRST_PK
from tests.evaluation.browser.survey_steps import (
    LETTERS,
    clip_state,
    open_survey,
    tab_to,
    wait_for_empty_outbox,
)
from tests.evaluation.browser.test_accessibility import AXE, violations
from tests.evaluation.factories import build_experiment

pytestmark = [pytest.mark.browser, pytest.mark.slow, pytest.mark.engine_independent]


@pytest.fixture
def ranking(transactional_db, clips, live_server):
    """An open ranking experiment of two phrases, four conditions each (four clips a page)."""
    return build_experiment(
        clips, phrase_count=2, first_pk=FIRST_PK, design="ranking",
        completion_url="https://app.prolific.com/submissions/complete?cc={code}",
    )  # fmt: skip


def consent_and_start_with_keyboard(page, found: dict | None = None) -> None:
    """Consent and start; ``found`` gets axe-core's findings on the instructions page."""
    tab_to(page, "#consent")
    page.keyboard.press("Space")
    tab_to(page, "button[type=submit]")
    page.keyboard.press("Enter")
    page.wait_for_url("**/p/**")
    if found is not None:
        found["instructions"] = violations(page)
    tab_to(page, "button[type=submit]")
    page.keyboard.press("Enter")
    expect(page.locator("#progress")).to_contain_text("Page 1 /")


def play_with_keyboard(page, letter: str) -> None:
    tab_to(page, f"#play-{letter}")
    page.keyboard.press("Space")
    try:
        page.locator(f"input[name=score_{letter}]:enabled").first.wait_for()
    except Exception:
        raise AssertionError(f"clip {letter} never ended: {clip_state(page, letter)}") from None


def rank_with_keyboard(page, letter: str, rank: int) -> None:
    """Tab into clip ``letter``'s rank group and choose ``rank``: Tab lands on its chosen radio
    (or its first, 1, which Space chooses); the arrow keys move to the next or previous rank
    and choose it."""
    tab_to(page, f"input[name=score_{letter}]")
    if not page.evaluate("() => document.activeElement.checked"):
        page.keyboard.press("Space")
    now = int(page.evaluate("() => document.activeElement.value"))
    for _ in range(abs(rank - now)):
        page.keyboard.press("ArrowDown" if rank > now else "ArrowUp")
    expect(page.locator(f"input[name=score_{letter}][value='{rank}']")).to_be_checked()


def stored_ranks(position: int) -> list[int]:
    """The ranks stored for page ``position``, by its clip letters (A, B, ...)."""
    person = Participant.objects.get()
    letters = {clip.pk: x for x, clip in person.clips_at(position)}
    ratings = Rating.objects.filter(response__position=position)
    return [r.score for r in sorted(ratings, key=lambda r: letters[r.stimulus_id])]


def test_a_participant_ranks_every_page_with_the_keyboard_alone(page, live_server, ranking):
    assert AXE.exists(), f"{AXE} is missing: run `npm ci --no-audit --no-fund` (make test does)"
    found = {}
    open_survey(page, live_server, ranking, "?PROLIFIC_PID=rank-1&STUDY_ID=s&SESSION_ID=x")
    found["consent"] = violations(page)
    consent_and_start_with_keyboard(page, found)
    found["page, before playing"] = violations(page)
    submit = page.locator("#submit")
    chosen = {1: [2, 4, 1, 3], 2: [1, 2, 3, 4]}
    for position, ranks in chosen.items():
        expect(page.locator("#progress")).to_have_text(f"Page {position} / 2")
        letters = page.eval_on_selector_all(".clip", "cs => cs.map(c => c.dataset.letter)")
        assert letters == LETTERS
        expect(
            page.get_by_role("group", name="Clip A rank").get_by_label("1 (best)")
        ).to_be_disabled()
        for letter in LETTERS:
            play_with_keyboard(page, letter)
        expect(submit).to_be_disabled()  # played, not ranked
        expect(page.locator("#submit-hint")).to_have_text(
            "Every clip has been played. Give each one a different rank to enable Submit."
        )
        for letter, rank in zip(LETTERS, ranks, strict=True):
            rank_with_keyboard(page, letter, rank)
        expect(submit).to_be_enabled()
        expect(page.locator("#submit-hint")).to_contain_text("played and ranked")
        if position == 1:
            found["page, ranked"] = violations(page)
        tab_to(page, "#submit")
        with page.expect_navigation():
            page.keyboard.press("Enter")
        assert stored_ranks(position) == ranks
    assert found == {name: [] for name in found}
    person = Participant.objects.get(prolific_pid="rank-1")
    expect(page.locator("#completion-code")).to_have_text(person.completion_code)
    assert person.is_complete and Response.objects.count() == 2
    assert all(r.play_count == 1 for r in Rating.objects.all())
    # A simulated participant is stored by the same functions: the same rows, apart from values.
    call_command("simulate_participants", ranking.slug, "--n", "1", stdout=io.StringIO())
    rows = ranking.design_kind.rows(ranking, Population(simulated=True))
    by_person = {}
    for row in rows:
        by_person.setdefault(row["simulated"], []).append(row)
    people, simulated = by_person[False], by_person[True]
    assert [sorted(r) for r in people] == [sorted(r) for r in simulated]
    assert [r["position"] for r in people] == [r["position"] for r in simulated]
    for who in Participant.objects.all():
        assert who.page_views.count() == 2
        assert sum(v.clip_events.count() for v in who.page_views.all()) == 2 * 4 * 2
        assert sum(v.slider_values.count() for v in who.page_views.all()) == 2 * 4


def test_a_rank_given_twice_is_refused_the_page_kept_and_a_reload_keeps_the_ranks(
    page, live_server, ranking
):
    open_survey(page, live_server, ranking)
    consent_and_start_with_keyboard(page)
    for letter in LETTERS:
        play_with_keyboard(page, letter)
    for letter, rank in zip(LETTERS, [1, 1, 2, 3], strict=True):
        rank_with_keyboard(page, letter, rank)
    wait_for_empty_outbox(page)
    with page.expect_navigation():
        page.locator("#submit").click()
    expect(page.get_by_role("alert")).to_contain_text(
        "Give each clip a different rank, 1 (best) to 4 (worst): rank 1 is given to clips A "
        "and B; no clip is ranked 4."
    )
    expect(page.locator("#progress")).to_have_text("Page 1 / 2")
    assert Response.objects.count() == Rating.objects.count() == 0
    expect(page.locator("input[type=radio]:checked")).to_have_count(4)
    expect(page.locator("input[name=score_B][value='1']")).to_be_checked()
    rank_with_keyboard(page, "B", 4)
    wait_for_empty_outbox(page)
    page.evaluate("() => sessionStorage.clear()")
    page.reload()  # the server's record alone shows the ranks
    for letter, rank in zip(LETTERS, [1, 4, 2, 3], strict=True):
        expect(page.locator(f"input[name=score_{letter}][value='{rank}']")).to_be_checked()
    with page.expect_navigation():
        page.locator("#submit").click()
    expect(page.locator("#progress")).to_have_text("Page 2 / 2")
    assert stored_ranks(1) == [1, 4, 2, 3]
