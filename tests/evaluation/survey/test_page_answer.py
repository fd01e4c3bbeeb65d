"""/p/<code>/page/<n>/answer/: a pair page's script reports each answer the participant chooses,
numbered in the page's one sequence of reports; the server keeps the one chosen last and shows it
chosen when the page is loaded again. Submit still stores the answer its form sends."""

import re

import pytest

from django.test import Client
from django.utils import timezone

from evaluation import actions
from evaluation.models import Experiment, PageView, PairAnswer, Participant
from tests.evaluation.factories import add_mismatched_twins, build_experiment, watch_and_rate


@pytest.fixture(params=["pairwise", "appropriateness"])
def pair_experiment(request, db, clips):
    """An open experiment of each design whose pages are two clips."""
    experiment = build_experiment(clips, phrase_count=2, design=request.param)
    if request.param == "appropriateness":
        add_mismatched_twins(experiment, clips)
    return experiment


def enrolled(experiment) -> Participant:
    person = actions.enrol(experiment, {}, "pytest")
    Participant.objects.filter(pk=person.pk).update(instructions_read_at=timezone.now())
    person.refresh_from_db()
    return person


@pytest.fixture
def shown(client, pair_experiment):
    """A participant of a pair design with page 1 on show (first shown by a GET)."""
    person = enrolled(pair_experiment)
    assert client.get(person.get_absolute_url()).status_code == 200
    return person


def report(client, participant, position=1, **fields):
    return client.post(f"/p/{participant.code}/page/{position}/answer/", fields)


def checked(page: str) -> list[str]:
    """The values of the pair question's radios that the page shows checked."""
    return re.findall(r'name="answer" value="(-?\d)" checked', page)


def page_view(participant) -> PageView:
    return PageView.objects.get(participant=participant, position=1)


def test_it_keeps_the_answer_chosen_last_and_a_reload_shows_it_chosen(client, shown):
    assert report(client, shown, answer=1, seq=3).status_code == 204
    assert report(client, shown, answer=-2, seq=4).status_code == 204
    view = page_view(shown)
    assert (view.answer, view.answer_seq) == (-2, 4) and view.answer_set_at is not None
    page = client.get(shown.get_absolute_url()).content.decode()
    assert checked(page) == ["-2"]
    # The page's script numbers its next report after the answer's.
    assert 'data-seq="4"' in page and 'data-answer-seq="4"' in page


def test_a_page_with_no_answer_reported_shows_none_chosen(client, shown):
    assert checked(client.get(shown.get_absolute_url()).content.decode()) == []
    assert page_view(shown).answer is None


def test_an_older_answer_arriving_last_does_not_replace_a_newer_one(client, shown):
    report(client, shown, answer=2, seq=9)
    assert report(client, shown, answer=0, seq=5).status_code == 204
    assert report(client, shown, answer=2, seq=9).status_code == 204  # a retry
    assert (page_view(shown).answer, page_view(shown).answer_seq) == (2, 9)
    assert checked(client.get(shown.get_absolute_url()).content.decode()) == ["2"]


def test_the_answer_stored_at_submit_is_the_forms(client, shown):
    report(client, shown, answer=2, seq=9)
    watch_and_rate(shown, 1)
    reply = client.post(f"/p/{shown.code}/page/1/", {"answer": "-1"})
    assert reply.status_code == 302 and PairAnswer.objects.get().answer == -1


def test_a_refused_submit_shows_the_answer_it_sent(client, shown):
    report(client, shown, answer=2, seq=9)
    reply = client.post(f"/p/{shown.code}/page/1/", {"answer": "-1"})  # no clip played
    assert reply.status_code == 400 and checked(reply.content.decode()) == ["-1"]
    reply = client.post(f"/p/{shown.code}/page/1/", {"answer": "7"})
    assert reply.status_code == 400 and checked(reply.content.decode()) == ["2"]


