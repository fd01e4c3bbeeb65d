"""Simulated raters with known condition effects, for the demo's report; no Django.

SIMULATED DATA: nothing here comes from a person. A simulated participant's score for a clip is
``mean[condition] + participant offset + noise``, rounded and clipped to 0-100, where the offset
(one per participant, SD ``participant_sd``) makes participants differ in how generous they are
and the noise (SD ``noise_sd``) is drawn per rating. ``low_reference`` of them also score the
reference condition ``low_reference_drop`` points lower, as the two raters the study removed
"due to giving very low scores to the ground truth head motion" (section 5.2), so that the
screening rules have someone to find.
"""

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

# In the order of the study's Table 5.2: ground truth > rnn > random-word rnn > encoder-decoder.
DEFAULT_MEANS = {"ground_truth": 69.0, "rnn": 55.0, "random_rnn": 47.0, "encoder_decoder": 38.0}
# For a condition named otherwise, by its role.
ROLE_MEANS = {"reference": 69.0, "system": 50.0, "anchor": 20.0}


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
