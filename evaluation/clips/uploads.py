"""Finished clips uploaded through the admin: one clip, or a ZIP with a manifest or a CSV.

Everything is checked before anything is stored, and every problem is reported, each with the
file (and ZIP member) it is in: :class:`UploadRejected` carries them all. What passes is stored
by :func:`evaluation.clips.store.store_phrases`, the one storing path (padding included).

The checks, from each file's content, never its name:

- a clip is a video ffmpeg decodes (``renderer.video.probe_video``), H.264 for an MP4 and VP9 for
  a WebM, with a container that can be padded (``renderer.padding``); a poster is a PNG;
- its frame size, frame rate and whether it has audio are those of the experiment's stored
  clips, or, for an experiment with none yet, of the first clip of the upload;
- the clips of a phrase, stored and new, MP4 and WebM, differ by at most one frame;
- a ZIP names no path outside itself (no ``..``, absolute paths, drives or links), holds at most
  ``STIMULUS_UPLOAD_MAX_FILES`` files and unpacks to at most ``STIMULUS_UPLOAD_MAX_BYTES``, the
  limit of any upload; each phrase it names ends with a clip for every condition;
- conditions are the experiment's own; a phrase not yet in it needs its text;
- once anyone has answered, a phrase in participants' pages keeps its clips; new phrases may
  still come in (:mod:`evaluation.models.live`).
"""

import os
import posixpath
import shutil
import tempfile
import zipfile
import zlib
from dataclasses import dataclass, field
from pathlib import Path, PurePosixPath

from PIL import Image

from django.conf import settings
from django.core.files.storage import default_storage
from django.core.files.uploadhandler import FileUploadHandler, StopUpload

from evaluation import actions
from evaluation.clips import rules, store, tables
from evaluation.designs import DESIGNS
from evaluation.models import Experiment, Phrase, Stimulus, live
from renderer import padding
from renderer.video import VideoInfo, probe_video
from stimuli.manifest import (
    ManifestError,
    ManifestSpec,
    PhraseSpec,
    StimulusSpec,
    manifest_dict,
    read_manifest,
)

VIDEO_CODECS = {"mp4": "h264", "webm": "vp9"}
CODEC_NAMES = {"h264": "H.264", "vp9": "VP9"}
KIND_NAMES = {"mp4": "MP4", "webm": "WebM", "poster": "poster"}
WITH_ARTICLE = {"mp4": "an MP4", "webm": "a WebM", "poster": "a poster"}
CSV_REQUIRED = ("phrase", "condition", "file")
CSV_OPTIONAL = ("text", "webm", "poster")
MAX_KEY_LENGTH = Phrase._meta.get_field("key").max_length
SEP = " › "  # between a ZIP and its member in a problem's place
_CHUNK = 1 << 20


class UploadRejected(Exception):
    """Nothing was stored; ``problems`` lists every problem as ``"where: what is wrong"``."""

    def __init__(self, problems: list[str]):
        self.problems = problems
        super().__init__(f"{len(problems)} problem(s)\n" + "\n".join(problems))


@dataclass(frozen=True)
class Stored:
    """What an upload stored."""

    phrases: list[str]  # keys of the phrases that got clips
    clips: int  # stimuli added or replaced


@dataclass
class _File:
    path: Path  # a scratch copy whose suffix is its kind's
    where: str  # the upload's name for it, for problems


@dataclass
class _Phrase:
    text: str = ""
    timings: list = field(default_factory=list)
    audio: Path | None = None
    clips: dict[str, dict[str, _File]] = field(default_factory=dict)  # condition -> kind -> file


