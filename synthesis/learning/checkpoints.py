"""Checkpoints: a trained model with the statistics that turn its outputs into motion.

A checkpoint (format ``headmotion-checkpoint/1``) is one ``torch.save`` dictionary that
describes itself: the model kind and ``asdict`` of its config (enough to rebuild it), its
weights, the training data's normalisation statistics and variances, the seed, the corpus
fingerprint (of the whole corpus and of each split: ``make demo`` checks the test split's
against a corpus built for that split only) and the metrics. Training adds its resume state under ``"resume"``;
:func:`strip_checkpoint` removes it to keep a committed file small.
"""

from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import nn

from synthesis.learning.networks import (
    MODEL_KINDS,
    EncoderDecoderConfig,
    RNNConfig,
    build_model,
    config_from_dict,
)

CHECKPOINT_FORMAT = "headmotion-checkpoint/1"


@dataclass
class LoadedModel:
    """A trained model and everything needed to turn its outputs into motion.

    ``norm_out`` (a ``synthesis.motion.maths.NormStats`` over the 12 target features) maps normalised
    outputs back to degrees and millimetres (or their per-frame differences when ``target`` is
    "relative"); ``train_variance`` (12,) is the training set's per-feature variance within an
    utterance (``synthesis.motion.maths.within_sequence_variance``) in those units, used by the
    variance rescaling of the study's section 4.8.
    """

    kind: str  # one of MODEL_KINDS
    model: nn.Module  # in eval mode
    config: RNNConfig | EncoderDecoderConfig
    input_kind: str  # "repeated" or "interpolated" (RNN input features)
    target: str  # "absolute" or "relative"
    embedding: dict  # {"name", "dim", "fingerprint"}
    norm_out: Any  # synthesis.motion.maths.NormStats over the 12 target features
    train_variance: np.ndarray  # (12,) in original units
    mean_pose: np.ndarray  # (6,) training mean of the absolute motion, degrees and mm
    fps: float = 25.0
    seed: int = 0
    data_fingerprint: str = ""
    metrics: dict = field(default_factory=dict)
    split_fingerprints: dict = field(
        default_factory=dict
    )  # {split name: corpus.fingerprint(split)}
    path: Path | None = None


def checkpoint_dict(
    kind: str,
    config: RNNConfig | EncoderDecoderConfig,
    weights: dict[str, torch.Tensor],
    trained_on,
    *,
    seed: int,
    metrics: dict,
    extra: dict | None = None,
    created: str | None = None,
) -> dict:
    """The self-describing checkpoint dictionary (format ``headmotion-checkpoint/1``).

    ``weights`` is the model's state_dict. ``trained_on`` carries the training data's
    ``input_kind``, ``target``, ``embedding``, ``norm_out``, ``train_variance``, ``mean_pose``,
    ``fps``, ``data_fingerprint`` and ``split_fingerprints``: the ``PreparedData`` being trained on, or a
    :class:`LoadedModel`. ``extra`` keys (training's resume state) are added last.
    """
    import datetime
    import platform

    checkpoint = {
        "format": CHECKPOINT_FORMAT,
        "model": kind,
        "config": asdict(config),
        "input_kind": trained_on.input_kind,
        "target": trained_on.target,
        "embedding": dict(trained_on.embedding),
        "norm_out": trained_on.norm_out.to_dict(),
        "train_variance": [float(v) for v in trained_on.train_variance],
        "mean_pose": [float(v) for v in trained_on.mean_pose],
        "seed": int(seed),
        "data_fingerprint": trained_on.data_fingerprint,
        "split_fingerprints": dict(trained_on.split_fingerprints),
        "fps": float(trained_on.fps),
        "metrics": dict(metrics),
        "state_dict": {k: v.detach().cpu().clone() for k, v in weights.items()},
        "created": created or datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
        "versions": {
            "torch": str(torch.__version__),
            "numpy": np.__version__,
            "python": platform.python_version(),
        },
    }
    checkpoint.update(extra or {})
    return checkpoint


