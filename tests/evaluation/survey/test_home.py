"""The front page at ``/``."""

import pytest

from django.urls import reverse


@pytest.mark.django_db
def test_it_says_what_the_server_is_and_where_researchers_go(client):
    response = client.get(reverse("evaluation:home"))
    assert response.status_code == 200
    assert b"open the link you were given" in response.content
    assert reverse("admin:index").encode() in response.content


@pytest.mark.django_db
def test_it_refuses_a_post(client):
    assert client.post(reverse("evaluation:home")).status_code == 405
