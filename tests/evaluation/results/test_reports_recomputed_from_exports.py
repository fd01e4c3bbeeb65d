"""The report of a study through the database, recomputed from its JSON export alone: 30
SIMULATED participants of a single-stimulus (ACR) study, every figure of ``manage.py report
--json``'s dict against SciPy, statsmodels and NumPy (tests/evaluation/analysis/
test_reports_recomputed.py holds the recomputation, and does the same for every design without
the database)."""

import json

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
