"""Captions for a clip: a WebVTT track of the phrase's words, timed from its word timings.

WebVTT is the W3C format a ``<track kind="captions">`` element reads: the line ``WEBVTT``, a
blank line, then cues of ``start --> end`` and their text, each ended by a blank line; times
are ``hh:mm:ss.ttt``; ``&``, ``<`` and ``>`` in the text are written as character references.
Words go into cues of at most :data:`MAX_WORDS` words and :data:`MAX_CUE_S` seconds, a cue
from its first word's start to its last word's end, so that a line is read as it is spoken.

:func:`padded` brings a track to a given byte size with a trailing ``NOTE`` block (a comment
every reader skips), so that a phrase's tracks, the attention check's among them, are one size
on the wire, as its clips are (docs/architecture.md, Contracts: stimulus files).
"""

from collections.abc import Sequence

MAX_WORDS = 7
MAX_CUE_S = 3.5
HEADER = "WEBVTT\n\n"


def timestamp(seconds: float) -> str:
    millis = max(0, round(seconds * 1000))
    hours, rest = divmod(millis, 3_600_000)
    minutes, rest = divmod(rest, 60_000)
    secs, millis = divmod(rest, 1000)
    return f"{hours:02d}:{minutes:02d}:{secs:02d}.{millis:03d}"


def escape(text: str) -> str:
    return text.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")


def cues_from_timings(
    timings: Sequence[Sequence], max_words: int = MAX_WORDS, max_cue_s: float = MAX_CUE_S
) -> list[tuple[float, float, str]]:
    """``(start_s, end_s, text)`` cues from ``[word, start_s, end_s]`` rows, in order."""
    cues, words, start, end = [], [], None, None
    for word, word_start, word_end in timings:
        word_start, word_end = float(word_start), float(word_end)
        if words and (len(words) >= max_words or word_end - start > max_cue_s):
            cues.append((start, end, " ".join(words)))
            words = []
        if not words:
            start = word_start
        words.append(str(word))
        end = word_end
    if words:
        cues.append((start, end, " ".join(words)))
    return cues


def webvtt(cues: Sequence[tuple[float, float, str]]) -> str:
    """The WebVTT text of ``cues`` (``(start_s, end_s, text)``)."""
    blocks = [
        f"{timestamp(s)} --> {timestamp(max(e, s + 0.001))}\n{escape(t)}\n" for s, e, t in cues
    ]
    return HEADER + "\n".join(blocks)


def padded(track: str, size: int) -> bytes:
    """``track`` as UTF-8, brought to ``size`` bytes with a final NOTE block (ValueError when it
    is longer than ``size`` already or too short for the block)."""
    data = track.encode("utf-8")
    if len(data) == size:
        return data
    note = b"\nNOTE "
    room = size - len(data) - len(note) - 1
    if room < 0:
        raise ValueError(f"a track of {len(data)} bytes cannot be padded to {size}")
    return data + note + b"-" * room + b"\n"


def padded_size(tracks: Sequence[str]) -> int:
    """The one size every track of ``tracks`` can be padded to."""
    longest = max(len(t.encode("utf-8")) for t in tracks)
    return longest + len(b"\nNOTE ") + 1 + 16
