"""The evidence of viewing: each page a participant was shown (:class:`PageView`, from its first
showing), each play's start and end (:class:`ClipEvent`) and the last value set on each clip's
answer (:class:`SliderValue`), stamped with the server's clock; the rule that judges them is
:mod:`evaluation.models.viewing`'s."""

from django.conf import settings
from django.db import models
from django.db.models import Q
from django.utils import timezone

from evaluation.models import viewing
from evaluation.models.experiments import AttentionCheck, Stimulus
from evaluation.models.participants import Participant


class PageView(models.Model):
    """One phrase page of one participant, from the first time the server showed it.

    The evidence of viewing hangs off it: each play's start and end (:class:`ClipEvent`) and
    the last value set on each slider (:class:`SliderValue`), all stamped with the server's clock.
    A page of two clips keeps here the last answer chosen, so that a reload shows it chosen.
    """

    participant = models.ForeignKey(
        Participant, on_delete=models.CASCADE, related_name="page_views"
    )
    position = models.PositiveSmallIntegerField()
    first_shown_at = models.DateTimeField(default=timezone.now)
    # A page of two clips: the answer chosen last (+2 to -2, as PairAnswer.answer), null while
    # none was; what the page shows on a reload, not what is stored at Submit (the form's is).
    answer = models.SmallIntegerField(null=True, blank=True)
    # The page's number for the report that set ``answer``: a higher one replaces it, a lower one
    # (a late or retried report) does not.
    answer_seq = models.PositiveIntegerField(default=0)
    answer_set_at = models.DateTimeField(null=True, blank=True)

    class Meta:
        ordering = ["participant", "position"]
        constraints = [
            models.UniqueConstraint(
                fields=["participant", "position"], name="page_view_once_per_position"
            ),
            models.CheckConstraint(
                condition=Q(answer__isnull=True) | Q(answer__gte=-2, answer__lte=2),
                name="page_view_answer_minus2_to_2",
            ),
        ]

    def __str__(self):
        return f"{self.participant.code} page {self.position}"

    @classmethod
    def show(cls, participant: Participant, position: int, at=None) -> "PageView":
        """The page view of ``position``, created (and its clock started, at ``at``: by default
        now) the first time."""
        view, _ = cls.objects.get_or_create(
            participant=participant, position=position,
            defaults={"first_shown_at": at or timezone.now()},
        )  # fmt: skip
        return view

    @classmethod
    def record_of(cls, participant: Participant, position: int, clips: list) -> viewing.Page:
        """What the server recorded of page ``position`` and its ``clips`` (``(letter,
        stimulus)`` pairs) until now; a page never shown has nothing recorded."""
        view = cls.objects.filter(participant=participant, position=position).order_by().first()
        if view is None:
            return viewing.Page(tuple(viewing.Clip(x, s.duration_s) for x, s in clips), 0.0)
        return view.record(clips)

    @classmethod
    def record_submit(cls, participant, position: int, clips: list, scores, seqs) -> viewing.Page:
        """The record of page ``position`` with a submit's ``scores`` (``{letter: score}``) joined
        to it as slider reports numbered ``seqs`` (``{letter: seq}``; 0: the page sent none), so
        the value set last on the page counts, whether or not its report arrived."""
        view = cls.objects.filter(participant=participant, position=position).order_by().first()
        if view is None:
            return cls.record_of(participant, position, clips)
        for letter, clip in clips:
            if seqs[letter] > 0:
                view.record_slider(clip, scores[letter], seqs[letter])
        return view.record(clips)

    def record(self, clips: list, now=None) -> viewing.Page:
        """This page's :class:`viewing.Page`, times in viewing seconds (:meth:`seconds_since`),
        as it stands ``now`` (by default the present moment)."""
        starts, ends, sliders = {}, {}, {}
        scale = settings.SURVEY_VIEWING_CLOCK_SCALE
        # Unordered: the models' default orderings go through their foreign keys and would join
        # three to eight tables to sort what ends up in dictionaries (docs/load.md).
        for event in self.clip_events.order_by():
            times = starts if event.kind == ClipEvent.Kind.START else ends
            times.setdefault(event.clip_key, {})[event.play] = viewing.Event(
                seq=event.seq,
                arrived_s=self.seconds_since(event.at),
                client_s=None if event.client_ms is None else event.client_ms / 1000 * scale,
                covered_s=event.covered_s,
            )
        for slider in self.slider_values.order_by():
            sliders[slider.clip_key] = slider
        seen = []
        for letter, clip in clips:
            slider = sliders.get(clip.record_key)
            seen.append(
                viewing.Clip(
                    letter,
                    clip.duration_s,
                    starts.get(clip.record_key, {}),
                    ends.get(clip.record_key, {}),
                    slider=None if slider is None else slider.value,
                    slider_seq=0 if slider is None else slider.seq,
                )
            )
        return viewing.Page(
            tuple(seen), self.seconds_since(now or timezone.now()), self.answer, self.answer_seq
        )

    def seconds_since(self, moment) -> float:
        """Viewing-clock seconds from the first showing to ``moment``: real seconds, unless a
        bench or test sets SURVEY_VIEWING_CLOCK_SCALE (refused in production)."""
        real_s = (moment - self.first_shown_at).total_seconds()
        return real_s * settings.SURVEY_VIEWING_CLOCK_SCALE

    def record_play(
        self, clip, kind: str, play: int, seq: int, client_ms: float, covered_s=None, at=None
    ):
        """A play's start or end of ``clip`` (a stimulus or an attention check) as the page
        reported it: its sequence number, the browser's clock (``client_ms``) and, for an end,
        the seconds its played ranges cover. Timed by the server on the first report; a repeat
        (a retry, a replay) is ignored, so the record is the same whatever the order of arrival.
        ``at`` is the server's moment of arrival (by default now; the simulator passes its own).

        One ``INSERT ... ON CONFLICT DO NOTHING``: the unique constraint keeps the first report.
        ``get_or_create`` took four statements (a read, a savepoint, the insert, its release),
        each a round trip to PostgreSQL, on the survey's most frequent request (docs/load.md)."""
        event = ClipEvent(
            page_view=self, play=play, kind=kind, seq=seq, client_ms=client_ms,
            covered_s=covered_s, at=at or timezone.now(), **clip.event_fields(),
        )  # fmt: skip
        ClipEvent.objects.bulk_create([event], ignore_conflicts=True)

    def record_slider(self, clip, value: int, seq: int, at=None) -> None:
        """The value the participant set on ``clip``'s slider, report ``seq`` of the page: the
        one with the highest sequence number counts, whatever order the reports arrive in.

        An insert that keeps an existing row, then an update that only replaces an older one:
        two statements, correct under concurrent reports (the insert cannot lose a newer value,
        the update cannot replace one). ``update_or_create`` took a locking read and a write in
        a transaction, and knows no order."""
        names = clip.event_fields()
        now = at or timezone.now()
        SliderValue.objects.bulk_create(
            [SliderValue(page_view=self, value=value, seq=seq, set_at=now, **names)],
            ignore_conflicts=True,
        )
        SliderValue.objects.filter(page_view=self, seq__lt=seq, **names).update(
            value=value, seq=seq, set_at=now
        )

    def record_answer(self, answer: int, seq: int, at=None) -> None:
        """The answer the participant chose on this page of two clips (+2 to -2), report ``seq``
        of the page: as with :meth:`record_slider`, the highest sequence number counts, whatever
        order the reports arrive in. One update that replaces only an older answer (or none)."""
        now = timezone.now()
        PageView.objects.filter(pk=self.pk, answer_seq__lt=seq).update(
            answer=answer, answer_seq=seq, answer_set_at=now
        )


