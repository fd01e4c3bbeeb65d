"""The report of a ranking design: mean ranks, Friedman and Kendall's W, Plackett-Luce; no Django.

The input is the answer rows of a ranking experiment, one row per clip of a page
(``participant``, ``phrase``, ``condition``, ``rank`` 1 the best, ``position``,
``time_on_page_s``, ``simulated``), and the compared conditions in the experiment's order.
:func:`build_ranking_report` computes, with :mod:`evaluation.analysis.ranking`:

- **per condition** (:func:`~evaluation.analysis.ranking.mean_ranks`): the mean over
  participants of each one's mean rank over their pages, with a t-based 95 % interval over
  participants; the pages ranking it best and worst;
- **the Friedman test and Kendall's W** (:func:`~evaluation.analysis.ranking.friedman`) over
  participants, each participant's mean ranks one block, tie-corrected;
- **Plackett-Luce strengths** (:func:`~evaluation.analysis.ranking.plackett_luce`, log scale,
  centred on 0) with 95 % percentile intervals over participant resamples
  (:func:`~evaluation.analysis.ranking.bootstrap_strengths`: 10,000, seeded);
- **per pair of conditions** (:func:`~evaluation.analysis.ranking.pair_tests`): a sign test over
  participants of each one's net count of pages ranking one above the other, Holm over the pairs;
- figures: the mean ranks with their intervals, the strengths with theirs, time on page.

With fewer than two participants nothing is computed and :attr:`RankingReport.notices` says
what is missing. No screening rule applies to this design.
"""

import math
from collections.abc import Hashable, Mapping, Sequence
from dataclasses import dataclass, field

from evaluation.analysis import plots, ranking
from evaluation.analysis.pairwise import Interval, NoFit
from evaluation.analysis.pairwise_report import report_note
from evaluation.analysis.population import Population
from evaluation.analysis.report_base import (
    MIN_PARTICIPANTS,
    Figure,
    head_lines,
    inline_svg,
    report_dict,
    simulated_notice,
)

BOOTSTRAP_SEED = 0
MEAN_RANK_TITLE = "Mean rank per condition, 95 % CI (1 = best)"
STRENGTH_TITLE = "Plackett-Luce strength, 95 % bootstrap interval"


@dataclass(frozen=True)
class RankingReport:
    """What the report page, its download and ``manage.py report`` show of a ranking design."""

    n_participants: int
    n_simulated: int
    n_pages: int
    conditions: list
    caption: str  # what every figure and table is computed over
    mean_ranks: list[ranking.ConditionRank] = field(default_factory=list)
    friedman: ranking.Friedman | None = None
    pairs: list[ranking.PairRanking] = field(default_factory=list)
    strengths: dict | None = None  # condition -> Plackett-Luce strength; None without a fit
    intervals: dict | None = None  # condition -> Interval (95 %, bootstrap)
    n_resamples: int = 0
    bootstrap_seed: int = BOOTSTRAP_SEED
    bootstrap_failed: int = 0  # resamples with no finite fit, left out of the intervals
    fit_error: str = ""  # why there are no strengths (or no intervals)
    figures: list[Figure] = field(default_factory=list)
    notices: list[str] = field(default_factory=list)
    population: str = ""
    left_out: str = ""
    design: str = "ranking"

    @property
    def strength_rows(self) -> list[dict]:
        """``{condition, strength, low, high}`` per condition, for the page's table."""
        if self.strengths is None:
            return []
        nan = Interval(math.nan, math.nan)
        return [
            {
                "condition": c,
                "strength": self.strengths[c],
                "low": (self.intervals or {}).get(c, nan).low,
                "high": (self.intervals or {}).get(c, nan).high,
            }
            for c in self.conditions
        ]


def ranking_caption(pages: Sequence[ranking.Page], n_conditions: int, note: str = "") -> str:
    """What the ranking report's figures are computed over, in words."""
    people = {page.participant for page in pages}
    phrases = {page.phrase for page in pages}
    text = (
        f"{len(people)} participants, {len(pages)} pages ranked ({len(phrases)} phrases, "
        f"{n_conditions} conditions), no exclusions"
    )
    return f"{text}; {note}" if note else text


def build_ranking_report(
    rows: Sequence[Mapping],
    conditions: Sequence[Hashable],
    figures: bool = True,
    population: Population | None = None,
    left_out: str = "",
    n_resamples: int = ranking.BOOTSTRAP_RESAMPLES,
    seed: int = BOOTSTRAP_SEED,
) -> RankingReport:
    """The report over ``rows`` (see the module docstring) for ``conditions`` (names, in the
    experiment's order); ``population`` and ``left_out`` as for
    :func:`evaluation.analysis.mushra_report.build_report`. Raises ValueError for rows that are not
    rankings (:func:`evaluation.analysis.ranking.pages_from_rows`)."""
    conditions = list(conditions)
    pages = ranking.pages_from_rows(rows, conditions)
    people = {page.participant for page in pages}
    simulated = {row["participant"] for row in rows if row.get("simulated")}
    caption = ranking_caption(pages, len(conditions), report_note(rows, population))
    base = {
        "n_participants": len(people),
        "n_simulated": len(simulated),
        "n_pages": len(pages),
        "conditions": conditions,
        "caption": caption,
        "population": population.describe() if population is not None else "",
        "left_out": left_out,
    }
    notices = [simulated_notice(len(simulated), len(people))] if simulated else []
    if len(people) < MIN_PARTICIPANTS:
        notices.append(
            f"The statistics need at least {MIN_PARTICIPANTS} participants with ranked pages; "
            f"this experiment has {len(people)} ({len(pages)} pages). Nothing is computed until "
            "more have taken part."
        )
        return RankingReport(**base, notices=notices)
    per_condition = ranking.mean_ranks(pages, conditions)
    strengths, intervals, failed, error = _strengths(pages, conditions, n_resamples, seed)
    drawn = _figures(rows, per_condition, strengths, intervals, caption) if figures else []
    return RankingReport(
        **base,
        mean_ranks=per_condition,
        friedman=ranking.friedman(pages, conditions),
        pairs=ranking.pair_tests(pages, conditions),
        strengths=strengths,
        intervals=intervals,
        n_resamples=n_resamples,
        bootstrap_seed=seed,
        bootstrap_failed=failed,
        fit_error=error,
        figures=drawn,
        notices=notices,
    )


