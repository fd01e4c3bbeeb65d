"""The survey's data: experiments, their conditions, phrases and stimuli; participants and ratings.

Anything a participant's browser sees is addressed by a random ``code`` or ``token``, never by a
primary key or a condition name (see docs/architecture.md, Contracts: stimulus files).
"""

from datetime import UTC

from django.conf import settings
from django.db import models
from django.db.models import Q
from django.urls import reverse
from django.utils import timezone

from evaluation import ordering, viewing
from evaluation.compiled import CompiledQuery
from stimuli.scales import SCALES, ScoreBand, bands_for


class Experiment(models.Model):
    class Status(models.TextChoices):
        DRAFT = "draft", "Draft"
        OPEN = "open", "Open"
        CLOSED = "closed", "Closed"

    class Scale(models.TextChoices):
        STUDY = "study", "The study's four bands (bad, poor, good, excellent)"
        BS1534 = "bs1534", "ITU-R BS.1534's five bands"

    slug = models.SlugField(max_length=80, unique=True)
    code = models.CharField(max_length=32, unique=True, default=ordering.new_token)
    title = models.CharField(max_length=200)
    instructions = models.TextField(blank=True)
    scale = models.CharField(max_length=16, choices=Scale.choices, default=Scale.STUDY)
    slider_start = models.PositiveSmallIntegerField(default=50)
    phrases_per_participant = models.PositiveSmallIntegerField(default=9)
    # A return link for crowdsourced runs; "{code}" is replaced by the completion code.
    completion_url = models.URLField(max_length=500, blank=True)
    status = models.CharField(max_length=8, choices=Status.choices, default=Status.DRAFT)
    created_at = models.DateTimeField(default=timezone.now)
    # Post-screening (evaluation.screening), applied by the report and marked in the exports.
    # The study's rule: exclude a participant whose mean reference score is below this; null: off.
    screen_study_threshold = models.FloatField(
        "study rule: exclude below this mean reference score",
        null=True,
        blank=True,
        help_text="Leave empty to switch the study's rule off.",
    )
    screen_bs1534_reference = models.BooleanField(
        "BS.1534-3 reference rule", default=False,
        help_text="Exclude who scores the reference below 90 on more than 15 % of the phrases.",
    )  # fmt: skip
    screen_bs1534_anchor = models.BooleanField(
        "BS.1534-3 anchor rule", default=False,
        help_text="Exclude who scores the anchor above 90 on more than 15 % of the phrases.",
    )  # fmt: skip
    # How far (in score points) an answer to an attention check may be from the instructed value.
    attention_tolerance = models.PositiveSmallIntegerField(default=10)
    screen_attention = models.BooleanField(
        "exclude attention failures", default=False,
        help_text="Exclude who answers an attention check more than the tolerance off.",
    )  # fmt: skip

    class Meta:
        ordering = ["-created_at"]
        constraints = [
            models.CheckConstraint(
                condition=Q(slider_start__gte=0, slider_start__lte=100),
                name="experiment_slider_start_0_100",
            ),
            models.CheckConstraint(
                condition=Q(phrases_per_participant__gte=1), name="experiment_phrases_at_least_1"
            ),
            models.CheckConstraint(
                condition=Q(status__in=["draft", "open", "closed"]), name="experiment_status_valid"
            ),
            models.CheckConstraint(
                condition=Q(scale__in=list(SCALES)), name="experiment_scale_valid"
            ),
            models.CheckConstraint(
                condition=Q(attention_tolerance__lte=100), name="experiment_attention_tolerance_100"
            ),
        ]

    def __str__(self):
        return self.title

    def get_absolute_url(self):
        return reverse("evaluation:entry", args=[self.code])

    @property
    def bands(self) -> tuple[ScoreBand, ...]:
        return bands_for(self.scale)

    @property
    def is_open(self) -> bool:
        return self.status == self.Status.OPEN

    def admits(self, user) -> bool:
        """Whether ``user`` may take part now: anyone while open, staff also in draft (piloting)."""
        return self.is_open or (self.status == self.Status.DRAFT and user.is_staff)

    def pages_per_participant(self) -> int:
        return min(self.phrases_per_participant, self.phrases.count())

    def completion_link(self, completion_code: str) -> str:
        return self.completion_url.replace("{code}", completion_code) if self.completion_url else ""

    def has_responses(self) -> bool:
        return Response.objects.filter(participant__experiment=self).exists()

    def media_names(self) -> list[str]:
        """Storage names of every file this experiment's phrases and stimuli own."""
        names = [p.audio.name for p in self.phrases.all() if p.audio]
        for stimulus in Stimulus.objects.filter(phrase__experiment=self):
            names += [f.name for f in (stimulus.mp4, stimulus.webm, stimulus.poster) if f]
        for check in self.attention_checks.all():
            names += [f.name for f in (check.mp4, check.webm, check.poster) if f]
        return names

    def screening_settings(self):
        """The screening rules set on this experiment, as evaluation.results reads them."""
        from evaluation.results import ScreeningSettings  # SciPy and Matplotlib: only when used

        return ScreeningSettings(
            study_threshold=self.screen_study_threshold,
            bs1534_reference=self.screen_bs1534_reference,
            bs1534_anchor=self.screen_bs1534_anchor,
            attention_tolerance=self.attention_tolerance,
            exclude_attention_failures=self.screen_attention,
        )

    def attention_rows(self, include_simulated: bool = True) -> list[dict]:
        """Every stored answer to an attention check: participant code, page position, the
        instructed score and the answer, ordered like :meth:`rating_rows`."""
        answers = AttentionAnswer.objects.filter(response__participant__experiment=self)
        if not include_simulated:
            answers = answers.filter(response__participant__simulated=False)
        answers = answers.select_related("response__participant", "attention_check").order_by(
            "response__participant__consented_at", "response__participant_id", "response__position"
        )
        return [
            {
                "participant": answer.response.participant.code,
                "position": answer.response.position,
                "instructed": answer.attention_check.instructed_score,
                "score": answer.score,
            }
            for answer in answers
        ]

    def rating_rows(self, include_simulated: bool = True) -> list[dict]:
        """Every rating of this experiment as a plain dict (the input of evaluation.results and
        evaluation.exports), ordered by participant, page position and condition.

        The letter is the one the participant saw, recomputed from their clip order as
        :meth:`Participant.clips_at` draws it; times are ISO 8601 in UTC.
        """
        ratings = Rating.objects.filter(response__participant__experiment=self)
        if not include_simulated:
            ratings = ratings.filter(response__participant__simulated=False)
        ratings = ratings.select_related(
            "response__participant", "response__phrase", "stimulus__condition"
        ).order_by(
            "response__participant__consented_at",
            "response__participant_id",
            "response__position",
            "stimulus__condition_id",
        )
        # Each phrase's stimulus ids in condition order, as clips_at lists them.
        by_phrase: dict[int, list[int]] = {}
        for phrase_id, stimulus_id in (
            Stimulus.objects.filter(phrase__experiment=self)
            .order_by("phrase_id", "condition_id")
            .values_list("phrase_id", "pk")
        ):
            by_phrase.setdefault(phrase_id, []).append(stimulus_id)
        check_ids = {str(pk) for pk in self.attention_checks.values_list("pk", flat=True)}
        rows = []
        for rating in ratings:
            response, condition = rating.response, rating.stimulus.condition
            participant = response.participant
            stimuli = by_phrase[response.phrase_id]
            # An attention check on the page is one more clip, after the stimuli (as clips_at).
            check_id = participant.attention_pages.get(str(response.position))
            n_clips = len(stimuli) + (str(check_id) in check_ids)
            order = ordering.clip_order(participant.order_seed, response.position, n_clips)
            letter = ordering.letters(n_clips)[order.index(stimuli.index(rating.stimulus_id))]
            rows.append(
                {
                    "experiment": self.slug,
                    "participant": participant.code,
                    "simulated": participant.simulated,
                    "prolific_pid": participant.prolific_pid,
                    "study_id": participant.study_id,
                    "session_id": participant.session_id,
                    "phrase": response.phrase.key,
                    "condition": condition.name,
                    "role": condition.role,
                    "letter": letter,
                    "position": response.position,
                    "score": rating.score,
                    "play_count": rating.play_count,
                    "seconds_played": rating.seconds_played,
                    "time_on_page_s": response.time_on_page_s,
                    "submitted_at": response.submitted_at.astimezone(UTC).isoformat(),
                }
            )
        return rows

    def to_dict(self) -> dict:
        return {
            "slug": self.slug,
            "title": self.title,
            "status": self.status,
            "scale": self.scale,
            "slider_start": self.slider_start,
            "phrases_per_participant": self.phrases_per_participant,
            "conditions": [c.to_dict() for c in self.conditions.all()],
            "phrases": self.phrases.count(),
            "participants": self.participants.count(),
            "completed": self.participants.filter(completed_at__isnull=False).count(),
        }


