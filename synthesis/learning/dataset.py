"""From corpus utterances to the arrays the models train on, cached on disk.

Each utterance becomes an :class:`Example` at 25 fps: the motion resampled from its native rate
(T frames), per-frame input features over the same T frames, the 12 target features (the six
motion features, absolute or relative, with their deltas) and the per-word sequence the
encoder-decoders read. Targets are normalised with statistics fitted on the train split only.
"""

import hashlib
import json
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import torch

from synthesis import FPS
from synthesis.corpus.store import SPLITS
from synthesis.learning.names import TARGETS
from synthesis.words.timing import Word

CACHE_VERSION = 1


@dataclass
class Example:
    """One utterance, ready for a model. T frames at ``fps``, N prepared words."""

    id: str
    words: list[Word]  # prepared words (lower-case, hesitations as "um", contractions split)
    inputs: np.ndarray  # (T, dim) float32 per-frame embeddings (repeated or interpolated)
    word_vectors: np.ndarray  # (N, dim) float32, one per prepared word
    durations_s: np.ndarray  # (N,) float32 word durations in seconds
    timing: (
        np.ndarray
    )  # (T, 2) float32: duration s of the word spoken at the frame, fraction elapsed
    motion: np.ndarray  # (T, 6) float32 absolute motion, degrees and mm
    targets_raw: np.ndarray  # (T, 12) float32 target features in original units
    targets: np.ndarray = field(default=None)  # (T, 12) float32 normalised targets

    @property
    def n_frames(self) -> int:
        return self.motion.shape[0]


@dataclass
class PreparedData:
    """Examples per split with the train-split statistics that go into a checkpoint."""

    splits: dict[str, list[Example]]  # "train", "val", "test"
    norm_out: object  # synthesis.motion.maths.NormStats over the 12 target features (train split)
    train_variance: (
        np.ndarray
    )  # (12,) mean within-sequence variance of the train targets, original units
    mean_pose: np.ndarray  # (6,) mean absolute motion over the train split
    input_kind: str
    target: str
    fps: float
    data_fingerprint: str  # corpus fingerprint
    embedding: dict  # {"name", "dim", "fingerprint"}
    split_fingerprints: dict = field(
        default_factory=dict
    )  # {split name: Corpus.fingerprint(split)}


def frame_timing(words: Sequence[Word], n_frames: int, fps: float = FPS) -> np.ndarray:
    """(T, 2) float32: for each frame at time t/fps, the spoken word's duration in seconds and
    the fraction of it elapsed; zeros in silence."""
    timing = np.zeros((n_frames, 2), dtype=np.float32)
    times_s = np.arange(n_frames) / fps
    for word in words:
        duration_s = word.end_s - word.start_s
        if duration_s <= 0:
            continue
        inside = (times_s >= word.start_s) & (times_s < word.end_s)
        timing[inside, 0] = duration_s
        timing[inside, 1] = (times_s[inside] - word.start_s) / duration_s
    return timing


def target_features(motion_6: np.ndarray, target: str) -> np.ndarray:
    """(T, 6) absolute motion -> (T, 12) targets: absolute or relative, with deltas appended."""
    from synthesis.motion.maths import to_relative, with_deltas

    if target not in TARGETS:
        raise ValueError(f"unknown target {target!r}; expected one of {', '.join(TARGETS)}")
    base = motion_6 if target == "absolute" else to_relative(motion_6)
    return np.asarray(with_deltas(base), dtype=np.float32)


def example_from_words(
    words: Sequence[Word],
    vectors,
    n_frames: int,
    input_kind: str,
    *,
    motion: np.ndarray | None = None,
    target: str = "absolute",
    fps: float = FPS,
    id: str = "",
) -> Example:
    """An :class:`Example` (targets not yet normalised) of ``n_frames`` frames at ``fps`` for
    prepared ``words``: the one way model inputs are built, for training and for synthesis.

    ``motion`` (n_frames, 6) is the recorded absolute motion at ``fps``, from which the
    ``target`` features are made; without it (synthesis: nothing recorded) motion and targets
    are zeros. Raises ValueError when ``motion`` has another number of frames.
    """
    from synthesis.learning.features import frame_features, word_sequence

    if motion is None:
        motion = np.zeros((n_frames, 6), np.float32)
    motion = np.asarray(motion, dtype=np.float32)
    if motion.shape != (n_frames, 6):
        raise ValueError(f"motion must have shape ({n_frames}, 6), got {motion.shape}")
    inputs = frame_features(words, vectors, n_frames, input_kind, fps=fps)
    word_vectors, durations_frames = word_sequence(words, vectors, fps=fps)
    return Example(
        id=id,
        words=list(words),
        inputs=np.asarray(inputs, dtype=np.float32),
        word_vectors=np.asarray(word_vectors, dtype=np.float32).reshape(-1, vectors.dim),
        durations_s=np.asarray(durations_frames, dtype=np.float32) / fps,
        timing=frame_timing(words, n_frames, fps),
        motion=motion,
        targets_raw=target_features(motion, target),
    )


