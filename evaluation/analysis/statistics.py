"""Statistics of a survey's ratings: plain functions over a long table, no Django.

The input is a :class:`Ratings` table: row ``i`` says that ``participant[i]`` gave ``score[i]``
(0-100) to the clip of ``condition[i]`` for ``phrase[i]``. One row per participant, phrase and
condition; a participant may have seen only some phrases.

What each figure is computed over:

- **Per condition** (:func:`describe_conditions`): ``n_ratings``, ``mean``, ``sd``, ``variance``
  (``ddof=1``), ``median``, ``q1``, ``q3`` and ``iqr`` are over the condition's *individual
  ratings* (every participant x phrase); quartiles use NumPy's default ``linear`` method, the one
  Matplotlib's box plot uses. ``participant_mean`` and ``participant_sd`` are over the
  *per-participant condition means* (each participant's mean over the phrases they rated), and
  ``ci_low``/``ci_high`` is the t-based 95 % confidence interval of ``participant_mean``
  (``t(0.975, n-1) * sd / sqrt(n)``, ``n`` = participants).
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
- **Condition effect** (:func:`condition_model`): a repeated-measures ANOVA over condition x phrase
  (statsmodels ``AnovaRM``, one rating per cell) when every participant rated every condition of
  every phrase; otherwise a linear mixed model, ``score ~ condition`` with crossed random
  intercepts for participant and phrase (statsmodels ``MixedLM``, REML). statsmodels fits crossed
  effects as variance components inside a single group that holds every rating: each component's
  design matrix has one indicator column per participant (or phrase). The mixed model's tests
  are Wald z tests (statsmodels gives no Satterthwaite or Kenward-Roger degrees of freedom), so
  with few participants its p-values are liberal. The result says which was run and why.

NaN marks a figure that is undefined (fewer than two participants, no spread).

statsmodels is imported by submodule, inside the functions that need it: ``statsmodels.api``
does not import with the installed pandas 3.1.2.

Results in this project on the demo data come from simulated or procedural data, never from human
ratings: the tests generate ratings with numpy, and the demo's clips come from a procedural corpus.
"""

import math
import warnings
from collections.abc import Hashable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from fractions import Fraction
from itertools import combinations
from typing import Literal

import numpy as np
from scipy import optimize, stats

CONFIDENCE = 0.95
# The largest follow-up study the report sizes. A d_z near 0 (two conditions rated alike) would
# otherwise send the search to astronomically large n, where SciPy's t quantile fails outright.
FOLLOW_UP_LIMIT = 100_000
# Rank tests read each score as the nearest fraction with at most this denominator (see
# exact_score): the survey's whole points come out exactly, as would any finer step a scale might
# have (halves, tenths), and float noise in a score (anything below about 5e-7) vanishes.
SCORE_DENOMINATOR = 1000


