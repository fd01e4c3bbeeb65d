"""Adding attention checks to an experiment: clips rendered by renderer.attention, or files given.

Stored through :func:`evaluation.clips.store.store_attention_check`: each phrase's page gets a copy
padded to the byte size of that phrase's clips, under its own opaque name, like any stimulus.
"""

from pathlib import Path

from evaluation.clips import store
from evaluation.models import AttentionCheck, Experiment


def add_check(
    experiment: Experiment, instructed_score: int, files: dict[str, Path]
) -> AttentionCheck:
    """A new check of ``experiment`` asking for ``instructed_score``, whose clip is ``files``
    (``mp4`` required, ``webm`` and ``poster`` optional). Participants enrolled from now on meet
    it; those enrolled before keep the pages they were drawn.

    Raises ValueError for a score outside 0..100, a missing mp4 or a file ffmpeg cannot read or
    that cannot be padded; then nothing is stored.
    """
    from renderer.instructions import score_problem  # no OpenGL: the words only

    if problem := score_problem(instructed_score, experiment.design):
        raise ValueError(problem)
    if "mp4" not in files:
        raise ValueError("an attention check needs an mp4 file")
    return store.store_attention_check(experiment, instructed_score, files)
