"""The render task through a real worker process (``manage.py db_worker``) on the test database.

The worker is a separate process, so these tests commit (``transactional_db``): it sees the
test database's rows through its own connection, and media in this test's folder.
"""

import os
import signal
import time

import imageio_ffmpeg
import pytest

from evaluation.clips import intake, tasks
from evaluation.models import ClipJob, Stimulus
from tests.evaluation.clips.tasks.helpers import (
    SMALL,
    experiment_with_models,
    start_worker,
    stop,
    wait_for,
)

pytestmark = [pytest.mark.slow, pytest.mark.django_db(transaction=True)]


def all_done():
    return ClipJob.objects.exists() and not ClipJob.objects.exclude(status="done").exists()


def test_a_worker_process_makes_and_publishes_the_clips():
    experiment = experiment_with_models(recording=False)
    for job in intake.add_text_phrases(experiment, ["Yes.", "I don't know."], render=SMALL):
        tasks.enqueue(job)
    assert all(j.task_result_id for j in ClipJob.objects.all())
    worker = start_worker()
    try:
        wait_for(all_done, worker=worker)
    finally:
        output = stop(worker)
    assert Stimulus.objects.count() == 4, output
    for stimulus in Stimulus.objects.all():
        frames, _ = imageio_ffmpeg.count_frames_and_secs(stimulus.mp4.path)
        assert frames == stimulus.frame_count
    job = ClipJob.objects.first()
    assert job.frames_done == job.frame_total and job.duration_s > 0
    result = tasks.render_clip_job.get_result(job.task_result_id)
    assert result.status == "SUCCESSFUL"


def test_a_killed_worker_leaves_nothing_served_and_the_retried_task_completes(media_root):
    experiment = experiment_with_models(recording=False)
    text = "Well, I suppose that could work, if we started a little earlier in the morning."
    jobs = intake.add_text_phrases(experiment, [text], render={"size_px": 160})
    for job in jobs:
        tasks.enqueue(job)
    worker = start_worker()
    seen = {}  # every file under the published folder, with every size it was seen at

    def look():
        folder = media_root / "stimuli"
        for path in folder.iterdir() if folder.exists() else ():
            seen.setdefault(path.name, set()).add(path.stat().st_size)
        assert not Stimulus.objects.exists(), "a clip was published before the kill"
        return ClipJob.objects.filter(status="running", frames_done__gt=0).first()

    try:
        running = wait_for(look, every_s=0.02, worker=worker)
        os.kill(worker.pid, signal.SIGKILL)  # in the middle of the render
        worker.wait()
    finally:
        stop(worker)
    running.refresh_from_db()
    assert running.status == "running" and 0 < running.frames_done < running.frame_total
    time.sleep(0.5)
    look()
    assert not seen, f"files appeared in the published folder: {seen}"
    assert not running.can_retry()  # its heartbeat is fresh: not yet known to be lost
    running.heartbeat_at = running.started_at = running.heartbeat_at.replace(year=2020)
    running.save()
    assert running.can_retry()
    tasks.retry(running)
    served = {}  # the size of every published file, each time a row was seen

    def published():
        # Done first, then the rows: the phrase may be published between two queries, and a
        # check made the other way round could see no row yet and every job done.
        done = all_done()
        for stimulus in Stimulus.objects.all():
            for field in (stimulus.mp4, stimulus.webm, stimulus.poster):
                served.setdefault(field.name, set()).add(field.size)
        return done

    worker = start_worker()
    try:
        wait_for(published, worker=worker, timeout_s=240, every_s=0.02)
    finally:
        stop(worker)
    stimuli = list(Stimulus.objects.all())
    final = {f.name: f.size for s in stimuli for f in (s.mp4, s.webm, s.poster)}
    assert served == {name: {size} for name, size in final.items()}
    assert len(stimuli) == 2
    for stimulus in stimuli:
        frames, _ = imageio_ffmpeg.count_frames_and_secs(stimulus.mp4.path)
        assert frames == stimulus.frame_count == running.frame_total
    running.refresh_from_db()
    assert running.attempt == 2 and running.status == "done"
    # Only the published files are under stimuli/, each at its one final size.
    names = {p.name for p in (media_root / "stimuli").iterdir()}
    assert names == {os.path.basename(f.name) for s in stimuli for f in (s.mp4, s.webm, s.poster)}
