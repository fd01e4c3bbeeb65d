"""evaluation.analysis.appropriateness: matched against mismatched, each figure recomputed with
SciPy and the formulas, and the draw of mismatches; no database."""

import math

import numpy as np
import pytest
from scipy import stats

from evaluation.analysis import appropriateness as ap
from tests.evaluation.analysis.formulas import clustered_share, holm, sign_test_p

CONDITIONS = ["truth", "rnn", "random"]


def simulated(seed: int, n_participants: int = 12, per_condition: int = 6):
    """Answers whose true appropriateness falls from truth to random (SIMULATED, not people)."""
    rng = np.random.default_rng(seed)
    leaning = {"truth": 0.8, "rnn": 0.4, "random": 0.0}
    rows = []
    for p in range(n_participants):
        for condition in CONDITIONS:
            for _ in range(per_condition):
                score = int(np.clip(round(rng.normal(leaning[condition], 1.2)), -2, 2))
                rows.append({"participant": p, "condition": condition, "score": score})
    return rows


def test_an_answer_is_scored_from_the_matched_side():
    assert ap.score_for("left", 2) == 2 and ap.score_for("right", 2) == -2
    assert ap.score_for("right", -1) == 1
    with pytest.raises(ValueError, match="one of"):
        ap.score_for("left", 5)
    with pytest.raises(ValueError, match="'left' or 'right'"):
        ap.score_for("middle", 1)


def test_each_conditions_figures_are_over_participants_and_match_scipy_and_statsmodels():
    answers = simulated(seed=2, per_condition=3)
    answers = answers[: len(answers) - 2]  # the last participant answers less: unequal counts
    rows = ap.by_condition(answers, CONDITIONS)
    for row in rows:
        mine = [a for a in answers if a["condition"] == row.condition]
        scores = np.array([a["score"] for a in mine])
        people = sorted({a["participant"] for a in mine})
        own = np.array(
            [np.mean([a["score"] for a in mine if a["participant"] == p]) for p in people]
        )
        assert row.n == len(scores) and row.n_participants == len(people)
        assert row.mas == pytest.approx(own.mean(), abs=1e-12)
        low, high = stats.t.interval(0.95, len(own) - 1, own.mean(), stats.sem(own))
        assert (row.mas_low, row.mas_high) == pytest.approx((low, high), abs=1e-9)
        matched, mismatched = int((scores > 0).sum()), int((scores < 0).sum())
        assert (row.prefer_matched, row.prefer_mismatched) == (matched, mismatched)
        assert row.ties == int((scores == 0).sum())
        share, share_low, share_high = clustered_share(
            [(a["participant"], a["score"] > 0) for a in mine if a["score"]]
        )
        assert row.share_matched == pytest.approx(share, abs=1e-12)
        assert (row.share_low, row.share_high) == pytest.approx((share_low, share_high), abs=1e-9)
        nets = [sum(np.sign(a["score"]) for a in mine if a["participant"] == p) for p in people]
        up, down = sum(n > 0 for n in nets), sum(n < 0 for n in nets)
        assert (row.participants_matched, row.participants_mismatched) == (up, down)
        assert row.participants_even == len(people) - up - down
        assert row.binomial_p == pytest.approx(sign_test_p(up, up + down), abs=1e-12)
    assert [r.binomial_p_holm for r in rows] == pytest.approx(
        holm([r.binomial_p for r in rows]), abs=1e-12
    )


def test_conditions_are_compared_on_each_participants_own_score():
    answers = simulated(seed=4)
    pairs = ap.compare_conditions(answers, CONDITIONS)
    assert [(p.a, p.b) for p in pairs] == [("truth", "rnn"), ("truth", "random"), ("rnn", "random")]
    for pair in pairs:
        people = sorted({a["participant"] for a in answers})

        def mean_of(condition, person):
            return np.mean(
                [
                    a["score"]
                    for a in answers
                    if a["condition"] == condition and a["participant"] == person
                ]
            )

        x = [mean_of(pair.a, p) for p in people]
        y = [mean_of(pair.b, p) for p in people]
        expected = stats.ttest_rel(x, y)
        assert pair.n_paired == len(people)
        assert pair.paired_t == pytest.approx(expected.statistic, abs=1e-9)
        assert pair.paired_p == pytest.approx(expected.pvalue, abs=1e-9)
        assert pair.mean_difference == pytest.approx(np.mean(x) - np.mean(y), abs=1e-12)
    assert [p.paired_p_holm for p in pairs] == pytest.approx(
        holm([p.paired_p for p in pairs]), abs=1e-12
    )


def test_a_condition_without_answers_has_no_figures():
    (row,) = ap.by_condition([], ["truth"])
    assert row.n == 0 and math.isnan(row.mas) and math.isnan(row.binomial_p_holm)
    (pair,) = ap.compare_conditions([{"participant": 1, "condition": "a", "score": 1}], ["a", "b"])
    assert pair.n_paired == 0 and math.isnan(pair.paired_p)


@pytest.mark.parametrize("n", [2, 3, 4, 5, 9, 36])
def test_no_phrase_is_mismatched_with_itself_and_lengths_stay_close(n):
    rng = np.random.default_rng(n)
    durations = {f"p{i}": float(d) for i, d in enumerate(rng.uniform(5, 9, n))}
    ordered = sorted(durations, key=durations.get)
    for seed in range(30):
        partners = ap.mismatch_partners(durations, seed)
        assert set(partners) == set(durations)
        assert sorted(partners.values()) == sorted(durations)  # every motion used once
        assert all(partners[p] != p for p in partners)
        for phrase, other in partners.items():  # partners sit within a run of three neighbours
            assert abs(ordered.index(phrase) - ordered.index(other)) <= 2
    assert ap.mismatch_partners(durations, 1) == ap.mismatch_partners(durations, 1)


def test_one_phrase_cannot_be_mismatched():
    with pytest.raises(ValueError, match="at least two phrases"):
        ap.mismatch_partners({"only": 6.0}, 0)
