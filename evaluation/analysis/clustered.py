"""Answers that come several per participant (pairwise, appropriateness, ranking): tests and
intervals that count participants, not answers, since one participant's answers are not
independent of each other. Plain functions, no Django.
"""

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np
from scipy import stats

from evaluation.analysis.ratings import (
    CONFIDENCE,
)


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
