"""Speech appropriateness, matched against mismatched, as the GENEA challenges measure it; no
Django. Part of issue 23: the statistics and the draw of the mismatches, as plain functions;
the survey page and the clip tasks that make the mismatched clips are not built yet
(docs/designs.md).

**The question.** For one condition and phrase, two clips over the phrase's own audio: the
condition's motion made for this phrase (*matched*) and its motion made for another phrase
(*mismatched*), cut to this phrase's length (never held). The participant says which fits the
speech on five points, read from the matched clip's side: +2 matched much better ... -2 mismatched much
better, 0 no difference (:func:`score_for`).

**Per condition** (:func:`by_condition`), at the level of participants, since each gives
several answers per condition: the mean appropriateness score (MAS) is the mean of the
participants' own MAS, with a t-based 95 % interval over participants; the share preferring
the matched clip among the answers with a preference, with a cluster-robust interval
(participants the clusters); a sign test over participants of each one's net preference
(answers for the matched clip minus those for the mismatched, participants at 0 dropped), Holm
over the conditions. **Between conditions** (:func:`compare_conditions`): each participant's MAS per
condition, compared pair by pair with a paired t-test over the participants who answered both
(Holm over the pairs), as :mod:`evaluation.analysis.pairs` compares MUSHRA's conditions.

**The draw of mismatches** (:func:`mismatch_sources`): which other phrase's motion (or speech)
each phrase is shown with: the next phrase in the order of lengths that is at least as long (at
most as long, for mismatched speech), so a mismatched motion is only ever cut, never held; the
last phrase of that order takes a source from outside the study's phrases. **The pages**
(:func:`page_schedule` with :func:`motion_conflicts`): a phrase's mismatched motion is its
source phrase's matched motion, so the two never get the same condition for one participant.
"""

import math
from collections.abc import Hashable, Mapping, Sequence
from dataclasses import dataclass
from itertools import combinations

import numpy as np

from evaluation.analysis.clustered import clustered_share_ci, participant_sign_test
from evaluation.analysis.pairs import holm
from evaluation.analysis.pairwise import balanced_counts
from evaluation.analysis.ratings import mean_ci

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


def mismatch_sources(
    frames: Mapping[Hashable, int], seed: int, *, longer: bool = True
) -> dict[Hashable, Hashable | None]:
    """``{phrase: the phrase its mismatched clips take their source from}`` for ``frames``
    (``{phrase: its length in frames}``, at least two phrases); ``None`` for the one phrase
    that needs a source from outside the study's phrases.

    ``longer`` (mismatched motion): each phrase takes the next phrase at least as long as it
    (the phrases sorted by length), so its mismatched motion is cut, never held; the longest
    phrase gets ``None``. ``longer=False`` (mismatched speech): each takes the next phrase at
    most as long, so the other speech ends within the clip, never cut; the shortest gets
    ``None``. Phrases of equal length are ordered by a draw from ``seed``. Every source is used
    once at most, and a source is the phrase nearest in length on its side.
    """
    if len(frames) < 2:
        raise ValueError("mismatches need at least two phrases")
    rng = np.random.default_rng(seed)
    keys = sorted(frames, key=str)
    ties = dict(zip(keys, rng.permutation(len(keys)).tolist(), strict=True))
    ordered = sorted(keys, key=lambda k: (frames[k], ties[k]), reverse=not longer)
    return {p: (ordered[i + 1] if i + 1 < len(ordered) else None) for i, p in enumerate(ordered)}


def motion_conflicts(
    phrases: Sequence[Hashable], sources: Mapping[Hashable, Hashable | None]
) -> list[tuple[int, int]]:
    """The pairs of pages ``(i, j)``, ``i < j``, of ``phrases`` (a participant's, one page each)
    that must not show the same condition, because they would show one motion twice.

    A page of phrase P in condition c shows c's motion made for P (matched) and c's motion made
    for P's mismatch source ``sources[P]`` (mismatched; ``None``: from outside the phrases,
    never shown elsewhere). Two pages in one condition share a motion when those sets meet."""
    shown = [{p, ("outside", p) if sources.get(p) is None else sources[p]} for p in phrases]
    return [(i, j) for i, j in combinations(range(len(phrases)), 2) if shown[i] & shown[j]]


