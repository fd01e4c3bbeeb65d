"""Forms of the participant's pages. Field names use the page's clip letters, never ids."""

from django import forms

# The answer forms are each design's; the survey's reports number as they do.
from evaluation.designs.forms import MAX_SEQ, PairAnswerForm

# Plays of one clip on one page a report may number; far more than anyone replays a clip.
MAX_PLAYS = 1000


class ConsentForm(forms.Form):
    consent = forms.BooleanField(
        label="I have read the information above and agree to take part.",
        error_messages={"required": "Please tick the box to agree before you start."},
    )


class PairAnswerReportForm(PairAnswerForm):
    """What the page's script reports each time the participant chooses a pair page's answer:
    ``answer`` as :class:`PairAnswerForm` takes it, and ``seq``, the page's number for the
    report (one count with its clips' reports), so that the answer chosen last counts."""

    seq = forms.IntegerField(min_value=1, max_value=MAX_SEQ)

    def messages(self) -> list[str]:
        return [f"{field}: {error}" for field, errors in self.errors.items() for error in errors]


class ClipEventForm(forms.Form):
    """One report of the phrase page's script about one clip: a play's ``start`` (from the
    beginning) or ``end``, with the play's number, or the ``slider`` value the participant set.

    Every report carries ``seq``, the page's number for it (the browser's order of events). A
    play's start and end carry ``client_ms``, the browser's monotonic clock at the event; an end
    carries ``covered_s``, the seconds of the clip its played ranges cover."""

    EVENTS = [("start", "play started"), ("end", "play ended"), ("slider", "slider set")]

    event = forms.ChoiceField(choices=EVENTS)
    seq = forms.IntegerField(min_value=1, max_value=MAX_SEQ)
    play = forms.IntegerField(min_value=1, max_value=MAX_PLAYS, required=False)
    value = forms.IntegerField(min_value=0, max_value=100, required=False)
    # Milliseconds since the epoch, as performance.timeOrigin + performance.now() gives them;
    # FloatField refuses inf and nan.
    client_ms = forms.FloatField(min_value=0, max_value=1e15, required=False)
    covered_s = forms.FloatField(min_value=0, max_value=24 * 3600, required=False)

    def clean(self):
        cleaned = super().clean()
        event = cleaned.get("event")
        if event in ("start", "end") and cleaned.get("play") is None:
            self.add_error("play", "A play's start or end needs its number.")
        if event in ("start", "end") and cleaned.get("client_ms") is None:
            self.add_error("client_ms", "A play's start or end needs the browser's time.")
        if event == "end" and cleaned.get("covered_s") is None:
            self.add_error("covered_s", "A play's end needs the seconds its played ranges cover.")
        if event == "slider" and cleaned.get("value") is None:
            self.add_error("value", "A slider report needs its value.")
        return cleaned

    def messages(self) -> list[str]:
        return [f"{field}: {error}" for field, errors in self.errors.items() for error in errors]


def duplicated_fields(data) -> list[str]:
    """Names that a submitted ``QueryDict`` holds more than once, sorted."""
    return sorted(name for name in data if len(data.getlist(name)) > 1)