class Condition(models.Model):
    class Role(models.TextChoices):
        REFERENCE = "reference", "Reference (ground truth)"
        SYSTEM = "system", "System under test"
        ANCHOR = "anchor", "Anchor"

    experiment = models.ForeignKey(Experiment, on_delete=models.CASCADE, related_name="conditions")
    name = models.CharField(max_length=64)
    role = models.CharField(max_length=16, choices=Role.choices)

    class Meta:
        ordering = ["experiment", "pk"]
        constraints = [
            models.UniqueConstraint(fields=["experiment", "name"], name="condition_name_unique"),
            models.CheckConstraint(
                condition=Q(role__in=["reference", "system", "anchor"]), name="condition_role_valid"
            ),
        ]

    def __str__(self):
        return f"{self.name} ({self.role})"

    def to_dict(self) -> dict:
        return {"name": self.name, "role": self.role}


class Phrase(models.Model):
    experiment = models.ForeignKey(Experiment, on_delete=models.CASCADE, related_name="phrases")
    key = models.CharField(max_length=100)
    text = models.TextField()
    # [[word, start_s, end_s], ...] in seconds, in order, non-overlapping.
    timings = models.JSONField(default=list)
    audio = models.FileField(upload_to="audio/", blank=True)

    class Meta:
        ordering = ["experiment", "key"]
        constraints = [
            models.UniqueConstraint(fields=["experiment", "key"], name="phrase_key_unique"),
        ]

    def __str__(self):
        return self.key