REPAIR_STEPS = 200  # swaps tried per start of the conflict repair in page_schedule
REPAIR_STARTS = 50  # starts before page_schedule gives up


def page_schedule(
    conditions: Sequence[Hashable],
    n_pages: int,
    seed: int,
    conflicts: Sequence[tuple[int, int]] = (),
) -> list[tuple[Hashable, str]]:
    """``n_pages`` ``(condition, matched side)`` pages for one participant, page ``i`` for the
    participant's ``i``-th phrase: the conditions in turn (each shown as often as ``n_pages``
    allows, counts differing by at most one; which get the extra page is drawn), the matched clip
    on the left and on the right as equally often as possible within each condition and overall
    (which side first is drawn), the conditions placed on the pages at random.

    No two pages of a pair in ``conflicts`` (:func:`motion_conflicts`) get the same condition,
    so nobody sees one motion twice: the random placement is repaired by swapping two pages'
    conditions (counts stay balanced) until no conflict is left. With two conditions or more
    that is always possible for the conflicts of :func:`mismatch_sources` (they form paths);
    ValueError when it is not (one condition and two conflicting pages).
    """
    if not conditions:
        raise ValueError("speech appropriateness needs at least one condition")
    if n_pages < 1:
        raise ValueError(f"n_pages must be at least 1, got {n_pages}")
    rng = np.random.default_rng(seed)
    counts = balanced_counts(rng, len(conditions), n_pages)
    labels = [k for k, count in enumerate(counts) for _ in range(count)]
    placed = _without_conflicts(rng, labels, conflicts)
    sides = [""] * n_pages
    left_next = bool(rng.integers(0, 2))  # alternates across conditions too
    for k in range(len(conditions)):
        for i in rng.permutation([i for i in range(n_pages) if placed[i] == k]).tolist():
            sides[i] = "left" if left_next else "right"
            left_next = not left_next
    return [(conditions[placed[i]], sides[i]) for i in range(n_pages)]


def _without_conflicts(rng, labels: list[int], conflicts) -> list[int]:
    """``labels`` in a random order with no conflicting pair equal (min-conflicts swaps)."""
    neighbours: dict[int, list[int]] = {}
    for i, j in conflicts:
        neighbours.setdefault(i, []).append(j)
        neighbours.setdefault(j, []).append(i)

    def clashes(placed, i, label):
        return sum(placed[j] == label for j in neighbours.get(i, ()) if j != i)

    for _ in range(REPAIR_STARTS):
        placed = [labels[i] for i in rng.permutation(len(labels))]
        for _ in range(REPAIR_STEPS):
            bad = [i for i in neighbours if clashes(placed, i, placed[i])]
            if not bad:
                return placed
            i = int(rng.choice(bad))
            gains = {}
            for j in range(len(placed)):
                if placed[j] == placed[i]:
                    continue
                before = clashes(placed, i, placed[i]) + clashes(placed, j, placed[j])
                placed[i], placed[j] = placed[j], placed[i]
                gains[j] = before - clashes(placed, i, placed[i]) - clashes(placed, j, placed[j])
                placed[i], placed[j] = placed[j], placed[i]
            best = max(gains.values(), default=0)
            if best <= 0 and rng.random() < 0.7:
                continue  # stuck here: try another clashing page (or a random swap below)
            choices = [j for j, g in gains.items() if g == best] if best > 0 else list(gains)
            if choices:
                j = int(rng.choice(choices))
                placed[i], placed[j] = placed[j], placed[i]
        if not [i for i in neighbours if clashes(placed, i, placed[i])]:
            return placed
    raise ValueError(
        f"cannot place {len(set(labels))} condition(s) on {len(labels)} pages without showing "
        "a motion twice (a phrase's mismatched motion is its source phrase's matched one); "
        "speech appropriateness with mismatched motion needs at least two compared conditions"
    )
