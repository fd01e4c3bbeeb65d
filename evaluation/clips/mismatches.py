"""Adding an experiment's mismatched clips (speech appropriateness, docs/designs.md): the draw of
each phrase's mismatch source, a hidden twin of each compared condition, and a clip job per
phrase and twin, which the clip tasks render and publish like any other clip.

- **The draw.** Each phrase takes the motion made for another phrase of about its length
  (:func:`evaluation.analysis.appropriateness.mismatch_partners` over the phrases' durations),
  stored once as ``Phrase.mismatch_source``; a later call keeps it unless asked to redraw.
- **The twins.** Each compared condition (:meth:`Experiment.shown_conditions`) gets a twin
  ``<name>_mismatched``: the same role, ``matched`` the condition, the same motion source (its
  :class:`ConditionMotion` copied).
- **The jobs.** The twin's clip of phrase P is made by :func:`evaluation.clips.worker.run_job`
  from P's mismatch source S: the condition's model over S's words and timings (with the
  random-word seed of S's own clip), or, for the recording, S's recorded motion (a copy of the
  motion file of S's recording job). The motion is made at S's length, then cut or held (the
  last frame repeated) to P's frames, and rendered over P's audio with the render settings of
  P's matched clip: S's matched motion, cut or held. When all P's clips are rendered,
  :func:`evaluation.clips.publishing.publish_phrase` stores the new ones with those P has
  through :func:`evaluation.clips.store.store_phrases`, padded to one byte size per kind.
"""

import tempfile
from dataclasses import dataclass
from pathlib import Path

from django.conf import settings
from django.core.files.storage import default_storage
from django.db import transaction

from evaluation.analysis.appropriateness import mismatch_partners
from evaluation.clips import tasks
from evaluation.clips.intake import copy_motion, local_copy, make_job, motion_sources
from evaluation.models import ClipJob, Condition, ConditionMotion, Experiment, Phrase
from stimuli import pipeline

SUFFIX = "_mismatched"  # a twin's name: the condition's name and this
DEFAULT_SEED = 2017  # the draw's seed unless one is given


class MismatchError(ValueError):
    """The experiment cannot have mismatched clips (yet); the message says why."""


@dataclass(frozen=True)
class Added:
    """What :func:`add_mismatches` did."""

    drawn: bool  # the mismatch sources were drawn now (else the stored draw was kept)
    seed: int  # the draw's seed, when drawn now
    twins: list[Condition]  # the twins created now
    jobs: list[ClipJob]  # the clip jobs queued

    def summary(self) -> str:
        """What was done, in two or three sentences (the command and the admin say it)."""
        lines = [
            f"Drew each phrase's mismatch source (seed {self.seed})."
            if self.drawn
            else "Kept each phrase's mismatch source as drawn."
        ]
        if self.twins:
            lines.append(f"Added the conditions {', '.join(t.name for t in self.twins)}.")
        if self.jobs:
            lines.append(
                f"Queued {len(self.jobs)} mismatched clip(s); a task worker (manage.py "
                "db_worker) renders them."
            )
        else:
            lines.append("Every mismatched clip is made or on its way; nothing queued.")
        return " ".join(lines)


def add_mismatches(
    experiment: Experiment, *, seed: int = DEFAULT_SEED, redraw: bool = False
) -> Added:
    """Draw ``experiment``'s mismatch sources (unless drawn; anew with ``redraw``), create the
    missing twins and queue a clip job for every (phrase, twin) that has none, has failed, or
    (after a draw) was made for the old draw. The tasks are sent when the transaction commits.

    Raises MismatchError (nothing changed) for an experiment of another design, with responses,
    with fewer than two phrases, with a compared condition that has no motion source, or with a
    source phrase that cannot make a twin's motion (no word timings for a model, no recorded
    motion file for the recording).
    """
    saved = []  # motion files copied, removed again if anything fails
    try:
        with transaction.atomic():
            experiment = Experiment.objects.select_for_update().get(pk=experiment.pk)
            conditions = _compared(experiment)
            phrases = list(experiment.phrases.order_by("key"))
            drawn = _draw(phrases, seed, redraw)
            _check_sources(phrases, conditions)
            twins, made = {}, []
            for condition, motion in conditions:
                twins[condition.pk], created = _twin(experiment, condition, motion)
                made += [twins[condition.pk]] if created else []
            jobs = []
            for phrase in phrases:
                for condition, motion in conditions:
                    twin = twins[condition.pk]
                    job = ClipJob.objects.filter(phrase=phrase, condition=twin).first()
                    if job is None or drawn or job.status == ClipJob.Status.FAILED:
                        job = _make_job(phrase, condition, twin, motion, saved)
                        jobs.append(tasks.enqueue(job))
    except BaseException:
        for name in saved:
            default_storage.delete(name)
        raise
    return Added(drawn, seed, made, jobs)


