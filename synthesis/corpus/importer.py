"""Build a corpus from a folder of real recordings: motion, word timings and WAV audio.

Where each take's files are is the folder's layout (:mod:`synthesis.corpus.layouts`: BEAT2,
GENEA / Talking With Hands, ZEGGS, or files matched by stem in each folder: ``take01.bvh`` +
``take01.TextGrid`` (or ``.tsv``, ``.csv``, ``.json``, ``.txt``) + optionally ``take01.wav``).
Motion comes from BVH (the head composed over its neck chain), from our ``.npz``
(:mod:`synthesis.motion.files`) or from a SMPL-X ``.npz`` (:mod:`synthesis.motion.smplx`); words
from a timing file, or from a transcript timed on the audio by the forced aligner
(:mod:`synthesis.words.align`). The speaker is the layout's (for files matched by stem, the
folder the files are in; ``"unknown"`` in the root), unless a ``speakers.csv``
(``stem,speaker[,style]``) in the root says otherwise. Long takes are cut into utterances at
silences and sentence ends (:mod:`synthesis.corpus.cutting`), motion, audio and words together;
the pieces of a take share its split.

Nothing is decided silently: :func:`import_recordings_report` reports the layout and why, the cut
rule, and for every take what was read (the joints composed for the head, the units, the words'
format, the pieces), what was skipped and why, and warnings (no audio, no translations, units
guessed, words the aligner could not place, motion much longer than the words and whether it
was trimmed or kept). One bad file does not stop the import.
"""

import csv
import math
import os
import shutil
import wave
from dataclasses import asdict, dataclass, field
from pathlib import Path

from synthesis.corpus.cutting import DEFAULT_CUT, CutRule, Piece, cut_take, left_out_s
from synthesis.corpus.layouts import Take, find_takes
from synthesis.corpus.store import SPLITS, Corpus, CorpusWriter, Utterance
from synthesis.motion import smplx
from synthesis.motion.files import FIND_CHAIN, load_motion, read_bvh_details, write_npz
from synthesis.motion.maths import Motion
from synthesis.motion.skeleton import UNITS_MM
from synthesis.words.timing import Word
from synthesis.words.word_json import shorten

# Words may end a little after the motion capture stops; more than this is a mismatch.
TIMING_SLACK_S = 0.5
LONG_TAIL_S = 2.0
"""Motion that goes on this long after the last word is reported (and cut with ``trim``)."""
TRIM_MARGIN_S = 1.0
"""With ``trim``, the motion and the audio end this long after the last word."""
AUDIO_MISMATCH_S = 0.5
"""Audio and motion whose lengths differ by more than this are reported."""


@dataclass
class Skipped:
    """A stem that was not imported, and why."""

    stem: str
    reason: str


@dataclass
class FileReport:
    """One stem of the source folder: its files, what was read, or why it was skipped."""

    stem: str
    files: dict[str, str]  # kind ("motion", "timings", "audio") -> path relative to the source
    imported: bool = False
    reason: str | None = None  # why it was skipped
    read: dict = field(default_factory=dict)  # "motion", "words", "audio": what was read
    warnings: list[str] = field(default_factory=list)

    def describe(self) -> str:
        """One line for people: what was read."""
        motion, words, audio = self.read["motion"], self.read["words"], self.read.get("audio")
        parts = [
            f"{motion['frames']} frames at {motion['fps']:g} fps ({motion['duration_s']:.2f} s)"
        ]
        if "units" in motion:
            guessed = " (guessed)" if motion["units_guessed"] else ""
            parts.append(f"head {motion['composed']}, {motion['units']}{guessed}")
        elif "composed" in motion:
            parts.append(f"head {motion['composed']}")
        parts.append(f"{words['count']} words ({words['format']})")
        parts.append(f"audio {audio['duration_s']:.2f} s" if audio else "no audio")
        pieces = self.read.get("pieces")
        if pieces and pieces["count"] > 1:
            left_out = (
                f", {pieces['left_out_s']:.1f} s of silence left out"
                if pieces["left_out_s"]
                else ""
            )
            parts.append(f"cut into {pieces['count']} utterances{left_out}")
        return f"read {self.stem}: " + "; ".join(parts)


