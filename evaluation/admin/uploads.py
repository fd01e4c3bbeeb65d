"""The admin's upload page of an experiment: one clip, or a ZIP of clips (``evaluation.clips.uploads``).

Reached from the experiment's change page ("Upload clips"); staff with the right to change
experiments only. A refused upload shows every problem, with the file it is in, and stores nothing.
"""

from django import forms
from django.contrib import messages
from django.core.exceptions import PermissionDenied
from django.http import Http404, HttpResponse
from django.shortcuts import redirect
from django.template.response import TemplateResponse
from django.urls import path, reverse
from django.views.decorators.http import require_http_methods, require_safe

from evaluation.clips import readiness, uploads
from evaluation.models import Experiment
from evaluation.models.ownership import experiment_for


class ClipUploadForm(forms.Form):
    """One clip of one condition for one phrase, stored or new."""

    phrase = forms.ChoiceField(required=False, label="Phrase")
    new_phrase = forms.SlugField(
        required=False, max_length=100, label="or a new phrase (its key)",
        help_text="Letters, digits, '-' and '_'.",
    )  # fmt: skip
    text = forms.CharField(
        required=False, label="The new phrase's text", widget=forms.Textarea(attrs={"rows": 2})
    )
    condition = forms.ChoiceField(label="Condition")
    mp4 = forms.FileField(label="MP4 clip (H.264)")
    webm = forms.FileField(required=False, label="WebM clip (VP9, optional)")
    poster = forms.FileField(required=False, label="Poster (PNG, optional)")

    def __init__(self, experiment: Experiment, *args, **kwargs):
        super().__init__(*args, prefix="clip", **kwargs)
        self.experiment = experiment
        keys = list(experiment.phrases.values_list("key", flat=True))
        self.fields["phrase"].choices = [("", "(a new phrase)")] + [(k, k) for k in keys]
        names = list(experiment.conditions.values_list("name", flat=True))
        self.fields["condition"].choices = [(n, n) for n in names]

    def clean(self):
        data = super().clean()
        phrase, new = data.get("phrase"), data.get("new_phrase")
        if bool(phrase) == bool(new):
            raise forms.ValidationError("Choose a phrase, or give a new phrase's key (not both).")
        if new and self.experiment.phrases.filter(key=new).exists():
            self.add_error("new_phrase", f"The experiment has a phrase {new!r}: choose it above.")
        if new and not data.get("text", "").strip():
            self.add_error("text", "A new phrase needs its text.")
        return data

    def upload(self) -> uploads.Stored:
        data = self.cleaned_data
        files = {kind: data[kind] for kind in ("mp4", "webm", "poster") if data.get(kind)}
        key = data["phrase"] or data["new_phrase"]
        return uploads.upload_clip(
            self.experiment, key, data["condition"], files, text=data["text"].strip()
        )


class ZipUploadForm(forms.Form):
    archive = forms.FileField(
        label="ZIP of clips",
        help_text="With a manifest.json (as manage.py import_experiment reads) or a CSV with the "
        "columns phrase,condition,file (and optionally text, webm, poster).",
    )

    def __init__(self, experiment: Experiment, *args, **kwargs):
        super().__init__(*args, prefix="zip", **kwargs)
        self.experiment = experiment

    def upload(self) -> uploads.Stored:
        return uploads.upload_zip(self.experiment, self.cleaned_data["archive"])


FORMS = {"clip": ClipUploadForm, "zip": ZipUploadForm}


class ClipUploadAdmin:
    """Mixin for ExperimentAdmin: the experiment's upload page. Every page of an experiment is
    added this way, a mixin whose ``get_urls`` adds its paths (as ``ClipTasksAdmin``)."""

    def get_urls(self):
        upload = self.admin_site.admin_view(require_http_methods(["GET", "POST"])(self.upload_view))
        example = self.admin_site.admin_view(require_safe(self.example_view))
        return [
            path("<int:pk>/upload/", upload, name="evaluation_experiment_upload"),
            path(
                "<int:pk>/upload/example/<str:name>",
                example,
                name="evaluation_experiment_upload_example",
            ),
            *super().get_urls(),
        ]

    def example_view(self, request, pk: int, name: str):
        """An example ``clips.csv`` or ``manifest.json`` for this experiment, as a download."""
        experiment = experiment_for(request, pk=pk)
        text = uploads.examples(experiment).get(name)
        if text is None:
            raise Http404("No such example.")
        kind = "text/csv" if name.endswith(".csv") else "application/json"
        response = HttpResponse(text, content_type=f"{kind}; charset=utf-8")
        response["Content-Disposition"] = f'attachment; filename="{name}"'
        return response

    def upload_view(self, request, pk: int):
        """GET: the two forms; POST (``upload=clip`` or ``zip``): store, or list every problem."""
        experiment = experiment_for(request, pk=pk)  # 404 for another researcher's
        if not self.has_change_permission(request, experiment):
            raise PermissionDenied
        chosen = request.POST.get("upload") if request.method == "POST" else None
        bound = {}
        for name, form_class in FORMS.items():
            data = (request.POST, request.FILES) if chosen == name else ()
            bound[name] = form_class(experiment, *data)
        problems = []
        if request.method == "POST":
            form = bound.get(chosen)
            if getattr(request, "upload_over_limit", False):
                limit = uploads.format_size(uploads.max_bytes())
                problems = [f"The upload is over the limit of {limit}; it was not read to its end."]
            elif form is None:
                problems = ["The form sent names no upload (clip or zip)."]
            elif form.is_valid():
                try:
                    stored = form.upload()
                except uploads.UploadRejected as error:
                    problems = error.problems
                else:
                    messages.success(request, _stored_message(stored))
                    return redirect("admin:evaluation_experiment_change", experiment.pk)
        examples = uploads.examples(experiment)
        context = {
            **self.admin_site.each_context(request),
            "opts": Experiment._meta,
            "original": experiment,
            "title": f"Upload clips: {experiment.title}",
            "clip_form": bound["clip"],
            "zip_form": bound["zip"],
            "problems": problems,
            "chosen": chosen,
            "limit": uploads.format_size(uploads.max_bytes()),
            "ready_problems": readiness.check(experiment),
            "has_responses": experiment.has_responses(),
            "change_url": reverse("admin:evaluation_experiment_change", args=[experiment.pk]),
            "example_csv": examples["clips.csv"],
            "example_manifest": examples["manifest.json"],
        }
        failed = request.method == "POST"
        return TemplateResponse(
            request,
            "admin/evaluation/experiment/upload.html",
            context,
            status=400 if failed else 200,
        )


def _stored_message(stored: uploads.Stored) -> str:
    phrases = ", ".join(stored.phrases)
    return f"Stored {stored.clips} clip(s) for {len(stored.phrases)} phrase(s): {phrases}."