def make_example(utterance, vectors, input_kind: str, target: str, fps: float = FPS) -> Example:
    """One corpus utterance -> :class:`Example` (targets not yet normalised): its motion
    resampled to ``fps`` and its words prepared against ``vectors``."""
    from synthesis.motion.maths import resample
    from synthesis.words.text import prepare_words

    motion = resample(utterance.motion, fps).data
    words = prepare_words(utterance.words, vectors)
    return example_from_words(
        words,
        vectors,
        motion.shape[0],
        input_kind,
        motion=motion,
        target=target,
        fps=fps,
        id=utterance.id,
    )


def normalise_examples(examples: Sequence[Example], norm_out) -> None:
    """Fill each example's ``targets`` with ``norm_out.normalise(targets_raw)`` in place."""
    for example in examples:
        example.targets = np.asarray(norm_out.normalise(example.targets_raw), dtype=np.float32)


def cache_key(corpus_fingerprint: str, embedding_fingerprint: str, input_kind, target, fps):
    """The hex digest that names a cache file for these choices."""
    text = json.dumps(
        [CACHE_VERSION, corpus_fingerprint, embedding_fingerprint, input_kind, target, float(fps)]
    )
    return hashlib.sha256(text.encode()).hexdigest()[:20]


def prepare(
    corpus,
    vectors,
    *,
    input_kind: str = "interpolated",
    target: str = "absolute",
    fps: float = FPS,
    cache_dir: str | Path | None = None,
) -> PreparedData:
    """Examples for the corpus's train, val and test splits, normalised on train only.

    Cached under ``cache_dir`` keyed by (corpus fingerprint, embedding fingerprint, input kind,
    target, fps); ``cache_dir=None`` disables the cache. Raises ValueError for an unknown target
    or input kind, or when the train split is empty.
    """
    from synthesis.learning.features import INPUT_KINDS
    from synthesis.motion.maths import NormStats, within_sequence_variance

    if input_kind not in INPUT_KINDS:
        raise ValueError(f"unknown input kind {input_kind!r}; expected one of {INPUT_KINDS}")
    if target not in TARGETS:
        raise ValueError(f"unknown target {target!r}; expected one of {', '.join(TARGETS)}")
    corpus_fp = corpus.fingerprint()
    embedding = {
        "name": vectors.name,
        "dim": int(vectors.dim),
        "fingerprint": vectors.fingerprint(),
    }
    cache_path = None
    if cache_dir is not None:
        key = cache_key(corpus_fp, embedding["fingerprint"], input_kind, target, fps)
        cache_path = Path(cache_dir) / f"{key}.npz"
        if cache_path.is_file():
            splits = _read_cache(cache_path)
        else:
            splits = None
    else:
        splits = None
    if splits is None:
        splits = {
            name: [make_example(u, vectors, input_kind, target, fps) for u in corpus.split(name)]
            for name in SPLITS
        }
        if cache_path is not None:
            _write_cache(cache_path, splits)
    if not splits["train"]:
        raise ValueError("the corpus's train split is empty; nothing to fit statistics on")
    train_raw = [e.targets_raw for e in splits["train"]]
    norm_out = NormStats.fit(train_raw)
    for examples in splits.values():
        normalise_examples(examples, norm_out)
    return PreparedData(
        splits=splits,
        norm_out=norm_out,
        train_variance=np.asarray(within_sequence_variance(train_raw), dtype=np.float64),
        mean_pose=np.concatenate([e.motion for e in splits["train"]]).mean(axis=0),
        input_kind=input_kind,
        target=target,
        fps=float(fps),
        data_fingerprint=corpus_fp,
        embedding=embedding,
        split_fingerprints={name: corpus.fingerprint(name) for name in SPLITS},
    )


_ARRAYS = ("inputs", "word_vectors", "durations_s", "timing", "motion", "targets_raw")


