"""The MUSHRA report (and, over five categories, the ACR one: :mod:`.acr_report`): screening by
the experiment's settings, statistics and plots, no Django; the parts every report shares are
:mod:`.report_base`'s.

The input is a list of rating rows, plain dicts as :meth:`evaluation.models.Experiment.rating_rows`
reads them (one per rating: ``participant``, ``phrase``, ``condition``, ``role``, ``score``,
``position``, ``time_on_page_s``, ``simulated``, ...). :func:`build_report` screens the
participants with the experiment's :class:`ScreeningSettings`, computes
:func:`evaluation.analysis.summary.report` before and after the exclusions, and draws the three figures
over the ratings kept. Every part says what it was computed over; with fewer than two
participants the statistics are left out and :attr:`ResultsReport.notices` says what is missing.
"""

from collections.abc import Hashable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from evaluation.analysis import plots, screening
from evaluation.analysis.population import Population
from evaluation.analysis.ratings import Ratings, sample_caption
from evaluation.analysis.report_base import (
    MIN_PARTICIPANTS,
    AttentionOutcome,
    Figure,
    attention_outcome,
    data_note,
    head_lines,
    inline_svg,
    report_dict,
    simulated_notice,
)
from evaluation.analysis.summary import Report, report


@dataclass(frozen=True)
class ScreeningSettings:
    """Which exclusion rules run (an experiment's ``screen_*`` fields)."""

    study_threshold: float | None = None  # the study's rule: mean reference score below this
    bs1534_reference: bool = False  # BS.1534-3 4.1.2, hidden reference below 90 on > 15 %
    bs1534_anchor: bool = False  # BS.1534-3 4.1.2, anchor above 90 on > 15 %
    attention_tolerance: float = 10.0  # score points an attention answer may be off
    exclude_attention_failures: bool = False  # exclude who fails an attention check

    def describe(self) -> list[str]:
        """The rules switched on, in words (empty: no screening)."""
        rules = []
        if self.study_threshold is not None:
            rules.append(
                f"{screening.STUDY_RULE}: exclude a participant whose mean reference score is "
                f"below {self.study_threshold:g}"
            )
        if self.bs1534_reference:
            rules.append(
                f"{screening.BS1534_REFERENCE_RULE}: exclude a participant who scores the "
                "reference below 90 on more than 15 % of the phrases"
            )
        if self.bs1534_anchor:
            rules.append(
                f"{screening.BS1534_ANCHOR_RULE}: exclude a participant who scores the anchor "
                "above 90 on more than 15 % of the phrases"
            )
        if self.exclude_attention_failures:
            rules.append(
                f"{screening.ATTENTION_RULE}: exclude a participant who answers an attention "
                f"check more than {self.attention_tolerance:g} points from its instruction"
            )
        return rules


def ratings_from_rows(rows: Sequence[Mapping], conditions: Sequence[Hashable] = ()) -> Ratings:
    """The statistics' table: participant code, phrase key, condition name, score.

    Roles come from the rows; conditions come in the order of ``conditions`` (the experiment's
    order), then any other in the order in which they first appear.
    """
    found = {row["condition"]: row["role"] for row in rows}
    roles = {c: found[c] for c in conditions if c in found} | found
    return Ratings.from_records(rows, roles=roles)


def exclusions(
    ratings: Ratings, settings: ScreeningSettings, attention: AttentionOutcome | None = None
) -> tuple[list[screening.Exclusion], list[str]]:
    """The exclusions the settings' rules make (``attention``: the attention checks' outcome),
    and notes on rules that could not run."""
    found, notes = [], []
    if not len(ratings):
        return found, notes
    rules = [
        (settings.study_threshold is not None, "reference", screening.STUDY_RULE,
         lambda: screening.study_rule(ratings, settings.study_threshold)),
        (settings.bs1534_reference, "reference", screening.BS1534_REFERENCE_RULE,
         lambda: screening.bs1534_reference_rule(ratings)),
        (settings.bs1534_anchor, "anchor", screening.BS1534_ANCHOR_RULE,
         lambda: screening.bs1534_anchor_rule(ratings)),
    ]  # fmt: skip
    for enabled, role, name, rule in rules:
        if not enabled:
            continue
        if sum(ratings.role(c) == role for c in ratings.conditions) != 1:
            notes.append(f"{name} not applied: it needs exactly one condition with role {role!r}")
            continue
        found += rule()
    if settings.exclude_attention_failures and attention is not None:
        found += [
            screening.Exclusion(f.participant, screening.ATTENTION_RULE, f.reason)
            for f in attention.failures
            if f.participant in set(ratings.participants)
        ]
    return found, notes