class ClipEvent(models.Model):
    """A play of a clip starting from its beginning, or reaching its end, as the page's script
    reported it: the browser's account (sequence, clock, played ranges) and the server's clock
    when the report first arrived (``at``)."""

    class Kind(models.TextChoices):
        START = "start", "Play started from the beginning"
        END = "end", "Played to the end"

    page_view = models.ForeignKey(PageView, on_delete=models.CASCADE, related_name="clip_events")
    # Evidence is worthless without its clip; ratings, not events, protect stimuli from deletion.
    # The clip is a stimulus or an attention check, exactly one of the two.
    stimulus = models.ForeignKey(
        Stimulus, on_delete=models.CASCADE, related_name="clip_events", null=True, blank=True
    )
    attention_check = models.ForeignKey(
        AttentionCheck, on_delete=models.CASCADE, related_name="clip_events", null=True, blank=True
    )
    # The browser's number for this play of the clip on this page, from 1.
    play = models.PositiveSmallIntegerField()
    kind = models.CharField(max_length=8, choices=Kind.choices)
    # When the report first arrived, by the server's clock.
    at = models.DateTimeField(default=timezone.now)
    # The page's number for this report (the browser's order of events; 0 before it had one).
    seq = models.PositiveIntegerField(default=0)
    # The browser's monotonic clock at the event (performance.timeOrigin + performance.now(),
    # in ms); null for reports from before the page sent it, which then count as no play.
    client_ms = models.FloatField(null=True, blank=True)
    # An end only: seconds of the clip the media element's played ranges covered.
    covered_s = models.FloatField(null=True, blank=True)

    class Meta:
        ordering = ["page_view", "at"]
        constraints = [
            # A repeated report (a retried request) finds the first one: it is timed once.
            models.UniqueConstraint(
                fields=["page_view", "stimulus", "play", "kind"], name="clip_event_once"
            ),
            models.UniqueConstraint(
                fields=["page_view", "attention_check", "play", "kind"],
                name="clip_event_once_per_check",
            ),
            models.CheckConstraint(
                condition=Q(stimulus__isnull=False, attention_check__isnull=True)
                | Q(stimulus__isnull=True, attention_check__isnull=False),
                name="clip_event_one_clip",
            ),
            models.CheckConstraint(condition=Q(play__gte=1), name="clip_event_play_from_1"),
            models.CheckConstraint(
                condition=Q(kind__in=["start", "end"]), name="clip_event_kind_valid"
            ),
        ]

    def __str__(self):
        return f"{self.page_view} {self.clip.token} play {self.play} {self.kind}"

    @property
    def clip(self):
        return self.stimulus or self.attention_check

    @property
    def clip_key(self) -> tuple:
        return (self.stimulus_id, self.attention_check_id)


