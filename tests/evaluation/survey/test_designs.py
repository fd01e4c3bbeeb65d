"""The pages of the designs beyond MUSHRA: pairwise preference, speech appropriateness and
single-stimulus ratings, from enrolment to the stored answer, with the viewing rule on every clip."""

from collections import Counter

import pytest

from django.utils import timezone

from evaluation import actions
from evaluation.designs.base import PAIR_CHECK_SCORE
from evaluation.models import (
    AttentionAnswer,
    AttentionCheck,
    PairAnswer,
    Participant,
    Rating,
    Response,
)
from tests.evaluation.factories import (
    add_attention_check,
    add_mismatched_twins,
    build_experiment,
    watch_and_rate,
)


def enrolled(experiment) -> Participant:
    person = actions.enrol(experiment, {}, "pytest")
    person.instructions_read_at = timezone.now()
    person.save()
    return person


def submit(client, participant, position, data):
    return client.post(f"/p/{participant.code}/page/{position}/", data)


@pytest.fixture
def pairwise(db, clips):
    return build_experiment(clips, phrase_count=6, design="pairwise")


@pytest.fixture
def appropriateness(db, clips):
    experiment = build_experiment(clips, phrase_count=4, design="appropriateness")
    add_mismatched_twins(experiment, clips)
    return experiment


@pytest.fixture
def acr(db, clips):
    return build_experiment(clips, phrase_count=2, design="acr")


def test_a_pairwise_participant_gets_a_page_per_phrase_with_two_conditions_of_it(pairwise):
    person = enrolled(pairwise)
    assert person.page_count == 6
    pairs = Counter()
    for position in range(1, 7):
        (a, left), (b, right) = person.clips_at(position)
        assert (a, b) == ("A", "B")
        assert left.phrase_id == right.phrase_id == person.phrase_order[position - 1]
        assert left.condition_id != right.condition_id
        pairs[frozenset((left.condition_id, right.condition_id))] += 1
    assert len(pairs) == 6 and set(pairs.values()) == {1}  # 4 conditions: 6 pairs, once each
    assert len(set(person.phrase_order)) == 6


def test_a_pairwise_page_stores_one_answer_with_each_sides_plays(client, pairwise):
    person = enrolled(pairwise)
    data = watch_and_rate(person, 1, plays=2)
    response = submit(client, person, 1, {"answer": "-1"} | {"seq_A": data["score_A"]})
    assert response.status_code == 302
    answer = PairAnswer.objects.get()
    (_, left), (_, right) = person.clips_at(1)
    assert (answer.left, answer.right, answer.answer) == (left, right, -1)
    assert answer.left_play_count == answer.right_play_count == 2
    assert answer.left_seconds_played == pytest.approx(2.4)
    assert Rating.objects.count() == 0
    person.refresh_from_db()
    assert person.pages_done == 1
    assert b"Page 2 / 6" in client.get(person.get_absolute_url()).content


def test_a_pair_page_reported_at_once_is_refused_and_nothing_stored(client, pairwise):
    person = enrolled(pairwise)
    client.get(person.get_absolute_url())  # shown, then answered at once
    response = submit(client, person, 1, {"answer": "2"})
    assert response.status_code == 400
    content = response.content.decode()
    for letter in "AB":
        assert f"Clip {letter}: the server has no record of this clip being played" in content
    assert Response.objects.count() == PairAnswer.objects.count() == 0


@pytest.mark.parametrize(
    "data, message",
    [
        ({}, "Please choose one of the five answers about the two clips."),
        ({"answer": "3"}, "Select a valid choice. 3 is not one of the available choices."),
        ({"answer": "yes"}, "Select a valid choice."),
    ],
)
def test_a_pair_page_without_a_valid_answer_is_refused(client, pairwise, data, message):
    person = enrolled(pairwise)
    watch_and_rate(person, 1)
    response = submit(client, person, 1, data)
    assert response.status_code == 400 and message in response.content.decode()
    assert PairAnswer.objects.count() == 0


def test_a_pair_page_takes_no_slider_report(client, pairwise):
    person = enrolled(pairwise)
    client.get(person.get_absolute_url())
    response = client.post(
        f"/p/{person.code}/page/1/clips/A/", {"event": "slider", "seq": 1, "value": 50}
    )
    assert response.status_code == 400