class _Upload:
    """The problems of one upload and the phrases it would store, in a scratch folder."""

    def __init__(self, experiment: Experiment, folder: Path):
        self.experiment = experiment
        self.folder = folder
        self.problems: list[str] = []
        self.phrases: dict[str, _Phrase] = {}
        self.conditions = dict(experiment.conditions.values_list("name", "role"))
        self.phrase_keys = set(experiment.phrases.values_list("key", flat=True))

    def problem(self, where: str, message: str) -> None:
        self.problems.append(f"{where}: {message}")

    def scratch(self, source, kind: str) -> Path:
        """A copy of ``source`` (a path or an uploaded file) named for ``kind``'s suffix."""
        count = sum(1 for _ in self.folder.glob("file-*"))
        copy = self.folder / f"file-{count}{rules.SUFFIXES[kind]}"
        if isinstance(source, Path):
            try:
                os.link(source, copy)  # unpacked files are only read from here on
            except OSError:
                shutil.copyfile(source, copy)
        else:
            with open(copy, "wb") as out:
                for chunk in source.chunks():
                    out.write(chunk)
        return copy

    def add(self, key: str, text: str, condition: str, files: dict[str, _File], where: str) -> None:
        """Plan ``files`` (kind -> file) as the clip of ``condition`` for phrase ``key``."""
        if "\x00" in key + text or len(key) > MAX_KEY_LENGTH:
            self.problem(
                where, f"a phrase key of 1 to {MAX_KEY_LENGTH} characters, and no NUL bytes"
            )
            return
        if condition not in self.conditions:
            known = ", ".join(repr(name) for name in self.conditions) or "none yet"
            self.problem(where, f"unknown condition {condition!r} (the experiment's: {known})")
            return
        if key not in self.phrase_keys and key not in self.phrases and not text:
            self.problem(
                where, f"unknown phrase {key!r}: give its text to add it to the experiment"
            )
            return
        phrase = self.phrases.setdefault(key, _Phrase())
        if text and phrase.text and text != phrase.text:
            self.problem(where, f"another text for phrase {key!r} than an earlier row gives")
            return
        phrase.text = phrase.text or text
        if condition in phrase.clips:
            self.problem(where, f"a second clip for phrase {key!r} and condition {condition!r}")
            return
        phrase.clips[condition] = files

    def check(self, *, complete_phrases: bool) -> None:
        """Check every planned file and phrase, adding a problem for each fault found."""
        if refused := live.refusal(self.experiment, self.phrases):
            self.problems[:] = [f"{self.experiment.title}: {refused}"]
            return
        infos = {}
        for phrase in self.phrases.values():
            for files in phrase.clips.values():
                for kind, file in files.items():
                    if file.where not in infos:  # one file may serve several rows: check it once
                        infos[file.where] = self._check_file(file, kind)
        reference = self._reference(infos)
        if reference is not None:
            for where, info in infos.items():
                if info is not None:
                    self._check_format(where, info, *reference)
        stored = self._stored_frames()
        for key, phrase in self.phrases.items():
            self._check_lengths(key, phrase, infos, stored.get(key, {}))
            if complete_phrases:
                have = set(stored.get(key, {})) | set(phrase.clips)
                missing = [name for name in self.conditions if name not in have]
                if missing:
                    names = ", ".join(repr(name) for name in missing)
                    self.problem(f"phrase {key!r}", f"no clip for condition {names}")

    def _check_file(self, file: _File, kind: str) -> VideoInfo | None:
        size = file.path.stat().st_size
        if size == 0:
            self.problem(file.where, "the file is empty")
            return None
        if kind == "poster":
            try:
                with Image.open(file.path) as image:
                    image_format = image.format
                    image.verify()
            except Exception:  # Pillow raises many kinds for a file that is not an image
                self.problem(file.where, "not an image (a poster must be a PNG)")
                return None
            if image_format != "PNG":
                self.problem(file.where, f"a {image_format} image; a poster must be a PNG")
                return None
        else:
            try:
                info = probe_video(file.path)
            except ValueError:
                self.problem(
                    file.where, f"not a video (ffmpeg cannot decode it as {KIND_NAMES[kind]})"
                )
                return None
            expected = VIDEO_CODECS[kind]
            if info.video_codec != expected:
                self.problem(
                    file.where,
                    f"the video is {CODEC_NAMES.get(info.video_codec, info.video_codec)}; "
                    f"{WITH_ARTICLE[kind]} clip must be {CODEC_NAMES[expected]}",
                )
                return None
            if info.n_frames < 1:
                self.problem(file.where, "the video has no frames")
                return None
        try:
            padding.check(file.path)
        except ValueError:
            container = "a PNG" if kind == "poster" else f"{WITH_ARTICLE[kind]} file"
            self.problem(
                file.where, f"not {container} that can be padded (truncated or another format)"
            )
            return None
        return None if kind == "poster" else info

    def _reference(self, infos: dict[str, VideoInfo | None]):
        """``(info, what it is)``: the format every clip must have, or None when none is known."""
        stored = (
            Stimulus.objects.filter(phrase__experiment=self.experiment)
            .exclude(mp4="")
            .order_by("pk")
            .first()
        )
        if stored is not None:
            copy = self.folder / "stored-reference.mp4"
            try:
                with default_storage.open(stored.mp4.name, "rb") as source, open(copy, "wb") as out:
                    shutil.copyfileobj(source, out)
                return probe_video(copy), "the experiment's stored clips"
            except (OSError, ValueError):
                pass  # a stored file gone missing: judge the upload by its own first clip
        for where, info in infos.items():
            if info is not None:
                return info, where
        return None

    def _check_format(self, where: str, info: VideoInfo, reference: VideoInfo, source: str) -> None:
        if (info.width, info.height) != (reference.width, reference.height):
            self.problem(
                where,
                f"frame size {info.width}x{info.height}, but {reference.width}x{reference.height} "
                f"as {source}",
            )
        if abs(info.fps - reference.fps) > 0.01:
            self.problem(
                where, f"{info.fps:g} frames per second, but {reference.fps:g} as {source}"
            )
        if (info.audio_codec is None) != (reference.audio_codec is None):
            has = "has no audio" if info.audio_codec is None else "has audio"
            other = "have audio" if reference.audio_codec is not None else "have none"
            self.problem(where, f"it {has}, and {source} {other}")

    def _stored_frames(self) -> dict[str, dict[str, int]]:
        """``{phrase key: {condition: frames}}`` of the stored clips this upload keeps."""
        result: dict[str, dict[str, int]] = {}
        rows = Stimulus.objects.filter(
            phrase__experiment=self.experiment, phrase__key__in=list(self.phrases)
        ).values_list("phrase__key", "condition__name", "frame_count")
        for key, condition, frames in rows:
            if condition not in self.phrases[key].clips:
                result.setdefault(key, {})[condition] = frames
        return result

    def _check_lengths(self, key, phrase: _Phrase, infos, stored: dict[str, int]) -> None:
        frames = {f"the stored clip of {name!r}": n for name, n in stored.items()}
        for files in phrase.clips.values():
            for kind in rules.VIDEO_KINDS:
                info = infos.get(files[kind].where) if kind in files else None
                if info is not None:
                    frames[files[kind].where] = info.n_frames
        if problem := rules.length_problem(frames):
            self.problem(f"phrase {key!r}", problem)

    def store(self) -> Stored:
        """Store the checked phrases (UploadRejected if any problem was found)."""
        if self.problems:
            raise UploadRejected(self.problems)
        specs, probes = [], {}
        for i, (key, phrase) in enumerate(self.phrases.items()):
            stimuli = []
            for condition, files in phrase.clips.items():
                paths = {kind: file.path for kind, file in files.items()}
                stimuli.append(StimulusSpec(condition=condition, **paths))
                probes[(i, condition, "mp4")] = store.probe_clip(paths["mp4"])
            specs.append(PhraseSpec(key, phrase.text, phrase.timings, phrase.audio, stimuli))
        try:
            store.store_phrases(self.experiment, specs, probes)
        except store.ImportRefused as error:
            raise UploadRejected([f"{self.experiment.title}: {error}"]) from None
        except store.ClipsRefused as error:  # a stored clip changed since the checks ran
            raise UploadRejected(error.problems) from None
        return Stored(phrases=list(self.phrases), clips=sum(len(s.stimuli) for s in specs))


