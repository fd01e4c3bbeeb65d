"""Background tasks (Django's task framework through the django-tasks backport).

Arguments are JSON values (ids and numbers, never model instances), so any backend can carry
them: the database queue (``django_tasks_db``, whose worker is ``manage.py db_worker``) or a
Redis queue (TASKS_BACKEND). A worker process runs one task at a time; rendering uses about one
core, so run one worker process per core (``make demo`` starts two on two cores) for at most
one render per core.
"""

from django_tasks import task

from evaluation import clip_jobs


@task()
def render_clip_job(job_id: int, attempt: int) -> str:
    """Render the clip of ClipJob ``job_id`` and publish its phrase when all its clips are made
    (:func:`evaluation.clip_jobs.run_job`). A run of an older ``attempt`` does nothing."""
    return clip_jobs.run_job(job_id, attempt)
