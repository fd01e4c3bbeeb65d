"""The ranking design's pages, from enrolment to the stored ranks: every compared condition's
clip of a phrase on one page, each played to its end, ranked 1 (best) to k (worst), each rank
given once; an attention check is one more clip, asked to be ranked first."""

import pytest

from django.utils import timezone

from evaluation import actions
from evaluation.models import AttentionAnswer, AttentionCheck, Participant, Rating, Response
from tests.evaluation.factories import add_attention_check, build_experiment, watch_and_rate


def enrolled(experiment) -> Participant:
    person = actions.enrol(experiment, {}, "pytest")
    person.instructions_read_at = timezone.now()
    person.save()
    return person


def submit(client, participant, position, data):
    return client.post(f"/p/{participant.code}/page/{position}/", data)


@pytest.fixture
def ranking(db, clips):
    return build_experiment(clips, phrase_count=2, design="ranking")


def test_a_page_shows_every_condition_of_its_phrase_with_a_rank_group_per_clip(client, ranking):
    person = enrolled(ranking)
    assert person.page_count == 2 == ranking.pages_per_participant()
    letters = [letter for letter, _ in person.clips_at(1)]
    assert letters == ["A", "B", "C", "D"]
    assert len({clip.condition_id for _, clip in person.clips_at(1)}) == 4
    content = client.get(person.get_absolute_url()).content.decode()
    assert 'type="range"' not in content and "Page 1 / 2" in content
    assert "<legend>Clip A rank</legend>" in content
    assert 'name="score_D" value="4"' in content and "4 (worst)" in content
    assert "1 (best)" in content and 'value="5"' not in content


def test_a_page_of_ranks_is_stored_one_rating_each(client, ranking):
    person = enrolled(ranking)
    data = watch_and_rate(person, 1, scores=[3, 1, 4, 2])
    assert submit(client, person, 1, data).status_code == 302
    stored = {r.stimulus_id: r.score for r in Rating.objects.all()}
    shown = [clip.pk for _, clip in person.clips_at(1)]
    assert stored == dict(zip(shown, [3, 1, 4, 2], strict=True))
    person.refresh_from_db()
    assert person.pages_done == 1


@pytest.mark.parametrize(
    "ranks, message",
    [
        ([1, 1, 3, 4], "rank 1 is given to clips A and B; no clip is ranked 2."),
        ([2, 2, 2, 1], "rank 2 is given to clips A, B and C; no clip is ranked 3, 4."),
        ([1, 2, 3, 5], "Clip D rank: Ensure this value is less than or equal to 4."),
        ([0, 1, 2, 3], "Clip A rank: Ensure this value is greater than or equal to 1."),
    ],
)
def test_ranks_that_are_not_each_of_1_to_k_once_are_refused_and_the_page_kept(
    client, ranking, ranks, message
):
    person = enrolled(ranking)
    data = watch_and_rate(person, 1, scores=ranks)
    response = submit(client, person, 1, data)
    assert response.status_code == 400
    content = response.content.decode()
    assert message in content and "Nothing was stored" in content
    assert 'id="rating-form"' in content and "Page 1 / 2" in content
    assert Rating.objects.count() == 0 and Response.objects.count() == 0
    person.refresh_from_db()
    assert person.pages_done == 0


def test_a_duplicated_rank_names_what_to_do(client, ranking):
    person = enrolled(ranking)
    response = submit(client, person, 1, watch_and_rate(person, 1, scores=[4, 4, 1, 2]))
    assert "Give each clip a different rank, 1 (best) to 4 (worst)" in response.content.decode()


def test_a_missing_rank_is_refused(client, ranking):
    person = enrolled(ranking)
    data = watch_and_rate(person, 1, scores=[1, 2, 3, 4])
    del data["score_C"]
    response = submit(client, person, 1, data)
    assert response.status_code == 400
    assert "Clip C rank: This field is required." in response.content.decode()