@pytest.mark.parametrize(
    "fields, message",
    [
        ({"seq": 1}, "answer: Please choose one of the five answers"),
        ({"answer": 3, "seq": 1}, "answer: Select a valid choice"),
        ({"answer": "1.0", "seq": 1}, "answer: Select a valid choice"),
        ({"answer": "", "seq": 1}, "answer: Please choose"),
        ({"answer": 1}, "seq: This field is required"),
        ({"answer": 1, "seq": 0}, "seq: Ensure this value is greater than or equal to 1"),
        ({"answer": 1, "seq": "x"}, "seq: Enter a whole number"),
        ({"answer": 1, "seq": 10**7}, "seq: Ensure this value is less than or equal to"),
    ],
)
def test_a_bad_report_is_400_and_stores_nothing(client, shown, fields, message):
    response = report(client, shown, **fields)
    assert response.status_code == 400 and message in response.content.decode()
    assert page_view(shown).answer is None


def test_an_answer_sent_twice_in_one_report_is_400(client, shown):
    response = client.post(f"/p/{shown.code}/page/1/answer/", "answer=1&answer=-1&seq=1",
                           content_type="application/x-www-form-urlencoded")  # fmt: skip
    assert response.status_code == 400 and "answer more than once" in response.content.decode()
    assert page_view(shown).answer is None


@pytest.mark.parametrize("design", ["mushra", "acr", "ranking"])
def test_a_page_that_asks_no_pair_question_takes_no_answer(client, db, clips, design):
    person = enrolled(build_experiment(clips, phrase_count=1, design=design))
    client.get(person.get_absolute_url())
    response = report(client, person, answer=1, seq=1)
    assert response.status_code == 400 and "no answer about a pair" in response.content.decode()
    assert page_view(person).answer is None


def test_a_bad_participant_code_is_404(client, db):
    assert client.post("/p/nobody/page/1/answer/", {"answer": 1, "seq": 1}).status_code == 404


def test_another_participants_page_is_not_this_ones(client, shown, pair_experiment):
    other = enrolled(pair_experiment)  # page 1 never shown to them
    assert report(client, other, answer=1, seq=1).status_code == 404
    assert not PageView.objects.filter(participant=other).exists()
    assert page_view(shown).answer is None


@pytest.mark.parametrize("position", [0, 2, 3, 99, 32768])
def test_only_the_page_on_show_takes_answers(client, shown, position):
    assert report(client, shown, position=position, answer=1, seq=1).status_code == 404


def test_a_submitted_page_takes_no_more_answers(client, shown):
    watch_and_rate(shown, 1)
    assert client.post(f"/p/{shown.code}/page/1/", {"answer": "1"}).status_code == 302
    assert report(client, shown, position=1, answer=-2, seq=99).status_code == 404
    assert page_view(shown).answer is None


def test_the_wrong_method_is_405(client, shown):
    assert client.get(f"/p/{shown.code}/page/1/answer/").status_code == 405
    assert client.put(f"/p/{shown.code}/page/1/answer/").status_code == 405


def test_a_closed_experiment_takes_no_answers(client, shown):
    Experiment.objects.filter(pk=shown.experiment_id).update(status="closed")
    assert report(client, shown, answer=1, seq=1).status_code == 410


def test_a_report_needs_the_pages_form_token(shown):
    strict = Client(enforce_csrf_checks=True)
    page = strict.get(shown.get_absolute_url()).content.decode()
    token = re.search(r'name="csrfmiddlewaretoken" value="([^"]+)"', page).group(1)
    url = f"/p/{shown.code}/page/1/answer/"
    assert strict.post(url, {"answer": 1, "seq": 1}).status_code == 403
    fields = {"answer": 1, "seq": 1, "csrfmiddlewaretoken": token}
    assert strict.post(url, fields).status_code == 204


def test_answers_count_against_the_participants_rate_limit(client, shown, settings):
    settings.PARTICIPANT_RATE_LIMIT = "5/h"  # an hour's window: no boundary falls inside a test
    statuses = [report(client, shown, answer=1, seq=seq).status_code for seq in range(1, 8)]
    assert statuses.count(429) >= 2 and 204 in statuses
    assert page_view(shown).answer_seq < 7  # the refused reports stored nothing
