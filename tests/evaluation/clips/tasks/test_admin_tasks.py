"""The experiment's clip tasks pages in the admin (evaluation.admin.clip_pages)."""

import pytest

from django.core.files.uploadedfile import SimpleUploadedFile
from django.urls import reverse

from evaluation.models import ClipJob, ConditionMotion, Phrase
from tests.evaluation.clips.tasks.helpers import experiment_with_models

pytestmark = pytest.mark.django_db


@pytest.fixture
def admin_client(client, django_user_model):
    user = django_user_model.objects.create_superuser("boss", password="pw")
    client.force_login(user)
    return client


@pytest.fixture
def experiment():
    return experiment_with_models()


def url(name, experiment, *args):
    return reverse(f"admin:evaluation_{name}", args=[experiment.pk, *args])


@pytest.mark.slow  # over 1.5 s: not in make test-quick
def test_the_tasks_page_lists_jobs_and_links_from_the_experiment(admin_client, experiment):
    page = admin_client.get(url("experiment_tasks", experiment))
    assert page.status_code == 200 and b"No clip tasks yet" in page.content
    change = admin_client.get(reverse("admin:evaluation_experiment_change", args=[experiment.pk]))
    assert url("experiment_tasks", experiment).encode() in change.content


def test_text_phrases_queue_a_task_per_model_condition(
    admin_client, experiment, django_capture_on_commit_callbacks
):
    with django_capture_on_commit_callbacks(execute=True):
        answer = admin_client.post(
            url("tasks_text", experiment),
            {"without_recordings": "on", "phrases": "Yes, fine.\nNo, not at all."},
        )
    assert answer.status_code == 302
    jobs = ClipJob.objects.all()
    assert jobs.count() == 4 and all(j.task_result_id and j.attempt == 1 for j in jobs)
    page = admin_client.get(url("experiment_tasks", experiment))
    assert b"Yes, fine." in page.content and b"Queued" in page.content
    assert b'http-equiv="refresh"' in page.content


def test_empty_text_is_refused_with_a_message(admin_client, experiment):
    answer = admin_client.post(
        url("tasks_text", experiment), {"without_recordings": "on", "phrases": "  "}
    )
    assert answer.status_code == 200 and b"one per line" in answer.content
    assert not ClipJob.objects.exists()


def test_a_csv_with_a_missing_audio_file_names_its_line(admin_client, experiment):
    table = SimpleUploadedFile("p.csv", b"text,audio,timings\nHello.,,\nBye.,b.wav,b.TextGrid\n")
    answer = admin_client.post(
        url("tasks_text", experiment), {"without_recordings": "on", "table": table}
    )
    assert b"p.csv, line 3: b.wav, b.TextGrid not uploaded" in answer.content
    assert not Phrase.objects.exists()


def test_a_motion_file_of_an_unknown_kind_is_refused(admin_client, experiment):
    condition = experiment.conditions.get(name="ground_truth")
    answer = admin_client.post(
        url("tasks_motion", experiment),
        {"key": "p1", "condition": condition.pk, "motion": SimpleUploadedFile("m.txt", b"1")},
    )
    assert answer.status_code == 200 and b"m.txt: a motion file is .bvh" in answer.content
    assert not ClipJob.objects.exists()


def test_conditions_get_a_model_and_checkpoint(admin_client, experiment):
    condition = experiment.conditions.get(name="ground_truth")
    data = {f"condition_{c.pk}": "recording" for c in experiment.conditions.all()}
    data[f"condition_{condition.pk}"] = "rnn_random_words:rnn.pt"
    assert admin_client.post(url("tasks_models", experiment), data).status_code == 302
    source = ConditionMotion.objects.get(condition=condition)
    assert (source.model_name, source.checkpoint) == ("rnn_random_words", "rnn.pt")
    data[f"condition_{condition.pk}"] = "rnn:../../etc/passwd"
    assert admin_client.post(url("tasks_models", experiment), data).status_code == 200


def test_only_a_failed_job_can_be_retried(admin_client, experiment):
    admin_client.post(
        url("tasks_text", experiment), {"without_recordings": "on", "phrases": "Yes."}
    )
    job = ClipJob.objects.first()
    admin_client.post(url("tasks_retry", experiment, job.pk))
    job.refresh_from_db()
    assert job.attempt == 1  # queued: not retried
    ClipJob.objects.filter(pk=job.pk).update(status="failed", error="boom")
    admin_client.post(url("tasks_retry", experiment, job.pk))
    job.refresh_from_db()
    assert (job.attempt, job.status, job.error) == (2, "queued", "")


def test_staff_without_permission_and_outsiders_are_refused(client, experiment, staff, outsider):
    client.force_login(outsider)
    assert client.get(url("experiment_tasks", experiment)).status_code == 302  # to the login
    client.force_login(staff)
    assert client.get(url("experiment_tasks", experiment)).status_code == 403


