"""evaluation.clips.mismatches: a speech appropriateness experiment's mismatched clips, drawn
once, made by the clip tasks from another phrase's words or recording, over this phrase's audio."""

import tempfile
from io import StringIO
from pathlib import Path

import numpy as np
import pytest

from django.core.files.uploadedfile import SimpleUploadedFile
from django.core.management import CommandError, call_command

from evaluation.clips import intake, mismatches, readiness, study, worker
from evaluation.models import ClipJob, Condition, Experiment, Phrase, Stimulus
from stimuli import pipeline
from synthesis.motion.files import save_motion
from synthesis.motion.maths import Motion
from tests.evaluation.clips.tasks.helpers import (
    SMALL,
    experiment_with_models,
    start_worker,
    stop,
    wait_for,
)

TEXTS = ["Yes, fine.", "No, I really do not think that is a good idea today."]


def recorded(frames: int, amplitude: float) -> Motion:
    """A nod of ``amplitude`` degrees: each phrase's recording tells itself apart by it."""
    data = np.zeros((frames, 6), np.float32)
    data[:, 0] = amplitude * np.sin(np.arange(frames) / 5)
    return Motion(data, 25)


def made_here(slug="made-here", texts=TEXTS, design="appropriateness") -> Experiment:
    """An experiment of the RNN and the recording with ``texts`` as phrases, their jobs queued
    (not run): the RNN's from text, the recording's from a motion file per phrase."""
    experiment = experiment_with_models(slug)
    experiment.conditions.filter(name="encoder_decoder").delete()
    experiment.design = design
    experiment.save()
    jobs = intake.add_text_phrases(experiment, texts, render=SMALL)
    recording = experiment.conditions.get(name="ground_truth")
    with tempfile.TemporaryDirectory() as folder:
        for i, phrase in enumerate(Phrase.objects.filter(experiment=experiment)):
            path = Path(folder, f"{i}.npz")
            save_motion(path, recorded(intake.phrase_frames(phrase), 5.0 + 5 * i))
            upload = SimpleUploadedFile(path.name, path.read_bytes())
            jobs.append(
                intake.add_motion_clip(experiment, recording, phrase.key, upload, render=SMALL)
            )
    for job in jobs:
        job.attempt = 1
        job.save()
    return experiment


def sources(experiment) -> dict:
    return dict(experiment.phrases.values_list("key", "mismatch_source__key"))


@pytest.mark.django_db
def test_the_draw_is_stored_once_and_no_phrase_is_its_own_mismatch(
    django_capture_on_commit_callbacks,
):
    experiment = made_here(texts=[*TEXTS, "Maybe."])
    with django_capture_on_commit_callbacks(execute=True):
        added = mismatches.add_mismatches(experiment, seed=3)
    drawn = sources(experiment)
    assert added.drawn and all(key != source for key, source in drawn.items())
    assert sorted(drawn.values()) == sorted(drawn)  # every phrase's motion used once
    assert {(t.name, t.role, t.matched.name) for t in added.twins} == {
        ("rnn_mismatched", "system", "rnn"),
        ("ground_truth_mismatched", "reference", "ground_truth"),
    }
    assert {t.motion_source.model_name for t in added.twins} == {"rnn", ""}
    queued = ClipJob.objects.filter(pk__in=[j.pk for j in added.jobs])
    assert len(added.jobs) == 6 and all(j.task_result_id and j.attempt == 1 for j in queued)
    assert list(experiment.shown_conditions().values_list("name", flat=True)) == [
        "rnn",
        "ground_truth",
    ]
    # Again, with another seed: the draw and the jobs stay as they are.
    again = mismatches.add_mismatches(experiment, seed=4)
    assert (again.drawn, again.twins, again.jobs) == (False, [], [])
    assert sources(experiment) == drawn and "Kept" in again.summary()
    # A redraw draws anew and makes every mismatched clip again.
    for seed in range(5, 30):
        redrawn = mismatches.add_mismatches(experiment, seed=seed, redraw=True)
        if sources(experiment) != drawn:
            break
    assert redrawn.drawn and len(redrawn.jobs) == 6 and {j.attempt for j in redrawn.jobs} == {2}
    assert all(key != source for key, source in sources(experiment).items())


@pytest.mark.django_db
def test_each_twin_job_takes_its_source_phrases_seed_and_a_copy_of_its_recording():
    experiment = made_here()
    mismatches.add_mismatches(experiment)
    for job in ClipJob.objects.filter(condition__matched__isnull=False).select_related(
        "phrase__mismatch_source", "condition__matched"
    ):
        phrase, source = job.phrase, job.phrase.mismatch_source
        of_source = ClipJob.objects.get(phrase=source, condition=job.condition.matched)
        assert job.frame_total == intake.phrase_frames(phrase) != of_source.frame_total
        assert job.random_words_seed == of_source.random_words_seed and job.render == SMALL
        if job.source == "motion":
            assert job.motion.name != of_source.motion.name
            assert job.motion.read() == of_source.motion.read()