def max_bytes() -> int:
    return settings.STIMULUS_UPLOAD_MAX_BYTES


class UploadLimitHandler(FileUploadHandler):
    """The first of ``FILE_UPLOAD_HANDLERS``: it stops reading a request's files once they pass
    ``STIMULUS_UPLOAD_MAX_BYTES``, so an oversize upload never fills the disk, and sets
    ``request.upload_over_limit`` for the view to say so (the rest of the body is discarded)."""

    def __init__(self, request=None):
        super().__init__(request)
        self.received = 0

    def receive_data_chunk(self, raw_data, start):
        self.received += len(raw_data)
        if self.received > max_bytes():
            if self.request is not None:
                self.request.upload_over_limit = True
            raise StopUpload(connection_reset=False)
        return raw_data

    def file_complete(self, file_size):
        return None  # the next handler makes the file


def upload_clip(
    experiment: Experiment, phrase: str, condition: str, files: dict, text: str = ""
) -> Stored:
    """Store one clip of ``condition`` for phrase ``phrase`` (a key; a new one needs ``text``).

    ``files`` maps ``mp4`` (required), ``webm`` and ``poster`` to uploaded files (objects with
    ``name``, ``size`` and ``chunks()``, as Django's). Raises UploadRejected listing every problem;
    then nothing is stored.
    """
    with tempfile.TemporaryDirectory(prefix="upload-") as folder:
        upload = _Upload(experiment, Path(folder))
        total = sum(f.size for f in files.values())
        if total > max_bytes():
            upload.problem(
                ", ".join(f.name for f in files.values()),
                f"{format_size(total)} in all, over the upload limit of {format_size(max_bytes())}",
            )
            raise UploadRejected(upload.problems)
        planned = {
            kind: _File(upload.scratch(f, kind), f"{f.name} ({KIND_NAMES[kind]})")
            for kind, f in files.items()
        }
        upload.add(phrase, text, condition, planned, planned["mp4"].where)
        upload.check(complete_phrases=False)
        return upload.store()


