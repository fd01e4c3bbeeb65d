"""The experiment manifest (JSON): the one owner of its format, which it writes and reads.

A manifest describes one experiment and every file it needs; ``manage.py import_experiment``
stores it. File paths are relative to the manifest's folder or absolute::

    {
      "slug": "my-experiment",           the experiment's name in URLs and commands (SLUG_PATTERN)
      "title": "Head Motion Survey",
      "design": "pairwise",              optional: a design's key (default: the app's default)
      "instructions": "...",             optional
      "score_bands": "study",            optional: a scale of stimuli.scales (default "study")
      "slider_start": 50,                optional: where each slider starts, 0-100 (default 50)
      "phrases_per_participant": 9,      1 to the number of phrases
      "completion_url": "https://...",   optional: the return link, "{code}" is the completion code
      "conditions": [{"name": "ground_truth", "role": "reference"}, ...],   1 to 26; ROLES
                                         a speech-appropriateness twin names its condition:
                                         {"name": "rnn_mismatched", "role": "system",
                                          "mismatched_of": "rnn"}
      "phrases": [{
        "key": "spk02-00001", "text": "...",
        "timings": [["word", start_s, end_s], ...],   in order, non-overlapping
        "audio": "spk02-00001.wav",      optional
        "stimuli": {"ground_truth": {"mp4": "...", "webm": "...", "poster": "....png"}, ...}
      }, ...],                           every phrase has a clip (at least an mp4) per condition
      "source": "..."                    optional: where the stimuli came from, for people
    }

No database here: ``read_manifest`` checks structure, names, roles, scales and that every file
exists, and ``write_manifest`` refuses to write what it would refuse; the importer
(``evaluation.clips.importing``) probes the clips and stores the experiment.
"""

import json
import os
import re
from collections.abc import Collection
from dataclasses import dataclass, field
from pathlib import Path

from stimuli.scales import SCALES

ROLES = ("reference", "system", "anchor")
MEDIA_KINDS = ("mp4", "webm", "poster")
SLUG_PATTERN = re.compile(r"^[-a-zA-Z0-9_]{1,80}$")


class ManifestError(ValueError):
    """A manifest with problems; ``problems`` lists each as ``"json.path: what is wrong"``."""

    def __init__(self, source: str, problems: list[str]):
        self.problems = problems
        super().__init__(f"{source}: {len(problems)} problem(s)\n" + "\n".join(problems))


@dataclass
class StimulusSpec:
    condition: str  # a condition's name
    mp4: Path  # H.264 clip (every stimulus has one)
    webm: Path | None = None  # VP9 clip of the same length
    poster: Path | None = None  # PNG shown before the clip plays


@dataclass
class PhraseSpec:
    key: str  # unique within the experiment (an utterance id)
    text: str  # the transcript
    timings: list[list]  # [word, start_s, end_s] rows, in order
    audio: Path | None  # WAV of the phrase, or None
    stimuli: list[StimulusSpec]  # one per condition


@dataclass
class ManifestSpec:
    slug: str  # SLUG_PATTERN
    title: str  # shown to participants
    instructions: str  # shown before the first phrase ("" for none)
    scale: str  # a key of stimuli.scales.SCALES ("score_bands" in the JSON)
    slider_start: int  # 0-100
    phrases_per_participant: int  # 1 to len(phrases)
    completion_url: str  # "" for none
    conditions: list[tuple[str, str]]  # (name, role) in the order given
    phrases: list[PhraseSpec] = field(default_factory=list)
    source: str = ""  # where the stimuli came from, for people reading the file (not stored)
    # What a page asks: a key of the app's designs (evaluation.designs.DESIGNS, which the app
    # passes to read_manifest to check it); "" for the app's default design.
    design: str = ""
    # {twin condition: the condition it is the mismatched version of} (speech appropriateness)
    mismatched_of: dict[str, str] = field(default_factory=dict)


def read_manifest(path: Path, designs: Collection[str] | None = None) -> ManifestSpec:
    """Parse and check the manifest at ``path``; relative file paths are taken from its folder.
    ``designs`` are the design keys a manifest may name (the app's; None: any name).

    File paths in the result are absolute. Raises ManifestError listing every problem found
    (unreadable JSON is one problem).
    """
    path = Path(path)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as error:
        raise ManifestError(str(path), [f"$: cannot read the manifest: {error}"]) from None
    except json.JSONDecodeError as error:
        raise ManifestError(str(path), [f"$: not valid JSON: {error}"]) from None
    return _check(data, path, designs)


def write_manifest(path: Path, spec: ManifestSpec, designs: Collection[str] | None = None) -> Path:
    """Write ``spec`` as the manifest ``path`` (see :func:`manifest_dict`); returns ``path``.

    The result is checked as :func:`read_manifest` checks it (``designs`` as there), files
    included, before anything is
    written: ManifestError lists every problem and leaves ``path`` as it was. The file is
    replaced in one step, so a reader never sees half of it.
    """
    path = Path(path)
    data = manifest_dict(spec, path.parent)
    _check(data, path, designs)
    partial = path.with_name(f".{path.name}.part")
    partial.write_text(json.dumps(data, indent=2, ensure_ascii=False) + "\n", encoding="utf-8")
    os.replace(partial, path)
    return path


