"""The one way clips are stored: check a phrase's clips, pad them, copy them under opaque names,
all or nothing.

Every way in ends here: a manifest (``manage.py import_experiment``, :mod:`.importing`), the
admin's uploads of one clip or a ZIP (:mod:`.uploads`), the clips the app makes from text or
motion and the study's own stimuli (:mod:`.publishing`), and attention checks
(:mod:`.attention_checks`).

- **Checked**: every clip decodes, the clips of a phrase (the new ones and those it keeps) meet
  the length rule (:mod:`.rules`), and every file's structure can be padded.
- **Padded**: a phrase's files, per kind, are padded to one byte size (``renderer.padding``),
  its stored files and its attention clips (:class:`AttentionClip`) included, so that no file's
  ``Content-Length`` names its condition or marks the check on a page.
- **Live**: once anyone has answered, the clips of a phrase in any participant's pages are
  fixed (:mod:`evaluation.models.live`): they are never stored anew, added to or padded again;
  a new phrase's clips, and a new check's copies that fit the stored sizes, are stored.
- **All or nothing**: the database work runs in one transaction and every file copied into
  storage is removed again if anything fails; files a change makes obsolete are removed only
  once it has been committed.
"""

import shutil
import tempfile
from collections.abc import Callable, Sequence
from contextlib import contextmanager
from pathlib import Path

import imageio_ffmpeg

from django.core.files import File
from django.core.files.storage import default_storage
from django.db import transaction

from evaluation.clips import rules
from evaluation.clips.rules import SUFFIXES
from evaluation.models import (
    AttentionCheck,
    AttentionClip,
    Experiment,
    Phrase,
    Stimulus,
    live,
    ordering,
)
from renderer import padding
from stimuli.manifest import ManifestError, PhraseSpec

# {(index of the phrase in the list stored, condition name, "mp4" or "webm"): (frames, seconds)}
Probes = dict[tuple[int, str, str], tuple[int, float]]


class ClipsRefused(ManifestError):
    """A phrase's clips cannot be stored; ``problems`` names each file and what is wrong."""

    def __init__(self, problems: list[str]):
        super().__init__("clip check", problems)


class ImportRefused(Exception):
    """The experiment cannot take these clips (slug taken; a phrase that participants have
    drawn once anyone has answered, :mod:`evaluation.models.live`); the message says why."""


def probe_clip(path: Path) -> tuple[int, float]:
    """``(frame_count, duration_s)`` of a video file, decoded by ffmpeg.

    Raises ValueError naming the file when ffmpeg cannot read it.
    """
    try:
        return imageio_ffmpeg.count_frames_and_secs(str(path))
    except (RuntimeError, OSError) as error:
        raise ValueError(f"ffmpeg cannot read {path}: {error}") from None


def check_phrases(phrases: Sequence[PhraseSpec]) -> Probes:
    """Probe every clip of ``phrases`` and check that each file can be padded; the length rule
    among each phrase's new clips. ClipsRefused lists every problem, each file named as a
    manifest names it (``phrases[0].stimuli.rnn.mp4``)."""
    problems, probes = [], {}
    for i, phrase in enumerate(phrases):
        frames = {}
        for stimulus in phrase.stimuli:
            for kind in SUFFIXES:
                path = getattr(stimulus, kind)
                if path is None:
                    continue
                where = f"phrases[{i}].stimuli.{stimulus.condition}.{kind}"
                try:
                    if kind in rules.VIDEO_KINDS:
                        probes[(i, stimulus.condition, kind)] = probe_clip(path)
                        frames[f"{stimulus.condition}.{kind}"] = probes[
                            (i, stimulus.condition, kind)
                        ][0]
                    padding.check(path)
                except ValueError as error:
                    problems.append(f"{where}: {error}")
        if problem := rules.length_problem(frames):
            problems.append(f"phrases[{i}]: {problem}")
    if problems:
        raise ClipsRefused(problems)
    return probes


def store_phrases(
    experiment: Experiment | Callable[[], Experiment],
    phrases: Sequence[PhraseSpec],
    probes: Probes | None = None,
) -> Experiment:
    """Store the clips of ``phrases`` in ``experiment``: the one function that stores clips.

    ``experiment`` may be a function that makes it; it runs inside the storing transaction
    (``import_experiment`` creates the experiment there). ``probes`` (from :func:`check_phrases`,
    keyed alike) skips the checks already made. A phrase key not yet in the experiment is
    created; for one that is, a non-empty text, timings or audio replaces the stored one, and a
    clip replaces that condition's stored clip (its token stays). The length rule is applied to
    each phrase's new clips with the stored ones it keeps.

    Raises ClipsRefused, or ImportRefused for a phrase whose clips are fixed
    (:func:`evaluation.models.live.refusal`); then nothing is stored.
    """
    if probes is None:
        probes = check_phrases(phrases)
    with _storing() as store, transaction.atomic():
        made = experiment() if callable(experiment) else experiment
        locked = Experiment.objects.select_for_update().get(pk=made.pk)
        if refused := live.refusal(locked, [spec.key for spec in phrases]):
            raise ImportRefused(refused)
        store.phrases(locked, phrases, probes)
        return locked


