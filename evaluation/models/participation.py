"""Taking part: participants, the pages they were shown with the evidence of viewing (plays and
slider values), their responses and ratings, and the counters of their rate limits."""

from django.conf import settings
from django.db import models
from django.db.models import Q
from django.urls import reverse
from django.utils import timezone

from evaluation.lib.compiled import CompiledQuery
from evaluation.models import ordering, viewing
from evaluation.models.experiments import (
    AttentionCheck,
    AttentionClip,
    Experiment,
    Phrase,
    Stimulus,
)

# A page's stimuli with their phrase, in condition order: compiled once (evaluation.lib.compiled).
_PAGE_STIMULI = CompiledQuery(
    lambda phrase_id: Stimulus.objects.filter(phrase_id=phrase_id)
    .select_related("phrase")
    .order_by("condition_id"),
    samples=(987_654_321,),
)


class PageUnavailable(Exception):
    """A participant's page has no clip to show: its phrase's clips (or the phrase) were deleted
    after it was drawn. The survey answers a plain 503 page and logs it; it is never stored."""

    def __init__(self, participant: "Participant", position: int):
        self.participant, self.position = participant, position
        super().__init__(
            f"participant {participant.code}: page {position} (phrase id "
            f"{participant.phrase_order[position - 1]}) has no clip to show"
        )