def manifest_dict(spec: ManifestSpec, folder: Path) -> dict:
    """``spec`` as the JSON object of a manifest kept in ``folder`` (not checked).

    A relative path in ``spec`` is taken from ``folder``, as the reader does. Files inside
    ``folder`` are written relative to it, so the folder can be moved as a whole; others are
    written absolute. An empty ``completion_url`` or ``source`` and files that are None are left
    out.
    """
    folder = Path(folder).resolve()

    def where(file: Path) -> str:
        file = (folder / file).resolve()
        return file.relative_to(folder).as_posix() if file.is_relative_to(folder) else str(file)

    def phrase(p: PhraseSpec) -> dict:
        stimuli = {
            s.condition: {kind: where(getattr(s, kind)) for kind in MEDIA_KINDS if getattr(s, kind)}
            for s in p.stimuli
        }
        audio = {"audio": where(p.audio)} if p.audio else {}
        return {
            "key": p.key,
            "text": p.text,
            "timings": [list(row) for row in p.timings],
            **audio,
            "stimuli": stimuli,
        }

    optional = {"completion_url": spec.completion_url, "source": spec.source}
    optional["design"] = spec.design

    def condition(name: str, role: str) -> dict:
        twin_of = spec.mismatched_of.get(name)
        return {"name": name, "role": role} | ({"mismatched_of": twin_of} if twin_of else {})

    return {
        "slug": spec.slug,
        "title": spec.title,
        "instructions": spec.instructions,
        "score_bands": spec.scale,
        "slider_start": spec.slider_start,
        "phrases_per_participant": spec.phrases_per_participant,
        "conditions": [condition(name, role) for name, role in spec.conditions],
        "phrases": [phrase(p) for p in spec.phrases],
        **{key: value for key, value in optional.items() if value},
    }


def _check(data, path: Path, designs: Collection[str] | None = None) -> ManifestSpec:
    """The spec of the manifest ``data`` kept at ``path``; ManifestError lists every problem."""
    checker = _Checker(path.parent, designs)
    spec = checker.manifest(data)
    if checker.problems:
        raise ManifestError(str(path), checker.problems)
    return spec


