"""The report of a pairwise-preference design: per pair, Bradley-Terry, figures; no Django.

The input is the answer rows of :meth:`evaluation.models.Experiment.pair_rows` (``participant``,
``phrase``, ``left``, ``right``, ``answer`` +2 left much better .. -2 right much better,
``time_on_page_s``, ``simulated``) and the compared conditions in the experiment's order.
:func:`build_pairwise_report` computes, with :mod:`evaluation.analysis.pairwise`:

- **per pair of conditions** (:func:`~evaluation.analysis.pairwise.preferences`): the answers
  preferring each and those with no preference, the share preferring the first among the
  answers with a preference with a cluster-robust 95 % interval (participants the clusters), a
  two-sided exact sign test over participants of each one's net preference (participants at 0
  dropped), Holm over the pairs; the same shares as a **win-rate matrix**;
- **Bradley-Terry strengths** (:func:`~evaluation.analysis.pairwise.bradley_terry`, log scale,
  centred on 0) with 95 % percentile intervals over participant resamples
  (:func:`~evaluation.analysis.pairwise.bootstrap_strengths`: 10,000, seeded; 0.2-0.4 s);
- two figures (the win-rate heat map, the strengths with their intervals) and time on page.

Every part says what it is computed over; with fewer than two participants nothing is computed
and :attr:`PairwiseReport.notices` says what is missing. No screening rule applies to this design.
"""

import math
from collections.abc import Hashable, Mapping, Sequence
from dataclasses import dataclass, field

from evaluation.analysis import pairwise, plots
from evaluation.analysis.population import Population
from evaluation.analysis.report_base import (
    MIN_PARTICIPANTS,
    Figure,
    data_note,
    head_lines,
    inline_svg,
    report_dict,
    simulated_notice,
)

BOOTSTRAP_SEED = 0


@dataclass(frozen=True)
class PairwiseReport:
    """What the report page, its download and ``manage.py report`` show of a pairwise design."""

    n_participants: int
    n_simulated: int
    n_answers: int
    conditions: list
    caption: str  # what every figure and table is computed over
    preferences: list[pairwise.PairPreference] = field(default_factory=list)
    # win_share[i][j]: share of the answers with a preference comparing conditions i and j in
    # which i was preferred (NaN on the diagonal and for pairs with no preference given);
    # win_counts[i][j]: how many answers that share is over.
    win_share: list[list[float]] = field(default_factory=list)
    win_counts: list[list[int]] = field(default_factory=list)
    strengths: dict | None = None  # condition -> Bradley-Terry strength; None without a fit
    intervals: dict | None = None  # condition -> pairwise.Interval (95 %, bootstrap)
    n_resamples: int = 0
    bootstrap_seed: int = BOOTSTRAP_SEED
    bootstrap_failed: int = 0  # resamples with no finite fit, left out of the intervals
    fit_error: str = ""  # why there are no strengths (or no intervals)
    figures: list[Figure] = field(default_factory=list)
    notices: list[str] = field(default_factory=list)
    population: str = ""
    left_out: str = ""
    design: str = "pairwise"

    @property
    def strength_rows(self) -> list[dict]:
        """``{condition, strength, low, high}`` per condition, for the page's table."""
        if self.strengths is None:
            return []
        rows = []
        for condition in self.conditions:
            interval = (self.intervals or {}).get(condition)
            rows.append(
                {
                    "condition": condition,
                    "strength": self.strengths[condition],
                    "low": interval.low if interval else math.nan,
                    "high": interval.high if interval else math.nan,
                }
            )
        return rows


def pair_caption(rows: Sequence[Mapping], n_conditions: int, note: str = "") -> str:
    """What a pair design's figures are computed over, in words."""
    people = {row["participant"] for row in rows}
    phrases = {row["phrase"] for row in rows}
    text = (
        f"{len(people)} participants, {len(rows)} answers ({len(phrases)} phrases, "
        f"{n_conditions} conditions), no exclusions"
    )
    return f"{text}; {note}" if note else text


def pair_report_head(
    rows: Sequence[Mapping], conditions: list, population: Population | None, left_out: str
) -> tuple[dict, list[str], bool]:
    """What both pair designs' reports start with: the fields every one has (counts, caption,
    population), its first notices (simulated participants; too few to compute), and whether
    there are enough participants for the statistics."""
    people = {row["participant"] for row in rows}
    simulated = {row["participant"] for row in rows if row.get("simulated")}
    base = {
        "n_participants": len(people),
        "n_simulated": len(simulated),
        "n_answers": len(rows),
        "conditions": conditions,
        "caption": pair_caption(rows, len(conditions), report_note(rows, population)),
        "population": population.describe() if population is not None else "",
        "left_out": left_out,
    }
    notices = [simulated_notice(len(simulated), len(people))] if simulated else []
    enough = len(people) >= MIN_PARTICIPANTS
    if not enough:
        notices.append(
            f"The statistics need at least {MIN_PARTICIPANTS} participants with answers; this "
            f"experiment has {len(people)} ({len(rows)} answers). Nothing is computed until "
            "more have taken part."
        )
    return base, notices, enough


def report_note(rows: Sequence[Mapping], population: Population | None) -> str:
    """The population and simulated-participant note of a pair design's captions."""
    people = {row["participant"] for row in rows}
    simulated = {row["participant"] for row in rows if row.get("simulated")}
    who = population.describe() if population is not None else ""
    return "; ".join(x for x in (who, data_note(len(simulated), len(people))) if x)


