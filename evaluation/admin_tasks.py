"""The experiment's clip tasks in the admin: submit phrases as text or motion files, watch the
tasks run, retry a failed one, choose what makes each condition's motion, and give the
experiment a head mesh of its own.

Pages under ``/admin/evaluation/experiment/<id>/tasks/``; :class:`ClipTasksAdmin` adds them to
``ExperimentAdmin``. Clips are made by background tasks (``evaluation.tasks``) in worker
processes (``manage.py db_worker``, one per core); these pages only submit and show.
"""

import csv
import io
import tempfile
from pathlib import Path

from django import forms
from django.conf import settings
from django.contrib import admin, messages
from django.core.exceptions import PermissionDenied
from django.core.files.storage import default_storage
from django.db import transaction
from django.shortcuts import get_object_or_404, redirect
from django.template.response import TemplateResponse
from django.urls import path, reverse
from django.utils import timezone
from django.utils.decorators import method_decorator
from django.utils.html import format_html
from django.views.decorators.http import require_POST

from evaluation import clip_jobs, ordering, tasks
from evaluation.models import ClipJob, ConditionMotion, Experiment, ExperimentHead
from renderer.mesh import AXES, FORMATS, UNITS_M
from stimuli import pipeline
from synthesis import paths
from synthesis.motion.files import SUFFIXES as MOTION_SUFFIXES

MOTION_UPLOAD_SUFFIXES = tuple(s for s in MOTION_SUFFIXES if s != ".npy")  # .npy has no fps
RECORDING = "recording"


def render_settings() -> dict:
    """RenderSettings fields for the app's clips (``STIMULUS_RENDER``; the defaults when unset)."""
    return dict(getattr(settings, "STIMULUS_RENDER", {}))


class MultipleFileInput(forms.ClearableFileInput):
    allow_multiple_selected = True


class MultipleFileField(forms.FileField):
    def clean(self, data, initial=None):
        files = data if isinstance(data, list | tuple) else [data] if data else []
        return [super(MultipleFileField, self).clean(f, initial) for f in files]


class TextPhrasesForm(forms.Form):
    phrases = forms.CharField(
        widget=forms.Textarea(attrs={"rows": 4, "cols": 70}),
        required=False,
        help_text="One phrase per line; eSpeak NG speaks each and times its words.",
    )
    table = forms.FileField(
        label="or a CSV",
        required=False,
        help_text="Columns text, and optionally audio and timings: file names of a WAV and of "
        "its word timings (TextGrid, TSV/CSV or JSON) among the files below.",
    )
    files = MultipleFileField(
        label="audio and timings files", required=False, widget=MultipleFileInput()
    )

    def clean(self):
        data = super().clean()
        if not data.get("phrases", "").strip() and not data.get("table"):
            raise forms.ValidationError("Write phrases, one per line, or choose a CSV.")
        return data


class MotionForm(forms.Form):
    key = forms.SlugField(label="phrase key", max_length=100)
    text = forms.CharField(required=False, help_text="For a new phrase: its transcript.")
    condition = forms.ModelChoiceField(queryset=None)
    motion = forms.FileField(help_text="BVH, CSV or NPZ (synthesis.motion.files).")
    audio = forms.FileField(
        label="audio (WAV)", required=False, help_text="Required for a new phrase."
    )

    def __init__(self, *args, experiment: Experiment, **kwargs):
        super().__init__(*args, **kwargs)
        self.fields["condition"].queryset = experiment.conditions.all()

    def clean_motion(self):
        motion = self.cleaned_data["motion"]
        if Path(motion.name).suffix.lower() not in MOTION_UPLOAD_SUFFIXES:
            raise forms.ValidationError(
                f"{motion.name}: a motion file is {', '.join(MOTION_UPLOAD_SUFFIXES)}"
            )
        return motion


