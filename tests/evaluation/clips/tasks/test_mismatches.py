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
from tests.evaluation.clips.tasks.helpers import (
    SMALL,
    experiment_with_models,
    start_worker,
    stop,
    wait_for,
)


@pytest.fixture(scope="module")
def corpus(tmp_path_factory):
    """A small procedural corpus (PROCEDURAL data, not people): its utterances are the phrases,
    and the utterances left over serve the phrase no other phrase can."""
    from synthesis.corpus.store import build_procedural

    return build_procedural(
        tmp_path_factory.mktemp("corpus") / "corpus", n_utterances=60, seed=0, workers=1
    )


def middle_utterances(corpus, n=2):
    """``n`` utterances of one speaker with a shorter and a longer one of theirs left over."""
    by_speaker = {}
    for u in corpus.utterances:
        by_speaker.setdefault(u.speaker, []).append(u)
    mine = max(by_speaker.values(), key=len)
    mine.sort(key=lambda u: u.duration_s)
    assert len(mine) >= n + 2
    return mine[1 : 1 + n]


def made_here(corpus, slug="made-here", design="appropriateness", n=2) -> Experiment:
    """An experiment of the RNN and the recording whose phrases are ``n`` utterances of the
    corpus, their jobs queued (not run): the RNN's from the words, the recording's from the
    utterance's motion."""
    from evaluation.models import ordering
    from synthesis.motion.maths import resample

    experiment = experiment_with_models(slug)
    experiment.conditions.filter(name="encoder_decoder").delete()
    experiment.design = design
    experiment.save()
    rnn = experiment.conditions.get(name="rnn")
    recording = experiment.conditions.get(name="ground_truth")
    jobs = []
    with tempfile.TemporaryDirectory() as folder:
        for u in middle_utterances(corpus, n):
            phrase = Phrase.objects.create(
                experiment=experiment, key=u.id, text=u.transcript,
                timings=[[w.word, w.start_s, w.end_s] for w in u.words],
            )  # fmt: skip
            phrase.audio.name = intake.save_file(u.audio_path, f"audio/{ordering.new_token()}.wav")
            phrase.save(update_fields=["audio"])
            jobs.append(intake.make_job(phrase, rnn, ClipJob.Source.TEXT, SMALL))
            path = Path(folder, f"{u.id}.npz")
            save_motion(path, resample(u.motion, 25))
            upload = SimpleUploadedFile(path.name, path.read_bytes())
            jobs.append(intake.add_motion_clip(experiment, recording, u.id, upload, render=SMALL))
    for job in jobs:
        job.attempt = 1
        job.save()
    return experiment


def trailing_run(data: np.ndarray) -> int:
    """How many frames at the end equal the last one (1 when the head never freezes)."""
    same = np.all(data == data[-1], axis=1)[::-1]
    return int(np.argmin(same)) if not same.all() else len(data)


def sources(experiment) -> dict:
    return dict(experiment.phrases.values_list("key", "mismatch_source__key"))


@pytest.mark.django_db
def test_each_source_is_at_least_as_long_and_the_longest_takes_an_utterance_of_the_corpus(
    corpus, django_capture_on_commit_callbacks
):
    experiment = made_here(corpus, n=3)
    with django_capture_on_commit_callbacks(execute=True):
        added = mismatches.add_mismatches(experiment, seed=3, corpus=corpus.root)
    frames = {p.key: intake.phrase_frames(p) for p in experiment.phrases.all()}
    drawn = sources(experiment)
    longest = max(frames, key=frames.get)
    assert drawn[longest] is None and added.drawn and added.kind == "motion"
    for key, source in drawn.items():
        assert source != key and (source is None or frames[source] >= frames[key])
    outside = experiment.phrases.get(key=longest).mismatch_outside
    assert outside["utterance"] not in frames and outside["frames"] >= frames[longest]
    assert corpus[outside["utterance"]].speaker == corpus[longest].speaker  # the same voice
    assert {(t.name, t.role, t.matched.name, t.mismatch) for t in added.twins} == {
        ("rnn_mismatched", "system", "rnn", "motion"),
        ("ground_truth_mismatched", "reference", "ground_truth", "motion"),
    }
    queued = ClipJob.objects.filter(pk__in=[j.pk for j in added.jobs])
    assert len(added.jobs) == 6 and all(j.task_result_id and j.attempt == 1 for j in queued)
    again = mismatches.add_mismatches(experiment, seed=4, corpus=corpus.root)
    assert (again.drawn, again.twins, again.jobs) == (False, [], [])
    assert sources(experiment) == drawn and "Kept" in again.summary()


