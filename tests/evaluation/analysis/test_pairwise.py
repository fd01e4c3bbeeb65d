"""evaluation.analysis.pairwise: preferences per pair, Bradley-Terry strengths and the pair
draw, each figure recomputed independently (SciPy, statsmodels, formulas); no database."""

import math
from collections import Counter
from itertools import combinations

import numpy as np
import pytest

from evaluation.analysis import pairwise
from tests.evaluation.analysis.formulas import clustered_share, holm, sign_test_p

CONDITIONS = ["truth", "rnn", "random", "encdec"]
TRUE_STRENGTHS = {"truth": 1.0, "rnn": 0.35, "random": -0.1, "encdec": -1.25}


def simulated(n_participants: int, n_pages: int, seed: int, strengths=TRUE_STRENGTHS):
    """Answers of people whose preferences follow Bradley-Terry ``strengths``; a preference
    shown as +-1 or +-2 at random, and 15 % of answers 'no preference'."""
    rng = np.random.default_rng(seed)
    rows = []
    for p in range(n_participants):
        for left, right in pairwise.pair_schedule(CONDITIONS, n_pages, seed * 1000 + p):
            if rng.random() < 0.15:
                answer = 0
            else:
                p_left = 1 / (1 + math.exp(strengths[right] - strengths[left]))
                sign = 1 if rng.random() < p_left else -1
                answer = sign * int(rng.integers(1, 3))
            rows.append({"participant": p, "left": left, "right": right, "answer": answer})
    return rows


def test_an_answer_is_read_for_either_side():
    assert pairwise.answer_for("x", "y", 2, "x") == 2
    assert pairwise.answer_for("x", "y", 2, "y") == -2
    assert pairwise.answer_for("x", "y", 0, "y") == 0
    with pytest.raises(ValueError, match="one of"):
        pairwise.answer_for("x", "y", 3, "x")
    with pytest.raises(ValueError, match="neither side"):
        pairwise.answer_for("x", "y", 1, "z")


def test_each_pairs_share_interval_and_sign_test_are_over_participants():
    answers = simulated(12, 12, seed=3)
    rows = pairwise.preferences(answers, CONDITIONS)
    assert [(r.a, r.b) for r in rows] == list(combinations(CONDITIONS, 2))
    expected_p = []
    for row in rows:
        counted, nets, outcomes = Counter(), {}, []
        for answer in answers:
            if {answer["left"], answer["right"]} == {row.a, row.b}:
                value = answer["answer"] if answer["left"] == row.a else -answer["answer"]
                counted["a" if value > 0 else "b" if value < 0 else "tie"] += 1
                nets[answer["participant"]] = nets.get(answer["participant"], 0) + np.sign(value)
                if value:
                    outcomes.append((answer["participant"], value > 0))
        assert (row.prefer_a, row.prefer_b, row.ties) == (
            counted["a"],
            counted["b"],
            counted["tie"],
        )
        decided = row.prefer_a + row.prefer_b
        assert row.n == decided + row.ties
        share, low, high = clustered_share(outcomes)
        assert row.share_a == pytest.approx(share, abs=1e-12)
        assert (row.share_low, row.share_high) == pytest.approx((low, high), abs=1e-9)
        # the sign test counts participants: each one's net preference, those at 0 dropped
        for_a, for_b = sum(n > 0 for n in nets.values()), sum(n < 0 for n in nets.values())
        assert (row.n_participants, row.participants_a, row.participants_b) == (
            len(nets),
            for_a,
            for_b,
        )
        assert row.participants_even == len(nets) - for_a - for_b
        assert row.sign_p == pytest.approx(sign_test_p(for_a, for_a + for_b), abs=1e-9)
        expected_p.append(row.sign_p)
    assert [r.sign_p_holm for r in rows] == pytest.approx(holm(expected_p), abs=1e-12)


