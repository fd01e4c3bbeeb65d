"""Clips made inside the app: jobs per phrase and condition, run by tasks, published whole.

How a clip gets from a submission to a participant's page:

1. ``add_text_phrases`` (eSpeak NG makes each phrase's audio and timings) or
   ``add_motion_clip`` (an uploaded BVH, CSV or NPZ file with the phrase's WAV) creates a
   :class:`ClipJob` per clip, and ``evaluation.tasks.enqueue`` hands it to the task queue,
   after the submission's transaction commits.
2. ``run_job`` (in a worker) renders the clip into a temporary folder with
   :func:`stimuli.pipeline.make_clip` (with the experiment's own head mesh, an
   :class:`ExperimentHead`, if it has one when the job runs), copies the finished files into storage under ``jobs/``
   (never served: the survey serves a clip only through a Stimulus row) and marks the job
   rendered.
3. ``publish_phrase`` runs when every clip of the phrase is rendered: through the importer's
   storing path (:func:`evaluation.importing.add_phrases`) it pads the phrase's clips to one
   byte size per kind (so that no size names a condition), saves the padded copies under
   random names and creates the Stimulus rows in one transaction. Until then nothing of the phrase's new clips is served.

A killed worker leaves a job "running" with an old heartbeat and at worst unreferenced files in
storage, never a Stimulus row with a partial file; ``evaluation.tasks.retry`` runs it again. Every run carries the
job's ``attempt``; a run of an older attempt does nothing, and running a job twice (a queue that
delivers a task twice) publishes it once.
"""

import shutil
import tempfile
from pathlib import Path

from django.core.files import File
from django.core.files.storage import default_storage
from django.db import transaction
from django.utils import timezone

from evaluation import importing, ordering
from evaluation.models import (
    ClipJob,
    Condition,
    ConditionMotion,
    Experiment,
    ExperimentHead,
    Phrase,
)
from stimuli import pipeline
from stimuli.manifest import ManifestError, ManifestSpec, PhraseSpec, StimulusSpec
from synthesis import paths

KINDS = (("mp4", ".mp4"), ("webm", ".webm"), ("poster", ".png"))
PROGRESS_EVERY = 10  # frames between progress writes


class JobError(ValueError):
    """A submission or a job cannot go on; the message says what and where."""


# Submissions -----------------------------------------------------------------------------------


def motion_sources(experiment: Experiment) -> dict[int, ConditionMotion]:
    """``{condition id: ConditionMotion}`` for the conditions that say what makes their motion."""
    rows = ConditionMotion.objects.filter(condition__experiment=experiment)
    return {row.condition_id: row for row in rows}


def model_conditions(experiment: Experiment) -> list[Condition]:
    """The experiment's conditions whose motion a model makes (text phrases get a job each)."""
    sources = motion_sources(experiment)
    return [
        c for c in experiment.conditions.all() if c.pk in sources and not sources[c.pk].is_recording
    ]


def _save(source: Path, name: str) -> str:
    with open(source, "rb") as handle:
        return default_storage.save(name, File(handle))


def _new_key(experiment: Experiment, taken: set[str]) -> str:
    n = experiment.phrases.count() + 1
    while f"phrase-{n:03d}" in taken:
        n += 1
    taken.add(f"phrase-{n:03d}")
    return f"phrase-{n:03d}"