@pytest.mark.django_db
def test_no_mismatched_motion_holds_a_frame(corpus, tmp_path):
    """The motion that goes into rendering each recording twin's clip: its source's recording
    cut to this phrase, with no longer run of equal last frames than the source has."""
    experiment = made_here(corpus, n=3)
    mismatches.add_mismatches(experiment, corpus=corpus.root)
    twins = ClipJob.objects.filter(condition__name="ground_truth_mismatched")
    assert twins.count() == 3
    for job in twins.select_related("phrase__mismatch_source", "condition"):
        spec = worker.clip_spec(job, tmp_path / str(job.pk))
        motion = pipeline.motion_for(spec).data
        assert len(motion) == intake.phrase_frames(job.phrase) <= spec.source_frames
        source = job.phrase.mismatch_source
        if source is None:
            recorded_source = corpus[job.phrase.mismatch_outside["utterance"]].motion
            from synthesis.motion.maths import resample

            whole = resample(recorded_source, 25).data
        else:
            of_source = ClipJob.objects.get(phrase=source, condition__name="ground_truth")
            whole = pipeline.motion_for(worker.clip_spec(of_source, tmp_path / "s")).data
        assert np.array_equal(motion, whole[: len(motion)])
        assert trailing_run(motion) <= trailing_run(whole[: len(motion)]) == 1


@pytest.mark.django_db
def test_the_longest_phrase_without_a_long_enough_source_is_refused_by_name(corpus, tmp_path):
    experiment = made_here(corpus)
    longest = max(experiment.phrases.all(), key=intake.phrase_frames).key
    with pytest.raises(
        mismatches.MismatchError, match=f"phrase {longest} is the longest.*no corpus"
    ):
        mismatches.add_mismatches(experiment, corpus=tmp_path / "nothing")
    Phrase.objects.filter(experiment=experiment).update(key=models_f_key())
    with pytest.raises(mismatches.MismatchError, match="phrases are not its utterances"):
        mismatches.add_mismatches(experiment, corpus=corpus.root)
    assert not Condition.objects.filter(matched__isnull=False).exists()
    assert not Phrase.objects.filter(mismatch_source__isnull=False).exists()


def models_f_key():
    from django.db.models import F, Value
    from django.db.models.functions import Concat

    return Concat(Value("typed-"), F("key"))


@pytest.mark.django_db
def test_mismatched_motion_of_one_condition_is_refused(corpus):
    experiment = made_here(corpus)
    experiment.conditions.filter(name="rnn").delete()
    with pytest.raises(mismatches.MismatchError, match="compares one condition.*--speech"):
        mismatches.add_mismatches(experiment, corpus=corpus.root)


@pytest.mark.django_db
def test_mismatched_speech_shows_the_phrases_own_motion_over_shorter_speech(corpus, tmp_path):
    experiment = made_here(corpus, n=3)
    experiment.conditions.filter(name="rnn").delete()  # one condition is enough here
    added = mismatches.add_mismatches(experiment, speech=True, corpus=corpus.root)
    assert {t.mismatch for t in added.twins} == {"speech"} and added.kind == "speech"
    frames = {p.key: intake.phrase_frames(p) for p in experiment.phrases.all()}
    drawn = sources(experiment)
    shortest = min(frames, key=frames.get)
    assert drawn[shortest] is None
    outside = experiment.phrases.get(key=shortest).mismatch_outside
    assert outside["frames"] <= frames[shortest] and outside["audio"]
    assert outside["audio"] in experiment.media_names()
    for job in ClipJob.objects.filter(condition__name="ground_truth_mismatched"):
        phrase = job.phrase
        spec = worker.clip_spec(job, tmp_path / str(job.pk))
        source = phrase.mismatch_source
        speech = (
            source.audio.read()
            if source
            else Path(intake.local_copy(outside["audio"], tmp_path / "o")).read_bytes()
        )
        assert spec.audio.read_bytes() == speech != phrase.audio.read()
        assert spec.source_frames is None and spec.timings == phrase.timings
        own = ClipJob.objects.get(phrase=phrase, condition__name="ground_truth")
        matched = pipeline.motion_for(worker.clip_spec(own, tmp_path / f"own{job.pk}"))
        assert np.array_equal(pipeline.motion_for(spec).data, matched.data)  # the same motion
        if source is not None:
            assert frames[source.key] <= frames[phrase.key]
    with pytest.raises(mismatches.MismatchError, match="twins of mismatched speech.*--redraw"):
        mismatches.add_mismatches(experiment, corpus=corpus.root, speech=False)


