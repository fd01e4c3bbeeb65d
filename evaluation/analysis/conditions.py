"""Per-condition figures of a set of ratings (:class:`~.ratings.Ratings`), no Django.

- **Per condition** (:func:`describe_conditions`): ``n_ratings``, ``mean``, ``sd``, ``variance``
  (``ddof=1``), ``median``, ``q1``, ``q3`` and ``iqr`` are over the condition's *individual
  ratings* (every participant x phrase); quartiles use NumPy's default ``linear`` method, the one
  Matplotlib's box plot uses. ``participant_mean`` and ``participant_sd`` are over the
  *per-participant condition means* (each participant's mean over the phrases they rated), and
  ``ci_low``/``ci_high`` is the t-based 95 % confidence interval of ``participant_mean``
  (``t(0.975, n-1) * sd / sqrt(n)``, ``n`` = participants).

NaN marks a figure that is undefined (fewer than two participants, no spread).

Results in this project on the demo data come from simulated or procedural data, never from human
ratings: the tests generate ratings with numpy, and the demo's clips come from a procedural corpus.
"""

import math
from collections.abc import Hashable
from dataclasses import dataclass

import numpy as np

from evaluation.analysis.ratings import (
    CONFIDENCE,
    Ratings,
    mean_ci,
    participant_means,
)


@dataclass(frozen=True)
class ConditionSummary:
    """One condition's figures; see the module docstring for what each is computed over."""

    condition: Hashable
    role: str
    n_participants: int
    n_ratings: int
    mean: float  # over ratings
    sd: float  # over ratings, ddof=1
    variance: float  # over ratings, ddof=1
    median: float  # over ratings
    q1: float  # over ratings (NumPy "linear")
    q3: float
    iqr: float
    participant_mean: float  # mean of per-participant condition means
    participant_sd: float  # SD of per-participant condition means, ddof=1
    ci_low: float  # t-based 95 % CI of participant_mean
    ci_high: float


def describe_conditions(ratings: Ratings, confidence: float = CONFIDENCE) -> list[ConditionSummary]:
    """One :class:`ConditionSummary` per condition, in :attr:`Ratings.conditions` order."""
    means = participant_means(ratings)
    summaries = []
    for condition in ratings.conditions:
        scores = ratings.scores_of(condition)
        per_participant = np.array(list(means[condition].values()))
        q1, median, q3 = np.percentile(scores, [25, 50, 75])
        ci_low, ci_high = mean_ci(per_participant, confidence)
        summaries.append(
            ConditionSummary(
                condition=condition,
                role=ratings.role(condition),
                n_participants=len(per_participant),
                n_ratings=len(scores),
                mean=float(scores.mean()),
                sd=_sd(scores),
                variance=_sd(scores) ** 2,
                median=float(median),
                q1=float(q1),
                q3=float(q3),
                iqr=float(q3 - q1),
                participant_mean=float(per_participant.mean()),
                participant_sd=_sd(per_participant),
                ci_low=ci_low,
                ci_high=ci_high,
            )
        )
    return summaries


def _sd(values: np.ndarray) -> float:
    return float(np.std(values, ddof=1)) if len(values) > 1 else math.nan
