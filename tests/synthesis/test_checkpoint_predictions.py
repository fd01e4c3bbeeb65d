"""The committed checkpoints give the same motion as before the restructure.

``tests/data/checkpoint_predictions.npz`` was written by this module's ``compute()`` (first at
commit ce3b6ea, the last with the flat ``synthesis/`` layout; again on 2026-12-25 for the
checkpoints retrained on the ``procedural/2`` corpus) through the same public calls. If a change
to the models or the synthesis chain is meant to change predictions, regenerate it with
``python -m tests.synthesis.test_checkpoint_predictions`` and say so in the commit.
"""

import sys
from pathlib import Path

import numpy as np
import pytest

from synthesis.learning.synthesize import load_named, synthesize_words
from synthesis.words.embeddings import load_default
from synthesis.words.timing import Word

REFERENCE = Path(__file__).parents[1] / "data" / "checkpoint_predictions.npz"
MODELS_DIR = Path(__file__).parents[2] / "models"
WORDS = [
    Word("yeah", 0.10, 0.40),
    Word("i", 0.50, 0.60),
    Word("didn't", 0.60, 0.95),
    Word("really", 1.00, 1.35),
    Word("like", 1.35, 1.55),
    Word("all", 1.60, 1.85),
    Word("of", 1.85, 1.95),
    Word("it", 1.95, 2.10),
    Word("um", 2.30, 2.60),
    Word("you", 2.80, 2.95),
    Word("know", 2.95, 3.20),
]
NAMES = ("rnn", "rnn_random_words", "encdec", "encdec_attention")


def compute() -> dict[str, np.ndarray]:
    """Each named model's motion for WORDS over 3.5 s, with and without variance rescaling."""
    vectors = load_default()
    out = {}
    for name in NAMES:
        model, control = load_named(name, MODELS_DIR)
        for rescale in (True, False):
            motion = synthesize_words(
                WORDS,
                model,
                vectors,
                duration_s=3.5,
                random_words_seed=7 if control else None,
                rescale=rescale,
            )
            out[f"{name}_{'rescaled' if rescale else 'raw'}"] = motion.data
    return out


@pytest.fixture(scope="module")
def predictions():
    return compute()


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("variant", ["rescaled", "raw"])
def test_committed_checkpoint_predicts_as_before(predictions, name, variant):
    key = f"{name}_{variant}"
    with np.load(REFERENCE) as reference:
        expected = reference[key]
    assert predictions[key].shape == expected.shape
    np.testing.assert_allclose(predictions[key], expected, rtol=0, atol=1e-4)


if __name__ == "__main__":
    np.savez_compressed(REFERENCE, **compute())
    print(f"wrote {REFERENCE}", file=sys.stderr)
