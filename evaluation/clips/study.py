"""The study's experiment (``make demo``): made as clip jobs, like any clips made in the app, so
the study's stimuli reach participants by the same path as a researcher's; and the same phrases
and conditions in another design (:func:`copy_experiment`), its clips copied, not rendered again."""

import tempfile
from pathlib import Path

from django.core.files.storage import default_storage
from django.db import transaction

from evaluation import actions
from evaluation.clips import store
from evaluation.clips.intake import JobError, copy_motion, local_copy, make_job, save_file
from evaluation.clips.rules import SUFFIXES
from evaluation.models import ClipJob, Condition, ConditionMotion, Experiment, Phrase, ordering
from stimuli.manifest import PhraseSpec, StimulusSpec


@transaction.atomic
def create_from_definition(definition, *, code: str | None = None) -> list[ClipJob]:
    """The experiment of a :class:`stimuli.study.StudyDefinition` as a draft, with its
    conditions, their models, its phrases and a job per clip (not yet enqueued).

    ``code`` keeps the participant link of an experiment it replaces. Raises JobError when an
    experiment with the slug exists.
    """
    if Experiment.objects.filter(slug=definition.slug).exists():
        raise JobError(f"an experiment with slug {definition.slug!r} exists")
    experiment = actions.create_experiment(
        slug=definition.slug,
        code=code,
        conditions=[(name, role) for name, role, _, _ in definition.conditions],
        title=definition.title,
        instructions=definition.instructions,
        scale=definition.scale,
        slider_start=definition.slider_start,
        phrases_per_participant=len(definition.phrases),
    )
    conditions = []
    for (_, _, model, checkpoint), condition in zip(
        definition.conditions, experiment.conditions.order_by("pk"), strict=True
    ):
        ConditionMotion.objects.create(
            condition=condition, model_name=model or "", checkpoint=checkpoint
        )
        conditions.append((condition, model))
    saved, jobs = [], []
    try:
        for study_phrase in definition.phrases:
            phrase = Phrase.objects.create(
                experiment=experiment,
                key=study_phrase.key,
                text=study_phrase.text,
                timings=study_phrase.timings,
            )
            phrase.audio.name = save_file(study_phrase.audio, f"audio/{ordering.new_token()}.wav")
            saved.append(phrase.audio.name)
            phrase.save(update_fields=["audio"])
            seed = study_phrase.random_words_seed
            for condition, model in conditions:
                if model:
                    job = make_job(phrase, condition, ClipJob.Source.TEXT, definition.render,
                               random_words_seed=seed)  # fmt: skip
                else:
                    motion = save_file(
                        study_phrase.motion, f"jobs/motion/{ordering.new_token()}.npz"
                    )
                    saved.append(motion)
                    job = make_job(phrase, condition, ClipJob.Source.MOTION, definition.render,
                               motion=motion, random_words_seed=seed)  # fmt: skip
                jobs.append(job)
    except BaseException:
        for name in saved:
            default_storage.delete(name)
        raise
    return jobs


def copy_experiment(source: Experiment, *, slug: str, design: str, code: str | None = None):
    """A draft copy of ``source`` as an experiment of ``design`` named ``slug``: its settings,
    compared conditions with their motion sources, phrases, published clips (stored again
    through :func:`evaluation.clips.store.store_phrases`, padded as before) and clip jobs,
    done, each with a copy of its motion file, so that later clips of the copy (mismatched
    ones: :mod:`evaluation.clips.mismatches`) are made as the copied ones were.

    ``code`` keeps the participant link of an experiment it replaces. Raises JobError when an
    experiment with the slug exists; on any error nothing is stored.
    """
    if Experiment.objects.filter(slug=slug).exists():
        raise JobError(f"an experiment with slug {slug!r} exists")
    conditions = list(source.shown_conditions())
    saved = []
    try:
        with tempfile.TemporaryDirectory(prefix="copy-") as folder:
            specs = [
                _phrase_spec(p, conditions, Path(folder, str(p.pk))) for p in source.phrases.all()
            ]
            with transaction.atomic():
                made = store.store_phrases(
                    lambda: _copy_settings(source, conditions, slug, design, code), specs
                )
                saved += made.media_names()
                _copy_jobs(source, made, saved)
    except BaseException:
        for name in saved:
            default_storage.delete(name)
        raise
    return made


def _phrase_spec(phrase: Phrase, conditions: list[Condition], folder: Path) -> PhraseSpec:
    audio = local_copy(phrase.audio.name, folder) if phrase.audio else None
    stimuli = []
    for stimulus in phrase.stimuli.filter(condition__in=conditions).select_related("condition"):
        files = {
            kind: local_copy(getattr(stimulus, kind).name, folder / kind)
            for kind in SUFFIXES
            if getattr(stimulus, kind)
        }
        stimuli.append(
            StimulusSpec(
                stimulus.condition.name, files["mp4"], files.get("webm"), files.get("poster")
            )
        )
    return PhraseSpec(phrase.key, phrase.text, phrase.timings, audio, stimuli)


def _copy_settings(source: Experiment, conditions, slug: str, design: str, code) -> Experiment:
    experiment = actions.create_experiment(
        slug=slug,
        code=code,
        conditions=[(c.name, c.role) for c in conditions],
        **(actions.settings_of(source) | {"design": design, "owner": source.owner}),
    )
    copies = experiment.conditions.order_by("pk")
    for condition, copy in zip(conditions, copies, strict=True):
        motion = ConditionMotion.objects.filter(condition=condition).first()
        if motion is not None:
            ConditionMotion.objects.create(
                condition=copy, model_name=motion.model_name, checkpoint=motion.checkpoint
            )
    return experiment


def _copy_jobs(source: Experiment, copy: Experiment, saved: list) -> None:
    phrases = {p.key: p for p in copy.phrases.all()}
    conditions = {c.name: c for c in copy.conditions.all()}
    jobs = source.clip_jobs.filter(status=ClipJob.Status.DONE, condition__name__in=conditions)
    for job in jobs.select_related("phrase", "condition"):
        motion = copy_motion(job.motion.name) if job.motion else ""
        saved += [motion] if motion else []
        ClipJob.objects.create(
            experiment=copy,
            phrase=phrases[job.phrase.key],
            condition=conditions[job.condition.name],
            source=job.source,
            motion=motion,
            random_words_seed=job.random_words_seed,
            render=job.render,
            status=ClipJob.Status.DONE,
            frames_done=job.frames_done,
            frame_total=job.frame_total,
            started_at=job.started_at,
            finished_at=job.finished_at,
        )
