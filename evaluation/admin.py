"""The researcher's view of the survey at /admin/: experiments, stimuli, participants, ratings."""

from django.contrib import admin
from django.db.models import Count
from django.urls import reverse
from django.utils.html import format_html

from evaluation.admin_tasks import ClipTasksAdmin
from evaluation.models import (
    AttentionAnswer,
    AttentionCheck,
    ClipEvent,
    Condition,
    Experiment,
    PageView,
    Participant,
    Phrase,
    Rating,
    Response,
    SliderValue,
    Stimulus,
)


class ConditionInline(admin.TabularInline):
    model = Condition
    extra = 0


class AttentionCheckInline(admin.TabularInline):
    """Added by ``manage.py add_attention_checks``; shown here, not edited."""

    model = AttentionCheck
    extra = 0
    fields = ["instructed_score", "token", "duration_s", "frame_count"]
    readonly_fields = fields
    can_delete = False


@admin.register(Experiment)
class ExperimentAdmin(ClipTasksAdmin, admin.ModelAdmin):
    list_display = ["title", "slug", "status", "scale", "phrase_count", "participant_count", "link"]
    list_filter = ["status", "scale"]
    search_fields = ["title", "slug"]
    readonly_fields = ["code", "created_at", "results"]
    inlines = [ConditionInline, AttentionCheckInline]
    actions = ["open_experiments", "close_experiments"]

    def get_queryset(self, request):
        return (
            super()
            .get_queryset(request)
            .annotate(
                n_phrases=Count("phrases", distinct=True),
                n_participants=Count("participants", distinct=True),
            )
        )

    @admin.display(description="phrases", ordering="n_phrases")
    def phrase_count(self, obj):
        return obj.n_phrases

    @admin.display(description="participants", ordering="n_participants")
    def participant_count(self, obj):
        return obj.n_participants

    @admin.display(description="participant link")
    def link(self, obj):
        return obj.get_absolute_url()

    @admin.display(description="results")
    def results(self, obj):
        if obj.pk is None:
            return "-"
        return format_html(
            '<a href="{}">Report</a> · <a href="{}">report file</a> · <a href="{}">ratings CSV</a>'
            ' · <a href="{}">JSON</a> · <a href="{}">webMUSHRA mushra.csv</a>',
            reverse("evaluation:report", args=[obj.slug]),
            reverse("evaluation:report_file", args=[obj.slug]),
            reverse("evaluation:export", args=[obj.slug, "csv"]),
            reverse("evaluation:export", args=[obj.slug, "json"]),
            reverse("evaluation:export", args=[obj.slug, "mushra"]),
        )

    @admin.action(description="Open the selected experiments to participants")
    def open_experiments(self, request, queryset):
        queryset.update(status=Experiment.Status.OPEN)

    @admin.action(description="Close the selected experiments")
    def close_experiments(self, request, queryset):
        queryset.update(status=Experiment.Status.CLOSED)


@admin.register(Condition)
class ConditionAdmin(admin.ModelAdmin):
    list_display = ["name", "role", "experiment"]
    list_filter = ["role", "experiment"]


class StimulusInline(admin.TabularInline):
    model = Stimulus
    extra = 0
    readonly_fields = ["token", "duration_s", "frame_count"]


@admin.register(Phrase)
class PhraseAdmin(admin.ModelAdmin):
    list_display = ["key", "text", "experiment"]
    list_filter = ["experiment"]
    search_fields = ["key", "text"]
    inlines = [StimulusInline]


@admin.register(Stimulus)
class StimulusAdmin(admin.ModelAdmin):
    list_display = ["phrase", "condition", "token", "duration_s", "frame_count"]
    list_filter = ["condition__experiment", "condition__name"]
    search_fields = ["token", "phrase__key"]
    readonly_fields = ["token"]


@admin.register(Participant)
class ParticipantAdmin(admin.ModelAdmin):
    list_display = [
        "code",
        "experiment",
        "pages_done",
        "completed_at",
        "prolific_pid",
        "consented_at",
        "simulated",
    ]
    list_filter = ["experiment", "simulated", ("completed_at", admin.EmptyFieldListFilter)]
    search_fields = ["code", "prolific_pid", "completion_code"]
    readonly_fields = [
        "code", "order_seed", "phrase_order", "attention_pages", "consented_at", "user_agent",
        "simulated",
    ]  # fmt: skip


class RatingInline(admin.TabularInline):
    model = Rating
    extra = 0
    readonly_fields = ["stimulus", "score", "play_count", "seconds_played"]
    can_delete = False


class AttentionAnswerInline(admin.TabularInline):
    model = AttentionAnswer
    extra = 0
    readonly_fields = ["attention_check", "score", "play_count", "seconds_played"]
    can_delete = False


@admin.register(Response)
class ResponseAdmin(admin.ModelAdmin):
    list_display = ["participant", "phrase", "position", "submitted_at", "time_on_page_s"]
    list_filter = ["participant__experiment"]
    inlines = [RatingInline, AttentionAnswerInline]


@admin.register(Rating)
class RatingAdmin(admin.ModelAdmin):
    list_display = ["response", "stimulus", "condition", "score", "play_count", "seconds_played"]
    list_filter = ["stimulus__condition__experiment", "stimulus__condition__name"]

    @admin.display(description="condition", ordering="stimulus__condition__name")
    def condition(self, obj):
        return obj.stimulus.condition.name


class ClipEventInline(admin.TabularInline):
    model = ClipEvent
    extra = 0
    readonly_fields = ["stimulus", "attention_check", "play", "kind", "at"]
    can_delete = False


class SliderValueInline(admin.TabularInline):
    model = SliderValue
    extra = 0
    readonly_fields = ["stimulus", "attention_check", "value", "set_at"]
    can_delete = False


@admin.register(PageView)
class PageViewAdmin(admin.ModelAdmin):
    """The server's record of each page shown: the evidence its ratings were accepted on."""

    list_display = ["participant", "position", "first_shown_at"]
    list_filter = ["participant__experiment"]
    readonly_fields = ["participant", "position", "first_shown_at"]
    inlines = [ClipEventInline, SliderValueInline]