def _strengths(pages, conditions, n_resamples, seed):
    try:
        strengths = ranking.plackett_luce(pages, conditions)
    except NoFit as error:
        return None, None, 0, f"Plackett-Luce: {error}"
    try:
        intervals, failed = ranking.bootstrap_strengths(pages, conditions, n_resamples, seed)
    except NoFit as error:
        return strengths, None, n_resamples, f"Plackett-Luce intervals: {error}"
    return strengths, intervals, failed, ""


def _figures(rows, per_condition, strengths, intervals, caption) -> list[Figure]:
    labels = [c.condition for c in per_condition]
    k = len(labels)
    svg = plots.interval_plot(
        labels,
        [c.mean_rank for c in per_condition],
        [c.low for c in per_condition],
        [c.high for c in per_condition],
        caption,
        ylabel=f"mean rank over participants (1 best .. {k} worst)",
        title=MEAN_RANK_TITLE,
        ylim=(k + 0.25, 0.75),  # reversed: the best rank on top
        line_at=(k + 1) / 2,
    )
    drawn = [Figure("Mean rank per condition", caption, inline_svg(svg))]
    if strengths is not None:
        nan = Interval(math.nan, math.nan)
        svg = plots.interval_plot(
            labels,
            [strengths[c] for c in labels],
            [(intervals or {}).get(c, nan).low for c in labels],
            [(intervals or {}).get(c, nan).high for c in labels],
            caption,
            ylabel="strength (log scale, centred on 0)",
            title=STRENGTH_TITLE,
            line_at=0.0,
        )
        drawn.append(Figure("Plackett-Luce strengths", caption, inline_svg(svg)))
    seconds = list(
        {
            (row["participant"], row["phrase"]): row["time_on_page_s"]
            for row in rows
            if row.get("time_on_page_s") is not None
        }.values()
    )  # one time per page, not per clip
    drawn.append(
        Figure("Time on page", caption, inline_svg(plots.time_on_page_plot(seconds, caption)))
    )
    return drawn


def to_dict(results: RankingReport) -> dict:
    """The report as JSON-ready data (NaN as None, figures left out)."""
    return report_dict(results)


def format_text(results: RankingReport) -> str:
    """The report as plain text for a terminal (``manage.py report``)."""
    lines = head_lines(results)
    lines.append("Design: ranking (each page's clips ordered, 1 = best)")
    lines.append("Screening: none applies to this design")
    if not results.mean_ranks:
        return "\n".join(lines) + "\n"
    lines += ["", f"Computed over {results.caption}", ""]
    lines.append(
        "Mean rank: mean of each participant's mean rank over their pages, t 95 % CI over "
        "participants; first / last: pages ranking it best / worst"
    )
    lines.append(
        f"{'condition':<24}{'n_p':>5}{'mean rank':>11}{'95% CI':>18}{'first':>7}{'last':>6}"
    )
    for c in results.mean_ranks:
        interval = f"[{c.low:.3f}, {c.high:.3f}]"
        lines.append(
            f"{str(c.condition):<24}{c.n_participants:>5}{c.mean_rank:>11.3f}{interval:>18}"
            f"{c.first:>7}{c.last:>6}"
        )
    f = results.friedman
    if f is not None:
        lines.append("")
        if f.reason:
            lines.append(f"Friedman test over participants: not computed ({f.reason})")
        else:
            lines.append(
                f"Friedman test over {f.n_participants} participants (each one's mean ranks a "
                f"block, tie-corrected: C = {f.tie_correction:.4f}, {f.tied_blocks} blocks with "
                f"ties): chi2({f.df}) = {f.statistic:.3f}, p = {f.p:.2e}; Kendall's W = "
                f"{f.kendall_w:.3f}"
            )
    lines += [
        "",
        "Sign test over participants' net count of pages ranking a above b (for a / for b / "
        "even; even dropped), Holm over the pairs",
        f"{'pair (a - b)':<36}{'a above':>9}{'b above':>9}{'people':>10}{'sign_p':>10}"
        f"{'p_holm':>10}",
    ]
    for p in results.pairs:
        people = f"{p.participants_a}/{p.participants_b}/{p.participants_even}"
        lines.append(
            f"{f'{p.a} - {p.b}':<36}{p.pages_a_above:>9}{p.pages_b_above:>9}{people:>10}"
            f"{p.sign_p:>10.2e}{p.sign_p_holm:>10.2e}"
        )
    if results.strengths is not None:
        lines += [
            "",
            "Plackett-Luce strengths (log scale, centred on 0), 95 % interval over "
            f"{results.n_resamples} participant resamples (seed {results.bootstrap_seed}; "
            f"{results.bootstrap_failed} without a finite fit left out)",
        ]
        for row in results.strength_rows:
            interval = f"[{row['low']:.3f}, {row['high']:.3f}]"
            lines.append(f"  {str(row['condition']):<24}{row['strength']:>8.3f}{interval:>20}")
    if results.fit_error:
        lines.append(f"Note: {results.fit_error}")
    return "\n".join(lines) + "\n"
