"""One clip from plain data: text -> speech and word timings -> motion -> rendered clip.

The library half of the stimuli the survey app makes as background tasks (``evaluation.clips.tasks``)
and of ``make demo``; no Django here. A :class:`ClipSpec` says everything one clip needs, as
paths and JSON values, so that any worker on any machine can make it:

- the phrase: its word timings (``[[word, start_s, end_s], ...]``), its audio (a WAV) and its
  length in frames at 25 fps, the same for every clip of the phrase;
- where the motion comes from: a model (a name of ``synthesis.learning.names.MODEL_NAMES`` and
  its checkpoint file; the random-word control draws its words from ``random_words_seed``) or a
  motion file (BVH, CSV or NPZ, read by :func:`synthesis.motion.files.load_motion`);
- for a mismatched clip (speech appropriateness), the length of the other phrase whose words or
  recording make the motion (``source_frames``): the motion is made for that phrase, then cut to
  this phrase's length, never held (a head frozen at the end tells the clip apart), so a source
  shorter than the phrase is refused;
- the head: the built-in one, or a mesh file (glTF/GLB, OBJ or PLY) with the keyword arguments
  of :func:`renderer.mesh.load_head` that place it (pivot, up, facing, units).

``speak_phrase`` makes a phrase from text (eSpeak NG), ``make_clip`` makes one clip. Loaded
checkpoints and word vectors are kept per process, so a worker running many clips loads each
once.
"""

import dataclasses
import functools
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

from synthesis import FPS

if TYPE_CHECKING:
    from renderer.clip import RenderedClip
    from synthesis.motion.maths import Motion

# A motion file may be this much longer or shorter than its phrase's audio; it is then cut or
# held at its last frame to the phrase's length. More than this is refused as another take.
MOTION_MISMATCH_S = 0.5


class ClipError(ValueError):
    """A clip cannot be made from what it was given; the message says what and where."""


@dataclass(frozen=True)
class ClipSpec:
    """Everything one clip needs. ``model`` xor ``motion_path``; times in seconds."""

    timings: list  # [[word, start_s, end_s], ...] that make the motion (the phrase's own)
    audio: Path  # the phrase's WAV
    n_frames: int  # the phrase's length at 25 fps; every clip of the phrase has it
    model: str | None = None  # a model name (synthesis.learning.names.MODEL_NAMES)
    checkpoint: Path | None = None  # its checkpoint file (default: <models>/<model>.pt)
    random_words_seed: int | None = None  # for the random-word control
    motion_path: Path | None = None  # a BVH, CSV or NPZ file instead of a model
    render: dict = field(default_factory=dict)  # RenderSettings fields that differ from defaults
    head: Path | None = None  # a head mesh file; None for the built-in head
    head_options: dict = field(default_factory=dict)  # load_head's pivot, up, facing, units
    # A mismatched clip: the length at 25 fps of the other phrase whose words (``timings``) or
    # recorded motion (``motion_path``) make the motion; None for the phrase's own motion.
    source_frames: int | None = None

    def __post_init__(self):
        if (self.model is None) == (self.motion_path is None):
            raise ClipError("a clip takes its motion from a model or from a motion file, not both")
        if self.n_frames < 1:
            raise ClipError(f"a phrase needs at least one frame, got {self.n_frames}")
        if self.source_frames is not None and self.source_frames < 1:
            raise ClipError(f"a source phrase needs at least one frame, got {self.source_frames}")

    @property
    def motion_frames(self) -> int:
        """The length the motion is made at: the source phrase's, else this phrase's."""
        return self.n_frames if self.source_frames is None else self.source_frames


@dataclass(frozen=True)
class SpokenPhrase:
    """A phrase made from text by eSpeak NG: its timings, WAV and length in frames."""

    text: str
    timings: list  # [[word, start_s, end_s], ...]
    audio: Path
    n_frames: int


def frames_for(duration_s: float) -> int:
    """The number of frames at 25 fps of a phrase lasting ``duration_s`` (at least one)."""
    from synthesis.learning.features import n_frames_for

    return max(n_frames_for(duration_s, FPS), 1)


def wav_seconds(path: Path) -> float:
    """The length of a WAV file; ClipError naming it when it is no WAV."""
    import wave

    try:
        with wave.open(str(path), "rb") as handle:
            return handle.getnframes() / handle.getframerate()
    except (wave.Error, EOFError, OSError) as error:
        raise ClipError(f"{Path(path).name}: not a readable WAV file ({error})") from None


