"""Every pair of conditions compared over participants' condition means, no Django.

- **Per pair of conditions** (:func:`compare_pairs`): everything is over per-participant
  condition means. The paired t-test, the Wilcoxon signed-rank test (SciPy's defaults:
  ``zero_method="wilcox"``, ``method="auto"``), the mean difference with its t-based 95 % CI and
  Cohen's d_z use the participants who rated both conditions. The Wilcoxon test ranks *exact*
  differences (:func:`exact_participant_means`): float means of whole points come out a few
  bits apart where they are equal, which hid the ties from SciPy (it then used the exact null,
  which ties forbid, and ranked equal differences apart). Welch's t-test treats the two
  conditions' means as independent samples (every participant who rated each): it ignores the
  pairing and is there because the study's published figures can only be re-read that way (see
  docs/table-5-2.md). Each test's p-values are Holm-corrected across all pairs (:func:`holm`,
  NumPy, tested against statsmodels' ``multipletests(method="holm")``; over the pairs whose
  p-value is defined).
- **Cohen's d_z** is the mean of the paired differences over their SD (``ddof=1``). Its 95 % CI is
  the exact interval from the noncentral t distribution (Steiger & Fouladi's inversion): with
  ``t = d_z * sqrt(n)`` and ``df = n - 1``, the limits are the noncentrality parameters ``ncp``
  at which ``nct.cdf(t, df, ncp)`` is 0.975 and 0.025, divided by ``sqrt(n)``.
- **Follow-up sample size** (:func:`follow_up_sample_size`): participants a new within-subject
  study needs for a two-sided paired t-test to detect the observed d_z with 80 % power at
  ``alpha / m``, ``m`` the number of pairs. ``alpha / m`` is Holm's most conservative step (the
  one the smallest p-value must pass), so the figure holds for every pair whatever its rank.
  statsmodels ``TTestPower.solve_power``, rounded up.

NaN marks a figure that is undefined (fewer than two participants, no spread).

Results in this project on the demo data come from simulated or procedural data, never from human
ratings: the tests generate ratings with numpy, and the demo's clips come from a procedural corpus.
"""

import math
import warnings
from collections.abc import Hashable, Sequence
from dataclasses import dataclass
from fractions import Fraction
from itertools import combinations

import numpy as np
from scipy import optimize, stats

from evaluation.analysis.ratings import (
    CONFIDENCE,
    Ratings,
    exact_participant_means,
    mean_ci,
    participant_means,
)

# The largest follow-up study the report sizes. A d_z near 0 (two conditions rated alike) would
# otherwise send the search to astronomically large n, where SciPy's t quantile fails outright.
FOLLOW_UP_LIMIT = 100_000


def signed_rank_test(differences: Sequence[Fraction]) -> tuple[float, float]:
    """``(statistic, p)`` of the two-sided Wilcoxon signed-rank test of exact ``differences``
    (SciPy 1.15's defaults: zeros dropped from the ranks; the exact null for n <= 50 without ties
    or zeros; with them, every sign flip enumerated for n <= 13, else the normal approximation
    with the tie correction); NaN when every difference is 0.

    SciPy is given ``float(d)``: a Fraction converts to the float nearest to it, so equal
    differences give equal floats and a difference and its negation give opposite ones. Distinct
    fractions with denominators this small never meet at one float, so SciPy sees exactly the
    ties there are."""
    values = np.array([float(d) for d in differences])
    if not len(values) or not np.any(values != 0):
        return math.nan, math.nan
    result = stats.wilcoxon(values)
    return float(result.statistic), float(result.pvalue)


@dataclass(frozen=True)
class PairComparison:
    """Condition ``a`` against condition ``b`` over per-participant condition means (``a - b``)."""

    a: Hashable
    b: Hashable
    n_paired: int  # participants who rated both
    mean_difference: float  # mean over paired participants of (mean a - mean b)
    difference_ci_low: float  # t-based 95 % CI of mean_difference
    difference_ci_high: float
    paired_t: float
    paired_df: float
    paired_p: float
    paired_p_holm: float
    wilcoxon_statistic: float
    wilcoxon_p: float
    wilcoxon_p_holm: float
    n_a: int  # participants with a mean for a (Welch)
    n_b: int
    welch_t: float
    welch_df: float
    welch_p: float
    welch_p_holm: float
    d_z: float  # Cohen's d_z: mean difference / SD of the differences
    d_z_ci_low: float  # noncentral-t 95 % CI of d_z
    d_z_ci_high: float
    follow_up_n: int | None  # participants for 80 % power at alpha / number of pairs


