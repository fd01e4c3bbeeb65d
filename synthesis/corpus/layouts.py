"""Where a folder of recordings keeps each take's files: the layouts of published corpora.

A :class:`Take` names one recording's files by kind (``motion``, ``timings``, ``transcript``,
``audio``), its speaker and style. :func:`find_takes` reads a folder in one of :data:`LAYOUTS`,
or detects which (``auto``, :func:`detect_layout`):

- ``beat2``: BEAT2, ``<corpus>/smplxflame_30/<take>.npz`` (SMPL-X), ``<corpus>/textgrid/
  <take>.TextGrid``, ``<corpus>/wave16k/<take>.wav``; the speaker from the name
  (``2_scott_0_1_1`` is scott's). Detected by a folder named ``smplxflame_*``.
- ``genea``: GENEA 2022 / 2023 (Talking With Hands), ``<split>/[<role>/]bvh/<take>.bvh`` with
  ``tsv/<take>.tsv`` and ``wav/<take>.wav`` beside ``bvh/``; the speaker is the role folder
  (``main-agent``, ``interloctr``), ``unknown`` without one. Detected by ``bvh/`` and ``tsv/``
  folders side by side.
- ``zeggs``: ZEGGS, ``<take>.bvh`` + ``<take>.wav``; no word timings ship with it, so the words
  come from a ``<take>.txt`` transcript through the forced aligner (or from a timing file beside
  the take); the style from the name (``001_Neutral_0_x_1_0`` is Neutral). A mirrored take
  (``001_Neutral_0_mirror_x_1_0``) is the same recording: it uses the original's WAV and
  transcript when it has none of its own, and shares its split. Detected by BVH files named
  that way.
- ``plain``: files matched by stem in each folder (``take01.bvh`` + ``take01.TextGrid`` +
  ``take01.wav``); the folder is the speaker.

A ``speakers.csv`` in the root overrides any layout's speakers (the importer reads it).
"""

import re
from dataclasses import dataclass, field
from pathlib import Path

LAYOUTS = ("auto", "beat2", "genea", "zeggs", "plain")
"""The layouts ``corpus import --layout`` accepts; ``auto`` detects one of the others."""

MOTION_SUFFIXES = (".bvh", ".npz")
TIMING_SUFFIXES = (".textgrid", ".tsv", ".csv", ".json", ".txt")
AUDIO_SUFFIXES = (".wav",)

BEAT2_MOTION_FOLDER = re.compile(r"^smplxflame_\d+$", re.IGNORECASE)
BEAT2_NAME = re.compile(r"^(\d+)_([A-Za-z]+)_")  # 2_scott_0_1_1: speaker 2, scott
GENEA_ROLES = ("main-agent", "interloctr", "interlocutor")
ZEGGS_NAME = re.compile(r"^\d{3}_([A-Za-z]+)_\d+(?:_mirror)?_x_\d+_\d+$")  # 001_Neutral_0_x_1_0

UNKNOWN = "unknown"


@dataclass
class Take:
    """One recording: its files by kind, and who speaks in it in what style."""

    label: str  # where it is under the source, without suffix: "alice/take01"
    stem: str  # the file name without suffix (what speakers.csv names)
    files: dict[str, Path]  # "motion", "timings", "transcript", "audio" -> path
    speaker: str = UNKNOWN
    style: str = UNKNOWN
    expected: dict[str, str] = field(default_factory=dict)  # kind -> where the layout looks
    conflicts: list[Path] = field(default_factory=list)  # files of a kind already taken
    recording: str | None = None  # the label of the take this one copies (a mirror), if any


def _files(source: Path) -> list[Path]:
    return [p for p in sorted(source.rglob("*")) if p.is_file() and not p.name.startswith(".")]


def _label(source: Path, folder: Path, stem: str) -> str:
    return (folder / stem).relative_to(source).as_posix()


def _folder_speaker(source: Path, folder: Path) -> str:
    return folder.relative_to(source).as_posix() if folder != source else UNKNOWN


def _beside(folder: Path, stem: str, suffixes: tuple[str, ...]) -> Path | None:
    """The file ``stem`` + one of ``suffixes`` (any case) in ``folder``, the first that exists."""
    if not folder.is_dir():
        return None
    by_suffix = {p.suffix.lower(): p for p in folder.iterdir() if p.is_file() and p.stem == stem}
    return next((by_suffix[s] for s in suffixes if s in by_suffix), None)


