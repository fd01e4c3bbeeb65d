"""Background tasks (Django's task framework through the django-tasks backport).

Arguments are JSON values (ids and numbers, never model instances), so any backend can carry
them: the database queue (``django_tasks_db``, whose worker is ``manage.py db_worker``) or a
Redis queue (TASKS_BACKEND). A worker process runs one task at a time; rendering uses about one
core, so run one worker process per core (``make demo`` starts two on two cores) for at most
one render per core.
"""

from django_tasks import task

from django.db import transaction

from evaluation.clips import intake, worker
from evaluation.models import ClipJob


@task()
def render_clip_job(job_id: int, attempt: int) -> str:
    """Render the clip of ClipJob ``job_id`` and publish its phrase when all its clips are made
    (:func:`evaluation.clips.worker.run_job`). A run of an older ``attempt`` does nothing."""
    import torch

    # One task per core: the model's forward pass takes one thread, as the render does.
    torch.set_num_threads(1)
    return worker.run_job(job_id, attempt)


def enqueue(job: ClipJob, *, publish_only: bool = False) -> ClipJob:
    """Ask for a (new) run of ``job``; the task is queued when the current transaction commits.
    With ``publish_only`` a rendered job keeps its files and the run only publishes its phrase."""
    with transaction.atomic():
        job = ClipJob.objects.select_for_update().get(pk=job.pk)
        job.attempt += 1
        if publish_only and job.status == ClipJob.Status.RENDERED:
            job.save(update_fields=["attempt"])
            job_id, attempt = job.pk, job.attempt
            transaction.on_commit(lambda: render_clip_job.enqueue(job_id, attempt))
            return job
        job.status = ClipJob.Status.QUEUED
        job.frames_done = 0
        job.error = ""
        job.started_at = job.finished_at = job.heartbeat_at = None
        job.task_result_id = ""
        job.save()
        job_id, attempt = job.pk, job.attempt

        def send():
            result = render_clip_job.enqueue(job_id, attempt)
            ClipJob.objects.filter(pk=job_id, attempt=attempt).update(task_result_id=result.id)

        transaction.on_commit(send)
    return job


def retry(job: ClipJob) -> ClipJob:
    """Run a failed job, or one whose worker was lost, again; JobError for any other."""
    if not job.can_retry():
        raise intake.JobError(f"{job}: only a failed or stalled job can be retried")
    return enqueue(job, publish_only=job.is_unpublished())
