"""evaluation.analysis.appropriateness_report: every figure of a speech-appropriateness report
recomputed with SciPy and the formulas; no database. SIMULATED answers, never people's."""

import json

import numpy as np
import pytest
from scipy import stats

from evaluation.analysis import simulation
from evaluation.analysis.appropriateness_report import (
    build_appropriateness_report,
    format_text,
    to_dict,
)
from tests.evaluation.analysis.formulas import clustered_share, holm, sign_test_p
from tests.evaluation.analysis.test_plots import svg_text

PREFERENCE = {"truth": 0.85, "rnn": 0.7, "random": 0.5}
CONDITIONS = list(PREFERENCE)


@pytest.fixture(scope="module")
def rows():
    answers = simulation.simulate_appropriateness_answers(PREFERENCE, 12, 9, seed=2)
    return [row | {"time_on_page_s": 8.0 + i % 5} for i, row in enumerate(answers)]


@pytest.fixture(scope="module")
def results(rows):
    return build_appropriateness_report(rows, CONDITIONS)


def test_the_rows_score_each_answer_from_the_matched_side(rows):
    for row in rows:
        matched = row["left"] if row["matched_side"] == "left" else row["right"]
        assert matched == row["condition"]
        assert row["score"] == (row["answer"] if row["matched_side"] == "left" else -row["answer"])


def test_each_conditions_mas_share_and_test_are_over_participants(rows, results):
    assert [c.condition for c in results.by_condition] == CONDITIONS
    for c in results.by_condition:
        mine = [r for r in rows if r["condition"] == c.condition]
        scores = np.array([r["score"] for r in mine], float)
        people = sorted({r["participant"] for r in mine})
        own = [np.mean([r["score"] for r in mine if r["participant"] == p]) for p in people]
        assert c.n == len(scores) and c.mas == pytest.approx(np.mean(own), abs=1e-12)
        interval = stats.t.interval(0.95, len(own) - 1, np.mean(own), stats.sem(own))
        assert (c.mas_low, c.mas_high) == pytest.approx(interval, abs=1e-9)
        matched, mismatched = int((scores > 0).sum()), int((scores < 0).sum())
        assert (c.prefer_matched, c.prefer_mismatched, c.ties) == (
            matched, mismatched, len(scores) - matched - mismatched,
        )  # fmt: skip
        _, low, high = clustered_share(
            [(r["participant"], r["score"] > 0) for r in mine if r["score"]]
        )
        assert (c.share_low, c.share_high) == pytest.approx((low, high), abs=1e-9)
        nets = [sum(np.sign(r["score"]) for r in mine if r["participant"] == p) for p in people]
        up, down = sum(n > 0 for n in nets), sum(n < 0 for n in nets)
        assert c.binomial_p == pytest.approx(sign_test_p(up, up + down), abs=1e-12)
    assert [c.binomial_p_holm for c in results.by_condition] == pytest.approx(
        holm([c.binomial_p for c in results.by_condition]), abs=1e-12
    )


def test_pairs_compare_each_participants_own_mas_with_a_paired_t_test(rows, results):
    own = {}
    for row in rows:
        own.setdefault((row["participant"], row["condition"]), []).append(row["score"])
    people = sorted({row["participant"] for row in rows})
    for pair in results.pairs:
        both = [p for p in people if (p, pair.a) in own and (p, pair.b) in own]
        x = [np.mean(own[(p, pair.a)]) for p in both]
        y = [np.mean(own[(p, pair.b)]) for p in both]
        expected = stats.ttest_rel(x, y)
        assert pair.n_paired == len(both)
        assert pair.mean_difference == pytest.approx(np.mean(np.subtract(x, y)), abs=1e-12)
        assert (pair.paired_t, pair.paired_p) == pytest.approx(
            (expected.statistic, expected.pvalue), abs=1e-9
        )
    assert [p.paired_p_holm for p in results.pairs] == pytest.approx(
        holm([p.paired_p for p in results.pairs]), abs=1e-12
    )


def test_the_figures_the_notice_the_dict_and_the_text(results):
    assert "SIMULATED" in results.notices[0] and results.caption.endswith("SIMULATED participants")
    assert [f.title for f in results.figures] == [
        "Mean appropriateness score per condition", "Time on page",
    ]  # fmt: skip
    assert "SIMULATED participants" in svg_text(results.figures[0].svg)
    data = to_dict(results)
    json.dumps(data, allow_nan=False)
    assert data["design"] == "appropriateness" and len(data["by_condition"]) == 3
    text = format_text(results)
    assert "Design: speech appropriateness" in text and "truth - rnn" in text


def test_fewer_than_two_participants_says_what_is_missing():
    rows = [{"participant": "p", "phrase": "x", "left": "truth", "right": "truth_mismatched",
             "answer": 1, "condition": "truth", "matched_side": "left", "score": 1}]  # fmt: skip
    results = build_appropriateness_report(rows, CONDITIONS)
    assert results.by_condition == [] and "need at least 2 participants" in results.notices[0]