def excluded_by(found: Iterable[screening.Exclusion]) -> dict[Hashable, list[dict]]:
    """``{participant: [{"rule": ..., "detail": ...}, ...]}``, in the order of ``found``."""
    result: dict[Hashable, list[dict]] = {}
    for exclusion in found:
        result.setdefault(exclusion.participant, []).append(
            {"rule": exclusion.rule, "detail": exclusion.detail}
        )
    return result


@dataclass(frozen=True)
class ResultsReport:
    """What the report page, its download and ``manage.py report`` show."""

    n_participants: int
    n_simulated: int
    n_ratings: int
    rules: list[str]
    screening_notes: list[str]
    excluded: dict[Hashable, list[dict]]  # participant -> [{rule, detail}]
    caption_before: str
    caption_after: str
    before: Report | None  # None with fewer than MIN_PARTICIPANTS participants
    after: Report | None
    model_errors: dict[str, str] = field(default_factory=dict)  # "before"/"after" -> why not
    figures: list[Figure] = field(default_factory=list)
    notices: list[str] = field(default_factory=list)
    attention: dict[Hashable, str] = field(default_factory=dict)  # participant -> answers
    population: str = ""  # who the report covers, in words (Population.describe)
    left_out: str = ""  # who rated but is outside the population, in words ("" for no one)
    design: str = "mushra"  # "acr": the same statistics over five categories (acr_report)
    # What the design is, in a line of the text report ("" for none): the single-stimulus one's
    # scale (acr_report), whose statistics are these over five categories.
    design_note: str = ""

    @property
    def n_kept(self) -> int:
        return self.n_participants - len(self.excluded)

    @property
    def sections(self) -> list[dict]:
        """The statistics to show, each with its title and what it was computed over: after and
        before screening, or one section when no one is excluded."""
        if not self.excluded:
            parts = [
                ("All participants (no one excluded)", self.before, self.caption_before, "before")
            ]
        else:
            parts = [
                ("After screening", self.after, self.caption_after, "after"),
                ("Before screening", self.before, self.caption_before, "before"),
            ]
        return [
            {
                "title": title,
                "report": part,
                "caption": caption,
                "error": self.model_errors.get(key, ""),
            }
            for title, part, caption, key in parts
            if part is not None
        ]


def build_report(
    rows: Sequence[Mapping],
    settings: ScreeningSettings,
    figures: bool = True,
    attention_rows: Sequence[Mapping] = (),
    population: Population | None = None,
    left_out: str = "",
    conditions: Sequence[Hashable] = (),
) -> ResultsReport:
    """The whole report over ``rows`` and the attention checks' ``attention_rows`` (see
    :func:`attention_outcome` and the module docstring). ``population`` is who the rows were
    chosen from (:class:`Population`), said in every caption; ``left_out`` says who rated and is
    not among them; ``conditions`` (names) give the order of the conditions."""
    ratings = ratings_from_rows(rows, conditions)
    simulated = {row["participant"] for row in rows if row.get("simulated")}
    attention = attention_outcome(attention_rows, settings.attention_tolerance)
    found, notes = exclusions(ratings, settings, attention)
    excluded = excluded_by(found)
    kept = ratings.without(excluded)
    who = population.describe() if population is not None else ""
    note = "; ".join(x for x in (who, data_note(len(simulated), len(ratings.participants))) if x)
    notices = [simulated_notice(len(simulated), len(ratings.participants))] if simulated else []
    before, after, errors = None, None, {}
    if len(ratings.participants) < MIN_PARTICIPANTS:
        notices.append(
            f"The statistics need at least {MIN_PARTICIPANTS} participants with ratings; this "
            f"experiment has {len(ratings.participants)} ({len(ratings)} ratings). Nothing is "
            "computed until more have taken part."
        )
    else:
        before, errors["before"] = _report(ratings)
        if len(kept.participants) < MIN_PARTICIPANTS:
            notices.append(
                f"After screening {len(kept.participants)} participants remain; the statistics "
                f"after exclusions need at least {MIN_PARTICIPANTS}."
            )
        else:
            after, errors["after"] = _report(kept)
    caption_before = sample_caption(ratings, note=note)
    caption_after = sample_caption(
        kept, {p: tuple(r["rule"] for r in e) for p, e in excluded.items()}, note
    )
    drawn = _figures(rows, kept, excluded, caption_after) if figures and len(kept) else []
    return ResultsReport(
        n_participants=len(ratings.participants),
        n_simulated=len(simulated),
        n_ratings=len(ratings),
        rules=settings.describe(),
        screening_notes=notes,
        excluded=excluded,
        caption_before=caption_before,
        caption_after=caption_after,
        before=before,
        after=after,
        model_errors={k: v for k, v in errors.items() if v},
        figures=drawn,
        notices=notices,
        attention=attention.summary,
        population=who,
        left_out=left_out,
    )


