"""How far forced alignment (``synthesis.words.align``) falls from known word timings, and how
fast it runs: eSpeak NG speaks each phrase, so the true onsets are known.

    python -m bench.bench_align

Prints the median, 90th percentile and largest onset error over every word, and the seconds of
speech aligned per second. Speech from eSpeak NG is not people's speech: on recordings the error
is larger (issue 24 measured a median of 10 ms against a Montreal Forced Aligner TextGrid of one
conversational take).
"""

import tempfile
import time
from pathlib import Path

import numpy as np

PHRASES = [
    "I think we should go home now, before the rain starts again this evening.",
    "She said the train was late, so they waited on the platform for an hour.",
    "Could you tell me where the nearest station is, please?",
    "Well, I don't know, maybe we could try the other road tomorrow morning.",
    "The children played in the garden until it was far too dark to see.",
]


def main() -> None:
    from synthesis.words.align import align
    from synthesis.words.tts import speak

    errors, speech_s, align_s = [], 0.0, 0.0
    with tempfile.TemporaryDirectory(prefix="bench-align-") as folder:
        for i, text in enumerate(PHRASES):
            speech = speak(text)
            path = Path(folder) / f"p{i}.wav"
            speech.write_wav(path)
            start = time.perf_counter()
            result = align(path, text)
            align_s += time.perf_counter() - start
            speech_s += speech.duration_s
            if [w.word for w in result.words] != [w.word for w in speech.words]:
                raise SystemExit(f"phrase {i}: the aligned words differ from the spoken ones")
            errors += [
                abs(a.start_s - t.start_s) for a, t in zip(result.words, speech.words, strict=True)
            ]
    ms = np.array(errors) * 1000
    print(
        f"{len(ms)} words of {len(PHRASES)} phrases: onset error median {np.median(ms):.0f} ms, "
        f"90th percentile {np.percentile(ms, 90):.0f} ms, largest {ms.max():.0f} ms"
    )
    print(f"{speech_s:.1f} s of speech aligned in {align_s:.2f} s ({speech_s / align_s:.1f}x)")


if __name__ == "__main__":
    main()