@transaction.atomic
def add_text_phrases(
    experiment: Experiment, phrases: list, *, render: dict | None = None
) -> list[ClipJob]:
    """A phrase per item and a job for each model condition's clip. An item is a text, spoken by
    eSpeak NG, or ``(text, wav path, timings path)`` for a phrase with its own recording.

    Raises JobError (nothing stored) when the experiment has no model condition, or listing every
    phrase that cannot be spoken or read, by its line.
    """
    conditions = model_conditions(experiment)
    if not conditions:
        raise JobError(
            "no condition of this experiment has a model to make its motion; "
            "choose one for a condition first"
        )
    items = [p if isinstance(p, tuple) else p.strip() for p in phrases]
    if not [p for p in items if p]:
        raise JobError("no phrases given: write one phrase per line")
    taken = set(experiment.phrases.values_list("key", flat=True))
    saved, jobs, problems = [], [], []
    with tempfile.TemporaryDirectory(prefix="speak-") as folder:
        made = []
        for line, item in enumerate(items, start=1):
            try:
                if isinstance(item, tuple):
                    made.append(pipeline.phrase_from_files(*item))
                elif item:
                    made.append(pipeline.speak_phrase(item, Path(folder, f"{line}.wav")))
            except pipeline.ClipError as error:
                problems.append(f"line {line}: {error}")
        if problems:
            raise JobError("; ".join(problems))
        try:
            for spoken in made:
                phrase = Phrase.objects.create(
                    experiment=experiment,
                    key=_new_key(experiment, taken),
                    text=spoken.text,
                    timings=spoken.timings,
                )
                phrase.audio.name = _save(spoken.audio, f"audio/{ordering.new_token()}.wav")
                saved.append(phrase.audio.name)
                phrase.save(update_fields=["audio"])
                for condition in conditions:
                    jobs.append(_job(phrase, condition, ClipJob.Source.TEXT, render))
        except BaseException:
            for name in saved:
                default_storage.delete(name)
            raise
    return jobs


def _job(phrase: Phrase, condition: Condition, source: str, render: dict | None, **fields):
    """The phrase's job for ``condition``, created or reset (its old staged files go)."""
    job, _ = ClipJob.objects.get_or_create(
        phrase=phrase,
        condition=condition,
        defaults={"experiment": phrase.experiment, "source": source},
    )
    old_files = [*job.staged.values(), *([job.motion.name] if job.motion else [])]
    job.source = source
    job.render = render or {}
    job.random_words_seed = fields.pop("random_words_seed", phrase.pk)
    job.motion = fields.pop("motion", "")
    job.frame_total = phrase_frames(phrase)
    job.staged = {}
    job.save()
    keep = {job.motion.name} if job.motion else set()
    transaction.on_commit(lambda: [default_storage.delete(n) for n in old_files if n not in keep])
    return job


def phrase_frames(phrase: Phrase) -> int:
    """The phrase's length in frames at 25 fps, from its audio (every clip of it has this)."""
    if not phrase.audio:
        raise JobError(f"phrase {phrase.key}: it has no audio, so its clips have no length")
    with tempfile.TemporaryDirectory(prefix="audio-") as folder:
        return pipeline.frames_for(pipeline.wav_seconds(_local(phrase.audio.name, Path(folder))))


@transaction.atomic
def add_motion_clip(
    experiment: Experiment,
    condition: Condition,
    key: str,
    motion_file,
    *,
    audio_file=None,
    text: str = "",
    render: dict | None = None,
) -> ClipJob:
    """A job that renders the uploaded ``motion_file`` for phrase ``key`` and ``condition``.

    A new phrase needs ``audio_file`` (its WAV); an existing one keeps its audio unless one is
    given. Raises JobError (nothing stored) for a WAV that cannot be read or a phrase with none.
    """
    phrase = experiment.phrases.filter(key=key).first()
    if phrase is None:
        if audio_file is None:
            raise JobError(f"phrase {key!r} is new: upload its audio (WAV) with its motion")
        phrase = Phrase.objects.create(experiment=experiment, key=key, text=text or key)
    if audio_file is not None:
        others = phrase.clip_jobs.exclude(condition=condition).exists() or phrase.stimuli.exists()
        if phrase.audio and others:
            raise JobError(
                f"phrase {key!r} has clips made with its audio already; upload its motion "
                "without audio, or give the new audio to a new phrase"
            )
        if phrase.audio:
            old = phrase.audio.name
            transaction.on_commit(lambda: default_storage.delete(old))
        phrase.audio.save(f"{ordering.new_token()}.wav", audio_file, save=True)
        try:
            phrase_frames(phrase)
        except pipeline.ClipError as error:
            default_storage.delete(phrase.audio.name)
            raise JobError(f"audio for {key!r}: {error}") from None
    suffix = Path(motion_file.name).suffix.lower()
    stored = default_storage.save(f"jobs/motion/{ordering.new_token()}{suffix}", motion_file)
    return _job(phrase, condition, ClipJob.Source.MOTION, render, motion=stored)


