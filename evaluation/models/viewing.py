"""What counts as having watched a page: the server's rule over its own record of the page.

The page's script reports each play's start and end, and each slider value the participant sets.
Every report carries the page's sequence number (the browser's order of events) and what the
browser measured: its monotonic clock at the event and, at a play's end, how much of the clip the
media element's played ranges cover. The server records when each report first *arrived*.

Arrival times are not play times: a report can be delayed, lost and retried, or overtaken by a
later one. So the rule never compares two arrivals. It uses the browser's account for the length
of each play, and the server's clock only for a bound that delay cannot break: a report arrives
after the event it reports, and the clips of a page play one at a time after the page was shown,
so the end of the k-th clip watched whole (in the browser's order) cannot arrive sooner after the
page was first shown than the first k clips take to play. A page reported at once fails that
bound; a patient script that waits each clip's length and reports a consistent account passes
it, as it always could (attention checks catch those). docs/viewing.md says what is accepted,
refused and why.

Times here are viewing-clock seconds: server seconds since the page was first shown, and browser
seconds, both multiplied by SURVEY_VIEWING_CLOCK_SCALE (1 outside benchmarks and tests, where
the page plays its clips that many times faster).
"""

from dataclasses import dataclass, field

# A play measured by the browser is a little shorter or longer than the clip: the ``playing``
# event may come a frame late (the page corrects for it from the element's currentTime), the
# ``ended`` event a frame or two after the last frame, and a WebM and an MP4 of one clip differ by
# up to a frame. A fifth of a second covers that; 4 % of a long clip refuses playback more than
# about 4 % fast (playbackRate 1.05 on a 6 s clip is 0.29 s short) or any skip. The larger of the
# two applies. The server-side bound uses the same tolerance per clip.
TOLERANCE_S = 0.2
TOLERANCE_FRACTION = 0.04


def tolerance_s(duration_s: float) -> float:
    """How much shorter than ``duration_s`` a play may measure and still count as whole."""
    return max(TOLERANCE_S, TOLERANCE_FRACTION * duration_s)


@dataclass(frozen=True)
class Event:
    """One play's start or end as the server recorded it.

    ``seq``: the page's number for the report; ``arrived_s``: viewing seconds from the page's
    first showing to the report's first arrival; ``client_s``: the browser's monotonic clock at
    the event (viewing seconds; None for reports that carried none); ``covered_s`` (an end only):
    seconds of the clip the media element's played ranges covered at the end.
    """

    seq: int
    arrived_s: float
    client_s: float | None = None
    covered_s: float | None = None


@dataclass(frozen=True)
class Clip:
    """What the server recorded of one clip on one page.

    ``starts`` and ``ends`` map the browser's number of each play (from 1) to its reports;
    ``slider`` is the last value set (by sequence, not by arrival), None while never touched, and
    ``slider_seq`` the sequence number of the report that set it.
    """

    letter: str
    duration_s: float
    starts: dict[int, Event] = field(default_factory=dict)
    ends: dict[int, Event] = field(default_factory=dict)
    slider: int | None = None
    slider_seq: int = 0

    def measured_s(self, play: int) -> float | None:
        """Browser seconds from play ``play``'s start to its end (pauses included); None when
        either report is missing or carried no browser time."""
        start, end = self.starts.get(play), self.ends.get(play)
        if start is None or end is None or start.client_s is None or end.client_s is None:
            return None
        return end.client_s - start.client_s

    def is_whole(self, play: int) -> bool:
        """Whether the browser's account of ``play`` is a whole play: it lasted the clip and
        its played ranges cover the clip, each within :func:`tolerance_s`."""
        shortest = self.duration_s - tolerance_s(self.duration_s)
        measured = self.measured_s(play)
        covered = self.ends[play].covered_s if play in self.ends else None
        return measured is not None and measured >= shortest and (covered or 0.0) >= shortest

    def whole_ends(self) -> list[Event]:
        """The end reports of the plays that are whole by the browser's account."""
        return [self.ends[n] for n in sorted(self.ends) if self.is_whole(n)]

    @property
    def play_count(self) -> int:
        """Plays started from the beginning."""
        return len(self.starts)

    @property
    def last_play(self) -> int:
        """The highest play number reported (0 for none): the page's script counts on from it."""
        return max([*self.starts, *self.ends], default=0)

    @property
    def seconds_played(self) -> float:
        """Browser seconds from start to end, summed over the plays that reached their end."""
        lengths = (self.measured_s(n) for n in self.ends)
        return round(sum(max(0.0, s) for s in lengths if s is not None), 3)