@dataclass
class ImportReport:
    """The whole import: options, one :class:`FileReport` per stem, warnings about the corpus."""

    source: str
    out: str
    options: dict
    files: list[FileReport] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)  # about the corpus as a whole
    layout: dict = field(default_factory=dict)  # "name" and "reason" it was chosen
    cut_rule: str = ""  # how takes were cut (CutRule.describe)
    corpus: Corpus | None = None  # None when nothing could be imported (nothing was written)

    @property
    def skipped(self) -> list[Skipped]:
        return [Skipped(f.stem, f.reason) for f in self.files if not f.imported]

    def totals(self) -> dict:
        imported = [f for f in self.files if f.imported]
        return {
            "stems": len(self.files),
            "imported": len(imported),
            "skipped": len(self.files) - len(imported),
            "warnings": sum(len(f.warnings) for f in self.files) + len(self.warnings),
            "with_audio": sum(1 for f in imported if f.read.get("audio")),
            "words": sum(f.read["words"]["count"] for f in imported),
            "motion_s": round(sum(f.read["motion"]["duration_s"] for f in imported), 3),
            "utterances": sum(f.read["pieces"]["count"] for f in imported),
        }

    def to_dict(self) -> dict:
        """JSON-safe: options, totals, files, warnings, and the corpus summary (or None)."""
        return {
            "source": self.source,
            "out": self.out,
            "options": self.options,
            "layout": self.layout,
            "cut_rule": self.cut_rule,
            "totals": self.totals(),
            "files": [asdict(f) for f in self.files],
            "warnings": self.warnings,
            "corpus": self.corpus.summary() if self.corpus is not None else None,
        }

    def format_totals(self) -> str:
        t = self.totals()
        return (
            f"{t['imported']} imported, {t['skipped']} skipped, {t['warnings']} warnings "
            f"(of {t['stems']} stems; {t['motion_s']:.1f} s of motion, {t['words']} words, "
            f"{t['with_audio']} with audio); {t['utterances']} utterances"
        )

    def format_header(self) -> str:
        """The layout and the cut rule, for people."""
        return f"layout {self.layout['name']} ({self.layout['reason']}); {self.cut_rule}"


def _read_speakers(source: Path) -> dict[str, tuple[str, str]]:
    path = source / "speakers.csv"
    if not path.exists():
        return {}
    table = {}
    with path.open(newline="") as handle:
        for line_no, row in enumerate(csv.reader(handle), start=1):
            if not row or row[0].startswith("#") or row[0] == "stem":
                continue
            if len(row) < 2:
                raise ValueError(f"{path}:{line_no}: expected stem,speaker[,style], got {row}")
            table[row[0]] = (row[1], row[2] if len(row) > 2 else "unknown")
    return table


def _read_motion(path: Path, joint: str, relative_to, mm_per_unit) -> tuple[Motion, dict, list]:
    """The motion, what was read, and the reader's warnings."""
    if path.suffix.lower() == ".npz" and smplx.is_smplx(path):
        head = smplx.read_smplx(path)
        motion, warnings = head.motion, list(head.warnings)
        details = {
            "joint": "head",
            "reference": head.reference,
            "chain": list(head.chain),
            "composed": head.describe(),
        }
    elif path.suffix.lower() != ".bvh":
        motion, details = load_motion(path), {}
        warnings = []
    else:
        head = read_bvh_details(path, joint, relative_to=relative_to, units_mm_per_unit=mm_per_unit)
        motion, warnings = head.motion, list(head.warnings)
        units = next((u for u, mm in UNITS_MM.items() if mm == head.mm_per_unit), None)
        details = {
            "joint": head.joint,
            "reference": head.reference,
            "chain": list(head.chain),
            "composed": head.describe(),
            "units": units or f"{head.mm_per_unit:g} mm per unit",
            "units_guessed": head.units_guessed,
        }
    summary = {
        "frames": motion.n_frames,
        "fps": motion.fps,
        "duration_s": round(motion.duration_s, 3),
    }
    return motion, summary | details, warnings


def _wav_seconds(path: Path) -> float:
    with wave.open(str(path), "rb") as handle:
        return handle.getnframes() / handle.getframerate()


def _write_audio(source: Path, target: Path, start_s: float, end_s: float) -> float:
    """Write the part of the WAV from ``start_s`` to ``end_s`` seconds; returns the seconds
    written (less at the file's end)."""
    with wave.open(str(source), "rb") as reader, wave.open(str(target), "wb") as writer:
        rate = reader.getframerate()
        first = min(round(start_s * rate), reader.getnframes())
        reader.setpos(first)
        writer.setparams(reader.getparams())
        samples = reader.readframes(max(0, round(end_s * rate) - first))
        writer.writeframes(samples)
        return len(samples) / (reader.getsampwidth() * reader.getnchannels()) / rate