def compare_pairs(
    ratings: Ratings, alpha: float = 0.05, power: float = 0.8, confidence: float = CONFIDENCE
) -> list[PairComparison]:
    """Every pair of conditions (in :attr:`Ratings.conditions` order, ``a`` before ``b``).

    ``alpha`` and ``power`` set the follow-up sample size (``alpha`` divided by the number of
    pairs); ``confidence`` the intervals.
    """
    means, exact = participant_means(ratings), exact_participant_means(ratings)
    pairs = list(combinations(ratings.conditions, 2))
    rows = [_compare(means[a], means[b], exact[a], exact[b], confidence) for a, b in pairs]
    adjusted = {
        test: holm([row[f"{test}_p"] for row in rows]) for test in ("paired", "wilcoxon", "welch")
    }
    return [
        PairComparison(
            a=a,
            b=b,
            **row,
            paired_p_holm=adjusted["paired"][i],
            wilcoxon_p_holm=adjusted["wilcoxon"][i],
            welch_p_holm=adjusted["welch"][i],
            follow_up_n=follow_up_sample_size(row["d_z"], len(pairs), alpha, power),
        )
        for i, ((a, b), row) in enumerate(zip(pairs, rows, strict=True))
    ]


def _compare(means_a: dict, means_b: dict, exact_a: dict, exact_b: dict, confidence: float) -> dict:
    both = [p for p in means_a if p in means_b]
    x = np.array([means_a[p] for p in both])
    y = np.array([means_b[p] for p in both])
    differences = x - y
    row = {"n_paired": len(both), "n_a": len(means_a), "n_b": len(means_b)}
    row["mean_difference"] = float(differences.mean()) if len(both) else math.nan
    row["difference_ci_low"], row["difference_ci_high"] = mean_ci(differences, confidence)

    spread = len(both) > 1 and np.std(differences) > 0
    if spread:
        paired = stats.ttest_rel(x, y)
        row |= {"paired_t": float(paired.statistic), "paired_df": float(paired.df)}
        row["paired_p"] = float(paired.pvalue)
        row["d_z"] = float(differences.mean() / differences.std(ddof=1))
        row["d_z_ci_low"], row["d_z_ci_high"] = cohens_dz_ci(row["d_z"], len(both), confidence)
    else:
        row |= dict.fromkeys(("paired_t", "paired_df", "paired_p", "d_z"), math.nan)
        row |= dict.fromkeys(("d_z_ci_low", "d_z_ci_high"), math.nan)

    row["wilcoxon_statistic"], row["wilcoxon_p"] = signed_rank_test(
        [exact_a[p] - exact_b[p] for p in both]
    )

    a_values, b_values = np.array(list(means_a.values())), np.array(list(means_b.values()))
    if len(a_values) > 1 and len(b_values) > 1 and (np.std(a_values) > 0 or np.std(b_values) > 0):
        with warnings.catch_warnings():
            # One group all alike (every participant's mean the same) is a valid Welch test:
            # its variance is 0 and the other's carries the test. SciPy still warns of
            # "precision loss" when it computes that 0; the result is exact.
            warnings.filterwarnings("ignore", "Precision loss occurred", RuntimeWarning)
            welch = stats.ttest_ind(a_values, b_values, equal_var=False)
        row |= {"welch_t": float(welch.statistic), "welch_df": float(welch.df)}
        row["welch_p"] = float(welch.pvalue)
    else:
        row |= dict.fromkeys(("welch_t", "welch_df", "welch_p"), math.nan)
    return row


def holm(pvalues: Sequence[float]) -> list[float]:
    """Holm-adjusted p-values over the finite ones; NaN stays NaN.

    Holm's step-down in NumPy, as statsmodels' ``multipletests(method="holm")`` computes it
    (checked against it in tests/evaluation/analysis/test_statistics.py): sorted ascending, the
    k-th smallest times ``m - k``, a running maximum, capped at 1. Not multipletests itself:
    it runs ``gc.collect()`` on every call, which cost a report page's process 0.1 s a call
    (``python -m bench.bench_holm`` measures both)."""
    pvalues = np.asarray(pvalues, dtype=float)
    adjusted = np.full(len(pvalues), math.nan)
    finite = np.flatnonzero(np.isfinite(pvalues))
    if finite.size:
        order = finite[np.argsort(pvalues[finite], kind="stable")]
        steps = pvalues[order] * np.arange(finite.size, 0, -1)
        adjusted[order] = np.minimum(np.maximum.accumulate(steps), 1.0)
    return [float(p) for p in adjusted]


