"""The experiment's clip tasks in the admin: submit phrases as text or motion files, watch the
tasks run, retry a failed one, choose what makes each condition's motion, and give the
experiment a head mesh of its own.

Pages under ``/admin/evaluation/experiment/<id>/tasks/``; :class:`ClipTasksAdmin` adds them to
``ExperimentAdmin``. Clips are made by background tasks (``evaluation.clips.tasks``) in worker
processes (``manage.py db_worker``, one per core); these pages only submit and show.
"""

import tempfile
from pathlib import Path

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

from evaluation.admin.forms import (
    ConditionModelsForm,
    HeadMeshForm,
    MotionForm,
    TextPhrasesForm,
)
from evaluation.clips import heartbeat, intake, readiness, tasks
from evaluation.models import ClipJob, Experiment, ExperimentHead, live, ordering
from evaluation.models.ownership import experiment_for


def render_settings() -> dict:
    """RenderSettings fields for the app's clips (``STIMULUS_RENDER``; the defaults when unset)."""
    return dict(getattr(settings, "STIMULUS_RENDER", {}))


WAITING = [ClipJob.Status.QUEUED, ClipJob.Status.RUNNING]


def workers_status(experiment: Experiment) -> dict:
    """How many task workers live, and a warning when none does while the experiment's clip
    tasks wait (:func:`evaluation.clips.heartbeat.status`)."""
    return heartbeat.status(experiment.clip_jobs.filter(status__in=WAITING).count())


def _no_clip_for(names: list[str]) -> str:
    """What typed text leaves out: the conditions whose motion is the recording."""
    return (
        f"No clip is made from typed text for {', '.join(names)}: its motion is the recording, "
        "which needs a motion file (typed text has no recording). Upload each phrase's motion "
        'under "Clips from motion files".'
    )


def next_steps(jobs: list[ClipJob], fixed: set[int]) -> None:
    """Set on each of ``jobs`` (one experiment's) ``retry_offered`` (only where a retry can
    work) and ``next_step``: what happened, in a sentence, and what the researcher can do.
    ``fixed`` are the phrases whose clips can no longer change (:mod:`evaluation.models.live`)."""
    failed = {j.phrase_id for j in jobs if j.status == ClipJob.Status.FAILED}
    for job in jobs:
        job.retry_offered = job.can_retry() and job.phrase_id not in fixed
        job.next_step = _next_step(job, fixed, failed)


def _next_step(job: ClipJob, fixed: set[int], failed: set[int]) -> str:
    done, waiting = ClipJob.Status.DONE, (ClipJob.Status.QUEUED, ClipJob.Status.RUNNING)
    if job.status == done:
        return "Published: participants who enrol from now on can be shown this phrase."
    if job.phrase_id in fixed:
        what = "Refused" if job.status == ClipJob.Status.FAILED else "It will not be published"
        return (
            f"{what}, and a retry would be refused again: participants have this phrase in "
            "their pages and someone has answered, so its clips cannot change. To show new "
            f"clips, {live.INSTEAD}."
        )
    if job.is_stalled() or job.is_unpublished():
        return "Its worker was lost: Retry runs it again."
    if job.status == ClipJob.Status.FAILED:
        return "Failed: fix what the error names if it is about your files or settings, then Retry."
    if job.status == ClipJob.Status.RENDERED and job.phrase_id in failed:
        return "Waits for another clip of this phrase that failed: retry that one."
    if job.status in waiting or job.status == ClipJob.Status.RENDERED:
        return (
            "Nobody sees this phrase until all of its clips are published; participants "
            "enrolled before keep their pages."
        )
    return ""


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
        workers = workers_status(obj)
        link = format_html(
            '<a href="{}">Make clips from text or motion files; tasks ({})</a>',
            reverse("admin:evaluation_experiment_tasks", args=[obj.pk]),
            jobs,
        )
        if workers["warning"]:
            return format_html(
                '{}<p class="errornote" id="workers-warning" role="alert">{}</p>',
                link,
                workers["warning"],
            )
        return format_html("{} · task workers alive: {}", link, workers["alive"])

    def _experiment(self, request, pk: int) -> Experiment:
        experiment = experiment_for(request, pk=pk)  # 404 for another researcher's
        if not self.has_change_permission(request, experiment):
            raise PermissionDenied
        return experiment

    def tasks_view(self, request, pk: int, forms_given: dict | None = None):
        experiment = self._experiment(request, pk)
        # The newest phrases first: what was just submitted is at the top.
        jobs = experiment.clip_jobs.select_related("phrase", "condition")
        jobs = list(jobs.order_by("-phrase__pk", "condition__pk"))
        next_steps(jobs, live.fixed_phrase_ids(experiment))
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
            "workers": workers_status(experiment),
            "lost_workers": set(heartbeat.lost_ids()),
            "ready_notes": readiness.check_notes(experiment),
        }
        return TemplateResponse(request, "admin/evaluation/tasks/list.html", context)

    def _back(self, pk: int):
        return redirect("admin:evaluation_experiment_tasks", pk=pk)

    @method_decorator(require_POST)
    def submit_text(self, request, pk: int):
        """Phrases as text, and what makes each condition's motion, in one form: the choice is
        saved with the phrases' tasks, or (when anything is wrong) neither is and the page
        shows both as they were sent."""
        experiment = self._experiment(request, pk)
        form = TextPhrasesForm(request.POST, request.FILES)
        models = ConditionModelsForm.sent_with(request.POST, experiment)
        given = {"text": form, "models": models}
        if not (form.is_valid() and models.is_valid()):
            return self.tasks_view(request, pk, given)
        recordings = models.recording_names()
        if recordings and len(recordings) < len(models.conditions):
            if not form.cleaned_data["without_recordings"]:
                form.add_error(None, _no_clip_for(recordings) + (
                    ' Tick "make the other conditions\' clips anyway" to go on, or choose a '
                    "model for them."
                ))  # fmt: skip
                return self.tasks_view(request, pk, given)
        phrases = form.cleaned_data["phrases"].splitlines()
        table, files = form.cleaned_data["table"], form.cleaned_data["files"]
        try:
            with tempfile.TemporaryDirectory(prefix="phrases-") as folder, transaction.atomic():
                models.save()
                if table:
                    phrases += intake.phrases_from_table(table, files, Path(folder))
                jobs = intake.add_text_phrases(experiment, phrases, render=render_settings())
        except intake.JobError as error:
            form.add_error(None, str(error))
            return self.tasks_view(request, pk, given)
        _enqueue_all(jobs)
        messages.success(request, f"{len(jobs)} clip tasks queued.")
        if recordings and jobs:
            messages.warning(request, _no_clip_for(recordings))
        return self._back(pk)

    @method_decorator(require_POST)
    def submit_motion(self, request, pk: int):
        experiment = self._experiment(request, pk)
        form = MotionForm(request.POST, request.FILES, experiment=experiment)
        if not form.is_valid():
            return self.tasks_view(request, pk, {"motion": form})
        data = form.cleaned_data
        try:
            job = intake.add_motion_clip(
                experiment, data["condition"], data["key"], data["motion"],
                audio_file=data["audio"], text=data["text"], render=render_settings(),
            )  # fmt: skip
        except intake.JobError as error:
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
        except intake.JobError as error:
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
