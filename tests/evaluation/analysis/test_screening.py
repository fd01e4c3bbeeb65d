"""Post-screening rules and attention checks on hand-made ratings at their boundaries; no database."""

import math
from fractions import Fraction

import pytest

from evaluation.analysis.ratings import Ratings
from evaluation.analysis.screening import (
    BS1534_ANCHOR_RULE,
    BS1534_REFERENCE_RULE,
    STUDY_RULE,
    Exclusion,
    attention_failures,
    bs1534_anchor_rule,
    bs1534_reference_rule,
    post_screen,
    study_rule,
)
from evaluation.analysis.summary import report
from tests.evaluation.simulated_ratings import simulate

ROLES = {"ref": "reference", "sys": "system", "anc": "anchor"}


def table(scores: dict[str, dict[str, list[float]]]) -> Ratings:
    """``{participant: {condition: [score for phrase 0, 1, ...]}}`` as a Ratings table."""
    rows = [
        {"participant": p, "phrase": f"q{i}", "condition": c, "score": s}
        for p, by_condition in scores.items()
        for c, values in by_condition.items()
        for i, s in enumerate(values)
    ]
    return Ratings.from_records(rows, roles=ROLES)


def excluded(exclusions: list[Exclusion]) -> list:
    return [e.participant for e in exclusions]


# --- the study's rule ---------------------------------------------------------------------------


def test_the_study_rule_keeps_a_mean_equal_to_the_threshold():
    ratings = table({"a": {"ref": [40, 60]}, "b": {"ref": [40, 59]}, "c": {"ref": [80, 90]}})
    exclusions = study_rule(ratings, threshold=50)
    assert excluded(exclusions) == ["b"]
    assert exclusions[0].rule == STUDY_RULE
    assert exclusions[0].detail == "mean ref score 49.50 over 2 phrases < 50"


def test_the_study_rule_takes_a_named_reference():
    ratings = table({"a": {"ref": [90, 90], "sys": [10, 10]}})
    assert excluded(study_rule(ratings, 50, reference="sys")) == ["a"]
    assert study_rule(ratings, 50) == []


def test_the_study_rule_needs_a_reference():
    ratings = Ratings(["a"], ["q"], ["x"], [1.0])
    with pytest.raises(ValueError, match="0 conditions have the role 'reference'"):
        study_rule(ratings, 50)


# --- BS.1534-3, the hidden reference ------------------------------------------------------------


def test_a_reference_score_of_exactly_90_is_not_below_90():
    ratings = table({"a": {"ref": [90] * 9}, "b": {"ref": [89.5] + [100] * 8}})
    # b: 1 of 9 phrases (11 %) below 90 is within 15 %.
    assert bs1534_reference_rule(ratings) == []


def test_exactly_15_percent_of_the_items_below_90_is_kept_and_more_is_excluded():
    ratings = table(
        {
            "kept": {"ref": [80] * 3 + [95] * 17},  # 3 of 20 = 15 % exactly
            "out": {"ref": [80] * 4 + [95] * 16},  # 4 of 20 = 20 %
        }
    )
    exclusions = bs1534_reference_rule(ratings)
    assert excluded(exclusions) == ["out"]
    assert exclusions[0].rule == BS1534_REFERENCE_RULE
    assert exclusions[0].detail == "ref scored below 90 on 4 of 20 phrases (20.0% > 15%)"


def test_with_nine_phrases_two_low_references_exclude():
    ratings = table({"a": {"ref": [89, 89] + [100] * 7}})  # 2 of 9 = 22 %
    assert excluded(bs1534_reference_rule(ratings)) == ["a"]


def test_the_share_is_compared_exactly_not_in_binary_floats():
    # 0.15 as a float is a little above 15/100; 3/20 must stay whether the share is given as
    # 0.15 or as a Fraction.
    ratings = table({"a": {"ref": [0] * 3 + [100] * 17}})
    assert bs1534_reference_rule(ratings, max_share=0.15) == []
    assert bs1534_reference_rule(ratings, max_share=Fraction(3, 20)) == []
    assert excluded(bs1534_reference_rule(ratings, max_share=0.1)) == ["a"]


def test_the_share_counts_only_the_phrases_the_participant_rated():
    ratings = table({"a": {"ref": [100] * 20}, "b": {"ref": [80, 100, 100, 100, 100, 100, 100]}})
    # b saw 7 phrases, one low: 14.3 %.
    assert bs1534_reference_rule(ratings) == []


# --- BS.1534-3, the anchor ----------------------------------------------------------------------


def test_an_anchor_score_of_exactly_90_is_not_above_90():
    scores = {"a": {"anc": [90] * 10}, "b": {"anc": [91, 91] + [10] * 8}}
    scores |= {p: {"anc": [10] * 10} for p in ("c", "d", "e")}  # so that no phrase is exempt
    assert excluded(bs1534_anchor_rule(table(scores))) == ["b"]  # 2 of 10 = 20 % above 90


