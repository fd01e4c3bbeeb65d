"""/p/<code>/page/<n>/clips/<letter>/: the page's script reports plays and slider values, and the
server times them with its own clock."""

import re

import pytest

from django.test import Client
from django.utils import timezone

from evaluation.models import ClipEvent, Experiment, PageView, Participant, SliderValue
from tests.evaluation.factories import watch_and_rate


@pytest.fixture
def shown(client, participant):
    """``participant`` with page 1 on show (first shown by a GET, as a browser would)."""
    client.get(participant.get_absolute_url())
    return participant


def report(client, participant, letter="A", position=1, **fields):
    return client.post(f"/p/{participant.code}/page/{position}/clips/{letter}/", fields)


def stimulus_of(participant, letter, position=1):
    return dict(participant.clips_at(position))[letter]


def test_it_records_a_plays_start_and_end_at_the_servers_time(client, shown):
    before = timezone.now()
    assert report(client, shown, "B", event="start", play=1).status_code == 204
    assert report(client, shown, "B", event="end", play=1, at="1999-01-01").status_code == 204
    events = ClipEvent.objects.filter(stimulus=stimulus_of(shown, "B")).order_by("at")
    assert [(e.kind, e.play) for e in events] == [("start", 1), ("end", 1)]
    assert all(before <= e.at <= timezone.now() for e in events)
    assert events[0].page_view == PageView.objects.get(participant=shown, position=1)


def test_it_keeps_the_last_slider_value(client, shown):
    report(client, shown, "C", event="slider", value=20)
    assert report(client, shown, "C", event="slider", value=73).status_code == 204
    (kept,) = SliderValue.objects.all()
    assert kept.stimulus == stimulus_of(shown, "C") and kept.value == 73


def test_a_repeated_report_is_timed_once(client, shown):
    for _ in range(3):
        report(client, shown, "A", event="start", play=1)
    first = ClipEvent.objects.get().at
    report(client, shown, "A", event="start", play=1)
    report(client, shown, "A", event="end", play=1)
    report(client, shown, "A", event="end", play=1)
    assert ClipEvent.objects.count() == 2 and ClipEvent.objects.get(kind="start").at == first
    record = PageView.objects.get().record(shown.clips_at(1))
    assert record.clips[[x for x, _ in shown.clips_at(1)].index("A")].play_count == 1


@pytest.mark.parametrize(
    "fields, message",
    [
        ({"event": "jump", "play": 1}, "Select a valid choice"),
        ({"event": "start"}, "needs its number"),
        ({"event": "end", "play": 0}, "greater than or equal to 1"),
        ({"event": "slider"}, "needs its value"),
        ({"event": "slider", "value": 101}, "less than or equal to 100"),
    ],
)
def test_a_report_that_makes_no_sense_is_400(client, shown, fields, message):
    response = report(client, shown, "A", **fields)
    assert response.status_code == 400 and message in response.content.decode()
    assert ClipEvent.objects.count() == 0 and SliderValue.objects.count() == 0


def test_a_letter_not_on_the_page_is_404(client, shown):
    assert report(client, shown, "E", event="start", play=1).status_code == 404


@pytest.mark.parametrize("position", [0, 2, 3, 99])
def test_only_the_page_on_show_takes_reports(client, shown, position):
    assert report(client, shown, position=position, event="start", play=1).status_code == 404


def test_a_page_not_yet_shown_takes_no_reports(client, participant):
    assert report(client, participant, event="start", play=1).status_code == 404


def test_a_submitted_page_takes_no_more_reports(client, participant):
    client.post(f"/p/{participant.code}/page/1/", watch_and_rate(participant, 1))
    assert report(client, participant, position=1, event="start", play=2).status_code == 404
    assert report(client, participant, position=1, event="slider", value=1).status_code == 404


def test_another_participants_page_on_show_is_not_this_ones(client, shown, experiment):
    other = Participant.enrol(experiment, {}, "ua")
    Participant.objects.filter(pk=other.pk).update(instructions_read_at=timezone.now())
    assert report(client, other, event="start", play=1).status_code == 404  # never shown to them
    assert not ClipEvent.objects.exists()


def test_a_report_needs_the_pages_form_token(shown):
    strict = Client(enforce_csrf_checks=True)
    page = strict.get(shown.get_absolute_url()).content.decode()
    token = re.search(r'name="csrfmiddlewaretoken" value="([^"]+)"', page).group(1)
    url = f"/p/{shown.code}/page/1/clips/A/"
    assert strict.post(url, {"event": "start", "play": 1}).status_code == 403
    data = {"event": "start", "play": 1, "csrfmiddlewaretoken": token}
    assert strict.post(url, data).status_code == 204


def test_a_closed_experiment_takes_no_reports(client, shown):
    Experiment.objects.filter(pk=shown.experiment_id).update(status="closed")
    assert report(client, shown, event="start", play=1).status_code == 410


def test_a_bad_code_is_404(client, db):
    assert (
        client.post("/p/nobody/page/1/clips/A/", {"event": "start", "play": 1}).status_code == 404
    )


def test_the_wrong_method_is_405(client, shown):
    assert client.get(f"/p/{shown.code}/page/1/clips/A/").status_code == 405


@pytest.mark.parametrize("position", ["0", "32768", "99999999999", "9" * 30])
def test_a_position_no_page_can_have_is_404(client, shown, position):
    response = report(client, shown, "A", position=position, event="start", play=1)
    assert response.status_code == 404
