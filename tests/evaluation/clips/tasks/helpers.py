"""Experiments whose clips the app makes, and a real task worker (``manage.py db_worker``)."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from django.conf import settings
from django.db import connection

from evaluation.models import ClipJob, Condition, ConditionMotion, Experiment

ROOT = Path(__file__).resolve().parents[4]
# Small, quick clips: 64 px frames.
SMALL = {"size_px": 64}


def experiment_with_models(slug: str = "made-here", recording: bool = True) -> Experiment:
    """An open experiment whose conditions are the RNN, the encoder-decoder (and a recording)."""
    experiment = Experiment.objects.create(
        slug=slug, title="Made here", status=Experiment.Status.OPEN, phrases_per_participant=1
    )
    for name, role, model in [
        ("rnn", "system", "rnn"),
        ("encoder_decoder", "system", "encdec"),
        *([("ground_truth", "reference", "")] if recording else []),
    ]:
        condition = Condition.objects.create(experiment=experiment, name=name, role=role)
        ConditionMotion.objects.create(condition=condition, model_name=model)
    return experiment


def database_url() -> str:
    """The test database (pytest-django's), as a URL for a worker process."""
    db = connection.settings_dict
    if db["ENGINE"].endswith("sqlite3"):
        return f"sqlite:///{db['NAME']}"
    user = db.get("USER") or "postgres"
    return (
        f"postgres://{user}@{db.get('HOST') or '127.0.0.1'}:{db.get('PORT') or 5432}/{db['NAME']}"
    )


def start_worker(*extra: str, **variables: str) -> subprocess.Popen:
    """``manage.py db_worker`` on the test database and media folder, in its own process, with
    the environment ``variables`` added."""
    env = {
        **os.environ,
        "DATABASE_URL": database_url(),
        "HEADMOTION_MEDIA_ROOT": str(settings.MEDIA_ROOT),
        "PYOPENGL_PLATFORM": "egl",
        "DJANGO_SETTINGS_MODULE": "config.settings",
        **variables,
    }
    command = [sys.executable, "manage.py", "db_worker", "--no-startup-delay", "--interval", "0.2"]
    return subprocess.Popen(
        [*command, *extra], cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT
    )


def stop(worker: subprocess.Popen) -> str:
    """Stop the worker (if running) and return what it printed."""
    if worker.poll() is None:
        worker.send_signal(signal.SIGTERM)
        try:
            worker.wait(timeout=20)
        except subprocess.TimeoutExpired:
            worker.kill()
            worker.wait()
    return worker.stdout.read().decode(errors="replace")


def wait_for(condition, timeout_s: float = 120.0, every_s: float = 0.1, worker=None):
    """Poll ``condition()`` until it is truthy; AssertionError after ``timeout_s``."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        value = condition()
        if value:
            return value
        if worker is not None and worker.poll() is not None:
            how = worker.returncode
            how = f"killed by signal {-how}" if how < 0 else f"exit code {how}"
            raise AssertionError(f"the worker exited ({how}): {worker.stdout.read().decode()}")
        time.sleep(every_s)
    raise AssertionError(f"not done within {timeout_s} s: {list(ClipJob.objects.values())}")