class Participant(models.Model):
    experiment = models.ForeignKey(
        Experiment, on_delete=models.CASCADE, related_name="participants"
    )
    code = models.CharField(max_length=32, unique=True, default=ordering.new_token)
    prolific_pid = models.CharField(max_length=64, blank=True)
    study_id = models.CharField(max_length=64, blank=True)
    session_id = models.CharField(max_length=64, blank=True)
    user_agent = models.CharField(max_length=500, blank=True)
    # A digest of the session that enrolled, so that one browser enrols once however often
    # consent is posted (a double click on a slow connection).
    browser_key = models.CharField(max_length=64, blank=True)
    consented_at = models.DateTimeField()
    instructions_read_at = models.DateTimeField(null=True, blank=True)
    # Phrase primary keys in the order this participant sees them (server side only).
    phrase_order = models.JSONField()
    # Seeds the clip order of every page, so a reload shows the same order.
    order_seed = models.BigIntegerField(default=ordering.new_seed)
    pages_done = models.PositiveSmallIntegerField(default=0)
    completion_code = models.CharField(max_length=16, default=ordering.completion_code)
    completed_at = models.DateTimeField(null=True, blank=True)
    # Made by ``manage.py simulate_participants`` for the demo, never by a person: shown as such
    # wherever participants appear, and left out of exports unless asked for.
    simulated = models.BooleanField(default=False)
    # {str(position): AttentionCheck pk}: the pages that show a check, drawn at enrolment.
    attention_pages = models.JSONField(default=dict, blank=True)
    # Designs other than MUSHRA: each page's Stimulus pks in the order shown (left, right; or
    # the one clip), drawn at enrolment (the design's draw_pages, evaluation.designs); [] for MUSHRA,
    # whose pages show every clip of the phrase in phrase_order.
    page_clips = models.JSONField(default=list, blank=True)
    # MUSHRA: each page's Stimulus pks in condition order, drawn at enrolment, so that a clip
    # stored later never joins a page drawn before (the page shows them in the order drawn from
    # order_seed); [] for the other designs, and for participants enrolled before it was kept,
    # whose pages show the phrase's stimuli as they are when shown.
    drawn_stimuli = models.JSONField(default=list, blank=True)

    class Meta:
        ordering = ["experiment", "consented_at"]
        constraints = [
            # The same Prolific participant coming back finds their own record.
            models.UniqueConstraint(
                fields=["experiment", "prolific_pid"],
                condition=~Q(prolific_pid=""),
                name="participant_prolific_pid_unique",
            ),
            models.UniqueConstraint(
                fields=["experiment", "browser_key"],
                condition=~Q(browser_key=""),
                name="participant_once_per_browser",
            ),
        ]

    def __str__(self):
        return f"{self.code} (simulated)" if self.simulated else self.code

    def get_absolute_url(self):
        return reverse("evaluation:participant", args=[self.code])

    @property
    def page_count(self) -> int:
        return len(self.phrase_order)

    @property
    def is_complete(self) -> bool:
        return self.completed_at is not None

    def current_position(self) -> int:
        """The 1-based page to show next (``page_count + 1`` once every page is done)."""
        return self.pages_done + 1

    def phrase_at(self, position: int) -> Phrase:
        return Phrase.objects.get(pk=self.phrase_order[position - 1])

    def clips_at(self, position: int) -> list[tuple[str, Stimulus]]:
        """``(letter, clip)`` pairs of page ``position`` in this participant's drawn order: the
        phrase's stimuli and, on a page drawn for one, its attention check's clip.

        The stimuli come with their phrase in one query (every clip report asks for them). A
        page of the other designs shows the clips drawn for it, in their drawn order (left, right):
        A is the left clip, B the right one.

        Raises :class:`PageUnavailable` for a page that has no clip left to show (its phrase
        or its clips deleted since it was drawn)."""
        if self.page_clips:
            entries, phrase_id = self.page_clips[position - 1], self.phrase_order[position - 1]
            ids = [pk for pk in entries if not isinstance(pk, dict)]
            found = {s.pk: s for s in Stimulus.objects.filter(pk__in=ids).select_related("phrase")}
            shown = []
            for entry in entries:  # a stimulus's pk, or {"check": id} on a check's page
                if isinstance(entry, dict):
                    shown += self._attention_clip(entry["check"], phrase_id)
                elif entry in found:
                    shown.append(found[entry])
            if not shown:
                raise PageUnavailable(self, position)
            return list(zip(ordering.letters(len(shown)), shown, strict=True))
        clips = _PAGE_STIMULI.run(self.phrase_order[position - 1])
        if self.drawn_stimuli:  # the clips drawn at enrolment, less any deleted since
            drawn = set(self.drawn_stimuli[position - 1])
            clips = [clip for clip in clips if clip.pk in drawn]
        if not clips:
            raise PageUnavailable(self, position)
        check_id = self.attention_pages.get(str(position))
        if check_id:
            clips += self._attention_clip(check_id, clips[0].phrase_id)
        order = ordering.clip_order(self.order_seed, position, len(clips))
        return list(zip(ordering.letters(len(clips)), [clips[i] for i in order], strict=True))

    @staticmethod
    def _attention_clip(check_id: int, phrase_id: int | None) -> list:
        """The check as this phrase's page shows it: its :class:`AttentionClip`, padded with the
        phrase's clips, or the check's own files for a phrase stored before checks were padded
        per page. A check deleted since it was drawn (never answered: answers protect it) is
        left out."""
        clip = (
            AttentionClip.objects.filter(attention_check_id=check_id, phrase_id=phrase_id)
            .select_related("attention_check")
            .order_by()
            .first()
        )
        if clip is None:
            clip = AttentionCheck.objects.filter(pk=check_id).order_by().first()
        return [clip] if clip is not None else []

    def record_page(self, at=None) -> None:
        """Count one more submitted page; the last one completes the survey (at ``at``, by
        default now)."""
        self.pages_done = self.responses.count()
        if self.pages_done >= self.page_count and self.completed_at is None:
            self.completed_at = at or timezone.now()
        self.save(update_fields=["pages_done", "completed_at"])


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
    """The last value the participant set on one clip's slider: restored on a reload, and the
    proof that a rating was set rather than left at the slider's start."""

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


class Response(models.Model):
    participant = models.ForeignKey(Participant, on_delete=models.CASCADE, related_name="responses")
    phrase = models.ForeignKey(Phrase, on_delete=models.PROTECT, related_name="responses")
    position = models.PositiveSmallIntegerField()
    submitted_at = models.DateTimeField(default=timezone.now)
    # Server seconds from the page's first showing to this submit; null for responses stored
    # before page views were recorded.
    time_on_page_s = models.FloatField(null=True, blank=True)

    class Meta:
        ordering = ["participant", "position"]
        constraints = [
            models.UniqueConstraint(
                fields=["participant", "position"], name="response_once_per_position"
            ),
            models.CheckConstraint(
                condition=Q(time_on_page_s__gte=0) | Q(time_on_page_s__isnull=True),
                name="response_time_on_page_nonneg",
            ),
        ]

    def __str__(self):
        return f"{self.participant} page {self.position}"