def upload_zip(experiment: Experiment, archive) -> Stored:
    """Store the clips of a ZIP holding a ``manifest.json`` (the format of ``stimuli.manifest``)
    or a CSV with the columns ``phrase,condition,file`` (and optionally ``text``, ``webm``,
    ``poster``), file paths relative to the index file. ``archive`` is an uploaded file.

    Every phrase the ZIP names must end with a clip for every condition. Raises UploadRejected
    listing every problem; then nothing is stored.
    """
    with tempfile.TemporaryDirectory(prefix="upload-") as folder:
        upload = _Upload(experiment, Path(folder))
        if archive.size > max_bytes():
            upload.problem(
                archive.name,
                f"{format_size(archive.size)}, over the upload limit of {format_size(max_bytes())}",
            )
            raise UploadRejected(upload.problems)
        archive_path = Path(folder) / "upload.zip"
        with open(archive_path, "wb") as out:
            for chunk in archive.chunks():
                out.write(chunk)
        members = _unpack(upload, archive_path, archive.name, Path(folder) / "zip")
        if members is None:
            raise UploadRejected(upload.problems)
        index = _index_file(upload, archive.name, members)
        if index is not None and index.endswith(".csv"):
            _plan_csv(upload, archive.name, members, index)
        elif index is not None:
            _plan_manifest(upload, archive.name, Path(folder) / "zip", index)
        if not upload.problems and not upload.phrases:
            upload.problem(archive.name, "it names no clips")
        upload.check(complete_phrases=True)
        return upload.store()


