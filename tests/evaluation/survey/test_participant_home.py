"""/p/<participant code>/: instructions, then the current phrase page, then the end."""

from django.utils import timezone

from evaluation import actions
from evaluation.models import ClipEvent, Experiment, PageView, Participant, SliderValue
from tests.evaluation.factories import build_experiment, watch_and_rate


def test_it_shows_the_instructions_with_the_score_bands_first(client, experiment):
    participant = actions.enrol(experiment, {}, "ua")
    response = client.get(participant.get_absolute_url())
    assert response.status_code == 200
    content = response.content.decode()
    assert "Instructions" in content and "Marking scheme:" in content
    assert "Bad</strong> &ndash; Very unnatural" in content and "75&ndash;100" in content
    words = " ".join(content.split())
    assert "There are 3 phrases, one per page (&ldquo;Phrase 1 / 3&rdquo; at the top)" in words
    assert "&ldquo;Keep 50&rdquo; button" in words


def test_it_shows_the_current_phrase_page_with_lettered_clips(client, participant):
    response = client.get(participant.get_absolute_url())
    content = response.content.decode()
    assert response.status_code == 200
    assert "Phrase 1 / 3" in content
    for letter in "ABCD":
        assert f'<label for="score-{letter}">Clip {letter} rating</label>' in content
        assert f'name="score_{letter}"' in content
    assert content.count('type="range"') == 4 and content.count(" disabled") >= 5
    assert content.count('aria-valuetext="Not rated yet"') == 4
    assert content.count('<output for="score-A" id="value-A" aria-live="off">Not rated yet') == 1


def test_the_first_showing_of_a_page_starts_its_clock_and_a_reload_keeps_it(client, participant):
    assert not PageView.objects.exists()
    client.get(participant.get_absolute_url())
    first = PageView.objects.get(participant=participant, position=1).first_shown_at
    client.get(participant.get_absolute_url())
    assert PageView.objects.get().first_shown_at == first


def test_a_reload_shows_played_clips_played_and_set_sliders_set(client, participant):
    watch_and_rate(participant, 1, [10, 20, 30, 40])
    letters = [letter for letter, _ in participant.clips_at(1)]
    SliderValue.objects.filter(stimulus=dict(participant.clips_at(1))["B"]).delete()
    ClipEvent.objects.filter(stimulus=dict(participant.clips_at(1))["D"], kind="end").delete()
    content = client.get(participant.get_absolute_url()).content.decode()
    assert content.count('class="clip played') == 3 and "Replay clip A" in content
    assert 'value="10" aria-valuetext="10" aria-describedby="status-A">' in content
    assert 'value="50" aria-valuetext="Not rated yet" aria-describedby="status-B">' in content
    assert 'aria-describedby="status-D" disabled>' in content and "Play clip D" in content
    assert 'data-plays="1"' in content and letters == ["A", "B", "C", "D"]
    assert 'id="submit" aria-describedby="submit-hint" disabled>' in content


def test_the_page_shows_the_participants_own_link_to_come_back(client, participant):
    content = client.get(participant.get_absolute_url()).content.decode()
    link = f"http://testserver/p/{participant.code}/"
    assert f'keep this page&rsquo;s link: <a href="{link}">{link}</a>' in content


def test_the_page_shows_the_clips_in_the_participants_order(client, participant):
    content = client.get(participant.get_absolute_url()).content.decode()
    positions = [content.index(f"/m/{s.token}.mp4") for _, s in participant.clips_at(1)]
    assert positions == sorted(positions)


def test_the_page_names_no_condition_and_no_database_id(client, db, clips):
    experiment = build_experiment(clips, slug="distinct-ids", first_pk=7000)
    participant = actions.enrol(experiment, {}, "ua")
    Participant.objects.filter(pk=participant.pk).update(instructions_read_at=timezone.now())
    content = client.get(participant.get_absolute_url()).content.decode()
    for name in ("ground_truth", "random_rnn", "encoder_decoder", "rnn", "reference"):
        assert name not in content
    ids = [s.pk for _, s in participant.clips_at(1)] + [
        s.condition_id for _, s in participant.clips_at(1)
    ]
    assert all(str(pk) not in content for pk in ids + participant.phrase_order)


def test_a_reload_shows_the_same_page(client, participant):
    first = client.get(participant.get_absolute_url()).content
    assert (
        client.get(participant.get_absolute_url()).content.split(b"csrfmiddlewaretoken")[0]
        == first.split(b"csrfmiddlewaretoken")[0]
    )


def test_a_finished_participant_sees_the_completion_code_and_return_link(client, participant):
    Experiment.objects.filter(pk=participant.experiment_id).update(
        completion_url="https://app.prolific.com/submissions/complete?cc={code}"
    )
    Participant.objects.filter(pk=participant.pk).update(completed_at=timezone.now(), pages_done=3)
    content = client.get(participant.get_absolute_url()).content.decode()
    assert participant.completion_code in content
    assert (
        f"https://app.prolific.com/submissions/complete?cc={participant.completion_code}" in content
    )


def test_a_closed_experiment_says_so_politely(client, participant):
    Experiment.objects.filter(pk=participant.experiment_id).update(status="closed")
    response = client.get(participant.get_absolute_url())
    assert response.status_code == 410 and b"survey is closed" in response.content


def test_a_bad_code_is_404(client, db):
    assert client.get("/p/not-a-participant/").status_code == 404


def test_the_wrong_method_is_405(client, participant):
    assert client.post(participant.get_absolute_url()).status_code == 405
