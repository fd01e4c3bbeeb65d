"""Running a clip job in a worker: render the clip, stage its files, publish the phrase when
complete.

:func:`run_job` renders into a temporary folder with :func:`stimuli.pipeline.make_clip` (with the
experiment's own head mesh, an :class:`ExperimentHead`, if it has one when the job runs), copies
the finished files into storage under ``jobs/`` (never served: the survey serves a clip only
through a Stimulus row) and marks the job rendered.

A killed worker leaves a job "running" with an old heartbeat and at worst unreferenced files in
storage, never a Stimulus row with a partial file; :func:`evaluation.clips.tasks.retry` runs it
again. Every run carries the job's ``attempt``; a run of an older attempt does nothing, and
running a job twice (a queue that delivers a task twice) publishes it once.
"""

import tempfile
from pathlib import Path

from django.core.files.storage import default_storage
from django.db import transaction
from django.utils import timezone

from evaluation.clips import heartbeat
from evaluation.clips.intake import JobError, local_copy, phrase_frames, save_file
from evaluation.clips.publishing import publish_phrase
from evaluation.clips.rules import SUFFIXES
from evaluation.models import ClipJob, ConditionMotion, ExperimentHead, ordering
from stimuli import pipeline
from stimuli.manifest import ManifestError
from synthesis import paths

PROGRESS_EVERY = 10  # frames between progress writes


def head_of(experiment_id: int, folder: Path) -> dict:
    """ClipSpec's ``head`` and ``head_options`` for the experiment: its own head mesh (a local
    copy in ``folder``) as it is when the clip is rendered, or none for the built-in head."""
    head = ExperimentHead.objects.filter(experiment_id=experiment_id).first()
    if head is None:
        return {}
    return {"head": local_copy(head.mesh.name, folder / "head"), "head_options": head.options()}


def mismatch_of(job: ClipJob) -> tuple[list, int | None, str]:
    """``(the word timings that make job's motion, the length in frames they are made at or
    None for the phrase's own, the storage name of the clip's audio)``.

    A clip of the phrase's own: its words and audio. A twin of mismatched motion (speech
    appropriateness, :mod:`evaluation.clips.mismatches`): the words of the phrase's mismatch
    source (a phrase, or the corpus utterance of ``Phrase.mismatch_outside``) at its length,
    over this phrase's audio. A twin of mismatched speech: this phrase's words, over the
    source's audio. JobError when a twin's phrase has no source drawn."""
    phrase = job.phrase
    if job.condition.matched_id is None:
        return phrase.timings, None, phrase.audio.name
    source, outside = phrase.mismatch_source, phrase.mismatch_outside
    if source is None and not outside:
        raise JobError(
            f"phrase {phrase.key}: no other phrase is drawn to make its mismatched clips "
            "(manage.py add_mismatches draws one)"
        )
    if job.condition.mismatch == job.condition.Mismatch.SPEECH:
        if source is not None:
            return phrase.timings, None, source.audio.name
        if not outside.get("audio"):
            raise JobError(f"phrase {phrase.key}: its outside mismatch source has no speech")
        return phrase.timings, None, outside["audio"]
    if source is not None:
        return source.timings, phrase_frames(source), phrase.audio.name
    return outside["timings"], outside["frames"], phrase.audio.name


def clip_spec(job: ClipJob, folder: Path) -> pipeline.ClipSpec:
    """The plain description of ``job``'s clip, its files copied into ``folder``.

    A twin of mismatched motion is made for its phrase's mismatch source (its words or recorded
    motion, at its length, never shorter) and then cut to the job's phrase's length, over this
    phrase's audio (``ClipSpec.source_frames``); one of mismatched speech is the phrase's own
    motion over the source's audio (:func:`mismatch_of`).
    """
    phrase = job.phrase
    if not phrase.audio:
        raise JobError(f"phrase {phrase.key}: it has no audio")
    timings, source_frames, audio_name = mismatch_of(job)
    audio = local_copy(audio_name, folder)
    common = dict(
        timings=timings,
        audio=audio,
        n_frames=job.frame_total,
        render=job.render,
        source_frames=source_frames,
        **head_of(job.experiment_id, folder),
    )
    if job.source == ClipJob.Source.MOTION:
        return pipeline.ClipSpec(motion_path=local_copy(job.motion.name, folder), **common)
    source = ConditionMotion.objects.filter(condition=job.condition).first()
    if source is None or source.is_recording:
        raise JobError(f"condition {job.condition.name}: no model makes its motion")
    if not timings:
        raise JobError(f"phrase {phrase.key}: no word timings for the model make its motion")
    checkpoint = paths.models_dir() / source.checkpoint if source.checkpoint else None
    return pipeline.ClipSpec(
        model=source.model_name,
        checkpoint=checkpoint,
        random_words_seed=job.random_words_seed,
        **common,
    )


def _current(job_id: int, attempt: int):
    return ClipJob.objects.filter(pk=job_id, attempt=attempt)


def run_job(job_id: int, attempt: int) -> str:
    """Render job ``job_id`` (run ``attempt``), stage its files, publish its phrase if complete.

    Returns what happened ("superseded", "published", "rendered"). A JobError or ClipError is
    recorded on the job as its error and raised again (the task fails).
    """
    job = ClipJob.objects.select_related("phrase", "condition").filter(pk=job_id).first()
    if job is None or job.attempt != attempt or job.status == ClipJob.Status.DONE:
        return "superseded"
    if job.status != ClipJob.Status.RENDERED:
        try:
            _render(job)
        except (KeyboardInterrupt, SystemExit):  # the worker was told to stop
            _fail(job_id, attempt, JobError("the worker stopped during this task; retry it"))
            raise
        except Exception as error:
            _fail(job_id, attempt, error)
            raise
    try:
        return "published" if publish_phrase(job.phrase_id) else "rendered"
    except Exception as error:
        _fail(job_id, attempt, error)
        raise


def _fail(job_id: int, attempt: int, error: Exception) -> None:
    expected = isinstance(error, JobError | pipeline.ClipError | ManifestError)
    message = str(error) if expected else f"{type(error).__name__}: {error}"
    _current(job_id, attempt).update(
        status=ClipJob.Status.FAILED, error=message, finished_at=timezone.now()
    )


def _render(job: ClipJob) -> None:
    now = timezone.now()
    _current(job.pk, job.attempt).update(
        status=ClipJob.Status.RUNNING,
        started_at=now,
        heartbeat_at=now,
        frames_done=0,
        worker_id=heartbeat.current_worker_id(),  # so that a lost worker's job is taken back
    )

    def progress(done: int, total: int) -> None:
        if done % PROGRESS_EVERY == 0 or done == total:
            _current(job.pk, job.attempt).update(frames_done=done, heartbeat_at=timezone.now())

    staged = {}
    with tempfile.TemporaryDirectory(prefix="clip-job-") as folder:
        spec = clip_spec(job, Path(folder))
        clip = pipeline.make_clip(spec, Path(folder, "out"), progress=progress)
        try:
            for kind, suffix in SUFFIXES.items():
                path = getattr(clip, kind)
                if path is not None:
                    staged[kind] = save_file(path, f"jobs/clips/{ordering.new_token()}{suffix}")
            with transaction.atomic():
                updated = _current(job.pk, job.attempt).update(
                    status=ClipJob.Status.RENDERED,
                    staged=staged,
                    frames_done=clip.n_frames,
                    finished_at=timezone.now(),
                )
        except BaseException:
            for name in staged.values():
                default_storage.delete(name)
            raise
    if not updated:  # retried meanwhile: the newer run owns the job
        for name in staged.values():
            default_storage.delete(name)
