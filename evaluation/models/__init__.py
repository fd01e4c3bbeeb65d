"""The survey's data, one package: every model, re-exported from the module that defines it.

- :mod:`.experiments`: an experiment and what it shows (conditions, phrases, stimuli, attention
  checks and their per-page clips);
- :mod:`.participants`: who takes part, enrolled with their pages drawn, and each page's clips;
- :mod:`.page_views`: the evidence of viewing (pages shown, plays, slider values);
- :mod:`.answers`: the responses and each design's answers (ratings, pair answers, attention
  check answers);
- :mod:`evaluation.lib.rate_counts`: the rate limits' counters' table (a model of this app,
  beside its counter);
- :mod:`.clip_jobs`: clips made inside the app (condition motion sources, clip jobs, head meshes,
  the task workers' heartbeats).

Anything a participant's browser sees is addressed by a random ``code`` or ``token``, never by a
primary key or a condition name (see docs/architecture.md, Contracts: stimulus files).
"""

# A model of this app kept in lib beside its counter (evaluation.lib.counters): imported here so
# that Django registers it.
from evaluation.lib.rate_counts import RateCount
from evaluation.models.answers import AttentionAnswer, PairAnswer, Rating, Response
from evaluation.models.clip_jobs import ClipJob, ConditionMotion, ExperimentHead, TaskWorker
from evaluation.models.experiments import (
    AttentionCheck,
    AttentionClip,
    Condition,
    Experiment,
    Phrase,
    Stimulus,
)
from evaluation.models.page_views import ClipEvent, PageView, SliderValue
from evaluation.models.participants import PageUnavailable, Participant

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
