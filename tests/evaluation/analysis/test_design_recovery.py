"""The pair designs' reports recover known truths from SIMULATED participants (issue 23): 200
seeded runs each of evaluation.analysis.simulation's pairwise answers (known Bradley-Terry
strengths) and speech-appropriateness answers (a known chance, per condition, of preferring the
matched clip), and 200 of its ranking pages (Plackett-Luce orders of the same known strengths,
each participant's own strengths off by a noise of SD 0.2), with 200 more of rankings with no
difference for the tests' false-positive rates. Simulated answers, never people's. Slow: about
50 s together (a quick 20-run ranking check is not marked slow).

"Recovered" is read per condition: its true value inside its 95 % interval in at least 90 % of
the runs, and the estimates in the true order in at least 90 %. All the conditions' intervals
holding their truths at once is rarer (four marginal 95 % intervals: about 0.8 expected; the
runs here give 0.77 for pairwise, 0.85 for appropriateness, 0.775 for ranking), so that is
printed, not asserted."""

import gc

import numpy as np
import pytest

from evaluation.analysis import appropriateness, pairwise, ranking, simulation

RUNS = 200
STRENGTHS = {"truth": 1.0, "rnn": 0.35, "random": -0.1, "encdec": -1.25}
PREFERENCE = {"truth": 0.9, "rnn": 0.7, "random": 0.5}
# Fewer than the report's 10,000 resamples per run, to keep 200 runs quick.
RESAMPLES = 1_000


@pytest.fixture
def no_forced_collections(monkeypatch):
    """statsmodels' Holm step (``multipletests``) calls ``gc.collect()`` on every call, about
    0.1 s each in a test process: 600 of them would double this module's time."""
    monkeypatch.setattr(gc, "collect", lambda generation=2: 0)


@pytest.mark.slow
def test_pairwise_strengths_and_their_order_are_recovered_in_most_runs():
    conditions = list(STRENGTHS)
    truth = np.array([STRENGTHS[c] for c in conditions])
    truth -= truth.mean()  # the fit is centred on 0
    true_order = sorted(conditions, key=STRENGTHS.get)
    inside, ordered, both = np.zeros(len(conditions)), 0, 0
    for seed in range(RUNS):
        answers = simulation.simulate_pair_answers(STRENGTHS, 40, 12, seed=1000 + seed)
        estimate = pairwise.bradley_terry(answers, conditions)
        intervals, _ = pairwise.bootstrap_strengths(answers, conditions, RESAMPLES, seed=seed)
        hits = np.array(
            [
                intervals[c].low <= t <= intervals[c].high
                for c, t in zip(conditions, truth, strict=True)
            ]
        )
        inside += hits
        in_order = sorted(conditions, key=estimate.get) == true_order
        ordered += in_order
        both += in_order and hits.all()
    print(f"pairwise: coverage {inside / RUNS}, order {ordered / RUNS}, both {both / RUNS}")
    assert (inside / RUNS >= 0.9).all()  # each true strength inside its 95 % interval
    assert ordered / RUNS >= 0.9  # the estimates in the true order


@pytest.mark.slow
def test_appropriateness_scores_and_their_order_are_recovered_in_most_runs(no_forced_collections):
    conditions = list(PREFERENCE)
    true_mas = {c: simulation.expected_mas(q) for c, q in PREFERENCE.items()}
    mas_inside, share_inside, ordered, both = np.zeros(3), np.zeros(3), 0, 0
    for seed in range(RUNS):
        answers = simulation.simulate_appropriateness_answers(PREFERENCE, 20, 9, seed=2000 + seed)
        rows = appropriateness.by_condition(answers, conditions)
        mas_hits = np.array([r.mas_low <= true_mas[r.condition] <= r.mas_high for r in rows])
        mas_inside += mas_hits
        share_inside += [r.share_low <= PREFERENCE[r.condition] <= r.share_high for r in rows]
        in_order = [r.condition for r in sorted(rows, key=lambda r: -r.mas)] == conditions
        ordered += in_order
        both += in_order and mas_hits.all()
    print(
        f"appropriateness: MAS {mas_inside / RUNS}, share {share_inside / RUNS}, "
        f"order {ordered / RUNS}, both {both / RUNS}"
    )
    assert (mas_inside / RUNS >= 0.9).all() and (share_inside / RUNS >= 0.9).all()
    assert ordered / RUNS >= 0.9


