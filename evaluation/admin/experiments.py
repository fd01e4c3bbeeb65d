"""The researcher's view of the survey at /admin/: experiments, stimuli, participants, ratings.

An experiment's page shows whether it is ready to open (``evaluation.clips.readiness``) and its clips;
clips come in through its upload page (``evaluation.admin.uploads``), never through the stimulus
forms, so that every stored clip is checked and padded like the others.
"""

from django import forms
from django.contrib import admin, messages
from django.contrib.admin.utils import unquote
from django.contrib.auth import get_user_model
from django.db import models
from django.db.models import Count
from django.http import Http404
from django.urls import reverse
from django.utils.html import format_html, format_html_join

from evaluation.admin.clip_pages import ClipTasksAdmin
from evaluation.admin.uploads import ClipUploadAdmin
from evaluation.clips import attention_checks, mismatches, readiness
from evaluation.models import (
    AttentionAnswer,
    AttentionCheck,
    ClipEvent,
    Condition,
    Experiment,
    PageView,
    PairAnswer,
    Participant,
    Phrase,
    Rating,
    Response,
    SliderValue,
    Stimulus,
)
from evaluation.models.ownership import limit_to_visible
from evaluation.results import downloads

# How each model reaches its experiment, for the admins below and their foreign-key choices.
EXPERIMENT_PATHS = {
    Condition: "experiment",
    Phrase: "experiment",
    Participant: "experiment",
    AttentionCheck: "experiment",
    Stimulus: "phrase__experiment",
    Response: "participant__experiment",
    Rating: "response__participant__experiment",
    PageView: "participant__experiment",
}


class VisibleByExperiment:
    """Admin mixin: only the rows of experiments the user may see (their own, those they
    collaborate on; all for a superuser), in lists, filters, pages and foreign-key choices."""

    experiment_path = "experiment"

    def get_queryset(self, request):
        return limit_to_visible(super().get_queryset(request), request, self.experiment_path)

    def formfield_for_foreignkey(self, db_field, request, **kwargs):
        related = db_field.related_model
        if related is Experiment:
            kwargs["queryset"] = Experiment.objects.visible_to(request.user)
        elif related in EXPERIMENT_PATHS:
            kwargs["queryset"] = limit_to_visible(
                related.objects.all(), request, EXPERIMENT_PATHS[related]
            )
        return super().formfield_for_foreignkey(db_field, request, **kwargs)


def only_visible(path: str) -> tuple:
    """A list filter on an experiment that lists only the experiments in the admin's rows."""
    return (path, admin.RelatedOnlyFieldListFilter)


class ConditionInline(admin.TabularInline):
    model = Condition
    extra = 0

    def has_add_permission(self, request, obj=None):
        """No condition is added once anyone has answered: no drawn phrase could get its clip,
        so nobody new could enrol (docs/running-a-study.md, "Changing a live study")."""
        if obj is not None and obj.has_responses():
            return False
        return super().has_add_permission(request, obj)

    def formfield_for_foreignkey(self, db_field, request, **kwargs):
        if db_field.name == "matched":
            # A twin's condition is one of this experiment's compared conditions: never another
            # researcher's, whose names this list would show.
            object_id = request.resolver_match.kwargs.get("object_id")
            conditions = Condition.objects.filter(matched__isnull=True)
            kwargs["queryset"] = (
                conditions.filter(experiment_id=unquote(object_id))
                if object_id
                else Condition.objects.none()
            )
        return super().formfield_for_foreignkey(db_field, request, **kwargs)


class AttentionCheckInline(admin.TabularInline):
    """Added by ``manage.py add_attention_checks``; shown here, not edited."""

    model = AttentionCheck
    extra = 0
    fields = ["instructed_score", "token", "duration_s", "frame_count"]
    readonly_fields = fields
    can_delete = False

    def has_add_permission(self, request, obj=None):
        """A check is rendered or uploaded by the command (its clip, padded per phrase): a row
        added here would have no fields to fill and save nothing."""
        return False


# Prolific replaces these placeholders in a study URL with the participant's ids (its docs,
# "external_study_url"); the survey stores them (evaluation.survey.views.EXTERNAL_IDS).
PROLIFIC_QUERY = (
    "?PROLIFIC_PID={{%PROLIFIC_PID%}}&STUDY_ID={{%STUDY_ID%}}&SESSION_ID={{%SESSION_ID%}}"
)


def links_for(request, experiment: Experiment) -> dict:
    """The participant link, the study URL to paste into Prolific, and the completion URL."""
    url = request.build_absolute_uri(experiment.get_absolute_url())
    return {
        "participant_url": url,
        "prolific_url": url + PROLIFIC_QUERY,
        "completion_url": experiment.completion_url,
    }


