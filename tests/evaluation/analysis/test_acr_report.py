"""evaluation.analysis.acr_report: a single-stimulus (ACR / MOS) report, its figures
recomputed with NumPy, SciPy and the formulas; no screening; no database. SIMULATED ratings."""

import numpy as np
import pytest
from scipy import stats

from evaluation.analysis import acr_report
from evaluation.analysis.mushra_report import format_text, to_dict
from tests.evaluation.analysis.formulas import holm

CONDITIONS = ["ground_truth", "rnn", "random_rnn", "encoder_decoder"]
ROLES = {"ground_truth": "reference"}
MEANS = {"ground_truth": 4.1, "rnn": 3.4, "random_rnn": 3.0, "encoder_decoder": 2.2}


@pytest.fixture(scope="module")
def rows():
    """6 SIMULATED participants, 3 phrases, each clip on its own page in a random order."""
    rng = np.random.default_rng(11)
    rows = []
    for p in range(6):
        pages = [(phrase, c) for phrase in range(3) for c in CONDITIONS]
        rng.shuffle(pages)
        for position, (phrase, condition) in enumerate(pages, start=1):
            score = int(np.clip(round(MEANS[condition] + rng.normal(0, 0.8)), 1, 5))
            rows.append({
                "participant": f"s{p}", "phrase": f"utt-{phrase}", "condition": condition,
                "role": ROLES.get(condition, "system"), "score": score, "position": position,
                "time_on_page_s": 6.0 + position % 4, "simulated": True,
            })  # fmt: skip
    rows.sort(key=lambda r: (r["participant"], r["position"]))
    rows.insert(0, rows.pop(next(i for i, r in enumerate(rows) if r["condition"] == "rnn")))
    return rows


@pytest.fixture(scope="module")
def results(rows):
    return acr_report.build_acr_report(rows, CONDITIONS)


def participant_means(rows, condition):
    people = sorted({r["participant"] for r in rows})
    return [
        np.mean([r["score"] for r in rows if r["participant"] == p and r["condition"] == condition])
        for p in people
    ]


def test_conditions_come_in_the_experiments_order_with_their_mos_and_interval(rows, results):
    assert rows[0]["condition"] == "rnn"  # first seen, yet listed in the experiment's order
    summaries = results.before.conditions
    assert [c.condition for c in summaries] == CONDITIONS
    for c in summaries:
        scores = [r["score"] for r in rows if r["condition"] == c.condition]
        means = participant_means(rows, c.condition)
        assert c.mean == pytest.approx(np.mean(scores), abs=1e-12)
        assert c.participant_mean == pytest.approx(np.mean(means), abs=1e-12)
        interval = stats.t.interval(0.95, len(means) - 1, np.mean(means), stats.sem(means))
        assert (c.ci_low, c.ci_high) == pytest.approx(interval, abs=1e-9)


def test_pairs_are_paired_t_tests_over_participant_means_with_holm(rows, results):
    pairs = results.before.pairs
    for pair in pairs:
        expected = stats.ttest_rel(participant_means(rows, pair.a), participant_means(rows, pair.b))
        assert (pair.paired_t, pair.paired_p) == pytest.approx(
            (expected.statistic, expected.pvalue), abs=1e-9
        )
    assert [p.paired_p_holm for p in pairs] == pytest.approx(
        holm([p.paired_p for p in pairs]), abs=1e-12
    )


def test_no_screening_rule_applies_and_the_report_says_so(results):
    assert results.design == "acr" and results.rules == [] and results.excluded == {}
    assert results.screening_notes == [acr_report.SCREENING_NOTE]
    assert results.after is not None and results.n_kept == 6
    text = format_text(results)
    assert "Design: single stimulus, five categories: 5 Excellent" in text
    assert "BS.1534-3" not in "; ".join(results.rules)
    assert to_dict(results)["design"] == "acr"


def test_the_figures_are_the_mos_with_its_interval_and_time_on_page(results):
    assert [f.title for f in results.figures] == [
        "Mean opinion score per condition",
        "Time on page",
    ]
    assert "SIMULATED participants" in results.figures[0].caption
    assert results.notices[0].startswith("6 of 6 participants are SIMULATED")