@pytest.mark.slow
@pytest.mark.django_db(transaction=True)
def test_the_tasks_make_each_twin_from_the_other_phrase_over_this_phrases_audio(corpus):
    """As ``make demo`` does: the clips of a MUSHRA experiment, copied into an appropriateness
    experiment, whose mismatched clips a task worker makes and publishes into published
    phrases."""
    mushra = made_here(corpus, "mushra", design="mushra")
    for job in ClipJob.objects.all():
        worker.run_job(job.pk, job.attempt)
    assert Stimulus.objects.count() == 4
    copy = study.copy_experiment(mushra, slug="appropriate", design="appropriateness")
    assert Stimulus.objects.filter(phrase__experiment=copy).count() == 4
    assert readiness.check(copy)[0].startswith("Condition(s) 'rnn' and 'ground_truth' have no")
    added = mismatches.add_mismatches(copy, corpus=corpus.root)
    assert len(added.jobs) == 4
    first = copy.phrases.order_by("key").first().key
    assert f"Phrase '{first}' has no clip for 'rnn_mismatched' and 'ground_truth_mismatched'." in (
        readiness.check(copy)
    )
    with tempfile.TemporaryDirectory() as folder:
        for job in added.jobs:
            if job.phrase.mismatch_source_id is not None:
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
    words, or the source's recording), cut to this phrase (never held), over its audio."""
    job = ClipJob.objects.select_related("phrase__mismatch_source", "condition__matched").get(
        pk=job.pk
    )
    phrase, source = job.phrase, job.phrase.mismatch_source
    spec = worker.clip_spec(job, folder / "twin")
    assert spec.audio.read_bytes() == phrase.audio.read()
    assert spec.n_frames == intake.phrase_frames(phrase)
    assert spec.source_frames == intake.phrase_frames(source) >= spec.n_frames
    assert spec.timings == source.timings != phrase.timings
    matched = ClipJob.objects.get(phrase=source, condition=job.condition.matched)
    made_for_source = pipeline.motion_for(worker.clip_spec(matched, folder / "source"))
    expected = made_for_source.data[: spec.n_frames]
    made = pipeline.motion_for(spec).data
    assert np.array_equal(made, expected) and trailing_run(made) == 1
    if job.source == "motion":  # the source phrase's recording: its amplitude
        own = ClipJob.objects.get(phrase=phrase, condition=job.condition.matched)
        own_motion = pipeline.motion_for(worker.clip_spec(own, folder / "own"))
        assert np.abs(expected[:, 0]).max() != pytest.approx(
            np.abs(own_motion.data[:, 0]).max(), abs=0.5
        )


@pytest.mark.django_db
def test_the_command_adds_them_and_says_why_it_cannot(corpus, django_capture_on_commit_callbacks):
    experiment = made_here(corpus)
    out = StringIO()
    with django_capture_on_commit_callbacks(execute=True):
        call_command(
            "add_mismatches", "made-here", "--seed", "7", "--corpus", str(corpus.root), stdout=out
        )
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
def test_a_recording_without_its_motion_file_is_named(corpus):
    experiment = made_here(corpus)
    longest = max(experiment.phrases.all(), key=intake.phrase_frames).key
    ClipJob.objects.filter(condition__name="ground_truth", phrase__key=longest).delete()
    with pytest.raises(mismatches.MismatchError, match=f"phrase {longest} has no recorded motion"):
        mismatches.add_mismatches(experiment, corpus=corpus.root)
    assert not Condition.objects.filter(matched__isnull=False).exists()
    assert not Phrase.objects.filter(mismatch_source__isnull=False).exists()


@pytest.mark.django_db
def test_the_admin_action_adds_them_and_reports_with_a_message(
    corpus, client, django_user_model, settings, monkeypatch
):
    from django.urls import reverse

    client.force_login(django_user_model.objects.create_superuser("boss", password="pw"))
    monkeypatch.setenv("HEADMOTION_CORPUS", str(corpus.root))
    experiment = made_here(corpus)
    # A draft, as a researcher adds mismatches before opening: an open experiment's page says of
    # phrases still waiting for clips that they are being prepared (readiness.notes) instead.
    experiment.status = Experiment.Status.DRAFT
    experiment.save(update_fields=["status"])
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
