"""Hostile or broken requests get a clear 4xx, one log line with a request id, and no 500."""

import logging

import pytest

from django.test import Client

from evaluation.models import Participant, Response, Stimulus
from tests.evaluation import http_client
from tests.evaluation.factories import ratings_post
from tests.evaluation.http_client import csrf_token, request_lines

LETTERS = ["A", "B", "C", "D"]


@pytest.fixture
def strict_client():
    return http_client.strict_client()


def test_a_range_header_with_thousands_of_digits_is_416_not_500(client, experiment, caplog):
    stimulus = Stimulus.objects.filter(phrase__experiment=experiment).first()
    with caplog.at_level(logging.WARNING, logger="evaluation.requests"):
        response = client.get(f"/m/{stimulus.token}.mp4", HTTP_RANGE="bytes=" + "9" * 5000 + "-")
    assert response.status_code == 416
    (line,) = request_lines(caplog)
    assert "status=416" in line and "m/<str:token>.<str:kind>" in line
    assert stimulus.token not in line


def test_a_huge_end_position_is_clamped_to_the_file(client, experiment, clips):
    stimulus = Stimulus.objects.filter(phrase__experiment=experiment).first()
    size = clips["mp4"].stat().st_size
    response = client.get(f"/m/{stimulus.token}.mp4", HTTP_RANGE="bytes=10-" + "9" * 5000)
    assert (
        response.status_code == 206 and response["Content-Range"] == f"bytes 10-{size - 1}/{size}"
    )


def test_a_form_body_django_cannot_decode_is_400(strict_client, experiment, caplog):
    url = experiment.get_absolute_url()
    token = csrf_token(strict_client, url)
    with caplog.at_level(logging.WARNING, logger="evaluation.requests"):
        response = strict_client.post(
            url,
            data=f"consent=on&csrfmiddlewaretoken={token}",
            content_type="application/x-www-form-urlencoded; charset=latin-1",
        )
    assert response.status_code == 400
    assert Participant.objects.count() == 0
    (line,) = request_lines(caplog)
    assert "status=400" in line and f"request={response['X-Request-ID']}" in line
    assert experiment.code not in line
    assert response["X-Request-ID"].encode() in response.content


def test_a_post_without_its_form_token_is_a_plain_403(strict_client, experiment, caplog):
    with caplog.at_level(logging.WARNING, logger="evaluation.requests"):
        response = strict_client.post(experiment.get_absolute_url(), {"consent": "on"})
    assert response.status_code == 403 and b"reload the page" in response.content
    assert any("status=403" in line for line in request_lines(caplog))


def test_an_unknown_url_posted_with_a_bad_body_is_404_not_500(strict_client, db):
    response = strict_client.post(
        "/no/such/page/",
        data="x=1",
        content_type="application/x-www-form-urlencoded; charset=latin-1",
    )
    assert response.status_code == 404


def test_a_consent_form_with_a_field_twice_is_refused(client, experiment):
    response = client.post(
        experiment.get_absolute_url(), "consent=on&consent=on",
        content_type="application/x-www-form-urlencoded",
    )  # fmt: skip
    assert response.status_code == 400 and b"consent more than once" in response.content
    assert Participant.objects.count() == 0


def test_a_page_with_a_duplicated_rating_field_is_refused(client, participant):
    data = ratings_post(LETTERS)
    body = "&".join(f"{k}={v}" for k, v in data.items()) + "&score_A=99"
    response = client.post(
        f"/p/{participant.code}/page/1/", body, content_type="application/x-www-form-urlencoded"
    )
    assert response.status_code == 400 and b"score_A more than once" in response.content
    assert Response.objects.count() == 0


def test_an_unhandled_exception_is_logged_with_its_request_id_and_no_path(
    client, experiment, caplog, monkeypatch
):
    def explode(*args, **kwargs):
        raise RuntimeError("boom")

    monkeypatch.setattr("evaluation.survey.views.remembered_participant", explode)
    broken = Client(raise_request_exception=False)
    with caplog.at_level(logging.WARNING, logger="evaluation.requests"):
        response = broken.get(experiment.get_absolute_url())
    assert response.status_code == 500 and b"Nothing you sent was stored" in response.content
    records = [r for r in caplog.records if r.name == "evaluation.requests"]
    assert any(
        r.exc_info and "unhandled exception in s/<str:code>/" in r.getMessage() for r in records
    )
    assert all(experiment.code not in r.getMessage() for r in records)
