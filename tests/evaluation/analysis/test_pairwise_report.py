"""evaluation.analysis.pairwise_report: every figure of a pairwise design's report recomputed
from the answers (SciPy, statsmodels, the formulas); no database. The answers are SIMULATED
(evaluation.analysis.simulation), never people's."""

import json
import math
from collections import Counter

import numpy as np
import pytest

from evaluation.analysis import pairwise, simulation
from evaluation.analysis.pairwise_report import build_pairwise_report, format_text, to_dict
from evaluation.analysis.population import Population
from tests.evaluation.analysis.formulas import clustered_share, holm, sign_test_p
from tests.evaluation.analysis.test_plots import svg_text

STRENGTHS = {"truth": 1.0, "rnn": 0.35, "random": -0.1, "encdec": -1.25}
CONDITIONS = list(STRENGTHS)


@pytest.fixture(scope="module")
def rows():
    answers = simulation.simulate_pair_answers(STRENGTHS, 16, 12, seed=3)
    return [row | {"time_on_page_s": 10.0 + i % 7} for i, row in enumerate(answers)]


@pytest.fixture(scope="module")
def results(rows):
    return build_pairwise_report(
        rows, CONDITIONS, population=Population(simulated=True), n_resamples=400
    )


def logit_strengths(rows, conditions) -> list[float]:
    """Bradley-Terry as a logistic regression without intercept (statsmodels): P(left wins) =
    logistic(s_left - s_right), the first strength fixed at 0, then centred."""
    import statsmodels.api as sm

    design, won = [], []
    for row in rows:
        if row["answer"] == 0:
            continue
        x = np.zeros(len(conditions))
        x[conditions.index(row["left"])] += 1
        x[conditions.index(row["right"])] -= 1
        design.append(x[1:])
        won.append(1 if row["answer"] > 0 else 0)
    fit = sm.Logit(np.array(won), np.array(design)).fit(disp=0, method="newton", tol=1e-14)
    strengths = np.concatenate([[0.0], fit.params])
    return list(strengths - strengths.mean())


def test_the_win_matrix_and_each_pairs_test_match_the_answers_and_the_formulas(rows, results):
    expected_p = []
    for pair in results.preferences:
        counted = Counter()
        for row in rows:
            if {row["left"], row["right"]} == {pair.a, pair.b}:
                value = row["answer"] if row["left"] == pair.a else -row["answer"]
                counted["a" if value > 0 else "b" if value < 0 else "none"] += 1
        assert (pair.prefer_a, pair.prefer_b, pair.ties) == (
            counted["a"],
            counted["b"],
            counted["none"],
        )
        decided = counted["a"] + counted["b"]
        i, j = CONDITIONS.index(pair.a), CONDITIONS.index(pair.b)
        assert results.win_share[i][j] == pytest.approx(counted["a"] / decided, abs=1e-12)
        assert results.win_share[j][i] == pytest.approx(counted["b"] / decided, abs=1e-12)
        assert results.win_counts[i][j] == results.win_counts[j][i] == decided
        outcomes, nets = [], {}
        for row in rows:
            if {row["left"], row["right"]} == {pair.a, pair.b} and row["answer"]:
                for_a = (row["answer"] > 0) == (row["left"] == pair.a)
                outcomes.append((row["participant"], for_a))
                nets[row["participant"]] = nets.get(row["participant"], 0) + (1 if for_a else -1)
        _, low, high = clustered_share(outcomes)
        assert (pair.share_low, pair.share_high) == pytest.approx((low, high), abs=1e-9)
        up, down = sum(n > 0 for n in nets.values()), sum(n < 0 for n in nets.values())
        assert (pair.participants_a, pair.participants_b) == (up, down)
        assert pair.sign_p == pytest.approx(sign_test_p(up, up + down), abs=1e-12)
        expected_p.append(pair.sign_p)
    assert [p.sign_p_holm for p in results.preferences] == pytest.approx(
        holm(expected_p), abs=1e-12
    )
    assert all(math.isnan(results.win_share[k][k]) for k in range(len(CONDITIONS)))


def test_the_strengths_are_a_logistic_regressions_and_the_intervals_the_bootstraps(rows, results):
    assert [results.strengths[c] for c in CONDITIONS] == pytest.approx(
        logit_strengths(rows, CONDITIONS), abs=1e-9
    )
    intervals, failed = pairwise.bootstrap_strengths(rows, CONDITIONS, n_resamples=400, seed=0)
    assert results.intervals == intervals and results.bootstrap_failed == failed == 0
    for row in results.strength_rows:
        assert row["low"] < row["strength"] < row["high"]


def test_simulated_participants_are_labelled_in_the_notices_captions_and_figures(results):
    assert results.notices == [
        "16 of 16 participants are SIMULATED (manage.py simulate_participants), not people: "
        "these figures show the method, not a result."
    ]
    assert results.caption.startswith("16 participants, 192 answers (12 phrases, 4 conditions)")
    assert results.caption.endswith("SIMULATED participants")
    titles = [f.title for f in results.figures]
    assert titles == ["Win rate per pair of conditions", "Bradley-Terry strengths", "Time on page"]
    for figure in results.figures:
        assert "SIMULATED participants" in svg_text(figure.svg)


def test_the_dict_is_json_and_the_text_has_every_pair_and_strength(results):
    data = to_dict(results)
    json.dumps(data, allow_nan=False)
    assert data["design"] == "pairwise" and data["n_answers"] == 192
    assert len(data["preferences"]) == 6 and set(data["strengths"]) == set(CONDITIONS)
    assert data["intervals"]["truth"]["low"] < data["strengths"]["truth"]
    text = format_text(results)
    assert "truth - rnn" in text and "random - encdec" in text
    assert "over 400 participant resamples (seed 0; 0 without a finite fit left out)" in text


def test_without_a_finite_fit_the_report_says_why_and_keeps_the_rest():
    # truth always preferred: its strength has no finite maximum
    rows = [
        {"participant": p, "phrase": f"x{k}", "left": "truth", "right": other, "answer": 1,
         "time_on_page_s": 5.0}
        for p in range(3) for k, other in enumerate(CONDITIONS[1:])
    ]  # fmt: skip
    results = build_pairwise_report(rows, CONDITIONS, n_resamples=50)
    assert results.strengths is None and "no finite estimate" in results.fit_error
    assert len(results.preferences) == 6
    assert [f.title for f in results.figures] == ["Win rate per pair of conditions", "Time on page"]
    assert "Note: Bradley-Terry: the strengths have no finite estimate" in format_text(results)


def test_fewer_than_two_participants_says_what_is_missing():
    rows = [{"participant": "p", "phrase": "x", "left": "truth", "right": "rnn", "answer": 2}]
    results = build_pairwise_report(rows, CONDITIONS)
    assert results.preferences == [] and results.figures == []
    assert (
        "need at least 2 participants with answers; this experiment has 1 (1 answers)"
        in (results.notices[0])
    )
    json.dumps(to_dict(results), allow_nan=False)