class Rating(models.Model):
    response = models.ForeignKey(Response, on_delete=models.CASCADE, related_name="ratings")
    stimulus = models.ForeignKey(Stimulus, on_delete=models.PROTECT, related_name="ratings")
    score = models.PositiveSmallIntegerField()
    # From the server's record of the page (ClipEvent): plays started, and seconds from start to
    # end summed over the plays that reached their end.
    play_count = models.PositiveSmallIntegerField()
    seconds_played = models.FloatField()

    class Meta:
        ordering = ["response", "stimulus"]
        constraints = [
            models.UniqueConstraint(
                fields=["response", "stimulus"], name="rating_once_per_stimulus"
            ),
            models.CheckConstraint(
                condition=Q(score__gte=0, score__lte=100), name="rating_score_0_100"
            ),
            models.CheckConstraint(condition=Q(play_count__gte=1), name="rating_clip_played"),
            models.CheckConstraint(
                condition=Q(seconds_played__gte=0), name="rating_seconds_nonneg"
            ),
        ]

    def __str__(self):
        return f"{self.stimulus}: {self.score}"


class PairAnswer(models.Model):
    """The answer to a page of two clips (pairwise preference or speech appropriateness): +2 the
    left clip much better .. -2 the right clip much better, 0 no preference, with what the server
    recorded of each clip's plays (as on :class:`Rating`). Which condition each side showed is the
    stimulus's; for speech appropriateness one side is a condition's mismatched twin."""

    response = models.OneToOneField(Response, on_delete=models.CASCADE, related_name="pair_answer")
    left = models.ForeignKey(Stimulus, on_delete=models.PROTECT, related_name="+")
    right = models.ForeignKey(Stimulus, on_delete=models.PROTECT, related_name="+")
    answer = models.SmallIntegerField()
    left_play_count = models.PositiveSmallIntegerField()
    left_seconds_played = models.FloatField()
    right_play_count = models.PositiveSmallIntegerField()
    right_seconds_played = models.FloatField()

    class Meta:
        ordering = ["response"]
        constraints = [
            models.CheckConstraint(
                condition=Q(answer__gte=-2, answer__lte=2), name="pair_answer_minus2_to_2"
            ),
            models.CheckConstraint(
                condition=~Q(left=models.F("right")), name="pair_answer_two_clips"
            ),
            models.CheckConstraint(
                condition=Q(left_play_count__gte=1, right_play_count__gte=1),
                name="pair_answer_clips_played",
            ),
        ]

    def __str__(self):
        return f"{self.response}: {self.answer:+d}"


class AttentionAnswer(models.Model):
    """Where a participant set an attention check's slider, stored with their page; judged by
    :func:`evaluation.analysis.screening.attention_failures`, never a rating of a condition."""

    response = models.ForeignKey(
        Response, on_delete=models.CASCADE, related_name="attention_answers"
    )
    attention_check = models.ForeignKey(
        AttentionCheck, on_delete=models.PROTECT, related_name="answers"
    )
    score = models.PositiveSmallIntegerField()
    # As on Rating: plays started, and seconds played over the plays that reached their end.
    play_count = models.PositiveSmallIntegerField()
    seconds_played = models.FloatField()

    class Meta:
        ordering = ["response", "attention_check"]
        constraints = [
            models.UniqueConstraint(
                fields=["response", "attention_check"], name="attention_answer_once_per_check"
            ),
            models.CheckConstraint(
                condition=Q(score__gte=0, score__lte=100), name="attention_answer_score_0_100"
            ),
            models.CheckConstraint(
                condition=Q(play_count__gte=1), name="attention_answer_clip_played"
            ),
        ]

    def __str__(self):
        return f"{self.response}: {self.attention_check.instructed_score} -> {self.score}"


class RateCount(models.Model):
    """One count of :class:`evaluation.lib.counters.CounterCache` (the participant rate limits'
    counts when no Redis is set): a cache key, its integer value, and when it expires (seconds
    since the epoch, so that every database compares it the same way)."""

    key = models.CharField(max_length=255, primary_key=True)
    value = models.BigIntegerField()
    expires = models.FloatField(db_index=True)

    def __str__(self):
        return f"{self.key} = {self.value}"
