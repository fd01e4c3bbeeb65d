"""Post-screening of participants and attention checks: plain rules over plain data, no Django.

Three exclusion rules, each returning the participants it excludes with the reason:

- :func:`study_rule`: the 2017 study (section 5.2) removed 2 of 20 participants "due to giving
  very low scores to the ground truth head motion" and gives no threshold. Here: exclude a
  participant whose mean score for the reference condition, over the phrases they rated, is
  *below* ``threshold`` (a mean equal to the threshold stays).
- :func:`bs1534_reference_rule`: ITU-R BS.1534-3 (10/2015), section 4.1.2 "Post-screening of
  assessors": an assessor is excluded who "rates the hidden reference condition for > 15 % of the
  test items lower than a score of 90". Here a test item is a phrase; the share is over the
  phrases the participant rated the reference for; "lower than 90" is strict (90 itself passes)
  and "> 15 %" is strict (exactly 15 % stays), compared in exact fractions.
- :func:`bs1534_anchor_rule`: the same section's second rule: exclude an assessor who "rates the
  mid-range anchor for more than 15 % of the test items higher than a score of 90", except that
  when more than 25 % of the assessors rate the anchor of an item above 90 the item may not have
  been degraded enough and "assessors should not be excluded on the basis of scores for that
  item". Here such an item never counts against anyone, and the share stays over every item the
  participant rated the anchor for.

The wording of BS.1534-3 quoted here was read from a section-by-section summary of the
Recommendation (page 5, section 4.1.2), not from the ITU's PDF itself.

A caution for this study: BS.1534's reference rule assumes an open reference that the hidden
reference can be matched against, so that a listener who hears no difference scores it 90 or
more. The study showed no reference and asked for naturalness; its ground truth averaged 69.15
(Table 5.2). Applied as written, the rule would exclude nearly everyone; it is here to be reported
next to the study's rule, not instead of it.

:func:`post_screen` applies the exclusions and returns the report before and after;
:func:`attention_failures` flags participants whose answer to an instructed item is off.

Results in this project on the demo data come from simulated or procedural data, never from human
ratings.
"""

import math
from collections.abc import Hashable, Iterable, Mapping
from dataclasses import dataclass
from fractions import Fraction

from evaluation.analysis.ratings import Ratings
from evaluation.analysis.summary import Report, report

STUDY_RULE = "study rule"
BS1534_REFERENCE_RULE = "BS.1534-3 reference rule"
BS1534_ANCHOR_RULE = "BS.1534-3 anchor rule"
ATTENTION_RULE = "attention check"


@dataclass(frozen=True)
class Exclusion:
    """One participant excluded by one rule, and the figures that decided it."""

    participant: Hashable
    rule: str
    detail: str


@dataclass(frozen=True)
class ScreeningResult:
    """The exclusions, who was excluded by which rules, and the report before and after."""

    exclusions: list[Exclusion]
    excluded: dict[Hashable, tuple[str, ...]]  # participant -> the rules that excluded them
    kept: list[Hashable]
    before: Report
    after: Report


def study_rule(
    ratings: Ratings, threshold: float, reference: Hashable | None = None
) -> list[Exclusion]:
    """Exclude a participant whose mean ``reference`` score is below ``threshold``.

    ``reference`` defaults to the condition with the role ``reference``. Participants who did not
    rate the reference are not judged.
    """
    reference = ratings.condition_with_role("reference", reference)
    exclusions = []
    for participant, scores in _scores_by_participant(ratings, reference).items():
        mean = sum(scores.values()) / len(scores)
        if mean < threshold:
            detail = f"mean {reference} score {mean:.2f} over {len(scores)} phrases < {threshold:g}"
            exclusions.append(Exclusion(participant, STUDY_RULE, detail))
    return exclusions


def bs1534_reference_rule(
    ratings: Ratings,
    reference: Hashable | None = None,
    floor: float = 90.0,
    max_share: float | Fraction = Fraction(15, 100),
) -> list[Exclusion]:
    """Exclude a participant who scores ``reference`` below ``floor`` on more than ``max_share``
    of the phrases they rated it for (BS.1534-3 section 4.1.2, first rule)."""
    reference = ratings.condition_with_role("reference", reference)
    return _share_rule(
        ratings,
        reference,
        lambda score: score < floor,
        max_share,
        set(),
        BS1534_REFERENCE_RULE,
        f"{reference} scored below {floor:g}",
    )


