"""/p/<code>/page/<n>/clips/<letter>/: the page's script reports plays and slider values, each
numbered and with the browser's measurements; the server notes when each first arrived, and the
record is the same whatever order, how often and how late the reports arrive."""

import random
import re
from datetime import timedelta

import pytest

from django.test import Client
from django.utils import timezone

from evaluation import actions
from evaluation.models import ClipEvent, Experiment, PageView, Participant, SliderValue
from tests.evaluation.factories import build_experiment, honest_reports, post_report, watch_and_rate

START = {"event": "start", "play": 1, "seq": 1, "client_ms": 1.7e12}
END = {"event": "end", "play": 1, "seq": 2, "client_ms": 1.7e12 + 1100, "covered_s": 1.0}


@pytest.fixture
def shown(client, participant):
    """``participant`` with page 1 on show (first shown by a GET, as a browser would)."""
    client.get(participant.get_absolute_url())
    return participant


def report(client, participant, letter="A", position=1, **fields):
    return post_report(client, participant, letter, fields, position)


def stimulus_of(participant, letter, position=1):
    return dict(participant.clips_at(position))[letter]


def test_it_records_a_plays_start_and_end_with_the_browsers_account(client, shown):
    before = timezone.now()
    assert report(client, shown, "B", **START).status_code == 204
    assert report(client, shown, "B", **END, at="1999-01-01").status_code == 204
    events = ClipEvent.objects.filter(stimulus=stimulus_of(shown, "B")).order_by("seq")
    assert [(e.kind, e.play, e.seq, e.client_ms, e.covered_s) for e in events] == [
        ("start", 1, 1, 1.7e12, None),
        ("end", 1, 2, 1.7e12 + 1100, 1.0),
    ]
    assert all(before <= e.at <= timezone.now() for e in events)
    assert events[0].page_view == PageView.objects.get(participant=shown, position=1)


def test_it_keeps_the_slider_value_reported_last_by_the_page(client, shown):
    report(client, shown, "C", event="slider", value=20, seq=1)
    assert report(client, shown, "C", event="slider", value=73, seq=2).status_code == 204
    (kept,) = SliderValue.objects.all()
    assert (kept.stimulus, kept.value, kept.seq) == (stimulus_of(shown, "C"), 73, 2)


def test_an_older_slider_value_arriving_last_does_not_replace_a_newer_one(client, shown):
    report(client, shown, "C", event="slider", value=30, seq=7)
    assert report(client, shown, "C", event="slider", value=80, seq=5).status_code == 204
    assert SliderValue.objects.get().value == 30
    page = client.get(shown.get_absolute_url()).content.decode()
    assert 'name="seq_C" value="7"' in page and "Rating: 30" in page


def test_a_repeated_report_is_timed_once(client, shown):
    for _ in range(3):
        report(client, shown, "A", **START)
    first = ClipEvent.objects.get().at
    report(client, shown, "A", **START)
    report(client, shown, "A", **END)
    report(client, shown, "A", **END | {"client_ms": 1.7e12 + 9000})  # a replay, altered
    assert ClipEvent.objects.count() == 2 and ClipEvent.objects.get(kind="start").at == first
    assert ClipEvent.objects.get(kind="end").client_ms == 1.7e12 + 1100
    record = PageView.objects.get().record(shown.clips_at(1))
    assert record.clips[[x for x, _ in shown.clips_at(1)].index("A")].play_count == 1


def recorded(participant) -> tuple:
    """The page's record without its arrival times: what the browser's account says."""
    page = PageView.objects.get(participant=participant, position=1).record(participant.clips_at(1))
    strip = lambda events: {n: (e.seq, e.client_s, e.covered_s) for n, e in events.items()}  # noqa: E731
    return tuple(
        (c.letter, strip(c.starts), strip(c.ends), c.slider, c.slider_seq) for c in page.clips
    )


@pytest.mark.parametrize("shuffle_seed", [1, 2, 3])
def test_reports_out_of_order_duplicated_or_replayed_give_the_same_record(
    client, experiment, shuffle_seed
):
    people = []
    for _ in range(2):
        person = actions.enrol(experiment, {}, "pytest")
        Participant.objects.filter(pk=person.pk).update(instructions_read_at=timezone.now())
        client.get(person.get_absolute_url())
        people.append(person)
    in_order, scrambled = people
    reports = honest_reports(in_order, scores=[10, 20, 30, 40])
    for letter, fields in reports:
        assert post_report(client, in_order, letter, fields).status_code == 204
    mixed = honest_reports(scrambled, scores=[10, 20, 30, 40])
    rng = random.Random(shuffle_seed)
    mixed = mixed + rng.sample(mixed, 5)  # retried reports
    rng.shuffle(mixed)
    mixed += mixed[:3]  # replayed after everything
    for letter, fields in mixed:
        assert post_report(client, scrambled, letter, fields).status_code == 204
    assert recorded(in_order) == recorded(scrambled)
    for person in people:  # and both pages count
        view = PageView.objects.get(participant=person, position=1)
        view.first_shown_at -= timedelta(minutes=5)
        view.save()
    assert all(all(p.page_views.get().record(p.clips_at(1)).viewed().values()) for p in people)