@dataclass(frozen=True)
class Page:
    """The server's record of one page: its clips, and seconds since it was first shown; on a
    page of two clips, the ``answer`` chosen last (None while none was) and ``answer_seq``, the
    sequence number of the report that chose it. The answer plays no part in the viewing rule."""

    clips: tuple[Clip, ...]
    seconds_shown: float
    answer: int | None = None
    answer_seq: int = 0

    @property
    def last_seq(self) -> int:
        """The highest sequence number recorded: the page's script numbers on from it."""
        seqs = [e.seq for c in self.clips for e in (*c.starts.values(), *c.ends.values())]
        return max([*seqs, *(c.slider_seq for c in self.clips), self.answer_seq], default=0)

    def viewed(self) -> dict[str, bool]:
        """``{letter: watched}``: a clip counts once a whole play of it passes the server's bound.

        Whole plays are taken in the browser's order (their end reports' sequence numbers). The
        end of a play of a clip not yet counted must have arrived at least as long after the page
        was shown as the clips counted so far and this one take to play, less the tolerance of
        each. Delay and retries only make reports later, so an honest page always passes.
        """
        ends = sorted(
            (end.seq, index, end)
            for index, clip in enumerate(self.clips)
            for end in clip.whole_ends()
        )
        counted: set[int] = set()
        needed_s = 0.0
        for _, index, end in ends:
            if index in counted:
                continue
            clip = self.clips[index]
            if end.arrived_s >= needed_s + clip.duration_s - tolerance_s(clip.duration_s):
                counted.add(index)
                needed_s += clip.duration_s - tolerance_s(clip.duration_s)
        return {clip.letter: i in counted for i, clip in enumerate(self.clips)}


@dataclass(frozen=True)
class Refusal:
    """Why a page cannot be stored: the ``rule`` that refused (a name for the log, no participant
    data) and one plain sentence for the participant."""

    rule: str
    message: str


def refusals(page: Page, scores: dict[str, int] | None) -> list[Refusal]:
    """Why the submitted ``scores`` (``{letter: score}``) cannot be stored, one per thing to fix;
    an empty list when the page counts. ``page`` already holds the sliders the submit carried
    (merged by sequence), so a score differs from its slider only when the server holds a newer
    value than the one sent. ``scores`` is None on a page that asks one question about all its
    clips (a pair): then only the viewing of every clip is checked."""
    viewed = page.viewed()
    result = []
    for clip in page.clips:
        if not viewed[clip.letter]:
            result.append(_not_viewed(clip))
        elif scores is None:
            continue
        elif clip.slider is None:
            result.append(
                Refusal(
                    "not_rated",
                    f"Clip {clip.letter}: please rate it: move its slider, or press its Keep "
                    "button to keep the starting value.",
                )
            )
        elif scores.get(clip.letter) != clip.slider:
            result.append(
                Refusal(
                    "newer_rating",
                    f"Clip {clip.letter}: a newer rating ({clip.slider}) was set for this clip "
                    f"than the one sent ({scores.get(clip.letter)}), perhaps in another tab; the "
                    "page now shows it: please check it and submit again.",
                )
            )
    return result


def _not_viewed(clip: Clip) -> Refusal:
    """The refusal of a clip that does not count as watched, saying whose doubt it is."""
    letter = clip.letter
    if clip.whole_ends():  # the browser's account is whole; its end came too soon to be true
        return Refusal(
            "too_soon",
            f"Clip {letter}: the server received the end of its play sooner after the page was "
            "shown than the clips take to play, so it cannot count it. If you played the clips "
            f"at normal speed, please play clip {letter} again, then submit.",
        )
    measured = [s for s in map(clip.measured_s, clip.ends) if s is not None]
    if measured and max(measured) >= clip.duration_s - tolerance_s(clip.duration_s):
        return Refusal(  # long enough, but the played ranges have a gap: a skip
            "play_skipped",
            f"Clip {letter}: your browser's record shows part of the clip was skipped. Please "
            "play it from the beginning to its end without skipping, then submit.",
        )
    if measured:  # the browser measured every play that ended as short: sped up
        return Refusal(
            "play_short",
            f"Clip {letter}: your browser measured its play as {max(measured):.1f} s of a "
            f"{clip.duration_s:.1f} s clip. Please play it to its end at normal speed, then "
            "submit.",
        )
    return Refusal(
        "not_played",
        f"Clip {letter}: the server has no record of this clip being played to its end. Please "
        "play it to its end (again, if you already did: a report may not have reached the "
        "server), then submit.",
    )
