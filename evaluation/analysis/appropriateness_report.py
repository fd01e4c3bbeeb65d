"""The report of a speech-appropriateness design: matched against mismatched; no Django.

The input is the answer rows of :meth:`evaluation.models.Experiment.pair_rows` for this design:
besides ``participant``, ``phrase``, ``left``, ``right`` and ``answer``, each has the compared
``condition`` (the matched one), ``matched_side`` and the appropriateness ``score`` (+2 matched
much better .. -2 mismatched much better). :func:`build_appropriateness_report` computes, with
:mod:`evaluation.analysis.appropriateness`:

- **per condition** (:func:`~evaluation.analysis.appropriateness.by_condition`), counting
  participants (each answers several pages of a condition): the mean appropriateness score
  (MAS, -2 .. 2) as the mean of the participants' own MAS with a t-based 95 % interval over
  participants; the share preferring the matched clip among the answers with a preference, with
  a cluster-robust interval (participants the clusters); a sign test over participants of each
  one's net preference (participants at 0 dropped), Holm over the conditions;
- **between conditions** (:func:`~evaluation.analysis.appropriateness.compare_conditions`):
  each participant's own MAS per condition, compared by a paired t-test over those who answered
  for both, Holm over the pairs;
- a figure of each condition's MAS with its interval, and time on page.

With fewer than two participants nothing is computed and the notices say what is missing. No
screening rule applies to this design.
"""

from collections.abc import Hashable, Mapping, Sequence
from dataclasses import dataclass, field

from evaluation.analysis import appropriateness, plots
from evaluation.analysis.pairwise_report import pair_report_head
from evaluation.analysis.population import Population
from evaluation.analysis.report_base import (
    Figure,
    head_lines,
    inline_svg,
    report_dict,
)


@dataclass(frozen=True)
class AppropriatenessReport:
    """What the report page, its download and ``manage.py report`` show of this design."""

    n_participants: int
    n_simulated: int
    n_answers: int
    conditions: list  # the compared (matched) conditions, in the experiment's order
    caption: str
    by_condition: list[appropriateness.ConditionAppropriateness] = field(default_factory=list)
    pairs: list[appropriateness.ConditionPair] = field(default_factory=list)
    figures: list[Figure] = field(default_factory=list)
    notices: list[str] = field(default_factory=list)
    population: str = ""
    left_out: str = ""
    design: str = "appropriateness"


def build_appropriateness_report(
    rows: Sequence[Mapping],
    conditions: Sequence[Hashable],
    figures: bool = True,
    population: Population | None = None,
    left_out: str = "",
) -> AppropriatenessReport:
    """The report over ``rows`` (see the module docstring) for the matched ``conditions``
    (names, in the experiment's order); ``population`` and ``left_out`` as for
    :func:`evaluation.analysis.mushra_report.build_report`."""
    conditions = list(conditions)
    base, notices, enough = pair_report_head(rows, conditions, population, left_out)
    caption = base["caption"]
    if not enough:
        return AppropriatenessReport(**base, notices=notices)
    per_condition = appropriateness.by_condition(rows, conditions)
    drawn = _figures(rows, per_condition, caption) if figures else []
    return AppropriatenessReport(
        **base,
        by_condition=per_condition,
        pairs=appropriateness.compare_conditions(rows, conditions),
        figures=drawn,
        notices=notices,
    )


def _figures(rows, per_condition, caption: str) -> list[Figure]:
    svg = plots.interval_plot(
        [c.condition for c in per_condition],
        [c.mas for c in per_condition],
        [c.mas_low for c in per_condition],
        [c.mas_high for c in per_condition],
        caption,
        ylabel="MAS (+2 matched much better .. -2 mismatched)",
        title="Mean appropriateness score per condition with 95 % CI (over participants' own MAS)",
        ylim=(-2, 2),
        line_at=0.0,
    )
    seconds = [row["time_on_page_s"] for row in rows if row.get("time_on_page_s") is not None]
    return [
        Figure("Mean appropriateness score per condition", caption, inline_svg(svg)),
        Figure("Time on page", caption, inline_svg(plots.time_on_page_plot(seconds, caption))),
    ]


def to_dict(results: AppropriatenessReport) -> dict:
    """The report as JSON-ready data (NaN as None, figures left out)."""
    return report_dict(results)


def format_text(results: AppropriatenessReport) -> str:
    """The report as plain text for a terminal (``manage.py report``)."""
    lines = head_lines(results)
    lines.append(
        "Design: speech appropriateness, matched against mismatched "
        "(+2 matched much better .. -2 mismatched much better)"
    )
    lines.append("Screening: none applies to this design")
    if not results.by_condition:
        return "\n".join(lines) + "\n"
    lines += ["", f"Computed over {results.caption}", ""]
    lines.append(
        "Over participants: MAS = mean of each participant's own MAS, t 95 % CI over "
        "participants; share over answers with a preference, 95 % CI cluster-robust "
        "(participants the clusters); sign test over participants' net preference "
        "(for matched / mismatched / even; even dropped)"
    )
    lines.append(
        f"{'condition':<24}{'n':>5}{'n_p':>5}{'MAS':>8}{'95% CI':>18}{'matched':>9}{'mism.':>7}"
        f"{'none':>6}{'share':>8}{'95% CI':>18}{'people':>12}{'p':>10}{'p_holm':>10}"
    )
    for c in results.by_condition:
        mas_ci = f"[{c.mas_low:.3f}, {c.mas_high:.3f}]"
        share_ci = f"[{c.share_low:.3f}, {c.share_high:.3f}]"
        people = f"{c.participants_matched}/{c.participants_mismatched}/{c.participants_even}"
        lines.append(
            f"{str(c.condition):<24}{c.n:>5}{c.n_participants:>5}{c.mas:>8.3f}{mas_ci:>18}"
            f"{c.prefer_matched:>9}{c.prefer_mismatched:>7}{c.ties:>6}{c.share_matched:>8.3f}"
            f"{share_ci:>18}{people:>12}{c.binomial_p:>10.2e}{c.binomial_p_holm:>10.2e}"
        )
    lines += ["", f"{'pair (a - b)':<36}{'n':>5}{'MAS diff':>10}{'t':>8}{'p':>10}{'p_holm':>10}"]
    for p in results.pairs:
        lines.append(
            f"{f'{p.a} - {p.b}':<36}{p.n_paired:>5}{p.mean_difference:>10.3f}{p.paired_t:>8.2f}"
            f"{p.paired_p:>10.2e}{p.paired_p_holm:>10.2e}"
        )
    return "\n".join(lines) + "\n"
