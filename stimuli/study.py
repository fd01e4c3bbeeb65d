"""The study's stimuli (section 5.1): 9 test phrases of 5 to 9 s x 4 conditions, rendered.

Conditions: the recorded motion (ground truth; on the procedural corpus this is the procedural
motion), the RNN, the same RNN fed random words with the true timings, and the encoder-decoder.
Rotations only, no eyes or lips, as in the study. All clips of a phrase have the same number of
frames and the phrase's audio.

The result is a folder with the clips and a ``manifest.json`` (:mod:`stimuli.manifest`) that
``python manage.py import_experiment`` reads. A ``stamp.json`` records what the clips were made
from (corpus and checkpoint fingerprints, phrase keys); when it matches, nothing is rebuilt.

    python -m stimuli study --corpus var/corpus --models models --out var/demo/stimuli

:func:`definition` gives the same experiment as plain data (conditions, roles, the model of each,
phrases with their audio, timings and recorded motion) for the survey app, which makes the clips
as background tasks (``evaluation.clips.study``); ``make demo`` goes that way.
"""

import dataclasses
import hashlib
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from stimuli import pipeline
from stimuli.manifest import ManifestSpec, PhraseSpec, StimulusSpec, write_manifest
from synthesis import paths

if TYPE_CHECKING:
    from renderer.render import RenderSettings

STUDY_SLUG = "head-motion-2017"  # the study's experiment in the survey app
STUDY_TITLE = "Head Motion Survey"
CONDITIONS = (
    # (name in the experiment, role, model name in synthesis.learning.synthesize or None for the recording)
    ("ground_truth", "reference", None),
    ("rnn", "system", "rnn"),
    ("random_rnn", "system", "rnn_random_words"),
    ("encoder_decoder", "system", "encdec"),
)
RECORDING = next(name for name, _role, model in CONDITIONS if model is None)  # "ground_truth"
N_PHRASES = 9
MIN_S, MAX_S = 5.0, 9.0
PHRASE_SEED = 2017
STAMP_VERSION = 2  # 2: rest-pose posters

INSTRUCTIONS = (
    "You will see short videos of a talking head, several for each phrase, and hear the phrase "
    "spoken. Only the head moves: there is no eye movement and no lip movement. Watch every clip "
    "to the end, then rate how natural its head motion looks on the scale below. The clips of a "
    "phrase are shown in a random order, and their labels tell you nothing about them."
)


@dataclass(frozen=True)
class StudyPhrase:
    """A phrase of the study: a test utterance of the corpus."""

    key: str  # the utterance id
    text: str  # its transcript
    timings: list  # [[word, start_s, end_s], ...]
    audio: Path  # its WAV
    motion: Path  # its recorded motion at 25 fps (an NPZ written by definition())
    random_words_seed: int  # the random-word control's words for this phrase


@dataclass(frozen=True)
class StudyDefinition:
    """The study's experiment as plain data: what the survey app needs to make it."""

    slug: str
    title: str
    instructions: str
    scale: str  # a key of stimuli.scales.SCALES
    slider_start: int
    conditions: tuple  # (name, role, model name or None for the recording, checkpoint file name)
    phrases: list[StudyPhrase]
    stamp: dict  # what the clips are made from; equal stamps make equal clips
    source: str  # where the phrases came from, for people (says PROCEDURAL when it is)
    render: dict = field(default_factory=dict)  # RenderSettings fields that differ from defaults


class StimuliError(ValueError):
    """The corpus cannot give the stimuli asked for; the message says why."""


class ClipsFailed(StimuliError):
    """Clips that did not render; the message names each (phrase/condition) with its error."""


def default_out_dir() -> Path:
    """Where the study's stimuli are made unless told otherwise (``<var>/demo/stimuli``)."""
    return paths.var_dir() / "demo" / "stimuli"


