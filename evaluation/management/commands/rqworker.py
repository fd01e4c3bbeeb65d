"""``manage.py rqworker``: django-rq's worker for the Redis task queue, with this app's
heartbeat (see ``db_worker`` here, and :mod:`evaluation.clips.heartbeat`). The same command and
options as django-rq's; this app is listed before it in INSTALLED_APPS."""

import os
import socket

from django_rq.management.commands import rqworker

from evaluation.clips import heartbeat, tasks


class Command(rqworker.Command):
    help = "Run an RQ worker (django-rq's rqworker), recording a heartbeat the clips pages show"

    def handle(self, *args, **options):
        worker_id = options.get("name") or f"rq-{socket.gethostname()}-{os.getpid()}"
        heartbeat.start(worker_id[:64], "rq", on_beat=tasks.recover_lost_jobs)
        try:
            return super().handle(*args, **options)
        finally:
            heartbeat.stop()