class Stimulus(models.Model):
    phrase = models.ForeignKey(Phrase, on_delete=models.CASCADE, related_name="stimuli")
    condition = models.ForeignKey(Condition, on_delete=models.CASCADE, related_name="stimuli")
    # The only name of this clip a browser sees (URLs, file names, form fields).
    token = models.CharField(max_length=32, unique=True, default=ordering.new_token)
    mp4 = models.FileField(upload_to="stimuli/")
    webm = models.FileField(upload_to="stimuli/", blank=True)
    poster = models.FileField(upload_to="stimuli/", blank=True)
    duration_s = models.FloatField()
    frame_count = models.PositiveIntegerField()

    class Meta:
        verbose_name_plural = "stimuli"
        ordering = ["phrase", "condition"]
        constraints = [
            models.UniqueConstraint(fields=["phrase", "condition"], name="stimulus_unique"),
            models.CheckConstraint(
                condition=Q(duration_s__gt=0), name="stimulus_duration_positive"
            ),
        ]

    def __str__(self):
        return f"{self.phrase.key} / {self.condition.name}"

    def media_file(self, kind: str):
        """The stored file for ``kind`` (``mp4``, ``webm`` or ``png`` for the poster), or None."""
        field = {"mp4": self.mp4, "webm": self.webm, "png": self.poster}.get(kind)
        return field if field else None

    @property
    def record_key(self) -> tuple:
        """How :meth:`PageView.record` finds this clip's events (``(stimulus, check)`` ids)."""
        return (self.pk, None)

    def event_fields(self) -> dict:
        """The foreign key naming this clip on a ClipEvent or SliderValue."""
        return {"stimulus": self}


