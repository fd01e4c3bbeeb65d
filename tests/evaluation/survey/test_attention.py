"""Attention checks: one more clip on a page drawn per participant, played and set like the
others, its answer stored apart from the ratings and judged against the experiment's tolerance."""

import csv
import io

import pytest

from django.db.models import ProtectedError
from django.utils import timezone

from evaluation import actions
from evaluation.clips.attention_checks import add_check
from evaluation.designs.base import attention_pages
from evaluation.models import (
    AttentionAnswer,
    AttentionCheck,
    ClipEvent,
    Participant,
    Rating,
    Stimulus,
)
from evaluation.results import downloads
from tests.evaluation.factories import build_experiment, finish_participants, watch_and_rate


def check_page(participant) -> int:
    (position,) = [int(p) for p in participant.attention_pages]
    return position


def check_letter(participant, position) -> str:
    (letter,) = [x for x, clip in participant.clips_at(position) if not isinstance(clip, Stimulus)]
    return letter


@pytest.fixture
def checked(db, clips, media_root):
    """An open experiment of 3 phrases with one attention check asking for 20, added as
    ``manage.py add_attention_checks`` adds one (a clip per phrase, padded with its clips)."""
    experiment = build_experiment(clips, phrase_count=3)
    add_check(experiment, 20, {kind: clips[kind] for kind in ("mp4", "webm", "poster")})
    return experiment


@pytest.fixture
def person(checked):
    enrolled = actions.enrol(checked, {}, "pytest")
    enrolled.instructions_read_at = timezone.now()
    enrolled.save()
    return enrolled


# --- placement (pure) ---------------------------------------------------------------------------


def test_placement_is_the_same_for_the_same_seed():
    assert attention_pages(7, 9, [3, 5]) == attention_pages(7, 9, [5, 3])


@pytest.mark.parametrize("seed", range(20))
def test_each_check_lands_on_its_own_page(seed):
    placed = attention_pages(seed, 9, [11, 12])
    assert sorted(placed.values()) == [11, 12] and len(set(placed)) == 2
    assert all(1 <= int(position) <= 9 for position in placed)


def test_more_checks_than_pages_fill_every_page_once():
    placed = attention_pages(1, 2, [1, 2, 3])
    assert sorted(placed) == ["1", "2"] and len(set(placed.values())) == 2


def test_the_pages_differ_between_seeds():
    assert len({tuple(attention_pages(seed, 9, [1])) for seed in range(40)}) > 3


def test_no_checks_place_nothing():
    assert attention_pages(1, 9, []) == {}


# --- the survey ---------------------------------------------------------------------------------


def test_exactly_one_page_has_one_more_letter_and_a_reload_shows_the_same(person):
    sizes = {p: len(person.clips_at(p)) for p in range(1, person.page_count + 1)}
    position = check_page(person)
    assert sizes[position] == 5 and all(n == 4 for p, n in sizes.items() if p != position)
    again = Participant.objects.get(pk=person.pk)
    assert [(x, c.token) for x, c in again.clips_at(position)] == [
        (x, c.token) for x, c in person.clips_at(position)
    ]


def test_the_check_shows_and_serves_like_any_clip(client, person):
    position = check_page(person)
    person.pages_done = position - 1
    person.save()
    page = client.get(person.get_absolute_url()).content.decode()
    letter = check_letter(person, position)
    check = dict(person.clips_at(position))[letter]
    stimulus = person.clips_at(position)[0 if letter != "A" else 1][1]
    assert len(check.token) == len(stimulus.token)
    for kind in ("mp4", "webm", "png"):
        assert f"/m/{check.token}.{kind}" in page
        media = client.get(f"/m/{check.token}.{kind}")
        assert media.status_code == 200 and "Content-Disposition" not in media
    assert f'id="score-{letter}"' in page and "instructed" not in page