def _unpack(upload: _Upload, archive: Path, name: str, folder: Path) -> dict[str, Path] | None:
    """Extract the ZIP's files into ``folder``: ``{member name: path}``, or None when the ZIP is
    refused as a whole (not a ZIP, too many files, too large). Unsafe members are reported and
    skipped. Sizes are counted as the data is unpacked, not taken from the ZIP's say-so."""
    try:
        zipped = zipfile.ZipFile(archive)
    except (zipfile.BadZipFile, OSError):
        upload.problem(name, "not a ZIP file")
        return None
    with zipped:
        infos = [
            info for info in zipped.infolist() if not info.is_dir() and not _ignored(info.filename)
        ]
        limit, files = max_bytes(), settings.STIMULUS_UPLOAD_MAX_FILES
        if len(infos) > files:
            upload.problem(name, f"{len(infos)} files, over the limit of {files}")
            return None
        declared = sum(info.file_size for info in infos)
        if declared > limit:
            upload.problem(
                name,
                f"unpacks to {format_size(declared)}, over the upload limit of {format_size(limit)}",
            )
            return None
        members, budget = {}, limit
        for info in infos:
            where = f"{name}{SEP}{info.filename}"
            member = _safe_member(info.filename)
            if member is None:
                upload.problem(
                    where, "a path outside the ZIP (absolute, '..' or a drive); not unpacked"
                )
                continue
            if (info.external_attr >> 16) & 0o170000 == 0o120000:
                upload.problem(where, "a symbolic link; not unpacked")
                continue
            if info.flag_bits & 0x1:
                upload.problem(where, "encrypted; not unpacked")
                continue
            if member in members:
                upload.problem(where, "a second member of this name")
                continue
            target = folder / member
            target.parent.mkdir(parents=True, exist_ok=True)
            try:
                written = _extract(zipped, info, target, min(budget, info.file_size))
            except _TooLarge:
                upload.problem(where, "unpacks to more than the ZIP declares; not unpacked")
                return None
            except (zipfile.BadZipFile, zlib.error, NotImplementedError, EOFError, OSError):
                upload.problem(where, "cannot be unpacked (damaged, or an unsupported compression)")
                continue
            budget -= written
            members[member] = target
    return members


class _TooLarge(Exception):
    pass


def _extract(zipped: zipfile.ZipFile, info: zipfile.ZipInfo, target: Path, limit: int) -> int:
    written = 0
    with zipped.open(info) as source, open(target, "wb") as out:
        while chunk := source.read(_CHUNK):
            written += len(chunk)
            if written > limit:
                raise _TooLarge
            out.write(chunk)
    return written


def _ignored(name: str) -> bool:
    """Files that archivers add by themselves (macOS resource forks and folder settings)."""
    parts = name.split("/")
    return parts[0] == "__MACOSX" or parts[-1] in {".DS_Store", "Thumbs.db"}


def _safe_member(name: str) -> str | None:
    """The member's path when it stays inside the ZIP's folder, else None."""
    if "\\" in name or "\x00" in name or name.startswith("/") or ":" in name:
        return None
    parts = PurePosixPath(name).parts
    if not parts or any(part in {"..", "."} for part in parts):
        return None
    return "/".join(parts)


def _index_file(upload: _Upload, name: str, members: dict[str, Path]) -> str | None:
    """The member that lists the clips: a manifest.json or one .csv, at the top or one folder down."""
    shallow = [m for m in members if m.count("/") <= 1]
    found = [m for m in shallow if posixpath.basename(m) == "manifest.json"]
    found += [m for m in shallow if m.lower().endswith(".csv")]
    if len(found) == 1:
        return found[0]
    if not found:
        upload.problem(
            name, "no manifest.json and no .csv listing the clips (phrase,condition,file)"
        )
    else:
        upload.problem(name, f"{len(found)} index files ({', '.join(found)}); put one in the ZIP")
    return None


def _plan_manifest(upload: _Upload, name: str, folder: Path, index: str) -> None:
    where = f"{name}{SEP}{index}"
    try:
        spec = read_manifest(folder / index, designs=DESIGNS)
    except ManifestError as error:
        for problem in error.problems:
            upload.problems.append(f"{where}: {problem}")
        return
    except RecursionError:
        upload.problem(where, "nested too deeply to read")
        return
    for condition, role in spec.conditions:
        if condition in upload.conditions and upload.conditions[condition] != role:
            upload.problem(
                where,
                f"condition {condition!r} has the role {role!r}, the experiment's "
                f"{upload.conditions[condition]!r}",
            )
    root = folder.resolve()
    for i, phrase in enumerate(spec.phrases):
        files_of = {}
        for stimulus in phrase.stimuli:
            files = {}
            for kind in rules.SUFFIXES:
                path = getattr(stimulus, kind)
                if path is None:
                    continue
                if not path.resolve().is_relative_to(root):
                    upload.problem(
                        where,
                        f"phrases[{i}].stimuli.{stimulus.condition}.{kind}: a file outside the ZIP",
                    )
                    continue
                member = path.resolve().relative_to(root).as_posix()
                files[kind] = _File(upload.scratch(path, kind), f"{name}{SEP}{member}")
            if "mp4" in files:
                files_of[stimulus.condition] = files
        for condition, files in files_of.items():
            upload.add(phrase.key, phrase.text, condition, files, f"{where}: phrases[{i}]")
        if phrase.key in upload.phrases:
            upload.phrases[phrase.key].timings = phrase.timings
            audio = phrase.audio
            if audio is not None and not audio.resolve().is_relative_to(root):
                upload.problem(where, f"phrases[{i}].audio: a file outside the ZIP")
            elif audio is not None:
                upload.phrases[phrase.key].audio = audio


