"""evaluation.clips.intake, worker and publishing in this process: jobs from text and motion, publication, idempotence."""

import numpy as np
import pytest

from django.core.files.uploadedfile import SimpleUploadedFile

from evaluation.clips import intake, worker
from evaluation.models import ClipJob, Stimulus
from synthesis.motion.files import save_motion
from synthesis.motion.maths import Motion
from tests.evaluation.clips.tasks.helpers import SMALL, experiment_with_models

pytestmark = [pytest.mark.django_db, pytest.mark.slow]


def run_all(jobs):
    return [worker.run_job(job.pk, job.attempt) for job in jobs]


def test_text_phrases_make_a_job_per_model_condition(django_capture_on_commit_callbacks):
    experiment = experiment_with_models()
    jobs = intake.add_text_phrases(experiment, ["Yes.", "", "No, not today."], render=SMALL)
    assert sorted((j.phrase.text, j.condition.name) for j in jobs) == [
        ("No, not today.", "encoder_decoder"), ("No, not today.", "rnn"),
        ("Yes.", "encoder_decoder"), ("Yes.", "rnn"),
    ]  # fmt: skip
    phrase = jobs[0].phrase
    assert phrase.audio and phrase.timings[0][0] == "yes"
    assert {j.frame_total for j in jobs if j.phrase == phrase} == {intake.phrase_frames(phrase)}


def test_text_that_cannot_be_spoken_stores_nothing():
    experiment = experiment_with_models()
    with pytest.raises(intake.JobError, match="line 2"):
        intake.add_text_phrases(experiment, ["Fine.", "..."])
    assert not experiment.phrases.exists() and not ClipJob.objects.exists()


def test_an_experiment_without_models_refuses_text():
    experiment = experiment_with_models()
    experiment.conditions.exclude(name="ground_truth").delete()
    with pytest.raises(intake.JobError, match="no condition"):
        intake.add_text_phrases(experiment, ["Fine."])


def test_a_phrase_is_published_when_its_last_clip_is_rendered_padded_to_one_size():
    experiment = experiment_with_models(recording=False)
    jobs = intake.add_text_phrases(experiment, ["Well, I suppose so."], render=SMALL)
    for job in jobs:
        job.attempt = 1
        job.save()
    assert worker.run_job(jobs[0].pk, 1) == "rendered"
    assert not Stimulus.objects.exists()  # nothing served before the phrase is whole
    assert worker.run_job(jobs[1].pk, 1) == "published"
    stimuli = list(Stimulus.objects.all())
    assert len(stimuli) == 2
    for kind in ("mp4", "webm", "poster"):
        assert len({getattr(s, kind).size for s in stimuli}) == 1, kind
    assert {s.frame_count for s in stimuli} == {jobs[0].frame_total}
    assert set(ClipJob.objects.values_list("status", flat=True)) == {"done"}
    assert ClipJob.objects.filter(staged={}).count() == 2
    # Running a task again (a queue that delivers twice) changes nothing.
    tokens = {s.token for s in stimuli}
    assert run_all(ClipJob.objects.all()) == ["superseded", "superseded"]
    assert {s.token for s in Stimulus.objects.all()} == tokens
    # An older attempt does nothing either.
    assert worker.run_job(jobs[0].pk, 0) == "superseded"


def test_a_motion_clip_joins_the_phrase_and_everything_is_padded_again(tmp_path):
    experiment = experiment_with_models()
    jobs = intake.add_text_phrases(experiment, ["Right, that works."], render=SMALL)
    for job in jobs:
        job.attempt = 1
        job.save()
    phrase = jobs[0].phrase
    run_all(jobs)
    assert Stimulus.objects.count() == 2
    motion = tmp_path / "take.csv"
    t = np.arange(jobs[0].frame_total) / 25
    data = np.zeros((len(t), 6), np.float32)
    data[:, 2] = 10 * np.sin(t)
    save_motion(motion, Motion(data, 25))
    upload = SimpleUploadedFile("take.csv", motion.read_bytes())
    ground_truth = experiment.conditions.get(name="ground_truth")
    job = intake.add_motion_clip(experiment, ground_truth, phrase.key, upload, render=SMALL)
    job.attempt = 1
    job.save()
    assert worker.run_job(job.pk, 1) == "published"
    stimuli = list(Stimulus.objects.all())
    assert len(stimuli) == 3
    for kind in ("mp4", "webm", "poster"):
        assert len({getattr(s, kind).size for s in stimuli}) == 1, kind


def test_a_motion_file_of_another_length_fails_with_its_name(tmp_path):
    experiment = experiment_with_models()
    wav = tmp_path / "a.wav"
    from stimuli.pipeline import speak_phrase

    speak_phrase("Hello there.", wav)
    motion = tmp_path / "long.npz"
    save_motion(motion, Motion(np.zeros((400, 6), np.float32), 25))
    job = intake.add_motion_clip(
        experiment, experiment.conditions.get(name="ground_truth"), "hello",
        SimpleUploadedFile("long.npz", motion.read_bytes()),
        audio_file=SimpleUploadedFile("a.wav", wav.read_bytes()), render=SMALL,
    )  # fmt: skip
    job.attempt = 1
    job.save()
    with pytest.raises(Exception, match="the motion lasts"):
        worker.run_job(job.pk, 1)
    job.refresh_from_db()
    assert job.status == "failed" and ".npz: the motion lasts 16.00 s" in job.error
    assert job.can_retry() and not Stimulus.objects.exists()


def test_a_new_phrase_needs_its_audio():
    experiment = experiment_with_models()
    with pytest.raises(intake.JobError, match="upload its audio"):
        intake.add_motion_clip(
            experiment, experiment.conditions.get(name="ground_truth"), "new",
            SimpleUploadedFile("m.csv", b"x"),
        )  # fmt: skip


def test_a_phrase_left_unpublished_by_a_lost_worker_is_published_by_a_retry(
    django_capture_on_commit_callbacks,
):
    from datetime import timedelta

    from django.utils import timezone

    from evaluation.clips import tasks

    experiment = experiment_with_models(recording=False)
    jobs = intake.add_text_phrases(experiment, ["Yes, fine."], render=SMALL)
    for job in jobs:
        job.attempt = 1
        job.save()
        worker._render(job)  # rendered; the worker is lost before it publishes
    ClipJob.objects.update(finished_at=timezone.now() - timedelta(minutes=5))
    job = ClipJob.objects.first()
    assert job.status == "rendered" and job.can_retry()
    with django_capture_on_commit_callbacks(execute=False) as sent:
        tasks.retry(job)
    job.refresh_from_db()
    assert (job.status, job.attempt) == ("rendered", 2) and len(sent) == 1
    assert worker.run_job(job.pk, 2) == "published"
    assert Stimulus.objects.count() == 2


def test_a_phrases_audio_does_not_change_under_its_clips():
    experiment = experiment_with_models()
    (job, _) = intake.add_text_phrases(experiment, ["Sure."])
    with pytest.raises(intake.JobError, match="has clips made with its audio"):
        intake.add_motion_clip(
            experiment, experiment.conditions.get(name="ground_truth"), job.phrase.key,
            SimpleUploadedFile("m.csv", b"x"), audio_file=SimpleUploadedFile("a.wav", b"y"),
        )  # fmt: skip
