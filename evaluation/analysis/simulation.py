"""Simulated raters with known condition effects, for the demo's report and the tests; no Django.

SIMULATED DATA: nothing here comes from a person. A simulated participant's score for a clip is
``mean[condition] + participant offset + noise``, rounded and clipped to 0-100, where the offset
(one per participant, SD ``participant_sd``) makes participants differ in how generous they are
and the noise (SD ``noise_sd``) is drawn per rating. ``low_reference`` of them also score the
reference condition ``low_reference_drop`` points lower, as the two raters the study removed
"due to giving very low scores to the ground truth head motion" (section 5.2), so that the
screening rules have someone to find.

The pair designs have their own: :func:`simulate_pair_answers` answers pairwise pages whose
preferences follow known Bradley-Terry strengths, and :func:`simulate_appropriateness_answers`
answers speech-appropriateness pages with a known chance, per condition, of preferring the
matched clip. Their rows have the keys of :meth:`evaluation.models.Experiment.pair_rows` that the
reports read, and ``simulated`` set: they are SIMULATED answers, never people's.
:func:`simulate_rankings` ranks ranking pages by a Plackett-Luce model of known strengths, each
simulated participant's strengths those plus a noise of their own (rows of ``participant``,
``phrase``, ``condition``, ``rank``, ``position``, as :mod:`evaluation.analysis.ranking` reads
them): SIMULATED rankings too.
"""

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from evaluation.analysis import appropriateness, pairwise, ranking

# In the order of the study's Table 5.2: ground truth > rnn > random-word rnn > encoder-decoder.
DEFAULT_MEANS = {"ground_truth": 69.0, "rnn": 55.0, "random_rnn": 47.0, "encoder_decoder": 38.0}
# For a condition named otherwise, by its role.
ROLE_MEANS = {"reference": 69.0, "system": 50.0, "anchor": 20.0}
# Speech appropriateness: how often a condition's matched clip is preferred to its mismatched
# one. The random-word control's motion follows no words, so it is no better matched (0.5).
DEFAULT_MATCHED = {"ground_truth": 0.8, "rnn": 0.7, "random_rnn": 0.5, "encoder_decoder": 0.6}
ROLE_MATCHED = {"reference": 0.8, "system": 0.6, "anchor": 0.5}
# Pairwise: Bradley-Terry strengths (log odds) from the condition means, this many score points
# a unit: ground truth over the encoder-decoder by 31 points is odds of e^2.1, about 8 to 1.
POINTS_PER_STRENGTH = 15.0


@dataclass(frozen=True)
class SimulatedPage:
    scores: dict[str, int]  # condition name -> 0-100
    extra_s: float  # seconds on the page beyond playing every clip once


def condition_means(
    conditions: Sequence[tuple[str, str]], overrides: Mapping[str, float] | None = None
) -> dict[str, float]:
    """``{name: mean}`` for ``(name, role)`` pairs: ``overrides``, else :data:`DEFAULT_MEANS`,
    else the role's :data:`ROLE_MEANS`. Raises ValueError for an override naming no condition."""
    overrides = dict(overrides or {})
    unknown = set(overrides) - {name for name, _ in conditions}
    if unknown:
        raise ValueError(f"no condition named {', '.join(sorted(unknown))}")
    return {
        name: float(overrides.get(name, DEFAULT_MEANS.get(name, ROLE_MEANS[role])))
        for name, role in conditions
    }


def strengths_from_means(means: Mapping[str, float]) -> dict[str, float]:
    """SIMULATED Bradley-Terry strengths, centred on 0, from ``means`` (``{name: 0-100}``):
    one unit per :data:`POINTS_PER_STRENGTH` points."""
    centre = float(np.mean(list(means.values())))
    return {name: (mean - centre) / POINTS_PER_STRENGTH for name, mean in means.items()}


def matched_preferences(conditions: Sequence[tuple[str, str]]) -> dict[str, float]:
    """``{name: how often its matched clip is preferred}`` for ``(name, role)`` pairs:
    :data:`DEFAULT_MATCHED`, else the role's :data:`ROLE_MATCHED`."""
    return {name: DEFAULT_MATCHED.get(name, ROLE_MATCHED[role]) for name, role in conditions}


def category_for(score: float) -> int:
    """A 0-100 score read as one of the five ACR categories (1 Bad .. 5 Excellent), a band of
    25 points around each: 0 is Bad, 50 Fair, 100 Excellent."""
    return int(np.clip(1 + round(score / 25), 1, 5))


def simulate_pages(
    rng: np.random.Generator,
    means: Mapping[str, float],
    reference: str | None,
    page_count: int,
    low_reference: bool = False,
    participant_sd: float = 6.0,
    noise_sd: float = 12.0,
    low_reference_drop: float = 45.0,
) -> list[SimulatedPage]:
    """One participant's ``page_count`` pages of scores (see the module docstring)."""
    offset = rng.normal(0.0, participant_sd)
    pages = []
    for _ in range(page_count):
        scores = {}
        for name, mean in means.items():
            drop = low_reference_drop if low_reference and name == reference else 0.0
            value = mean + offset - drop + rng.normal(0.0, noise_sd)
            scores[name] = int(np.clip(round(value), 0, 100))
        pages.append(SimulatedPage(scores, float(rng.uniform(3.0, 20.0))))
    return pages


def pair_answer(
    rng: np.random.Generator,
    strengths: Mapping[str, float],
    left: str,
    right: str,
    no_preference: float = 0.15,
) -> int:
    """One SIMULATED answer to a pair page (+2 .. -2, positive for ``left``): 0 ("no preference")
    with probability ``no_preference``, else the left clip preferred with the Bradley-Terry
    probability ``1 / (1 + exp(s_right - s_left))``, as +-1 or +-2 with equal chance."""
    if rng.random() < no_preference:
        return 0
    p_left = 1 / (1 + math.exp(strengths[right] - strengths[left]))
    return (1 if rng.random() < p_left else -1) * int(rng.integers(1, 3))


