"""A small experiment of real rendered stimuli for the CI-sized load run and the fault tests.

A procedural corpus of a few dozen utterances (PROCEDURAL DATA, eSpeak NG speech), the study's
four conditions made by the committed models, rendered at 64 px by the project's renderer and
written with their manifest by :func:`stimuli.study.build`. Built once into ``out`` and reused
(the build's stamp says when it is current).

    python -m bench.load.small OUT_DIR     # prints the manifest's path
"""

import os
import sys
from pathlib import Path

N_UTTERANCES = 40
N_PHRASES, MIN_S, MAX_S = 3, 1.5, 5.5
SIZE_PX = 64


def small_study(out: Path, log=lambda message: None) -> Path:
    """The manifest of a 3-phrase x 4-condition experiment under ``out`` (made when missing)."""
    os.environ.setdefault("PYOPENGL_PLATFORM", "egl")
    from renderer.render import RenderSettings
    from stimuli.study import build
    from synthesis import paths
    from synthesis.corpus.store import build_procedural

    out = Path(out)
    corpus = out / "corpus"
    if not (corpus / "manifest.json").exists():
        build_procedural(corpus, n_utterances=N_UTTERANCES, seed=0, workers=2)
    root = Path(__file__).resolve().parents[2]
    manifest, _ = build(
        corpus,
        root / paths.models_dir(),
        out / "stimuli",
        workers=2,
        log=log,
        n_phrases=N_PHRASES,
        min_s=MIN_S,
        max_s=MAX_S,
        render=RenderSettings(size_px=SIZE_PX),
    )
    return manifest


if __name__ == "__main__":
    print(small_study(Path(sys.argv[1]), log=print))
