"""Pairwise preference between conditions, as the GENEA challenges analyse it; no Django.

The first part of issue 23's pairwise design: the statistics over its answers and the draw of
its pairs, as plain functions. The report section over them is
:mod:`evaluation.analysis.pairwise_report` (docs/designs.md says what else is there).

**Answers.** A participant sees two clips of one phrase, ``left`` and ``right`` (two
conditions), and answers on five points: +2 left much better, +1 left better, 0 no preference,
-1 right better, -2 right much better (:data:`ANSWERS`). :func:`answer_for` turns an answer into
a preference for the pair ``(a, b)`` whichever side each was on.

**Per pair** (:func:`preferences`): how often ``a`` was preferred, ``b`` was, and neither; the
share preferring ``a`` among the answers with a preference, with a cluster-robust interval
(participants the clusters: a participant answers a pair several times, and those answers are
not independent); and a two-sided sign test over participants of each one's net preference
(answers preferring ``a`` minus those preferring ``b``; participants at 0 dropped), Holm-adjusted
over the pairs (:func:`evaluation.analysis.pairs.holm`).

**Bradley-Terry** (:func:`bradley_terry`): each condition's strength ``s`` such that ``a`` is
preferred to ``b`` with probability ``1 / (1 + exp(s_b - s_a))``, fitted by maximum likelihood
over the answers with a preference (ties carry no information in this model and are left out)
with choix's I-LSR (Maystre and Grossglauser 2015), the strengths centred on 0. The fit exists
only when every condition both won and lost against the others in a connected way (choix's
condition for a finite maximum); otherwise :class:`NoFit` says why. :func:`bootstrap_strengths`
gives percentile intervals from resampling participants with replacement, seeded.

**The draw** (:func:`pair_schedule`): each participant's pages, one pair per phrase, with every
unordered pair of conditions shown as equally often as the number of phrases allows (they
differ by at most one) and each pair's sides alternating, so that no condition sits on one side
more than once more than on the other. The pairs are dealt in a random order per participant.
"""

import math
from collections.abc import Hashable, Mapping, Sequence
from dataclasses import dataclass
from itertools import combinations

import numpy as np

from evaluation.analysis.clustered import clustered_share_ci, participant_sign_test
from evaluation.analysis.pairs import holm

ANSWERS = {
    2: "left much better",
    1: "left better",
    0: "no preference",
    -1: "right better",
    -2: "right much better",
}
CONFIDENCE = 0.95
BOOTSTRAP_RESAMPLES = 10_000


class NoFit(ValueError):
    """The Bradley-Terry strengths have no finite maximum-likelihood estimate for these data."""


def answer_for(left: Hashable, right: Hashable, answer: int, a: Hashable) -> int:
    """``answer`` (+2 .. -2, positive for left) as a preference for ``a``: positive when ``a``
    was preferred, whichever side it was on."""
    if answer not in ANSWERS:
        raise ValueError(f"an answer is one of {sorted(ANSWERS)}, got {answer!r}")
    if a == left:
        return answer
    if a == right:
        return -answer
    raise ValueError(f"{a!r} is neither side of the pair ({left!r}, {right!r})")


@dataclass(frozen=True)
class PairPreference:
    a: Hashable
    b: Hashable
    n: int  # answers to this pair
    prefer_a: int
    prefer_b: int
    ties: int  # "no preference"
    share_a: float  # prefer_a / (prefer_a + prefer_b), answers pooled; NaN with no preference
    share_low: float  # cluster-robust interval of share_a, participants the clusters
    share_high: float
    n_participants: int  # participants who answered this pair
    participants_a: int  # participants whose net preference is for a
    participants_b: int  # for b
    participants_even: int  # net 0: dropped from the sign test
    sign_p: float  # sign test over participants: two-sided exact binomial against 1/2
    sign_p_holm: float


def preferences(
    answers: Sequence[Mapping], conditions: Sequence[Hashable], confidence: float = CONFIDENCE
) -> list[PairPreference]:
    """Per pair of ``conditions`` (in their order), from answer rows with ``participant``,
    ``left``, ``right`` and ``answer`` (see the module docstring)."""
    counts = {pair: [0, 0, 0] for pair in combinations(conditions, 2)}
    people: dict[tuple, dict[Hashable, list[int]]] = {pair: {} for pair in counts}
    for row in answers:
        pair = _pair_of(row["left"], row["right"], conditions)
        value = answer_for(row["left"], row["right"], row["answer"], pair[0])
        counts[pair][0 if value > 0 else 1 if value < 0 else 2] += 1
        own = people[pair].setdefault(row["participant"], [0, 0])  # [for a, for b]
        own[0] += value > 0
        own[1] += value < 0
    rows = []
    for (a, b), (wins_a, wins_b, ties) in counts.items():
        decided = wins_a + wins_b
        own = np.array(list(people[a, b].values()), int).reshape(-1, 2)
        low, high = clustered_share_ci(own[:, 0], own[:, 0] + own[:, 1], confidence)
        share = wins_a / decided if decided else math.nan
        sign = participant_sign_test(own[:, 0] - own[:, 1])
        rows.append(
            [a, b, decided + ties, wins_a, wins_b, ties, share, low, high, len(own),
             sign.positive, sign.negative, sign.even, sign.p]
        )  # fmt: skip
    adjusted = holm([row[-1] for row in rows])
    return [PairPreference(*row, sign_p_holm=h) for row, h in zip(rows, adjusted, strict=True)]