def _fit_to_words(report: FileReport, motion: Motion, words_end_s: float, trim: bool) -> Motion:
    """The motion, cut a little after the last word when ``trim`` and it goes on much longer;
    either way a long tail is reported, saying which was done."""
    tail_s = motion.duration_s - words_end_s
    if tail_s <= LONG_TAIL_S:
        return motion
    if not trim:
        report.warnings.append(
            f"kept all the motion: it lasts {motion.duration_s:.2f} s but the words end at "
            f"{words_end_s:.2f} s ({tail_s:.2f} s without words); --trim cuts it "
            f"{TRIM_MARGIN_S:g} s after the last word"
        )
        return motion
    n_frames = min(motion.n_frames, math.ceil((words_end_s + TRIM_MARGIN_S) * motion.fps))
    trimmed = Motion(motion.data[:n_frames], motion.fps)
    report.warnings.append(
        f"trimmed the motion from {motion.duration_s:.2f} s to {trimmed.duration_s:.2f} s "
        f"({TRIM_MARGIN_S:g} s after the last word at {words_end_s:.2f} s), and the audio with it"
    )
    return trimmed


def _audio(report: FileReport, path: Path | None, motion: Motion) -> float | None:
    """The audio's length in seconds (None when there is none or it cannot be read), with
    warnings for a missing or unreadable file and a length that does not match the motion."""
    if path is None:
        report.warnings.append(
            "no audio (.wav): the survey cannot use this utterance, its clips need the sound"
        )
        return None
    try:
        seconds = _wav_seconds(path)
    except (wave.Error, EOFError, OSError) as exc:
        report.warnings.append(f"audio: cannot read {path.name} as WAV ({exc}); copied as it is")
        return None
    if abs(seconds - motion.duration_s) > AUDIO_MISMATCH_S:
        report.warnings.append(f"audio lasts {seconds:.2f} s, the motion {motion.duration_s:.2f} s")
    return seconds


def _words(item: FileReport, take: Take, tier: str) -> tuple[list[Word], str, set[int] | None]:
    """The take's words, their format's name, and the sentence ends when they come from
    elsewhere than the words' own text (an aligned transcript's punctuation; else None).

    Raises ValueError (TimingError, AlignError, TextError) with the reason the take is skipped.
    """
    from synthesis.words.timing import read_timings_details

    if "timings" in take.files:
        timings = read_timings_details(take.files["timings"], tier=tier)
        item.warnings += timings.notes
        return timings.words, timings.format, None
    return _aligned(item, take)


def _aligned(item: FileReport, take: Take) -> tuple[list[Word], str, set[int]]:
    """Words timed by the forced aligner on the take's audio, from the transcript beside it."""
    from synthesis.words import align as aligner
    from synthesis.words.text import tokenise

    path = take.files["transcript"]
    if "audio" not in take.files:
        raise ValueError(f"{path.name}: a transcript but no audio (.wav) to align its words on")
    try:
        transcript = path.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise ValueError(f"{path}: not UTF-8 text") from None
    result = aligner.align(take.files["audio"], transcript)
    for index, word in result.unplaced:
        item.warnings.append(
            f"word {index + 1} {word!r} of the transcript is not in the aligner's dictionary: "
            "not placed"
        )
    unplaced = {index for index, _ in result.unplaced}
    tokens = tokenise(transcript)
    placed = [i for i in range(len(tokens.words)) if i not in unplaced]
    ends = {
        k for k, i in enumerate(placed) if any(m in tokens.punctuation.get(i, "") for m in ".?!")
    }
    return result.words, "transcript aligned (PocketSphinx)", ends


def _missing(take: Take) -> str | None:
    """Why the take cannot be imported for want of a file, or None."""
    if "motion" not in take.files:
        return "no motion file (.bvh or .npz)"
    if "timings" in take.files or "transcript" in take.files:
        return None
    if "transcript" in take.expected:
        return (
            f"no words: no transcript ({take.expected['transcript']}) for the forced aligner "
            "and no timing file beside the take; the pipeline needs words"
        )
    if "timings" in take.expected:
        return f"no word timings (expected {take.expected['timings']})"
    return "no word timings (.TextGrid, .tsv, .csv, .json or .txt)"


