"""Changing a live study (evaluation.models.live): which phrases are fixed, which ones enrolment
draws (Phrase.objects.ready_for), and what a participant's pages keep once drawn."""

import pytest

from evaluation import actions
from evaluation.models import (
    Condition,
    PageUnavailable,
    Participant,
    Phrase,
    Rating,
    Response,
    Stimulus,
    live,
)
from tests.evaluation.factories import build_experiment, stored_stimulus
from tests.evaluation.live_study import answer_first_page, new_phrase

pytestmark = pytest.mark.django_db


@pytest.fixture
def study(clips):
    """An open MUSHRA experiment: 3 phrases with the 4 conditions' clips, 2 phrases a person."""
    experiment = build_experiment(clips, phrase_count=3)
    experiment.phrases_per_participant = 2
    experiment.save()
    return experiment


def test_nothing_is_fixed_until_someone_answers(study):
    actions.enrol(study, {}, "pytest")
    assert live.fixed_phrase_ids(study) == set()
    assert live.refusal(study, ["utt-0000", "utt-0001", "utt-0002"]) is None


def test_once_someone_answers_every_drawn_phrase_is_fixed_and_only_those(study):
    first = actions.enrol(study, {}, "pytest", seed=1)
    second = actions.enrol(study, {}, "pytest", seed=2)
    answer_first_page(first)
    drawn = set(first.phrase_order) | set(second.phrase_order)
    assert live.fixed_phrase_ids(study) == drawn
    keys = {p.pk: p.key for p in study.phrases.all()}
    undrawn = [keys[pk] for pk in keys if pk not in drawn]
    assert live.refusal(study, undrawn + ["a-new-key"]) is None
    refused = live.refusal(study, [keys[pk] for pk in drawn])
    assert refused.startswith("phrase(s) ") and "cannot change" in refused
    assert all(repr(keys[pk]) in refused for pk in drawn)


def test_a_phrase_without_every_clip_is_not_ready_until_its_last_clip(study, clips):
    phrase = new_phrase(study, clips, "late")
    conditions = list(study.conditions.all())
    for condition in conditions[:-1]:
        stored_stimulus(clips, phrase, condition)
        assert not Phrase.objects.ready_for(study).filter(pk=phrase.pk).exists()
    stored_stimulus(clips, phrase, conditions[-1])
    assert Phrase.objects.ready_for(study).filter(pk=phrase.pk).exists()
    assert Phrase.objects.ready_for(study).count() == 4


def test_enrolment_never_draws_a_phrase_whose_clips_are_not_all_there(study, clips):
    half = new_phrase(study, clips, "half")
    stored_stimulus(clips, half, study.conditions.first())
    new_phrase(study, clips, "none")
    study.phrases_per_participant = 9
    study.save()
    assert study.phrases_per_participant_now() == 3  # the ready ones: what consent promises
    complete = set(Phrase.objects.ready_for(study).values_list("pk", flat=True))
    for seed in range(40):
        person = actions.enrol(study, {}, "pytest", seed=seed)
        assert set(person.phrase_order) == complete
        for position in range(1, person.page_count + 1):
            assert len(person.clips_at(position)) == 4


def test_no_phrase_ready_refuses_enrolment_naming_what_is_missing(clips):
    experiment = build_experiment(clips, phrase_count=1)
    experiment.phrases.get().stimuli.filter(condition__name="rnn").delete()
    with pytest.raises(ValueError, match="phrase 'utt-0000' has no clip of condition 'rnn'"):
        actions.enrol(experiment, {}, "pytest")


def test_a_mushra_page_keeps_the_clips_drawn_at_enrolment(study, clips):
    person = actions.enrol(study, {}, "pytest")
    phrase = Phrase.objects.get(pk=person.phrase_order[0])
    drawn = [s.pk for s in phrase.stimuli.order_by("condition_id")]
    assert person.drawn_stimuli[0] == drawn
    before = [clip.pk for _, clip in person.clips_at(1)]
    # A condition and its clip added afterwards (allowed: nobody has answered yet).
    extra = Condition.objects.create(experiment=study, name="extra", role="system")
    stored_stimulus(clips, phrase, extra)
    assert [clip.pk for _, clip in person.clips_at(1)] == before
    assert sorted(before) == drawn
    newcomer = actions.enrol(study, {}, "pytest", seed=person.order_seed)
    assert len(newcomer.clips_at(1)) == 5


def test_a_participant_stored_before_drawn_clips_were_kept_reads_the_phrase_live(study, clips):
    person = actions.enrol(study, {}, "pytest")
    Participant.objects.filter(pk=person.pk).update(drawn_stimuli=[])
    person.refresh_from_db()
    phrase = Phrase.objects.get(pk=person.phrase_order[0])
    assert len(person.clips_at(1)) == 4
    extra = Condition.objects.create(experiment=study, name="extra", role="system")
    stored_stimulus(clips, phrase, extra)
    assert len(person.clips_at(1)) == 5


def test_a_page_whose_clips_were_deleted_is_unavailable_not_a_server_error(study):
    person = actions.enrol(study, {}, "pytest")
    Stimulus.objects.filter(phrase_id=person.phrase_order[0]).delete()
    with pytest.raises(PageUnavailable, match=f"participant {person.code}: page 1 "):
        person.clips_at(1)
    assert len(person.clips_at(2)) == 4


def test_the_exported_letters_are_those_the_page_showed_from_its_drawn_clips(study, clips):
    person = actions.enrol(study, {}, "pytest")
    phrase = Phrase.objects.get(pk=person.phrase_order[0])
    extra = Condition.objects.create(experiment=study, name="extra", role="system")
    stored_stimulus(clips, phrase, extra)  # after enrolment: not on this participant's page
    shown = person.clips_at(1)
    response = Response.objects.create(participant=person, phrase=phrase, position=1)
    for score, (_, stimulus) in enumerate(shown, start=40):
        Rating.objects.create(
            response=response, stimulus=stimulus, score=score, play_count=1, seconds_played=1.0
        )
    letters = {row["score"]: row["letter"] for row in study.rating_rows()}
    assert letters == {score: letter for score, (letter, _) in enumerate(shown, start=40)}
