"""The survey's data, one package: every model, re-exported from the module that defines it.

- :mod:`.experiments`: an experiment and what it shows (conditions, phrases, stimuli, attention
  checks and their per-page clips);
- :mod:`.participation`: participants, the pages they saw and the evidence of viewing, their
  responses and ratings, the rate limits' counters;
- :mod:`.clip_jobs`: clips made inside the app (condition motion sources, clip jobs, head meshes,
  the task workers' heartbeats).

Anything a participant's browser sees is addressed by a random ``code`` or ``token``, never by a
primary key or a condition name (see docs/architecture.md, Contracts: stimulus files).
"""

from evaluation.models.clip_jobs import ClipJob, ConditionMotion, ExperimentHead, TaskWorker
from evaluation.models.experiments import (
    AttentionCheck,
    AttentionClip,
    Condition,
    Experiment,
    Phrase,
    Stimulus,
)
from evaluation.models.participation import (
    AttentionAnswer,
    ClipEvent,
    PageUnavailable,
    PageView,
    PairAnswer,
    Participant,
    RateCount,
    Rating,
    Response,
    SliderValue,
)

__all__ = [
    "AttentionAnswer",
    "AttentionCheck",
    "AttentionClip",
    "ClipEvent",
    "ClipJob",
    "Condition",
    "ConditionMotion",
    "Experiment",
    "ExperimentHead",
    "PageUnavailable",
    "PageView",
    "PairAnswer",
    "Participant",
    "Phrase",
    "RateCount",
    "Rating",
    "Response",
    "SliderValue",
    "TaskWorker",
    "Stimulus",
]