@pytest.mark.parametrize(
    "fields, message",
    [
        ({"event": "jump", "play": 1, "seq": 1}, "Select a valid choice"),
        ({"event": "start", "seq": 1, "client_ms": 1}, "needs its number"),
        ({"event": "start", "play": 1, "seq": 1}, "needs the browser&#x27;s time"),
        ({"event": "end", "play": 1, "seq": 1, "client_ms": 1}, "played ranges cover"),
        ({"event": "end", "play": 0, "seq": 1, "client_ms": 1, "covered_s": 1}, "greater than or equal to 1"),
        ({"event": "start", "play": 1, "seq": 1, "client_ms": "nan"}, "client_ms"),
        ({"event": "start", "play": 1, "seq": 1, "client_ms": "inf"}, "client_ms"),
        ({"event": "slider", "value": 5}, "seq: This field is required"),
        ({"event": "slider", "value": 5, "seq": 0}, "greater than or equal to 1"),
        ({"event": "slider", "seq": 1}, "needs its value"),
        ({"event": "slider", "value": 101, "seq": 1}, "less than or equal to 100"),
    ],
)  # fmt: skip
def test_a_report_that_makes_no_sense_is_400(client, shown, fields, message):
    response = report(client, shown, "A", **fields)
    assert response.status_code == 400 and message in response.content.decode()
    assert ClipEvent.objects.count() == 0 and SliderValue.objects.count() == 0


def test_a_letter_not_on_the_page_is_404(client, shown):
    assert report(client, shown, "E", **START).status_code == 404


@pytest.mark.parametrize("position", [0, 2, 3, 99])
def test_only_the_page_on_show_takes_reports(client, shown, position):
    assert report(client, shown, position=position, **START).status_code == 404


def test_a_page_not_yet_shown_takes_no_reports(client, participant):
    assert report(client, participant, **START).status_code == 404


def test_a_submitted_page_takes_no_more_reports(client, participant):
    client.post(f"/p/{participant.code}/page/1/", watch_and_rate(participant, 1))
    assert report(client, participant, position=1, **START | {"play": 2}).status_code == 404
    assert (
        report(client, participant, position=1, event="slider", value=1, seq=9).status_code == 404
    )


def test_another_participants_page_on_show_is_not_this_ones(client, shown, experiment):
    other = actions.enrol(experiment, {}, "ua")
    Participant.objects.filter(pk=other.pk).update(instructions_read_at=timezone.now())
    assert report(client, other, **START).status_code == 404  # never shown to them
    assert not ClipEvent.objects.exists()


def test_a_report_needs_the_pages_form_token(shown):
    strict = Client(enforce_csrf_checks=True)
    page = strict.get(shown.get_absolute_url()).content.decode()
    token = re.search(r'name="csrfmiddlewaretoken" value="([^"]+)"', page).group(1)
    url = f"/p/{shown.code}/page/1/clips/A/"
    assert strict.post(url, START).status_code == 403
    assert strict.post(url, START | {"csrfmiddlewaretoken": token}).status_code == 204


def test_a_closed_experiment_takes_no_reports(client, shown):
    Experiment.objects.filter(pk=shown.experiment_id).update(status="closed")
    assert report(client, shown, **START).status_code == 410


def test_a_bad_code_is_404(client, db):
    assert client.post("/p/nobody/page/1/clips/A/", START).status_code == 404


def test_the_wrong_method_is_405(client, shown):
    assert client.get(f"/p/{shown.code}/page/1/clips/A/").status_code == 405


@pytest.mark.parametrize("position", ["0", "32768", "99999999999", "9" * 30])
def test_a_position_no_page_can_have_is_404(client, shown, position):
    response = report(client, shown, "A", position=position, **START)
    assert response.status_code == 404


@pytest.fixture
def acr_shown(client, db, clips):
    """A participant of a single-stimulus (ACR) experiment with page 1 on show."""
    experiment = build_experiment(clips, phrase_count=1, design="acr")
    person = actions.enrol(experiment, {}, "pytest")
    Participant.objects.filter(pk=person.pk).update(instructions_read_at=timezone.now())
    client.get(person.get_absolute_url())
    return person


def test_a_single_stimulus_category_reported_is_shown_chosen_on_a_reload(client, acr_shown):
    assert report(client, acr_shown, "A", event="slider", value=2, seq=3).status_code == 204
    assert report(client, acr_shown, "A", event="slider", value=4, seq=4).status_code == 204
    page = client.get(acr_shown.get_absolute_url()).content.decode()
    assert re.findall(r'name="score_A" value="(\d)" checked', page) == ["4"]
    assert 'name="seq_A" value="4"' in page and "Rated" in page


@pytest.mark.parametrize("value", [0, 6, 100])
def test_a_single_stimulus_report_off_its_five_categories_is_400(client, acr_shown, value):
    response = report(client, acr_shown, "A", event="slider", value=value, seq=1)
    assert (
        response.status_code == 400
        and "a rating on this page is 1 to 5" in response.content.decode()
    )
    assert SliderValue.objects.count() == 0
