"""Word timings: ``(word, start_s, end_s)`` in seconds, in order, non-overlapping; gaps are silence."""

from typing import NamedTuple


class Word(NamedTuple):
    """One timed word. Times are in seconds from the start of the utterance."""

    word: str
    start_s: float
    end_s: float
