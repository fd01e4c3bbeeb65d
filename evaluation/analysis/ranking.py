"""Ranking: a participant orders a page's clips from best to worst; the statistics, no Django.

The first part of issue 30's ranking design: the figures over its answers and the draw of its
pages, as plain functions. The report section over them is
:mod:`evaluation.analysis.ranking_report`.

**Answers.** A page shows every compared condition's clip of one phrase, in a random order, and
the participant gives each a rank, 1 the best: the ranks of a page are a permutation of
``1 .. k`` over the ``k`` conditions (:func:`pages_from_rows` refuses anything else). A
participant ranks each phrase at most once; one who left some phrases unranked simply has
fewer pages, and every figure below is over the pages each participant has.

Several pages of one participant are not independent, so every test counts participants:

- **Mean rank** (:func:`mean_ranks`): each participant's mean rank of a condition over their
  pages (exact, a :class:`~fractions.Fraction`), then the mean of those over participants with a
  t-based 95 % interval over participants (:func:`evaluation.analysis.ratings.mean_ci`).
- **Friedman test and Kendall's W** (:func:`friedman`): the blocks are the participants, each
  block's values that participant's mean ranks of the conditions, ranked within the block
  (tied mean ranks get their average rank). ``chi2 = (12 / (n k (k+1)) sum_j R_j^2 - 3 n (k+1))
  / C`` with ``R_j`` condition j's sum of within-participant ranks over the ``n`` participants
  and ``C = 1 - sum(t^3 - t) / (n (k^3 - k))`` the tie correction over every block's groups of
  ``t`` tied values; ``p`` from chi-squared on ``k - 1`` degrees of freedom (scipy's
  ``friedmanchisquare`` computes the same, for ``k >= 3``). Kendall's coefficient of
  concordance with the same tie correction, ``W = 12 S / (n^2 (k^3 - k) - n sum(t^3 - t))``,
  ``S = sum_j (R_j - n (k+1) / 2)^2``, which is ``chi2 / (n (k - 1))``. Computed in exact
  arithmetic; NaN with a reason for fewer than two participants or when every block is one tie.
- **Plackett-Luce strengths** (:func:`plackett_luce`): each condition's strength ``s`` such that
  a page's order ``c_1 > c_2 > .. > c_k`` has probability ``prod_j exp(s_{c_j}) / sum_{l >= j}
  exp(s_{c_l})``, fitted by maximum likelihood over every page with choix's I-LSR (Maystre and
  Grossglauser 2015), natural log scale, centred on 0. The fit exists only when the "ranked
  above" graph is strongly connected (Hunter 2004): otherwise :class:`~evaluation.analysis.
  pairwise.NoFit` says why. :func:`bootstrap_strengths` gives percentile intervals over
  resamples of the participants with replacement, seeded, every resample fitted at once.
- **Pairwise sign tests** (:func:`pair_tests`): per pair of conditions, each participant's net
  count of pages ranking ``a`` above ``b`` minus ``b`` above ``a``; a two-sided exact sign test
  over participants (those at 0 dropped and counted), Holm over the pairs.

**The draw** (:func:`page_schedule`): one page per phrase, the phrases in a random order, each
page's conditions in a random order of their own (the slots carry no condition).
"""

import math
from collections.abc import Hashable, Mapping, Sequence
from dataclasses import dataclass
from fractions import Fraction
from itertools import combinations

import numpy as np
from scipy import stats

from evaluation.analysis.clustered import participant_sign_test
from evaluation.analysis.pairs import holm
from evaluation.analysis.pairwise import (
    CONFIDENCE,
    Interval,
    NoFit,
    participant_resamples,
    percentile_intervals,
    strongly_connected,
)
from evaluation.analysis.ratings import mean_ci

BOOTSTRAP_RESAMPLES = 10_000


@dataclass(frozen=True)
class Page:
    """One ranked page: ``order`` the conditions from best (rank 1) to worst."""

    participant: Hashable
    phrase: Hashable
    order: tuple