def matched_score(rng: np.random.Generator, preference: float, no_difference: float = 0.2) -> int:
    """One SIMULATED appropriateness score (+2 .. -2, positive for the matched clip): 0 with
    probability ``no_difference``, else the matched clip preferred with probability
    ``preference``, as +-1 or +-2 with equal chance."""
    if rng.random() < no_difference:
        return 0
    sign = 1 if rng.random() < preference else -1
    return sign * int(rng.integers(1, 3))


def simulate_pair_answers(
    strengths: Mapping[str, float],
    n_participants: int,
    n_pages: int,
    seed: int,
    no_preference: float = 0.15,
) -> list[dict]:
    """SIMULATED pairwise answers: each of ``n_participants`` gets ``n_pages`` pages drawn as the
    survey draws them (:func:`evaluation.analysis.pairwise.pair_schedule`); on a page the answer
    is 0 ("no preference") with probability ``no_preference``, else the left clip is preferred
    with the Bradley-Terry probability ``1 / (1 + exp(s_right - s_left))`` of ``strengths``
    (natural log scale), as +-1 or +-2 with equal chance."""
    rng = np.random.default_rng(seed)
    conditions = list(strengths)
    rows = []
    for person in range(n_participants):
        pages = pairwise.pair_schedule(conditions, n_pages, int(rng.integers(2**32)))
        for page, (left, right) in enumerate(pages, start=1):
            answer = pair_answer(rng, strengths, left, right, no_preference)
            rows.append(_pair_row(person, page, left, right, answer))
    return rows


def simulate_appropriateness_answers(
    matched_preference: Mapping[str, float],
    n_participants: int,
    n_pages: int,
    seed: int,
    no_difference: float = 0.2,
) -> list[dict]:
    """SIMULATED speech-appropriateness answers: each of ``n_participants`` gets ``n_pages``
    pages drawn as the survey draws them (:func:`evaluation.analysis.appropriateness.page_schedule`),
    each a condition's matched clip against its mismatched twin (``<name>_mismatched``); the
    answer is 0 with probability ``no_difference``, else the matched clip is preferred with
    probability ``matched_preference[condition]``, as +-1 or +-2 with equal chance. The true
    mean appropriateness score is :func:`expected_mas`."""
    rng = np.random.default_rng(seed)
    conditions = list(matched_preference)
    rows = []
    for person in range(n_participants):
        pages = appropriateness.page_schedule(conditions, n_pages, int(rng.integers(2**32)))
        for page, (condition, side) in enumerate(pages, start=1):
            score = matched_score(rng, matched_preference[condition], no_difference)
            twin = f"{condition}_mismatched"
            left, right = (condition, twin) if side == "left" else (twin, condition)
            answer = score if side == "left" else -score
            row = _pair_row(person, page, left, right, answer)
            rows.append(row | {"condition": condition, "matched_side": side, "score": score})
    return rows


def expected_mas(matched_preference: float, no_difference: float = 0.2) -> float:
    """The mean appropriateness score that :func:`simulate_appropriateness_answers` draws around:
    a preference of 1 or 2 points (1.5 on average) in a share ``1 - no_difference`` of answers,
    for the matched clip with probability ``matched_preference``."""
    return (1 - no_difference) * (2 * matched_preference - 1) * 1.5


def _pair_row(person: int, page: int, left: str, right: str, answer: int) -> dict:
    return {
        "participant": f"simulated-{person:03d}",
        "simulated": True,
        "phrase": f"phrase-{page:02d}",
        "position": page,
        "left": left,
        "right": right,
        "answer": answer,
    }


def simulate_rankings(
    strengths: Mapping[str, float],
    n_participants: int,
    n_phrases: int,
    seed: int,
    participant_sd: float = 0.2,
) -> list[dict]:
    """SIMULATED rankings: each of ``n_participants`` ranks ``n_phrases`` pages drawn as the
    survey draws them (:func:`evaluation.analysis.ranking.page_schedule`), every page's order
    drawn from the Plackett-Luce model of the participant's own strengths, ``strengths``
    (natural log scale) plus a normal noise of SD ``participant_sd`` per participant and
    condition (people differ in taste). A Plackett-Luce order is the conditions sorted by
    strength plus an independent standard Gumbel draw each, best first. One row per clip:
    ``rank`` 1 the best, ``position`` its slot on the page (1-based)."""
    rng = np.random.default_rng(seed)
    conditions = list(strengths)
    phrases = [f"phrase-{q:02d}" for q in range(1, n_phrases + 1)]
    truth = np.array([strengths[c] for c in conditions])
    rows = []
    for person in range(n_participants):
        own = truth + rng.normal(0.0, participant_sd, len(conditions))
        pages = ranking.page_schedule(conditions, phrases, int(rng.integers(2**32)))
        for phrase, slots in pages:
            drawn = own + rng.gumbel(size=len(conditions))
            rank_of = {conditions[i]: r for r, i in enumerate(np.argsort(-drawn), start=1)}
            seconds = float(rng.uniform(3.0, 20.0))
            for position, condition in enumerate(slots, start=1):
                rows.append(
                    {
                        "participant": f"simulated-{person:03d}",
                        "simulated": True,
                        "phrase": phrase,
                        "condition": condition,
                        "rank": rank_of[condition],
                        "position": position,
                        "time_on_page_s": seconds,
                    }
                )
    return rows
