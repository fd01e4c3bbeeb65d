"""Experiments of the designs beyond MUSHRA with answers stored straight in the database: the
participants enrol as the survey enrols them (each page's clips drawn), then each page's
Response with its PairAnswer (two clips), its Rating (one clip, ACR) or a Rating per clip with
its rank (ranking, Plackett-Luce from the strengths below). SIMULATED answers with
known preferences, for the results tests; the survey's own pages are tested elsewhere."""

import math

import numpy as np

from django.utils import timezone

from evaluation import actions
from evaluation.models import PairAnswer, Rating, Response
from tests.evaluation.factories import add_mismatched_twins, build_experiment

# Bradley-Terry strengths of the study's conditions, and each one's chance of the matched clip
# being preferred over its mismatched twin.
STRENGTHS = {"ground_truth": 1.0, "rnn": 0.4, "random_rnn": 0.0, "encoder_decoder": -1.0}
MATCHED = {"ground_truth": 0.85, "rnn": 0.7, "random_rnn": 0.55, "encoder_decoder": 0.5}
MOS = {"ground_truth": 4.2, "rnn": 3.5, "random_rnn": 3.0, "encoder_decoder": 2.3}


def design_experiment(clips, design: str, phrase_count: int = 6, **fields):
    """The study's four conditions over ``phrase_count`` phrases with ``design``; speech
    appropriateness also gets each condition's mismatched twin with a clip per phrase."""
    experiment = build_experiment(clips, phrase_count=phrase_count, design=design, **fields)
    if design == "appropriateness":
        add_mismatched_twins(experiment, clips)
    return experiment


def answer(experiment, n: int, seed: int = 0, simulated: bool = False, pages=None) -> list:
    """``n`` participants who answer every page (or the first ``pages``, and are then still
    taking the survey) with the known preferences above, drawn with a seeded generator."""
    rng = np.random.default_rng(seed)
    people = []
    for i in range(n):
        ids = {"prolific_pid": f"PID{seed}-{i}", "study_id": "STUDY", "session_id": f"S{i}"}
        # Seeded, so that the pages drawn (and so the fits) are the same in every run.
        person = actions.enrol(experiment, ids, "pytest", seed=int(rng.integers(2**62)))
        person.simulated = simulated
        for position in range(1, person.page_count + 1)[:pages]:
            clips = [clip for _, clip in person.clips_at(position)]  # as the page shows them
            response = Response.objects.create(
                participant=person, phrase=clips[0].phrase, position=position,
                time_on_page_s=float(rng.uniform(5, 20)),
            )  # fmt: skip
            if experiment.design == "ranking":
                _rank(response, clips, rng)
                continue
            if len(clips) == 1:
                score = int(np.clip(round(MOS[clips[0].condition.name] + rng.normal(0, 0.8)), 1, 5))
                Rating.objects.create(
                    response=response, stimulus=clips[0], score=score, play_count=1,
                    seconds_played=1.0,
                )  # fmt: skip
                continue
            PairAnswer.objects.create(
                response=response, left=clips[0], right=clips[1],
                answer=_pair_answer(experiment, clips, rng), left_play_count=1,
                left_seconds_played=1.0, right_play_count=2, right_seconds_played=2.0,
            )  # fmt: skip
        person.pages_done = len(range(person.page_count)[:pages])
        person.completed_at = timezone.now() if pages is None else None
        person.save()
        people.append(person)
    return people


def _rank(response, clips, rng) -> None:
    """A Rating per clip whose score is its rank: a Plackett-Luce order of ``STRENGTHS``."""
    drawn = [STRENGTHS[clip.condition.name] + rng.gumbel() for clip in clips]
    order = sorted(range(len(clips)), key=lambda i: -drawn[i])
    for rank, i in enumerate(order, start=1):
        Rating.objects.create(
            response=response, stimulus=clips[i], score=rank, play_count=1, seconds_played=1.0
        )


def _pair_answer(experiment, clips, rng) -> int:
    left, right = (clip.condition for clip in clips)
    strength = int(rng.integers(1, 3))
    if rng.random() < 0.15:
        return 0
    if experiment.design == "appropriateness":
        matched_left = left.matched_id is None
        condition = left if matched_left else right
        prefer_matched = rng.random() < MATCHED[condition.name]
        return strength if prefer_matched == matched_left else -strength
    p_left = 1 / (1 + math.exp(STRENGTHS[right.name] - STRENGTHS[left.name]))
    return strength if rng.random() < p_left else -strength