class SliderValue(models.Model):
    """The last value the participant set on one clip's score: restored on a reload, and the
    proof that a rating was set rather than left at the slider's start.

    Every design that scores each clip reports here, whatever the page shows: a MUSHRA slider's
    value (0-100) or a single-stimulus (ACR) page's category (1-5, the design's
    ``rating_scale``; the clip report checks the range). Named for the slider it first held:
    a rename would need a ``RenameModel`` migration (and every deployed database's table
    renamed) for no change of what it holds, so it keeps its name."""

    page_view = models.ForeignKey(PageView, on_delete=models.CASCADE, related_name="slider_values")
    # A stimulus or an attention check, exactly one of the two.
    stimulus = models.ForeignKey(
        Stimulus, on_delete=models.CASCADE, related_name="slider_values", null=True, blank=True
    )
    attention_check = models.ForeignKey(
        AttentionCheck,
        on_delete=models.CASCADE,
        related_name="slider_values",
        null=True,
        blank=True,
    )
    value = models.PositiveSmallIntegerField()
    # The page's number for the report that set ``value``: a higher one replaces it, a lower one
    # (a late or retried report) does not.
    seq = models.PositiveIntegerField(default=0)
    set_at = models.DateTimeField(default=timezone.now)

    class Meta:
        ordering = ["page_view", "stimulus"]
        constraints = [
            models.UniqueConstraint(fields=["page_view", "stimulus"], name="slider_value_once"),
            models.UniqueConstraint(
                fields=["page_view", "attention_check"], name="slider_value_once_per_check"
            ),
            models.CheckConstraint(
                condition=Q(stimulus__isnull=False, attention_check__isnull=True)
                | Q(stimulus__isnull=True, attention_check__isnull=False),
                name="slider_value_one_clip",
            ),
            models.CheckConstraint(
                condition=Q(value__gte=0, value__lte=100), name="slider_value_0_100"
            ),
        ]

    def __str__(self):
        return f"{self.page_view} {self.clip.token}: {self.value}"

    @property
    def clip(self):
        return self.stimulus or self.attention_check

    @property
    def clip_key(self) -> tuple:
        return (self.stimulus_id, self.attention_check_id)