def _utterance_ids(take_id: str, n: int) -> list[str]:
    """The take's id for a take kept whole, else ``<take>-01``, ``<take>-02`` ..."""
    if n == 1:
        return [take_id]
    width = max(2, len(str(n)))
    return [f"{take_id}-{k:0{width}d}" for k in range(1, n + 1)]


def import_recordings_report(
    source: str | os.PathLike,
    out_dir: str | os.PathLike,
    *,
    joint: str = "Head",
    relative_to: str | None = FIND_CHAIN,
    units: str | None = None,
    tier: str = "words",
    trim: bool = False,
    seed: int = 0,
    force: bool = False,
    layout: str = "auto",
    cut: CutRule = DEFAULT_CUT,
) -> ImportReport:
    """Import every take under ``source`` into a corpus at ``out_dir``.

    ``layout`` is one of :data:`synthesis.corpus.layouts.LAYOUTS` (``auto`` detects it).
    ``joint``, ``relative_to`` and ``units`` (mm, cm or m; None guesses from each skeleton's
    size and warns) choose how BVH files are read (:func:`synthesis.motion.files.read_bvh`);
    ``tier`` names the TextGrid or MFA tier with the words; ``trim`` cuts motion (and audio) that
    goes on more than :data:`LONG_TAIL_S` after the last word to :data:`TRIM_MARGIN_S` after it;
    ``cut`` says where takes are cut into utterances (:mod:`synthesis.corpus.cutting`).
    Returns the report; its ``corpus`` is None when nothing could be imported, and then nothing
    is written. Raises FileNotFoundError for a missing folder, ValueError for unknown units or
    layout.
    """
    from synthesis.words.timing import TimingError

    source = Path(source)
    if not source.is_dir():
        raise FileNotFoundError(f"{source}: no such folder")
    if units is not None and units not in UNITS_MM:
        raise ValueError(f"units must be one of {', '.join(UNITS_MM)}, got {units!r}")
    layout_name, layout_reason, takes = find_takes(source, layout)
    mm_per_unit = UNITS_MM[units] if units else None
    options = {"joint": joint, "relative_to": relative_to, "units": units, "tier": tier}
    cut_options = {
        "layout": layout,
        "cut_silence_s": cut.min_silence_s,
        "cut_sentences": cut.sentences,
    }
    report = ImportReport(
        str(source), str(out_dir), options | {"trim": trim, "seed": seed} | cut_options
    )
    report.layout = {"name": layout_name, "reason": layout_reason}
    report.cut_rule = cut.describe()
    speakers = _read_speakers(source)
    native_fps: set[float] = set()
    writer = CorpusWriter(out_dir, force=force)
    try:
        for take in takes:
            relative = {k: v.relative_to(source).as_posix() for k, v in take.files.items()}
            item = FileReport(take.label, relative)
            report.files.append(item)
            for extra in take.conflicts:
                item.warnings.append(
                    f"ignored {extra.name}: another file of that kind has the same stem"
                )
            item.reason = _missing(take)
            if item.reason:
                continue
            try:
                motion, motion_read, warnings = _read_motion(
                    take.files["motion"], joint, relative_to, mm_per_unit
                )
                item.warnings += warnings
                words, words_format, ends = _words(item, take, tier)
            except (TimingError, ValueError, OSError) as exc:
                item.reason = shorten(str(exc), 500)
                continue
            if words[-1].end_s > motion.duration_s + TIMING_SLACK_S:
                item.reason = f"words end at {words[-1].end_s:.2f} s but the motion lasts {motion.duration_s:.2f} s"
                continue
            audio_s = _audio(item, take.files.get("audio"), motion)
            recorded_s = motion.duration_s
            motion = _fit_to_words(item, motion, words[-1].end_s, trim)
            trimmed = motion.duration_s < recorded_s
            motion_read.update(frames=motion.n_frames, duration_s=round(motion.duration_s, 3))
            pieces = cut_take(words, motion.n_frames, motion.fps, cut, ends)

            take_id = take.label.replace("/", "-")
            speaker, style = speakers.get(take.stem, (take.speaker, take.style))
            audio_written = _write_pieces(
                writer,
                item,
                take,
                motion,
                pieces,
                take_id,
                (speaker, style),
                relative,
                audio_s=audio_s,
                trimmed=trimmed,
            )
            native_fps.add(motion.fps)
            item.imported = True
            item.read = {
                "motion": motion_read,
                "words": {"count": len(words), "format": words_format, "end_s": words[-1].end_s},
                "audio": {"duration_s": round(audio_written, 3)}
                if audio_written is not None
                else None,
                "pieces": {
                    "count": len(pieces),
                    "left_out_s": round(left_out_s(pieces, motion.duration_s), 3),
                    "ids": _utterance_ids(take_id, len(pieces)),
                },
            }
        if not writer.records:
            writer.abort()
            return report
        report.warnings += _corpus_warnings(report)
        manifest = {
            "name": source.name,
            "procedural": False,
            "notice": f"Imported from {source} (recordings).",
            "native_fps": sorted(native_fps),
            "import": {
                **options,
                "trim": trim,
                "layout": report.layout,
                "cut_rule": report.cut_rule,
                "skipped": [asdict(s) for s in report.skipped],
                "warnings": {f.stem: f.warnings for f in report.files if f.warnings},
                "corpus_warnings": report.warnings,
            },
        }
        report.corpus = writer.commit(manifest, split_seed=seed)
        return report
    except BaseException:
        writer.abort()
        raise