def test_ranks_submitted_before_every_clip_was_played_are_refused(client, ranking):
    person = enrolled(ranking)
    data = {f"score_{x}": r for x, r in zip("ABCD", [1, 2, 3, 4], strict=True)}
    response = submit(client, person, 1, data)
    assert response.status_code == 400 and Rating.objects.count() == 0


def test_a_reload_shows_the_ranks_chosen(client, ranking):
    person = enrolled(ranking)
    watch_and_rate(person, 1, scores=[2, 4, 1, 3])  # the page's reports, as its script sends
    content = client.get(person.get_absolute_url()).content.decode()
    for letter, rank in zip("ABCD", [2, 4, 1, 3], strict=True):
        assert f'name="score_{letter}" value="{rank}" checked' in content


def test_a_rank_report_outside_the_scale_is_refused(client, ranking):
    person = enrolled(ranking)
    watch_and_rate(person, 1, scores=[1, 2, 3, 4])
    url = f"/p/{person.code}/page/1/clips/A/"
    response = client.post(url, {"event": "slider", "value": 27, "seq": 99})
    assert response.status_code == 400
    assert "a rating on this page is 1 to 26" in response.content.decode()
    assert client.post(url, {"event": "slider", "value": 4, "seq": 100}).status_code == 204


def test_a_check_is_one_more_clip_ranked_first_and_the_stimuli_ranked_among_themselves(
    client, clips, db
):
    experiment = build_experiment(clips, phrase_count=1, design="ranking")
    add_attention_check(experiment, clips, 100)
    person = enrolled(experiment)
    (position,) = [int(p) for p in person.attention_pages]
    shown = person.clips_at(position)
    assert len(shown) == 5
    (check_letter,) = [x for x, clip in shown if isinstance(clip, AttentionCheck)]
    stimuli = [x for x, clip in shown if not isinstance(clip, AttentionCheck)]
    ranks = {check_letter: 1} | dict(zip(stimuli, [3, 5, 2, 4], strict=True))
    data = watch_and_rate(person, position, scores=[ranks[x] for x, _ in shown])
    assert submit(client, person, position, data).status_code == 302
    assert AttentionAnswer.objects.get().score == 100
    stored = {r.stimulus_id: r.score for r in Rating.objects.all()}
    by_letter = dict(shown)
    assert stored == {by_letter[x].pk: r for x, r in zip(stimuli, [2, 4, 1, 3], strict=True)}


def test_a_check_ranked_other_than_first_fails(client, clips, db):
    experiment = build_experiment(clips, phrase_count=1, design="ranking")
    add_attention_check(experiment, clips, 100)
    person = enrolled(experiment)
    (position,) = [int(p) for p in person.attention_pages]
    shown = person.clips_at(position)
    rest = iter([1, 2, 3, 4])  # the check ranked last, the stimuli 1..4
    ranks = [5 if isinstance(c, AttentionCheck) else next(rest) for _, c in shown]
    data = watch_and_rate(person, position, scores=ranks)
    assert submit(client, person, position, data).status_code == 302
    assert AttentionAnswer.objects.get().score == 0
    assert sorted(r.score for r in Rating.objects.all()) == [1, 2, 3, 4]


def test_a_ranking_check_asks_for_first_only(ranking):
    design = ranking.design_kind
    assert design.instruction(100) == "Rank this clip first"
    assert design.score_problem(100) is None
    assert "ranked first" in design.score_problem(20)


def test_the_instructions_say_what_a_ranking_page_asks(client, ranking):
    person = actions.enrol(ranking, {}, "pytest")
    content = " ".join(client.get(person.get_absolute_url()).content.decode().split())
    assert "give each clip a different rank, 1 for the most natural head motion" in content


def test_a_ranking_experiment_of_one_condition_is_not_ready():
    from evaluation.clips.readiness import ExperimentFacts, problems

    one = ExperimentFacts(scale="study", conditions=[("rnn", "system")], design="ranking")
    assert "a ranking page orders two or more: add another." in " ".join(problems(one))
    two = ExperimentFacts(
        scale="study", conditions=[("rnn", "system"), ("gt", "reference")], design="ranking"
    )
    assert not any("ranking page" in p for p in problems(two))