def test_the_wrong_method_and_a_bad_id(admin_client, experiment):
    assert admin_client.get(url("tasks_text", experiment)).status_code == 405
    assert (
        admin_client.get(reverse("admin:evaluation_experiment_tasks", args=[999])).status_code
        == 404
    )
    assert admin_client.post(url("tasks_retry", experiment, 999)).status_code == 404


def test_a_csv_gives_phrases_with_and_without_their_own_recording(
    admin_client, experiment, tmp_path
):
    from stimuli.pipeline import speak_phrase
    from synthesis.words.timing import Word, write_table

    spoken = speak_phrase("Good morning.", tmp_path / "own.wav")
    write_table(tmp_path / "own.tsv", [Word(*row) for row in spoken.timings])
    table = b"text,audio,timings\nHello there.,,\nGood morning.,own.wav,own.tsv\n"
    answer = admin_client.post(
        url("tasks_text", experiment),
        {
            "without_recordings": "on",
            "table": SimpleUploadedFile("p.csv", table),
            "files": [
                SimpleUploadedFile("own.wav", (tmp_path / "own.wav").read_bytes()),
                SimpleUploadedFile("own.tsv", (tmp_path / "own.tsv").read_bytes()),
            ],
        },
    )
    assert answer.status_code == 302, answer.content.decode()[:2000]
    own = Phrase.objects.get(text="Good morning.")
    assert [w for w, _, _ in own.timings] == ["good", "morning"]
    assert Phrase.objects.filter(text="Hello there.").exists()
    assert ClipJob.objects.count() == 4


def test_a_condition_that_has_not_chosen_starts_on_the_model_of_its_name(admin_client):
    from evaluation.models import Condition, Experiment

    experiment = Experiment.objects.create(slug="fresh", title="Fresh")
    for name in ("ground_truth", "rnn", "random_rnn", "encoder_decoder", "mine"):
        Condition.objects.create(experiment=experiment, name=name, role="system")
    page = admin_client.get(url("experiment_tasks", experiment)).content.decode()
    expected = {
        "ground_truth": "recording",  # the study's recording
        "rnn": "rnn:rnn.pt",  # the model of its name
        "random_rnn": "rnn_random_words:rnn.pt",  # the study's model of that condition
        "encoder_decoder": "encdec:encdec.pt",
        "mine": "recording",  # no model of its name
    }
    for condition in experiment.conditions.all():
        select = page.split(f'name="condition_{condition.pk}"', 1)[1].split("</select>", 1)[0]
        assert f'value="{expected[condition.name]}" selected' in select, condition.name


def test_text_and_the_choice_of_models_are_saved_in_one_post(admin_client, experiment):
    rnn = experiment.conditions.get(name="rnn")
    ConditionMotion.objects.filter(condition__experiment=experiment).update(model_name="")
    data = {f"condition_{c.pk}": "recording" for c in experiment.conditions.all()}
    data[f"condition_{rnn.pk}"] = "rnn:rnn.pt"
    answer = admin_client.post(
        url("tasks_text", experiment), {"without_recordings": "on", "phrases": "Yes.", **data}
    )
    assert answer.status_code == 302
    assert ConditionMotion.objects.get(condition=rnn).model_name == "rnn"
    assert list(ClipJob.objects.values_list("condition__name", flat=True)) == ["rnn"]


def test_a_refused_text_post_saves_no_choice_and_shows_the_one_sent(admin_client, experiment):
    rnn = experiment.conditions.get(name="rnn")
    data = {f"condition_{c.pk}": "recording" for c in experiment.conditions.all()}
    data[f"condition_{rnn.pk}"] = "rnn_random_words:rnn.pt"
    answer = admin_client.post(
        url("tasks_text", experiment), {"without_recordings": "on", "phrases": " ", **data}
    )
    assert answer.status_code == 200 and b"one per line" in answer.content
    assert ConditionMotion.objects.get(condition=rnn).model_name == "rnn"  # unchanged
    select = answer.content.decode().split(f'name="condition_{rnn.pk}"', 1)[1].split("</select>")[0]
    assert 'value="rnn_random_words:rnn.pt" selected' in select


def test_text_with_every_condition_on_the_recording_says_what_to_do(admin_client, experiment):
    data = {f"condition_{c.pk}": "recording" for c in experiment.conditions.all()}
    answer = admin_client.post(
        url("tasks_text", experiment), {"without_recordings": "on", "phrases": "Yes.", **data}
    )
    assert answer.status_code == 200
    assert (
        "choose a model (not the recording) for at least one condition" in answer.content.decode()
    )
    assert not ClipJob.objects.exists() and not Phrase.objects.exists()
    # and the choice sent, all recordings, was not saved either
    assert ConditionMotion.objects.filter(model_name="rnn").exists()