def test_a_pair_never_shown_has_no_share_and_no_test():
    answers = [{"participant": 1, "left": "truth", "right": "rnn", "answer": 1}]
    rows = {(r.a, r.b): r for r in pairwise.preferences(answers, CONDITIONS)}
    assert rows[("truth", "rnn")].sign_p_holm == pytest.approx(1.0)
    unseen = rows[("random", "encdec")]
    assert unseen.n == 0 and math.isnan(unseen.share_a) and math.isnan(unseen.sign_p_holm)


def test_bradley_terry_agrees_with_a_logistic_regression_fitted_by_statsmodels():
    import statsmodels.api as sm

    answers = simulated(20, 12, seed=5)
    strengths = pairwise.bradley_terry(answers, CONDITIONS)
    # P(a beats b) = logistic(s_a - s_b): a logit without intercept on +1 / -1 columns, the
    # first condition's strength fixed at 0.
    rows, outcome = [], []
    for answer in answers:
        if answer["answer"] == 0:
            continue
        x = np.zeros(len(CONDITIONS))
        x[CONDITIONS.index(answer["left"])] += 1
        x[CONDITIONS.index(answer["right"])] -= 1
        rows.append(x[1:])
        outcome.append(1 if answer["answer"] > 0 else 0)
    fit = sm.Logit(np.array(outcome), np.array(rows)).fit(disp=0, method="newton", tol=1e-14)
    logit = np.concatenate([[0.0], fit.params])
    logit -= logit.mean()
    assert [strengths[c] for c in CONDITIONS] == pytest.approx(list(logit), abs=1e-9)
    assert sum(strengths.values()) == pytest.approx(0.0, abs=1e-12)


def test_no_fit_when_a_condition_is_never_beaten():
    answers = [
        {"participant": 1, "left": "truth", "right": other, "answer": 2} for other in CONDITIONS[1:]
    ] + [{"participant": 1, "left": "rnn", "right": "random", "answer": 1}]
    with pytest.raises(pairwise.NoFit, match="no finite estimate"):
        pairwise.bradley_terry(answers, CONDITIONS)


def test_bootstrap_intervals_are_seeded_and_hold_the_estimate():
    answers = simulated(15, 12, seed=8)
    first, failed = pairwise.bootstrap_strengths(answers, CONDITIONS, n_resamples=300, seed=4)
    again, _ = pairwise.bootstrap_strengths(answers, CONDITIONS, n_resamples=300, seed=4)
    assert first == again and failed == 0
    estimate = pairwise.bradley_terry(answers, CONDITIONS)
    for condition in CONDITIONS:
        assert first[condition].low < estimate[condition] < first[condition].high


def test_the_bootstrap_fits_each_resample_as_a_loop_of_choix_fits_does():
    import choix

    answers = simulated(15, 12, seed=8)
    intervals, failed = pairwise.bootstrap_strengths(answers, CONDITIONS, n_resamples=300, seed=4)
    # The same resamples (the same draws of the same generator), each fitted by choix's I-LSR.
    index = {c: i for i, c in enumerate(CONDITIONS)}
    wins_of = {}
    for answer in answers:
        wins_of.setdefault(answer["participant"], []).extend(pairwise._wins([answer], index))
    people, rng, fits = list(wins_of), np.random.default_rng(4), []
    for _ in range(300):
        chosen = rng.integers(0, len(people), len(people))
        wins = [w for i in chosen for w in wins_of[people[i]]]
        fit = choix.ilsr_pairwise(len(CONDITIONS), wins, alpha=0.0, tol=1e-12, max_iter=10_000)
        fits.append(fit - fit.mean())
    low, high = np.percentile(np.array(fits), [2.5, 97.5], axis=0)
    assert failed == 0
    assert [intervals[c].low for c in CONDITIONS] == pytest.approx(list(low), abs=1e-8)
    assert [intervals[c].high for c in CONDITIONS] == pytest.approx(list(high), abs=1e-8)


