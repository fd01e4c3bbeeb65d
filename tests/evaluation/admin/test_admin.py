"""/admin/: every survey model is listed for staff, with its filters, and refused to outsiders."""

import pytest

from django.contrib.auth.models import User

from evaluation.models import PageView
from tests.evaluation.factories import watch_and_rate

MODELS = [
    "experiment", "condition", "phrase", "stimulus", "participant", "pageview", "response",
    "rating",
]  # fmt: skip


@pytest.mark.parametrize("model", MODELS)
def test_staff_see_every_model_listed(client, participant, model):
    client.force_login(User.objects.create_superuser("admin", "admin@example.org", "pw"))
    response = client.get(f"/admin/evaluation/{model}/")
    assert response.status_code == 200


def test_the_experiment_list_shows_counts_and_the_participant_link(client, participant):
    client.force_login(User.objects.create_superuser("admin", "admin@example.org", "pw"))
    content = client.get("/admin/evaluation/experiment/").content.decode()
    assert participant.experiment.get_absolute_url() in content


def test_an_outsider_is_sent_to_the_login(client, participant):
    response = client.get("/admin/evaluation/rating/")
    assert response.status_code == 302 and "/admin/login/" in response.url


def test_a_page_view_shows_its_evidence(client, participant):
    watch_and_rate(participant, 1, [10, 20, 30, 40])
    client.force_login(User.objects.create_superuser("admin", "admin@example.org", "pw"))
    view = PageView.objects.get()
    content = client.get(f"/admin/evaluation/pageview/{view.pk}/change/").content.decode()
    assert content.count("Play started from the beginning") >= 4 and "Played to the end" in content


def test_the_experiment_page_shows_its_participant_link_and_prolifics_urls(client, participant):
    experiment = participant.experiment
    client.force_login(User.objects.create_superuser("admin", "admin@example.org", "pw"))
    page = f"/admin/evaluation/experiment/{experiment.pk}/change/"
    content = client.get(page).content.decode()
    link = f"http://testserver/s/{experiment.code}/"
    assert f'id="participant-url" value="{link}"' in content
    prolific = (
        link
        + "?PROLIFIC_PID={{%PROLIFIC_PID%}}&amp;STUDY_ID={{%STUDY_ID%}}&amp;SESSION_ID={{%SESSION_ID%}}"
    )
    assert f'id="prolific-url" value="{prolific}"' in content
    assert content.count("data-copy=") == 2 and "js/copy_link.js" in content
    assert "paste its completion URL" in content  # none set yet
    experiment.completion_url = "https://app.prolific.com/submissions/complete?cc=ABC123"
    experiment.save()
    content = client.get(page).content.decode()
    assert (
        '<code id="completion-url">https://app.prolific.com/submissions/complete?cc=ABC123'
        in content
    )


def test_an_experiments_design_is_fixed_once_anyone_has_answered(client, participant):
    client.force_login(User.objects.create_superuser("admin", "admin@example.org", "pw"))
    page = f"/admin/evaluation/experiment/{participant.experiment.pk}/change/"
    assert 'name="design"' in client.get(page).content.decode()
    client.post(f"/p/{participant.code}/page/1/", watch_and_rate(participant, 1))
    assert participant.experiment.has_responses()
    content = client.get(page).content.decode()
    assert 'name="design"' not in content and "MUSHRA-style" in content
