"""Background tasks (Django's task framework through the django-tasks backport).

Arguments are JSON values (ids and numbers, never model instances), so any backend can carry
them: the database queue (``django_tasks_db``, whose worker is ``manage.py db_worker``) or a
Redis queue (TASKS_BACKEND). A worker process runs one task at a time; rendering uses about one
core, so run one worker process per core (``make demo`` starts two on two cores) for at most
one render per core.
"""

import logging

from django_tasks import task

from django.db import transaction

from evaluation.clips import heartbeat, intake, worker
from evaluation.models import ClipJob, live

log = logging.getLogger(__name__)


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
        job.worker_id = ""
        job.save()
        job_id, attempt = job.pk, job.attempt

        def send():
            result = render_clip_job.enqueue(job_id, attempt)
            ClipJob.objects.filter(pk=job_id, attempt=attempt).update(task_result_id=result.id)

        transaction.on_commit(send)
    return job


def retry(job: ClipJob) -> ClipJob:
    """Run a failed job, or one whose worker was lost, again; JobError for any other, and for
    one whose phrase's clips are fixed (:mod:`evaluation.models.live`): its run would be
    refused again."""
    if refused := live.refusal(job.experiment, [job.phrase.key]):
        raise intake.JobError(
            f"{job.phrase.key} / {job.condition.name} cannot be retried: {refused}"
        )
    if not job.can_retry():
        raise intake.JobError(f"{job}: only a failed or stalled job can be retried")
    return enqueue(job, publish_only=job.is_unpublished())


def recover_lost_jobs() -> list[ClipJob]:
    """Queue again every clip job left running by a worker that is lost or has stopped
    (:func:`evaluation.clips.heartbeat.lost_ids`); returns them. Every worker runs this with its
    heartbeat, all at once: each job is re-queued once (its row locked, its status and worker
    checked again under the lock; on SQLite the write lock serialises them)."""
    lost = heartbeat.lost_ids()
    if not lost:
        return []
    running = ClipJob.objects.filter(status=ClipJob.Status.RUNNING, worker_id__in=lost)
    again = []
    for pk in running.values_list("pk", flat=True):
        with transaction.atomic():
            job = ClipJob.objects.select_for_update().filter(pk=pk).first()
            if job is None or job.status != ClipJob.Status.RUNNING or job.worker_id not in lost:
                continue
            log.warning("clip job %s: its worker %s was lost; queued again", job.pk, job.worker_id)
            again.append(enqueue(job))
    return again
