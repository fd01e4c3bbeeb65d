"""Experiments of the designs beyond MUSHRA with SIMULATED answers of known preferences, for
the results tests: the participants enrol as the survey enrols them (each page's clips drawn),
and each page's answer is stored as the survey stores it (:func:`evaluation.actions.store_answer`:
its Response with its PairAnswer, two clips, its Rating, one clip, ACR, or a Rating per clip with
its rank, ranking: Plackett-Luce orders of the strengths below). The survey's own pages are
tested elsewhere."""

import math

import numpy as np

from evaluation import actions
from evaluation.designs import DESIGNS
from evaluation.models import viewing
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
    if DESIGNS[design].makes_mismatches:
        add_mismatched_twins(experiment, clips)
    return experiment


def answer(experiment, n: int, seed: int = 0, simulated: bool = False, pages=None) -> list:
    """``n`` participants who answer every page (or the first ``pages``, and are then still
    taking the survey) with the known preferences above, drawn with a seeded generator, each
    page stored by the survey's own :func:`actions.store_answer` with a record of every clip
    played once, whole."""
    rng = np.random.default_rng(seed)
    people = []
    for i in range(n):
        ids = {"prolific_pid": f"PID{seed}-{i}", "study_id": "STUDY", "session_id": f"S{i}"}
        # Seeded, so that the pages drawn (and so the fits) are the same in every run.
        person = actions.enrol(
            experiment, ids, "pytest", seed=int(rng.integers(2**62)), simulated=simulated
        )
        for position in range(1, person.page_count + 1)[:pages]:
            clips = person.clips_at(position)
            page = _played_once(clips, seconds_shown=float(rng.uniform(5, 20)))
            if experiment.design_kind.sides:
                given = _pair_answer(experiment, [clip for _, clip in clips], rng)
            elif len(clips) == 1:
                ((letter, clip),) = clips
                score = int(np.clip(round(MOS[clip.condition.name] + rng.normal(0, 0.8)), 1, 5))
                given = {letter: score}
            else:
                given = _ranks(clips, rng)
            actions.store_answer(person, position, clips, page, given)
        person.refresh_from_db()
        people.append(person)
    return people


def _ranks(clips, rng) -> dict[str, int]:
    """``{letter: rank}`` of a ranking page's ``clips``: a Plackett-Luce order of ``STRENGTHS``
    (each strength plus a standard Gumbel draw, best first)."""
    drawn = {letter: STRENGTHS[clip.condition.name] + rng.gumbel() for letter, clip in clips}
    order = sorted(drawn, key=lambda letter: -drawn[letter])
    return {letter: rank for rank, letter in enumerate(order, start=1)}


def _played_once(clips, seconds_shown: float) -> viewing.Page:
    """What the server records of a page whose ``clips`` were each played once, whole."""
    return viewing.Page(
        tuple(
            viewing.Clip(
                letter,
                clip.duration_s,
                starts={1: viewing.Event(seq=2 * k + 1, arrived_s=0.0, client_s=0.0)},
                ends={
                    1: viewing.Event(
                        seq=2 * k + 2,
                        arrived_s=clip.duration_s,
                        client_s=clip.duration_s,
                        covered_s=clip.duration_s,
                    )
                },
            )
            for k, (letter, clip) in enumerate(clips)
        ),
        seconds_shown,
    )


def _pair_answer(experiment, clips, rng) -> int:
    left, right = (clip.condition for clip in clips)
    strength = int(rng.integers(1, 3))
    if rng.random() < 0.15:
        return 0
    if experiment.design_kind.makes_mismatches:
        matched_left = left.matched_id is None
        condition = left if matched_left else right
        prefer_matched = rng.random() < MATCHED[condition.name]
        return strength if prefer_matched == matched_left else -strength
    p_left = 1 / (1 + math.exp(STRENGTHS[right.name] - STRENGTHS[left.name]))
    return strength if rng.random() < p_left else -strength