def _write_cache(path: Path, splits: dict[str, list[Example]]) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    arrays = {}
    meta = {}
    for name, examples in splits.items():
        meta[name] = [
            {
                "id": e.id,
                "words": [list(w) for w in e.words],
                "T": e.n_frames,
                "N": len(e.word_vectors),
            }
            for e in examples
        ]
        for array_name in _ARRAYS:
            parts = [getattr(e, array_name) for e in examples]
            arrays[f"{name}/{array_name}"] = (
                np.concatenate(parts) if parts else np.zeros((0,), np.float32)
            )
    arrays["meta"] = np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8)
    partial = path.with_name(path.name + ".partial.npz")
    np.savez(partial, **arrays)
    partial.replace(path)


def _read_cache(path: Path) -> dict[str, list[Example]] | None:
    """The cached splits, or None when the file is unreadable (it is then rebuilt)."""
    try:
        with np.load(path) as data:
            meta = json.loads(data["meta"].tobytes().decode())
            arrays = {key: data[key] for key in data.files if key != "meta"}
    except (OSError, ValueError, KeyError):
        return None
    splits = {}
    for name, entries in meta.items():
        examples, t0, n0 = [], 0, 0
        for entry in entries:
            t1, n1 = t0 + entry["T"], n0 + entry["N"]
            per_word = {"word_vectors", "durations_s"}
            values = {
                a: arrays[f"{name}/{a}"][n0:n1] if a in per_word else arrays[f"{name}/{a}"][t0:t1]
                for a in _ARRAYS
            }
            words = [Word(w, float(s), float(e)) for w, s, e in entry["words"]]
            examples.append(Example(id=entry["id"], words=words, **values))
            t0, n0 = t1, n1
        splits[name] = examples
    return splits


@dataclass
class Batch:
    """A padded batch. B sequences, T the longest in frames, N the most words."""

    inputs: torch.Tensor  # (B, T, dim)
    targets: torch.Tensor  # (B, T, 12) normalised
    lengths: torch.Tensor  # (B,) int64 frames
    mask: torch.Tensor  # (B, T) bool, True on real frames
    words: torch.Tensor  # (B, N, dim)
    word_lengths: torch.Tensor  # (B,) int64, at least 1 (an empty utterance reads one zero word)
    durations_s: torch.Tensor  # (B, N)
    timing: torch.Tensor  # (B, T, 2)


def collate(examples: Sequence[Example]) -> Batch:
    """Pad a list of examples into one :class:`Batch` (targets zero where not yet set)."""
    if not examples:
        raise ValueError("cannot collate an empty list of examples")
    b = len(examples)
    t = max(e.n_frames for e in examples)
    n = max(max(len(e.word_vectors) for e in examples), 1)
    dim = examples[0].inputs.shape[1]
    inputs = np.zeros((b, t, dim), np.float32)
    n_out = examples[0].targets_raw.shape[1]
    targets = np.zeros((b, t, n_out), np.float32)
    timing = np.zeros((b, t, 2), np.float32)
    words = np.zeros((b, n, dim), np.float32)
    durations = np.zeros((b, n), np.float32)
    for i, e in enumerate(examples):
        inputs[i, : e.n_frames] = e.inputs
        if e.targets is not None:
            targets[i, : e.n_frames] = e.targets
        timing[i, : e.n_frames] = e.timing
        words[i, : len(e.word_vectors)] = e.word_vectors
        durations[i, : len(e.word_vectors)] = e.durations_s
    lengths = torch.tensor([e.n_frames for e in examples], dtype=torch.int64)
    return Batch(
        inputs=torch.from_numpy(inputs),
        targets=torch.from_numpy(targets),
        lengths=lengths,
        mask=torch.arange(t)[None] < lengths[:, None],
        words=torch.from_numpy(words),
        word_lengths=torch.tensor(
            [max(len(e.word_vectors), 1) for e in examples], dtype=torch.int64
        ),
        durations_s=torch.from_numpy(durations),
        timing=torch.from_numpy(timing),
    )


def bucketed_batches(
    examples: Sequence[Example], batch_size: int, rng: np.random.Generator | None = None
) -> Iterator[Batch]:
    """Batches of similar-length sequences (little padding), in random order when ``rng`` given.

    Sequences are sorted by length (with a random jitter of up to a few frames, so batches differ
    between epochs), cut into groups of ``batch_size`` and the groups shuffled.
    """
    if batch_size < 1:
        raise ValueError(f"batch_size must be at least 1, got {batch_size}")
    lengths = np.array([e.n_frames for e in examples], dtype=np.float64)
    if rng is not None:
        lengths = lengths + rng.uniform(0, 5, size=len(lengths))
    order = np.argsort(lengths, kind="stable")
    groups = [order[i : i + batch_size] for i in range(0, len(order), batch_size)]
    if rng is not None:
        rng.shuffle(groups)
    for group in groups:
        yield collate([examples[i] for i in group])
