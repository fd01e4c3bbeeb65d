"""/p/<code>/page/<n>/: storing one phrase page's ratings, once, when the server's record of the
page shows every clip played to its end and every slider set."""

from datetime import timedelta

import pytest

from evaluation.models import ClipEvent, Experiment, PageView, Rating, Response, SliderValue
from evaluation.survey.views import ALREADY_SUBMITTED
from tests.evaluation.factories import PLAY_SLACK_S, ratings_post, watch_and_rate

LETTERS = ["A", "B", "C", "D"]


def submit(client, participant, position, data):
    return client.post(f"/p/{participant.code}/page/{position}/", data)


def stimulus_of(participant, letter, position=1):
    return dict(participant.clips_at(position))[letter]


def test_it_stores_the_ratings_with_plays_and_times_from_the_servers_record(client, participant):
    data = watch_and_rate(participant, 1, [12, 87, 50, 0], plays=2, shown_s_ago=90)
    response = submit(client, participant, 1, data)
    assert response.status_code == 302 and response.url == participant.get_absolute_url()
    stored = Response.objects.get()
    assert stored.phrase_id == participant.phrase_order[0] and stored.position == 1
    assert stored.time_on_page_s == pytest.approx(90, abs=2)
    by_stimulus = {
        r.stimulus_id: (r.score, r.play_count, r.seconds_played) for r in stored.ratings.all()
    }
    expected = dict(zip([s.pk for _, s in participant.clips_at(1)], [12, 87, 50, 0], strict=True))
    assert by_stimulus == {
        pk: (score, 2, 2 * (1.0 + PLAY_SLACK_S)) for pk, score in expected.items()
    }
    participant.refresh_from_db()
    assert participant.pages_done == 1
    assert b"Phrase 2 / 3" in client.get(participant.get_absolute_url()).content


def test_what_the_submit_claims_about_plays_is_ignored(client, participant):
    data = watch_and_rate(participant, 1) | {"plays_A": 99, "seconds_A": 9999, "ended_A": "1"}
    assert submit(client, participant, 1, data).status_code == 302
    rating = Rating.objects.get(stimulus=stimulus_of(participant, "A"))
    assert rating.play_count == 1 and rating.seconds_played == pytest.approx(1.2)


def test_a_page_with_nothing_recorded_is_refused_and_nothing_stored(client, participant, caplog):
    client.get(participant.get_absolute_url())  # shown, then posted at once: the 0-second page
    with caplog.at_level("INFO", logger="evaluation.models.viewing"):
        response = submit(client, participant, 1, ratings_post(LETTERS))
    assert response.status_code == 400
    content = response.content.decode()
    for letter in LETTERS:
        assert f"Clip {letter}: the server has no record of this clip being played" in content
    assert Response.objects.count() == 0 and Rating.objects.count() == 0
    assert ClipEvent.objects.count() == 0 and SliderValue.objects.count() == 0
    # One line per refusal, naming the rule and nothing of the participant's.
    lines = [r.getMessage() for r in caplog.records if r.name == "evaluation.models.viewing"]
    assert [line.split(" request=")[0] for line in lines] == ["page refused rule=not_played"] * 4
    assert participant.code not in caplog.text


def test_a_page_posted_without_ever_being_shown_stores_nothing_at_all(client, participant):
    response = submit(client, participant, 1, ratings_post(LETTERS))
    assert response.status_code == 400 and b"has no record of this clip" in response.content
    assert Response.objects.count() == 0 and PageView.objects.count() == 0


def shift_end(participant, letter, by_ms):
    end = ClipEvent.objects.get(stimulus=stimulus_of(participant, letter), kind="end")
    end.client_ms += by_ms
    end.save()


def test_a_play_the_browser_measured_shorter_than_its_clip_is_not_a_viewing(client, participant):
    data = watch_and_rate(participant, 1)
    shift_end(participant, "B", -600)  # 1 s clip, 0.6 s measured: sped up
    response = submit(client, participant, 1, data)
    assert response.status_code == 400
    content = response.content.decode()
    assert "Clip B: your browser measured its play as 0.6 s of a 1.0 s clip" in content
    assert "Clip A:" not in content and Response.objects.count() == 0


def test_a_play_within_the_tolerance_counts(client, participant):
    data = watch_and_rate(participant, 1)
    shift_end(participant, "C", -(PLAY_SLACK_S + 0.19) * 1000)  # 0.81 s measured for 1 s
    assert submit(client, participant, 1, data).status_code == 302


def test_a_play_whose_end_arrived_before_the_clip_could_have_played_is_refused(client, participant):
    data = watch_and_rate(participant, 1, shown_s_ago=120)
    view = PageView.objects.get(participant=participant, position=1)
    ClipEvent.objects.filter(page_view=view).update(at=view.first_shown_at + timedelta(seconds=2))
    response = submit(client, participant, 1, data)
    assert response.status_code == 400
    # 2 s after the page was shown fits one 1 s clip (with its tolerance) and not two.
    assert response.content.decode().count("sooner after the page was shown") == 2


def test_a_rating_never_set_is_refused(client, participant):
    data = watch_and_rate(participant, 1)
    SliderValue.objects.filter(stimulus=stimulus_of(participant, "C")).delete()
    response = submit(client, participant, 1, data)
    assert response.status_code == 400
    assert "Clip C: please rate it: move its slider, or press its Keep button" in (
        response.content.decode()
    )
    assert Response.objects.count() == 0