def _pair_of(left, right, conditions: Sequence[Hashable]) -> tuple:
    if left == right or left not in conditions or right not in conditions:
        raise ValueError(f"({left!r}, {right!r}) is not a pair of {list(conditions)}")
    first, second = sorted((left, right), key=list(conditions).index)
    return first, second


def _wins(answers: Sequence[Mapping], index: Mapping[Hashable, int]) -> list[tuple[int, int]]:
    """(winner, loser) indices of the answers with a preference, as choix takes them."""
    wins = []
    for row in answers:
        if row["answer"] > 0:
            wins.append((index[row["left"]], index[row["right"]]))
        elif row["answer"] < 0:
            wins.append((index[row["right"]], index[row["left"]]))
    return wins


def _connected_both_ways(wins: Sequence[tuple[int, int]], n: int) -> bool:
    """Whether every condition can be reached from every other along "beat" edges: the
    condition (Zermelo, Ford) for a finite maximum-likelihood Bradley-Terry fit."""
    beats = [set() for _ in range(n)]
    for winner, loser in wins:
        beats[winner].add(loser)

    def reach(start: int, edges) -> set[int]:
        seen, todo = {start}, [start]
        while todo:
            for nxt in edges[todo.pop()]:
                if nxt not in seen:
                    seen.add(nxt)
                    todo.append(nxt)
        return seen

    beaten_by = [set() for _ in range(n)]
    for winner, loser in wins:
        beaten_by[loser].add(winner)
    return n > 0 and len(reach(0, beats)) == n and len(reach(0, beaten_by)) == n


def bradley_terry(answers: Sequence[Mapping], conditions: Sequence[Hashable]) -> dict:
    """``{condition: strength}``, the maximum-likelihood Bradley-Terry strengths (natural log
    scale, centred on 0) over the answers with a preference. Raises NoFit when they have no
    finite maximum (some condition never lost, or never won, against the rest)."""
    import choix

    index = {c: i for i, c in enumerate(conditions)}
    wins = _wins(answers, index)
    if not _connected_both_ways(wins, len(conditions)):
        raise NoFit(
            "the strengths have no finite estimate: some condition was never preferred to the "
            "others, or always was (more answers, or fewer conditions, are needed)"
        )
    strengths = choix.ilsr_pairwise(len(conditions), wins, alpha=0.0, tol=1e-12, max_iter=10_000)
    strengths = strengths - strengths.mean()
    return {c: float(strengths[i]) for c, i in index.items()}


@dataclass(frozen=True)
class Interval:
    low: float
    high: float


def bootstrap_strengths(
    answers: Sequence[Mapping],
    conditions: Sequence[Hashable],
    n_resamples: int = BOOTSTRAP_RESAMPLES,
    seed: int = 0,
    confidence: float = CONFIDENCE,
) -> tuple[dict[Hashable, Interval], int]:
    """Percentile intervals of each condition's strength over ``n_resamples`` resamples of the
    participants (``participant`` of each answer row), with replacement, seeded; and how many
    resamples had no finite fit and were left out (a resample that drew only people who never
    preferred some condition).

    Every resample is fitted at once (:func:`_fit_counts`, Newton's method on the win counts,
    the same maximum as :func:`bradley_terry` finds): a loop of choix fits took 14 s for the
    default 10,000 resamples of 20 participants x 12 answers on a report page, this 0.09 s
    (``python -m bench.bench_pairwise`` measures both)."""
    index = {c: i for i, c in enumerate(conditions)}
    n = len(conditions)
    by_participant: dict[Hashable, np.ndarray] = {}
    for row in answers:
        counts = by_participant.setdefault(row["participant"], np.zeros((n, n)))
        for winner, loser in _wins([row], index):
            counts[winner, loser] += 1
    people = list(by_participant)
    if not people:
        raise NoFit("no answers to resample")
    per_person = np.array([by_participant[p] for p in people]).reshape(len(people), n * n)
    drawn = participant_resamples(len(people), n_resamples, seed)
    wins = (drawn @ per_person).reshape(n_resamples, n, n)  # (R, n, n): wins[r, i, j] i beat j
    finite = strongly_connected(wins)
    if not finite.any():
        raise NoFit("no resample of the participants had a finite fit")
    draws = _fit_counts(wins[finite])
    return percentile_intervals(draws, list(index), confidence), int((~finite).sum())