def test_the_pages_script_reports_the_checks_plays_and_slider(client, person):
    position = skip_to_check(client, person)
    client.get(person.get_absolute_url())
    letter = check_letter(person, position)
    url = f"/p/{person.code}/page/{position}/clips/{letter}/"
    start = {"event": "start", "play": 1, "seq": 1, "client_ms": 1.7e12}
    assert client.post(url, start).status_code == 204
    assert client.post(url, {"event": "slider", "value": 20, "seq": 2}).status_code == 204
    view = person.page_views.get(position=position)
    assert view.clip_events.get().attention_check.instructed_score == 20
    assert view.slider_values.get().value == 20


def submit(client, participant, position, data):
    return client.post(f"/p/{participant.code}/page/{position}/", data)


def skip_to_check(client, person) -> int:
    position = check_page(person)
    for p in range(1, position):
        assert submit(client, person, p, watch_and_rate(person, p)).status_code == 302
    return position


def test_a_page_with_a_check_is_stored_only_with_the_check_played(client, person):
    position = skip_to_check(client, person)
    letter = check_letter(person, position)
    data = watch_and_rate(person, position)
    ClipEvent.objects.filter(attention_check__isnull=False, kind="end").delete()
    response = submit(client, person, position, data)
    assert response.status_code == 400
    assert f"Clip {letter}: the server has no record of this clip" in response.content.decode()
    assert not AttentionAnswer.objects.exists()


def test_a_page_with_a_check_is_stored_only_with_its_slider_set(client, person):
    position = skip_to_check(client, person)
    letter = check_letter(person, position)
    data = watch_and_rate(person, position)
    person.page_views.get(position=position).slider_values.filter(
        attention_check__isnull=False
    ).delete()
    response = submit(client, person, position, data)
    assert response.status_code == 400
    assert f"Clip {letter}: please rate it" in response.content.decode()


def test_the_answer_is_stored_apart_from_the_ratings(client, person):
    position = skip_to_check(client, person)
    letters = [x for x, _ in person.clips_at(position)]
    scores = [30 + i for i in range(5)]
    data = watch_and_rate(person, position, scores)
    assert submit(client, person, position, data).status_code == 302
    answer = AttentionAnswer.objects.get()
    assert answer.score == scores[letters.index(check_letter(person, position))]
    assert answer.play_count == 1 and answer.response.position == position
    assert Rating.objects.filter(response=answer.response).count() == 4


def test_rating_rows_keep_the_letters_of_a_page_with_a_check(client, checked):
    (person,) = finish_participants(client, checked, 1)
    position = check_page(person)
    shown = {c.pk: x for x, c in person.clips_at(position) if isinstance(c, Stimulus)}
    rows = [r for r in checked.rating_rows() if r["position"] == position]
    ratings = {r.stimulus_id: r.score for r in Rating.objects.filter(response__position=position)}
    assert len(rows) == 4
    by_letter = {row["letter"]: row["score"] for row in rows}
    assert by_letter == {shown[pk]: score for pk, score in ratings.items()}


def answered(client, experiment, answers) -> list[Participant]:
    """Participants who finish ``experiment`` and answer its single check with ``answers``."""
    people = finish_participants(client, experiment, len(answers))
    for person, score in zip(people, answers, strict=True):
        AttentionAnswer.objects.filter(response__participant=person).update(score=score)
    return people


@pytest.mark.parametrize(("answer", "passed"), [(30, True), (10, True), (31, False), (9, False)])
@pytest.mark.slow  # over 1.5 s: not in make test-quick
def test_an_answer_exactly_the_tolerance_away_passes(client, checked, answer, passed):
    checked.screen_attention = True
    checked.save()
    people = answered(client, checked, [20, answer])
    report = downloads.report(checked, figures=False)
    verdict = "passed" if passed else "failed"
    assert report.attention[people[1].code] == f"{verdict}: answered {answer}, instructed 20"
    assert (people[1].code in report.excluded) is not passed
    assert people[0].code not in report.excluded


@pytest.mark.slow  # over 1.5 s: not in make test-quick
def test_failures_are_excluded_only_with_the_switch_on(client, checked):
    people = answered(client, checked, [20, 50, 22])
    assert downloads.report(checked, figures=False).excluded == {}
    checked.screen_attention = True
    checked.save()
    report = downloads.report(checked, figures=False)
    assert list(report.excluded) == [people[1].code]
    assert report.excluded[people[1].code][0]["rule"] == "attention check"
    assert any("attention check" in rule for rule in report.rules)


