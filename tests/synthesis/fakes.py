"""Small real stand-ins the synthesis tests share: a tiny embedding and an in-memory corpus."""

import hashlib
from types import SimpleNamespace

import numpy as np

from synthesis.motion.maths import Motion
from synthesis.words.embeddings import WordVectors
from synthesis.words.timing import Word

TINY_WORDS = (
    "yes no maybe hello think well um did not say really okay sure right great the a you i "
    "we they it is was good bad there here what how"
).split()


def tiny_vectors(dim: int = 8, seed: int = 0) -> WordVectors:
    """A small real WordVectors: one random unit vector per word of TINY_WORDS."""
    rng = np.random.default_rng(seed)
    matrix = rng.normal(size=(len(TINY_WORDS), dim)).astype(np.float32)
    matrix /= np.linalg.norm(matrix, axis=1, keepdims=True)
    return WordVectors(matrix, TINY_WORDS, name=f"tiny-{dim}d")


class TinyCorpus:
    """Duck-typed stand-in for synthesis.corpus.store.Corpus over in-memory utterances.

    Motion at 100 fps follows the words: "yes" nods (rx), "no" shakes (ry), others are still,
    so a model that reads the words can beat one that does not.
    """

    procedural = True

    def __init__(self, n_utterances: int = 40, seed: int = 0, fps: float = 100.0):
        rng = np.random.default_rng(seed)
        self.utterances = [self._utterance(i, rng, fps) for i in range(n_utterances)]
        n_train, n_val = int(0.7 * n_utterances), int(0.15 * n_utterances)
        self._splits = {
            "train": self.utterances[:n_train],
            "val": self.utterances[n_train : n_train + n_val],
            "test": self.utterances[n_train + n_val :],
        }

    @staticmethod
    def _utterance(index, rng, fps):
        words, t = [], 0.1
        for _ in range(rng.integers(3, 7)):
            word = str(rng.choice(["yes", "no", "yes", "no", "maybe", "hello", "think", "well"]))
            length = float(rng.uniform(0.25, 0.5))
            words.append(Word(word, t, t + length))
            t += length + float(rng.choice([0.0, 0.1]))
        duration_s = t + 0.2
        times = np.arange(int(duration_s * fps)) / fps
        data = np.zeros((len(times), 6), np.float32)
        for w in words:
            inside = (times >= w.start_s) & (times < w.end_s)
            wave = 6 * np.sin(2 * np.pi * (times[inside] - w.start_s) / (w.end_s - w.start_s))
            if w.word == "yes":
                data[inside, 0] += wave
            elif w.word == "no":
                data[inside, 2] += wave
        data[:, 3] = 0.5 * data[:, 0]  # the head bobs with the nod and sways with the shake
        data[:, 4] = 0.5 * data[:, 2]
        data += rng.normal(0, 0.05, size=data.shape).astype(np.float32)
        return SimpleNamespace(id=f"u{index:03d}", words=words, motion=Motion(data, fps))

    def split(self, name):
        return self._splits[name]

    def fingerprint(self, split: str | None = None) -> str:
        digest = hashlib.sha256(b"" if split is None else split.encode())
        for u in self.utterances if split is None else self.split(split):
            digest.update(u.id.encode())
            digest.update(u.motion.data.tobytes())
        return digest.hexdigest()