class _Checker:
    def __init__(self, folder: Path, designs: Collection[str] | None = None):
        self.folder = folder
        self.designs = designs
        self.problems: list[str] = []

    def problem(self, where: str, message: str) -> None:
        self.problems.append(f"{where}: {message}")

    def typed(self, data: dict, key: str, kind, where: str, default=None, required=True):
        if key not in data:
            if required:
                self.problem(f"{where}{key}", "missing")
            return default
        value = data[key]
        if not isinstance(value, kind) or (kind is int and isinstance(value, bool)):
            self.problem(f"{where}{key}", f"must be {kind.__name__}, got {type(value).__name__}")
            return default
        return value

    def file(self, value, where: str, suffixes: tuple[str, ...]) -> Path | None:
        if not isinstance(value, str) or not value:
            self.problem(where, "must be a file path (string)")
            return None
        file_path = (self.folder / value).resolve()
        if not file_path.is_file():
            self.problem(where, f"file not found: {file_path}")
            return None
        if file_path.suffix.lower() not in suffixes:
            self.problem(where, f"expected a {'/'.join(suffixes)} file, got {file_path.name}")
            return None
        return file_path

    def manifest(self, data) -> ManifestSpec | None:
        if not isinstance(data, dict):
            self.problem("$", "the manifest must be a JSON object")
            return None
        slug = self.typed(data, "slug", str, "", "")
        if slug and not SLUG_PATTERN.match(slug):
            self.problem("slug", f"use letters, digits, '-' and '_' only (1-80), got {slug!r}")
        design = self.typed(data, "design", str, "", "", required=False)
        if self.designs is not None and design and design not in self.designs:
            self.problem("design", f"must be one of {', '.join(self.designs)}, got {design!r}")
        scale = self.typed(data, "score_bands", str, "", "study", required=False)
        if scale not in SCALES:
            self.problem("score_bands", f"must be one of {', '.join(SCALES)}, got {scale!r}")
        slider_start = self.typed(data, "slider_start", int, "", 50, required=False)
        if not 0 <= slider_start <= 100:
            self.problem("slider_start", f"must be between 0 and 100, got {slider_start}")
        per_participant = self.typed(data, "phrases_per_participant", int, "", 9)
        url = self.typed(data, "completion_url", str, "", "", required=False)
        if url and not re.match(r"^https?://", url):
            self.problem("completion_url", f"must start with http:// or https://, got {url!r}")
        conditions = self.conditions(data.get("conditions"))
        mismatched_of = self.twins(data.get("conditions"), [name for name, _ in conditions])
        phrases = self.phrases(data.get("phrases"), [name for name, _ in conditions])
        if phrases and not 1 <= per_participant <= len(phrases):
            self.problem(
                "phrases_per_participant",
                f"must be between 1 and the {len(phrases)} phrases given, got {per_participant}",
            )
        return ManifestSpec(
            slug=slug,
            title=self.typed(data, "title", str, "", ""),
            instructions=self.typed(data, "instructions", str, "", "", required=False),
            scale=scale,
            slider_start=slider_start,
            phrases_per_participant=per_participant,
            completion_url=url,
            conditions=conditions,
            phrases=phrases,
            source=self.typed(data, "source", str, "", "", required=False),
            design=design,
            mismatched_of=mismatched_of,
        )

    def twins(self, items, names: list[str]) -> dict[str, str]:
        """``{twin: condition}`` from the conditions' ``mismatched_of`` (each condition has one
        twin at most, and a twin is no condition's)."""
        result = {}
        for i, item in enumerate(items if isinstance(items, list) else []):
            if not isinstance(item, dict) or "mismatched_of" not in item:
                continue
            where, name = f"conditions[{i}].mismatched_of", item.get("name")
            of = self.typed(item, "mismatched_of", str, f"conditions[{i}].", "")
            if of and of not in names:
                self.problem(where, f"no condition named {of!r}")
            elif of == name:
                self.problem(where, "a condition cannot be its own mismatched version")
            elif of in result.values():
                self.problem(where, f"{of!r} already has a mismatched version")
            elif of:
                result[name] = of
        for twin, of in result.items():
            if of in result:
                self.problem(f"conditions: {twin}", f"{of!r} is itself a mismatched version")
        return result

    def conditions(self, items) -> list[tuple[str, str]]:
        if not isinstance(items, list) or not items:
            self.problem("conditions", "must be a non-empty list")
            return []
        result = []
        for i, item in enumerate(items):
            where = f"conditions[{i}]."
            if not isinstance(item, dict):
                self.problem(f"conditions[{i}]", "must be an object with name and role")
                continue
            name = self.typed(item, "name", str, where, "")
            role = self.typed(item, "role", str, where, "")
            if role and role not in ROLES:
                self.problem(f"{where}role", f"must be one of {', '.join(ROLES)}, got {role!r}")
            if name in [n for n, _ in result]:
                self.problem(f"{where}name", f"duplicate condition {name!r}")
            elif name:
                result.append((name, role))
        if len(result) > 26:
            self.problem("conditions", f"at most 26 conditions (labels A-Z), got {len(result)}")
        return result

    def phrases(self, items, condition_names: list[str]) -> list[PhraseSpec]:
        if not isinstance(items, list) or not items:
            self.problem("phrases", "must be a non-empty list")
            return []
        result, keys = [], set()
        for i, item in enumerate(items):
            where = f"phrases[{i}]"
            if not isinstance(item, dict):
                self.problem(where, "must be an object")
                continue
            key = self.typed(item, "key", str, f"{where}.", "")
            if key in keys:
                self.problem(f"{where}.key", f"duplicate phrase key {key!r}")
            keys.add(key)
            audio = item.get("audio")
            result.append(
                PhraseSpec(
                    key=key,
                    text=self.typed(item, "text", str, f"{where}.", ""),
                    timings=self.timings(item.get("timings", []), f"{where}.timings"),
                    audio=self.file(audio, f"{where}.audio", (".wav",)) if audio else None,
                    stimuli=self.stimuli(item.get("stimuli"), f"{where}.stimuli", condition_names),
                )
            )
        return result

    def timings(self, items, where: str) -> list[list]:
        if not isinstance(items, list):
            self.problem(where, "must be a list of [word, start_s, end_s]")
            return []
        previous_end = 0.0
        for i, item in enumerate(items):
            ok = (
                isinstance(item, list)
                and len(item) == 3
                and isinstance(item[0], str)
                and all(isinstance(t, int | float) and not isinstance(t, bool) for t in item[1:])
            )
            if not ok:
                self.problem(f"{where}[{i}]", f"must be [word, start_s, end_s], got {item!r}")
                continue
            if not previous_end <= item[1] <= item[2]:
                self.problem(f"{where}[{i}]", "times must be in order and non-overlapping")
            previous_end = max(previous_end, item[2])
        return items

    def stimuli(self, items, where: str, condition_names: list[str]) -> list[StimulusSpec]:
        if not isinstance(items, dict):
            self.problem(where, "must be an object mapping condition name to its files")
            return []
        for name in condition_names:
            if name not in items:
                self.problem(where, f"missing condition {name!r}")
        result = []
        for name, files in items.items():
            if name not in condition_names:
                self.problem(f"{where}.{name}", "unknown condition (not in conditions)")
                continue
            if not isinstance(files, dict) or "mp4" not in files:
                self.problem(f"{where}.{name}", "must be an object with at least an mp4 path")
                continue
            for kind in files:
                if kind not in MEDIA_KINDS:
                    self.problem(f"{where}.{name}.{kind}", f"unknown kind; use {MEDIA_KINDS}")
            suffixes = {"mp4": (".mp4",), "webm": (".webm",), "poster": (".png",)}
            paths = {
                kind: self.file(files[kind], f"{where}.{name}.{kind}", suffixes[kind])
                for kind in MEDIA_KINDS
                if kind in files
            }
            result.append(StimulusSpec(condition=name, **paths))
        return result