def pages_from_rows(rows: Sequence[Mapping], conditions: Sequence[Hashable]) -> list[Page]:
    """The ranked pages of answer rows (``participant``, ``phrase``, ``condition``, ``rank``: one
    row per clip of a page), in the order the pages first appear. Raises ValueError, naming the
    page, for a condition not in ``conditions``, a rank that is not a whole number, a condition
    ranked twice on a page, or a page whose ranks are not ``1 .. k`` over all ``k`` conditions."""
    conditions = list(conditions)
    ranked: dict[tuple, dict[Hashable, int]] = {}
    for row in rows:
        key = (row["participant"], row["phrase"])
        condition, rank = row["condition"], row["rank"]
        if condition not in conditions:
            raise ValueError(f"page {key}: {condition!r} is not one of {conditions}")
        if isinstance(rank, bool) or not isinstance(rank, int | np.integer):
            raise ValueError(
                f"page {key}: the rank of {condition!r} is {rank!r}, not a whole number"
            )
        page = ranked.setdefault(key, {})
        if condition in page:
            raise ValueError(f"page {key}: {condition!r} is ranked twice")
        page[condition] = int(rank)
    pages = []
    for (participant, phrase), page in ranked.items():
        if sorted(page.values()) != list(range(1, len(conditions) + 1)):
            raise ValueError(
                f"page {(participant, phrase)}: the ranks {sorted(page.values())} are not 1 .. "
                f"{len(conditions)} over the {len(conditions)} conditions"
            )
        pages.append(Page(participant, phrase, tuple(sorted(page, key=page.get))))
    return pages


def participant_mean_ranks(
    pages: Sequence[Page], conditions: Sequence[Hashable]
) -> dict[Hashable, dict[Hashable, Fraction]]:
    """``{participant: {condition: exact mean rank over their pages}}``."""
    sums: dict[Hashable, list] = {}
    for page in pages:
        own = sums.setdefault(page.participant, [dict.fromkeys(conditions, 0), 0])
        for rank, condition in enumerate(page.order, start=1):
            own[0][condition] += rank
        own[1] += 1
    return {
        person: {c: Fraction(total[c], count) for c in conditions}
        for person, (total, count) in sums.items()
    }


@dataclass(frozen=True)
class ConditionRank:
    condition: Hashable
    n_participants: int
    n_pages: int
    mean_rank: float  # mean over participants of each one's mean rank (1 = best)
    low: float  # t-based 95 % interval over participants; NaN for fewer than two
    high: float
    first: int  # pages ranking it best, pooled
    last: int  # pages ranking it worst, pooled


def mean_ranks(
    pages: Sequence[Page], conditions: Sequence[Hashable], confidence: float = CONFIDENCE
) -> list[ConditionRank]:
    """Per condition (in the order of ``conditions``), over participants (module docstring)."""
    own = participant_mean_ranks(pages, conditions)
    rows = []
    for condition in conditions:
        values = [float(means[condition]) for means in own.values()]
        low, high = mean_ci(values, confidence)
        rows.append(
            ConditionRank(
                condition=condition,
                n_participants=len(values),
                n_pages=len(pages),
                mean_rank=float(np.mean(values)) if values else math.nan,
                low=low,
                high=high,
                first=sum(page.order[0] == condition for page in pages),
                last=sum(page.order[-1] == condition for page in pages),
            )
        )
    return rows


def block_ranks(values: Sequence[Fraction]) -> list[Fraction]:
    """Ranks of ``values`` within one block, 1 the smallest, tied values their average rank."""
    order = sorted(range(len(values)), key=lambda i: values[i])
    ranks: list[Fraction] = [Fraction(0)] * len(values)
    start = 0
    while start < len(order):
        end = start
        while end + 1 < len(order) and values[order[end + 1]] == values[order[start]]:
            end += 1
        for i in order[start : end + 1]:
            ranks[i] = Fraction(start + end + 2, 2)
        start = end + 1
    return ranks


@dataclass(frozen=True)
class Friedman:
    n_participants: int  # blocks
    n_conditions: int
    rank_sums: dict  # condition -> sum over participants of its within-participant rank
    statistic: float  # chi-squared, tie-corrected; NaN when undefined (see reason)
    df: int
    p: float
    kendall_w: float  # tie-corrected, chi2 / (n (k - 1))
    tie_correction: float  # C = 1 - sum(t^3 - t) / (n (k^3 - k)); 1 without ties
    tied_blocks: int  # participants with some tied mean ranks
    reason: str = ""  # why the statistic is NaN


