"""The pair designs' reports recover known truths from SIMULATED participants (issue 23): 200
seeded runs each of evaluation.analysis.simulation's pairwise answers (known Bradley-Terry
strengths) and speech-appropriateness answers (a known chance, per condition, of preferring the
matched clip). Simulated answers, never people's. Slow: about 20 s together.

"Recovered" is read per condition: its true value inside its 95 % interval in at least 90 % of
the runs, and the estimates in the true order in at least 90 %. All the conditions' intervals
holding their truths at once is rarer (four marginal 95 % intervals: about 0.8 expected; the
runs here give 0.77 for pairwise, 0.85 for appropriateness), so that is printed, not asserted."""

import gc

import numpy as np
import pytest

from evaluation.analysis import appropriateness, pairwise, simulation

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
