"""Adding an experiment's mismatched clips (speech appropriateness, docs/designs.md): the draw of
each phrase's mismatch source, a hidden twin of each compared condition, and a clip job per
phrase and twin, which the clip tasks render and publish like any other clip.

Two kinds of twin (``Condition.mismatch``), as GENEA's two ways of making a mismatch:

- **Mismatched motion** (the default): the condition's motion made for another phrase S, over
  this phrase P's speech. S is at least as long as P (:func:`evaluation.analysis.
  appropriateness.mismatch_sources`), so S's motion is cut to P's length, never held; the
  longest phrase takes an utterance of the corpus at least as long that is not one of the
  experiment's phrases (its words for a model, its recorded motion for the recording), stored as
  ``Phrase.mismatch_outside``. S's motion is S's matched clip's, so the survey never gives one
  participant P and S in the same condition (:mod:`evaluation.designs.appropriateness`).
- **Mismatched speech** (``speech=True``): P's own matched motion over another phrase's speech,
  at most as long (the renderer pads it with silence, never cuts a word); the shortest phrase
  takes a shorter utterance's audio from the corpus.

A phrase that no source can serve is refused by name (MismatchError); nothing is ever held. The
draw is stored once (``Phrase.mismatch_source``); a later call keeps it unless asked to redraw.
When all P's clips are rendered, :func:`evaluation.clips.publishing.publish_phrase` stores the
new ones with those P has through :func:`evaluation.clips.store.store_phrases`, padded to one
byte size per kind.
"""

import tempfile
import zlib
from dataclasses import dataclass
from pathlib import Path

from django.conf import settings
from django.core.files.storage import default_storage
from django.db import transaction

from evaluation.analysis.appropriateness import mismatch_sources
from evaluation.clips import tasks
from evaluation.clips.intake import (
    copy_motion,
    local_copy,
    make_job,
    motion_sources,
    phrase_frames,
    save_file,
)
from evaluation.designs import DESIGNS
from evaluation.models import ClipJob, Condition, ConditionMotion, Experiment, Phrase, ordering
from stimuli import pipeline
from synthesis import FPS, paths

SUFFIX = "_mismatched"  # a twin's name: the condition's name and this
DEFAULT_SEED = 2017  # the draw's seed unless one is given


class MismatchError(ValueError):
    """The experiment cannot have mismatched clips (yet); the message says why."""


@dataclass(frozen=True)
class Added:
    """What :func:`add_mismatches` did."""

    drawn: bool  # the mismatch sources were drawn now (else the stored draw was kept)
    seed: int  # the draw's seed, when drawn now
    kind: str  # Condition.Mismatch: what the twins take from another phrase
    twins: list[Condition]  # the twins created now
    jobs: list[ClipJob]  # the clip jobs queued

    def summary(self) -> str:
        """What was done, in two or three sentences (the command and the admin say it)."""
        lines = [
            f"Drew each phrase's mismatch source (seed {self.seed})."
            if self.drawn
            else "Kept each phrase's mismatch source as drawn.",
            f"The twins show {Condition.Mismatch(self.kind).label[0].lower()}"
            f"{Condition.Mismatch(self.kind).label[1:]}.",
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
    experiment: Experiment,
    *,
    seed: int = DEFAULT_SEED,
    redraw: bool = False,
    speech: bool = False,
    corpus: Path | None = None,
) -> Added:
    """Draw ``experiment``'s mismatch sources (unless drawn; anew with ``redraw``), create the
    missing twins (mismatched motion, or mismatched speech with ``speech``) and queue a clip job
    for every (phrase, twin) that has none, has failed, or (after a draw) was made for the old
    draw. A source from outside the phrases comes from the corpus at ``corpus`` (default
    :func:`synthesis.paths.corpus_dir`). The tasks are sent when the transaction commits.

    Raises MismatchError (nothing changed) for an experiment of another design, with responses,
    with fewer than two phrases, with a compared condition that has no motion source, with
    mismatched motion and one compared condition, with twins of the other kind (unless
    ``redraw``), or with a phrase no source can serve (named: no word timings for a model, no
    recorded motion for the recording, no corpus utterance long or short enough).
    """
    kind = Condition.Mismatch.SPEECH if speech else Condition.Mismatch.MOTION
    saved = []  # files stored, removed again if anything fails
    try:
        with transaction.atomic():
            experiment = Experiment.objects.select_for_update().get(pk=experiment.pk)
            _check_kind(experiment, kind, redraw)
            conditions = _compared(experiment, kind)
            phrases = list(experiment.phrases.order_by("key"))
            drawn = _draw(phrases, seed, redraw, kind, conditions, corpus, saved)
            _check_sources(phrases, conditions, kind)
            twins, made = {}, []
            for condition, motion in conditions:
                twins[condition.pk], created = _twin(experiment, condition, motion, kind)
                made += [twins[condition.pk]] if created else []
            jobs = []
            for phrase in phrases:
                for condition, motion in conditions:
                    twin = twins[condition.pk]
                    job = ClipJob.objects.filter(phrase=phrase, condition=twin).first()
                    if job is None or drawn or job.status == ClipJob.Status.FAILED:
                        job = _make_job(phrase, condition, twin, motion, kind, saved)
                        jobs.append(tasks.enqueue(job))
    except BaseException:
        for name in saved:
            default_storage.delete(name)
        raise
    return Added(drawn, seed, kind, made, jobs)


