"""An experiment and what it shows: its conditions, phrases, stimuli and attention checks.

Anything a participant's browser sees is addressed by a random ``code`` or ``token``, never by a
primary key or a condition name (see docs/architecture.md, Contracts: stimulus files).
"""

from datetime import UTC

from django.apps import apps
from django.conf import settings
from django.db import models
from django.db.models import Count, Q
from django.urls import reverse
from django.utils import timezone

from evaluation import designs
from evaluation.analysis.population import Population
from evaluation.designs.workload import Workload
from evaluation.models import ordering
from stimuli.scales import SCALES, ScoreBand, bands_for

# Everyone who has rated anything: the default of the row methods, for code that filters itself.
EVERYONE = Population(simulated=True, in_progress=True)


class ExperimentQuerySet(models.QuerySet):
    def visible_to(self, user) -> "ExperimentQuerySet":
        """The experiments ``user`` may see, change and download: all of them for a superuser;
        for other staff, those they own or were added to as collaborators; none for anyone else.
        An experiment without an owner (made by a command, or before experiments had owners) is
        a superuser's until one gives it an owner. Every staff page, download and admin list
        goes through this (docs/running-a-study.md, "Experiments have owners")."""
        if not (user.is_authenticated and user.is_active and user.is_staff):
            return self.none()
        if user.is_superuser:
            return self
        shared = Experiment.collaborators.through.objects.filter(user=user).values("experiment")
        return self.filter(Q(owner=user) | Q(pk__in=shared))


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
    # What a page asks: a key of evaluation.designs.DESIGNS (docs/designs.md); fixed once anyone
    # has answered (the admin refuses).
    design = models.CharField(max_length=16, choices=designs.CHOICES, default=designs.DEFAULT)
    instructions = models.TextField(blank=True)
    scale = models.CharField(max_length=16, choices=Scale.choices, default=Scale.STUDY)
    slider_start = models.PositiveSmallIntegerField(default=50)
    phrases_per_participant = models.PositiveSmallIntegerField(default=9)
    # A return link for crowdsourced runs; "{code}" is replaced by the completion code.
    completion_url = models.URLField(max_length=500, blank=True)
    status = models.CharField(max_length=8, choices=Status.choices, default=Status.DRAFT)
    created_at = models.DateTimeField(default=timezone.now)
    captions = models.BooleanField(
        "captions",
        default=False,
        help_text="Show the phrase's words as captions on every clip (a WebVTT track timed from "
        "its word timings), e.g. for participants who are deaf or hard of hearing. Off by "
        "default: words on screen may change how the motion is judged, so say in your report "
        "whether they were on.",
    )
    # Who may see, change and download it besides superusers (ExperimentQuerySet.visible_to).
    owner = models.ForeignKey(
        settings.AUTH_USER_MODEL,
        on_delete=models.SET_NULL,
        null=True,
        blank=True,
        related_name="owned_experiments",
        help_text="Sees, changes and downloads it; empty: superusers only.",
    )
    collaborators = models.ManyToManyField(
        settings.AUTH_USER_MODEL,
        blank=True,
        related_name="shared_experiments",
        help_text="Researchers who may see, change and download it as the owner does.",
    )
    # Post-screening (evaluation.analysis.screening), applied by the report and marked in the exports.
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

    objects = ExperimentQuerySet.as_manager()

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
                condition=Q(design__in=list(designs.DESIGNS)),
                name="experiment_design_valid",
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
    def design_kind(self) -> designs.Design:
        """This experiment's design object (:data:`evaluation.designs.DESIGNS`): what its pages
        ask and show, how their answers are stored, its report and exports."""
        return designs.DESIGNS[self.design]

    @property
    def is_open(self) -> bool:
        return self.status == self.Status.OPEN

    def admits(self, user) -> bool:
        """Whether ``user`` may take part now: anyone while open, staff also in draft (piloting)."""
        return self.is_open or (self.status == self.Status.DRAFT and user.is_staff)

    def phrases_per_participant_now(self) -> int:
        """The phrases a participant enrolling now is shown: as set, or every phrase that has
        all its clips (:meth:`PhraseQuerySet.ready_for`) when fewer have."""
        return min(self.phrases_per_participant, Phrase.objects.ready_for(self).count())

    def workload_now(self) -> Workload:
        """The pages, clips and answers of a participant enrolled now, by enrolment's own rules
        (:meth:`evaluation.designs.base.Design.workload`): what the consent page promises."""
        return self.design_kind.workload(
            self.phrases_per_participant_now(),
            self.shown_conditions().count(),
            self.attention_checks.count(),
        )

    def pages_per_participant(self) -> int:
        """The pages a participant enrolled now goes through: a page per phrase (single-stimulus
        ratings: a page per clip of those phrases), and outside MUSHRA an attention check's page
        for each check."""
        return self.workload_now().pages

    def expected_minutes(self) -> int | None:
        """How long taking part takes, in whole minutes (docs/running-a-study.md says how it is
        estimated from the clips' lengths); None while the experiment has no clips."""
        lengths = Stimulus.objects.filter(
            phrase__experiment=self, condition__matched__isnull=True
        ).aggregate(mean=models.Avg("duration_s"))["mean"]
        return None if lengths is None else self.workload_now().expected_minutes(lengths)

    def shown_conditions(self):
        """The conditions compared with each other: all but the hidden mismatched twins of the
        appropriateness design (:attr:`Condition.matched`)."""
        return self.conditions.filter(matched__isnull=True)

    def page_conditions(self):
        """The conditions whose clips a page of this design shows (the design says which)."""
        return self.design_kind.page_conditions(self)

    def completion_link(self, completion_code: str) -> str:
        return self.completion_url.replace("{code}", completion_code) if self.completion_url else ""

    # The participation models are looked up by name (apps.get_model): they import this module.
    def has_responses(self) -> bool:
        return (
            apps.get_model("evaluation", "Response")
            .objects.filter(participant__experiment=self)
            .exists()
        )

    def media_names(self) -> list[str]:
        """Storage names of every file this experiment's phrases, stimuli and checks own."""
        names = [p.audio.name for p in self.phrases.all() if p.audio]
        names += [p.mismatch_outside["audio"] for p in self.phrases.all()
                  if p.mismatch_outside.get("audio")]  # fmt: skip
        for stimulus in Stimulus.objects.filter(phrase__experiment=self):
            names += [f.name for f in (stimulus.mp4, stimulus.webm, stimulus.poster) if f]
        for check in self.attention_checks.all():
            names += [f.name for f in (check.mp4, check.webm, check.poster) if f]
        for clip in AttentionClip.objects.filter(attention_check__experiment=self):
            names += [f.name for f in (clip.mp4, clip.webm, clip.poster) if f]
        return names

    def screening_settings(self):
        """The screening rules set on this experiment, as evaluation.analysis.mushra_report reads them."""
        from evaluation.analysis.mushra_report import (
            ScreeningSettings,  # SciPy and Matplotlib: only when used
        )

        return ScreeningSettings(
            study_threshold=self.screen_study_threshold,
            bs1534_reference=self.screen_bs1534_reference,
            bs1534_anchor=self.screen_bs1534_anchor,
            attention_tolerance=self.attention_tolerance,
            exclude_attention_failures=self.screen_attention,
        )

    def participants_in(self, population: Population):
        """This experiment's participants that ``population`` covers
        (:class:`evaluation.analysis.population.Population`)."""
        participants = self.participants.all()
        if not population.simulated:
            participants = participants.filter(simulated=False)
        if not population.in_progress:
            participants = participants.filter(completed_at__isnull=False)
        return participants

    def attention_rows(self, population: Population = EVERYONE) -> list[dict]:
        """Every stored answer to an attention check of the participants ``population`` covers
        (all of them by default): participant code, page position, the instructed score and
        the answer, ordered like :meth:`rating_rows`."""
        answers = apps.get_model("evaluation", "AttentionAnswer").objects.filter(
            response__participant__in=self.participants_in(population)
        )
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

    def rating_rows(self, population: Population = EVERYONE) -> list[dict]:
        """Every rating of the participants ``population`` covers (all of them by default) as a
        plain dict (the input of evaluation.analysis.mushra_report and evaluation.analysis.exports),
        ordered by participant, page position and condition.

        The letter is the one the participant saw, recomputed from their clip order as
        :meth:`Participant.clips_at` draws it (or read from the page's drawn clips, in the other
        designs); times are ISO 8601 in UTC.
        """
        ratings = apps.get_model("evaluation", "Rating").objects.filter(
            response__participant__in=self.participants_in(population)
        )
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
            if participant.page_clips:  # a design whose pages' clips were drawn at enrolment
                shown = participant.page_clips[response.position - 1]
                letter = ordering.letters(len(shown))[shown.index(rating.stimulus_id)]
            else:
                stimuli = by_phrase[response.phrase_id]
                if participant.drawn_stimuli:  # the page's clips as drawn at enrolment
                    drawn = set(participant.drawn_stimuli[response.position - 1])
                    stimuli = [pk for pk in stimuli if pk in drawn]
                # An attention check on the page is one more clip, after the stimuli (as clips_at).
                check_id = participant.attention_pages.get(str(response.position))
                n_clips = len(stimuli) + (str(check_id) in check_ids)
                order = ordering.clip_order(participant.order_seed, response.position, n_clips)
                letter = ordering.letters(n_clips)[order.index(stimuli.index(rating.stimulus_id))]
            rows.append(
                {
                    **self._who(participant),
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

    def _who(self, participant) -> dict:
        """The columns that say whose row it is, first in every exported row."""
        return {
            "experiment": self.slug,
            "participant": participant.code,
            "simulated": participant.simulated,
            "completed": participant.completed_at is not None,
            "prolific_pid": participant.prolific_pid,
            "study_id": participant.study_id,
            "session_id": participant.session_id,
        }

    def pair_rows(self, population: Population = EVERYONE, extra=None) -> list[dict]:
        """Every answer to a page of two clips (pairwise preference, speech appropriateness) of
        the participants ``population`` covers, as plain dicts ordered like :meth:`rating_rows`:
        the two sides' conditions (``left``, ``right``), the ``answer`` (+2 left much better ..
        -2 right much better) and what the server recorded of each side's plays.

        ``extra(left condition, right condition, answer)`` adds the design's own columns (speech
        appropriateness: the compared ``condition``, ``matched_side`` and its ``score``); by
        default the design's (:meth:`evaluation.designs.base.PairPages.pair_row`)."""
        extra = extra or getattr(self.design_kind, "pair_row", lambda *_: {})
        answers = apps.get_model("evaluation", "PairAnswer").objects.filter(
            response__participant__in=self.participants_in(population)
        )
        answers = answers.select_related(
            "response__participant", "response__phrase", "left__condition", "right__condition"
        ).order_by(
            "response__participant__consented_at", "response__participant_id", "response__position"
        )
        rows = []
        for answer in answers:
            response, participant = answer.response, answer.response.participant
            left, right = answer.left.condition, answer.right.condition
            row = {
                **self._who(participant),
                "phrase": response.phrase.key,
                "position": response.position,
                "left": left.name,
                "right": right.name,
                "answer": answer.answer,
                "left_play_count": answer.left_play_count,
                "left_seconds_played": answer.left_seconds_played,
                "right_play_count": answer.right_play_count,
                "right_seconds_played": answer.right_seconds_played,
                "time_on_page_s": response.time_on_page_s,
                "submitted_at": response.submitted_at.astimezone(UTC).isoformat(),
            }
            rows.append(row | extra(left, right, answer.answer))
        return rows

    def to_dict(self) -> dict:
        return {
            "slug": self.slug,
            "design": self.design,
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

    class Mismatch(models.TextChoices):
        """What a speech-appropriateness twin changes (docs/designs.md, mismatched clips)."""

        NONE = "", "Not a mismatched twin"
        MOTION = "motion", "Mismatched motion: another phrase's motion over this phrase's speech"
        SPEECH = "speech", "Mismatched speech: this phrase's motion over another phrase's speech"

    experiment = models.ForeignKey(Experiment, on_delete=models.CASCADE, related_name="conditions")
    name = models.CharField(max_length=64)
    role = models.CharField(max_length=16, choices=Role.choices)
    # Set on a speech-appropriateness twin ("rnn_mismatched"): the condition whose motion it
    # shows over another phrase's words. Hidden from the other designs and from comparisons.
    matched = models.OneToOneField(
        "self",
        on_delete=models.CASCADE,
        null=True,
        blank=True,
        related_name="mismatched",
        help_text="Only for speech appropriateness: the condition this one is the mismatched "
        "version of (its motion made for another phrase).",
    )
    # A twin's kind: what its clips take from another phrase (its motion, or its speech).
    mismatch = models.CharField(max_length=8, choices=Mismatch.choices, default="", blank=True)

    class Meta:
        ordering = ["experiment", "pk"]
        constraints = [
            models.UniqueConstraint(fields=["experiment", "name"], name="condition_name_unique"),
            models.CheckConstraint(
                condition=~Q(matched=models.F("pk")), name="condition_not_its_own_mismatch"
            ),
            models.CheckConstraint(
                condition=Q(role__in=["reference", "system", "anchor"]), name="condition_role_valid"
            ),
            models.CheckConstraint(
                condition=Q(matched__isnull=True, mismatch="")
                | Q(matched__isnull=False, mismatch__in=["motion", "speech"]),
                name="condition_twin_has_a_mismatch_kind",
            ),
        ]

    def __str__(self):
        return f"{self.name} ({self.role})"

    def to_dict(self) -> dict:
        result = {"name": self.name, "role": self.role}
        if self.matched_id is not None:
            result["mismatched_of"] = self.matched.name
        return result


class PhraseQuerySet(models.QuerySet):
    def ready_for(self, experiment: "Experiment") -> "PhraseQuerySet":
        """``experiment``'s phrases that have a stored clip of every condition its pages show
        (:meth:`Experiment.page_conditions`): the only ones a participant can draw.

        Derived from the Stimulus rows, not kept in a flag: a phrase's clips are stored in one
        transaction (:func:`evaluation.clips.store.store_phrases`), so a phrase becomes ready
        at the commit that stores its last clip, and no flag can disagree with the rows (a
        condition added since, a stimulus deleted in the admin)."""
        needed = list(experiment.page_conditions().values_list("pk", flat=True))
        if not needed:
            return self.none()
        clips = Count("stimuli", filter=Q(stimuli__condition__in=needed), distinct=True)
        return (
            self.filter(experiment=experiment)
            .annotate(clips_shown=clips)
            .filter(clips_shown=len(needed))
        )


class Phrase(models.Model):
    experiment = models.ForeignKey(Experiment, on_delete=models.CASCADE, related_name="phrases")
    key = models.CharField(max_length=100)
    text = models.TextField()
    # [[word, start_s, end_s], ...] in seconds, in order, non-overlapping.
    timings = models.JSONField(default=list)
    audio = models.FileField(upload_to="audio/", blank=True)
    # Speech appropriateness: the phrase whose words (or recorded motion) make this phrase's
    # mismatched clips, drawn once by evaluation.analysis.appropriateness.mismatch_partners.
    mismatch_source = models.ForeignKey(
        "self", on_delete=models.SET_NULL, null=True, blank=True, related_name="+"
    )
    # The source from outside the experiment's phrases when no phrase is long (or short) enough:
    # {"corpus": folder, "utterance": id, "timings": [[word, start_s, end_s], ...], "frames": n}
    # (evaluation.clips.mismatches); {} when the source is a phrase or none is drawn.
    mismatch_outside = models.JSONField(default=dict, blank=True)

    objects = PhraseQuerySet.as_manager()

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
    participant (:func:`evaluation.models.ordering.attention_pages`). To a browser it is one more clip:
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
        """The check as its clip says it, in its experiment's design ("Set this slider to 20",
        "Choose this clip: much better")."""
        words = self.experiment.design_kind.instruction(self.instructed_score)
        return f"{self.experiment.slug}: {words}"

    media_file = Stimulus.media_file

    @property
    def record_key(self) -> tuple:
        return (None, self.pk)

    def event_fields(self) -> dict:
        return {"attention_check": self}


class AttentionClip(models.Model):
    """An attention check as one phrase's page shows it: the check's clip padded to the byte size
    of that phrase's clips (:mod:`evaluation.clips.store`), so that its ``Content-Length`` does not
    set it apart from the page's stimuli. Its own token, like every clip a browser fetches; what a
    participant does with it is recorded against the check.

    A rendered check is rendered anew for each phrase at that phrase's length
    (:func:`evaluation.clips.attention_checks.add_rendered_check`): then the clip carries its own
    ``duration_s`` and ``frame_count``; empty, it is the check's one clip and its length."""

    attention_check = models.ForeignKey(
        AttentionCheck, on_delete=models.CASCADE, related_name="clips"
    )
    phrase = models.ForeignKey(Phrase, on_delete=models.CASCADE, related_name="attention_clips")
    token = models.CharField(max_length=32, unique=True, default=ordering.new_token)
    mp4 = models.FileField(upload_to="stimuli/")
    webm = models.FileField(upload_to="stimuli/", blank=True)
    poster = models.FileField(upload_to="stimuli/", blank=True)
    # Its own length when rendered for its phrase; null: the check's (one clip for every phrase).
    own_duration_s = models.FloatField(null=True, blank=True)
    own_frame_count = models.PositiveIntegerField(null=True, blank=True)

    class Meta:
        ordering = ["attention_check", "phrase"]
        constraints = [
            models.UniqueConstraint(
                fields=["attention_check", "phrase"], name="attention_clip_unique"
            ),
        ]

    def __str__(self):
        return f"{self.attention_check} / {self.phrase.key}"

    media_file = Stimulus.media_file

    # What the survey reads of a clip on a page: the check's.
    @property
    def instructed_score(self) -> int:
        return self.attention_check.instructed_score

    @property
    def duration_s(self) -> float:
        return self.own_duration_s or self.attention_check.duration_s

    @property
    def frame_count(self) -> int:
        return self.own_frame_count or self.attention_check.frame_count

    @property
    def record_key(self) -> tuple:
        return (None, self.attention_check_id)

    def event_fields(self) -> dict:
        return {"attention_check_id": self.attention_check_id}
