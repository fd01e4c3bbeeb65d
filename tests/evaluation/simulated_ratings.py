"""Simulated survey ratings with known condition effects, for the statistics tests.

SIMULATED DATA: drawn with a seeded NumPy generator, never human ratings.
"""

import numpy as np

from evaluation.analysis.ratings import Ratings

# The study's four conditions with Table 5.2's means as the true condition effects.
STUDY_EFFECTS = {"ground_truth": 69.0, "rnn": 60.0, "random_rnn": 55.0, "encoder_decoder": 24.0}
STUDY_ROLES = {
    "ground_truth": "reference",
    "rnn": "system",
    "random_rnn": "system",
    "encoder_decoder": "system",
}


def simulate(
    seed: int,
    participants: int = 12,
    phrases: int = 6,
    effects: dict[str, float] | None = None,
    participant_sd: float = 6.0,
    phrase_sd: float = 3.0,
    noise_sd: float = 12.0,
    phrases_per_participant: int | None = None,
    roles: dict[str, str] | None = None,
) -> Ratings:
    """score = effect[condition] + participant offset + phrase offset + noise, rounded to whole
    points and clipped to 0-100 as the survey's slider stores them.

    ``phrases_per_participant`` below ``phrases`` shows each participant a random subset, which
    makes the design incomplete.
    """
    effects = STUDY_EFFECTS if effects is None else effects
    roles = STUDY_ROLES if roles is None and effects is STUDY_EFFECTS else (roles or {})
    rng = np.random.default_rng(seed)
    offsets_p = rng.normal(0, participant_sd, participants)
    offsets_q = rng.normal(0, phrase_sd, phrases)
    seen_count = phrases if phrases_per_participant is None else phrases_per_participant
    rows = []
    for p in range(participants):
        for q in sorted(rng.choice(phrases, size=seen_count, replace=False)):
            for condition, effect in effects.items():
                score = effect + offsets_p[p] + offsets_q[q] + rng.normal(0, noise_sd)
                rows.append(
                    {
                        "participant": f"P{p:02d}",
                        "phrase": f"utt-{q:04d}",
                        "condition": condition,
                        "score": float(np.clip(np.round(score), 0, 100)),
                    }
                )
    return Ratings.from_records(rows, roles=roles)