def speak_phrase(text: str, audio: Path) -> SpokenPhrase:
    """Speak ``text`` with eSpeak NG into the WAV ``audio``; its exact word timings.

    Raises ClipError for text with no words (or that eSpeak NG cannot time).
    """
    from synthesis.words.text import TextError
    from synthesis.words.tts import TtsError, speak

    try:
        speech = speak(text)
    except (TextError, TtsError, ValueError) as error:
        raise ClipError(f"{text[:60]!r}: {error}") from None
    audio = Path(audio)
    audio.parent.mkdir(parents=True, exist_ok=True)
    speech.write_wav(audio)
    timings = [[w.word, w.start_s, w.end_s] for w in speech.words]
    return SpokenPhrase(text, timings, audio, frames_for(speech.duration_s))


@functools.lru_cache(maxsize=8)
def _model(checkpoint: str, mtime_ns: int):
    from synthesis.learning.checkpoints import load_checkpoint

    return load_checkpoint(Path(checkpoint))


@functools.lru_cache(maxsize=1)
def _vectors():
    from synthesis.words.embeddings import load_default

    return load_default()


def model_motion(spec: ClipSpec) -> "Motion":
    """The model's motion for ``spec.timings``, ``spec.n_frames`` long (made at
    ``spec.motion_frames``, then cut or held: :func:`to_phrase`)."""
    from synthesis.learning.names import MODEL_NAMES, RANDOM_WORD_CONTROL
    from synthesis.learning.synthesize import checkpoint_for, synthesize_words
    from synthesis.words.timing import Word

    if spec.model not in MODEL_NAMES:
        raise ClipError(f"unknown model {spec.model!r}; the models are {', '.join(MODEL_NAMES)}")
    is_control = spec.model == RANDOM_WORD_CONTROL
    try:
        path = Path(spec.checkpoint) if spec.checkpoint else checkpoint_for(spec.model)[0]
    except FileNotFoundError as error:
        raise ClipError(str(error)) from None
    if not path.is_file():
        raise ClipError(f"no checkpoint file {path} for model {spec.model!r}")
    model = _model(str(path.resolve()), path.stat().st_mtime_ns)
    if spec.model not in NAMES_OF_KIND.get(model.kind, ()):
        raise ClipError(f"{path.name} is a {model.kind} checkpoint, not one for {spec.model}")
    words = [Word(str(w), float(s), float(e)) for w, s, e in spec.timings]
    seed = spec.random_words_seed if is_control else None
    if is_control and seed is None:
        raise ClipError("the random-word control needs random_words_seed")
    try:
        motion = synthesize_words(
            words, model, _vectors(), duration_s=spec.motion_frames / FPS, random_words_seed=seed
        )
    except ValueError as error:
        raise ClipError(f"{spec.model} ({path.name}): {error}") from None
    return to_phrase(motion, spec, source=spec.model)


def file_motion(spec: ClipSpec) -> "Motion":
    """The motion file at 25 fps, cut or held to ``spec.n_frames`` (ClipError if far off); a
    mismatched clip's cut to it, never held (:func:`to_phrase`)."""
    from synthesis.motion.files import MotionFileError, load_motion
    from synthesis.motion.maths import resample

    path = Path(spec.motion_path)
    try:
        motion = load_motion(path)
        motion = resample(motion, FPS) if motion.fps != FPS else motion
    except (MotionFileError, ValueError, OSError) as error:
        raise ClipError(f"{path.name}: {error}") from None
    return to_phrase(motion, spec, source=path.name)


def to_phrase(motion: "Motion", spec: ClipSpec, *, source: str) -> "Motion":
    """``motion`` at this phrase's ``spec.n_frames``: its own motion cut or held (within
    MOTION_MISMATCH_S); a mismatched clip's motion, made for its source phrase (of
    ``spec.source_frames``, checked the same way), cut and never held. ClipError when a
    mismatched clip's motion is shorter than the phrase (its last frame would freeze)."""
    if spec.source_frames is None:
        return fit_frames(motion, spec.n_frames, source=source)
    fit_frames(motion, spec.source_frames, source=source)  # another take is refused alike
    return cut_frames(motion, spec.n_frames, source=source)


def cut_frames(motion: "Motion", n_frames: int, *, source: str) -> "Motion":
    """The first ``n_frames`` of ``motion``; ClipError when it has fewer (never held)."""
    from synthesis.motion.maths import Motion

    if motion.n_frames < n_frames:
        raise ClipError(
            f"{source}: a mismatched clip's motion has {motion.n_frames} frames and its phrase "
            f"{n_frames}; it is only ever cut, never held (its source must be at least as long)"
        )
    return Motion(motion.data[:n_frames], motion.fps)