def ranking_recovery(runs: int, n_participants: int, n_phrases: int, resamples: int):
    """Over ``runs`` seeded runs of SIMULATED rankings (Plackett-Luce of :data:`STRENGTHS`, each
    participant's strengths off by a noise of SD 0.2 of their own): the share of runs in which
    each true (centred) strength is inside its interval, the estimates are in the true order,
    the mean ranks are, and both at once."""
    conditions = list(STRENGTHS)
    truth = np.array([STRENGTHS[c] for c in conditions])
    truth -= truth.mean()
    best_first = sorted(conditions, key=lambda c: -STRENGTHS[c])
    inside, ordered, by_rank, both = np.zeros(len(conditions)), 0, 0, 0
    for seed in range(runs):
        rows = simulation.simulate_rankings(STRENGTHS, n_participants, n_phrases, seed=3000 + seed)
        pages = ranking.pages_from_rows(rows, conditions)
        estimate = ranking.plackett_luce(pages, conditions)
        intervals, _ = ranking.bootstrap_strengths(pages, conditions, resamples, seed=seed)
        hits = np.array(
            [
                intervals[c].low <= t <= intervals[c].high
                for c, t in zip(conditions, truth, strict=True)
            ]
        )
        inside += hits
        in_order = sorted(conditions, key=lambda c: -estimate[c]) == best_first
        ordered += in_order
        means = ranking.mean_ranks(pages, conditions)
        by_rank += [m.condition for m in sorted(means, key=lambda m: m.mean_rank)] == best_first
        both += in_order and hits.all()
    return inside / runs, ordered / runs, by_rank / runs, both / runs


def test_ranking_strengths_and_their_order_are_recovered_in_a_few_runs():
    coverage, ordered, by_rank, _ = ranking_recovery(20, 30, 8, 300)
    assert (coverage >= 0.8).all() and ordered >= 0.8 and by_rank >= 0.8


@pytest.mark.slow
def test_ranking_strengths_and_their_order_are_recovered_in_most_runs():
    coverage, ordered, by_rank, both = ranking_recovery(RUNS, 30, 8, RESAMPLES)
    print(f"ranking: coverage {coverage}, order {ordered}, mean-rank order {by_rank}, both {both}")
    assert (coverage >= 0.9).all()  # each true strength inside its 95 % interval
    assert ordered >= 0.9 and by_rank >= 0.9


@pytest.mark.slow
def test_rankings_with_no_difference_reject_at_about_the_nominal_rate():
    # Equal strengths: the Friedman test rejects at 5 % in about 5 % of the runs, and the Holm-
    # adjusted sign tests reject some pair in at most about 5 % (their family-wise rate).
    equal = dict.fromkeys(STRENGTHS, 0.0)
    conditions = list(equal)
    friedman_rejects, any_pair_rejects = 0, 0
    for seed in range(RUNS):
        rows = simulation.simulate_rankings(equal, 30, 8, seed=4000 + seed)
        pages = ranking.pages_from_rows(rows, conditions)
        friedman_rejects += ranking.friedman(pages, conditions).p < 0.05
        any_pair_rejects += any(p.sign_p_holm < 0.05 for p in ranking.pair_tests(pages, conditions))
    print(
        f"ranking, no difference: Friedman {friedman_rejects / RUNS}, sign tests {any_pair_rejects / RUNS}"
    )
    assert 0.015 <= friedman_rejects / RUNS <= 0.09
    assert any_pair_rejects / RUNS <= 0.08
