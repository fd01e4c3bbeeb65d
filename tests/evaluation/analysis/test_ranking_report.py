"""evaluation.analysis.ranking_report and the ranking export records: the report's figures are
those of evaluation.analysis.ranking recomputed here (SciPy), its JSON and text carry them, and
too few participants or no finite fit give a stated result, never an exception; no database.
The rankings are SIMULATED (evaluation.analysis.simulation), never people's."""

import csv
import io
import json
import math

import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from scipy import stats

from evaluation.analysis import exports, ranking, simulation
from evaluation.analysis.population import Population
from evaluation.analysis.ranking_report import (
    MEAN_RANK_TITLE,
    STRENGTH_TITLE,
    build_ranking_report,
    format_text,
    to_dict,
)
from tests.evaluation.analysis.test_plots import svg_text

STRENGTHS = {"truth": 1.0, "rnn": 0.35, "random": -0.1, "encdec": -1.25}
CONDITIONS = list(STRENGTHS)


@pytest.fixture(scope="module")
def rows():
    return simulation.simulate_rankings(STRENGTHS, 12, 6, seed=3)


@pytest.fixture(scope="module")
def results(rows):
    return build_ranking_report(
        rows, CONDITIONS, population=Population(simulated=True), n_resamples=400
    )


def test_the_report_holds_the_rankings_figures(rows, results):
    pages = ranking.pages_from_rows(rows, CONDITIONS)
    assert (results.n_participants, results.n_simulated, results.n_pages) == (12, 12, 72)
    assert results.mean_ranks == ranking.mean_ranks(pages, CONDITIONS)
    assert results.pairs == ranking.pair_tests(pages, CONDITIONS)
    assert results.strengths == ranking.plackett_luce(pages, CONDITIONS)
    assert results.intervals == ranking.bootstrap_strengths(pages, CONDITIONS, 400, seed=0)[0]
    # Rank sums first, divided once: equal sums give equal floats. (Adding rank / 6 six times
    # gives means a few bits apart where they are equal, and SciPy then ranks ties apart: 25.1
    # here instead of 27.64, the float near-ties that issue 29 removed from the Wilcoxon test.)
    sums = np.zeros((12, 4))
    people = sorted({row["participant"] for row in rows})
    for row in rows:
        sums[people.index(row["participant"]), CONDITIONS.index(row["condition"])] += row["rank"]
    expected = stats.friedmanchisquare(*(sums / 6).T)
    assert results.friedman.statistic == pytest.approx(expected.statistic, rel=1e-9)
    assert results.friedman.p == pytest.approx(expected.pvalue, rel=1e-9)
    assert "SIMULATED" in results.notices[0] and "SIMULATED participants" in results.caption
    assert results.caption.startswith("12 participants, 72 pages ranked (6 phrases, 4 conditions)")


def test_the_json_and_the_text_carry_every_figure(results):
    data = json.loads(json.dumps(to_dict(results), allow_nan=False))
    assert data["design"] == "ranking" and "figures" not in data
    assert data["friedman"]["kendall_w"] == pytest.approx(results.friedman.kendall_w)
    assert [r["condition"] for r in data["mean_ranks"]] == CONDITIONS
    assert data["strengths"]["truth"] == pytest.approx(results.strengths["truth"])
    assert len(data["pairs"]) == 6
    text = format_text(results)
    assert f"chi2(3) = {results.friedman.statistic:.3f}" in text
    assert f"Kendall's W = {results.friedman.kendall_w:.3f}" in text
    assert "400 participant resamples" in text and "truth - rnn" in text


def test_the_figures_say_what_they_show_over_what(results):
    titles = [figure.title for figure in results.figures]
    assert titles == ["Mean rank per condition", "Plackett-Luce strengths", "Time on page"]
    for figure in results.figures:
        text = svg_text(figure.svg)
        assert results.caption in text
    assert MEAN_RANK_TITLE in svg_text(results.figures[0].svg)
    assert STRENGTH_TITLE in svg_text(results.figures[1].svg)
    assert "Time on page (72 pages)" in svg_text(results.figures[2].svg)  # one time a page


@pytest.mark.parametrize("title", [MEAN_RANK_TITLE, STRENGTH_TITLE])
def test_each_title_fits_the_narrowest_figure(title):
    # plots.interval_plot draws max(6, k + 3) inches wide: 6 inches for two or three conditions.
    figure = Figure(figsize=(6.0, 4.5))
    canvas = FigureCanvasAgg(figure)
    axes = figure.add_subplot()
    drawn = axes.set_title(title)
    figure.tight_layout()
    canvas.draw()
    box, page = drawn.get_window_extent(), figure.bbox
    assert page.x0 <= box.x0 and box.x1 <= page.x1


def test_one_participant_gets_a_notice_and_no_figures():
    alone = build_ranking_report(simulation.simulate_rankings(STRENGTHS, 1, 4, seed=1), CONDITIONS)
    assert alone.n_participants == 1 and alone.mean_ranks == [] and alone.friedman is None
    assert "at least 2 participants" in alone.notices[-1]
    assert "Design: ranking" in format_text(alone)
    assert json.dumps(to_dict(alone), allow_nan=False)


def test_two_participants_get_every_figure_or_a_stated_reason():
    two = build_ranking_report(
        simulation.simulate_rankings(STRENGTHS, 2, 3, seed=4), CONDITIONS, n_resamples=300
    )
    assert math.isfinite(two.friedman.p) and len(two.pairs) == 6
    if two.strengths is None or two.intervals is None:
        assert two.fit_error
    else:
        assert two.bootstrap_failed > 0  # a resample of one person twice often has no fit
    assert json.dumps(to_dict(two), allow_nan=False)


def test_no_finite_fit_is_said_and_the_rest_is_computed():
    rng, rows = np.random.default_rng(0), []
    for p in range(4):
        for q in range(3):
            order = ["truth", *rng.permutation(CONDITIONS[1:]).tolist()]
            rows += [
                {"participant": p, "phrase": q, "condition": c, "rank": r}
                for r, c in enumerate(order, start=1)
            ]
    report = build_ranking_report(rows, CONDITIONS, n_resamples=100)
    assert report.strengths is None and "no finite estimate" in report.fit_error
    assert report.mean_ranks[0].mean_rank == 1.0 and math.isfinite(report.friedman.p)
    assert [f.title for f in report.figures] == ["Mean rank per condition", "Time on page"]
    assert "Note: Plackett-Luce" in format_text(report)


def test_the_export_records_are_one_per_ranked_clip_with_the_attention_column(rows):
    extra = [row | {"experiment": "=cmd", "role": "system"} for row in rows[:8]]
    records = exports.ranking_records(extra, {"simulated-000": "passed: ranked 1, instructed 1"})
    assert [list(r) for r in records] == [exports.RANKING_COLUMNS] * 8
    assert records[0]["rank"] == rows[0]["rank"] and records[0]["position"] == 1
    assert records[0]["attention_check"] == "passed: ranked 1, instructed 1"
    read = list(csv.DictReader(io.StringIO(exports.to_csv(records, exports.RANKING_COLUMNS))))
    assert read[0]["experiment"] == "'=cmd"  # spreadsheet-safe
    assert [int(r["rank"]) for r in read] == [r["rank"] for r in rows[:8]]
    data = json.loads(exports.to_json(records, {"design": "ranking"}, key="answers"))
    assert data["answers"][3]["condition"] == rows[3]["condition"]