def fit_frames(motion: "Motion", n_frames: int, *, source: str) -> "Motion":
    """``motion`` with exactly ``n_frames``: cut, or its last frame held. ClipError when the two
    lengths differ by more than MOTION_MISMATCH_S."""
    off_s = abs(motion.n_frames - n_frames) / FPS
    if off_s > MOTION_MISMATCH_S:
        raise ClipError(
            f"{source}: the motion lasts {motion.n_frames / FPS:.2f} s, the phrase's audio "
            f"{n_frames / FPS:.2f} s; they may differ by at most {MOTION_MISMATCH_S} s"
        )
    return hold_frames(motion, n_frames)


def hold_frames(motion: "Motion", n_frames: int) -> "Motion":
    """``motion`` with exactly ``n_frames``: cut, or its last frame repeated."""
    import numpy as np

    from synthesis.motion.maths import Motion

    data = motion.data[:n_frames]
    if len(data) < n_frames:
        data = np.concatenate([data, np.repeat(data[-1:], n_frames - len(data), axis=0)])
    return Motion(data, motion.fps)


def motion_for(spec: ClipSpec) -> "Motion":
    return file_motion(spec) if spec.motion_path is not None else model_motion(spec)


def render_settings(changed: dict):
    """:class:`renderer.render.RenderSettings` with the fields in ``changed`` (JSON values)."""
    from renderer.render import RenderSettings

    values = dict(changed)
    if "background_rgb" in values:
        values["background_rgb"] = tuple(float(c) for c in values["background_rgb"])
    try:
        return dataclasses.replace(RenderSettings(), **values)
    except TypeError as error:
        raise ClipError(f"render settings: {error}") from None


def load_head(path: Path, options: dict):
    """The head mesh at ``path`` placed by ``options`` (:func:`renderer.mesh.load_head`'s
    keyword arguments); ClipError with the MeshError's message for one that cannot be a head."""
    from renderer.mesh import MeshError
    from renderer.mesh import load_head as load

    try:
        return load(Path(path), **options)
    except (MeshError, TypeError) as error:
        raise ClipError(str(error)) from None


def make_clip(
    spec: ClipSpec, out_dir: Path, *, stem: str = "clip", progress=None, head=None
) -> "RenderedClip":
    """Make the clip ``spec`` describes in ``out_dir`` (``<stem>.mp4``, ``.webm``, ``.png``).

    The head is ``head`` (a loaded :class:`renderer.mesh.HeadMesh`, for many clips with one
    mesh) if given, else ``spec.head`` loaded with ``spec.head_options``, else the built-in head.

    The poster is the head at rest, the same for every condition (a blind experiment). Files
    appear under their names only when complete (:func:`renderer.clip.render_clip`).
    ``progress(frames_done, n_frames)`` is called as frames are rendered. Raises ClipError for
    input that cannot make a clip (a motion file of another length, a missing checkpoint).
    """
    from renderer.clip import render_clip

    audio = Path(spec.audio)
    if not audio.is_file():
        raise ClipError(f"no audio file {audio}")
    motion = motion_for(spec)
    if head is None and spec.head is not None:
        head = load_head(spec.head, spec.head_options)
    return render_clip(
        motion,
        Path(out_dir),
        audio=audio,
        stem=stem,
        settings=render_settings(spec.render),
        progress=progress,
        poster="rest",
        head=head,
    )


def phrase_from_files(text: str, audio: Path, timings: Path) -> SpokenPhrase:
    """A phrase with its own recording: the WAV ``audio`` and a word timings file (TextGrid,
    TSV/CSV or JSON, :func:`synthesis.words.timing.read_timings`). ClipError naming the file
    that cannot be read."""
    from synthesis.words.timing import TimingError, read_timings

    duration_s = wav_seconds(audio)
    try:
        words = read_timings(timings)
    except (TimingError, ValueError, OSError) as error:
        raise ClipError(f"{Path(timings).name}: {error}") from None
    rows = [[w.word, w.start_s, w.end_s] for w in words]
    return SpokenPhrase(text, rows, Path(audio), frames_for(duration_s))


# Which model names each checkpoint kind can be: the RNN's also drives the random-word control.
NAMES_OF_KIND = {
    "rnn": ("rnn", "rnn_random_words"),
    "encdec": ("encdec",),
    "encdec_attention": ("encdec_attention",),
}


def model_choices(models_dir: Path) -> list[tuple[str, str]]:
    """``(model name, checkpoint file name)`` for the checkpoints in ``models_dir``.

    A file named after its kind (``rnn.pt``, ``encdec.pt``) offers that kind's names; any other
    ``.pt`` file every name (its kind is checked when a clip is made). No checkpoint is opened,
    so a web page can call this without loading PyTorch.
    """
    choices = []
    for path in sorted(Path(models_dir).glob("*.pt")):
        names = NAMES_OF_KIND.get(path.stem) or tuple(
            n for ns in NAMES_OF_KIND.values() for n in ns
        )
        choices += [(name, path.name) for name in names]
    return choices
