"""Long takes cut into utterances: where to cut, and the pieces' words, frames and times.

A published corpus records takes of minutes; the study's utterances are sentences of seconds. A
take is cut between two words when the silence between them lasts at least
:attr:`CutRule.min_silence_s` (0.5 s by default), and after a word that ends a sentence (``.``,
``?``, ``!`` or ``…``, then perhaps a closing quote or bracket) when the words carry punctuation,
whatever the silence. The cut lies in the middle of the silence; a silence longer than twice
:data:`MAX_EDGE_SILENCE_S` is not kept whole: each piece keeps that much of it, and the middle is
left out (a listener's long pause is not an utterance). The take's own start and end stay where
they are. Cut times fall on frame boundaries (the earlier frame), so motion, audio and words are
cut at one instant; each piece's words are shifted to its start.
"""

import math
import re
from collections.abc import Collection, Sequence
from dataclasses import dataclass

from synthesis.words.timing import Word

DEFAULT_MIN_SILENCE_S = 0.5
"""A silence at least this long between two words cuts a take."""

MAX_EDGE_SILENCE_S = 1.0
"""At a cut, a piece keeps at most this much of the silence beside it."""

SENTENCE_END = re.compile(r"(?:[.?!\u2026])[\"'\u201d\u2019)\]]*$")
"""A word that ends a sentence: its text ends with one of ``. ? ! …`` (then closing marks)."""


@dataclass(frozen=True)
class CutRule:
    """Where takes are cut: at silences of at least ``min_silence_s`` (0 or None: never), and
    after sentence ends when ``sentences``."""

    min_silence_s: float | None = DEFAULT_MIN_SILENCE_S
    sentences: bool = True

    def describe(self) -> str:
        """The rule in words, for the import report."""
        where = []
        if self.min_silence_s:
            where.append(f"at silences of at least {self.min_silence_s:g} s")
        if self.sentences:
            where.append("after words that end a sentence (. ? !)")
        if not where:
            return "takes kept whole (no cuts)"
        return (
            "takes cut " + " and ".join(where) + f"; a piece keeps at most "
            f"{MAX_EDGE_SILENCE_S:g} s of the silence at a cut"
        )


DEFAULT_CUT = CutRule()
"""The rule ``corpus import`` cuts takes by unless told otherwise."""


@dataclass(frozen=True)
class Piece:
    """One utterance cut from a take: frames ``[first_frame, end_frame)`` of its motion, the
    same span in seconds of the take, and its words with times from the piece's start."""

    first_frame: int
    end_frame: int
    start_s: float  # in the take
    end_s: float  # in the take
    words: list[Word]  # times from start_s

    @property
    def duration_s(self) -> float:
        return self.end_s - self.start_s


def sentence_ends(words: Sequence[Word]) -> set[int]:
    """Indices of the words whose text ends a sentence (:data:`SENTENCE_END`)."""
    return {i for i, w in enumerate(words) if SENTENCE_END.search(w.word)}


def cut_points(
    words: Sequence[Word], rule: CutRule, ends: Collection[int] | None = None
) -> list[int]:
    """The indices ``i`` after which the take is cut (between word ``i`` and ``i + 1``).

    ``ends`` are the sentence ends (default: :func:`sentence_ends` of the words' text), for words
    whose punctuation was kept elsewhere (a transcript beside aligned words).
    """
    ends = sentence_ends(words) if ends is None else set(ends)
    cuts = []
    for i in range(len(words) - 1):
        silence_s = words[i + 1].start_s - words[i].end_s
        if (rule.min_silence_s and silence_s >= rule.min_silence_s) or (
            rule.sentences and i in ends
        ):
            cuts.append(i)
    return cuts


def cut_take(
    words: Sequence[Word],
    n_frames: int,
    fps: float,
    rule: CutRule,
    ends: Collection[int] | None = None,
) -> list[Piece]:
    """The pieces of a take of ``n_frames`` at ``fps`` whose words are ``words`` (see the module
    docstring); one piece, the whole take, when nothing is cut. ``ends`` as for
    :func:`cut_points`."""
    duration_s = n_frames / fps
    spans = []  # (start_s, end_s, first word, last word + 1) in the take
    start_s, first = 0.0, 0
    for i in cut_points(words, rule, ends):
        before, after = words[i].end_s, words[i + 1].start_s
        middle = (before + after) / 2
        spans.append((start_s, min(middle, before + MAX_EDGE_SILENCE_S), first, i + 1))
        start_s, first = max(middle, after - MAX_EDGE_SILENCE_S), i + 1
    spans.append((start_s, duration_s, first, len(words)))

    pieces = []
    for span_start_s, span_end_s, a, b in spans:
        # The earlier frame at both ends: a piece's words never start before it does.
        first_frame = min(n_frames, math.floor(span_start_s * fps + 1e-9))
        end_frame = n_frames if span_end_s >= duration_s else math.floor(span_end_s * fps + 1e-9)
        end_frame = max(end_frame, first_frame + 1)
        offset_s = first_frame / fps
        shifted = [
            Word(w.word, max(0.0, w.start_s - offset_s), w.end_s - offset_s) for w in words[a:b]
        ]
        pieces.append(Piece(first_frame, end_frame, offset_s, end_frame / fps, shifted))
    return pieces


def left_out_s(pieces: Sequence[Piece], duration_s: float) -> float:
    """Seconds of the take that no piece holds (long silences' middles)."""
    return max(0.0, duration_s - sum(p.duration_s for p in pieces))