def _write_pieces(
    writer: CorpusWriter,
    item: FileReport,
    take: Take,
    motion: Motion,
    pieces: list[Piece],
    take_id: str,
    who: tuple[str, str],
    relative: dict[str, str],
    *,
    audio_s: float | None,
    trimmed: bool,
) -> float | None:
    """Write each piece's motion, audio and record; returns the seconds of audio written (None
    without audio, or when it could not be read). ``audio_s`` is the WAV's length (None when it
    cannot be read as one): a take kept whole and untrimmed has its audio copied as it is, any
    other is cut with the motion."""
    audio = take.files.get("audio")
    whole = len(pieces) == 1 and (not trimmed or audio_s is None)
    if audio is not None and audio_s is None and not whole:
        item.warnings.append(
            "audio: cannot cut a file that is not a PCM WAV; the take's utterances have no audio"
        )
        audio = None
    written = None if audio is None or audio_s is None else 0.0
    ids = _utterance_ids(take_id, len(pieces))
    for index, (utterance_id, piece) in enumerate(zip(ids, pieces, strict=True), start=1):
        piece_motion = Motion(motion.data[piece.first_frame : piece.end_frame], motion.fps)
        motion_path = writer.motion_path(utterance_id)
        write_npz(motion_path, piece_motion)
        audio_path = None
        if audio is not None:
            audio_path = writer.audio_path(utterance_id)
            if whole:
                shutil.copyfile(audio, audio_path)
                written = audio_s
            else:
                written += _write_audio(audio, audio_path, piece.start_s, piece.end_s)
        extra = {"source": relative, "take": take_id}
        if take.recording is not None:  # a mirror: the same recording, so the same split
            extra |= {"take": take.recording.replace("/", "-"), "copy_of": take.recording}
        if len(pieces) > 1:
            extra["piece"] = {
                "index": index,
                "of": len(pieces),
                "start_s": round(piece.start_s, 4),
                "end_s": round(piece.end_s, 4),
            }
        utterance = Utterance.with_motion(
            piece_motion,
            id=utterance_id,
            speaker=who[0],
            style=who[1],
            transcript=" ".join(w.word for w in piece.words),
            words=piece.words,
            duration_s=piece_motion.duration_s,
            motion_path=motion_path,
            audio_path=audio_path,
            extra=extra,
        )
        writer.add(utterance.to_record(writer.tmp))
    return written


def _corpus_warnings(report: ImportReport) -> list[str]:
    imported = [f for f in report.files if f.imported]
    warnings = []
    if not any(f.read.get("audio") for f in imported):
        warnings.append(
            "no recording has audio: the study's stimuli need a WAV beside each recording "
            "(take01.wav next to take01.bvh)"
        )
    if len(imported) < len(SPLITS):
        warnings.append(
            f"only {len(imported)} recording(s): training needs at least {len(SPLITS)}, one each "
            "for the train, val and test splits"
        )
    return warnings


def import_recordings(
    source: str | os.PathLike,
    out_dir: str | os.PathLike,
    *,
    joint: str = "Head",
    tier: str = "words",
    seed: int = 0,
    force: bool = False,
    **options,
) -> tuple[Corpus | None, list[Skipped]]:
    """:func:`import_recordings_report` (``options`` are its other arguments), as the corpus
    (``None`` when nothing could be imported; then nothing is written) and the stems skipped
    with their reasons."""
    report = import_recordings_report(
        source, out_dir, joint=joint, tier=tier, seed=seed, force=force, **options
    )
    return report.corpus, report.skipped
