"""Constraints the database enforces, and the behaviour the models carry."""

import pytest

from django.db import IntegrityError, transaction

from evaluation import actions
from evaluation.models import Participant, Rating, Response


def make_response(participant, position=1):
    return Response.objects.create(
        participant=participant, phrase=participant.phrase_at(position), position=position
    )


@pytest.mark.parametrize(
    "fields",
    [{"score": 101}, {"score": -1}, {"play_count": 0}, {"seconds_played": -0.5}],
)
def test_the_database_refuses_impossible_ratings(participant, fields):
    response = make_response(participant)
    stimulus = participant.clips_at(1)[0][1]
    values = {"score": 50, "play_count": 1, "seconds_played": 1.0} | fields
    with pytest.raises(IntegrityError), transaction.atomic():
        Rating.objects.create(response=response, stimulus=stimulus, **values)


def test_a_stimulus_is_rated_once_per_response(participant):
    response = make_response(participant)
    stimulus = participant.clips_at(1)[0][1]
    Rating.objects.create(
        response=response, stimulus=stimulus, score=1, play_count=1, seconds_played=1
    )
    with pytest.raises(IntegrityError), transaction.atomic():
        Rating.objects.create(
            response=response, stimulus=stimulus, score=2, play_count=1, seconds_played=1
        )


def test_a_phrase_is_answered_once_per_participant(participant):
    make_response(participant)
    with pytest.raises(IntegrityError), transaction.atomic():
        make_response(participant)


def test_a_prolific_id_enrols_once_per_experiment_but_blank_ids_repeat(experiment):
    actions.enrol(experiment, {"prolific_pid": "P1"}, "ua")
    actions.enrol(experiment, {}, "ua")
    actions.enrol(experiment, {}, "ua")
    with pytest.raises(IntegrityError), transaction.atomic():
        actions.enrol(experiment, {"prolific_pid": "P1"}, "ua")


def test_enrol_draws_an_order_over_every_phrase(experiment):
    participant = actions.enrol(experiment, {"study_id": "S"}, "x" * 900)
    assert sorted(participant.phrase_order) == sorted(
        experiment.phrases.values_list("pk", flat=True)
    )
    assert len(participant.user_agent) == 500 and participant.study_id == "S"
    assert len(participant.completion_code) == 8 and participant.code != participant.completion_code


def test_phrases_per_participant_limits_the_pages(experiment):
    experiment.phrases_per_participant = 2
    experiment.save()
    assert actions.enrol(experiment, {}, "ua").page_count == 2


def test_the_clip_order_of_a_page_is_the_same_on_every_reload(participant):
    first = [(letter, s.pk) for letter, s in participant.clips_at(2)]
    again = Participant.objects.get(pk=participant.pk)
    assert [(letter, s.pk) for letter, s in again.clips_at(2)] == first
    assert [letter for letter, _ in first] == ["A", "B", "C", "D"]
    assert len({s.phrase_id for _, s in again.clips_at(2)}) == 1


def test_the_last_page_completes_the_survey(participant):
    for position in range(1, participant.page_count + 1):
        assert not participant.is_complete
        make_response(participant, position)
        participant.record_page()
    assert participant.pages_done == 3 and participant.is_complete


def test_the_completion_link_carries_the_code(experiment):
    experiment.completion_url = "https://app.prolific.com/submissions/complete?cc={code}"
    assert experiment.completion_link("ABCD2345").endswith("cc=ABCD2345")


def test_to_dict_summarises_the_experiment(participant):
    summary = participant.experiment.to_dict()
    assert summary["participants"] == 1 and summary["phrases"] == 3 and summary["completed"] == 0
    assert [c["name"] for c in summary["conditions"]][0] == "ground_truth"
