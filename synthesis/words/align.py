"""Word timings for a recording with a transcript but none of its own: forced alignment.

The aligners the field uses (the Montreal Forced Aligner, Gentle) do not install with pip here;
PocketSphinx does, and its wheel carries an English acoustic model and the CMU pronouncing
dictionary. :func:`align` reads the WAV (any rate, any PCM or float format SciPy reads, the
first channel), resamples it to 16 kHz, and aligns the transcript's words to it with
PocketSphinx's forced alignment (``set_align_text``), 10-ms frames.

A word the dictionary does not have cannot be placed: it is reported in
:attr:`Alignment.unplaced`, with its position, and left out of the timings, never given a
guessed time. When the decoder cannot fit the words to the audio at all (the transcript is of
other speech, or the audio is silent), :class:`AlignError` says so.

On eSpeak NG speech, whose word timings are known, word onsets came out a median 12 ms from the
true ones (90th percentile 48 ms; ``python -m bench.bench_align``), and
tests/synthesis/test_align.py checks the median under 30 ms. Issue 24 measured 10 ms (90th
percentile 40 ms) against a Montreal Forced Aligner TextGrid of a 64-s conversational take.
"""

import re
from dataclasses import dataclass, field
from math import gcd
from pathlib import Path

import numpy as np

from synthesis.words.text import tokenise
from synthesis.words.timing import Word

RATE = 16_000  # Hz: the acoustic model's
FRAME_S = 0.01  # PocketSphinx's frame


class AlignError(ValueError):
    """The transcript could not be aligned to the audio (what went wrong is in the message)."""


@dataclass(frozen=True)
class Alignment:
    words: list[Word]  # the placed words, in order, with their times
    unplaced: list[tuple[int, str]] = field(
        default_factory=list
    )  # (index, word) not in the dictionary


def _pcm16k(audio: Path) -> bytes:
    from scipy.io import wavfile
    from scipy.signal import resample_poly

    try:
        rate, samples = wavfile.read(audio)
    except (OSError, ValueError) as error:
        raise AlignError(f"{audio}: not a WAV file SciPy can read ({error})") from None
    samples = np.asarray(samples)
    if samples.ndim == 2:
        samples = samples[:, 0]
    if samples.size == 0:
        raise AlignError(f"{audio}: no samples")
    if np.issubdtype(samples.dtype, np.integer):
        info = np.iinfo(samples.dtype)
        middle = (int(info.max) + int(info.min) + 1) / 2  # 0, or 128 for unsigned 8-bit
        scaled = (samples.astype(np.float64) - middle) / (info.max - middle)
    else:
        scaled = samples.astype(np.float64)
    if rate != RATE:
        g = gcd(RATE, int(rate))
        scaled = resample_poly(scaled, RATE // g, int(rate) // g)
    return (np.clip(scaled, -1.0, 1.0) * 32767).astype(np.int16).tobytes()


def align(audio: str | Path, transcript: str) -> Alignment:
    """The words of ``transcript`` timed on the WAV ``audio`` (see the module docstring).
    Raises AlignError for audio it cannot read, a transcript with no word the dictionary has,
    or words that cannot be fitted to the audio; TextError (ValueError) for an empty
    transcript."""
    from pocketsphinx import Decoder

    words = tokenise(transcript).words
    pcm = _pcm16k(Path(audio))
    # Wide beams: forced alignment keeps every path the transcript allows (the defaults, tuned
    # for recognition, pruned whole eSpeak NG sentences to no alignment at all).
    decoder = Decoder(
        samprate=RATE, bestpath=False, loglevel="FATAL", beam=1e-80, wbeam=1e-60, pbeam=1e-80
    )
    known, unplaced = [], []
    for index, word in enumerate(words):
        (known if decoder.lookup_word(word) is not None else unplaced).append((index, word))
    if not known:
        raise AlignError("no word of the transcript is in the aligner's English dictionary")
    decoder.set_align_text(" ".join(word for _, word in known))
    decoder.start_utt()
    decoder.process_raw(pcm, full_utt=True)
    decoder.end_utt()
    segments = decoder.seg()
    placed = [
        s for s in (segments or []) if not s.word.startswith(("<", "[")) and s.word != "(NULL)"
    ]
    if len(placed) != len(known):
        raise AlignError(
            f"aligned {len(placed)} of {len(known)} words: the transcript may not be of this audio"
        )
    timed = []
    for (_, word), segment in zip(known, placed, strict=True):
        if re.sub(r"\(\d+\)$", "", segment.word) != word:
            raise AlignError(f"the aligner returned {segment.word!r} where {word!r} was expected")
        start = segment.start_frame * FRAME_S
        timed.append(Word(word, start, max((segment.end_frame + 1) * FRAME_S, start + FRAME_S)))
    return Alignment(timed, unplaced)
