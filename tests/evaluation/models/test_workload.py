"""What the consent page promises (evaluation.designs.workload and each design's workload): the pages counted as enrolment
draws them, in every design and with attention checks, and the time from the clips' lengths."""

import pytest

from evaluation import actions
from evaluation.designs import DESIGNS
from evaluation.designs.workload import ANSWER_S, INSTRUCTIONS_S, PLAYS_PER_CLIP
from evaluation.models import Experiment
from tests.evaluation.factories import add_attention_check, add_mismatched_twins, build_experiment


@pytest.mark.parametrize(
    "design, phrases, conditions, checks, pages, clips, answers",
    [
        ("mushra", 3, 4, 1, 3, 13, 13),  # a check is one more clip on a page
        ("mushra", 2, 4, 5, 2, 10, 10),  # at most one check a page
        ("pairwise", 3, 4, 1, 4, 8, 4),  # a check is a page of its own
        ("appropriateness", 4, 4, 2, 6, 12, 6),
        ("acr", 2, 4, 1, 9, 9, 9),  # a page per clip, and the check's
        ("acr", 1, 2, 0, 2, 2, 2),
        ("ranking", 3, 4, 1, 3, 13, 13),  # as MUSHRA: a check is one more clip ranked
        ("ranking", 2, 3, 0, 2, 6, 6),
    ],
)
def test_it_counts_each_designs_pages_clips_and_answers(
    design, phrases, conditions, checks, pages, clips, answers
):
    found = DESIGNS[design].workload(phrases, conditions, checks)
    assert (found.pages, found.clips, found.answers) == (pages, clips, answers)


def test_the_time_is_the_documented_formula_rounded_up_to_minutes():
    found = DESIGNS["mushra"].workload(9, 4, 2)  # 38 clips of 2.5 s, 38 answers
    seconds = INSTRUCTIONS_S + PLAYS_PER_CLIP * 38 * 2.5 + ANSWER_S * 38
    assert found.expected_s(2.5) == pytest.approx(seconds) == 60 + 190 + 190
    assert found.expected_minutes(2.5) == 8  # 440 s is 7.3 minutes: promised as 8


def test_each_design_draws_as_many_pages_as_it_counts():
    for design in ("pairwise", "appropriateness", "acr"):
        for n in range(1, 7):
            drawn = DESIGNS[design].draw_pages(7, list(range(n)), [1, 2, 3], {1: 11, 2: 12, 3: 13})
            assert len(drawn) == DESIGNS[design].page_count(n, 3)


@pytest.mark.parametrize("design", list(DESIGNS))
@pytest.mark.parametrize("checks", [0, 1, 2])
def test_a_participant_goes_through_the_pages_the_experiment_counts(db, clips, design, checks):
    experiment = build_experiment(clips, phrase_count=2, design=design)
    if design == "appropriateness":
        add_mismatched_twins(experiment, clips)
    score = {"mushra": 20, "acr": 25}.get(design, 100)
    for _ in range(checks):
        add_attention_check(experiment, clips, score)
    for seed in range(5):
        person = actions.enrol(experiment, {}, "pytest", browser_key=f"k{seed}", seed=seed)
        assert person.page_count == experiment.pages_per_participant()
        assert len(person.attention_pages) == min(checks, experiment.pages_per_participant())


def test_the_expected_time_follows_the_clips_lengths(db, clips):
    experiment = build_experiment(clips, phrase_count=3, attention_scores=[20])
    # 3 pages of 4 one-second clips and one check: 13 clips, 13 answers: 60 + 26 + 65 = 151 s.
    assert experiment.expected_minutes() == 3
    Experiment.objects.create(slug="empty", title="Empty")
    assert Experiment.objects.get(slug="empty").expected_minutes() is None