class ConditionModelsForm(forms.Form):
    """One choice per condition: the recording, or a model and its checkpoint."""

    def __init__(self, *args, experiment: Experiment, **kwargs):
        super().__init__(*args, **kwargs)
        sources = clip_jobs.motion_sources(experiment)
        choices = [(RECORDING, "the recording (uploaded motion files)")] + [
            (f"{name}:{checkpoint}", f"{name} ({checkpoint})")
            for name, checkpoint in pipeline.model_choices(paths.models_dir())
        ]
        self.conditions = list(experiment.conditions.all())
        for condition in self.conditions:
            source = sources.get(condition.pk)
            initial = RECORDING
            if source and source.model_name:
                initial = f"{source.model_name}:{source.checkpoint or source.model_name + '.pt'}"
            self.fields[f"condition_{condition.pk}"] = forms.ChoiceField(
                label=condition.name, choices=choices, initial=initial
            )

    def save(self) -> None:
        for condition in self.conditions:
            value = self.cleaned_data[f"condition_{condition.pk}"]
            model, _, checkpoint = value.partition(":") if value != RECORDING else ("", "", "")
            ConditionMotion.objects.update_or_create(
                condition=condition, defaults={"model_name": model, "checkpoint": checkpoint}
            )


class HeadMeshForm(forms.Form):
    """A head mesh file and how to place it; checked with :func:`renderer.mesh.load_head`."""

    mesh = forms.FileField(
        label="head mesh",
        help_text="One file: GLB (or a glTF with its data embedded), OBJ or PLY, at most "
        "300 000 faces. An OBJ's .mtl and textures cannot come with it: to keep its materials, "
        "export the mesh as GLB (Blender: File > Export > glTF 2.0, .glb).",
    )
    pivot = forms.CharField(
        required=False,
        help_text="x y z: the point the head turns about (the top of the neck), in the file's "
        "coordinates and units. Empty: a quarter of the mesh's height above its lowest point.",
    )
    up = forms.ChoiceField(
        required=False, choices=[("", "default: the longest axis")] + [(a, a) for a in AXES]
    )
    facing = forms.ChoiceField(
        required=False,
        choices=[("", "default: +z, or -y for a z-up mesh")] + [(a, a) for a in AXES],
    )
    units = forms.ChoiceField(choices=[(u, u) for u in UNITS_M], initial="m")

    def clean_mesh(self):
        mesh = self.cleaned_data["mesh"]
        if Path(mesh.name).suffix.lower() not in FORMATS:
            raise forms.ValidationError(
                f"{mesh.name}: a head mesh is {', '.join(FORMATS)}, one file"
            )
        return mesh

    def clean_pivot(self):
        text = self.cleaned_data["pivot"].replace(",", " ").split()
        if not text:
            return None
        try:
            pivot = [float(v) for v in text]
        except ValueError:
            pivot = []
        if len(pivot) != 3:
            raise forms.ValidationError("the pivot is three numbers, x y z")
        return pivot

    def options(self) -> dict:
        """load_head's keyword arguments, as JSON values (empty choices left out)."""
        data = self.cleaned_data
        options = {"units": data["units"]}
        if data["pivot"] is not None:
            options["pivot"] = data["pivot"]
        options.update({k: data[k] for k in ("up", "facing") if data[k]})
        return options

    def clean(self):
        data = super().clean()
        if self.errors:
            return data
        mesh = data["mesh"]
        with tempfile.TemporaryDirectory(prefix="head-") as folder:
            local = Path(folder, "upload" + Path(mesh.name).suffix.lower())
            with open(local, "wb") as out:
                for chunk in mesh.chunks():
                    out.write(chunk)
            mesh.seek(0)
            try:
                head = pipeline.load_head(local, self.options())
            except pipeline.ClipError as error:
                raise forms.ValidationError(str(error).replace(str(local), mesh.name)) from None
            self.report = head.report.replace(str(local), mesh.name)
        return data


def _phrases_from_table(table, files, folder: Path) -> list:
    """The phrases of an uploaded CSV (JobError listing every bad row); its audio and timings
    files are copied into ``folder``."""
    by_name = {Path(f.name).name: f for f in files}
    try:
        rows = list(csv.DictReader(io.StringIO(table.read().decode("utf-8-sig"))))
    except (UnicodeDecodeError, csv.Error) as error:
        raise clip_jobs.JobError(f"{table.name}: not a UTF-8 CSV ({error})") from None
    if not rows or "text" not in rows[0]:
        raise clip_jobs.JobError(f"{table.name}: needs a header row with a text column")
    phrases, problems = [], []
    for line, row in enumerate(rows, start=2):
        text, audio, timings = ((row.get(k) or "").strip() for k in ("text", "audio", "timings"))
        if not text:
            problems.append(f"{table.name} line {line}: no text")
        elif not audio and not timings:
            phrases.append(text)
        elif not (audio and timings):
            problems.append(f"{table.name} line {line}: give both audio and timings, or neither")
        elif missing := [n for n in (audio, timings) if n not in by_name]:
            problems.append(f"{table.name} line {line}: {', '.join(missing)} not uploaded")
        else:
            local = []
            for name in (audio, timings):
                target = folder / f"{line}-{name}"
                target.write_bytes(by_name[name].read())
                by_name[name].seek(0)
                local.append(target)
            phrases.append((text, *local))
    if problems:
        raise clip_jobs.JobError("; ".join(problems))
    return phrases