def test_an_item_whose_anchor_more_than_25_percent_rate_above_90_counts_against_no_one():
    # Phrase q0: 2 of 7 assessors (28.6 %) rate the anchor above 90, so q0 is exempt.
    low = [10] * 6
    scores = {p: {"anc": [95, 95] + low} for p in ("a", "b")}  # q1 too: also 2 of 7
    scores |= {p: {"anc": [10, 10] + low} for p in ("c", "d", "e", "f", "g")}
    assert bs1534_anchor_rule(table(scores)) == []


def test_an_item_with_exactly_25_percent_above_90_is_not_exempt():
    # q0 and q1: 2 of 8 assessors (25 % exactly) rate the anchor above 90: not exempt, so a and
    # b (2 of 8 phrases, 25 % > 15 %) are excluded.
    low = [10] * 6
    scores = {p: {"anc": [95, 95] + low} for p in ("a", "b")}
    scores |= {p: {"anc": [10, 10] + low} for p in ("c", "d", "e", "f", "g", "h")}
    exclusions = bs1534_anchor_rule(table(scores))
    assert excluded(exclusions) == ["a", "b"]
    assert exclusions[0].rule == BS1534_ANCHOR_RULE


def test_the_exemption_is_reported():
    # q0 is exempt (3 of 4 above 90); a is still out on q1 and q2 (2 of 8 phrases).
    scores = {
        "a": {"anc": [95, 95, 95, 10, 10, 10, 10, 10]},
        "b": {"anc": [95] + [10] * 7},
        "c": {"anc": [95] + [10] * 7},
        "d": {"anc": [10] * 8},
    }
    (exclusion,) = bs1534_anchor_rule(table(scores))
    assert exclusion.participant == "a"
    assert (
        exclusion.detail == "anc scored above 90 on 2 of 8 phrases (25.0% > 15%); 1 phrases exempt"
    )


def test_the_anchor_rule_needs_an_anchor():
    ratings = simulate(seed=1, participants=3, phrases=2)
    with pytest.raises(ValueError, match="0 conditions have the role 'anchor'"):
        bs1534_anchor_rule(ratings)
    assert bs1534_anchor_rule(ratings, anchor="encoder_decoder") == []


# --- post-screening -----------------------------------------------------------------------------


@pytest.mark.slow  # over 1.5 s: not in make test-quick
def test_post_screening_reports_who_went_by_which_rule_and_the_report_before_and_after():
    ratings = simulate(seed=5, participants=10, phrases=4)
    low = ratings.participants[:2]
    scores = ratings.score.copy()
    scores[(ratings.condition == "ground_truth") & (ratings.participant == low[0])] = 5
    scores[(ratings.condition == "ground_truth") & (ratings.participant == low[1])] = 20
    ratings = Ratings(
        ratings.participant, ratings.phrase, ratings.condition, scores, roles=ratings.roles
    )

    exclusions = study_rule(ratings, threshold=30) + bs1534_reference_rule(ratings)
    result = post_screen(ratings, exclusions, model=False)

    assert result.excluded[low[0]] == (STUDY_RULE, BS1534_REFERENCE_RULE)
    assert set(result.excluded) == set(ratings.participants)  # naturalness ratings: see the docs
    assert result.kept == []
    assert result.before.n_participants == 10 and result.after.n_participants == 0

    only_study = post_screen(ratings, study_rule(ratings, threshold=30), model=False)
    assert set(only_study.excluded) == set(low) and len(only_study.kept) == 8
    assert only_study.before == report(ratings, model=False)
    assert only_study.after == report(ratings.without(low), model=False)
    assert only_study.after.n_ratings == 8 * 4 * 4


def test_post_screening_refuses_an_unknown_participant():
    ratings = simulate(seed=5, participants=3, phrases=2)
    with pytest.raises(ValueError, match="'nobody' is not a participant"):
        post_screen(ratings, [Exclusion("nobody", STUDY_RULE, "")], model=False)


# --- attention checks ---------------------------------------------------------------------------


def test_an_answer_exactly_the_tolerance_away_passes():
    answers = {"a": 25.0, "b": 15.0, "c": 25.5, "d": 20.0}
    failures = attention_failures(answers, instructed=20, tolerance=5)
    assert [f.participant for f in failures] == ["c"]
    assert failures[0].reason == "answered 25.5, instructed 20 (more than 5 off)"


def test_a_missing_answer_fails():
    failures = attention_failures({"a": None, "b": math.nan, "c": 20}, instructed=20, tolerance=0)
    assert [(f.participant, f.answer, f.reason) for f in failures] == [
        ("a", None, "no answer"),
        ("b", None, "no answer"),
    ]


def test_each_participant_can_have_their_own_instruction():
    failures = attention_failures({"a": 80, "b": 80}, instructed={"a": 80, "b": 20}, tolerance=2)
    assert [(f.participant, f.instructed) for f in failures] == [("b", 20)]
    with pytest.raises(KeyError):
        attention_failures({"c": 1}, instructed={"a": 80}, tolerance=2)


def test_a_negative_tolerance_is_refused():
    with pytest.raises(ValueError, match="must not be negative"):
        attention_failures({}, instructed=20, tolerance=-1)