class AttentionCheck(models.Model):
    """A clip that shows its instruction ("Set this slider to 20"), added to one page of each
    participant (:func:`evaluation.ordering.attention_pages`). To a browser it is one more clip:
    its token and files look like a stimulus's; its answer is never a rating of a condition."""

    experiment = models.ForeignKey(
        Experiment, on_delete=models.CASCADE, related_name="attention_checks"
    )
    instructed_score = models.PositiveSmallIntegerField()
    # The only name of this clip a browser sees, drawn like a stimulus's token.
    token = models.CharField(max_length=32, unique=True, default=ordering.new_token)
    mp4 = models.FileField(upload_to="stimuli/")
    webm = models.FileField(upload_to="stimuli/", blank=True)
    poster = models.FileField(upload_to="stimuli/", blank=True)
    duration_s = models.FloatField()
    frame_count = models.PositiveIntegerField()

    class Meta:
        ordering = ["experiment", "pk"]
        constraints = [
            models.CheckConstraint(
                condition=Q(instructed_score__lte=100), name="attention_check_score_0_100"
            ),
            models.CheckConstraint(
                condition=Q(duration_s__gt=0), name="attention_check_duration_positive"
            ),
        ]

    def __str__(self):
        return f"{self.experiment.slug}: set the slider to {self.instructed_score}"

    media_file = Stimulus.media_file

    @property
    def record_key(self) -> tuple:
        return (None, self.pk)

    def event_fields(self) -> dict:
        return {"attention_check": self}


