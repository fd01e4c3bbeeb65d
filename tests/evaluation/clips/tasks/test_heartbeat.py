"""Task workers that are watched (evaluation.clips.heartbeat): heartbeats, the pages' warning,
and the clips of a lost worker queued again; with real worker processes at the end."""

import os
import signal
from datetime import timedelta

import pytest

from django.core.management import get_commands
from django.urls import reverse
from django.utils import timezone

from evaluation.clips import heartbeat, intake, tasks
from evaluation.models import ClipJob, TaskWorker
from tests.evaluation.clips.tasks.helpers import (
    SMALL,
    experiment_with_models,
    start_worker,
    stop,
    wait_for,
)


def worker_row(worker_id, seen_s_ago, stopped=False):
    now = timezone.now()
    return TaskWorker.objects.create(
        worker_id=worker_id, kind="db", host="h", pid=1, started_at=now - timedelta(hours=1),
        seen_at=now - timedelta(seconds=seen_s_ago), stopped_at=now if stopped else None,
    )  # fmt: skip


def test_the_apps_worker_commands_are_the_ones_manage_py_runs():
    commands = get_commands()
    assert commands["db_worker"] == "evaluation" and commands["rqworker"] == "evaluation"


@pytest.mark.django_db
def test_a_worker_is_alive_until_it_stops_or_is_silent_for_a_minute(settings):
    settings.TASK_WORKER_LOST_S = 60
    worker_row("fresh", 5)
    worker_row("silent", 61)
    worker_row("stopped", 1, stopped=True)
    assert [w.worker_id for w in heartbeat.alive()] == ["fresh"]
    assert sorted(heartbeat.lost_ids()) == ["silent", "stopped"]


@pytest.mark.django_db
def test_the_warning_comes_only_when_tasks_wait_and_no_worker_lives(settings):
    settings.TASK_WORKER_LOST_S = 60
    assert heartbeat.status(0) == {"alive": 0, "warning": ""}
    warning = heartbeat.status(3)["warning"]
    assert "No task worker has been seen for 60 s while 3 clip tasks wait" in warning
    assert "python manage.py db_worker" in warning
    worker_row("fresh", 5)
    assert heartbeat.status(3) == {"alive": 1, "warning": ""}


@pytest.mark.django_db
def test_the_clips_of_a_lost_worker_are_queued_again_and_no_other(settings):
    settings.TASK_WORKER_LOST_S = 60
    experiment = experiment_with_models(recording=False)
    jobs = intake.add_text_phrases(experiment, ["Yes.", "No."], render=SMALL)
    worker_row("lost", 300)
    worker_row("alive", 1)
    for job, worker_id in zip(jobs, ["lost", "alive", "lost", ""], strict=True):
        ClipJob.objects.filter(pk=job.pk).update(status="running", worker_id=worker_id, attempt=1)
    again = tasks.recover_lost_jobs()
    assert sorted(j.pk for j in again) == sorted([jobs[0].pk, jobs[2].pk])
    states = {j.pk: (j.status, j.attempt, j.worker_id) for j in ClipJob.objects.all()}
    assert states[jobs[0].pk] == ("queued", 2, "") and states[jobs[2].pk] == ("queued", 2, "")
    assert states[jobs[1].pk] == ("running", 1, "alive")  # its worker lives
    assert states[jobs[3].pk] == ("running", 1, "")  # no worker recorded: shown stalled later
    assert tasks.recover_lost_jobs() == []  # once


@pytest.mark.slow
@pytest.mark.django_db(transaction=True)
def test_a_killed_worker_is_warned_of_and_its_clip_made_by_the_next(client, settings):
    settings.TASK_WORKER_LOST_S = 2
    short = {"HEADMOTION_TASK_WORKER_LOST_S": "2"}
    experiment = experiment_with_models(recording=False)
    for job in intake.add_text_phrases(experiment, ["I don't know, maybe."], render=SMALL):
        tasks.enqueue(job)
    from django.contrib.auth import get_user_model

    client.force_login(get_user_model().objects.create_superuser("boss", password="pw"))
    page = reverse("admin:evaluation_experiment_tasks", args=[experiment.pk])
    worker = start_worker(**short)
    try:
        running = wait_for(
            lambda: ClipJob.objects.filter(status="running", frames_done__gt=0).first(),
            every_s=0.02,
            worker=worker,
        )
        assert running.worker_id and "Task workers alive: 1" in client.get(page).content.decode()
        os.kill(worker.pid, signal.SIGKILL)  # in the middle of the render
        worker.wait()
    finally:
        stop(worker)

    def warned():
        return "No task worker has been seen for 2 s" in client.get(page).content.decode()

    wait_for(warned, timeout_s=20, every_s=0.5)
    assert "Its worker was lost" in client.get(page).content.decode()
    change = reverse("admin:evaluation_experiment_change", args=[experiment.pk])
    assert 'id="workers-warning"' in client.get(change).content.decode()

    worker = start_worker(**short)
    try:
        done = lambda: not ClipJob.objects.exclude(status="done").exists()  # noqa: E731
        wait_for(done, timeout_s=240, every_s=0.2, worker=worker)
        content = client.get(page).content.decode()
        assert "Task workers alive: 1" in content and "workers-warning" not in content
    finally:
        output = stop(worker)
    running.refresh_from_db()
    assert running.status == "done" and running.attempt == 2, output
    assert "was lost; queued again" in output
    assert TaskWorker.objects.filter(stopped_at__isnull=False).count() == 1  # the clean stop


@pytest.mark.django_db
def test_a_beat_records_the_worker_and_forgets_those_gone_for_a_week(settings):
    worker_row("long-gone", 8 * 24 * 3600)
    worker_row("yesterday", 24 * 3600)
    calls = []
    heartbeat.beat("me", "db", timezone.now(), on_beat=lambda: calls.append(1))
    assert sorted(TaskWorker.objects.values_list("worker_id", flat=True)) == ["me", "yesterday"]
    assert [w.worker_id for w in heartbeat.alive()] == ["me"] and calls == [1]
