"""manage.py simulate_participants on the designs beyond MUSHRA: SIMULATED participants enrolled
as people are, every page's plays recorded as the viewing rule accepts them, and answers drawn
from known truths that the design's report recovers."""

from io import StringIO

import pytest

from django.core.management import CommandError, call_command

from evaluation.analysis.population import Population
from evaluation.models import PageView, PairAnswer, Participant, Rating
from evaluation.results import downloads
from tests.evaluation.factories import add_mismatched_twins, build_experiment

pytestmark = pytest.mark.django_db
EVERYONE = Population(simulated=True)


def simulate(experiment, n=30, seed=1) -> str:
    out = StringIO()
    call_command("simulate_participants", experiment.slug, "--n", str(n), "--seed", str(seed),
                 stdout=out)  # fmt: skip
    return out.getvalue()


def every_page_counts(participant) -> bool:
    """Whether the server's record of each of the participant's pages passes the viewing rule."""
    for position in range(1, participant.page_count + 1):
        clips = participant.clips_at(position)
        page = PageView.objects.get(participant=participant, position=position).record(clips)
        if not all(page.viewed().values()):
            return False
    return True


def test_simulated_pairwise_answers_recover_the_strengths_order(clips):
    experiment = build_experiment(clips, phrase_count=6, design="pairwise")
    assert "SIMULATED" in simulate(experiment)
    people = Participant.objects.all()
    assert people.count() == 30 and all(p.simulated and p.is_complete for p in people)
    assert PairAnswer.objects.count() == 30 * 6 and Rating.objects.count() == 0
    assert every_page_counts(people.first())
    results = downloads.report(experiment, figures=False, population=EVERYONE)
    strengths = results.strengths
    assert strengths["ground_truth"] > strengths["rnn"] > strengths["encoder_decoder"]
    assert results.n_simulated == 30


def test_simulated_appropriateness_answers_favour_the_matched_clip_as_set(clips):
    experiment = build_experiment(clips, phrase_count=8, design="appropriateness")
    add_mismatched_twins(experiment, clips)
    simulate(experiment, n=40)
    rows = experiment.pair_rows(EVERYONE)
    assert len(rows) == 40 * 8
    results = downloads.report(experiment, figures=False, population=EVERYONE)
    mas = {c.condition: c.mas for c in results.by_condition}
    assert mas["ground_truth"] > 0.3 and abs(mas["random_rnn"]) < 0.3  # 0.8 and 0.5 preferred


def test_simulated_single_stimulus_ratings_are_categories_in_the_means_order(clips):
    experiment = build_experiment(clips, phrase_count=3, design="acr")
    simulate(experiment, n=20)
    assert Rating.objects.count() == 20 * 12
    assert set(Rating.objects.values_list("score", flat=True)) <= {1, 2, 3, 4, 5}
    assert every_page_counts(Participant.objects.first())
    results = downloads.report(experiment, figures=False, population=EVERYONE)
    means = {c.condition: c.mean for c in results.before.conditions}
    assert means["ground_truth"] > means["encoder_decoder"] + 0.5


def test_a_design_missing_its_clips_is_a_clear_error_and_adds_no_one(clips):
    experiment = build_experiment(clips, phrase_count=2, design="appropriateness")
    with pytest.raises(CommandError, match="needs a condition with a mismatched twin"):
        simulate(experiment, n=3)
    assert Participant.objects.count() == 0


def test_simulated_rankings_recover_the_strengths_order(clips):
    experiment = build_experiment(clips, phrase_count=4, design="ranking")
    assert "Plackett-Luce strengths" in simulate(experiment, n=20)
    people = Participant.objects.all()
    assert people.count() == 20 and all(p.simulated and p.is_complete for p in people)
    assert Rating.objects.count() == 20 * 4 * 4 and PairAnswer.objects.count() == 0
    assert every_page_counts(people.first())
    for response in people.first().responses.all():
        assert sorted(response.ratings.values_list("score", flat=True)) == [1, 2, 3, 4]
    results = downloads.report(experiment, figures=False, population=EVERYONE)
    ranks = {c.condition: c.mean_rank for c in results.mean_ranks}
    assert ranks["ground_truth"] < ranks["rnn"] < ranks["encoder_decoder"]
    assert results.strengths["ground_truth"] > results.strengths["encoder_decoder"]
    assert results.friedman.p < 0.001 and results.n_simulated == 20


@pytest.mark.parametrize("design, score", [("pairwise", 100), ("acr", 25), ("ranking", 100)])
def test_simulated_participants_do_as_a_check_says(clips, design, score):
    from evaluation.models import AttentionAnswer
    from tests.evaluation.factories import add_attention_check

    experiment = build_experiment(clips, phrase_count=2, design=design)
    add_attention_check(experiment, clips, score)
    simulate(experiment, n=3)
    assert list(AttentionAnswer.objects.values_list("score", flat=True)) == [score] * 3
    assert all(every_page_counts(p) for p in Participant.objects.all())
    results = downloads.report(experiment, figures=False, population=EVERYONE)
    assert any("0 failed (none)" in notice for notice in results.notices)


def test_the_demos_copy_of_a_study_as_a_ranking_experiment_is_ready_and_simulated(clips):
    """As ``make demo`` serves each design (scripts/demo.py: ``ensure_design``, then
    ``DEMO_SIMULATED``): the study's clips copied into a ranking experiment, which readiness
    passes and simulated participants fill."""
    from evaluation.clips import readiness, study

    source = build_experiment(clips, phrase_count=2, design="mushra")
    copy = study.copy_experiment(source, slug="head-motion-test-ranking", design="ranking")
    assert copy.design == "ranking" and readiness.check(copy) == []
    copy.status = copy.Status.OPEN
    copy.save()
    simulate(copy, n=3)
    assert Rating.objects.filter(stimulus__phrase__experiment=copy).count() == 3 * 2 * 4
    results = downloads.report(copy, figures=False, population=EVERYONE)
    assert results.n_participants == 3 and results.friedman is not None