# A page's stimuli with their phrase, in condition order: compiled once (evaluation.compiled).
_PAGE_STIMULI = CompiledQuery(
    lambda phrase_id: Stimulus.objects.filter(phrase_id=phrase_id)
    .select_related("phrase")
    .order_by("condition_id"),
    samples=(987_654_321,),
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

    @classmethod
    def enrol(
        cls, experiment: Experiment, external_ids: dict, user_agent: str, browser_key: str = ""
    ) -> "Participant":
        """A new participant of ``experiment`` with a phrase order drawn for them, and the pages
        on which they meet the experiment's attention checks (:func:`ordering.attention_pages`).

        Raises IntegrityError when this browser or this Prolific id is already enrolled.
        """
        seed = ordering.new_seed()
        phrase_ids = list(experiment.phrases.values_list("pk", flat=True))
        order = ordering.phrase_order(seed, phrase_ids, experiment.pages_per_participant())
        check_ids = list(experiment.attention_checks.values_list("pk", flat=True))
        return cls.objects.create(
            experiment=experiment,
            consented_at=timezone.now(),
            phrase_order=order,
            order_seed=seed,
            attention_pages=ordering.attention_pages(seed, len(order), check_ids),
            user_agent=user_agent[:500],
            browser_key=browser_key,
            **external_ids,
        )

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
        phrase's stimuli and, on a page drawn for one, an :class:`AttentionCheck`.

        The stimuli come with their phrase in one query (every clip report asks for them)."""
        clips = _PAGE_STIMULI.run(self.phrase_order[position - 1])
        if not clips:  # a phrase without stimuli, or one deleted: as phrase_at answers
            clips = list(self.phrase_at(position).stimuli.order_by("condition_id"))
        check_id = self.attention_pages.get(str(position))
        # A check deleted since it was drawn (never answered: answers protect it) is left out.
        if check_id and (check := AttentionCheck.objects.filter(pk=check_id).order_by().first()):
            clips.append(check)
        order = ordering.clip_order(self.order_seed, position, len(clips))
        return list(zip(ordering.letters(len(clips)), [clips[i] for i in order], strict=True))

    def store_page(self, position: int, clips: list, page: viewing.Page, scores: dict) -> None:
        """Store page ``position``'s ``scores`` with what the server recorded of its ``clips``
        (``(letter, stimulus)`` pairs): plays and seconds played per clip, time on the page.

        Call inside a transaction; raises IntegrityError when the page was stored meanwhile.
        """
        seen_clips = list(zip(clips, page.clips, strict=True))
        stimuli = [(x, clip, seen) for (x, clip), seen in seen_clips if isinstance(clip, Stimulus)]
        response = Response.objects.create(
            participant=self,
            phrase=stimuli[0][1].phrase,
            position=position,
            time_on_page_s=round(page.seconds_shown, 3),
        )
        Rating.objects.bulk_create(
            Rating(
                response=response,
                stimulus=stimulus,
                score=scores[letter],
                play_count=seen.play_count,
                seconds_played=seen.seconds_played,
            )
            for letter, stimulus, seen in stimuli
        )
        AttentionAnswer.objects.bulk_create(
            AttentionAnswer(
                response=response,
                attention_check=check,
                score=scores[letter],
                play_count=seen.play_count,
                seconds_played=seen.seconds_played,
            )
            for (letter, check), seen in seen_clips
            if isinstance(check, AttentionCheck)
        )
        self.record_page()

    def record_page(self) -> None:
        """Count one more submitted page; the last one completes the survey."""
        self.pages_done = self.responses.count()
        if self.pages_done >= self.page_count and self.completed_at is None:
            self.completed_at = timezone.now()
        self.save(update_fields=["pages_done", "completed_at"])


class PageView(models.Model):
    """One phrase page of one participant, from the first time the server showed it.

    The evidence of viewing hangs off it: each play's start and end (:class:`ClipEvent`) and
    the last value set on each slider (:class:`SliderValue`), all stamped with the server's clock.
    """

    participant = models.ForeignKey(
        Participant, on_delete=models.CASCADE, related_name="page_views"
    )
    position = models.PositiveSmallIntegerField()
    first_shown_at = models.DateTimeField(default=timezone.now)

    class Meta:
        ordering = ["participant", "position"]
        constraints = [
            models.UniqueConstraint(
                fields=["participant", "position"], name="page_view_once_per_position"
            ),
        ]

    def __str__(self):
        return f"{self.participant.code} page {self.position}"

    @classmethod
    def show(cls, participant: Participant, position: int) -> "PageView":
        """The page view of ``position``, created (and its clock started) the first time."""
        view, _ = cls.objects.get_or_create(participant=participant, position=position)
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

    def record(self, clips: list) -> viewing.Page:
        """This page's :class:`viewing.Page`, times in viewing seconds (:meth:`seconds_since`)."""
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
        return viewing.Page(tuple(seen), self.seconds_since(timezone.now()))

    def seconds_since(self, moment) -> float:
        """Viewing-clock seconds from the first showing to ``moment``: real seconds, unless a
        bench or test sets SURVEY_VIEWING_CLOCK_SCALE (refused in production)."""
        real_s = (moment - self.first_shown_at).total_seconds()
        return real_s * settings.SURVEY_VIEWING_CLOCK_SCALE

    def record_play(self, clip, kind: str, play: int, seq: int, client_ms: float, covered_s=None):
        """A play's start or end of ``clip`` (a stimulus or an attention check) as the page
        reported it: its sequence number, the browser's clock (``client_ms``) and, for an end,
        the seconds its played ranges cover. Timed by the server on the first report; a repeat
        (a retry, a replay) is ignored, so the record is the same whatever the order of arrival.

        One ``INSERT ... ON CONFLICT DO NOTHING``: the unique constraint keeps the first report.
        ``get_or_create`` took four statements (a read, a savepoint, the insert, its release),
        each a round trip to PostgreSQL, on the survey's most frequent request (docs/load.md)."""
        event = ClipEvent(
            page_view=self, play=play, kind=kind, seq=seq, client_ms=client_ms,
            covered_s=covered_s, **clip.event_fields(),
        )  # fmt: skip
        ClipEvent.objects.bulk_create([event], ignore_conflicts=True)

    def record_slider(self, clip, value: int, seq: int) -> None:
        """The value the participant set on ``clip``'s slider, report ``seq`` of the page: the
        one with the highest sequence number counts, whatever order the reports arrive in.

        An insert that keeps an existing row, then an update that only replaces an older one:
        two statements, correct under concurrent reports (the insert cannot lose a newer value,
        the update cannot replace one). ``update_or_create`` took a locking read and a write in
        a transaction, and knows no order."""
        names = clip.event_fields()
        now = timezone.now()
        SliderValue.objects.bulk_create(
            [SliderValue(page_view=self, value=value, seq=seq, set_at=now, **names)],
            ignore_conflicts=True,
        )
        SliderValue.objects.filter(page_view=self, seq__lt=seq, **names).update(
            value=value, seq=seq, set_at=now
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
                fields=["participant", "phrase"], name="response_once_per_phrase"
            ),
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


class AttentionAnswer(models.Model):
    """Where a participant set an attention check's slider, stored with their page; judged by
    :func:`evaluation.screening.attention_failures`, never a rating of a condition."""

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


# Clips made inside the app (evaluation.clip_jobs, evaluation.tasks): what makes a condition's
# motion, and one job per clip with its status and progress.


class ConditionMotion(models.Model):
    """What makes a condition's motion when the app renders its clips: a model and the checkpoint
    the researcher picked from the models folder, or (no model) the recording, from uploaded
    motion files."""

    condition = models.OneToOneField(
        Condition, on_delete=models.CASCADE, related_name="motion_source"
    )
    # A name of synthesis.learning.names.MODEL_NAMES; "" for the recording (uploaded motion).
    model_name = models.CharField(max_length=32, blank=True)
    # A checkpoint's file name in the models folder (HEADMOTION_MODELS); "" for <model>.pt.
    checkpoint = models.CharField(max_length=200, blank=True)

    class Meta:
        constraints = [
            models.CheckConstraint(
                condition=~Q(checkpoint__contains="/") & ~Q(checkpoint__contains="\\"),
                name="condition_motion_checkpoint_plain_name",
            ),
        ]

    def __str__(self):
        return f"{self.condition.name}: {self.model_name or 'recording'}"

    @property
    def is_recording(self) -> bool:
        return not self.model_name


class ClipJob(models.Model):
    """One clip of a phrase and condition, made by a background task (evaluation.tasks).

    Its files are rendered outside what is served, kept in storage under ``jobs/`` while the
    phrase's other clips are made (``staged``), and published as Stimulus rows, padded to one
    byte size per kind, when every clip of the phrase is rendered (clip_jobs.publish_phrase).
    """

    class Source(models.TextChoices):
        TEXT = "text", "A model over the phrase's words"
        MOTION = "motion", "A motion file"

    class Status(models.TextChoices):
        QUEUED = "queued", "Queued"
        RUNNING = "running", "Rendering"
        RENDERED = "rendered", "Rendered, waiting for the phrase's other clips"
        DONE = "done", "Done"
        FAILED = "failed", "Failed"

    experiment = models.ForeignKey(Experiment, on_delete=models.CASCADE, related_name="clip_jobs")
    phrase = models.ForeignKey(Phrase, on_delete=models.CASCADE, related_name="clip_jobs")
    condition = models.ForeignKey(Condition, on_delete=models.CASCADE, related_name="clip_jobs")
    source = models.CharField(max_length=8, choices=Source.choices)
    # The uploaded motion file (BVH, CSV or NPZ) of a motion job; never served.
    motion = models.FileField(upload_to="jobs/motion/", blank=True)
    # Seeds the random-word control's words, so that a re-run makes the same clip.
    random_words_seed = models.BigIntegerField(null=True, blank=True)
    # renderer.render.RenderSettings fields that differ from the defaults (small clips in tests).
    render = models.JSONField(default=dict, blank=True)
    status = models.CharField(max_length=8, choices=Status.choices, default=Status.QUEUED)
    # Counts the runs asked for; a task whose attempt is not the job's current one does nothing.
    attempt = models.PositiveIntegerField(default=0)
    frames_done = models.PositiveIntegerField(default=0)
    frame_total = models.PositiveIntegerField(default=0)
    created_at = models.DateTimeField(default=timezone.now)
    started_at = models.DateTimeField(null=True, blank=True)
    finished_at = models.DateTimeField(null=True, blank=True)
    # Written with the progress: a running job whose heartbeat stops has lost its worker.
    heartbeat_at = models.DateTimeField(null=True, blank=True)
    error = models.TextField(blank=True)
    task_result_id = models.CharField(max_length=64, blank=True)
    # {"mp4": name, "webm": name, "poster": name} in storage, rendered and not yet published.
    staged = models.JSONField(default=dict, blank=True)

    class Meta:
        ordering = ["experiment", "phrase", "condition"]
        constraints = [
            # One job per clip: submitting a phrase's clip again re-runs its job.
            models.UniqueConstraint(fields=["phrase", "condition"], name="clip_job_unique"),
            models.CheckConstraint(
                condition=Q(status__in=["queued", "running", "rendered", "done", "failed"]),
                name="clip_job_status_valid",
            ),
            models.CheckConstraint(
                condition=Q(source__in=["text", "motion"]), name="clip_job_source_valid"
            ),
        ]
        indexes = [
            # The experiment's task list and the demo's progress: jobs of one experiment by status.
            models.Index(fields=["experiment", "status"], name="clip_job_experiment_status"),
        ]

    def __str__(self):
        return f"{self.phrase.key} / {self.condition.name}: {self.status}"

    @property
    def duration_s(self) -> float | None:
        """Seconds from the start of the last run to its render's end (or to now, while it runs)."""
        if self.started_at is None:
            return None
        end = self.finished_at or (timezone.now() if self.status == self.Status.RUNNING else None)
        return None if end is None else max((end - self.started_at).total_seconds(), 0.0)

    def is_stalled(self, after_s: float = 120.0) -> bool:
        """Running with no progress for ``after_s``: its worker was killed or lost."""
        if self.status != self.Status.RUNNING:
            return False
        last = self.heartbeat_at or self.started_at
        return last is None or (timezone.now() - last).total_seconds() > after_s

    def is_unpublished(self, after_s: float = 120.0) -> bool:
        """Rendered long ago, with no clip of its phrase still to make: the worker that should
        have published the phrase was lost while publishing."""
        if self.status != self.Status.RENDERED or self.finished_at is None:
            return False
        if (timezone.now() - self.finished_at).total_seconds() <= after_s:
            return False
        waiting = [self.Status.QUEUED, self.Status.RUNNING, self.Status.FAILED]
        return not ClipJob.objects.filter(phrase_id=self.phrase_id, status__in=waiting).exists()

    def can_retry(self) -> bool:
        return self.status == self.Status.FAILED or self.is_stalled() or self.is_unpublished()


class ExperimentHead(models.Model):
    """The researcher's own head mesh for an experiment's clips made in the app (the built-in head
    when an experiment has none). Checked with :func:`renderer.mesh.load_head` at upload; each of
    ``pivot``, ``up`` and ``facing`` left empty takes load_head's default, and ``report`` is what
    it chose. Kept in storage under ``jobs/heads/``, never served."""

    experiment = models.OneToOneField(
        Experiment, on_delete=models.CASCADE, related_name="head_mesh"
    )
    mesh = models.FileField(upload_to="jobs/heads/")
    original_name = models.CharField(max_length=200)
    # [x, y, z] in the file's coordinates and units, or null for load_head's estimate.
    pivot = models.JSONField(null=True, blank=True)
    up = models.CharField(max_length=2, blank=True)  # "+x" .. "-z"; "" for the default
    facing = models.CharField(max_length=2, blank=True)
    units = models.CharField(max_length=2, default="m")  # "m", "cm" or "mm"
    report = models.TextField(blank=True)
    uploaded_at = models.DateTimeField(default=timezone.now)

    def __str__(self):
        return f"{self.experiment.slug}: {self.original_name}"

    def options(self) -> dict:
        """Keyword arguments of :func:`renderer.mesh.load_head` (JSON values), as given."""
        options = {"units": self.units}
        if self.pivot is not None:
            options["pivot"] = list(self.pivot)
        options.update({k: v for k, v in (("up", self.up), ("facing", self.facing)) if v})
        return options


class RateCount(models.Model):
    """One count of :class:`evaluation.counters.CounterCache` (the participant rate limits'
    counts when no Redis is set): a cache key, its integer value, and when it expires (seconds
    since the epoch, so that every database compares it the same way)."""

    key = models.CharField(max_length=255, primary_key=True)
    value = models.BigIntegerField()
    expires = models.FloatField(db_index=True)

    def __str__(self):
        return f"{self.key} = {self.value}"
