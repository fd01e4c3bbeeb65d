"""Everything the report computes over one set of ratings, in one :class:`Report`: the
per-condition figures (:mod:`.conditions`), every pair (:mod:`.pairs`) and the condition model
(:mod:`.condition_model`). No Django.
"""

from dataclasses import dataclass

from evaluation.analysis.condition_model import ModelResult, condition_model
from evaluation.analysis.conditions import ConditionSummary, describe_conditions
from evaluation.analysis.pairs import PairComparison, compare_pairs
from evaluation.analysis.ratings import (
    Ratings,
)


@dataclass(frozen=True)
class Report:
    """Everything :func:`report` computes over one set of ratings."""

    n_participants: int
    n_phrases: int
    n_ratings: int
    conditions: list[ConditionSummary]
    pairs: list[PairComparison]
    model: ModelResult | None  # None when not asked for


def report(ratings: Ratings, alpha: float = 0.05, power: float = 0.8, model: bool = True) -> Report:
    """Per-condition figures, every pair, and (``model=True``) the condition model."""
    return Report(
        n_participants=len(ratings.participants),
        n_phrases=len(ratings.phrases),
        n_ratings=len(ratings),
        conditions=describe_conditions(ratings),
        pairs=compare_pairs(ratings, alpha=alpha, power=power),
        model=condition_model(ratings) if model else None,
    )