@dataclass(frozen=True)
class Ratings:
    """A long table of ratings, one row per (participant, phrase, condition).

    ``participant``, ``phrase`` and ``condition`` hold hashable labels, ``score`` the 0-100 scores;
    all four have the same length. ``roles`` maps a condition to its role (``reference``,
    ``system`` or ``anchor``, as in the survey's Condition.Role); conditions named in ``roles``
    come first in :attr:`conditions`, in its order, then the others in order of first appearance.
    Raises ValueError for unequal lengths, a score that is not finite, or a repeated row.
    """

    participant: np.ndarray
    phrase: np.ndarray
    condition: np.ndarray
    score: np.ndarray
    roles: Mapping[Hashable, str] = field(default_factory=dict)

    def __post_init__(self):
        columns = {
            name: _labels(getattr(self, name)) for name in ("participant", "phrase", "condition")
        }
        score = np.asarray(self.score, dtype=float).reshape(-1)
        lengths = {len(column) for column in columns.values()} | {len(score)}
        if len(lengths) != 1:
            raise ValueError(f"columns differ in length: {sorted(lengths)}")
        if not np.all(np.isfinite(score)):
            raise ValueError("every score must be a finite number")
        for name, column in columns.items():
            object.__setattr__(self, name, column)
        object.__setattr__(self, "score", score)
        object.__setattr__(self, "roles", dict(self.roles))
        keys = set(zip(self.participant, self.phrase, self.condition, strict=True))
        if len(keys) != len(score):
            raise ValueError("a participant rated the same condition of a phrase more than once")

    @classmethod
    def from_records(
        cls, records: Iterable[Mapping], roles: Mapping[Hashable, str] | None = None
    ) -> "Ratings":
        """A table from mappings with the keys ``participant``, ``phrase``, ``condition``, ``score``."""
        rows = [(r["participant"], r["phrase"], r["condition"], r["score"]) for r in records]
        columns = list(zip(*rows, strict=True)) if rows else [(), (), (), ()]
        return cls(*columns, roles=roles or {})

    def __len__(self) -> int:
        return len(self.score)

    @property
    def participants(self) -> list:
        """Participants in order of first appearance."""
        return _unique(self.participant)

    @property
    def phrases(self) -> list:
        """Phrases in order of first appearance."""
        return _unique(self.phrase)

    @property
    def conditions(self) -> list:
        """Conditions named in ``roles`` (in its order), then the others as they first appear."""
        present = _unique(self.condition)
        named = [c for c in self.roles if c in set(present)]
        return named + [c for c in present if c not in set(named)]

    def role(self, condition: Hashable) -> str:
        """The condition's role, or ``""`` when ``roles`` does not name it."""
        return self.roles.get(condition, "")

    def condition_with_role(self, role: str, name: Hashable | None = None) -> Hashable:
        """``name`` if given (it must be a condition), else the one condition with ``role``.

        Raises ValueError when ``name`` is not a condition, or no or several conditions have the role.
        """
        if name is not None:
            if name not in self.conditions:
                raise ValueError(f"{name!r} is not one of the conditions {self.conditions}")
            return name
        found = [c for c in self.conditions if self.role(c) == role]
        if len(found) != 1:
            raise ValueError(f"{len(found)} conditions have the role {role!r}: name one")
        return found[0]

    def without(self, participants: Iterable[Hashable]) -> "Ratings":
        """The same table without the rows of ``participants``."""
        dropped = set(participants)
        keep = np.array([p not in dropped for p in self.participant], dtype=bool)
        return Ratings(
            self.participant[keep],
            self.phrase[keep],
            self.condition[keep],
            self.score[keep],
            roles=self.roles,
        )

    def scores_of(self, condition: Hashable) -> np.ndarray:
        """Every rating of ``condition``."""
        return self.score[self.condition == condition]


def _labels(values) -> np.ndarray:
    array = np.empty(len(values), dtype=object)
    array[:] = list(values)
    return array


def _unique(values) -> list:
    return list(dict.fromkeys(values.tolist()))


def participant_means(ratings: Ratings) -> dict[Hashable, dict[Hashable, float]]:
    """``{condition: {participant: mean score over the phrases they rated}}``."""
    sums: dict = {}
    for participant, condition, score in zip(
        ratings.participant, ratings.condition, ratings.score, strict=True
    ):
        total, count = sums.setdefault(condition, {}).get(participant, (0.0, 0))
        sums[condition][participant] = (total + score, count + 1)
    return {
        condition: {p: total / count for p, (total, count) in sums[condition].items()}
        for condition in ratings.conditions
    }


def exact_score(score: float) -> Fraction:
    """``score`` as the exact value a rank test compares: the nearest fraction with a
    denominator of at most :data:`SCORE_DENOMINATOR`.

    Why not the float: a rank test asks which values are *equal*, and float arithmetic answers
    that wrongly. Each participant's condition mean is a multiple of 1/k (k phrases), and two
    participants' equal differences of such means, computed in floats, come out a few bits apart
    (7/9 - 4/9 is not 5/9 - 2/9 in binary), so SciPy saw no ties where there were many. Every
    scale the survey stores is whole points (0-100 sliders, 1-5 categories, -2..+2 answers), so
    reading a score back as a small-denominator fraction is exact, and the sums and means built
    from it with :class:`~fractions.Fraction` are exact too.
    """
    return Fraction(float(score)).limit_denominator(SCORE_DENOMINATOR)


def exact_participant_means(ratings: Ratings) -> dict[Hashable, dict[Hashable, Fraction]]:
    """``{condition: {participant: exact mean score}}``, as :func:`participant_means` but in
    exact arithmetic over :func:`exact_score`, for the rank tests."""
    sums: dict = {}
    for participant, condition, score in zip(
        ratings.participant, ratings.condition, ratings.score, strict=True
    ):
        total, count = sums.setdefault(condition, {}).get(participant, (Fraction(0), 0))
        sums[condition][participant] = (total + exact_score(score), count + 1)
    return {
        condition: {p: total / count for p, (total, count) in sums[condition].items()}
        for condition in ratings.conditions
    }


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


