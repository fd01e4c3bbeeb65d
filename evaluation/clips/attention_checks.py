"""Adding attention checks to an experiment: clips rendered by renderer.attention, or files given;
and whether a check is as long as the clips of the pages it stands on.

Stored through :func:`evaluation.clips.store.store_attention_check`: each phrase's page gets a copy
padded to the byte size of that phrase's clips, under its own opaque name, like any stimulus. A
rendered check is rendered at each phrase's length (:func:`add_rendered_check`), so that on no
page is the check the one clip of another length.
"""

import statistics
from collections.abc import Callable
from pathlib import Path

from evaluation.clips import rules, store
from evaluation.models import AttentionCheck, Experiment, Stimulus

# Shorter than this, a check's words ("Set this slider to 20") are hard to read in one play.
MIN_READABLE_S = 1.0


def add_check(
    experiment: Experiment, instructed_score: int, files: dict[str, Path]
) -> AttentionCheck:
    """A new check of ``experiment`` asking for ``instructed_score``, whose clip is ``files``
    (``mp4`` required, ``webm`` and ``poster`` optional). Participants enrolled from now on meet
    it; those enrolled before keep the pages they were drawn.

    Raises ValueError for a score outside 0..100, a missing mp4 or a file ffmpeg cannot read or
    that cannot be padded; then nothing is stored.
    """
    _check_score(experiment, instructed_score)
    if "mp4" not in files:
        raise ValueError("an attention check needs an mp4 file")
    return store.store_attention_check(experiment, instructed_score, files)


def phrase_lengths_s(experiment: Experiment) -> dict[int, float]:
    """``{phrase pk: seconds}``: the median length of each phrase's clips (every condition's,
    which differ by at most one frame), for the phrases that have clips."""
    durations: dict[int, list[float]] = {}
    for phrase_id, duration_s in Stimulus.objects.filter(phrase__experiment=experiment).values_list(
        "phrase_id", "duration_s"
    ):
        durations.setdefault(phrase_id, []).append(duration_s)
    return {pk: statistics.median(found) for pk, found in durations.items()}


def add_rendered_check(
    experiment: Experiment,
    instructed_score: int,
    render: Callable[[float], dict[str, Path]],
    fps: float = 25.0,
) -> AttentionCheck:
    """A new check asking for ``instructed_score`` whose clip ``render(duration_s)`` makes (the
    files of one clip of that length): once per phrase length, at whole frames of ``fps``, so that
    each phrase's page shows the check as long as its clips; the check's own copy, which phrases
    added later get, at the median of the phrases' lengths.

    Raises ValueError as :func:`add_check`, and when the experiment has no clips yet (there is no
    length to follow).
    """
    _check_score(experiment, instructed_score)
    lengths = phrase_lengths_s(experiment)
    if not lengths:
        raise ValueError(
            f"experiment {experiment.slug!r} has no clips yet: a rendered check takes the length "
            "of the clips it stands among, so add them first (or give the check's files)"
        )
    rendered: dict[int, dict[str, Path]] = {}  # {frames: files}: one rendering per length

    def files_for(duration_s: float) -> dict[str, Path]:
        frames = max(1, round(duration_s * fps))
        if frames not in rendered:
            rendered[frames] = render(frames / fps)
        return rendered[frames]

    own = files_for(statistics.median(lengths.values()))
    per_phrase = {pk: files_for(length) for pk, length in lengths.items()}
    return store.store_attention_check(experiment, instructed_score, own, per_phrase)


def length_warnings(experiment: Experiment) -> list[str]:
    """One sentence per attention check whose clip, on some phrase's page, is longer or shorter
    than that phrase's clips by more than :data:`rules.FRAME_TOLERANCE` frames (of those clips'
    frame rate): there a script finds the check by its length alone. [] when every check fits."""
    clips: dict[int, list[tuple[float, float]]] = {}  # {phrase: [(duration_s, frame_s)]}
    for phrase_id, duration_s, frames in Stimulus.objects.filter(
        phrase__experiment=experiment
    ).values_list("phrase_id", "duration_s", "frame_count"):
        clips.setdefault(phrase_id, []).append((duration_s, duration_s / max(frames, 1)))
    keys = dict(experiment.phrases.values_list("pk", "key"))
    warnings = []
    for check in experiment.attention_checks.prefetch_related("clips"):
        # A phrase without its own copy is shown the check's files (as the survey does).
        shown = {pk: check.duration_s for pk in clips} | {
            clip.phrase_id: clip.duration_s for clip in check.clips.all()
        }
        far = []
        for phrase_id, duration_s in sorted(shown.items(), key=lambda item: keys[item[0]]):
            page = clips.get(phrase_id, [])
            if any(
                abs(duration_s - d) > rules.FRAME_TOLERANCE * frame_s + 1e-6 for d, frame_s in page
            ):
                low, high = min(d for d, _ in page), max(d for d, _ in page)
                far.append(f"{keys[phrase_id]} ({duration_s:.2f} s against {_span(low, high)})")
        if far:
            warnings.append(
                f"The attention check asking for {check.instructed_score} is not as long as the "
                f"clips of {len(far)} phrase(s), where a participant's browser can pick it out "
                f"by its length: {'; '.join(far)}. Add checks once every phrase's clips are in: "
                "manage.py add_attention_checks --render renders each phrase's at its length."
            )
    return warnings


def _span(low: float, high: float) -> str:
    return f"{low:.2f} s" if abs(high - low) < 0.005 else f"{low:.2f}-{high:.2f} s"


def _check_score(experiment: Experiment, instructed_score: int) -> None:
    if problem := experiment.design_kind.score_problem(instructed_score):
        raise ValueError(problem)