def _check_kind(experiment: Experiment, kind: str, redraw: bool) -> None:
    other = experiment.conditions.filter(matched__isnull=False).exclude(mismatch=kind)
    if other.exists() and not redraw:
        raise MismatchError(
            f"experiment {experiment.slug!r} has twins of mismatched {other.first().mismatch}; "
            f"making mismatched {kind} instead redraws every mismatch (--redraw)"
        )


def _compared(experiment: Experiment, kind: str) -> list[tuple[Condition, ConditionMotion]]:
    """The compared conditions with their motion sources; MismatchError for what forbids it."""
    if not experiment.design_kind.makes_mismatches:
        which = " or ".join(repr(k) for k, d in DESIGNS.items() if d.makes_mismatches)
        raise MismatchError(
            f"experiment {experiment.slug!r} has the design {experiment.design!r}; mismatched "
            f"clips are for speech appropriateness (set its design to {which} first)"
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
    if kind == Condition.Mismatch.MOTION and len(conditions) < 2:
        raise MismatchError(
            f"experiment {experiment.slug!r} compares one condition: a phrase's mismatched "
            "motion is its source phrase's matched motion, so a participant who saw both would "
            "see one motion twice; add a condition, or make mismatched speech (--speech)"
        )
    return [(c, sources[c.pk]) for c in conditions]


def _draw(phrases, seed, redraw, kind, conditions, corpus, saved) -> bool:
    """Store each phrase's mismatch source (a phrase, or an utterance of the corpus for the one
    phrase at the end of the order of lengths); True if drawn now. A complete stored draw is
    kept unless ``redraw``; a partial one is refused."""
    ids = {p.pk for p in phrases}
    kept = [p for p in phrases if p.mismatch_source_id in ids - {p.pk} or p.mismatch_outside]
    if kept and not redraw:
        if len(kept) == len(phrases):
            return False
        undrawn = [p.key for p in phrases if p not in kept]
        raise MismatchError(
            f"phrase(s) {', '.join(undrawn)} have no mismatch drawn (added after the draw); "
            "redraw every phrase's (--redraw: their mismatched clips are made again)"
        )
    frames = {p.pk: phrase_frames(p) for p in phrases}
    sources = mismatch_sources(frames, seed, longer=kind == Condition.Mismatch.MOTION)
    for phrase in phrases:
        old = phrase.mismatch_outside.get("audio")
        phrase.mismatch_source_id = sources[phrase.pk]
        phrase.mismatch_outside = (
            _outside(phrase, phrases, frames[phrase.pk], kind, conditions, corpus, saved)
            if sources[phrase.pk] is None
            else {}
        )
        phrase.save(update_fields=["mismatch_source", "mismatch_outside"])
        if old:
            transaction.on_commit(lambda name=old: default_storage.delete(name))
    return True


def _outside(phrase, phrases, frames, kind, conditions, corpus, saved) -> dict:
    """``Phrase.mismatch_outside`` for ``phrase`` (``frames`` long), which no other phrase can
    serve: the corpus utterance nearest in length on the right side (at least as long for
    mismatched motion, at most for mismatched speech) that is none of ``phrases``; for the
    recording or for speech, one of the same speakers as the phrases (their keys are the corpus's
    utterance ids), so that nothing but the mismatch tells it apart. MismatchError naming the
    phrase when there is none."""
    from synthesis.corpus.store import Corpus, CorpusError

    motion = kind == Condition.Mismatch.MOTION
    side = "at least" if motion else "at most"
    which = "longest" if motion else "shortest"
    needs = (
        f"phrase {phrase.key} is the {which} ({frames / FPS:.2f} s): no other phrase is {side} "
        f"as long, so its mismatched {'motion' if motion else 'speech'} must come from "
        f"outside the experiment's phrases"
    )
    root = Path(corpus) if corpus is not None else paths.corpus_dir()
    try:
        utterances = Corpus.open(root)
    except (CorpusError, OSError) as error:
        raise MismatchError(f"{needs}, and there is no corpus to take it from ({error})") from None
    keys = {p.key for p in phrases}
    same_voice = not motion or any(m.is_recording for _, m in conditions)
    pool = [u for u in utterances.utterances if u.id not in keys]
    if same_voice:
        if not keys <= {u.id for u in utterances.utterances}:
            raise MismatchError(
                f"{needs}: the corpus at {root} has other utterances, but the experiment's "
                f"phrases are not its utterances, so its {'recordings' if motion else 'voices'} "
                "would be another speaker's (a tell); shorten or leave out that phrase"
            )
        speakers = {utterances[k].speaker for k in keys}
        pool = [u for u in pool if u.speaker in speakers and (motion or u.audio_path)]

    def length(u) -> int:
        return pipeline.frames_for(u.duration_s)

    fits = [u for u in pool if (length(u) >= frames if motion else 1 <= length(u) <= frames)]
    if motion and any(m.is_recording for _, m in conditions):
        fits = [u for u in fits if _recorded(u).n_frames >= frames]
    if not fits:
        raise MismatchError(
            f"{needs}, and no utterance of the corpus at {root} is {side} as long "
            f"({len(pool)} looked at); shorten or leave out that phrase"
        )
    chosen = min(fits, key=lambda u: (u.id not in utterances.manifest["split"]["test"],
                                      abs(length(u) - frames), u.id))  # fmt: skip
    outside = {
        "corpus": str(root),
        "utterance": chosen.id,
        "timings": [[w.word, w.start_s, w.end_s] for w in chosen.words],
        "frames": length(chosen),
    }
    if not motion:
        outside["audio"] = save_file(chosen.audio_path, f"audio/{ordering.new_token()}.wav")
        saved.append(outside["audio"])
    return outside


def _recorded(utterance):
    """The utterance's recorded motion at the clips' 25 fps."""
    from synthesis.motion.maths import resample

    motion = utterance.motion
    return motion if motion.fps == FPS else resample(motion, FPS)


def _check_sources(phrases: list[Phrase], conditions: list, kind: str) -> None:
    """MismatchError listing every source phrase that cannot make a twin's motion."""
    by_pk = {p.pk: p for p in phrases}
    problems = []
    for phrase in phrases:
        # Mismatched speech shows the phrase's own motion; mismatched motion its source's.
        if kind == Condition.Mismatch.SPEECH:
            source = phrase
        elif phrase.mismatch_source_id is None:
            continue  # an utterance of the corpus, checked when drawn
        else:
            source = by_pk[phrase.mismatch_source_id]
        for condition, motion in conditions:
            if not motion.is_recording and not source.timings:
                problems.append(
                    f"phrase {source.key} has no word timings for {condition.name}'s model "
                    f"(phrase {phrase.key}'s mismatched clip)"
                )
            elif motion.is_recording and (job := _recording_job(source, condition)) is None:
                problems.append(
                    f"phrase {source.key} has no recorded motion for {condition.name} (a "
                    f"motion-file clip job) to make phrase {phrase.key}'s mismatched clip"
                )
            elif motion.is_recording and source != phrase:
                have, need = _motion_frames(job), phrase_frames(phrase)
                if have < need:
                    problems.append(
                        f"phrase {source.key}'s recording for {condition.name} has {have} "
                        f"frames, phrase {phrase.key}'s mismatched clip needs {need} (it is cut, "
                        "never held)"
                    )
    if problems:
        raise MismatchError("; ".join(problems))


def _motion_frames(job: ClipJob) -> int:
    """The frames at 25 fps of ``job``'s motion file."""
    from synthesis.motion.files import load_motion
    from synthesis.motion.maths import resample

    with tempfile.TemporaryDirectory(prefix="mismatch-") as folder:
        motion = load_motion(local_copy(job.motion.name, Path(folder)))
    return (motion if motion.fps == FPS else resample(motion, FPS)).n_frames


def _recording_job(phrase: Phrase, condition: Condition) -> ClipJob | None:
    job = ClipJob.objects.filter(phrase=phrase, condition=condition, source="motion").first()
    return job if job is not None and job.motion else None


def _twin(experiment: Experiment, condition: Condition, motion: ConditionMotion, kind: str):
    """``(condition's twin, whether created now)``, of ``kind``; its motion source made the
    condition's."""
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
            experiment=experiment, name=name, role=condition.role, matched=condition, mismatch=kind
        )
    elif twin.mismatch != kind:
        twin.mismatch = kind
        twin.save(update_fields=["mismatch"])
    ConditionMotion.objects.update_or_create(
        condition=twin,
        defaults={"model_name": motion.model_name, "checkpoint": motion.checkpoint},
    )
    return twin, created