def participant_resamples(n_people: int, n_resamples: int, seed: int) -> np.ndarray:
    """``(n_resamples, n_people)``: how often each participant is drawn in each resample of
    ``n_people`` with replacement, seeded; a resample's data are this row times the per-person
    counts (one matrix product for every resample). The ranking design's bootstrap shares it."""
    rng = np.random.default_rng(seed)
    drawn = np.zeros((n_resamples, n_people))
    for r in range(n_resamples):
        chosen = rng.integers(0, n_people, n_people)
        drawn[r] = np.bincount(chosen, minlength=n_people)
    return drawn


def percentile_intervals(
    draws: np.ndarray, labels: Sequence[Hashable], confidence: float = CONFIDENCE
) -> dict[Hashable, Interval]:
    """``{label: Interval}``: the equal-tailed percentile interval of each column of ``draws``
    (resamples x labels)."""
    tail = (1 - confidence) / 2 * 100
    low, high = np.percentile(draws, [tail, 100 - tail], axis=0)
    return {c: Interval(float(low[i]), float(high[i])) for i, c in enumerate(labels)}


def strongly_connected(wins: np.ndarray) -> np.ndarray:
    """For each (n, n) win-count matrix of ``wins`` (R, n, n), whether every condition reaches
    every other along "beat" edges (:func:`_connected_both_ways`, for a batch)."""
    n = wins.shape[-1]
    reach = (wins > 0) | np.eye(n, dtype=bool)
    for _ in range(max(1, math.ceil(math.log2(max(n, 2))))):
        reach = (reach.astype(np.int64) @ reach.astype(np.int64)) > 0
    return reach.all(axis=(1, 2))


def _fit_counts(wins: np.ndarray, tol: float = 1e-11, max_iter: int = 200) -> np.ndarray:
    """Bradley-Terry strengths, centred, for each (n, n) win-count matrix of ``wins`` (R, n, n)
    with a finite maximum, by Newton's method on the concave log-likelihood (the first strength
    held at 0 while fitting). Steps are capped at 2 log units, so that a fit far from 0 does
    not overshoot; raises RuntimeError if some fit has not converged in ``max_iter`` steps."""
    n_fits, n, _ = wins.shape
    matches = wins + wins.transpose(0, 2, 1)  # (R, n, n): comparisons of i and j
    won = wins.sum(axis=2)  # (R, n)
    strengths = np.zeros((n_fits, n))
    for _ in range(max_iter):
        p = 1 / (1 + np.exp(strengths[:, None, :] - strengths[:, :, None]))  # (R, n, n) i beats j
        gradient = won - (matches * p).sum(axis=2)  # (R, n)
        weight = matches * p * (1 - p)  # (R, n, n)
        curvature = np.einsum("rij->ri", weight)[:, :, None] * np.eye(n) - weight  # -Hessian
        step = np.linalg.solve(curvature[:, 1:, 1:], gradient[:, 1:, None])[..., 0]  # (R, n-1)
        largest = np.abs(step).max(axis=1, keepdims=True)
        step = step * np.minimum(1.0, 2.0 / np.maximum(largest, 1e-300))
        strengths[:, 1:] += step
        if largest.max() < tol:
            break
    else:
        raise RuntimeError("a Bradley-Terry fit did not converge")
    return strengths - strengths.mean(axis=1, keepdims=True)


def balanced_counts(rng: np.random.Generator, n_items: int, n_pages: int) -> list[int]:
    """How many of ``n_pages`` each of ``n_items`` gets: as equal as they can be (they differ by
    at most one), which items get the extra page drawn from ``rng``, so that over participants
    every item comes up alike. The draw of pairs and the draw of appropriateness pages share it."""
    rounds, extra = divmod(n_pages, n_items)
    extras = set(rng.choice(n_items, size=extra, replace=False).tolist())
    return [rounds + (k in extras) for k in range(n_items)]


def pair_schedule(
    conditions: Sequence[Hashable], n_pages: int, seed: int
) -> list[tuple[Hashable, Hashable]]:
    """``n_pages`` (left, right) pairs for one participant: every unordered pair of
    ``conditions`` as often as ``n_pages`` allows (counts differ by at most one), each pair's
    sides alternating between its showings (which side comes first is drawn), in a random
    order. Which pairs get the extra showing when ``n_pages`` is not a multiple of the number
    of pairs is drawn too, so that over participants every pair is shown equally often."""
    pairs = list(combinations(conditions, 2))
    if not pairs:
        raise ValueError("a pairwise design needs at least two conditions")
    if n_pages < 1:
        raise ValueError(f"n_pages must be at least 1, got {n_pages}")
    rng = np.random.default_rng(seed)
    counts = balanced_counts(rng, len(pairs), n_pages)
    pages = []
    for k, (a, b) in enumerate(pairs):
        showings = counts[k]
        first_left = bool(rng.integers(0, 2))
        for j in range(showings):
            left_first = first_left if j % 2 == 0 else not first_left
            pages.append((a, b) if left_first else (b, a))
    order = rng.permutation(len(pages))
    return [pages[i] for i in order]
