"""Speech appropriateness, matched against mismatched, as the GENEA challenges measure it; no
Django. Part of issue 23: the statistics and the draw of the mismatches, as plain functions;
the survey page and the clip tasks that make the mismatched clips are not built yet
(docs/designs.md).

**The question.** For one condition and phrase, two clips over the phrase's own audio: the
condition's motion made for this phrase (*matched*) and its motion made for another phrase
(*mismatched*), cut or held to this phrase's length. The participant says which fits the speech
on five points, read from the matched clip's side: +2 matched much better ... -2 mismatched much
better, 0 no difference (:func:`score_for`).

**Per condition** (:func:`by_condition`), at the level of participants, since each gives
several answers per condition: the mean appropriateness score (MAS) is the mean of the
participants' own MAS, with a t-based 95 % interval over participants; the share preferring
the matched clip among the answers with a preference, with a cluster-robust interval
(participants the clusters); a sign test over participants of each one's net preference
(answers for the matched clip minus those for the mismatched, participants at 0 dropped), Holm
over the conditions. **Between conditions** (:func:`compare_conditions`): each participant's MAS per
condition, compared pair by pair with a paired t-test over the participants who answered both
(Holm over the pairs), as :mod:`evaluation.analysis.statistics` compares MUSHRA's conditions.

**The draw of mismatches** (:func:`mismatch_partners`): which other phrase's motion each phrase
is shown with. Phrases are sorted by length and cut into runs of two or three neighbours (the
sizes drawn); within a run each phrase takes the next one's motion, the last the first's. So no
phrase is mismatched with itself, every phrase's motion is used once, and the two lengths are
neighbours in the sorted order.
"""

import math
from collections.abc import Hashable, Mapping, Sequence
from dataclasses import dataclass
from itertools import combinations

import numpy as np

from evaluation.analysis.pairwise import balanced_counts
from evaluation.analysis.statistics import (
    clustered_share_ci,
    holm,
    mean_ci,
    participant_sign_test,
)

SCORES = {
    2: "matched much better",
    1: "matched better",
    0: "no difference",
    -1: "mismatched better",
    -2: "mismatched much better",
}
CONFIDENCE = 0.95


def score_for(matched_side: str, answer: int) -> int:
    """The appropriateness score of an answer (+2 .. -2 for left .. right) when the matched clip
    was on ``matched_side`` (``"left"`` or ``"right"``)."""
    if answer not in SCORES:
        raise ValueError(f"an answer is one of {sorted(SCORES)}, got {answer!r}")
    if matched_side == "left":
        return answer
    if matched_side == "right":
        return -answer
    raise ValueError(f"matched_side is 'left' or 'right', got {matched_side!r}")


@dataclass(frozen=True)
class ConditionAppropriateness:
    condition: Hashable
    n: int  # answers
    n_participants: int  # participants with an answer
    mas: float  # mean over participants of their own mean appropriateness score, -2 .. 2
    mas_low: float  # t-based interval over participants
    mas_high: float
    prefer_matched: int  # answers
    prefer_mismatched: int
    ties: int
    share_matched: float  # prefer_matched / (prefer_matched + prefer_mismatched), answers pooled
    share_low: float  # cluster-robust interval, participants the clusters
    share_high: float
    participants_matched: int  # participants with more answers for the matched clip than against
    participants_mismatched: int  # fewer
    participants_even: int  # as many: dropped from the sign test
    binomial_p: float  # sign test over participants: two-sided exact binomial against 1/2
    binomial_p_holm: float


def by_condition(
    answers: Sequence[Mapping], conditions: Sequence[Hashable], confidence: float = CONFIDENCE
) -> list[ConditionAppropriateness]:
    """Per condition (in the order of ``conditions``), from rows with ``participant``,
    ``condition`` and ``score`` (+2 .. -2, as :func:`score_for` reads an answer); see the
    module docstring for what each figure is computed over."""
    rows = []
    for condition in conditions:
        people: dict[Hashable, list[int]] = {}
        for r in answers:
            if r["condition"] == condition:
                people.setdefault(r["participant"], []).append(r["score"])
        scores = np.array([s for own in people.values() for s in own], float)
        own_mas = np.array([np.mean(own) for own in people.values()])
        mas = float(own_mas.mean()) if len(own_mas) else math.nan
        low, high = mean_ci(own_mas, confidence)
        matched, mismatched = int((scores > 0).sum()), int((scores < 0).sum())
        decided = matched + mismatched
        wins = np.array([sum(s > 0 for s in own) for own in people.values()], int)
        losses = np.array([sum(s < 0 for s in own) for own in people.values()], int)
        share = matched / decided if decided else math.nan
        share_low, share_high = clustered_share_ci(wins, wins + losses, confidence)
        sign = participant_sign_test(wins - losses)
        rows.append(
            [condition, len(scores), len(people), mas, low, high, matched, mismatched,
             len(scores) - decided, share, share_low, share_high, sign.positive, sign.negative,
             sign.even, sign.p]
        )  # fmt: skip
    adjusted = holm([row[-1] for row in rows])
    return [
        ConditionAppropriateness(*row, binomial_p_holm=h)
        for row, h in zip(rows, adjusted, strict=True)
    ]