def detect_layout(source: Path) -> tuple[str, str]:
    """The layout of ``source`` and why: ``beat2``, ``genea``, ``zeggs`` or ``plain``."""
    files = _files(source)
    beat2 = sorted({p.parent for p in files if BEAT2_MOTION_FOLDER.match(p.parent.name)})
    if beat2:
        return "beat2", f"found {beat2[0].relative_to(source).as_posix()}/"
    for folder in sorted({p.parent for p in files if p.parent.name.lower() == "bvh"}):
        if (folder.parent / "tsv").is_dir():
            where = folder.parent.relative_to(source).as_posix()
            return "genea", f"found bvh/ and tsv/ side by side in {where}/"
    bvh = [p for p in files if p.suffix.lower() == ".bvh"]
    zeggs = [p for p in bvh if ZEGGS_NAME.match(p.stem)]
    if zeggs and len(zeggs) * 2 >= len(bvh):
        return "zeggs", f"{len(zeggs)} of {len(bvh)} BVH files named as ZEGGS names them"
    return "plain", "no published layout recognised: files matched by stem in each folder"


def find_takes(source: Path, layout: str = "auto") -> tuple[str, str, list[Take]]:
    """The layout used, why, and the takes under ``source`` in it. Raises ValueError for an
    unknown layout."""
    if layout not in LAYOUTS:
        raise ValueError(f"layout must be one of {', '.join(LAYOUTS)}, got {layout!r}")
    reason = "asked for (--layout)"
    if layout == "auto":
        layout, reason = detect_layout(source)
    readers = {"beat2": _beat2, "genea": _genea, "zeggs": _zeggs, "plain": _plain}
    return layout, reason, readers[layout](source)


def _beat2(source: Path) -> list[Take]:
    takes = []
    for path in _files(source):
        if path.suffix.lower() != ".npz" or not BEAT2_MOTION_FOLDER.match(path.parent.name):
            continue
        corpus = path.parent.parent
        files = {"motion": path}
        expected = {
            "timings": f"textgrid/{path.stem}.TextGrid",
            "audio": f"wave16k/{path.stem}.wav",
        }
        if found := _beside(corpus / "textgrid", path.stem, (".textgrid",)):
            files["timings"] = found
        if found := _beside(corpus / "wave16k", path.stem, AUDIO_SUFFIXES):
            files["audio"] = found
        name = BEAT2_NAME.match(path.stem)
        speaker = name.group(2).lower() if name else UNKNOWN
        takes.append(
            Take(_label(source, corpus, path.stem), path.stem, files, speaker, UNKNOWN, expected)
        )
    return takes


def _genea(source: Path) -> list[Take]:
    takes = []
    for path in _files(source):
        if path.suffix.lower() != ".bvh" or path.parent.name.lower() != "bvh":
            continue
        take_folder = path.parent.parent  # trn/main-agent, or trn in GENEA 2022
        files = {"motion": path}
        expected = {"timings": f"tsv/{path.stem}.tsv", "audio": f"wav/{path.stem}.wav"}
        if found := _beside(take_folder / "tsv", path.stem, (".tsv",)):
            files["timings"] = found
        if found := _beside(take_folder / "wav", path.stem, AUDIO_SUFFIXES):
            files["audio"] = found
        role = take_folder.name.lower()
        speaker = role if role in GENEA_ROLES else UNKNOWN
        takes.append(
            Take(
                _label(source, take_folder, path.stem), path.stem, files, speaker, UNKNOWN, expected
            )
        )
    return takes


def _zeggs(source: Path) -> list[Take]:
    takes = []
    for path in _files(source):
        if path.suffix.lower() != ".bvh":
            continue
        original = path.stem.replace("_mirror_", "_")
        stems = (path.stem, original)  # a mirror's own files first, then the original's
        files = {"motion": path}
        wanted = {
            "timings": (".textgrid", ".tsv", ".csv", ".json"),
            "transcript": (".txt",),
            "audio": AUDIO_SUFFIXES,
        }
        for kind, suffixes in wanted.items():
            candidates = (_beside(path.parent, stem, suffixes) for stem in stems)
            if found := next((f for f in candidates if f is not None), None):
                files[kind] = found
        name = ZEGGS_NAME.match(path.stem)
        take = Take(
            _label(source, path.parent, path.stem),
            path.stem,
            files,
            _folder_speaker(source, path.parent),
            name.group(1) if name else UNKNOWN,
            {"transcript": f"{original}.txt"},
        )
        if original != path.stem:
            take.recording = _label(source, path.parent, original)
        takes.append(take)
    return takes


def _kind(suffix: str) -> str | None:
    if suffix in MOTION_SUFFIXES:
        return "motion"
    if suffix in TIMING_SUFFIXES:
        return "timings"
    if suffix in AUDIO_SUFFIXES:
        return "audio"
    return None


def _plain(source: Path) -> list[Take]:
    takes: dict[tuple[Path, str], Take] = {}
    for path in _files(source):
        if path.parent == source and path.name == "speakers.csv":
            continue
        kind = _kind(path.suffix.lower())
        if kind is None:
            continue
        key = (path.parent, path.stem)
        if key not in takes:
            label = _label(source, path.parent, path.stem)
            takes[key] = Take(label, path.stem, {}, _folder_speaker(source, path.parent))
        take = takes[key]
        if kind in take.files:
            take.conflicts.append(path)
        else:
            take.files[kind] = path
    return list(takes.values())
