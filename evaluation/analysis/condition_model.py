"""The condition effect over a set of ratings, no Django.

- **Condition effect** (:func:`condition_model`): a repeated-measures ANOVA over condition x phrase
  (statsmodels ``AnovaRM``, one rating per cell) when every participant rated every condition of
  every phrase; otherwise a linear mixed model, ``score ~ condition`` with crossed random
  intercepts for participant and phrase (statsmodels ``MixedLM``, REML). statsmodels fits crossed
  effects as variance components inside a single group that holds every rating: each component's
  design matrix has one indicator column per participant (or phrase). The mixed model's tests
  are Wald z tests (statsmodels gives no Satterthwaite or Kenward-Roger degrees of freedom), so
  with few participants its p-values are liberal. The result says which was run and why.

statsmodels is imported by submodule, inside the functions that need it: ``statsmodels.api``
does not import with the installed pandas 3.1.2.

NaN marks a figure that is undefined (fewer than two participants, no spread).

Results in this project on the demo data come from simulated or procedural data, never from human
ratings: the tests generate ratings with numpy, and the demo's clips come from a procedural corpus.
"""

import math
import warnings
from collections.abc import Hashable
from dataclasses import dataclass
from typing import Literal

import numpy as np
from scipy import stats

from evaluation.analysis.ratings import (
    Ratings,
)


@dataclass(frozen=True)
class AnovaRow:
    """One effect of the repeated-measures ANOVA."""

    effect: str  # "condition", "phrase" or "condition:phrase"
    f_value: float
    num_df: float
    den_df: float
    p: float


@dataclass(frozen=True)
class FixedEffect:
    """One coefficient of the mixed model: the intercept (the baseline condition's mean) or a
    condition's difference from the baseline."""

    term: str
    estimate: float
    se: float
    z: float
    p: float


@dataclass(frozen=True)
class MixedModelResult:
    """``score ~ condition + (1 | participant) + (1 | phrase)``, REML."""

    baseline: Hashable  # the condition the intercept stands for
    fixed_effects: list[FixedEffect]
    participant_variance: float
    phrase_variance: float
    residual_variance: float
    condition_chi2: float  # Wald test that every condition difference is 0
    condition_df: int
    condition_p: float
    n_ratings: int
    converged: bool
    warnings: tuple[str, ...]  # what statsmodels warned about while fitting


@dataclass(frozen=True)
class ModelResult:
    """Which model :func:`condition_model` ran, why, and its result."""

    method: Literal["anova_rm", "mixed_lm"]
    reason: str
    anova: list[AnovaRow] | None = None
    mixed: MixedModelResult | None = None


def design_gaps(ratings: Ratings) -> list[str]:
    """Why the ratings are not a complete participant x condition x phrase design (empty if they are).

    Complete: every participant rated every condition of every phrase, one rating each, with at
    least two participants, conditions and phrases.
    """
    gaps = []
    for name, labels in (
        ("participants", ratings.participants),
        ("conditions", ratings.conditions),
        ("phrases", ratings.phrases),
    ):
        if len(labels) < 2:
            gaps.append(f"only {len(labels)} {name}")
    cells = len(ratings.participants) * len(ratings.conditions) * len(ratings.phrases)
    if len(ratings) < cells:
        seen: dict = {}
        for participant, phrase in zip(ratings.participant, ratings.phrase, strict=True):
            seen.setdefault(participant, set()).add(phrase)
        partial = sum(len(phrases) < len(ratings.phrases) for phrases in seen.values())
        gaps.append(
            f"{cells - len(ratings)} of {cells} participant x condition x phrase cells have no "
            f"rating ({partial} of {len(seen)} participants did not see every phrase)"
        )
    return gaps


def repeated_measures_anova(ratings: Ratings) -> list[AnovaRow]:
    """statsmodels AnovaRM, within factors condition and phrase, subject participant.

    Raises ValueError when the design is not complete (:func:`design_gaps`).
    """
    from statsmodels.stats.anova import AnovaRM

    gaps = design_gaps(ratings)
    if gaps:
        raise ValueError("AnovaRM needs a complete design: " + "; ".join(gaps))
    table = (
        AnovaRM(
            _frame(ratings), depvar="score", subject="participant", within=["condition", "phrase"]
        )
        .fit()
        .anova_table
    )
    return [
        AnovaRow(
            str(effect),
            float(row["F Value"]),
            float(row["Num DF"]),
            float(row["Den DF"]),
            float(row["Pr > F"]),
        )
        for effect, row in table.iterrows()
    ]