def _plan_csv(upload: _Upload, name: str, members: dict[str, Path], index: str) -> None:
    where = f"{name}{SEP}{index}"
    table = tables.read_table(members[index].read_bytes(), where, CSV_REQUIRED, CSV_OPTIONAL)
    upload.problems += table.problems
    folder = posixpath.dirname(index)
    for row in table.rows:
        line, values = f"{where}, line {row.line}", row.values
        files = {}
        for kind, column in (("mp4", "file"), ("webm", "webm"), ("poster", "poster")):
            value = values[column]
            if not value:
                continue
            member = posixpath.normpath(posixpath.join(folder, value))
            if member not in members:
                upload.problem(line, f"{column} {value!r} is not in the ZIP")
                continue
            files[kind] = _File(upload.scratch(members[member], kind), f"{name}{SEP}{member}")
        if "mp4" in files:
            upload.add(values["phrase"], values["text"], values["condition"], files, line)


# The experiment's settings a manifest holds (evaluation.actions.SETTINGS less the app's own).
MANIFEST_SETTINGS = (
    "title", "design", "instructions", "scale", "slider_start", "completion_url",
)  # fmt: skip
EXAMPLE_PHRASES = (
    ("greeting", "Hello, how are you today?"),
    ("weather", "It looks like rain again."),
)


def examples(experiment: Experiment) -> dict[str, str]:
    """An example ``clips.csv`` and ``manifest.json`` for a ZIP of ``experiment``'s clips: two
    phrases, a clip of each of its conditions (MP4, WebM and poster), the files in a folder per
    phrase. The upload page shows them and offers them as downloads; a ZIP laid out as either
    one says stores (tests/evaluation/admin/test_upload_page.py)."""
    import csv
    import io
    import json

    conditions = list(experiment.conditions.values_list("name", "role"))

    def files(key: str, condition: str) -> dict[str, str]:
        return {k: f"{key}/{condition}{suffix}" for k, suffix in rules.SUFFIXES.items()}

    table = io.StringIO()
    writer = csv.writer(table, lineterminator="\n")
    writer.writerow([*CSV_REQUIRED, *CSV_OPTIONAL])
    for key, text in EXAMPLE_PHRASES:
        for condition, _role in conditions:
            named = files(key, condition)
            writer.writerow([key, condition, named["mp4"], text, named["webm"], named["poster"]])
    settings = actions.settings_of(experiment)  # as a manifest makes them: design included
    twins = experiment.conditions.filter(matched__isnull=False).select_related("matched")
    spec = ManifestSpec(
        slug=experiment.slug,
        **{name: settings[name] for name in MANIFEST_SETTINGS},
        phrases_per_participant=min(experiment.phrases_per_participant, len(EXAMPLE_PHRASES)),
        conditions=conditions,
        mismatched_of={twin.name: twin.matched.name for twin in twins},
        phrases=[
            PhraseSpec(
                key,
                text,
                timings=[],
                audio=None,
                stimuli=[
                    StimulusSpec(c, **{k: Path(v) for k, v in files(key, c).items()})
                    for c, _role in conditions
                ],
            )
            for key, text in EXAMPLE_PHRASES
        ],
    )
    manifest = json.dumps(manifest_dict(spec, Path.cwd()), indent=2, ensure_ascii=False) + "\n"
    return {"clips.csv": table.getvalue(), "manifest.json": manifest}


def format_size(n_bytes: int) -> str:
    return f"{n_bytes / 1024 / 1024:.1f} MiB" if n_bytes >= 1024 * 1024 else f"{n_bytes} bytes"