@pytest.mark.slow
@pytest.mark.django_db(transaction=True)
def test_the_tasks_make_each_twin_from_the_other_phrase_over_this_phrases_audio():
    """As ``make demo`` does: the clips of a MUSHRA experiment, copied into an appropriateness
    experiment, whose mismatched clips a task worker makes and publishes into published
    phrases."""
    mushra = made_here("mushra", design="mushra")
    for job in ClipJob.objects.all():
        worker.run_job(job.pk, job.attempt)
    assert Stimulus.objects.count() == 4
    copy = study.copy_experiment(mushra, slug="appropriate", design="appropriateness")
    assert Stimulus.objects.filter(phrase__experiment=copy).count() == 4
    assert readiness.check(copy)[0].startswith("Condition(s) 'rnn' and 'ground_truth' have no")
    added = mismatches.add_mismatches(copy)
    assert len(added.jobs) == 4
    assert (
        "Phrase 'phrase-001' has no clip for 'rnn_mismatched' and 'ground_truth_mismatched'."
        in (readiness.check(copy))
    )
    with tempfile.TemporaryDirectory() as folder:
        for job in added.jobs:
            check_twin_motion(job, Path(folder, str(job.pk)))
    process = start_worker("--batch")
    try:
        wait_for(lambda: process.poll() is not None, timeout_s=240)
    finally:
        output = stop(process)
    assert not ClipJob.objects.filter(experiment=copy).exclude(status="done").exists(), output
    assert readiness.check(copy) == []
    for phrase in copy.phrases.all():
        clips = list(phrase.stimuli.select_related("condition"))
        assert len(clips) == 4
        assert {c.frame_count for c in clips} == {intake.phrase_frames(phrase)}
        for kind in ("mp4", "webm", "poster"):
            assert len({getattr(c, kind).size for c in clips}) == 1, kind


def check_twin_motion(job: ClipJob, folder: Path) -> None:
    """The twin's clip is its source phrase's matched motion (the model's over the source's
    words, or the source's recording), cut or held to this phrase, over this phrase's audio."""
    job = ClipJob.objects.select_related("phrase__mismatch_source", "condition__matched").get(
        pk=job.pk
    )
    phrase, source = job.phrase, job.phrase.mismatch_source
    spec = worker.clip_spec(job, folder / "twin")
    assert spec.audio.read_bytes() == phrase.audio.read()
    assert spec.n_frames == intake.phrase_frames(phrase)
    assert spec.source_frames == intake.phrase_frames(source) != spec.n_frames
    assert spec.timings == source.timings != phrase.timings
    matched = ClipJob.objects.get(phrase=source, condition=job.condition.matched)
    made_for_source = pipeline.motion_for(worker.clip_spec(matched, folder / "source"))
    expected = pipeline.hold_frames(made_for_source, spec.n_frames)
    assert np.array_equal(pipeline.motion_for(spec).data, expected.data)
    if job.source == "motion":  # the source phrase's recording: its amplitude
        own = ClipJob.objects.get(phrase=phrase, condition=job.condition.matched)
        own_motion = pipeline.motion_for(worker.clip_spec(own, folder / "own"))
        assert np.abs(expected.data[:, 0]).max() != pytest.approx(
            np.abs(own_motion.data[:, 0]).max(), abs=0.5
        )


@pytest.mark.django_db
def test_the_command_adds_them_and_says_why_it_cannot(django_capture_on_commit_callbacks):
    experiment = made_here()
    out = StringIO()
    with django_capture_on_commit_callbacks(execute=True):
        call_command("add_mismatches", "made-here", "--seed", "7", stdout=out)
    assert "Drew each phrase's mismatch source (seed 7)" in out.getvalue()
    assert "Queued 4 mismatched clip(s)" in out.getvalue()
    with pytest.raises(CommandError, match="no experiment with the slug 'nothing'"):
        call_command("add_mismatches", "nothing")
    Experiment.objects.filter(pk=experiment.pk).update(design="mushra")
    with pytest.raises(CommandError, match="mismatched clips are for speech appropriateness"):
        call_command("add_mismatches", "made-here")
    lonely = Experiment.objects.create(slug="lonely", title="One", design="appropriateness")
    Phrase.objects.create(experiment=lonely, key="only", text="Only.")
    with pytest.raises(CommandError, match="has 1 phrase.*at least two"):
        call_command("add_mismatches", "lonely")
    Experiment.objects.filter(pk=experiment.pk).update(design="appropriateness")
    Condition.objects.create(experiment=experiment, name="uploaded", role="system")
    with pytest.raises(
        CommandError, match=r"condition\(s\) uploaded of 'made-here' have no motion"
    ):
        call_command("add_mismatches", "made-here", "--redraw")


@pytest.mark.django_db
def test_a_recording_without_its_motion_file_is_named():
    experiment = made_here()
    ClipJob.objects.filter(condition__name="ground_truth", phrase__key="phrase-002").delete()
    with pytest.raises(mismatches.MismatchError, match="phrase phrase-002 has no recorded motion"):
        mismatches.add_mismatches(experiment)
    assert not Condition.objects.filter(matched__isnull=False).exists()
    assert not Phrase.objects.filter(mismatch_source__isnull=False).exists()


@pytest.mark.django_db
def test_the_admin_action_adds_them_and_reports_with_a_message(client, django_user_model):
    from django.urls import reverse

    client.force_login(django_user_model.objects.create_superuser("boss", password="pw"))
    experiment = made_here()
    mushra = experiment_with_models("mushra")
    change = reverse("admin:evaluation_experiment_change", args=[experiment.pk])
    assert b"have no mismatched twin yet" in client.get(change).content
    answer = client.post(
        reverse("admin:evaluation_experiment_changelist"),
        {"action": "add_mismatched_clips", "_selected_action": [experiment.pk, mushra.pk]},
        follow=True,
    )
    assert answer.status_code == 200
    shown = [str(m) for m in answer.context["messages"]]
    assert any("Made here: Drew each phrase's mismatch" in m and "Queued 4" in m for m in shown)
    assert any("for speech appropriateness" in m for m in shown), shown
    assert ClipJob.objects.filter(condition__name="rnn_mismatched").count() == 2
    page = client.get(change).content.decode().replace("&#x27;", "'")
    assert "'rnn_mismatched' and 'ground_truth_mismatched'." in page
    assert "have no mismatched twin yet" not in page
