"""Storing checked clips: probe them, pad them, copy them under opaque names.

Two ways in, one storing path: :func:`import_experiment` creates an experiment from a manifest
(``manage.py import_experiment``), :func:`add_phrases` adds or replaces clips of an existing one
(the admin's upload pages, ``evaluation.uploads``). Both pad every file of a phrase to one byte
size per kind, the phrase's files already stored included (``renderer.padding``), so that a
file's size, in ``Content-Length``, names no condition.

All or nothing: the database work runs in one transaction, and every file copied into storage is
removed again if anything fails; files that a change makes obsolete are removed only once it
has been committed.
"""

import shutil
import tempfile
from collections.abc import Sequence
from contextlib import contextmanager
from pathlib import Path

import imageio_ffmpeg

from django.core.files import File
from django.core.files.storage import default_storage
from django.db import transaction

from evaluation import ordering
from evaluation.models import Condition, Experiment, Phrase, Stimulus
from renderer import padding
from stimuli.manifest import ManifestError, ManifestSpec, PhraseSpec

# The stored suffix of each kind of file a stimulus has.
SUFFIXES = {"mp4": ".mp4", "webm": ".webm", "poster": ".png"}

# {(index of the phrase in the list stored, condition name, "mp4" or "webm"): (frames, seconds)}
Probes = dict[tuple[int, str, str], tuple[int, float]]


class ImportRefused(Exception):
    """The experiment cannot be stored (slug taken, responses exist); the message says why."""


def probe_clip(path: Path) -> tuple[int, float]:
    """``(frame_count, duration_s)`` of a video file, decoded by ffmpeg.

    Raises ValueError naming the file when ffmpeg cannot read it.
    """
    try:
        return imageio_ffmpeg.count_frames_and_secs(str(path))
    except (RuntimeError, OSError) as error:
        raise ValueError(f"ffmpeg cannot read {path}: {error}") from None


def probe_phrases(spec: ManifestSpec) -> Probes:
    """Probe every clip; ManifestError if one is unreadable or a phrase's clips differ by > 1 frame."""
    problems, probes = [], {}
    for i, phrase in enumerate(spec.phrases):
        counts = {}
        for stimulus in phrase.stimuli:
            for kind in ("mp4", "webm"):
                path = getattr(stimulus, kind)
                if path is None:
                    continue
                where = f"phrases[{i}].stimuli.{stimulus.condition}.{kind}"
                try:
                    probes[(i, stimulus.condition, kind)] = probe_clip(path)
                except ValueError as error:
                    problems.append(f"{where}: {error}")
                    continue
                counts[f"{stimulus.condition}.{kind}"] = probes[(i, stimulus.condition, kind)][0]
        if counts and max(counts.values()) - min(counts.values()) > 1:
            listing = ", ".join(f"{clip}={n}" for clip, n in counts.items())
            problems.append(
                f"phrases[{i}]: clips differ by more than one frame ({listing} frames); "
                "every clip of a phrase must have the same duration"
            )
    if problems:
        raise ManifestError("clip check", problems)
    return probes


def check_padding(phrases: Sequence[PhraseSpec]) -> None:
    """ManifestError naming each clip or poster whose structure cannot be padded."""
    problems = []
    for i, phrase in enumerate(phrases):
        for stimulus in phrase.stimuli:
            for kind in SUFFIXES:
                source = getattr(stimulus, kind)
                if source is None:
                    continue
                try:
                    padding.check(source)
                except ValueError as error:
                    problems.append(f"phrases[{i}].stimuli.{stimulus.condition}.{kind}: {error}")
    if problems:
        raise ManifestError("padding check", problems)


def import_experiment(spec: ManifestSpec, *, open_now: bool, replace: bool) -> Experiment:
    """Create the experiment described by ``spec`` (already checked by ``read_manifest``).

    The stored clips and posters are padded copies, one byte size per phrase and kind. Raises
    ManifestError for unreadable, mismatched or unpaddable files and ImportRefused when the slug
    exists (without ``replace``) or the existing experiment already has responses. On any error
    nothing is stored, in the database or in media storage.
    """
    probes = probe_phrases(spec)
    check_padding(spec.phrases)
    with _storing() as store:
        with transaction.atomic():
            experiment = _create(spec, open_now=open_now, replace=replace)
            store.phrases(experiment, spec.phrases, probes)
    return experiment


def add_phrases(experiment: Experiment, phrases: Sequence[PhraseSpec], probes: Probes) -> None:
    """Add the clips of ``phrases`` to ``experiment``, through the import's storing path.

    The files must be checked already (``evaluation.uploads`` does). A phrase key not yet in the
    experiment is created; for one that is, a non-empty text, timings or audio replaces the
    stored one, and a clip replaces that condition's stored clip (its token stays). Each touched
    phrase's files, old and new, are padded to one size per kind; a stored file that grows is
    stored anew and the old one removed after the commit. ``probes`` is keyed like
    :func:`probe_phrases`'s result. Raises ImportRefused, storing nothing, once the experiment
    has responses.
    """
    with _storing() as store:
        with transaction.atomic():
            locked = Experiment.objects.select_for_update().get(pk=experiment.pk)
            if locked.has_responses():
                raise ImportRefused(
                    f"experiment {locked.slug!r} already has responses; its stimuli cannot be "
                    "changed (make a new experiment instead)"
                )
            store.phrases(locked, phrases, probes)