def save_checkpoint(path: str | Path, loaded: LoadedModel, *, extra: dict | None = None) -> Path:
    """Write ``loaded`` (plus ``extra`` keys) as a checkpoint at ``path``, atomically."""
    checkpoint = checkpoint_dict(
        loaded.kind,
        loaded.config,
        loaded.model.state_dict(),
        loaded,
        seed=loaded.seed,
        metrics=loaded.metrics,
        extra=extra,
    )
    return write_checkpoint(path, checkpoint)


def write_checkpoint(path: str | Path, checkpoint: dict) -> Path:
    """``torch.save`` to a partial file, then rename it: a reader never sees half a file."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    partial = path.with_name(path.name + ".partial")
    torch.save(checkpoint, partial)
    partial.replace(path)
    return path


def read_checkpoint(path: str | Path) -> dict:
    """The raw checkpoint dictionary, checked for its format; errors name the file."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"checkpoint {path} does not exist")
    try:
        checkpoint = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as error:
        raise ValueError(f"checkpoint {path} cannot be read: {error}") from None
    if not isinstance(checkpoint, dict) or checkpoint.get("format") != CHECKPOINT_FORMAT:
        found = checkpoint.get("format") if isinstance(checkpoint, dict) else type(checkpoint)
        raise ValueError(f"{path} is not a {CHECKPOINT_FORMAT} checkpoint (format: {found!r})")
    missing = [
        key for key in ("model", "config", "norm_out", "state_dict") if key not in checkpoint
    ]
    if missing:
        raise ValueError(f"checkpoint {path} lacks {', '.join(missing)}")
    if checkpoint["model"] not in MODEL_KINDS:
        raise ValueError(f"checkpoint {path}: unknown model kind {checkpoint['model']!r}")
    return checkpoint


def loaded_from_dict(
    checkpoint: dict, path: Path | None = None, *, model: nn.Module | None = None
) -> LoadedModel:
    """The :class:`LoadedModel` (in eval mode) a checkpoint dictionary describes.

    The one place a LoadedModel is assembled, for a file read back and for a model just trained.
    ``model``, when given, must be built from the checkpoint's config: the weights are loaded
    into it (training passes its own) instead of into a newly built one.
    """
    from synthesis.motion.maths import NormStats

    kind = checkpoint["model"]
    config = config_from_dict(kind, checkpoint["config"])
    if model is None:
        model = build_model(kind, config)
    model.load_state_dict(checkpoint["state_dict"])
    model.eval()
    return LoadedModel(
        kind=kind,
        model=model,
        config=config,
        input_kind=checkpoint.get("input_kind", "interpolated"),
        target=checkpoint.get("target", "absolute"),
        embedding=dict(checkpoint.get("embedding", {})),
        norm_out=NormStats.from_dict(checkpoint["norm_out"]),
        train_variance=np.asarray(checkpoint["train_variance"], dtype=np.float64),
        mean_pose=np.asarray(checkpoint.get("mean_pose", [0.0] * 6), dtype=np.float64),
        fps=float(checkpoint.get("fps", 25.0)),
        seed=int(checkpoint.get("seed", 0)),
        data_fingerprint=checkpoint.get("data_fingerprint", ""),
        metrics=dict(checkpoint.get("metrics", {})),
        split_fingerprints=dict(checkpoint.get("split_fingerprints", {})),
        path=path,
    )


def load_checkpoint(path: str | Path) -> LoadedModel:
    """Load a checkpoint (from :func:`save_checkpoint` or training), rebuilt from its config."""
    path = Path(path)
    return loaded_from_dict(read_checkpoint(path), path)


def strip_checkpoint(path: str | Path, out: str | Path | None = None) -> Path:
    """Drop the resume state (optimizer, current weights) to keep a committed checkpoint small."""
    checkpoint = read_checkpoint(path)
    for key in ("resume", "optimizer"):
        checkpoint.pop(key, None)
    return write_checkpoint(out or path, checkpoint)