def mean_ci(values: Sequence[float], confidence: float = CONFIDENCE) -> tuple[float, float]:
    """The t-based confidence interval of the mean of ``values`` (NaN for fewer than two)."""
    values = np.asarray(values, dtype=float)
    if len(values) < 2:
        return math.nan, math.nan
    mean = float(values.mean())
    half = (
        stats.t.ppf(0.5 + confidence / 2, len(values) - 1)
        * values.std(ddof=1)
        / math.sqrt(len(values))
    )
    return mean - float(half), mean + float(half)


# --- answers that come several per participant --------------------------------------------------


@dataclass(frozen=True)
class SignTest:
    """A two-sided sign test over participants of each one's net preference."""

    positive: int  # participants whose net is above 0
    negative: int  # below 0
    even: int  # exactly 0: they carry no sign and are dropped from the test
    p: float  # exact two-sided binomial test of positive out of positive + negative against 1/2


def participant_sign_test(nets: Iterable[float]) -> SignTest:
    """The sign test over participants of ``nets``, one per participant (for example the
    answers preferring a minus those preferring b). A participant's answers are not independent
    of each other, so the test counts people, not answers: under the null a participant is as
    likely to come out on either side. NaN p when every net is 0."""
    nets = list(nets)
    positive, negative = sum(n > 0 for n in nets), sum(n < 0 for n in nets)
    p = (
        stats.binomtest(positive, positive + negative, 0.5).pvalue
        if positive + negative
        else math.nan
    )
    return SignTest(positive, negative, len(nets) - positive - negative, float(p))


def clustered_share_ci(
    successes: Sequence[int], trials: Sequence[int], confidence: float = CONFIDENCE
) -> tuple[float, float]:
    """The confidence interval of the pooled share ``sum(successes) / sum(trials)`` when each
    participant gave ``trials[i]`` answers, ``successes[i]`` of them a success: participants are
    the clusters. The share's cluster-robust (CR1) standard error, ``sqrt(G / (G - 1) *
    sum((s_i - share * n_i)^2)) / sum(n_i)`` over the G participants with a trial, with t's
    quantile on G - 1 degrees of freedom; clipped to [0, 1]. This is the interval of an OLS
    intercept with cluster-robust covariance (statsmodels ``cov_type="cluster"``, which a test
    checks). NaN for fewer than two participants with a trial; a share of 0 or 1 has no spread
    and its interval is that point."""
    pairs = [(s, n) for s, n in zip(successes, trials, strict=True) if n > 0]
    if len(pairs) < 2:
        return math.nan, math.nan
    s, n = np.array(pairs, dtype=float).T
    share, groups = s.sum() / n.sum(), len(pairs)
    se = math.sqrt(groups / (groups - 1) * float(((s - share * n) ** 2).sum())) / n.sum()
    half = float(stats.t.ppf(0.5 + confidence / 2, groups - 1)) * se
    return max(0.0, share - half), min(1.0, share + half)


# --- per condition ------------------------------------------------------------------------------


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


# --- pairs of conditions ------------------------------------------------------------------------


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


# --- the condition effect -----------------------------------------------------------------------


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


# --- the whole report ---------------------------------------------------------------------------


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


def sample_caption(
    ratings: Ratings, excluded: Mapping[Hashable, Sequence[str]] | None = None, note: str = ""
) -> str:
    """What a figure is computed over, in words, for a title or caption.

    ``excluded`` maps each excluded participant to the rules that excluded them (as
    :class:`evaluation.analysis.screening.ScreeningResult.excluded` gives); ``note`` is appended (say
    there whether the ratings are simulated).
    """
    text = (
        f"{len(ratings.participants)} participants, {len(ratings)} ratings "
        f"({len(ratings.phrases)} phrases, {len(ratings.conditions)} conditions)"
    )
    if excluded:
        by_rule: dict[str, int] = {}
        for rules in excluded.values():
            for rule in rules:
                by_rule[rule] = by_rule.get(rule, 0) + 1
        rules = ", ".join(f"{rule}: {count}" for rule, count in by_rule.items())
        text += f", after excluding {len(excluded)} participants ({rules})"
    else:
        text += ", no exclusions"
    return f"{text}; {note}" if note else text