def test_a_resample_without_a_finite_fit_is_left_out_and_counted():
    # Participant 0 alone never lets "encdec" win: a resample of only them has no finite fit.
    answers = [
        {"participant": 0, "left": a, "right": b, "answer": 1}
        for a, b in combinations(CONDITIONS, 2)
    ] + [
        {"participant": 1, "left": a, "right": b, "answer": -1}
        for a, b in combinations(CONDITIONS, 2)
    ]
    _, failed = pairwise.bootstrap_strengths(answers, CONDITIONS, n_resamples=400, seed=1)
    assert 150 < failed < 250  # a resample of two draws one person twice half the time


@pytest.mark.slow
def test_simulated_participants_preferences_are_recovered():
    # The true strengths inside their 95 % intervals, and the true order from the estimates,
    # in most seeded runs (issue 23 asks 90 % of 200 runs: here 30 runs of 300 resamples).
    inside, ordered, runs = 0, 0, 30
    for seed in range(runs):
        answers = simulated(24, 12, seed=100 + seed)
        estimate = pairwise.bradley_terry(answers, CONDITIONS)
        intervals, _ = pairwise.bootstrap_strengths(answers, CONDITIONS, n_resamples=300, seed=seed)
        truth = np.array([TRUE_STRENGTHS[c] for c in CONDITIONS])
        truth -= truth.mean()
        inside += sum(
            intervals[c].low <= t <= intervals[c].high
            for c, t in zip(CONDITIONS, truth, strict=False)
        )
        ordered += sorted(CONDITIONS, key=estimate.get) == sorted(
            CONDITIONS, key=TRUE_STRENGTHS.get
        )
    assert inside / (runs * len(CONDITIONS)) >= 0.9
    assert ordered / runs >= 0.9


@pytest.mark.parametrize("n_pages", [1, 5, 6, 9, 12, 13])
def test_the_draw_shows_every_pair_as_evenly_as_the_pages_allow(n_pages):
    pairs = list(combinations(CONDITIONS, 2))
    for seed in range(20):
        pages = pairwise.pair_schedule(CONDITIONS, n_pages, seed)
        assert len(pages) == n_pages and all(left != right for left, right in pages)
        shown = Counter(frozenset(page) for page in pages)
        counts = [shown[frozenset(p)] for p in pairs]
        assert max(counts) - min(counts) <= 1
        for a, b in pairs:  # sides alternate between a pair's showings
            on_left = sum(page == (a, b) for page in pages)
            on_right = sum(page == (b, a) for page in pages)
            assert abs(on_left - on_right) <= 1
        sides = Counter(left for left, _ in pages)
        assert all(abs(sides[c] - sum(c in p for p in pages) / 2) <= 1.5 for c in CONDITIONS)


def test_over_participants_every_pair_and_side_comes_up_alike():
    totals, left_of = Counter(), Counter()
    for seed in range(600):
        for left, right in pairwise.pair_schedule(CONDITIONS, 9, seed):  # 9 pages, 6 pairs
            totals[frozenset((left, right))] += 1
            left_of[(left, right)] += 1
    expected = 600 * 9 / 6
    assert all(abs(n - expected) / expected < 0.05 for n in totals.values())
    for a, b in combinations(CONDITIONS, 2):
        both = left_of[(a, b)] + left_of[(b, a)]
        assert abs(left_of[(a, b)] / both - 0.5) < 0.05


def test_the_draw_is_the_same_for_the_same_seed_and_refuses_what_it_cannot_draw():
    assert pairwise.pair_schedule(CONDITIONS, 9, 7) == pairwise.pair_schedule(CONDITIONS, 9, 7)
    assert pairwise.pair_schedule(CONDITIONS, 9, 7) != pairwise.pair_schedule(CONDITIONS, 9, 8)
    with pytest.raises(ValueError, match="at least two conditions"):
        pairwise.pair_schedule(["only"], 3, 0)
    with pytest.raises(ValueError, match="at least 1"):
        pairwise.pair_schedule(CONDITIONS, 0, 0)
