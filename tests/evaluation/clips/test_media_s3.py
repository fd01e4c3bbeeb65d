"""Media in S3-compatible object storage (HEADMOTION_MEDIA_STORAGE=s3): an experiment imported
into a real S3 server (moto's, as a subprocess on a free port) is served through the survey's
own media URL, whole and by byte ranges, with the same neutral headers as from a folder."""

import secrets
import socket
import subprocess
import sys
import time
from io import StringIO
from pathlib import Path

import boto3
import pytest
from botocore.config import Config

from django.core.management import call_command

from evaluation.clips.attention_checks import add_check
from evaluation.models import Experiment, Stimulus
from tests.evaluation.factories import uneven_manifest_data, write_manifest
from tests.evaluation.survey.test_stimulus_media import NEUTRAL_HEADERS, body

pytestmark = pytest.mark.engine_independent  # the object storage; the database sets the scene

CREDENTIALS = {"aws_access_key_id": "test", "aws_secret_access_key": "test"}
REGION = "us-east-1"


def free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


@pytest.fixture(scope="module")
def s3_endpoint():
    """A moto S3 server on a free port of the loopback, stopped after the module."""
    port = free_port()
    server = subprocess.Popen(
        [str(Path(sys.executable).with_name("moto_server")), "-H", "127.0.0.1", "-p", str(port)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        deadline = time.monotonic() + 30
        while True:
            try:
                socket.create_connection(("127.0.0.1", port), timeout=1).close()
                break
            except OSError:
                if server.poll() is not None or time.monotonic() > deadline:
                    raise RuntimeError("moto_server did not start") from None
                time.sleep(0.1)
        yield f"http://127.0.0.1:{port}"
    finally:
        server.terminate()
        server.wait(timeout=10)


@pytest.fixture
def bucket(s3_endpoint, settings):
    """An empty bucket of its own, and the media storage pointed at it (as the settings do for
    HEADMOTION_MEDIA_STORAGE=s3)."""
    name = f"media-{secrets.token_hex(4)}"
    client = boto3.client("s3", endpoint_url=s3_endpoint, region_name=REGION, **CREDENTIALS)
    client.create_bucket(Bucket=name)
    settings.STORAGES = {
        **settings.STORAGES,
        "default": {
            "BACKEND": "storages.backends.s3.S3Storage",
            "OPTIONS": {
                "bucket_name": name,
                "endpoint_url": s3_endpoint,
                "region_name": REGION,
                "access_key": CREDENTIALS["aws_access_key_id"],
                "secret_key": CREDENTIALS["aws_secret_access_key"],
                "location": "survey",
                "default_acl": None,
                "file_overwrite": False,
            },
        },
    }
    return client, name


def stored_objects(client, name) -> dict[str, bytes]:
    listed = client.list_objects_v2(Bucket=name).get("Contents", [])
    return {o["Key"]: client.get_object(Bucket=name, Key=o["Key"])["Body"].read() for o in listed}


@pytest.fixture
def imported(db, bucket, tmp_path, clips, uneven, media_root):
    """An experiment imported from a manifest whose clips differ in size between conditions."""
    manifest = write_manifest(tmp_path, uneven_manifest_data(clips, uneven, phrase_count=2))
    call_command("import_experiment", str(manifest), "--open", stdout=StringIO())
    return Experiment.objects.get()


def test_the_import_writes_every_file_to_the_bucket_and_none_to_the_folder(
    imported, bucket, media_root
):
    client, name = bucket
    objects = stored_objects(client, name)
    stimuli = Stimulus.objects.filter(phrase__experiment=imported)
    expected = {f"survey/{f.name}" for s in stimuli for f in (s.mp4, s.webm, s.poster)}
    expected |= {f"survey/{p.audio.name}" for p in imported.phrases.all()}
    assert set(objects) == expected
    assert not media_root.exists() or not any(p.is_file() for p in media_root.rglob("*"))


def test_object_keys_are_tokens_and_name_no_condition_or_phrase(imported, bucket):
    client, name = bucket
    stimuli = Stimulus.objects.filter(phrase__experiment=imported).select_related("condition")
    words = {s.condition.name for s in stimuli} | {s.phrase.key for s in stimuli}
    words |= {part for word in list(words) for part in word.split("_")}
    for key in stored_objects(client, name):
        assert not any(word in key for word in words), key
    for stimulus in stimuli:
        assert stimulus.mp4.name == f"stimuli/{stimulus.token}.mp4"


def test_a_phrases_clips_are_one_size_in_the_bucket(imported, bucket):
    client, name = bucket
    objects = stored_objects(client, name)
    for phrase in imported.phrases.all():
        for kind in ("mp4", "webm", "poster"):
            sizes = {len(objects[f"survey/{getattr(s, kind).name}"]) for s in phrase.stimuli.all()}
            assert len(sizes) == 1, (phrase.key, kind, sizes)


@pytest.mark.parametrize("kind", ["mp4", "webm", "png"])
def test_the_survey_serves_a_clip_from_the_bucket_whole(client, imported, bucket, kind):
    client_s3, name = bucket
    stimulus = Stimulus.objects.filter(phrase__experiment=imported).first()
    stored = client_s3.get_object(Bucket=name, Key=f"survey/{stimulus.media_file(kind).name}")
    data = stored["Body"].read()
    response = client.get(f"/m/{stimulus.token}.{kind}")
    assert response.status_code == 200
    assert body(response) == data and response["Content-Length"] == str(len(data))
    assert {header.lower() for header in response.headers} <= NEUTRAL_HEADERS
    assert "ETag" not in response and "Last-Modified" not in response


def test_the_survey_serves_byte_ranges_from_the_bucket(client, imported, bucket):
    client_s3, name = bucket
    stimulus = Stimulus.objects.filter(phrase__experiment=imported).first()
    data = client_s3.get_object(Bucket=name, Key=f"survey/{stimulus.mp4.name}")["Body"].read()
    for header, first, last in [
        ("bytes=100-1099", 100, 1099),
        ("bytes=0-", 0, len(data) - 1),
        ("bytes=-500", len(data) - 500, len(data) - 1),
        (f"bytes={len(data) - 10}-{len(data) + 5000}", len(data) - 10, len(data) - 1),
    ]:
        response = client.get(f"/m/{stimulus.token}.mp4", HTTP_RANGE=header)
        assert response.status_code == 206, header
        assert response["Content-Range"] == f"bytes {first}-{last}/{len(data)}"
        assert body(response) == data[first : last + 1]
    past = client.get(f"/m/{stimulus.token}.mp4", HTTP_RANGE=f"bytes={len(data)}-")
    assert past.status_code == 416 and past["Content-Range"] == f"bytes */{len(data)}"


def test_an_object_missing_from_the_bucket_is_404_and_logged(client, imported, bucket, caplog):
    client_s3, name = bucket
    stimulus = Stimulus.objects.filter(phrase__experiment=imported).first()
    client_s3.delete_object(Bucket=name, Key=f"survey/{stimulus.webm.name}")
    assert client.get(f"/m/{stimulus.token}.webm").status_code == 404
    assert "stored file missing" in caplog.text


def test_an_attention_check_goes_to_the_bucket_and_is_served(client, imported, bucket, clips):
    client_s3, name = bucket
    check = add_check(imported, 20, {"mp4": clips["mp4"], "poster": clips["poster"]})
    assert stored_objects(client_s3, name)[f"survey/{check.mp4.name}"] == clips["mp4"].read_bytes()
    response = client.get(f"/m/{check.token}.mp4", HTTP_RANGE="bytes=10-19")
    assert response.status_code == 206 and body(response) == clips["mp4"].read_bytes()[10:20]


@pytest.mark.slow  # over 1.5 s: not in make test-quick
def test_replacing_an_experiment_deletes_its_old_objects(
    imported, bucket, tmp_path, clips, uneven, django_capture_on_commit_callbacks
):
    client, name = bucket
    before = set(stored_objects(client, name))
    (tmp_path / "again").mkdir()
    manifest = write_manifest(tmp_path / "again", uneven_manifest_data(clips, uneven, 2))
    with django_capture_on_commit_callbacks(execute=True):  # the old files go once committed
        call_command("import_experiment", str(manifest), "--replace", stdout=StringIO())
    after = set(stored_objects(client, name))
    assert after and not (before & after)


def test_a_storage_that_does_not_answer_is_503_and_logged(client, imported, settings, caplog):
    stimulus = Stimulus.objects.filter(phrase__experiment=imported).first()
    options = settings.STORAGES["default"]["OPTIONS"]
    unreachable = {
        **options,
        "endpoint_url": f"http://127.0.0.1:{free_port()}",  # nothing listens there
        "client_config": Config(retries={"max_attempts": 1}, connect_timeout=2),
    }
    settings.STORAGES = {
        **settings.STORAGES,
        "default": {**settings.STORAGES["default"], "OPTIONS": unreachable},
    }
    response = client.get(f"/m/{stimulus.token}.mp4")
    assert response.status_code == 503 and response["Retry-After"] == "30"
    assert "media storage failed" in caplog.text
