"""Who takes part and what they are shown: a participant, enrolled with their pages drawn
(:func:`evaluation.actions.enrol`), the clips of each of their pages, the count of pages done."""

from django.db import models
from django.db.models import Q
from django.urls import reverse
from django.utils import timezone

from evaluation.lib.compiled import CompiledQuery
from evaluation.models import ordering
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
