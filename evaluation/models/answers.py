"""What a participant answered, one row per submitted page (:class:`Response`) and under it the
design's answer: a :class:`Rating` per clip scored, a :class:`PairAnswer` about a pair of clips,
an :class:`AttentionAnswer` per attention check met. Written only by the designs' ``store``
through :func:`evaluation.actions.store_answer`."""

from django.db import models
from django.db.models import Q
from django.utils import timezone

from evaluation.models.experiments import AttentionCheck, Phrase, Stimulus
from evaluation.models.participants import Participant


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