def test_a_pair_page_shows_its_question_and_no_slider(client, pairwise):
    person = enrolled(pairwise)
    content = client.get(person.get_absolute_url()).content.decode()
    assert "looks more natural" in content and 'type="range"' not in content
    assert 'name="answer" value="2"' in content and "Clip A (left)" in content
    for name in ("ground_truth", "rnn", "random_rnn", "encoder_decoder"):
        assert name not in content


def test_the_instructions_and_consent_say_what_a_pair_page_asks(client, pairwise):
    consent = " ".join(client.get(f"/s/{pairwise.code}/").content.decode().split())
    assert "6 pages" in consent and "Page 1 / 6" in consent
    person = actions.enrol(pairwise, {}, "pytest")
    instructions = " ".join(client.get(person.get_absolute_url()).content.decode().split())
    assert "Clip A much better" in instructions and "0 to 100" not in instructions


def test_an_appropriateness_page_shows_a_condition_matched_and_mismatched(appropriateness):
    person = enrolled(appropriateness)
    sides = Counter()
    for position in range(1, person.page_count + 1):
        (_, left), (_, right) = person.clips_at(position)
        assert left.phrase_id == right.phrase_id == person.phrase_order[position - 1]
        matched, twin = (left, right) if left.condition.matched_id is None else (right, left)
        assert twin.condition.matched_id == matched.condition_id
        sides["left" if matched is left else "right"] += 1
    assert sides == {"left": 2, "right": 2}  # 4 pages, 4 conditions: each once, sides even


def test_an_appropriateness_answer_is_read_from_the_matched_side(client, appropriateness):
    person = enrolled(appropriateness)
    watch_and_rate(person, 1)
    assert submit(client, person, 1, {"answer": "2"}).status_code == 302  # A much better
    (row,) = appropriateness.pair_rows()
    (_, left), (_, right) = person.clips_at(1)
    matched_left = left.condition.matched_id is None
    assert row["matched_side"] == ("left" if matched_left else "right")
    assert row["score"] == (2 if matched_left else -2)
    assert row["condition"] == (left if matched_left else right).condition.name
    assert not row["condition"].endswith("_mismatched")


def test_mismatched_twins_are_hidden_from_the_other_designs(appropriateness):
    names = [c.name for c in appropriateness.shown_conditions()]
    assert names == ["ground_truth", "rnn", "random_rnn", "encoder_decoder"]


def test_a_single_stimulus_participant_sees_every_clip_of_their_phrases_once(acr):
    person = enrolled(acr)
    assert person.page_count == 8 == acr.pages_per_participant()
    shown = [person.clips_at(p) for p in range(1, 9)]
    assert all(len(page) == 1 and page[0][0] == "A" for page in shown)
    assert len({page[0][1].pk for page in shown}) == 8


def test_a_single_stimulus_page_stores_its_category(client, acr):
    person = enrolled(acr)
    data = watch_and_rate(person, 1, scores=[4])
    assert submit(client, person, 1, data).status_code == 302
    rating = Rating.objects.get()
    assert rating.score == 4 and rating.stimulus == person.clips_at(1)[0][1]


def test_a_single_stimulus_score_outside_the_five_categories_is_refused(client, acr):
    person = enrolled(acr)
    data = watch_and_rate(person, 1, scores=[50])
    response = submit(client, person, 1, data)
    assert response.status_code == 400
    assert (
        "Clip A rating: Ensure this value is less than or equal to 5." in response.content.decode()
    )
    assert Rating.objects.count() == 0


def test_a_single_stimulus_page_offers_five_categories(client, acr):
    person = enrolled(acr)
    content = client.get(person.get_absolute_url()).content.decode()
    assert 'type="range"' not in content and "Page 1 / 8" in content
    for value, label in ((5, "Excellent"), (1, "Bad")):
        assert f'name="score_A" value="{value}"' in content and label in content


def test_a_phrase_missing_a_clip_is_never_drawn(client, clips, db):
    experiment = build_experiment(clips, phrase_count=2, design="acr")
    experiment.phrases.get(key="utt-0001").stimuli.filter(condition__name="rnn").delete()
    person = enrolled(experiment)
    assert person.phrase_order == [experiment.phrases.get(key="utt-0000").pk] * 4