def store_attention_check(
    experiment: Experiment,
    instructed_score: int,
    files: dict[str, Path],
    per_phrase: dict[int, dict[str, Path]] | None = None,
) -> AttentionCheck:
    """A new attention check of ``experiment`` whose clip is ``files`` (``mp4`` required, ``webm``
    and ``poster`` optional), with an :class:`AttentionClip` for each phrase, padded with that
    phrase's clips. ``per_phrase`` (``{phrase pk: files}``) gives a phrase a clip of its own (a
    check rendered at that phrase's length), stored with its own length; the others get
    ``files``. Raises ClipsRefused for a file that cannot be read or padded, and ImportRefused
    when a phrase's clips are fixed (:mod:`evaluation.models.live`) and would have to grow to the
    check's size; then nothing is stored."""
    per_phrase = per_phrase or {}
    problems, probes = [], {}
    for where, clip_files in [("", files)] + [(f"phrase {pk} ", f) for pk, f in per_phrase.items()]:
        for kind, path in clip_files.items():
            try:
                if kind in rules.VIDEO_KINDS:
                    probes[(where, kind)] = probe_clip(path)
                padding.check(path)
            except ValueError as error:
                problems.append(f"{where}{kind}: {error}")
    if problems:
        raise ClipsRefused(problems)
    frame_count, duration_s = probes[("", "mp4")]
    with _storing() as store, transaction.atomic():
        locked = Experiment.objects.select_for_update().get(pk=experiment.pk)
        check = AttentionCheck(
            experiment=locked,
            instructed_score=instructed_score,
            duration_s=duration_s,
            frame_count=frame_count,
        )
        for kind, path in files.items():  # the check's own copy, never served, for new phrases
            getattr(check, kind).name = store.save(
                path, f"stimuli/{ordering.new_token()}{SUFFIXES[kind]}"
            )
        check.save()
        fixed = live.fixed_phrase_ids(locked)
        for phrase in locked.phrases.filter(stimuli__isnull=False).distinct():
            clip = AttentionClip(attention_check=check, phrase=phrase)
            if phrase.pk in per_phrase:
                own = probes[(f"phrase {phrase.pk} ", "mp4")]
                clip.own_frame_count, clip.own_duration_s = own
            kept = list(phrase.stimuli.all()) + list(phrase.attention_clips.all())
            grows = None
            if phrase.pk in fixed:
                grows = live.growth_refusal(locked, phrase.key, "the check's clip")
            store.pad([(clip, per_phrase.get(phrase.pk, files))], kept, refuse_growth=grows)
        return check


@contextmanager
def _storing():
    """A :class:`_Store` whose saved files are removed if the block fails."""
    with tempfile.TemporaryDirectory(prefix="store-") as folder:
        store = _Store(Path(folder))
        try:
            yield store
        except BaseException:
            for name in store.saved:
                default_storage.delete(name)
            raise


