"""Request limits (docs/limits.md): a real page post fits by far; an over-limit body is a
logged 400 before any view runs, and nothing is stored."""

import logging
import string

import pytest

from django.conf import settings
from django.test import Client

from evaluation.models import Participant, Rating, Response
from tests.evaluation import http_client
from tests.evaluation.factories import ratings_post
from tests.evaluation.http_client import csrf_token, request_lines


@pytest.fixture
def strict_client():
    return http_client.strict_client()


def test_a_page_of_26_clips_fits_the_limits_by_a_wide_margin():
    post = ratings_post(list(string.ascii_uppercase), [100] * 26)
    post["csrfmiddlewaretoken"] = "x" * 64
    body = "&".join(f"{name}={value}" for name, value in post.items())
    assert len(post) * 10 <= settings.DATA_UPLOAD_MAX_NUMBER_FIELDS
    assert len(body) * 100 <= settings.DATA_UPLOAD_MAX_MEMORY_SIZE


def test_a_body_over_the_size_limit_is_400_and_logged(strict_client, experiment, caplog):
    url = experiment.get_absolute_url()
    token = csrf_token(strict_client, url)
    body = (
        f"consent=on&csrfmiddlewaretoken={token}&filler="
        + "x" * settings.DATA_UPLOAD_MAX_MEMORY_SIZE
    )
    with caplog.at_level(logging.WARNING, logger="evaluation.requests"):
        response = strict_client.post(url, body, content_type="application/x-www-form-urlencoded")
    assert response.status_code == 400
    assert not Participant.objects.exists()
    (line,) = request_lines(caplog)
    assert "status=400" in line and experiment.code not in line


def test_a_body_with_too_many_fields_is_400_and_logged(client, participant, caplog):
    fields = settings.DATA_UPLOAD_MAX_NUMBER_FIELDS + 1
    body = "&".join(f"f{i}=1" for i in range(fields))
    with caplog.at_level(logging.WARNING, logger="evaluation.requests"):
        response = Client(raise_request_exception=False).post(
            f"/p/{participant.code}/page/1/", body,
            content_type="application/x-www-form-urlencoded",
        )  # fmt: skip
    assert response.status_code == 400
    assert Response.objects.count() == 0 and Rating.objects.count() == 0
    assert any("status=400" in line for line in request_lines(caplog))