def _enqueue_all(jobs) -> None:
    with transaction.atomic():
        for job in jobs:
            tasks.enqueue(job)


class ClipTasksAdmin:
    """Mixin for ExperimentAdmin: the tasks pages and a link to them on the experiment's page."""

    def get_urls(self):
        def view(function):
            return self.admin_site.admin_view(function)

        return [
            path("<int:pk>/tasks/", view(self.tasks_view), name="evaluation_experiment_tasks"),
            path("<int:pk>/tasks/text/", view(self.submit_text), name="evaluation_tasks_text"),
            path(
                "<int:pk>/tasks/motion/", view(self.submit_motion), name="evaluation_tasks_motion"
            ),
            path(
                "<int:pk>/tasks/models/", view(self.choose_models), name="evaluation_tasks_models"
            ),
            path("<int:pk>/tasks/head/", view(self.upload_head), name="evaluation_tasks_head"),
            path(
                "<int:pk>/tasks/head/remove/",
                view(self.remove_head),
                name="evaluation_tasks_head_remove",
            ),
            path(
                "<int:pk>/tasks/<int:job>/retry/",
                view(self.retry_job),
                name="evaluation_tasks_retry",
            ),
            *super().get_urls(),
        ]

    def get_readonly_fields(self, request, obj=None):
        return [*super().get_readonly_fields(request, obj), "clip_tasks"]

    @admin.display(description="clips made here")
    def clip_tasks(self, obj):
        if obj.pk is None:
            return "-"
        jobs = obj.clip_jobs.count()
        return format_html(
            '<a href="{}">Make clips from text or motion files; tasks ({})</a>',
            reverse("admin:evaluation_experiment_tasks", args=[obj.pk]),
            jobs,
        )

    def _experiment(self, request, pk: int) -> Experiment:
        experiment = get_object_or_404(Experiment, pk=pk)
        if not self.has_change_permission(request, experiment):
            raise PermissionDenied
        return experiment

    def tasks_view(self, request, pk: int, forms_given: dict | None = None):
        experiment = self._experiment(request, pk)
        # The newest phrases first: what was just submitted is at the top.
        jobs = experiment.clip_jobs.select_related("phrase", "condition")
        jobs = list(jobs.order_by("-phrase__pk", "condition__pk"))
        given = forms_given or {}
        context = {
            **self.admin_site.each_context(request),
            "title": f"Clips of {experiment.title}",
            "experiment": experiment,
            "opts": self.model._meta,
            "jobs": jobs,
            "working": any(j.status in ("queued", "running", "rendered") for j in jobs),
            "counts": " · ".join(
                f"{s.label}: {n}" for s in ClipJob.Status if (n := sum(j.status == s for j in jobs))
            ),
            "text_form": given.get("text") or TextPhrasesForm(),
            "motion_form": given.get("motion") or MotionForm(experiment=experiment),
            "models_form": given.get("models") or ConditionModelsForm(experiment=experiment),
            "head_form": given.get("head") or HeadMeshForm(),
            "head": ExperimentHead.objects.filter(experiment=experiment).first(),
        }
        return TemplateResponse(request, "admin/evaluation/tasks/list.html", context)

    def _back(self, pk: int):
        return redirect("admin:evaluation_experiment_tasks", pk=pk)

    @method_decorator(require_POST)
    def submit_text(self, request, pk: int):
        experiment = self._experiment(request, pk)
        form = TextPhrasesForm(request.POST, request.FILES)
        if not form.is_valid():
            return self.tasks_view(request, pk, {"text": form})
        phrases = form.cleaned_data["phrases"].splitlines()
        table, files = form.cleaned_data["table"], form.cleaned_data["files"]
        try:
            with tempfile.TemporaryDirectory(prefix="phrases-") as folder:
                if table:
                    phrases += _phrases_from_table(table, files, Path(folder))
                jobs = clip_jobs.add_text_phrases(experiment, phrases, render=render_settings())
        except clip_jobs.JobError as error:
            form.add_error(None, str(error))
            return self.tasks_view(request, pk, {"text": form})
        _enqueue_all(jobs)
        messages.success(request, f"{len(jobs)} clip tasks queued.")
        return self._back(pk)

    @method_decorator(require_POST)
    def submit_motion(self, request, pk: int):
        experiment = self._experiment(request, pk)
        form = MotionForm(request.POST, request.FILES, experiment=experiment)
        if not form.is_valid():
            return self.tasks_view(request, pk, {"motion": form})
        data = form.cleaned_data
        try:
            job = clip_jobs.add_motion_clip(
                experiment, data["condition"], data["key"], data["motion"],
                audio_file=data["audio"], text=data["text"], render=render_settings(),
            )  # fmt: skip
        except clip_jobs.JobError as error:
            form.add_error(None, str(error))
            return self.tasks_view(request, pk, {"motion": form})
        _enqueue_all([job])
        messages.success(request, f"Clip task queued: {job.phrase.key} / {job.condition.name}.")
        return self._back(pk)

    @method_decorator(require_POST)
    def choose_models(self, request, pk: int):
        experiment = self._experiment(request, pk)
        form = ConditionModelsForm(request.POST, experiment=experiment)
        if not form.is_valid():
            return self.tasks_view(request, pk, {"models": form})
        form.save()
        messages.success(request, "What makes each condition's motion is saved.")
        return self._back(pk)

    @method_decorator(require_POST)
    def retry_job(self, request, pk: int, job: int):
        experiment = self._experiment(request, pk)
        clip_job = get_object_or_404(ClipJob, pk=job, experiment=experiment)
        try:
            tasks.retry(clip_job)
        except clip_jobs.JobError as error:
            messages.error(request, str(error))
        else:
            messages.success(
                request, f"Retrying {clip_job.phrase.key} / {clip_job.condition.name}."
            )
        return self._back(pk)

    def _head_busy(self, request, experiment: Experiment) -> bool:
        """True (with a message) while clips are being made: every clip of a phrase shows one
        head, so the head changes only between runs."""
        busy = experiment.clip_jobs.filter(
            status__in=[ClipJob.Status.QUEUED, ClipJob.Status.RUNNING, ClipJob.Status.RENDERED]
        ).exists()
        if busy:
            messages.error(
                request,
                "Clips of this experiment are being made; change the head when their tasks are "
                "done, so that every clip of a phrase shows the same head.",
            )
        return busy

    @method_decorator(require_POST)
    def upload_head(self, request, pk: int):
        experiment = self._experiment(request, pk)
        if self._head_busy(request, experiment):
            return self._back(pk)
        form = HeadMeshForm(request.POST, request.FILES)
        if not form.is_valid():
            return self.tasks_view(request, pk, {"head": form})
        mesh, options = form.cleaned_data["mesh"], form.options()
        name = Path(mesh.name).name[:200]
        stored = default_storage.save(
            f"jobs/heads/{ordering.new_token()}{Path(name).suffix.lower()}", mesh
        )
        try:
            with transaction.atomic():
                old = ExperimentHead.objects.filter(experiment=experiment).first()
                old_file = old.mesh.name if old else None
                ExperimentHead.objects.update_or_create(
                    experiment=experiment,
                    defaults={
                        "mesh": stored,
                        "original_name": name,
                        "pivot": options.get("pivot"),
                        "up": options.get("up", ""),
                        "facing": options.get("facing", ""),
                        "units": options["units"],
                        "report": form.report,
                        "uploaded_at": timezone.now(),
                    },
                )
                if old_file:
                    transaction.on_commit(lambda: default_storage.delete(old_file))
        except BaseException:
            default_storage.delete(stored)
            raise
        messages.success(request, f"{name}: every clip made from now on shows this head.")
        return self._back(pk)

    @method_decorator(require_POST)
    def remove_head(self, request, pk: int):
        experiment = self._experiment(request, pk)
        if self._head_busy(request, experiment):
            return self._back(pk)
        head = ExperimentHead.objects.filter(experiment=experiment).first()
        if head is not None:
            name = head.mesh.name
            head.delete()
            default_storage.delete(name)
            messages.success(request, "Clips made from now on show the built-in head.")
        return self._back(pk)
