"""Clips made inside the app: what makes a condition's motion, one job per clip with its status
and progress, an experiment's own head mesh, and the task workers' heartbeats."""

from django.db import models
from django.db.models import Q
from django.utils import timezone

from evaluation.models.experiments import Condition, Experiment, Phrase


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
    """One clip of a phrase and condition, made by a background task (evaluation.clips.tasks).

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
    # The TaskWorker running the current attempt (its worker_id); "" before one takes it.
    worker_id = models.CharField(max_length=64, blank=True)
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


class TaskWorker(models.Model):
    """A task worker process (``manage.py db_worker`` or ``rqworker``), as its heartbeat thread
    records it (:mod:`evaluation.clips.heartbeat`): seen every few seconds while it lives,
    ``stopped_at`` set when it stops cleanly. A worker killed outright just stops being seen."""

    worker_id = models.CharField(max_length=64, unique=True)
    kind = models.CharField(max_length=8)  # "db" or "rq": the queue it serves
    host = models.CharField(max_length=255)
    pid = models.PositiveIntegerField()
    started_at = models.DateTimeField()
    seen_at = models.DateTimeField()
    stopped_at = models.DateTimeField(null=True, blank=True)

    class Meta:
        ordering = ["-seen_at"]

    def __str__(self):
        return f"{self.kind} worker {self.host}:{self.pid}"