def friedman(pages: Sequence[Page], conditions: Sequence[Hashable]) -> Friedman:
    """The Friedman test over participants and Kendall's W (see the module docstring): each
    participant one block, its values their mean ranks of the conditions over their pages."""
    conditions = list(conditions)
    k = len(conditions)
    blocks = [
        block_ranks([means[c] for c in conditions])
        for means in participant_mean_ranks(pages, conditions).values()
    ]
    n = len(blocks)
    sums = [sum((block[j] for block in blocks), Fraction(0)) for j in range(k)]
    ties = 0
    tied_blocks = 0
    for block in blocks:
        groups = [block.count(value) for value in set(block)]
        ties += sum(t**3 - t for t in groups)
        tied_blocks += any(t > 1 for t in groups)
    correction = 1 - Fraction(ties, n * (k**3 - k)) if n and k > 1 else Fraction(0)
    base = {
        "n_participants": n,
        "n_conditions": k,
        "rank_sums": {c: float(s) for c, s in zip(conditions, sums, strict=True)},
        "df": max(k - 1, 0),
        "tie_correction": float(correction),
        "tied_blocks": tied_blocks,
    }
    reason = ""
    if k < 2:
        reason = f"the test needs at least two conditions, there are {k}"
    elif n < 2:
        reason = f"the test needs at least two participants with pages, there are {n}"
    elif correction == 0:
        reason = "every participant's mean ranks are all tied: there is nothing to rank"
    if reason:
        nan = math.nan
        return Friedman(**base, statistic=nan, p=nan, kendall_w=nan, reason=reason)
    chi2 = (Fraction(12, n * k * (k + 1)) * sum(s * s for s in sums) - 3 * n * (k + 1)) / correction
    w = chi2 / (n * (k - 1))
    return Friedman(
        **base,
        statistic=float(chi2),
        p=float(stats.chi2.sf(float(chi2), k - 1)),
        kendall_w=float(w),
    )


@dataclass(frozen=True)
class PairRanking:
    a: Hashable
    b: Hashable
    pages_a_above: int  # pages ranking a above b, pooled
    pages_b_above: int
    n_participants: int  # participants with a page showing both
    participants_a: int  # participants whose net count is for a
    participants_b: int
    participants_even: int  # net 0: dropped from the sign test
    sign_p: float  # two-sided exact binomial of participants_a of the decided, against 1/2
    sign_p_holm: float


def pair_tests(pages: Sequence[Page], conditions: Sequence[Hashable]) -> list[PairRanking]:
    """Per pair of ``conditions`` (in their order), the sign test over participants of each one's
    net count of pages ranking ``a`` above ``b`` (see the module docstring), Holm over the pairs."""
    rows = []
    for a, b in combinations(conditions, 2):
        nets: dict[Hashable, int] = {}
        above = [0, 0]
        for page in pages:
            a_first = page.order.index(a) < page.order.index(b)
            above[0 if a_first else 1] += 1
            nets[page.participant] = nets.get(page.participant, 0) + (1 if a_first else -1)
        sign = participant_sign_test(nets.values())
        rows.append(
            [a, b, above[0], above[1], len(nets), sign.positive, sign.negative, sign.even, sign.p]
        )
    adjusted = holm([row[-1] for row in rows])
    return [PairRanking(*row, sign_p_holm=h) for row, h in zip(rows, adjusted, strict=True)]


def above_counts(pages: Sequence[Page], index: Mapping[Hashable, int]) -> np.ndarray:
    """``(k, k)``: ``counts[i, j]`` the pages ranking condition i above condition j."""
    counts = np.zeros((len(index), len(index)))
    for page in pages:
        order = [index[c] for c in page.order]
        for upper, i in enumerate(order):
            for j in order[upper + 1 :]:
                counts[i, j] += 1
    return counts


def plackett_luce(pages: Sequence[Page], conditions: Sequence[Hashable]) -> dict:
    """``{condition: strength}``, the maximum-likelihood Plackett-Luce strengths (natural log
    scale, centred on 0) over every page, by choix's I-LSR. Raises NoFit when they have no finite
    maximum (some group of conditions was never ranked above the rest, or always was)."""
    import choix

    index = {c: i for i, c in enumerate(conditions)}
    counts = above_counts(pages, index)
    if not pages or not strongly_connected(counts[None])[0]:
        raise NoFit(
            "the strengths have no finite estimate: some conditions were never ranked above the "
            "others, or always were (more pages, or fewer conditions, are needed)"
        )
    data = [[index[c] for c in page.order] for page in pages]
    strengths = choix.ilsr_rankings(len(index), data, alpha=0.0, tol=1e-12, max_iter=10_000)
    strengths = strengths - strengths.mean()
    return {c: float(strengths[i]) for c, i in index.items()}


def choice_counts(
    pages: Sequence[Page], conditions: Sequence[Hashable]
) -> tuple[list[Hashable], np.ndarray, np.ndarray]:
    """A ranking as its successive choices (the best of all, the best of the rest, ...): the
    participants, the choice sets that occur ``(S, k)`` as membership, and each participant's
    counts ``(P, S, k)`` of how often each condition was chosen from each set. The Plackett-Luce
    likelihood depends on the pages only through these counts."""
    index = {c: i for i, c in enumerate(conditions)}
    sets: dict[frozenset, int] = {}
    people: dict[Hashable, list[tuple[int, int]]] = {}
    for page in pages:
        order = [index[c] for c in page.order]
        chosen = people.setdefault(page.participant, [])
        for j in range(len(order) - 1):
            at = sets.setdefault(frozenset(order[j:]), len(sets))
            chosen.append((at, order[j]))
    membership = np.zeros((len(sets), len(index)), bool)
    for members, at in sets.items():
        membership[at, list(members)] = True
    counts = np.zeros((len(people), len(sets), len(index)))
    for p, chosen in enumerate(people.values()):
        for at, winner in chosen:
            counts[p, at, winner] += 1
    return list(people), membership, counts


