"""Submissions of clips made inside the app: phrases from text or with their own recording, and
clips from motion files, each becoming a :class:`ClipJob` per clip for a worker to render.

How a clip gets from a submission to a participant's page:

1. :func:`add_text_phrases` (eSpeak NG makes each phrase's audio and timings) or
   :func:`add_motion_clip` (an uploaded BVH, CSV or NPZ file with the phrase's WAV) creates a job
   per clip, and :func:`evaluation.clips.tasks.enqueue` hands it to the task queue, after the
   submission's transaction commits.
2. :func:`evaluation.clips.worker.run_job` renders it in a worker and stages its files.
3. :func:`evaluation.clips.publishing.publish_phrase` stores the phrase's clips once all are
   rendered.
"""

import shutil
import tempfile
from pathlib import Path

from django.core.files import File
from django.core.files.storage import default_storage
from django.db import transaction

from evaluation.clips import tables
from evaluation.models import (
    ClipJob,
    Condition,
    ConditionMotion,
    Experiment,
    Phrase,
    live,
    ordering,
)
from stimuli import pipeline


class JobError(ValueError):
    """A submission or a job cannot go on; the message says what and where."""


def save_file(source: Path, name: str) -> str:
    """Store the local file ``source`` as ``name`` (storage's next free name); the name stored."""
    with open(source, "rb") as handle:
        return default_storage.save(name, File(handle))


def local_copy(name: str, folder: Path) -> Path:
    """A local copy of the stored file ``name`` in ``folder`` (storage may be remote)."""
    folder.mkdir(parents=True, exist_ok=True)
    target = folder / Path(name).name
    with default_storage.open(name, "rb") as source, open(target, "wb") as out:
        shutil.copyfileobj(source, out)
    return target


def copy_motion(name: str) -> str:
    """A copy of the stored motion file ``name`` under ``jobs/motion/``; the name stored. A job
    owns its motion file (a job made again deletes its old one), so jobs never share one."""
    with default_storage.open(name, "rb") as handle:
        return default_storage.save(
            f"jobs/motion/{ordering.new_token()}{Path(name).suffix}", File(handle)
        )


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
            'no condition of this experiment has a model to make its motion: under "What '
            "makes each condition's motion\", choose a model (not the recording) for at least "
            'one condition, then press "Make clips from text" again'
        )
    items = [p if isinstance(p, tuple) else p.strip() for p in phrases]
    if not [p for p in items if p]:
        raise JobError("no phrases given: write one phrase per line")
    taken = set(experiment.phrases.values_list("key", flat=True))
    if repeated := _repeated_texts(experiment, items):
        raise JobError("; ".join(repeated))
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
                phrase.audio.name = save_file(spoken.audio, f"audio/{ordering.new_token()}.wav")
                saved.append(phrase.audio.name)
                phrase.save(update_fields=["audio"])
                for condition in conditions:
                    jobs.append(make_job(phrase, condition, ClipJob.Source.TEXT, render))
        except BaseException:
            for name in saved:
                default_storage.delete(name)
            raise
    return jobs


def _same_text(text: str) -> str:
    return " ".join(text.split()).casefold()


def _repeated_texts(experiment: Experiment, items: list) -> list[str]:
    """A sentence per typed line whose text is already a phrase of ``experiment`` (naming its
    key) or an earlier line's: typing it again would make a second phrase and render every clip
    of it again."""
    stored = {_same_text(t): key for key, t in experiment.phrases.values_list("key", "text")}
    found, seen = [], {}
    for line, item in enumerate(items, start=1):
        text = _same_text(item[0] if isinstance(item, tuple) else item)
        if not text:
            continue
        if text in stored:
            found.append(
                f"line {line}: {item if isinstance(item, str) else item[0]!r} is phrase "
                f"{stored[text]!r} already; its clips are made or queued (remove the line)"
            )
        elif text in seen:
            found.append(f"line {line}: the same text as line {seen[text]} (remove one)")
        seen.setdefault(text, line)
    return found


def make_job(phrase: Phrase, condition: Condition, source: str, render: dict | None, **fields):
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
        return pipeline.frames_for(
            pipeline.wav_seconds(local_copy(phrase.audio.name, Path(folder)))
        )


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
    given. Raises JobError (nothing stored) for a WAV that cannot be read or a phrase with none,
    and for a phrase whose clips are fixed (:func:`evaluation.models.live.refusal`): a clip
    rendered for it could never be published.
    """
    if refused := live.refusal(experiment, [key]):
        raise JobError(refused)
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
    return make_job(phrase, condition, ClipJob.Source.MOTION, render, motion=stored)


def phrases_from_table(table, files, folder: Path) -> list:
    """The phrases of an uploaded CSV (``table``: a file with ``name`` and ``read()``) with a
    ``text`` column and, for a phrase with its own recording, ``audio`` and ``timings`` naming
    files among ``files`` (copied into ``folder``). Items as :func:`add_text_phrases` takes them;
    JobError listing every bad row."""
    by_name = {Path(f.name).name: f for f in files}
    read = tables.read_table(table.read(), table.name, ("text",), ("audio", "timings"))
    phrases, problems = [], list(read.problems)
    for row in read.rows:
        text, audio, timings = (row.values[k] for k in ("text", "audio", "timings"))
        where = f"{table.name}, line {row.line}"
        if not audio and not timings:
            phrases.append(text)
        elif not (audio and timings):
            problems.append(f"{where}: give both audio and timings, or neither")
        elif missing := [n for n in (audio, timings) if n not in by_name]:
            problems.append(f"{where}: {', '.join(missing)} not uploaded")
        else:
            local = []
            for name in (audio, timings):
                target = folder / f"{row.line}-{name}"
                target.write_bytes(by_name[name].read())
                by_name[name].seek(0)
                local.append(target)
            phrases.append((text, *local))
    if problems:
        raise JobError("; ".join(problems))
    if not read.rows:
        raise JobError(
            f"{table.name}: no phrases (a header row with a text column, then one row each)"
        )
    return phrases