def file_digest(path: Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()[:16]


def choose_phrases(
    corpus, n: int = N_PHRASES, seed: int = PHRASE_SEED, min_s: float = MIN_S, max_s: float = MAX_S
):
    """``n`` test-split utterances with audio lasting ``min_s`` to ``max_s``, drawn from ``seed``.

    Raises StimuliError when the test split has fewer than ``n`` of them.
    """
    candidates = [
        u
        for u in corpus.split("test")
        if min_s <= u.duration_s <= max_s and u.audio_path is not None
    ]
    if len(candidates) < n:
        raise StimuliError(
            f"the test split has {len(candidates)} utterances of {min_s:g} to {max_s:g} s "
            f"with audio; the study's experiment needs {n}"
        )
    picks = np.random.default_rng(seed).choice(len(candidates), size=n, replace=False)
    return [candidates[i] for i in sorted(picks)]


def clip_specs(utterance, index: int, checkpoints: dict, truth_path: Path) -> dict:
    """``{condition: ClipSpec}`` of the ``index``-th phrase, as the app's clip jobs take them
    (:class:`stimuli.pipeline.ClipSpec`, ``evaluation.clips.study``): the recording's motion at
    25 fps, written to ``truth_path`` and read back, and each model of ``checkpoints``
    (``{model name: checkpoint file}``) with the phrase's seed for the random-word control.

    Every clip is the recording's length; the app's jobs take the length from the phrase's audio,
    which the corpus makes the same to within a frame (``pipeline.fit_frames`` holds or cuts).
    """
    from synthesis import FPS
    from synthesis.motion.files import save_motion
    from synthesis.motion.maths import resample

    truth = resample(utterance.motion, FPS)
    save_motion(truth_path, truth)
    common = dict(
        timings=[[w.word, w.start_s, w.end_s] for w in utterance.words],
        audio=utterance.audio_path,
        n_frames=truth.n_frames,
    )
    return {
        name: pipeline.ClipSpec(**common, motion_path=truth_path)
        if model is None
        else pipeline.ClipSpec(
            **common,
            model=model,
            checkpoint=checkpoints[model],
            random_words_seed=PHRASE_SEED + index,
        )
        for name, _role, model in CONDITIONS
    }


def condition_motions(utterance, index: int, checkpoints: dict, truth_path: Path) -> dict:
    """Motion at 25 fps for each condition of the ``index``-th phrase, by the function the app's
    clip jobs use (:func:`stimuli.pipeline.motion_for` over :func:`clip_specs`). Raises
    StimuliError naming the phrase when a motion cannot be made."""
    motions = {}
    for name, spec in clip_specs(utterance, index, checkpoints, truth_path).items():
        try:
            motions[name] = pipeline.motion_for(spec)
        except pipeline.ClipError as error:
            raise StimuliError(f"{utterance.id}, {name}: {error}") from None
    return motions


def _changed_settings(settings: "RenderSettings") -> dict:
    """The render settings that differ from the defaults, as JSON values."""
    from renderer.render import RenderSettings

    defaults = dataclasses.asdict(RenderSettings())
    changed = {k: v for k, v in dataclasses.asdict(settings).items() if v != defaults[k]}
    return json.loads(json.dumps(changed))


def build(
    corpus_dir: Path,
    models_dir: Path,
    out: Path,
    workers: int = 2,
    log=print,
    *,
    n_phrases: int = N_PHRASES,
    min_s: float = MIN_S,
    max_s: float = MAX_S,
    render: "RenderSettings | None" = None,
) -> tuple[Path, bool]:
    """Make (or reuse) the stimuli and their manifest under ``out``.

    The study's are the defaults; ``n_phrases`` test phrases of ``min_s`` to ``max_s`` seconds and
    the ``render`` settings (default :class:`renderer.render.RenderSettings`) make a smaller set.
    ``models_dir`` holds ``rnn.pt`` and ``encdec.pt``, trained on GloVe 6B 50-d (the default
    embedding). Returns the manifest's path and whether anything was (re)built. Raises
    StimuliError when the corpus has too few such phrases, CorpusError for a folder that is no
    corpus, FileNotFoundError for a missing checkpoint, and ClipsFailed naming every clip that did
    not render (the others are kept; no manifest or stamp is written, so the next run renders
    again).

    Each clip's motion is made as the app's clip jobs make it (:func:`condition_motions`, through
    :func:`stimuli.pipeline.motion_for`), and rendered with the same call
    (:func:`renderer.clip.render_clip`, the rest-pose poster) by
    :func:`renderer.batch.render_clips`, ``workers`` at a time, longest first, each worker with
    its share of llvmpipe's threads (one each on two cores): this command needs no database or
    task worker, where the app schedules one task per clip.
    """
    from renderer.batch import RenderJob, render_clips
    from renderer.render import RenderSettings
    from synthesis.corpus.store import Corpus
    from synthesis.learning.synthesize import checkpoint_for
    from synthesis.motion.files import save_motion

    out = Path(out)
    render = render or RenderSettings()
    corpus = Corpus.open(corpus_dir)
    phrases = choose_phrases(corpus, n_phrases, min_s=min_s, max_s=max_s)
    checkpoints = {m: checkpoint_for(m, models_dir)[0] for _, _, m in CONDITIONS if m}
    stamp = {
        "version": STAMP_VERSION,
        "corpus": corpus.fingerprint(),
        "models": {m: file_digest(path) for m, path in sorted(checkpoints.items())},
        "phrases": [u.id for u in phrases],
    }
    # Only settings that differ from the defaults, so the study's stamp stays as it always was.
    if changed := _changed_settings(render):
        stamp["render"] = changed
    manifest_path = out / "manifest.json"
    stamp_path = out / "stamp.json"
    if (
        manifest_path.exists()
        and stamp_path.exists()
        and json.loads(stamp_path.read_text()) == stamp
    ):
        log(f"stimuli: reusing {out} ({len(phrases)} phrases x {len(CONDITIONS)} conditions)")
        return manifest_path, False

    log(
        f"stimuli: synthesising and rendering {len(phrases)} phrases x {len(CONDITIONS)} conditions into {out}"
    )
    out.mkdir(parents=True, exist_ok=True)
    stamp_path.unlink(missing_ok=True)
    jobs, phrase_specs = [], []
    for index, utterance in enumerate(phrases):
        folder = out / utterance.id
        folder.mkdir(exist_ok=True)
        stimuli = []
        truth_path = folder / f"{RECORDING}.npz"  # written by clip_specs
        for name, motion in condition_motions(utterance, index, checkpoints, truth_path).items():
            if name != RECORDING:
                save_motion(folder / f"{name}.npz", motion)
            # The same rest-pose poster for every clip: a first frame would show each pose.
            jobs.append(
                RenderJob(
                    motion, folder, name, utterance.audio_path, settings=render, poster="rest"
                )
            )
            # Relative to the manifest's folder, as the manifest keeps them.
            stimuli.append(
                StimulusSpec(
                    condition=name,
                    mp4=Path(utterance.id, f"{name}.mp4"),
                    webm=Path(utterance.id, f"{name}.webm"),
                    poster=Path(utterance.id, f"{name}.png"),
                )
            )
        phrase_specs.append(
            PhraseSpec(
                key=utterance.id,
                text=utterance.transcript,
                timings=[[w.word, w.start_s, w.end_s] for w in utterance.words],
                audio=utterance.audio_path.resolve(),
                stimuli=stimuli,
            )
        )

    def clip(result) -> str:  # phrase/condition
        return f"{result.job.out_dir.name}/{result.job.stem}"

    def progress(done: int, total: int, result) -> None:
        said = f"({clip(result)})" if result.ok else f"FAILED {clip(result)}: {result.error}"
        log(f"  rendered {done}/{total} {said}")

    results = render_clips(jobs, workers=workers, progress=progress)
    if failed := [r for r in results if not r.ok]:
        raise ClipsFailed(
            f"{len(failed)} of {len(jobs)} clips did not render, in {out}: "
            + "; ".join(f"{clip(r)}: {r.error}" for r in failed)
        )
    notice = (
        " (procedural corpus: PROCEDURAL DATA, not recordings of people)"
        if corpus.procedural
        else ""
    )
    spec = ManifestSpec(
        slug=STUDY_SLUG,
        title=STUDY_TITLE,
        instructions=INSTRUCTIONS,
        scale="study",
        slider_start=50,
        phrases_per_participant=len(phrases),
        completion_url="",
        conditions=[(name, role) for name, role, _ in CONDITIONS],
        phrases=phrase_specs,
        source=f"{corpus.root}{notice}",
    )
    write_manifest(manifest_path, spec)
    stamp_path.write_text(json.dumps(stamp, indent=2) + "\n")
    return manifest_path, True


def definition(
    corpus_dir: Path,
    models_dir: Path,
    out: Path,
    *,
    n_phrases: int = N_PHRASES,
    min_s: float = MIN_S,
    max_s: float = MAX_S,
    render: "RenderSettings | None" = None,
) -> StudyDefinition:
    """The study's experiment: its conditions with their models, and ``n_phrases`` test phrases
    of ``min_s`` to ``max_s`` seconds whose recorded motion (at 25 fps) is written under ``out``.

    Raises StimuliError when the corpus has too few such phrases, CorpusError for a folder that
    is no corpus, FileNotFoundError for a missing checkpoint.
    """
    from renderer.render import RenderSettings
    from synthesis import FPS
    from synthesis.corpus.store import Corpus
    from synthesis.learning.synthesize import checkpoint_for
    from synthesis.motion.files import save_motion
    from synthesis.motion.maths import resample

    out = Path(out)
    render = render or RenderSettings()
    corpus = Corpus.open(corpus_dir)
    utterances = choose_phrases(corpus, n_phrases, min_s=min_s, max_s=max_s)
    checkpoints = {m: checkpoint_for(m, models_dir)[0] for _, _, m in CONDITIONS if m}
    stamp = {
        "version": STAMP_VERSION + 1,  # 3: made by the app's tasks
        "corpus": corpus.fingerprint(),
        "models": {m: file_digest(path) for m, path in sorted(checkpoints.items())},
        "phrases": [u.id for u in utterances],
    }
    if changed := _changed_settings(render):
        stamp["render"] = changed
    phrases = []
    for index, utterance in enumerate(utterances):
        motion_path = out / "motion" / f"{utterance.id}.npz"
        save_motion(motion_path, resample(utterance.motion, FPS))
        phrases.append(
            StudyPhrase(
                key=utterance.id,
                text=utterance.transcript,
                timings=[[w.word, w.start_s, w.end_s] for w in utterance.words],
                audio=utterance.audio_path.resolve(),
                motion=motion_path,
                random_words_seed=PHRASE_SEED + index,
            )
        )
    notice = " (PROCEDURAL DATA, not recordings of people)" if corpus.procedural else ""
    return StudyDefinition(
        slug=STUDY_SLUG,
        title=STUDY_TITLE,
        instructions=INSTRUCTIONS,
        scale="study",
        slider_start=50,
        conditions=tuple(
            (name, role, model, checkpoints[model].name if model else "")
            for name, role, model in CONDITIONS
        ),
        phrases=phrases,
        stamp=stamp,
        source=f"{corpus.root}{notice}",
        render=changed,
    )