def test_a_missing_clip_is_named_when_a_pilot_cannot_enrol(client, clips, db):
    experiment = build_experiment(clips, phrase_count=1, design="acr")
    experiment.phrases.get(key="utt-0000").stimuli.filter(condition__name="rnn").delete()
    response = client.post(f"/s/{experiment.code}/", {"consent": "on"})  # every clip is shown
    assert response.status_code == 503
    assert "phrase &#x27;utt-0000&#x27; has no clip of condition &#x27;rnn&#x27;" in (
        response.content.decode()
    )
    assert Participant.objects.count() == 0


def test_a_design_missing_a_clip_cannot_enrol_and_says_so(client, clips, db):
    experiment = build_experiment(clips, phrase_count=2, design="appropriateness")
    response = client.post(f"/s/{experiment.code}/", {"consent": "on"})
    assert response.status_code == 503
    assert "needs a condition with a mismatched twin" in response.content.decode()
    assert Participant.objects.count() == 0


# Attention checks in the designs beyond MUSHRA: a page of their own, judged on the checks'
# 0-100 scale (Experiment.check_score).


def check_page(person) -> int:
    (position,) = [int(p) for p in person.attention_pages]
    return position


def test_a_pair_designs_check_is_a_page_of_its_own_with_a_clip_of_its_phrase(clips, db):
    experiment = build_experiment(clips, phrase_count=4, design="pairwise")
    check = add_attention_check(experiment, clips, PAIR_CHECK_SCORE)
    person = enrolled(experiment)
    assert person.page_count == 5
    position = check_page(person)
    shown = [clip for _, clip in person.clips_at(position)]
    assert len(shown) == 2 and sum(isinstance(c, AttentionCheck) for c in shown) == 1
    (stimulus,) = [c for c in shown if not isinstance(c, AttentionCheck)]
    assert stimulus.phrase_id == person.phrase_order[position - 1]
    assert shown[0] == check or shown[1] == check
    others = [p for p in range(1, 6) if p != position]
    assert sorted(person.phrase_order[p - 1] for p in others) == sorted(
        experiment.phrases.values_list("pk", flat=True)
    )


@pytest.mark.parametrize("toward_check, score", [(2, 100), (1, 75), (-2, 0)])
def test_a_pair_checks_answer_is_read_from_its_side(client, clips, db, toward_check, score):
    experiment = build_experiment(clips, phrase_count=3, design="pairwise")
    add_attention_check(experiment, clips, PAIR_CHECK_SCORE)
    person = enrolled(experiment)
    position = check_page(person)
    person.pages_done = position - 1
    person.save()
    watch_and_rate(person, position)
    check_left = isinstance(person.clips_at(position)[0][1], AttentionCheck)
    answer = toward_check if check_left else -toward_check
    assert submit(client, person, position, {"answer": str(answer)}).status_code == 302
    stored = AttentionAnswer.objects.get()
    assert stored.score == score and stored.play_count == 1
    assert PairAnswer.objects.count() == 0
    (row,) = experiment.attention_rows()
    assert (row["instructed"], row["score"]) == (100, score)


def test_a_single_stimulus_check_stores_its_category_on_the_checks_scale(client, clips, db):
    experiment = build_experiment(clips, phrase_count=1, design="acr")
    add_attention_check(experiment, clips, 25)  # "Answer: Poor"
    person = enrolled(experiment)
    assert person.page_count == 5
    position = check_page(person)
    ((letter, clip),) = person.clips_at(position)
    assert isinstance(clip, AttentionCheck) and letter == "A"
    person.pages_done = position - 1
    person.save()
    data = watch_and_rate(person, position, scores=[2])  # Poor
    assert submit(client, person, position, data).status_code == 302
    assert AttentionAnswer.objects.get().score == 25 and Rating.objects.count() == 0


def test_the_report_of_a_pair_design_says_what_its_checks_found(client, clips, db):
    from evaluation.analysis.population import Population
    from evaluation.results import downloads

    experiment = build_experiment(clips, phrase_count=3, design="pairwise")
    add_attention_check(experiment, clips, PAIR_CHECK_SCORE)
    person = enrolled(experiment)
    position = check_page(person)
    person.pages_done = position - 1
    person.save()
    watch_and_rate(person, position)
    submit(client, person, position, {"answer": "0"})  # no preference: not what it asked
    results = downloads.report(experiment, figures=False, population=Population(in_progress=True))
    assert any(f"1 failed ({person.code})" in notice for notice in results.notices)
