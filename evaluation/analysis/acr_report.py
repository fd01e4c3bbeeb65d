"""The report of a single-stimulus design (ACR, absolute category rating; MOS); no Django.

A page shows one clip and asks for one of five categories, stored as a score: 5 Excellent,
4 Good, 3 Fair, 2 Poor, 1 Bad (:data:`CATEGORIES`). The ratings form the same long table as
MUSHRA's (:meth:`evaluation.models.Experiment.rating_rows`), so the report is
:func:`evaluation.analysis.mushra_report.build_report`'s statistics over the categories read as numbers:
per condition the mean opinion score (MOS: the mean of its ratings) and the mean of the
participants' own means with its t-based 95 % interval, every pair of conditions by paired
tests over those means with Holm's correction, and the condition model. The conditions come in
the experiment's order.

No score-based screening applies: the study's rule and BS.1534-3's (a reference below 90, an
anchor above 90 on more than 15 % of the items) are rules for 0-100 scores against a hidden
reference. Attention checks do apply, as to every design: the report's notices say what they
found, and who failed is left out when the experiment excludes attention failures
(:func:`evaluation.results.downloads.report`).
"""

from collections.abc import Hashable, Mapping, Sequence
from dataclasses import replace

from evaluation.analysis import plots
from evaluation.analysis.mushra_report import ResultsReport, ScreeningSettings, build_report
from evaluation.analysis.population import Population
from evaluation.analysis.report_base import Figure, inline_svg

CATEGORIES = {5: "Excellent", 4: "Good", 3: "Fair", 2: "Poor", 1: "Bad"}
SCALE = "single stimulus, five categories: 5 Excellent, 4 Good, 3 Fair, 2 Poor, 1 Bad"
SCREENING_NOTE = (
    "No score rule: the study's rule and BS.1534-3's reference and anchor rules are for 0-100 "
    "scores, not for five categories. The experiment's attention checks do apply to this "
    "design: the notices above say what they found, and who failed is left out when the "
    "experiment excludes attention failures."
)


def build_acr_report(
    rows: Sequence[Mapping],
    conditions: Sequence[Hashable],
    figures: bool = True,
    population: Population | None = None,
    left_out: str = "",
) -> ResultsReport:
    """The report over the rating rows of a single-stimulus experiment (scores 1..5), its
    ``conditions`` (names) in the experiment's order; ``population`` and ``left_out`` as for
    :func:`evaluation.analysis.mushra_report.build_report`."""
    results = build_report(
        rows,
        ScreeningSettings(),
        figures=False,
        population=population,
        left_out=left_out,
        conditions=conditions,
    )
    drawn = _figures(rows, results) if figures and results.before is not None else []
    note = f"{SCALE}; the mean is the mean opinion score (MOS)"
    return replace(
        results, design="acr", design_note=note, screening_notes=[SCREENING_NOTE], figures=drawn
    )


def _figures(rows: Sequence[Mapping], results: ResultsReport) -> list[Figure]:
    caption = results.caption_before
    summaries = results.before.conditions
    mos = plots.interval_plot(
        [c.condition for c in summaries],
        [c.participant_mean for c in summaries],
        [c.ci_low for c in summaries],
        [c.ci_high for c in summaries],
        caption,
        ylabel="score (1 Bad .. 5 Excellent)",
        title="Mean opinion score per condition with 95 % CI (over participant means)",
        ylim=(1, 5),
    )
    seconds = [row["time_on_page_s"] for row in rows if row["time_on_page_s"] is not None]
    return [
        Figure("Mean opinion score per condition", caption, inline_svg(mos)),
        Figure("Time on page", caption, inline_svg(plots.time_on_page_plot(seconds, caption))),
    ]