def _create(spec: ManifestSpec, *, open_now: bool, replace: bool) -> Experiment:
    code = None
    existing = Experiment.objects.select_for_update().filter(slug=spec.slug).first()
    if existing is not None:
        if not replace:
            raise ImportRefused(
                f"an experiment with slug {spec.slug!r} exists; pass --replace to replace it"
            )
        if existing.has_responses():
            raise ImportRefused(
                f"experiment {spec.slug!r} already has responses; it cannot be replaced "
                "(close it and import under a new slug)"
            )
        # Keep the participant link of the replaced experiment working.
        code, old_files = existing.code, existing.media_names()
        existing.delete()
        transaction.on_commit(lambda: [default_storage.delete(name) for name in old_files])
    experiment = Experiment.objects.create(
        slug=spec.slug,
        code=code or ordering.new_token(),
        title=spec.title,
        instructions=spec.instructions,
        scale=spec.scale,
        slider_start=spec.slider_start,
        phrases_per_participant=spec.phrases_per_participant,
        completion_url=spec.completion_url,
        status=Experiment.Status.OPEN if open_now else Experiment.Status.DRAFT,
    )
    for name, role in spec.conditions:
        Condition.objects.create(experiment=experiment, name=name, role=role)
    return experiment


@contextmanager
def _storing():
    """A :class:`_Store` whose saved files are removed if the block fails."""
    with tempfile.TemporaryDirectory(prefix="import-") as folder:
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
        for i, spec in enumerate(specs):
            phrase = self._phrase(experiment, spec)
            stored = {s.condition.name: s for s in phrase.stimuli.select_related("condition")}
            new = [s.condition for s in spec.stimuli]
            copies = self._equalised(spec, [s for name, s in stored.items() if name not in new])
            for name in new:
                stimulus = stored.get(name) or Stimulus(phrase=phrase, condition=conditions[name])
                old_files = [f.name for f in (stimulus.mp4, stimulus.webm, stimulus.poster) if f]
                stimulus.frame_count, stimulus.duration_s = probes[(i, name, "mp4")]
                for kind in SUFFIXES:
                    source = copies.get((name, kind))
                    field = getattr(stimulus, kind)
                    field.name = self._copy(source, stimulus.token, kind) if source else ""
                stimulus.save()
                self._retire(old_files)
            for name, stimulus in stored.items():
                if name in new:
                    continue
                grown = {kind: copies[(name, kind)] for kind in SUFFIXES if (name, kind) in copies}
                for kind, copy in grown.items():
                    field = getattr(stimulus, kind)
                    self._retire([field.name])
                    field.name = self._copy(copy, stimulus.token, kind)
                if grown:
                    stimulus.save(update_fields=list(grown))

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
            self._retire([phrase.audio.name] if phrase.audio else [])
            phrase.audio.name = self._save(spec.audio, f"audio/{ordering.new_token()}.wav")
            phrase.save(update_fields=["audio"])
        return phrase

    def _equalised(self, spec: PhraseSpec, kept: list[Stimulus]) -> dict[tuple[str, str], Path]:
        """Padded copies, one size per kind, of the new files of ``spec`` and of the files of
        ``kept`` (the phrase's stored stimuli that stay). Returns ``{(condition, kind): copy}``
        for every new file, and for each kept file that had to grow."""
        copies, groups, stored = {}, {}, {}
        for stimulus_spec in spec.stimuli:
            for kind, suffix in SUFFIXES.items():
                source = getattr(stimulus_spec, kind)
                if source is not None:
                    copy = self._scratch(suffix)
                    shutil.copyfile(source, copy)
                    copies[(stimulus_spec.condition, kind)] = copy
                    groups.setdefault(kind, []).append(copy)
        for stimulus in kept:
            for kind, suffix in SUFFIXES.items():
                field = getattr(stimulus, kind)
                if field and kind in groups:
                    copy = self._scratch(suffix)
                    with default_storage.open(field.name, "rb") as source, open(copy, "wb") as out:
                        shutil.copyfileobj(source, out)
                    stored[(stimulus.condition.name, kind)] = (copy, copy.stat().st_size)
                    groups[kind].append(copy)
        for group in groups.values():
            padding.equalise_sizes(group)
        for key, (copy, size) in stored.items():
            if copy.stat().st_size != size:
                copies[key] = copy
        return copies

    def _scratch(self, suffix: str) -> Path:
        return self.folder / f"{len(list(self.folder.iterdir()))}{suffix}"

    def _copy(self, source: Path, token: str, kind: str) -> str:
        # A stored file's name is its stimulus's token; a regrown file gets storage's next name.
        return self._save(source, f"stimuli/{token}{SUFFIXES[kind]}")

    def _save(self, source: Path, name: str) -> str:
        with open(source, "rb") as handle:
            stored = default_storage.save(name, File(handle))
        self.saved.append(stored)
        return stored

    @staticmethod
    def _retire(names: list[str]) -> None:
        """Remove ``names`` from storage once the transaction has committed."""
        names = [name for name in names if name]
        if names:
            transaction.on_commit(lambda: [default_storage.delete(name) for name in names])