# Running a job ----------------------------------------------------------------------------------


def _local(name: str, folder: Path) -> Path:
    """A local copy of the stored file ``name`` in ``folder`` (storage may be remote)."""
    folder.mkdir(parents=True, exist_ok=True)
    target = folder / Path(name).name
    with default_storage.open(name, "rb") as source, open(target, "wb") as out:
        shutil.copyfileobj(source, out)
    return target


def head_of(experiment_id: int, folder: Path) -> dict:
    """ClipSpec's ``head`` and ``head_options`` for the experiment: its own head mesh (a local
    copy in ``folder``) as it is when the clip is rendered, or none for the built-in head."""
    head = ExperimentHead.objects.filter(experiment_id=experiment_id).first()
    if head is None:
        return {}
    return {"head": _local(head.mesh.name, folder / "head"), "head_options": head.options()}


def clip_spec(job: ClipJob, folder: Path) -> pipeline.ClipSpec:
    """The plain description of ``job``'s clip, its files copied into ``folder``."""
    phrase = job.phrase
    if not phrase.audio:
        raise JobError(f"phrase {phrase.key}: it has no audio")
    audio = _local(phrase.audio.name, folder)
    head = head_of(job.experiment_id, folder)
    if job.source == ClipJob.Source.MOTION:
        return pipeline.ClipSpec(
            timings=phrase.timings,
            audio=audio,
            n_frames=job.frame_total,
            motion_path=_local(job.motion.name, folder),
            render=job.render,
            **head,
        )
    source = ConditionMotion.objects.filter(condition=job.condition).first()
    if source is None or source.is_recording:
        raise JobError(f"condition {job.condition.name}: no model makes its motion")
    if not phrase.timings:
        raise JobError(f"phrase {phrase.key}: it has no word timings for the model")
    checkpoint = paths.models_dir() / source.checkpoint if source.checkpoint else None
    return pipeline.ClipSpec(
        timings=phrase.timings,
        audio=audio,
        n_frames=job.frame_total,
        model=source.model_name,
        checkpoint=checkpoint,
        random_words_seed=job.random_words_seed,
        render=job.render,
        **head,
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
        status=ClipJob.Status.RUNNING, started_at=now, heartbeat_at=now, frames_done=0
    )

    def progress(done: int, total: int) -> None:
        if done % PROGRESS_EVERY == 0 or done == total:
            _current(job.pk, job.attempt).update(frames_done=done, heartbeat_at=timezone.now())

    staged = {}
    with tempfile.TemporaryDirectory(prefix="clip-job-") as folder:
        spec = clip_spec(job, Path(folder))
        clip = pipeline.make_clip(spec, Path(folder, "out"), progress=progress)
        try:
            for kind, suffix in KINDS:
                path = getattr(clip, kind)
                if path is not None:
                    staged[kind] = _save(path, f"jobs/clips/{ordering.new_token()}{suffix}")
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


