"""``manage.py db_worker``: django-tasks' database worker, with this app's heartbeat.

The same command and options as ``django_tasks_db``'s (this app is listed before it in
INSTALLED_APPS, so its command of the same name is the one Django runs); the only addition is
:func:`evaluation.clips.heartbeat.start`, so the clips pages know the worker lives and a clip it
was rendering when it was killed is queued again (docs/clips.md, "Workers are watched").
"""

import os

from django_tasks_db.management.commands import db_worker

from django.utils.autoreload import DJANGO_AUTORELOAD_ENV

from evaluation.clips import heartbeat, tasks


class Command(db_worker.Command):
    help = db_worker.Command.help + ", recording a heartbeat the clips pages show"

    def handle(self, *args, **options):
        # With --reload the first process only watches the files and restarts a child that
        # runs the tasks: only that child is a worker.
        watcher_only = options.get("reload") and os.environ.get(DJANGO_AUTORELOAD_ENV) != "true"
        if not watcher_only:
            heartbeat.start(options["worker_id"], "db", on_beat=tasks.recover_lost_jobs)
        try:
            return super().handle(*args, **options)
        finally:
            heartbeat.stop()