class _Store:
    """Copies files into storage for one transaction, remembering what it saved."""

    def __init__(self, folder: Path):
        self.folder = folder  # scratch space for padded copies
        self.saved: list[str] = []  # storage names written, removed if the transaction fails

    def phrases(self, experiment: Experiment, specs: Sequence[PhraseSpec], probes: Probes) -> None:
        conditions = {c.name: c for c in experiment.conditions.all()}
        checks = list(experiment.attention_checks.all())
        problems = []
        for i, spec in enumerate(specs):
            phrase = self._phrase(experiment, spec)
            stored = {s.condition.name: s for s in phrase.stimuli.select_related("condition")}
            new_names = {s.condition for s in spec.stimuli}
            frames = {
                f"{name}.mp4": s.frame_count for name, s in stored.items() if name not in new_names
            }
            frames |= {f"{c}.{k}": probes[(j, c, k)][0] for (j, c, k) in probes if j == i}
            if problem := rules.length_problem(frames):
                problems.append(f"phrase {spec.key!r}: {problem}")
                continue
            new = []
            for stimulus_spec in spec.stimuli:
                name = stimulus_spec.condition
                stimulus = stored.get(name) or Stimulus(phrase=phrase, condition=conditions[name])
                self.retire([f.name for f in (stimulus.mp4, stimulus.webm, stimulus.poster) if f])
                for kind in SUFFIXES:
                    getattr(stimulus, kind).name = ""
                stimulus.frame_count, stimulus.duration_s = probes[(i, name, "mp4")]
                files = {
                    k: getattr(stimulus_spec, k) for k in SUFFIXES if getattr(stimulus_spec, k)
                }
                new.append((stimulus, files))
            clips = {c.attention_check_id: c for c in phrase.attention_clips.all()}
            for check in checks:  # a phrase new to the experiment gets each check's clip
                if check.pk not in clips:
                    own = {k: getattr(check, k) for k in SUFFIXES if getattr(check, k)}
                    new.append((AttentionClip(attention_check=check, phrase=phrase), own))
            kept = [s for name, s in stored.items() if name not in new_names] + list(clips.values())
            self.pad(new, kept)
        if problems:
            raise ClipsRefused(problems)

    def pad(self, new: list[tuple], kept: list, refuse_growth: str | None = None) -> None:
        """Pad the files of ``new`` (``(row, {kind: a path, or a stored file})``) with the stored
        files of ``kept`` (rows of one phrase that stay) to one size per kind; store the new files
        on their rows, store anew each kept file that had to grow, and save the rows.

        With ``refuse_growth`` (the kept rows are fixed: :mod:`evaluation.models.live`), a kept
        file that would have to grow raises ImportRefused with that message instead."""
        groups: dict[str, list[Path]] = {}
        planned = []  # (row, kind, padded copy, its stored size or None for a new file)
        for row, files in new:
            for kind, source in files.items():
                copy = self._scratch(kind)
                if isinstance(source, Path):
                    shutil.copyfile(source, copy)
                else:
                    self._fetch(source.name, copy)
                groups.setdefault(kind, []).append(copy)
                planned.append((row, kind, copy, None))
        for row in kept:
            for kind in SUFFIXES:
                field = getattr(row, kind)
                if field and kind in groups:
                    copy = self._scratch(kind)
                    self._fetch(field.name, copy)
                    groups[kind].append(copy)
                    planned.append((row, kind, copy, copy.stat().st_size))
        for group in groups.values():
            padding.equalise_sizes(group)
        if refuse_growth and any(
            size is not None and copy.stat().st_size != size for _, _, copy, size in planned
        ):
            raise ImportRefused(refuse_growth)
        changed: dict[int, tuple] = {}
        for row, kind, copy, size in planned:
            if size is not None and copy.stat().st_size == size:
                continue
            field = getattr(row, kind)
            if size is not None:
                self.retire([field.name])
            # A stored file's name is its row's token; a regrown file gets storage's next name.
            field.name = self.save(copy, f"stimuli/{row.token}{SUFFIXES[kind]}")
            changed.setdefault(id(row), (row, size is None, []))[2].append(kind)
        for row, _files in new:
            row.save()
        for row, is_new, kinds in changed.values():
            if not is_new:
                row.save(update_fields=kinds)

    def _phrase(self, experiment: Experiment, spec: PhraseSpec) -> Phrase:
        phrase, created = Phrase.objects.get_or_create(
            experiment=experiment,
            key=spec.key,
            defaults={"text": spec.text, "timings": spec.timings},
        )
        if not created and (spec.text or spec.timings):
            phrase.text = spec.text or phrase.text
            phrase.timings = spec.timings or phrase.timings
            phrase.save(update_fields=["text", "timings"])
        if spec.audio:
            self.retire([phrase.audio.name] if phrase.audio else [])
            phrase.audio.name = self.save(spec.audio, f"audio/{ordering.new_token()}.wav")
            phrase.save(update_fields=["audio"])
        return phrase

    def _scratch(self, kind: str) -> Path:
        return self.folder / f"{len(list(self.folder.iterdir()))}{SUFFIXES[kind]}"

    @staticmethod
    def _fetch(name: str, copy: Path) -> None:
        with default_storage.open(name, "rb") as source, open(copy, "wb") as out:
            shutil.copyfileobj(source, out)

    def save(self, source: Path, name: str) -> str:
        with open(source, "rb") as handle:
            stored = default_storage.save(name, File(handle))
        self.saved.append(stored)
        return stored

    @staticmethod
    def retire(names: list[str]) -> None:
        """Remove ``names`` from storage once the transaction has committed."""
        names = [name for name in names if name]
        if names:
            transaction.on_commit(lambda: [default_storage.delete(name) for name in names])