def _make_job(phrase, condition, twin, motion: ConditionMotion, kind, saved: list) -> ClipJob:
    """The twin's job for ``phrase``: mismatched motion from its mismatch source's words or
    recorded motion (a phrase's, or the corpus utterance's), mismatched speech from the
    phrase's own (the worker takes the other speech: :func:`evaluation.clips.worker.clip_spec`)."""
    matched = ClipJob.objects.filter(phrase=phrase, condition=condition).first()
    render = matched.render if matched else getattr(settings, "STIMULUS_RENDER", {})
    outside = phrase.mismatch_outside if kind == Condition.Mismatch.MOTION else {}
    source = phrase if kind == Condition.Mismatch.SPEECH else phrase.mismatch_source
    if outside:
        fields = {"random_words_seed": zlib.crc32(outside["utterance"].encode()) % 2**31}
    else:
        of_source = ClipJob.objects.filter(phrase=source, condition=condition).first()
        seed = of_source.random_words_seed if of_source else None
        fields = {"random_words_seed": source.pk if seed is None else seed}
    if not motion.is_recording:
        return make_job(phrase, twin, ClipJob.Source.TEXT, render, **fields)
    if outside:
        copy = _save_recording(outside)
    else:
        copy = copy_motion(_recording_job(source, condition).motion.name)
    saved.append(copy)
    return make_job(phrase, twin, ClipJob.Source.MOTION, render, motion=copy, **fields)


def _save_recording(outside: dict) -> str:
    """The recorded motion of the corpus utterance ``outside`` names, stored for a job."""
    from synthesis.corpus.store import Corpus
    from synthesis.motion.files import save_motion

    utterance = Corpus.open(outside["corpus"])[outside["utterance"]]
    with tempfile.TemporaryDirectory(prefix="mismatch-") as folder:
        path = Path(folder, "motion.npz")
        save_motion(path, _recorded(utterance))
        return save_file(path, f"jobs/motion/{ordering.new_token()}.npz")