def cohens_dz_ci(d_z: float, n: int, confidence: float = CONFIDENCE) -> tuple[float, float]:
    """The noncentral-t confidence interval of Cohen's d_z from ``n`` paired differences.

    The limits are ``ncp / sqrt(n)`` for the noncentrality parameters at which
    ``nct.cdf(d_z * sqrt(n), n - 1, ncp)`` equals ``(1 + confidence) / 2`` (lower limit) and
    ``(1 - confidence) / 2`` (upper limit). Raises ValueError for ``n < 2``.
    """
    if n < 2:
        raise ValueError(f"d_z needs at least 2 paired differences, got {n}")
    t_observed, df, root_n = d_z * math.sqrt(n), n - 1, math.sqrt(n)

    def ncp_at(probability: float) -> float:
        def gap(ncp):
            cdf = stats.nct.cdf(t_observed, df, ncp)
            if not math.isfinite(
                cdf
            ):  # SciPy's nct gives NaN far in its tails, where cdf is 0 or 1
                cdf = 1.0 if ncp < t_observed else 0.0
            return cdf - probability

        # nct.cdf falls as ncp grows: widen a bracket around t until it holds the root.
        width = 1.0
        while gap(t_observed - width) < 0 or gap(t_observed + width) > 0:
            width *= 2
        return optimize.brentq(gap, t_observed - width, t_observed + width, xtol=1e-12, rtol=1e-14)

    return ncp_at(0.5 + confidence / 2) / root_n, ncp_at(0.5 - confidence / 2) / root_n


def follow_up_sample_size(
    d_z: float, n_comparisons: int, alpha: float = 0.05, power: float = 0.8
) -> int | None:
    """Participants for a two-sided paired t-test to detect ``d_z`` at ``alpha / n_comparisons``.

    ``alpha / n_comparisons`` is Holm's most conservative step. The answer is the smallest whole
    n >= 2 whose power reaches ``power``: statsmodels ``TTestPower.solve_power`` rounded up, checked
    at whole n against the noncentral-t power (:func:`paired_power`) and moved if the check fails.
    The check is needed for very large effects (d_z above about 5 at these alphas), where SciPy's
    nct returns NaN in its far tail and solve_power gives up. None when ``d_z`` is 0 or NaN, or
    when even :data:`FOLLOW_UP_LIMIT` participants would not reach ``power``.
    """
    from statsmodels.stats.power import TTestPower
    from statsmodels.tools.sm_exceptions import ConvergenceWarning

    if n_comparisons < 1:
        raise ValueError(f"n_comparisons must be at least 1, got {n_comparisons}")
    if not math.isfinite(d_z) or d_z == 0:
        return None
    effect, level = abs(d_z), alpha / n_comparisons
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)  # a failed solve is caught below
        estimate = float(
            np.squeeze(
                TTestPower().solve_power(
                    effect_size=effect, alpha=level, power=power, alternative="two-sided"
                )
            )
        )
    start = math.ceil(estimate) if math.isfinite(estimate) and estimate >= 2 else 2
    start = min(start, FOLLOW_UP_LIMIT)

    def enough(n: int) -> bool:
        return n >= 2 and paired_power(effect, n, level) >= power

    if not enough(FOLLOW_UP_LIMIT):
        return None
    # The smallest n that is enough, by bisection between a failing lo and a sufficient hi.
    lo, hi = (1, start) if enough(start) else (start, min(2 * start, FOLLOW_UP_LIMIT))
    while not enough(hi):
        lo, hi = hi, min(2 * hi, FOLLOW_UP_LIMIT)
    while hi - lo > 1:
        mid = (lo + hi) // 2
        lo, hi = (lo, mid) if enough(mid) else (mid, hi)
    return hi


def paired_power(d_z: float, n: int, alpha: float) -> float:
    """Power of the two-sided paired (one-sample) t-test with ``n`` pairs at effect ``d_z``.

    ``P(T > c) + P(T < -c)`` for ``T`` noncentral t with ``n - 1`` df and ``ncp = d_z sqrt(n)``,
    ``c`` the ``1 - alpha/2`` quantile of the central t: the same formula as statsmodels
    ``TTestPower.power``, with SciPy's NaN far in a tail read as the tail's limit (0 or 1).
    """
    df, ncp = n - 1, d_z * math.sqrt(n)
    critical = stats.t.ppf(1 - alpha / 2, df)
    upper = stats.nct.sf(critical, df, ncp)
    lower = stats.nct.cdf(-critical, df, ncp)
    if not math.isfinite(upper):
        upper = 1.0 if ncp > critical else 0.0
    if not math.isfinite(lower):
        lower = 1.0 if ncp < -critical else 0.0
    return float(upper + lower)
