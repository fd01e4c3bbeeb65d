"""The study's experiment (``make demo``): made as clip jobs, like any clips made in the app, so
the study's stimuli reach participants by the same path as a researcher's."""

from django.core.files.storage import default_storage
from django.db import transaction

from evaluation.clips.intake import JobError, make_job, save_file
from evaluation.models import ClipJob, Condition, ConditionMotion, Experiment, Phrase, ordering


@transaction.atomic
def create_from_definition(definition, *, code: str | None = None) -> list[ClipJob]:
    """The experiment of a :class:`stimuli.study.StudyDefinition` as a draft, with its
    conditions, their models, its phrases and a job per clip (not yet enqueued).

    ``code`` keeps the participant link of an experiment it replaces. Raises JobError when an
    experiment with the slug exists.
    """
    if Experiment.objects.filter(slug=definition.slug).exists():
        raise JobError(f"an experiment with slug {definition.slug!r} exists")
    experiment = Experiment.objects.create(
        slug=definition.slug,
        code=code or ordering.new_token(),
        title=definition.title,
        instructions=definition.instructions,
        scale=definition.scale,
        slider_start=definition.slider_start,
        phrases_per_participant=len(definition.phrases),
    )
    conditions = []
    for name, role, model, checkpoint in definition.conditions:
        condition = Condition.objects.create(experiment=experiment, name=name, role=role)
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
