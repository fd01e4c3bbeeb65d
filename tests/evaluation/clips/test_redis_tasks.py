"""The Redis task queue (TASKS_BACKEND=django_tasks_rq.RQBackend): the app's render task
(``evaluation.clips.tasks.render_clip_job``), enqueued here, goes through the machine's Redis
(127.0.0.1:6379) to a real worker process (``manage.py rqworker``) on the test database, which
renders and publishes the clips; the test decodes them.

The worker is a separate process, so the test commits (``transactional_db``), as
tests/evaluation/clips/tasks/test_worker.py does with ``db_worker``.

It uses a database number and a queue name of its own and deletes the keys it made, so it cannot
collide with anything else on that Redis (rq's own "rq:clean_groups" marker expires by
itself). Skipped when no Redis answers there.
"""

import os
import secrets
import signal
import subprocess
import sys
from pathlib import Path
from unittest import mock

import pytest
import redis
from django_tasks import TaskResultStatus, task_backends

from django.conf import settings
from django.test import override_settings

from evaluation.clips import intake, tasks
from evaluation.models import ClipJob, Stimulus
from renderer.video import probe_video
from tests.evaluation.clips.tasks.helpers import (
    SMALL,
    database_url,
    experiment_with_models,
    wait_for,
)

REDIS_URL = "redis://127.0.0.1:6379/13"
ROOT = Path(__file__).resolve().parents[3]

pytestmark = [pytest.mark.slow, pytest.mark.django_db(transaction=True)]


@pytest.fixture
def connection():
    client = redis.Redis.from_url(REDIS_URL)
    try:
        client.ping()
    except redis.ConnectionError:
        pytest.skip("no Redis at 127.0.0.1:6379")
    return client


@pytest.fixture
def queue(connection):
    """A queue name of its own; afterwards every key that names it (or a job of it) is deleted."""
    name = f"test-render-{secrets.token_hex(4)}"
    jobs: list[str] = []
    yield name, jobs
    keys = set(connection.scan_iter(match=f"*{name}*"))
    for job in jobs:
        keys |= set(connection.scan_iter(match=f"*{job}*"))
    for worker in connection.scan_iter(match="rq:worker:*"):
        if name in (connection.hget(worker, "queues") or b"").decode():
            keys.add(worker)
    if keys:
        connection.delete(*keys)
    connection.srem("rq:queues", f"rq:queue:{name}")


def start_worker(queue_name: str, tmp_path: Path) -> subprocess.Popen:
    env = {
        **os.environ,
        "DJANGO_SETTINGS_MODULE": "config.settings",
        "TASKS_BACKEND": "django_tasks_rq.RQBackend",
        "REDIS_URL": REDIS_URL,
        "HEADMOTION_TASK_QUEUES": queue_name,
        "HEADMOTION_VAR_DIR": str(tmp_path / "worker-var"),
        "DATABASE_URL": database_url(),
        "HEADMOTION_MEDIA_ROOT": str(settings.MEDIA_ROOT),
        "PYOPENGL_PLATFORM": "egl",
    }
    command = [sys.executable, "manage.py", "rqworker", "--job-class", "django_tasks_rq.Job"]
    log = open(tmp_path / "worker.log", "wb")
    return subprocess.Popen(
        [*command, queue_name], cwd=ROOT, env=env, stdout=log, stderr=subprocess.STDOUT
    )


def stop(worker: subprocess.Popen) -> None:
    """rq's warm shutdown (SIGTERM: it unregisters itself); a second SIGTERM, rq's cold shutdown,
    if it has not exited in 10 s (rq 3.1 sometimes waits on its pub/sub thread); then kill."""
    for _ in range(2):
        worker.send_signal(signal.SIGTERM)
        try:
            worker.wait(timeout=10)
            return
        except subprocess.TimeoutExpired:
            continue
    worker.kill()
    worker.wait()


def test_the_apps_render_task_goes_through_redis_to_a_worker_process(connection, queue, tmp_path):
    name, jobs = queue
    rq_settings = {
        "TASKS": {"default": {"BACKEND": "django_tasks_rq.RQBackend", "QUEUES": ["default", name]}},
        "RQ_QUEUES": {queue: {"URL": REDIS_URL} for queue in ("default", name)},
    }
    experiment = experiment_with_models(recording=False)
    worker = start_worker(name, tmp_path)
    log = tmp_path / "worker.log"
    try:
        with (
            override_settings(**rq_settings),
            # The app's own enqueue, onto this test's queue (the task's default one is "default").
            mock.patch.object(
                tasks, "render_clip_job", tasks.render_clip_job.using(queue_name=name)
            ),
        ):
            for job in intake.add_text_phrases(experiment, ["Yes."], render=SMALL):
                tasks.enqueue(job)
            ids = list(ClipJob.objects.values_list("task_result_id", flat=True))
            jobs.extend(ids)
            assert len(ids) == 2 and all(ids)

            ended = (TaskResultStatus.SUCCESSFUL, TaskResultStatus.FAILED)

            def finished():
                # The task marks its job done before it returns and RQ records the task's end:
                # wait for both, or the result can still read RUNNING.
                assert worker.poll() is None, log.read_text()
                if ClipJob.objects.exclude(status__in=["done", "failed"]).exists():
                    return False
                return all(task_backends["default"].get_result(i).status in ended for i in ids)

            wait_for(finished, timeout_s=240, every_s=0.5)
            assert not ClipJob.objects.filter(status="failed").exists(), (
                list(ClipJob.objects.values("status", "error")),
                log.read_text(),
            )
            for task_id in ids:
                result = task_backends["default"].get_result(task_id)
                assert result.status == TaskResultStatus.SUCCESSFUL, result.errors
                assert result.worker_ids
    finally:
        stop(worker)
    stimuli = list(Stimulus.objects.all())
    assert len(stimuli) == 2, log.read_text()
    (frame_total,) = {job.frame_total for job in ClipJob.objects.all()}
    assert all(job.frames_done == frame_total for job in ClipJob.objects.all())
    for stimulus in stimuli:
        info = probe_video(Path(stimulus.mp4.path))  # decodes every frame
        assert info.n_frames == stimulus.frame_count == frame_total
        assert (info.width, info.height, info.video_codec) == (64, 64, "h264")
        assert info.audio_codec == "aac"
        assert info.duration_s == pytest.approx(stimulus.frame_count / 25, abs=0.05)
