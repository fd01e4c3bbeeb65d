"""/m/<token>.<kind>: clips and posters, with byte ranges and neutral headers."""

import pytest

from django.contrib.auth.models import User

from evaluation.models import Experiment, Stimulus

pytestmark = pytest.mark.engine_independent  # bytes and headers; the database sets the scene

NEUTRAL_HEADERS = {
    "content-type", "content-length", "accept-ranges", "cache-control", "content-range",
    "x-content-type-options", "referrer-policy", "cross-origin-opener-policy", "x-frame-options",
    "vary",
}  # fmt: skip


@pytest.fixture
def stimulus(experiment):
    return Stimulus.objects.filter(phrase__experiment=experiment).first()


def body(response):
    return b"".join(response.streaming_content)


def test_it_serves_the_whole_clip_with_only_neutral_headers(client, stimulus, clips):
    response = client.get(f"/m/{stimulus.token}.mp4")
    assert response.status_code == 200 and response["Content-Type"] == "video/mp4"
    assert body(response) == clips["mp4"].read_bytes()
    assert response["Accept-Ranges"] == "bytes"
    assert {name.lower() for name in response.headers} <= NEUTRAL_HEADERS
    assert "Content-Disposition" not in response


def test_it_answers_a_range_request_with_206(client, stimulus, clips):
    data = clips["webm"].read_bytes()
    response = client.get(f"/m/{stimulus.token}.webm", HTTP_RANGE="bytes=100-1099")
    assert response.status_code == 206
    assert response["Content-Range"] == f"bytes 100-1099/{len(data)}"
    assert response["Content-Length"] == "1000" and body(response) == data[100:1100]


def test_an_open_ended_range_runs_to_the_end(client, stimulus, clips):
    data = clips["mp4"].read_bytes()
    response = client.get(f"/m/{stimulus.token}.mp4", HTTP_RANGE="bytes=0-")
    assert response.status_code == 206 and body(response) == data


def test_a_range_past_the_end_is_416(client, stimulus, clips):
    response = client.get(f"/m/{stimulus.token}.mp4", HTTP_RANGE="bytes=999999999-")
    assert response.status_code == 416
    assert response["Content-Range"] == f"bytes */{clips['mp4'].stat().st_size}"


def test_it_serves_the_poster(client, stimulus):
    response = client.get(f"/m/{stimulus.token}.png")
    assert response.status_code == 200 and body(response).startswith(b"\x89PNG")


@pytest.mark.parametrize("status", ["draft", "closed"])
def test_media_of_an_experiment_that_is_not_open_is_hidden_from_outsiders(client, stimulus, status):
    Experiment.objects.filter(pk=stimulus.phrase.experiment_id).update(status=status)
    assert client.get(f"/m/{stimulus.token}.mp4").status_code == 404
    client.force_login(User.objects.create_user("researcher", is_staff=True))
    assert client.get(f"/m/{stimulus.token}.mp4").status_code == 200


@pytest.mark.parametrize("path", ["/m/unknown-token.mp4", "STIMULUS.ogg"])
def test_a_bad_token_or_kind_is_404(client, stimulus, path):
    assert client.get(path.replace("STIMULUS", f"/m/{stimulus.token}")).status_code == 404


def test_a_missing_webm_is_404(client, stimulus):
    Stimulus.objects.filter(pk=stimulus.pk).update(webm="")
    assert client.get(f"/m/{stimulus.token}.webm").status_code == 404


def test_the_wrong_method_is_405(client, stimulus):
    assert client.post(f"/m/{stimulus.token}.mp4").status_code == 405
