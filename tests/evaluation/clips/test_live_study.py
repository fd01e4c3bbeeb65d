"""Clips stored into a live study (docs/running-a-study.md, "Changing a live study"): a new
phrase's clips are published once anyone has answered, a drawn phrase's clips are never replaced
or padded again, and the tasks page, readiness and the survey say what happened."""

import logging
from pathlib import Path

import pytest

from django.urls import reverse

from evaluation import actions
from evaluation.clips import readiness, store, tasks
from evaluation.clips.intake import JobError
from evaluation.clips.publishing import publish_phrase
from evaluation.models import AttentionClip, ClipJob, Participant, Phrase, Stimulus
from stimuli.manifest import PhraseSpec, StimulusSpec
from tests.evaluation.factories import build_experiment
from tests.evaluation.live_study import answer_first_page, new_phrase, render_jobs

pytestmark = pytest.mark.django_db


@pytest.fixture
def answered(clips):
    """An open MUSHRA experiment (3 phrases, an attention check) that someone has answered."""
    experiment = build_experiment(clips, phrase_count=3, attention_scores=(20,))
    answer_first_page(actions.enrol(experiment, {}, "pytest"))
    return experiment


def stored_files(media_root) -> dict[str, bytes]:
    files = [p for p in Path(media_root).rglob("*") if p.is_file() and "jobs" not in p.parts]
    return {str(p): p.read_bytes() for p in files}


def test_a_new_phrase_is_published_into_an_answered_experiment(answered, clips, media_root):
    before = stored_files(media_root)
    phrase = new_phrase(answered, clips, "added")
    jobs = render_jobs(phrase, clips)
    assert publish_phrase(phrase.pk)
    assert phrase.stimuli.count() == 4 and AttentionClip.objects.filter(phrase=phrase).count() == 1
    assert {j.status for j in ClipJob.objects.filter(pk__in=[j.pk for j in jobs])} == {"done"}
    after = stored_files(media_root)
    assert {name: after[name] for name in before} == before  # no drawn file changed
    assert Phrase.objects.ready_for(answered).filter(pk=phrase.pk).exists()


def test_a_drawn_phrases_clip_is_never_replaced_once_answered(answered, clips, media_root):
    before = stored_files(media_root)
    spec = PhraseSpec("utt-0000", "", [], None, [StimulusSpec("rnn", clips["long_mp4"])])
    with pytest.raises(store.ImportRefused, match="'utt-0000' .* cannot change"):
        store.store_phrases(answered, [spec])
    assert stored_files(media_root) == before


def test_a_publish_of_a_drawn_phrase_fails_and_offers_no_retry(answered, clips, admin_client):
    phrase = answered.phrases.get(key="utt-0001")
    (job, *_) = render_jobs(phrase, clips)
    with pytest.raises(JobError, match="cannot change"):
        publish_phrase(phrase.pk)
    ClipJob.objects.filter(pk=job.pk).update(status=ClipJob.Status.FAILED, error="refused")
    with pytest.raises(JobError, match="cannot be retried"):
        tasks.retry(ClipJob.objects.get(pk=job.pk))
    page = admin_client.get(reverse("admin:evaluation_experiment_tasks", args=[answered.pk]))
    content = page.content.decode()
    assert "a retry would be refused again" in content
    assert "give the new clips to a new phrase (a new key)" in content
    assert ">Retry</button>" not in content


def test_a_failed_task_of_a_new_phrase_offers_retry(answered, clips, admin_client):
    phrase = new_phrase(answered, clips, "added")
    (job, *_) = render_jobs(phrase, clips)
    ClipJob.objects.filter(pk=job.pk).update(status=ClipJob.Status.FAILED, error="render failed")
    page = admin_client.get(reverse("admin:evaluation_experiment_tasks", args=[answered.pk]))
    content = page.content.decode()
    assert content.count(">Retry</button>") == 1
    assert "Waits for another clip of this phrase that failed: retry that one." in content


def test_an_attention_check_that_would_grow_a_drawn_phrases_clips_is_refused(answered, clips):
    files = {"mp4": clips["long_mp4"]}
    with pytest.raises(store.ImportRefused, match="the check's clip is larger than"):
        store.store_attention_check(answered, 70, files)
    assert answered.attention_checks.count() == 1


def test_an_attention_check_that_fits_is_added_to_an_answered_experiment(answered, clips):
    files = {kind: clips[kind] for kind in ("mp4", "webm", "poster")}
    sizes = {s.pk: s.mp4.size for s in Stimulus.objects.all()}
    check = store.store_attention_check(answered, 70, files)
    assert check.clips.count() == 3
    assert {s.pk: s.mp4.size for s in Stimulus.objects.all()} == sizes


def test_an_open_experiment_with_a_phrase_being_made_is_ready_and_says_so(answered, clips):
    phrase = new_phrase(answered, clips, "added")
    render_jobs(phrase, clips)
    assert readiness.check(answered) == []
    (note,) = readiness.check_notes(answered)
    assert note.startswith("1 phrase(s) ('added') are being prepared: they reach participants")


def test_a_draft_with_a_phrase_missing_clips_is_still_not_ready(clips):
    experiment = build_experiment(clips, phrase_count=2, status="draft")
    new_phrase(experiment, clips, "added")
    assert readiness.check(experiment) == [
        "Phrase 'added' has no clip for 'ground_truth', 'rnn', 'random_rnn' and 'encoder_decoder'."
    ]
    assert readiness.check_notes(experiment) == []


def test_pure_rule_a_live_experiment_without_any_complete_phrase_is_not_ready():
    facts = readiness.ExperimentFacts(
        scale="study", conditions=[("a", "reference"), ("b", "system")],
        phrases={"p": {"a": readiness.ClipFacts(25, False, False)}}, live=True,
        rendering=frozenset({"p"}),
    )  # fmt: skip
    assert readiness.problems(facts)[0].startswith("No phrase has a clip of every condition yet")
    assert readiness.notes(facts)[0].startswith("1 phrase(s) ('p') are being prepared")


def test_a_page_without_clips_is_a_503_page_and_a_logged_error(client, clips, caplog):
    experiment = build_experiment(clips, phrase_count=2)
    client.post(f"/s/{experiment.code}/", {"consent": "on"})
    person = Participant.objects.get()
    client.post(reverse("evaluation:start", args=[person.code]))
    Stimulus.objects.filter(phrase_id=person.phrase_order[0]).delete()
    with caplog.at_level(logging.ERROR, logger="evaluation.survey"):
        response = client.get(person.get_absolute_url())
    assert response.status_code == 503
    assert "its clips are missing on the server" in response.content.decode()
    assert any(r.levelno == logging.ERROR and "page 1" in r.getMessage() for r in caplog.records), (
        caplog.records
    )
    report = client.post(
        reverse("evaluation:clip_event", args=[person.code, 1, "A"]), {"event": "start"}
    )
    assert report.status_code in (404, 503)


def test_the_admin_offers_no_new_condition_once_anyone_has_answered(answered, admin_client):
    url = reverse("admin:evaluation_experiment_change", args=[answered.pk])
    content = admin_client.get(url).content.decode()
    assert 'name="conditions-TOTAL_FORMS" value="4"' in content
    assert 'name="conditions-MAX_NUM_FORMS" value="0"' in content  # no form to add one