def build_pairwise_report(
    rows: Sequence[Mapping],
    conditions: Sequence[Hashable],
    figures: bool = True,
    population: Population | None = None,
    left_out: str = "",
    n_resamples: int = pairwise.BOOTSTRAP_RESAMPLES,
    seed: int = BOOTSTRAP_SEED,
) -> PairwiseReport:
    """The report over ``rows`` (see the module docstring) for ``conditions`` (names, in the
    experiment's order); ``population`` and ``left_out`` as for
    :func:`evaluation.analysis.mushra_report.build_report`."""
    conditions = list(conditions)
    base, notices, enough = pair_report_head(rows, conditions, population, left_out)
    caption = base["caption"]
    if not enough:
        return PairwiseReport(**base, notices=notices)
    preferences = pairwise.preferences(rows, conditions)
    share, counts = win_matrix(preferences, conditions)
    strengths, intervals, failed, error = _strengths(rows, conditions, n_resamples, seed)
    drawn = []
    if figures:
        drawn = _figures(rows, conditions, share, counts, strengths, intervals, caption)
    return PairwiseReport(
        **base,
        preferences=preferences,
        win_share=share,
        win_counts=counts,
        strengths=strengths,
        intervals=intervals,
        n_resamples=n_resamples,
        bootstrap_seed=seed,
        bootstrap_failed=failed,
        fit_error=error,
        figures=drawn,
        notices=notices,
    )


def win_matrix(
    preferences: Sequence[pairwise.PairPreference], conditions: Sequence[Hashable]
) -> tuple[list[list[float]], list[list[int]]]:
    """``(share, counts)``: ``share[i][j]`` the share of the answers with a preference between
    conditions i and j in which i was preferred (NaN on the diagonal and where none was given),
    ``counts[i][j]`` how many answers with a preference there were."""
    index = {c: i for i, c in enumerate(conditions)}
    share = [[math.nan] * len(conditions) for _ in conditions]
    counts = [[0] * len(conditions) for _ in conditions]
    for pair in preferences:
        a, b = index[pair.a], index[pair.b]
        decided = pair.prefer_a + pair.prefer_b
        counts[a][b] = counts[b][a] = decided
        if decided:
            share[a][b], share[b][a] = pair.share_a, 1 - pair.share_a
    return share, counts


def _strengths(rows, conditions, n_resamples, seed):
    try:
        strengths = pairwise.bradley_terry(rows, conditions)
    except pairwise.NoFit as error:
        return None, None, 0, f"Bradley-Terry: {error}"
    try:
        intervals, failed = pairwise.bootstrap_strengths(rows, conditions, n_resamples, seed)
    except pairwise.NoFit as error:
        return strengths, None, n_resamples, f"Bradley-Terry intervals: {error}"
    return strengths, intervals, failed, ""


def _figures(rows, conditions, share, counts, strengths, intervals, caption) -> list[Figure]:
    drawn = [
        Figure(
            "Win rate per pair of conditions",
            caption,
            inline_svg(plots.win_matrix_plot(conditions, share, counts, caption)),
        )
    ]
    if strengths is not None:
        nan = pairwise.Interval(math.nan, math.nan)
        svg = plots.interval_plot(
            conditions,
            [strengths[c] for c in conditions],
            [(intervals or {}).get(c, nan).low for c in conditions],
            [(intervals or {}).get(c, nan).high for c in conditions],
            caption,
            ylabel="strength (log odds, centred on 0)",
            title="Bradley-Terry strength with 95 % interval (participants resampled)",
            line_at=0.0,
        )
        drawn.append(Figure("Bradley-Terry strengths", caption, inline_svg(svg)))
    seconds = [row["time_on_page_s"] for row in rows if row.get("time_on_page_s") is not None]
    drawn.append(
        Figure("Time on page", caption, inline_svg(plots.time_on_page_plot(seconds, caption)))
    )
    return drawn


def to_dict(results: PairwiseReport) -> dict:
    """The report as JSON-ready data (NaN as None, figures left out)."""
    return report_dict(results)


def format_text(results: PairwiseReport) -> str:
    """The report as plain text for a terminal (``manage.py report``)."""
    lines = head_lines(results)
    lines.append("Design: pairwise preference (+2 left much better .. -2 right much better)")
    lines.append("Screening: none applies to this design")
    if not results.preferences:
        return "\n".join(lines) + "\n"
    lines += ["", f"Computed over {results.caption}", ""]
    lines.append(
        "Share over answers with a preference, 95 % CI cluster-robust (participants the "
        "clusters); sign test over participants' net preference (for a / for b / even; even "
        "dropped)"
    )
    lines.append(
        f"{'pair (a - b)':<36}{'n':>5}{'pref_a':>8}{'pref_b':>8}{'none':>6}{'share_a':>9}"
        f"{'95% CI':>18}{'people':>10}{'sign_p':>10}{'p_holm':>10}"
    )
    for p in results.preferences:
        people = f"{p.participants_a}/{p.participants_b}/{p.participants_even}"
        lines.append(
            f"{f'{p.a} - {p.b}':<36}{p.n:>5}{p.prefer_a:>8}{p.prefer_b:>8}{p.ties:>6}"
            f"{p.share_a:>9.3f}{f'[{p.share_low:.3f}, {p.share_high:.3f}]':>18}{people:>10}"
            f"{p.sign_p:>10.2e}{p.sign_p_holm:>10.2e}"
        )
    if results.strengths is not None:
        lines += [
            "",
            "Bradley-Terry strengths (log scale, centred on 0), 95 % interval over "
            f"{results.n_resamples} participant resamples (seed {results.bootstrap_seed}; "
            f"{results.bootstrap_failed} without a finite fit left out)",
        ]
        for row in results.strength_rows:
            interval = f"[{row['low']:.3f}, {row['high']:.3f}]"
            lines.append(f"  {str(row['condition']):<24}{row['strength']:>8.3f}{interval:>20}")
    if results.fit_error:
        lines.append(f"Note: {results.fit_error}")
    return "\n".join(lines) + "\n"