def publish_phrase(phrase_id: int) -> bool:
    """Publish the phrase's rendered clips when all its jobs are rendered; True if this call did.

    Through the importer's storing path (:func:`evaluation.importing.add_phrases`): the new clips
    and those the phrase already has are padded together to one byte size per kind, and the
    Stimulus rows are created or updated in one transaction, with the jobs marked done. Raises
    JobError when the phrase's clips differ in length by more than a frame, or when the
    experiment already has responses.
    """
    phrase = Phrase.objects.select_related("experiment").get(pk=phrase_id)
    jobs = list(phrase.clip_jobs.select_related("condition"))
    pending = [j for j in jobs if j.status == ClipJob.Status.RENDERED]
    if not pending or any(
        j.status not in (ClipJob.Status.RENDERED, ClipJob.Status.DONE) for j in jobs
    ):
        return False
    with tempfile.TemporaryDirectory(prefix="publish-") as folder:
        specs = [
            _stimulus_spec(j.condition.name, j.staged, Path(folder, str(i)))
            for i, j in enumerate(pending)
        ]
        # No text, timings or audio: the phrase keeps its own.
        phrase_spec = PhraseSpec(phrase.key, "", [], None, specs)
        spec = ManifestSpec(
            slug=phrase.experiment.slug, title="", instructions="", scale="study",
            slider_start=50, phrases_per_participant=1, completion_url="", conditions=[],
            phrases=[phrase_spec],
        )  # fmt: skip
        try:
            probes = importing.probe_phrases(spec)
            importing.check_padding([phrase_spec])
        except ManifestError as error:
            raise JobError(f"phrase {phrase.key}: " + "; ".join(error.problems)) from None
        _check_lengths(phrase, pending, probes)
        with transaction.atomic():
            Phrase.objects.select_for_update().filter(pk=phrase.pk).first()
            current = dict(
                ClipJob.objects.filter(phrase=phrase, status=ClipJob.Status.RENDERED).values_list(
                    "pk", "attempt"
                )
            )
            if any(current.get(j.pk) != j.attempt for j in pending):
                return False  # another worker published it, or a job was retried meanwhile
            try:
                importing.add_phrases(phrase.experiment, [phrase_spec], probes)
            except importing.ImportRefused as error:
                raise JobError(f"phrase {phrase.key}: {error}") from None
            ClipJob.objects.filter(pk__in=[j.pk for j in pending]).update(
                status=ClipJob.Status.DONE, staged={}
            )
            staged = [name for j in pending for name in j.staged.values()]
            transaction.on_commit(lambda: [default_storage.delete(n) for n in staged])
    return True


def _check_lengths(phrase: Phrase, pending, probes) -> None:
    """JobError when a new clip and a clip the phrase keeps differ by more than one frame."""
    remade = {j.condition_id for j in pending}
    counts = {name: n for (_, name, kind), (n, _) in probes.items() if kind == "mp4"}
    for stimulus in phrase.stimuli.select_related("condition"):
        if stimulus.condition_id not in remade:
            counts[stimulus.condition.name] = stimulus.frame_count
    if counts and max(counts.values()) - min(counts.values()) > 1:
        listing = ", ".join(f"{name}={n}" for name, n in counts.items())
        raise JobError(
            f"phrase {phrase.key}: its clips differ by more than one frame ({listing} frames)"
        )


def _stimulus_spec(condition: str, names: dict, folder: Path) -> StimulusSpec:
    local = {}
    for kind, _suffix in KINDS:
        if names.get(kind):
            local[kind] = _local(names[kind], folder)
    return StimulusSpec(condition, local["mp4"], local.get("webm"), local.get("poster"))


# The study's experiment (make demo) ---------------------------------------------------------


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
            phrase.audio.name = _save(study_phrase.audio, f"audio/{ordering.new_token()}.wav")
            saved.append(phrase.audio.name)
            phrase.save(update_fields=["audio"])
            seed = study_phrase.random_words_seed
            for condition, model in conditions:
                if model:
                    job = _job(phrase, condition, ClipJob.Source.TEXT, definition.render,
                               random_words_seed=seed)  # fmt: skip
                else:
                    motion = _save(study_phrase.motion, f"jobs/motion/{ordering.new_token()}.npz")
                    saved.append(motion)
                    job = _job(phrase, condition, ClipJob.Source.MOTION, definition.render,
                               motion=motion, random_words_seed=seed)  # fmt: skip
                jobs.append(job)
    except BaseException:
        for name in saved:
            default_storage.delete(name)
        raise
    return jobs