def test_a_score_older_than_the_one_the_server_holds_is_refused(client, participant):
    data = watch_and_rate(participant, 1, [10, 20, 30, 40]) | {"score_D": 99, "seq_D": 1}
    response = submit(client, participant, 1, data)
    assert response.status_code == 400
    assert "Clip D: a newer rating (40) was set for this clip than the one sent (99)" in (
        response.content.decode()
    )
    assert Response.objects.count() == 0


def test_a_score_newer_than_the_servers_slider_is_the_one_stored(client, participant):
    """The last slider report was lost or is still on its way: the submit carries the value on
    the participant's screen with its sequence number, and that value is stored."""
    data = watch_and_rate(participant, 1, [10, 20, 30, 40]) | {"score_B": 77, "seq_B": 500}
    assert submit(client, participant, 1, data).status_code == 302
    assert Rating.objects.get(stimulus=stimulus_of(participant, "B")).score == 77
    late = {"event": "slider", "value": 20, "seq": 499}  # the lost report, arriving after
    url = f"/p/{participant.code}/page/1/clips/B/"
    assert client.post(url, late).status_code == 404  # the page is stored: nothing changes


def test_a_slider_whose_every_report_was_lost_is_taken_from_the_submit(client, participant):
    data = watch_and_rate(participant, 1, [10, 20, 30, 40]) | {"score_C": 65, "seq_C": 99}
    SliderValue.objects.filter(stimulus=stimulus_of(participant, "C")).delete()
    assert submit(client, participant, 1, data).status_code == 302
    assert Rating.objects.get(stimulus=stimulus_of(participant, "C")).score == 65


def test_a_refused_page_is_shown_again_as_recorded(client, participant):
    data = watch_and_rate(participant, 1, [10, 20, 30, 40])
    SliderValue.objects.filter(stimulus=stimulus_of(participant, "B")).delete()
    content = submit(client, participant, 1, data).content.decode()
    assert 'id="score-A" name="score_A" min="0" max="100" step="1" value="10"' in content
    assert "Rating: 10" in content and "Not rated yet" in content
    assert content.count("has been played to its end") == 4


def test_a_refusal_shows_the_value_on_the_participants_screen_not_an_older_one(client, participant):
    data = watch_and_rate(participant, 1, [80, 20, 30, 40]) | {"score_A": 30, "seq_A": 900}
    end_d = ClipEvent.objects.get(stimulus=stimulus_of(participant, "D"), kind="end")
    end_d.delete()
    content = submit(client, participant, 1, data).content.decode()
    assert "Clip D: the server has no record" in content
    assert 'name="score_A" min="0" max="100" step="1" value="30"' in content
    assert 'name="seq_A" value="900"' in content and "Rating: 80" not in content
    end_d.pk = None
    end_d.save()  # D's end arrives after all
    assert submit(client, participant, 1, data).status_code == 302
    assert Rating.objects.get(stimulus=stimulus_of(participant, "A")).score == 30


@pytest.mark.parametrize(
    "change, message",
    [
        ({"score_A": 101}, "Clip A rating: Ensure this value is less than or equal to 100."),
        ({"score_D": ""}, "Clip D rating: This field is required."),
    ],
)
def test_it_refuses_a_score_out_of_range(client, participant, change, message):
    response = submit(client, participant, 1, watch_and_rate(participant, 1) | change)
    assert response.status_code == 400
    assert message in response.content.decode()
    assert Response.objects.count() == 0 and Rating.objects.count() == 0


def test_a_second_submit_of_a_page_changes_nothing_and_says_so(client, participant):
    submit(client, participant, 1, watch_and_rate(participant, 1, [10, 20, 30, 40]))
    response = submit(client, participant, 1, ratings_post(LETTERS, [90, 90, 90, 90]))
    assert response.status_code == 302
    assert Response.objects.count() == 1
    assert sorted(Rating.objects.values_list("score", flat=True)) == [10, 20, 30, 40]
    page = client.get(response.url).content.decode()
    assert ALREADY_SUBMITTED in page and "Phrase 2 / 3" in page


def test_a_page_ahead_of_the_participant_stores_nothing(client, participant):
    response = submit(client, participant, 2, ratings_post(LETTERS))
    assert response.status_code == 302 and Response.objects.count() == 0


def test_the_last_page_completes_the_survey(client, participant):
    for position in (1, 2, 3):
        submit(client, participant, position, watch_and_rate(participant, position))
    participant.refresh_from_db()
    assert participant.is_complete and Rating.objects.count() == 12
    assert (
        participant.completion_code.encode() in client.get(participant.get_absolute_url()).content
    )


def test_a_closed_experiment_takes_no_more_ratings(client, participant):
    data = watch_and_rate(participant, 1)
    Experiment.objects.filter(pk=participant.experiment_id).update(status="closed")
    response = submit(client, participant, 1, data)
    assert response.status_code == 410
    assert b"survey is closed" in response.content and Response.objects.count() == 0


@pytest.mark.parametrize("position", [0, 4, 99])
def test_a_page_that_does_not_exist_is_404(client, participant, position):
    assert submit(client, participant, position, ratings_post(LETTERS)).status_code == 404


def test_a_bad_code_is_404(client, db):
    assert client.post("/p/nobody/page/1/", {}).status_code == 404


def test_the_wrong_method_is_405(client, participant):
    assert client.get(f"/p/{participant.code}/page/1/").status_code == 405
