"""Typing text on the clip tasks page (evaluation.admin.clip_pages.submit_text) is clear about
every condition: a recording condition, which typed text gives no clip, is named before anything
is queued and after; the same text typed again is refused, naming the phrase it already is."""

import pytest

from django.contrib.auth.models import Permission
from django.urls import reverse

from evaluation.models import ClipJob, Phrase
from tests.evaluation.clips.tasks.helpers import experiment_with_models

pytestmark = pytest.mark.django_db


@pytest.fixture
def experiment():
    return experiment_with_models()  # rnn, encoder_decoder and ground_truth (the recording)


@pytest.fixture
def researcher(client, staff, experiment):
    experiment.owner = staff
    experiment.save(update_fields=["owner"])
    staff.user_permissions.add(Permission.objects.get(codename="change_experiment"))
    client.force_login(staff)
    return client


def post(client, experiment, data):
    return client.post(reverse("admin:evaluation_tasks_text", args=[experiment.pk]), data)


def test_it_names_the_recording_condition_before_queuing_anything(researcher, experiment):
    answer = post(researcher, experiment, {"phrases": "Yes, fine."})
    content = " ".join(answer.content.decode().split())
    assert answer.status_code == 200
    assert (
        "No clip is made from typed text for ground_truth: its motion is the recording" in content
    )
    assert "make the other conditions&#x27; clips anyway" in content
    assert not ClipJob.objects.exists() and not Phrase.objects.exists()


def test_going_on_queues_the_others_and_names_the_one_without_a_clip(
    researcher, experiment, django_capture_on_commit_callbacks
):
    with django_capture_on_commit_callbacks(execute=True):
        answer = post(researcher, experiment, {"phrases": "Yes.\nNo.", "without_recordings": "on"})
    assert answer.status_code == 302
    assert sorted(ClipJob.objects.values_list("condition__name", flat=True)) == [
        "encoder_decoder", "encoder_decoder", "rnn", "rnn",
    ]  # fmt: skip
    page = " ".join(researcher.get(answer.url).content.decode().split())
    assert "4 clip tasks queued." in page
    assert "No clip is made from typed text for ground_truth" in page


def test_the_same_text_again_names_the_existing_phrase_and_makes_nothing(researcher, experiment):
    post(researcher, experiment, {"phrases": "Yes, fine.", "without_recordings": "on"})
    (phrase,) = Phrase.objects.all()
    jobs = ClipJob.objects.count()
    answer = post(
        researcher,
        experiment,
        {"phrases": "Other words.\n yes,  FINE. ", "without_recordings": "on"},
    )
    content = answer.content.decode()
    assert answer.status_code == 200
    assert f"line 2: &#x27;yes,  FINE.&#x27; is phrase &#x27;{phrase.key}&#x27; already" in content
    assert Phrase.objects.count() == 1 and ClipJob.objects.count() == jobs


def test_a_line_repeated_in_one_post_is_refused(researcher, experiment):
    answer = post(researcher, experiment, {"phrases": "Yes.\nYes.", "without_recordings": "on"})
    assert "line 2: the same text as line 1" in answer.content.decode()
    assert not Phrase.objects.exists()


def test_an_outsider_is_refused(client, outsider, experiment):
    client.force_login(outsider)
    answer = post(client, experiment, {"phrases": "Yes.", "without_recordings": "on"})
    assert answer.status_code == 302 and "/admin/login/" in answer.url
    assert not Phrase.objects.exists()


def test_another_researcher_gets_404(client, other_researcher, experiment):
    client.force_login(other_researcher)
    answer = post(client, experiment, {"phrases": "Yes.", "without_recordings": "on"})
    assert answer.status_code == 404 and not Phrase.objects.exists()