def bs1534_anchor_rule(
    ratings: Ratings,
    anchor: Hashable | None = None,
    ceiling: float = 90.0,
    max_share: float | Fraction = Fraction(15, 100),
    item_exempt_share: float | Fraction = Fraction(25, 100),
) -> list[Exclusion]:
    """Exclude a participant who scores ``anchor`` above ``ceiling`` on more than ``max_share`` of
    the phrases they rated it for (BS.1534-3 section 4.1.2, second rule).

    A phrase whose anchor more than ``item_exempt_share`` of its raters scored above ``ceiling``
    counts against no one. ``anchor`` defaults to the condition with the role ``anchor``.
    """
    anchor = ratings.condition_with_role("anchor", anchor)
    by_phrase: dict[Hashable, list[float]] = {}
    for phrase, condition, score in zip(
        ratings.phrase, ratings.condition, ratings.score, strict=True
    ):
        if condition == anchor:
            by_phrase.setdefault(phrase, []).append(score)
    exempt = {
        phrase
        for phrase, scores in by_phrase.items()
        if Fraction(sum(s > ceiling for s in scores), len(scores)) > _fraction(item_exempt_share)
    }
    return _share_rule(
        ratings,
        anchor,
        lambda score: score > ceiling,
        max_share,
        exempt,
        BS1534_ANCHOR_RULE,
        f"{anchor} scored above {ceiling:g}",
    )


def _share_rule(ratings, condition, fails, max_share, exempt, rule, what) -> list[Exclusion]:
    exclusions = []
    for participant, scores in _scores_by_participant(ratings, condition).items():
        failed = sum(1 for phrase, score in scores.items() if fails(score) and phrase not in exempt)
        share = Fraction(failed, len(scores))
        if share > _fraction(max_share):
            detail = (
                f"{what} on {failed} of {len(scores)} phrases ({float(share):.1%} > "
                f"{float(_fraction(max_share)):.0%})"
            )
            if exempt:
                detail += f"; {len(exempt)} phrases exempt"
            exclusions.append(Exclusion(participant, rule, detail))
    return exclusions


def _fraction(value: float | Fraction) -> Fraction:
    # Fraction("0.15") is exactly 15/100; Fraction(0.15) would be the binary float's value.
    return value if isinstance(value, Fraction) else Fraction(str(value))


def _scores_by_participant(ratings: Ratings, condition: Hashable) -> dict[Hashable, dict]:
    """``{participant: {phrase: score}}`` for one condition."""
    scores: dict = {}
    for participant, phrase, c, score in zip(
        ratings.participant, ratings.phrase, ratings.condition, ratings.score, strict=True
    ):
        if c == condition:
            scores.setdefault(participant, {})[phrase] = float(score)
    return scores


def post_screen(
    ratings: Ratings, exclusions: Iterable[Exclusion], alpha: float = 0.05, model: bool = True
) -> ScreeningResult:
    """The report over all ``ratings`` and over those of participants no exclusion names.

    Raises ValueError when an exclusion names someone who is not a participant.
    """
    exclusions = list(exclusions)
    excluded: dict[Hashable, tuple[str, ...]] = {}
    for exclusion in exclusions:
        if exclusion.participant not in set(ratings.participants):
            raise ValueError(f"{exclusion.participant!r} is not a participant")
        rules = excluded.get(exclusion.participant, ())
        if exclusion.rule not in rules:
            excluded[exclusion.participant] = (*rules, exclusion.rule)
    kept = [p for p in ratings.participants if p not in excluded]
    return ScreeningResult(
        exclusions=exclusions,
        excluded=excluded,
        kept=kept,
        before=report(ratings, alpha=alpha, model=model),
        after=report(ratings.without(excluded), alpha=alpha, model=model),
    )


# --- attention checks ---------------------------------------------------------------------------


@dataclass(frozen=True)
class AttentionFailure:
    """A participant whose answer to an instructed item was missing or too far off."""

    participant: Hashable
    instructed: float
    answer: float | None
    reason: str


def attention_failures(
    answers: Mapping[Hashable, float | None],
    instructed: float | Mapping[Hashable, float],
    tolerance: float,
) -> list[AttentionFailure]:
    """Participants whose ``answer`` is missing or more than ``tolerance`` from ``instructed``.

    ``instructed`` is one value for everyone or one per participant ("set this slider to 20").
    An answer exactly ``tolerance`` away passes. Raises ValueError for a negative tolerance and
    KeyError when a per-participant ``instructed`` lacks someone in ``answers``.
    """
    if tolerance < 0:
        raise ValueError(f"tolerance must not be negative, got {tolerance}")
    failures = []
    for participant, answer in answers.items():
        target = instructed[participant] if isinstance(instructed, Mapping) else instructed
        if answer is None or not math.isfinite(answer):
            failures.append(AttentionFailure(participant, target, None, "no answer"))
        elif abs(answer - target) > tolerance:
            reason = f"answered {answer:g}, instructed {target:g} (more than {tolerance:g} off)"
            failures.append(AttentionFailure(participant, target, answer, reason))
    return failures
