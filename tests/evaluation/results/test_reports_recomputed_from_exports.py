"""The report of a study through the database, recomputed from its JSON export alone: 30
SIMULATED participants of a single-stimulus (ACR) study, every figure of ``manage.py report
--json``'s dict against SciPy, statsmodels and NumPy (tests/evaluation/analysis/
test_reports_recomputed.py holds the recomputation, and does the same for every design without
the database)."""

import json

import numpy as np
import pytest

from evaluation.analysis.population import Population
from evaluation.results import downloads
from tests.evaluation.analysis.test_reports_recomputed import check_rating_report
from tests.evaluation.results.design_answers import answer, design_experiment

# The statistics are its subject; the export's queries are tested on both databases in
# test_export.py.
pytestmark = [pytest.mark.django_db, pytest.mark.engine_independent]
SIMULATED = Population(simulated=True)


@pytest.mark.slow  # 30 participants through the database, a report and its recomputation
def test_the_acr_report_equals_its_recomputation_from_the_json_export(clips):
    experiment = design_experiment(clips, "acr", phrase_count=3)
    answer(experiment, 30, seed=5, simulated=True)
    exported = json.loads(downloads.export(experiment, "json", SIMULATED).text)
    assert exported["experiment"]["participants"] == exported["experiment"]["completed"] == 30
    rows = exported["ratings"]
    data = downloads.report_dict(downloads.report(experiment, figures=False, population=SIMULATED))
    checked = check_rating_report(data, rows)
    assert len(checked) > 250


def plackett_luce_by_gradient(pages: list[list[str]], conditions: list[str]) -> dict:
    """The Plackett-Luce strengths maximising the rankings' likelihood by SciPy's BFGS (not
    choix's I-LSR, which the report uses), centred on 0."""
    from scipy.optimize import minimize
    from scipy.special import logsumexp

    index = {c: i for i, c in enumerate(conditions)}
    orders = [[index[c] for c in page] for page in pages]

    def negative_log_likelihood(free):
        s = np.concatenate([[0.0], free])
        return -sum(s[o[j]] - logsumexp(s[o[j:]]) for o in orders for j in range(len(o) - 1))

    fitted = minimize(negative_log_likelihood, np.zeros(len(conditions) - 1), method="BFGS",
                      options={"gtol": 1e-9})  # fmt: skip
    s = np.concatenate([[0.0], fitted.x])
    return dict(zip(conditions, s - s.mean(), strict=True))


@pytest.mark.slow  # 20 participants through the database, a report and its recomputation
def test_the_ranking_report_equals_its_recomputation_from_the_json_export(clips):
    from scipy import stats

    experiment = design_experiment(clips, "ranking", phrase_count=3)
    answer(experiment, 20, seed=5, simulated=True)
    exported = json.loads(downloads.export(experiment, "json", SIMULATED).text)
    rows = exported["rankings"]
    assert len(rows) == 20 * 3 * 4 and exported["experiment"]["design"] == "ranking"
    data = downloads.report_dict(downloads.report(experiment, figures=False, population=SIMULATED))
    conditions = data["conditions"]
    people = sorted({row["participant"] for row in rows})
    sums = np.zeros((len(people), len(conditions)))
    pages: dict = {}
    for row in rows:
        sums[people.index(row["participant"]), conditions.index(row["condition"])] += row["rank"]
        pages.setdefault((row["participant"], row["phrase"]), []).append(row)
    expected = stats.friedmanchisquare(*(sums / 3).T)
    assert data["friedman"]["statistic"] == pytest.approx(expected.statistic, rel=1e-9)
    assert data["friedman"]["p"] == pytest.approx(expected.pvalue, rel=1e-9)
    n, k = sums.shape
    assert data["friedman"]["kendall_w"] == pytest.approx(expected.statistic / (n * (k - 1)))
    orders = [[r["condition"] for r in sorted(page, key=lambda r: r["rank"])]
              for page in pages.values()]  # fmt: skip
    strengths = plackett_luce_by_gradient(orders, conditions)
    for condition in conditions:
        assert data["strengths"][condition] == pytest.approx(strengths[condition], abs=1e-4)
    means = {c["condition"]: c["mean_rank"] for c in data["mean_ranks"]}
    for j, condition in enumerate(conditions):
        assert means[condition] == pytest.approx((sums[:, j] / 3).mean())