def _compared(experiment: Experiment) -> list[tuple[Condition, ConditionMotion]]:
    """The compared conditions with their motion sources; MismatchError for what forbids it."""
    if experiment.design != Experiment.Design.APPROPRIATENESS:
        raise MismatchError(
            f"experiment {experiment.slug!r} has the design {experiment.design!r}; mismatched "
            "clips are for speech appropriateness (set its design to 'appropriateness' first)"
        )
    if experiment.has_responses():
        raise MismatchError(
            f"experiment {experiment.slug!r} has responses; its clips cannot change "
            "(make a new experiment instead)"
        )
    if experiment.phrases.count() < 2:
        raise MismatchError(
            f"experiment {experiment.slug!r} has {experiment.phrases.count()} phrase(s); "
            "a mismatched clip takes its motion from another phrase, so it needs at least two"
        )
    if silent := list(experiment.phrases.filter(audio="").values_list("key", flat=True)):
        raise MismatchError(
            f"phrase(s) {', '.join(silent)} have no audio, so their clips have no length"
        )
    sources = motion_sources(experiment)
    conditions = list(experiment.shown_conditions())
    if missing := [c.name for c in conditions if c.pk not in sources]:
        raise MismatchError(
            f"condition(s) {', '.join(missing)} of {experiment.slug!r} have no motion source "
            "(a model, or the recording); choose one under \"What makes each condition's "
            'motion" on the clip tasks page first'
        )
    if not conditions:
        raise MismatchError(f"experiment {experiment.slug!r} has no conditions")
    return [(c, sources[c.pk]) for c in conditions]


def _draw(phrases: list[Phrase], seed: int, redraw: bool) -> bool:
    """Store each phrase's mismatch source, drawn from the phrases' lengths; True if drawn now.
    A complete stored draw is kept unless ``redraw``; a partial one is refused."""
    ids = {p.pk for p in phrases}
    kept = [p for p in phrases if p.mismatch_source_id in ids - {p.pk}]
    if kept and not redraw:
        if len(kept) == len(phrases):
            return False
        undrawn = [p.key for p in phrases if p not in kept]
        raise MismatchError(
            f"phrase(s) {', '.join(undrawn)} have no mismatch drawn (added after the draw); "
            "redraw every phrase's (--redraw: their mismatched clips are made again)"
        )
    with tempfile.TemporaryDirectory(prefix="mismatch-") as folder:
        durations = {p.pk: _seconds(p, Path(folder)) for p in phrases}
    partners = mismatch_partners(durations, seed)
    for phrase in phrases:
        phrase.mismatch_source_id = partners[phrase.pk]
        phrase.save(update_fields=["mismatch_source"])
    return True


def _seconds(phrase: Phrase, folder: Path) -> float:
    """The phrase's length in seconds: its audio's, the length of each of its clips."""
    return pipeline.wav_seconds(local_copy(phrase.audio.name, folder / str(phrase.pk)))


def _check_sources(phrases: list[Phrase], conditions: list) -> None:
    """MismatchError listing every source phrase that cannot make a twin's motion."""
    by_pk = {p.pk: p for p in phrases}
    problems = []
    for phrase in phrases:
        source = by_pk[phrase.mismatch_source_id]
        for condition, motion in conditions:
            if not motion.is_recording and not source.timings:
                problems.append(
                    f"phrase {source.key} has no word timings for {condition.name}'s model "
                    f"(phrase {phrase.key}'s mismatched clip)"
                )
            elif motion.is_recording and _recording_job(source, condition) is None:
                problems.append(
                    f"phrase {source.key} has no recorded motion for {condition.name} (a "
                    f"motion-file clip job) to make phrase {phrase.key}'s mismatched clip"
                )
    if problems:
        raise MismatchError("; ".join(problems))


def _recording_job(phrase: Phrase, condition: Condition) -> ClipJob | None:
    job = ClipJob.objects.filter(phrase=phrase, condition=condition, source="motion").first()
    return job if job is not None and job.motion else None


def _twin(experiment: Experiment, condition: Condition, motion: ConditionMotion):
    """``(condition's twin, whether created now)``; its motion source made the condition's."""
    twin = Condition.objects.filter(matched=condition).first()
    created = twin is None
    if created:
        name = f"{condition.name}{SUFFIX}"
        if experiment.conditions.filter(name=name).exists():
            raise MismatchError(
                f"a condition named {name!r} exists and is not {condition.name}'s mismatched "
                "twin; rename it"
            )
        if len(name) > Condition._meta.get_field("name").max_length:
            raise MismatchError(f"condition {condition.name!r}: its twin's name is too long")
        twin = Condition.objects.create(
            experiment=experiment, name=name, role=condition.role, matched=condition
        )
    ConditionMotion.objects.update_or_create(
        condition=twin,
        defaults={"model_name": motion.model_name, "checkpoint": motion.checkpoint},
    )
    return twin, created


def _make_job(phrase, condition, twin, motion: ConditionMotion, saved: list) -> ClipJob:
    """The twin's job for ``phrase``, from its mismatch source's words or recorded motion."""
    source = phrase.mismatch_source
    matched = ClipJob.objects.filter(phrase=phrase, condition=condition).first()
    of_source = ClipJob.objects.filter(phrase=source, condition=condition).first()
    render = matched.render if matched else getattr(settings, "STIMULUS_RENDER", {})
    seed = of_source.random_words_seed if of_source else None
    fields = {"random_words_seed": source.pk if seed is None else seed}
    if not motion.is_recording:
        return make_job(phrase, twin, ClipJob.Source.TEXT, render, **fields)
    copy = copy_motion(_recording_job(source, condition).motion.name)
    saved.append(copy)
    return make_job(phrase, twin, ClipJob.Source.MOTION, render, motion=copy, **fields)
