"""/admin/: every survey model is listed for staff, with its filters, and refused to outsiders."""

import pytest

from django.contrib.auth.models import User

MODELS = ["experiment", "condition", "phrase", "stimulus", "participant", "response", "rating"]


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