def fit_choices(
    counts: np.ndarray, membership: np.ndarray, tol: float = 1e-11, max_iter: int = 200
) -> np.ndarray:
    """Plackett-Luce strengths, centred, for each ``(S, k)`` choice-count table of ``counts``
    ``(R, S, k)`` over the choice sets ``membership`` ``(S, k)``, all with a finite maximum, by
    Newton's method on the concave log-likelihood ``sum c_{s,i} (x_i - log sum_{l in s}
    exp x_l)`` (the first strength held at 0 while fitting); steps capped at 2 log units. Raises
    RuntimeError if some fit has not converged in ``max_iter`` steps."""
    n_fits, _, k = counts.shape
    chosen = counts.sum(axis=1)  # (R, k)
    per_set = counts.sum(axis=2)  # (R, S): choices made from each set
    strengths = np.zeros((n_fits, k))
    for _ in range(max_iter):
        weight = np.exp(strengths - strengths.max(axis=1, keepdims=True))[:, None, :] * membership
        p = weight / weight.sum(axis=2, keepdims=True)  # (R, S, k): chance of i from set s
        expected = np.einsum("rs,rsk->rsk", per_set, p)  # (R, S, k)
        gradient = chosen - expected.sum(axis=1)  # (R, k)
        curvature = expected.sum(axis=1)[:, :, None] * np.eye(k) - np.einsum(
            "rsi,rsj->rij", expected, p
        )  # (R, k, k): minus the Hessian
        step = np.linalg.solve(curvature[:, 1:, 1:], gradient[:, 1:, None])[..., 0]
        largest = np.abs(step).max(axis=1, keepdims=True)
        strengths[:, 1:] += step * np.minimum(1.0, 2.0 / np.maximum(largest, 1e-300))
        if largest.max() < tol:
            break
    else:
        raise RuntimeError("a Plackett-Luce fit did not converge")
    return strengths - strengths.mean(axis=1, keepdims=True)


def bootstrap_strengths(
    pages: Sequence[Page],
    conditions: Sequence[Hashable],
    n_resamples: int = BOOTSTRAP_RESAMPLES,
    seed: int = 0,
    confidence: float = CONFIDENCE,
) -> tuple[dict[Hashable, Interval], int]:
    """Percentile intervals of each condition's Plackett-Luce strength over ``n_resamples``
    resamples of the participants with replacement (seeded, the resampling of
    :func:`evaluation.analysis.pairwise.participant_resamples`), and how many resamples had no
    finite fit and were left out. Every resample is fitted at once (:func:`fit_choices` on the
    resample's choice counts: the same maximum as :func:`plackett_luce`)."""
    conditions = list(conditions)
    people, membership, counts = choice_counts(pages, conditions)
    if not people:
        raise NoFit("no pages to resample")
    index = {c: i for i, c in enumerate(conditions)}
    k = len(conditions)
    by_person = {person: [] for person in people}
    for page in pages:
        by_person[page.participant].append(page)
    above = np.array([above_counts(by_person[p], index) for p in people]).reshape(len(people), -1)
    drawn = participant_resamples(len(people), n_resamples, seed)
    finite = strongly_connected((drawn @ above).reshape(n_resamples, k, k))
    if not finite.any():
        raise NoFit("no resample of the participants had a finite fit")
    resampled = (drawn[finite] @ counts.reshape(len(people), -1)).reshape(-1, *counts.shape[1:])
    draws = fit_choices(resampled, membership)
    return percentile_intervals(draws, conditions, confidence), int((~finite).sum())


def page_schedule(
    conditions: Sequence[Hashable], phrases: Sequence[Hashable], seed: int
) -> list[tuple[Hashable, list]]:
    """One participant's pages: ``(phrase, conditions in their slots' order)`` for every phrase,
    the phrases in a random order and each page's conditions shuffled on their own, seeded."""
    if len(conditions) < 2:
        raise ValueError("a ranking design needs at least two conditions")
    rng = np.random.default_rng(seed)
    pages = []
    for i in rng.permutation(len(phrases)):
        slots = rng.permutation(len(conditions))
        pages.append((phrases[i], [conditions[j] for j in slots]))
    return pages