def test_the_exports_say_passed_or_failed_with_the_answer(client, checked):
    people = answered(client, checked, [25, 50])
    text = downloads.export(checked, "csv").text
    by_participant = {row["participant"]: row for row in csv.DictReader(io.StringIO(text))}
    assert by_participant[people[0].code]["attention_check"] == "passed: answered 25, instructed 20"
    assert by_participant[people[1].code]["attention_check"] == "failed: answered 50, instructed 20"
    assert by_participant[people[1].code]["excluded"] == "False"


@pytest.mark.slow  # over 1.5 s: not in make test-quick
def test_the_report_page_lists_the_answers_and_the_switch(client, staff, checked):
    people = answered(client, checked, [25, 50])
    checked.owner = staff
    checked.save()
    client.force_login(staff)
    page = client.get(f"/staff/experiments/{checked.slug}/report/").content.decode()
    assert 'id="attention"' in page and "failed: answered 50, instructed 20" in page
    assert people[1].code in page and 'name="attention"' in page


def test_the_admin_pages_show_checks_and_answers(client, django_user_model, checked):
    (person,) = finish_participants(client, checked, 1)
    admin = django_user_model.objects.create_superuser("boss", password="pw")
    client.force_login(admin)
    page = client.get(f"/admin/evaluation/experiment/{checked.pk}/change/")
    assert page.status_code == 200 and checked.attention_checks.get().token in page.content.decode()
    answer = AttentionAnswer.objects.get()
    assert client.get(f"/admin/evaluation/response/{answer.response_id}/change/").status_code == 200
    view = person.page_views.get(position=answer.response.position)
    assert client.get(f"/admin/evaluation/pageview/{view.pk}/change/").status_code == 200


def test_answers_protect_their_check_as_ratings_protect_stimuli(client, checked):
    finish_participants(client, checked, 1)
    with pytest.raises(ProtectedError):
        checked.attention_checks.get().delete()


def test_an_experiment_without_answers_deletes_its_checks(checked):
    checked.delete()
    assert not AttentionCheck.objects.exists()


def test_a_check_deleted_before_its_page_is_left_out(person):
    position = check_page(person)
    AttentionCheck.objects.all().delete()
    assert len(person.clips_at(position)) == 4


def test_captions_are_off_by_default_and_served_for_no_clip(client, person):
    position = check_page(person)
    person.pages_done = position - 1
    person.save()
    page = client.get(person.get_absolute_url()).content.decode()
    assert "<track" not in page
    for _, clip in person.clips_at(position):
        assert client.get(f"/m/{clip.token}.vtt").status_code == 404


def test_with_captions_every_clip_of_a_page_has_a_track_of_one_size(client, person):
    person.experiment.captions = True
    person.experiment.save()
    position = check_page(person)
    person.pages_done = position - 1
    person.save()
    clips = person.clips_at(position)
    letter = check_letter(person, position)
    phrase = next(c for x, c in clips if x != letter).phrase
    phrase.timings = [
        ["Good", 0.12, 0.4],
        ["morning", 0.45, 0.9],
        ["&", 1.0, 1.1],
        ["tea", 1.2, 1.5],
    ]
    phrase.save()
    page = client.get(person.get_absolute_url()).content.decode()
    assert page.count('<track kind="captions"') == len(clips)
    tracks = {}
    for x, clip in clips:
        assert f"/m/{clip.token}.vtt" in page
        answer = client.get(f"/m/{clip.token}.vtt")
        assert answer.status_code == 200 and answer["Content-Type"] == "text/vtt; charset=utf-8"
        tracks[x] = answer.content.decode()
    assert len({len(t.encode()) for t in tracks.values()}) == 1  # no size sets a clip apart
    assert "Set this slider to 20" in tracks[letter]
    for x, track in tracks.items():
        if x != letter:
            assert track.startswith(
                "WEBVTT\n\n00:00:00.120 --> 00:00:01.500\nGood morning &amp; tea\n"
            )