@dataclass(frozen=True)
class ConditionPair:
    a: Hashable
    b: Hashable
    n_paired: int  # participants with answers for both
    mean_difference: float  # of their per-participant MAS, a - b
    paired_t: float
    paired_p: float
    paired_p_holm: float


def compare_conditions(
    answers: Sequence[Mapping], conditions: Sequence[Hashable]
) -> list[ConditionPair]:
    """Every pair of conditions compared on the participants' own MAS (rows with
    ``participant``, ``condition``, ``score``): a paired t-test over those who answered for
    both, Holm over the pairs; NaN where fewer than two did or their differences do not vary."""
    from scipy import stats

    sums: dict = {}
    for row in answers:
        total, count = sums.setdefault(row["condition"], {}).get(row["participant"], (0.0, 0))
        sums[row["condition"]][row["participant"]] = (total + row["score"], count + 1)
    means = {c: {p: t / n for p, (t, n) in sums.get(c, {}).items()} for c in conditions}
    rows = []
    for a, b in combinations(conditions, 2):
        both = [p for p in means[a] if p in means[b]]
        x = np.array([means[a][p] for p in both])
        y = np.array([means[b][p] for p in both])
        difference = float((x - y).mean()) if both else math.nan
        if len(both) > 1 and np.std(x - y) > 0:
            test = stats.ttest_rel(x, y)
            t, p = float(test.statistic), float(test.pvalue)
        else:
            t = p = math.nan
        rows.append([a, b, len(both), difference, t, p])
    adjusted = holm([row[-1] for row in rows])
    return [ConditionPair(*row, paired_p_holm=h) for row, h in zip(rows, adjusted, strict=True)]


def mismatch_partners(durations: Mapping[Hashable, float], seed: int) -> dict[Hashable, Hashable]:
    """``{phrase: the phrase whose motion it is mismatched with}`` (see the module docstring)
    for ``durations`` (``{phrase: seconds}``, at least two phrases)."""
    if len(durations) < 2:
        raise ValueError("mismatches need at least two phrases")
    rng = np.random.default_rng(seed)
    ordered = sorted(durations, key=lambda k: (durations[k], str(k)))
    runs, start = [], 0
    while start < len(ordered):
        left = len(ordered) - start
        size = left if left <= 3 else int(rng.choice([2, 3])) if left != 4 else 2
        runs.append(ordered[start : start + size])
        start += size
    partners = {}
    for run in runs:
        if rng.random() < 0.5:
            run = run[::-1]  # which way round the run turns is drawn too
        for i, phrase in enumerate(run):
            partners[phrase] = run[(i + 1) % len(run)]
    return partners


def page_schedule(
    conditions: Sequence[Hashable], n_pages: int, seed: int
) -> list[tuple[Hashable, str]]:
    """``n_pages`` ``(condition, matched side)`` pages for one participant: the conditions in
    turn (each shown as often as ``n_pages`` allows, counts differing by at most one; which get
    the extra page is drawn), the matched clip on the left and on the right as equally often as
    possible within each condition and overall (which side first is drawn), in a random order."""
    if not conditions:
        raise ValueError("speech appropriateness needs at least one condition")
    if n_pages < 1:
        raise ValueError(f"n_pages must be at least 1, got {n_pages}")
    rng = np.random.default_rng(seed)
    counts = balanced_counts(rng, len(conditions), n_pages)
    pages = []
    left_next = bool(rng.integers(0, 2))  # alternates across conditions too
    for k, condition in enumerate(conditions):
        for _ in range(counts[k]):
            pages.append((condition, "left" if left_next else "right"))
            left_next = not left_next
    order = rng.permutation(len(pages))
    return [pages[i] for i in order]