def _report(ratings: Ratings) -> tuple[Report, str]:
    """The statistics' report; when the condition model cannot be fitted, without it and why."""
    try:
        return report(ratings), ""
    except (ValueError, np.linalg.LinAlgError) as error:
        return report(ratings, model=False), f"the condition model could not be fitted: {error}"


def _figures(rows, kept: Ratings, excluded, caption: str) -> list[Figure]:
    seconds = {
        (row["participant"], row["position"]): row["time_on_page_s"]
        for row in rows
        if row["participant"] not in excluded and row["time_on_page_s"] is not None
    }
    return [
        Figure(
            "Scores per condition", caption, inline_svg(plots.condition_box_plot(kept, caption))
        ),
        Figure(
            "Mean score per phrase", caption, inline_svg(plots.phrase_means_plot(kept, caption))
        ),
        Figure(
            "Time on page",
            caption,
            inline_svg(plots.time_on_page_plot(list(seconds.values()), caption)),
        ),
    ]


def to_dict(results: ResultsReport) -> dict:
    """The report as JSON-ready data (NaN as None, figures left out)."""
    data = report_dict(results)
    data["excluded"] = {str(p): rules for p, rules in results.excluded.items()}
    data["attention"] = {str(p): text for p, text in results.attention.items()}
    data["n_kept"] = results.n_kept
    return data


def format_text(results: ResultsReport) -> str:
    """The report as plain text for a terminal (``manage.py report``)."""
    lines = head_lines(results)
    if results.design_note:
        lines.append(f"Design: {results.design_note}")
    lines.append(f"Screening: {'; '.join(results.rules) or 'no rules switched on'}")
    lines += [f"  note: {note}" for note in results.screening_notes]
    for participant, reasons in results.excluded.items():
        lines.append(f"  excluded {participant}: " + "; ".join(r["detail"] for r in reasons))
    for participant, text in results.attention.items():
        lines.append(f"  attention check {participant}: {text}")
    for label, part, caption in (
        ("Before screening", results.before, results.caption_before),
        ("After screening", results.after, results.caption_after),
    ):
        if part is None:
            continue
        lines += ["", f"{label}: computed over {caption}", ""]
        lines.append(
            f"{'condition':<18}{'role':<10}{'n_p':>5}{'n_r':>6}{'mean':>8}{'sd':>8}{'median':>8}"
            f"{'iqr':>7}{'p_mean':>8}{'95% CI':>16}"
        )
        for c in part.conditions:
            lines.append(
                f"{str(c.condition):<18}{c.role:<10}{c.n_participants:>5}{c.n_ratings:>6}"
                f"{c.mean:>8.2f}{c.sd:>8.2f}{c.median:>8.1f}{c.iqr:>7.1f}"
                f"{c.participant_mean:>8.2f}{f'[{c.ci_low:.2f}, {c.ci_high:.2f}]':>16}"
            )
        lines.append("")
        lines.append(
            f"{'pair':<36}{'n':>4}{'diff':>8}{'t':>8}{'p':>10}{'p_holm':>10}{'wilc_p_holm':>12}"
            f"{'welch_p_holm':>13}{'d_z':>7}{'n_80%':>7}"
        )
        for p in part.pairs:
            lines.append(
                f"{f'{p.a} - {p.b}':<36}{p.n_paired:>4}{p.mean_difference:>8.2f}"
                f"{p.paired_t:>8.2f}{p.paired_p:>10.2e}{p.paired_p_holm:>10.2e}"
                f"{p.wilcoxon_p_holm:>12.2e}{p.welch_p_holm:>13.2e}{p.d_z:>7.2f}"
                f"{p.follow_up_n if p.follow_up_n is not None else '-':>7}"
            )
        if part.model is not None:
            lines += ["", f"Model: {part.model.method} ({part.model.reason})"]
            for row in part.model.anova or []:
                lines.append(
                    f"  {row.effect:<18} F({row.num_df:g}, {row.den_df:g}) = {row.f_value:.3f}, "
                    f"p = {row.p:.3g}"
                )
            if part.model.mixed is not None:
                mixed = part.model.mixed
                lines.append(
                    f"  condition: Wald chi2({mixed.condition_df}) = {mixed.condition_chi2:.3f}, "
                    f"p = {mixed.condition_p:.3g}"
                )
                for effect in mixed.fixed_effects:
                    lines.append(
                        f"  {effect.term:<36} {effect.estimate:8.3f} (SE {effect.se:.3f}, "
                        f"p = {effect.p:.3g})"
                    )
    lines += [f"Note: {error}" for error in results.model_errors.values()]
    return "\n".join(lines) + "\n"
