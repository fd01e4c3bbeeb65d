"""The Redis task queue (TASKS_BACKEND=django_tasks_rq.RQBackend): a render enqueued here goes
through the machine's Redis (127.0.0.1:6379) to a real worker process (``manage.py rqworker``),
which renders the clip; the test decodes it.

It uses a database number and a queue name of its own and deletes the keys it made, so it cannot
collide with anything else on that Redis (rq's own "rq:clean_groups" marker expires by
itself). Skipped when no Redis answers there.

TODO(lead): after merging, point this at the app's render task in evaluation/tasks.py instead of
tests/evaluation/redis_render_task.py.
"""

import os
import secrets
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import redis
from django_tasks import TaskResultStatus, task_backends

from django.test import override_settings

from renderer.video import probe_video

REDIS_URL = "redis://127.0.0.1:6379/13"
ROOT = Path(__file__).resolve().parents[2]
N_FRAMES = 30

pytestmark = pytest.mark.slow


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


def test_a_render_goes_through_redis_to_a_worker_process(connection, queue, tmp_path):
    from tests.evaluation.redis_render_task import render_nod

    name, jobs = queue
    worker = start_worker(name, tmp_path)
    rq_settings = {
        "TASKS": {"default": {"BACKEND": "django_tasks_rq.RQBackend", "QUEUES": ["default", name]}},
        "RQ_QUEUES": {queue: {"URL": REDIS_URL} for queue in ("default", name)},
    }
    try:
        with override_settings(**rq_settings):
            result = render_nod.using(queue_name=name).enqueue(str(tmp_path / "out"), N_FRAMES)
            jobs.append(result.id)
            deadline = time.monotonic() + 240
            while result.status not in (TaskResultStatus.SUCCESSFUL, TaskResultStatus.FAILED):
                assert worker.poll() is None, (tmp_path / "worker.log").read_text()
                assert time.monotonic() < deadline, "the worker did not finish the render"
                time.sleep(0.5)
                result.refresh()
            assert result.status == TaskResultStatus.SUCCESSFUL, result.errors
            assert task_backends["default"].get_result(result.id).worker_ids
            rendered = result.return_value
    finally:
        stop(worker)
    info = probe_video(Path(rendered["mp4"]))  # decodes every frame
    assert rendered["n_frames"] == N_FRAMES and info.n_frames == N_FRAMES
    assert (info.width, info.height, info.video_codec) == (96, 96, "h264")
    assert info.audio_codec == "aac"
    assert info.duration_s == pytest.approx(N_FRAMES / 25, abs=0.05)