class ExperimentForm(forms.ModelForm):
    """The admin's experiment form (ModelAdmin gives it its model and fields)."""

    def clean(self):
        """An experiment opens only when it is ready (as it will be stored: this form's scale and
        screening rules, the stored conditions and clips). One already open may be edited."""
        data = super().clean()
        opening = self.instance.status != Experiment.Status.OPEN  # the stored status, until saved
        if data.get("status") == Experiment.Status.OPEN and opening:
            candidate = Experiment(pk=self.instance.pk, **{
                name: data[name] for name in (
                    "scale", "design", "screen_study_threshold", "screen_bs1534_reference",
                    "screen_bs1534_anchor",
                ) if name in data
            })  # fmt: skip
            problems = readiness.check(candidate)
            if problems:
                self.add_error("status", ["It cannot open yet:", *problems])
        return data


@admin.register(Experiment)
class ExperimentAdmin(ClipTasksAdmin, ClipUploadAdmin, admin.ModelAdmin):
    form = ExperimentForm
    # Django 6's default for a return link typed without a scheme; silences its warning now.
    formfield_overrides = {models.URLField: {"assume_scheme": "https"}}
    list_display = [
        "title", "slug", "design", "status", "scale", "phrase_count", "participant_count", "link",
    ]  # fmt: skip
    list_filter = ["status", "design", "scale"]
    search_fields = ["title", "slug"]
    filter_horizontal = ["collaborators"]
    readonly_fields = ["code", "created_at", "ready", "check_lengths", "clips", "results"]
    inlines = [ConditionInline, AttentionCheckInline]
    actions = [
        "open_experiments",
        "close_experiments",
        "add_mismatched_clips",
        "add_mismatched_speech_clips",
    ]

    def get_queryset(self, request):
        return Experiment.objects.visible_to(request.user).annotate(
            n_phrases=Count("phrases", distinct=True),
            n_participants=Count("participants", distinct=True),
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

    def _visible(self, request, object_id) -> Experiment:
        """The experiment, or 404 when it does not exist or is another researcher's (the admin
        would redirect to its index with "does not exist")."""
        experiment = self.get_object(request, unquote(object_id))
        if experiment is None:
            raise Http404("No such experiment.")
        return experiment

    def change_view(self, request, object_id, form_url="", extra_context=None):
        """The experiment's page, with its participant link and Prolific's URLs above the form
        (absolute, from this request's host), each with a copy button."""
        experiment = self._visible(request, object_id)
        extra = dict(extra_context or {})
        extra.update(links_for(request, experiment))
        return super().change_view(request, object_id, form_url, extra_context=extra)

    def delete_view(self, request, object_id, extra_context=None):
        self._visible(request, object_id)
        return super().delete_view(request, object_id, extra_context)

    def history_view(self, request, object_id, extra_context=None):
        self._visible(request, object_id)
        return super().history_view(request, object_id, extra_context)

    def get_readonly_fields(self, request, obj=None):
        """Only a superuser gives an experiment to another owner; its owner (or a superuser)
        chooses its collaborators."""
        fields = list(super().get_readonly_fields(request, obj))
        if obj is not None and obj.has_responses():
            fields.append("design")  # answers of one design cannot be read as another's
        if not request.user.is_superuser:
            fields.append("owner")
            if obj is not None and obj.owner_id != request.user.pk:
                fields.append("collaborators")
        return fields

    def formfield_for_foreignkey(self, db_field, request, **kwargs):
        if db_field.name == "owner":
            kwargs["queryset"] = get_user_model().objects.filter(is_staff=True, is_active=True)
        return super().formfield_for_foreignkey(db_field, request, **kwargs)

    def formfield_for_manytomany(self, db_field, request, **kwargs):
        if db_field.name == "collaborators":
            kwargs["queryset"] = get_user_model().objects.filter(is_staff=True, is_active=True)
        return super().formfield_for_manytomany(db_field, request, **kwargs)

    def save_model(self, request, obj, form, change):
        """A new experiment is its maker's unless a superuser named another owner."""
        if not change and obj.owner_id is None:
            obj.owner = request.user
        super().save_model(request, obj, form, change)

    def get_fields(self, request, obj=None):
        """An experiment's page shows the settings its design reads: no slider start, score
        bands or screening rules where no page has a slider (evaluation.designs)."""
        fields = list(super().get_fields(request, obj))
        if obj is None:
            return fields
        return [name for name in fields if name not in obj.design_kind.unused_fields]

    @admin.display(description="results")
    def results(self, obj):
        """The report, its file, and each export the experiment's design has."""
        if obj.pk is None:
            return "-"
        links = [
            (reverse("evaluation:report", args=[obj.slug]), "Report"),
            (reverse("evaluation:report_file", args=[obj.slug]), "report file"),
            *(
                (reverse("evaluation:export", args=[obj.slug, fmt]), label)
                for fmt, label in downloads.download_links(obj)
            ),
        ]
        return format_html_join(" · ", '<a href="{}">{}</a>', links)

    @admin.display(description="ready to open")
    def ready(self, obj):
        facts = readiness.facts_of(obj)
        problems, notes = readiness.problems(facts), readiness.notes(facts)
        shown = format_html_join("", "<li>{}</li>", ((n,) for n in notes))
        if notes:
            shown = format_html('<ul class="ready-notes" id="ready-notes">{}</ul>', shown)
        if not problems:
            if notes:
                return format_html(
                    "Ready: every phrase participants can draw has its clips.{}", shown
                )
            return "Ready: every phrase has a clip for every condition."
        items = format_html_join("", "<li>{}</li>", ((p,) for p in problems))
        return format_html('Not ready:<ul class="ready-problems">{}</ul>{}', items, shown)

    @admin.display(description="attention checks' lengths")
    def check_lengths(self, obj):
        if obj.pk is None or not obj.attention_checks.exists():
            return "No attention checks."
        if not (warnings := attention_checks.length_warnings(obj)):
            return "Every check is as long as the clips of each page it is on."
        items = format_html_join("", "<li>{}</li>", ((w,) for w in warnings))
        return format_html('<ul class="check-length-warnings">{}</ul>', items)

    @admin.display(description="clips")
    def clips(self, obj):
        if obj.pk is None:
            return "-"
        names = list(obj.conditions.values_list("name", flat=True))
        cells = {
            (s.phrase_id, s.condition.name): s
            for s in Stimulus.objects.filter(phrase__experiment=obj).select_related("condition")
        }
        rows = []
        for phrase in obj.phrases.all():
            row = format_html_join(
                "", "<td>{}</td>", ((_clip_cell(cells.get((phrase.pk, n))),) for n in names)
            )
            rows.append(format_html('<tr><th scope="row">{}</th>{}</tr>', phrase.key, row))
        if not rows:
            return format_html(
                'None yet: <a href="{}">upload clips</a>.',
                reverse("admin:evaluation_experiment_upload", args=[obj.pk]),
            )
        head = format_html_join("", '<th scope="col">{}</th>', ((n,) for n in names))
        return format_html(
            '<table class="experiment-clips"><thead><tr><th scope="col">phrase</th>{}</tr></thead>'
            "<tbody>{}</tbody></table>",
            head,
            format_html_join("", "{}", ((r,) for r in rows)),
        )

    @admin.action(description="Open the selected experiments to participants")
    def open_experiments(self, request, queryset):
        """Open the experiments that are ready; say for each of the others what is missing."""
        ready = []
        for experiment in queryset:
            problems = readiness.check(experiment)
            if problems:
                self.message_user(
                    request,
                    f"{experiment.title} was not opened: {' '.join(problems)}",
                    messages.ERROR,
                )
            else:
                ready.append(experiment.pk)
        if ready:
            Experiment.objects.filter(pk__in=ready).update(status=Experiment.Status.OPEN)
            self.message_user(request, f"Opened {len(ready)} experiment(s).", messages.SUCCESS)

    @admin.action(description="Close the selected experiments")
    def close_experiments(self, request, queryset):
        queryset.update(status=Experiment.Status.CLOSED)

    @admin.action(description="Add mismatched clips (mismatched motion)", permissions=["change"])
    def add_mismatched_clips(self, request, queryset):
        """Speech appropriateness: draw the mismatches and queue the mismatched clips
        (``manage.py add_mismatches``, with its default seed); say what was done or why not."""
        self._add_mismatches(request, queryset, speech=False)

    @admin.action(description="Add mismatched clips (mismatched speech)", permissions=["change"])
    def add_mismatched_speech_clips(self, request, queryset):
        """As :meth:`add_mismatched_clips`, each phrase's own motion over another's speech
        (``manage.py add_mismatches --speech``)."""
        self._add_mismatches(request, queryset, speech=True)

    def _add_mismatches(self, request, queryset, *, speech: bool) -> None:
        for experiment in queryset:
            try:
                added = mismatches.add_mismatches(experiment, speech=speech)
            except mismatches.MismatchError as error:
                self.message_user(request, f"{experiment.title}: {error}", messages.ERROR)
            else:
                self.message_user(
                    request, f"{experiment.title}: {added.summary()}", messages.SUCCESS
                )


@admin.register(Condition)
class ConditionAdmin(VisibleByExperiment, admin.ModelAdmin):
    list_display = ["name", "role", "experiment"]
    list_filter = ["role", only_visible("experiment")]


def _clip_cell(stimulus):
    if stimulus is None:
        return "missing"
    kinds = ", ".join(
        k
        for k, f in (("MP4", stimulus.mp4), ("WebM", stimulus.webm), ("poster", stimulus.poster))
        if f
    )
    return f"{stimulus.frame_count} frames ({stimulus.duration_s:.2f} s): {kinds}"


# Clips are added and replaced on the experiment's upload page only: there they are checked and
# padded to their phrase's file sizes. Here they are shown, not edited.
STIMULUS_FIELDS = ["condition", "token", "mp4", "webm", "poster", "duration_s", "frame_count"]


class StimulusInline(admin.TabularInline):
    model = Stimulus
    extra = 0
    fields = STIMULUS_FIELDS
    readonly_fields = STIMULUS_FIELDS

    def has_add_permission(self, request, obj=None):
        return False


@admin.register(Phrase)
class PhraseAdmin(VisibleByExperiment, admin.ModelAdmin):
    list_display = ["key", "text", "experiment"]
    list_filter = [only_visible("experiment")]
    search_fields = ["key", "text"]
    inlines = [StimulusInline]


@admin.register(Stimulus)
class StimulusAdmin(VisibleByExperiment, admin.ModelAdmin):
    experiment_path = EXPERIMENT_PATHS[Stimulus]
    list_display = ["phrase", "condition", "token", "duration_s", "frame_count"]
    list_filter = [only_visible("condition__experiment"), "condition__name"]
    search_fields = ["token", "phrase__key"]
    fields = ["phrase", *STIMULUS_FIELDS]
    readonly_fields = fields

    def has_add_permission(self, request):
        return False


@admin.register(Participant)
class ParticipantAdmin(VisibleByExperiment, admin.ModelAdmin):
    list_display = [
        "code",
        "experiment",
        "pages_done",
        "completed_at",
        "prolific_pid",
        "consented_at",
        "simulated",
    ]
    list_filter = [
        only_visible("experiment"),
        "simulated",
        ("completed_at", admin.EmptyFieldListFilter),
    ]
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


class PairAnswerInline(admin.TabularInline):
    model = PairAnswer
    extra = 0
    fields = readonly_fields = [
        "left", "right", "answer", "left_play_count", "left_seconds_played", "right_play_count",
        "right_seconds_played",
    ]  # fmt: skip
    can_delete = False


class AttentionAnswerInline(admin.TabularInline):
    model = AttentionAnswer
    extra = 0
    readonly_fields = ["attention_check", "score", "play_count", "seconds_played"]
    can_delete = False


@admin.register(Response)
class ResponseAdmin(VisibleByExperiment, admin.ModelAdmin):
    experiment_path = EXPERIMENT_PATHS[Response]
    list_display = ["participant", "phrase", "position", "submitted_at", "time_on_page_s"]
    list_filter = [only_visible("participant__experiment")]
    inlines = [RatingInline, PairAnswerInline, AttentionAnswerInline]


@admin.register(Rating)
class RatingAdmin(VisibleByExperiment, admin.ModelAdmin):
    experiment_path = EXPERIMENT_PATHS[Rating]
    list_display = ["response", "stimulus", "condition", "score", "play_count", "seconds_played"]
    list_filter = [only_visible("stimulus__condition__experiment"), "stimulus__condition__name"]

    @admin.display(description="condition", ordering="stimulus__condition__name")
    def condition(self, obj):
        return obj.stimulus.condition.name


class ClipEventInline(admin.TabularInline):
    model = ClipEvent
    extra = 0
    readonly_fields = [
        "stimulus", "attention_check", "seq", "play", "kind", "at", "client_ms", "covered_s",
    ]  # fmt: skip
    can_delete = False


class SliderValueInline(admin.TabularInline):
    model = SliderValue
    extra = 0
    readonly_fields = ["stimulus", "attention_check", "seq", "value", "set_at"]
    can_delete = False


@admin.register(PageView)
class PageViewAdmin(VisibleByExperiment, admin.ModelAdmin):
    """The server's record of each page shown: the evidence its ratings were accepted on."""

    experiment_path = EXPERIMENT_PATHS[PageView]
    list_display = ["participant", "position", "first_shown_at"]
    list_filter = [only_visible("participant__experiment")]
    readonly_fields = ["participant", "position", "first_shown_at"]
    inlines = [ClipEventInline, SliderValueInline]