def _frame(ratings: Ratings):
    import pandas as pd

    # Labels as text, so that AnovaRM's grouping never mixes types.
    return pd.DataFrame(
        {
            "participant": [str(p) for p in ratings.participant],
            "condition": [str(c) for c in ratings.condition],
            "phrase": [str(q) for q in ratings.phrase],
            "score": ratings.score,
        }
    )


def mixed_model(ratings: Ratings, baseline: Hashable | None = None) -> MixedModelResult:
    """The linear mixed model with crossed random intercepts (see the module docstring).

    ``baseline`` is the condition the intercept stands for: by default the reference condition
    if one has that role, else the first condition. The design matrices are built here with NumPy
    (no formulas): fixed effects are an intercept plus one indicator per other condition; the
    variance components are indicator matrices of participant and of phrase in one group.
    """
    from statsmodels.regression.mixed_linear_model import MixedLM, VCSpec

    conditions = ratings.conditions
    if baseline is None:
        references = [c for c in conditions if ratings.role(c) == "reference"]
        baseline = references[0] if references else conditions[0]
    others = [c for c in conditions if c != baseline]
    exog = np.column_stack(
        [np.ones(len(ratings))] + [(ratings.condition == c).astype(float) for c in others]
    )
    components = {
        name: (labels, np.column_stack([(column == label).astype(float) for label in labels]))
        for name, column, labels in (
            ("participant", ratings.participant, ratings.participants),
            ("phrase", ratings.phrase, ratings.phrases),
        )
    }
    vc = VCSpec(
        names=list(components),
        colnames=[[[str(label) for label in labels]] for labels, _ in components.values()],
        mats=[[matrix] for _, matrix in components.values()],
    )
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        model = MixedLM(ratings.score, exog, groups=np.zeros(len(ratings)), exog_vc=vc)
        # Powell first: it converges where a variance component sits at 0, which defeats the
        # gradient methods (seen on simulated ratings with no phrase effect).
        result = model.fit(reml=True, method=["powell", "lbfgs"])

    k = exog.shape[1]
    estimates, covariance = np.asarray(result.fe_params), np.asarray(result.cov_params())[:k, :k]
    se = np.sqrt(np.diag(covariance))
    z = estimates / se
    names = [f"intercept ({baseline})"] + [f"{c} - {baseline}" for c in others]
    differences = estimates[1:]
    chi2 = (
        float(differences @ np.linalg.solve(covariance[1:, 1:], differences))
        if others
        else math.nan
    )
    return MixedModelResult(
        baseline=baseline,
        fixed_effects=[
            FixedEffect(name, float(e), float(s), float(zz), float(2 * stats.norm.sf(abs(zz))))
            for name, e, s, zz in zip(names, estimates, se, z, strict=True)
        ],
        participant_variance=float(result.vcomp[0]),
        phrase_variance=float(result.vcomp[1]),
        residual_variance=float(result.scale),
        condition_chi2=chi2,
        condition_df=len(others),
        condition_p=float(stats.chi2.sf(chi2, len(others))) if others else math.nan,
        n_ratings=len(ratings),
        converged=bool(result.converged),
        warnings=tuple(dict.fromkeys(str(w.message) for w in caught)),
    )


def condition_model(ratings: Ratings) -> ModelResult:
    """AnovaRM when the design is complete, else the mixed model; the result says which and why."""
    gaps = design_gaps(ratings)
    if not gaps:
        reason = (
            f"complete design: all {len(ratings.participants)} participants rated all "
            f"{len(ratings.conditions)} conditions of all {len(ratings.phrases)} phrases"
        )
        return ModelResult("anova_rm", reason, anova=repeated_measures_anova(ratings))
    reason = "incomplete design, so a mixed model instead of AnovaRM: " + "; ".join(gaps)
    return ModelResult("mixed_lm", reason, mixed=mixed_model(ratings))
