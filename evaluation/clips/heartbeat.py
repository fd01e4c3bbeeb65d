"""Task workers that are watched: each records a heartbeat, and the pages say when none lives.

A worker process (``manage.py db_worker``, or ``rqworker`` for the Redis queue; this app's
commands of those names wrap the libraries' own) starts :func:`start` before it takes tasks: a
daemon thread that writes the worker's :class:`~evaluation.models.TaskWorker` row every
:data:`BEAT_S` seconds, and on a clean stop marks it stopped. A process killed outright (SIGKILL,
out of memory) just stops writing, so a worker not seen for :func:`lost_after_s` seconds
(``TASK_WORKER_LOST_S``, default 60) is taken as lost.

Each beat also takes back the clip jobs a lost worker was rendering
(:func:`evaluation.clips.tasks.recover_lost_jobs`):
they are queued again (a new attempt, so a late run of the old one does nothing), and the next
free worker renders them. Jobs from before workers were recorded (no ``worker_id``) still show
as stalled after two minutes without progress, with a Retry button.
"""

import logging
import os
import socket
import threading
from datetime import timedelta

from django.conf import settings
from django.db import DatabaseError, close_old_connections, connection
from django.utils import timezone

from evaluation.models import TaskWorker

log = logging.getLogger(__name__)

BEAT_S = 5.0  # at most; a few beats fit in lost_after_s however short it is set
KEEP_DAYS = 7
_current: dict = {}  # {"worker_id": ..., "stop": threading.Event, "thread": ...} in a worker


def lost_after_s() -> float:
    """Seconds without a heartbeat after which a worker counts as lost."""
    return float(getattr(settings, "TASK_WORKER_LOST_S", 60))


def current_worker_id() -> str:
    """The id of the worker this process is ("" outside a worker process)."""
    return _current.get("worker_id", "")


def alive():
    """The workers seen within :func:`lost_after_s` that have not stopped."""
    since = timezone.now() - timedelta(seconds=lost_after_s())
    return TaskWorker.objects.filter(stopped_at__isnull=True, seen_at__gte=since)


def lost_ids() -> list[str]:
    """The ids of the workers that have stopped or not been seen for :func:`lost_after_s`."""
    since = timezone.now() - timedelta(seconds=lost_after_s())
    stopped_or_silent = TaskWorker.objects.exclude(stopped_at__isnull=True, seen_at__gte=since)
    return list(stopped_or_silent.values_list("worker_id", flat=True))


def beat(worker_id: str, kind: str, started_at, on_beat=None) -> None:
    """Record that ``worker_id`` lives, then call ``on_beat()`` (the commands pass
    :func:`evaluation.clips.tasks.recover_lost_jobs`)."""
    TaskWorker.objects.update_or_create(
        worker_id=worker_id,
        defaults={
            "kind": kind,
            "host": socket.gethostname()[:255],
            "pid": os.getpid(),
            "started_at": started_at,
            "seen_at": timezone.now(),
            "stopped_at": None,
        },
    )
    # Rows of workers gone for a week: no job can still be waiting on them.
    TaskWorker.objects.filter(seen_at__lt=timezone.now() - timedelta(days=KEEP_DAYS)).delete()
    if on_beat is not None:
        on_beat()


def _loop(worker_id: str, kind: str, stop: threading.Event, on_beat) -> None:
    started_at = timezone.now()
    while True:
        try:
            beat(worker_id, kind, started_at, on_beat)
        except DatabaseError as error:  # a locked SQLite file or a restarting server: next beat
            log.warning("worker %s: heartbeat not written (%s)", worker_id, error)
        except Exception:  # never let the thread die: a silent worker's clips are taken away
            log.exception("worker %s: heartbeat failed; trying again", worker_id)
        finally:
            connection.close()  # this thread's own connection: none left open between beats
        if stop.wait(min(BEAT_S, lost_after_s() / 4)):
            return


def start(worker_id: str, kind: str, on_beat=None) -> None:
    """Start this process's heartbeat thread as worker ``worker_id`` (one per process), calling
    ``on_beat()`` after each beat."""
    if _current:
        raise RuntimeError(f"this process is already worker {current_worker_id()}")
    stop = threading.Event()
    thread = threading.Thread(
        target=_loop,
        args=(worker_id, kind, stop, on_beat),
        name="task-worker-heartbeat",
        daemon=True,
    )
    _current.update(worker_id=worker_id, stop=stop, thread=thread)
    thread.start()


def stop() -> None:
    """Stop the heartbeat and mark the worker stopped (a clean exit)."""
    if not _current:
        return
    _current["stop"].set()
    _current["thread"].join(timeout=10)
    worker_id = _current.pop("worker_id")
    _current.clear()
    close_old_connections()
    try:
        TaskWorker.objects.filter(worker_id=worker_id).update(stopped_at=timezone.now())
    except DatabaseError as error:  # the database is gone too: the worker is then just silent
        log.warning("worker %s: not marked stopped (%s)", worker_id, error)


def status(waiting: int) -> dict:
    """What a page says about the workers, with ``waiting`` clip tasks queued or running:
    ``{"alive": n, "warning": text or ""}``."""
    n_alive = alive().count()
    warning = ""
    if waiting and not n_alive:
        warning = (
            f"No task worker has been seen for {lost_after_s():.0f} s while {waiting} clip "
            f"task{'s' if waiting != 1 else ''} wait: start one (python manage.py db_worker, "
            "one per core; make demo restarts its own). Clips a lost worker was rendering are "
            "queued again when a worker starts."
        )
    return {"alive": n_alive, "warning": warning}
