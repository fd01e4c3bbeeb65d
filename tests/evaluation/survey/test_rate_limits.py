"""Participant rate limits (evaluation.survey.ratelimits): a participant's whole run, every request a
browser makes included, never meets them; a burst gets 429 with Retry-After and a plain page,
stores nothing and is logged; the counts are per participant (not per address), per address
only for the consent page, shared through the cache by every process, in the database
(evaluation.lib.counters) and in Redis."""

import os
import secrets
import socket
import subprocess
import sys
import time
import urllib.error
import urllib.request
from datetime import timedelta
from pathlib import Path

import pytest
import redis

from django.test import Client
from django.utils import timezone

from evaluation import actions
from evaluation.models import ClipEvent, PageView, Participant, Response
from evaluation.survey.ratelimits import address_behind_proxy
from tests.evaluation.factories import add_attention_check, build_experiment, ratings_post

PLAYS = 2  # every clip played twice: more than the survey asks
REDIS_URL = "redis://127.0.0.1:6379/13"
ROOT = Path(__file__).resolve().parents[3]


def browse_page(client, participant, position) -> list[int]:
    """What a browser sends for one phrase page: the page, each clip's poster and three range
    requests for its video, a play's start and end per play and the slider; then the record is
    moved back in time as if each play had lasted its clip (the test does not wait), and the
    page is submitted and the next one loaded. Returns every answer's status."""
    statuses = [client.get(participant.get_absolute_url()).status_code]
    base = f"/p/{participant.code}/page/{position}/clips"
    clips = participant.clips_at(position)
    seq = 0  # each play is 2 s long by the browser's clock
    for letter, clip in clips:
        statuses.append(client.get(f"/m/{clip.token}.png").status_code)
        for header in ("bytes=0-", "bytes=0-1023", "bytes=2048-"):
            statuses.append(client.get(f"/m/{clip.token}.mp4", HTTP_RANGE=header).status_code)
        for play in range(1, PLAYS + 1):
            for event in ("start", "end"):
                seq += 1
                fields = {"event": event, "play": play, "seq": seq, "client_ms": seq * 2000}
                reply = client.post(f"{base}/{letter}/", fields | {"covered_s": clip.duration_s})
                statuses.append(reply.status_code)
        seq += 1
        reply = client.post(f"{base}/{letter}/", {"event": "slider", "value": 40, "seq": seq})
        statuses.append(reply.status_code)
    backdate(participant, position)
    post = ratings_post([letter for letter, _ in clips], [40] * len(clips))
    statuses.append(client.post(f"/p/{participant.code}/page/{position}/", post).status_code)
    return statuses


def backdate(participant, position):
    """Move the page's record into the past: first shown long ago, each play its clip's length."""
    view = PageView.objects.get(participant=participant, position=position)
    view.first_shown_at = timezone.now() - timedelta(minutes=10)
    view.save(update_fields=["first_shown_at"])
    moment = view.first_shown_at
    for _, clip in participant.clips_at(position):
        events = ClipEvent.objects.filter(page_view=view, **clip.event_fields())
        for play in range(1, PLAYS + 1):
            events.filter(play=play, kind="start").update(at=moment)
            moment += timedelta(seconds=clip.duration_s + 0.2)
            events.filter(play=play, kind="end").update(at=moment)


@pytest.fixture
def study(db, clips):
    """The study's size: 9 phrases x 4 conditions, and an attention check (5 clips a page)."""
    experiment = build_experiment(clips, phrase_count=9)
    add_attention_check(experiment, clips)
    return experiment


def test_a_participants_whole_run_never_meets_the_default_limits(study, settings):
    assert (settings.PARTICIPANT_RATE_LIMIT, settings.ENTRY_RATE_LIMIT) == ("600/m", "300/m")
    client = Client()
    statuses = [client.get(f"/s/{study.code}/").status_code]
    reply = client.post(f"/s/{study.code}/", {"consent": "on"})
    statuses.append(reply.status_code)
    participant = Participant.objects.get()
    statuses.append(client.get(participant.get_absolute_url()).status_code)  # instructions
    statuses.append(client.post(f"/p/{participant.code}/start/").status_code)
    for position in range(1, participant.page_count + 1):
        statuses += browse_page(client, participant, position)
    statuses.append(client.get(participant.get_absolute_url()).status_code)  # the end
    participant.refresh_from_db()
    assert participant.is_complete and Response.objects.count() == 9
    assert 429 not in statuses
    # The whole run, every play twice, fits in one minute's allowance with room to spare, though
    # it came in seconds: a real one takes minutes (each page at least its clips' length).
    assert len(statuses) < 600 * 0.8, len(statuses)


@pytest.fixture
def participant_limit(settings):
    """A small limit per hour (an hour's window: no boundary falls inside a test)."""
    settings.PARTICIPANT_RATE_LIMIT = "20/h"
    return 20


def test_a_burst_gets_429_with_retry_after_a_page_and_a_log_line(
    client, participant, participant_limit, caplog
):
    for _ in range(participant_limit):
        assert client.get(participant.get_absolute_url()).status_code == 200
    refused = client.get(participant.get_absolute_url())
    assert refused.status_code == 429
    assert 1 <= int(refused["Retry-After"]) <= 3600
    assert b"Too many requests" in refused.content and b"answers so far are kept" in refused.content
    assert "rate limit participant: over 20/h" in caplog.text
    assert participant.code not in caplog.text


def test_a_refused_submit_stores_nothing(client, participant, participant_limit):
    for _ in range(participant_limit):
        client.get(participant.get_absolute_url())
    letters = [letter for letter, _ in participant.clips_at(1)]
    reply = client.post(f"/p/{participant.code}/page/1/", ratings_post(letters))
    assert reply.status_code == 429 and Response.objects.count() == 0


def test_other_participants_behind_the_same_address_are_not_limited(
    experiment, participant, participant_limit
):
    first, second = Client(REMOTE_ADDR="203.0.113.7"), Client(REMOTE_ADDR="203.0.113.7")
    for _ in range(participant_limit + 1):
        first.get(participant.get_absolute_url())
    assert first.get(participant.get_absolute_url()).status_code == 429
    other = actions.enrol(experiment, {}, "pytest")
    assert second.get(other.get_absolute_url()).status_code == 200


def test_the_consent_page_is_limited_per_address(experiment, settings):
    settings.ENTRY_RATE_LIMIT = "5/h"
    lab = Client(REMOTE_ADDR="203.0.113.8")
    assert [lab.get(f"/s/{experiment.code}/").status_code for _ in range(6)] == [200] * 5 + [429]
    assert Client(REMOTE_ADDR="203.0.113.9").get(f"/s/{experiment.code}/").status_code == 200


def test_media_are_limited_per_browser_session(client, participant, settings):
    settings.PARTICIPANT_RATE_LIMIT = "5/h"
    client.get(f"/s/{participant.experiment.code}/")  # a session, as the consent page makes
    token = participant.clips_at(1)[0][1].token
    answers = [client.get(f"/m/{token}.png").status_code for _ in range(6)]
    assert answers == [200] * 5 + [429]
    other = Client()
    other.get(f"/s/{participant.experiment.code}/")
    assert other.get(f"/m/{token}.png").status_code == 200


def test_off_switches_the_limits_off(client, participant, settings):
    settings.PARTICIPANT_RATE_LIMIT = None
    assert {client.get(participant.get_absolute_url()).status_code for _ in range(30)} == {200}


def test_a_cache_that_cannot_be_reached_lets_requests_through_and_is_logged(
    client, participant, participant_limit, settings, caplog
):
    settings.CACHES = {
        "default": {
            "BACKEND": "django.core.cache.backends.redis.RedisCache",
            "LOCATION": "redis://127.0.0.1:9/0",  # the discard port: nothing listens
        }
    }
    settings.RATELIMIT_USE_CACHE = "default"
    answers = {client.get(participant.get_absolute_url()).status_code for _ in range(25)}
    assert answers == {200}
    assert "the cache could not be read; request let through" in caplog.text


def test_the_limit_counts_in_redis_when_redis_is_the_cache(
    client, participant, participant_limit, settings
):
    connection = redis.Redis.from_url(REDIS_URL)
    try:
        connection.ping()
    except redis.ConnectionError:
        pytest.skip("no Redis at 127.0.0.1:6379")
    prefix = f"test-{secrets.token_hex(4)}"
    settings.CACHES = {
        "default": {
            "BACKEND": "django.core.cache.backends.redis.RedisCache",
            "LOCATION": REDIS_URL,
            "KEY_PREFIX": prefix,
        }
    }
    settings.RATELIMIT_USE_CACHE = "default"  # as config.settings sets it with REDIS_URL
    try:
        answers = [client.get(participant.get_absolute_url()).status_code for _ in range(21)]
        assert answers == [200] * 20 + [429]
        assert list(connection.scan_iter(match=f"{prefix}:*"))  # counted there
    finally:
        keys = list(connection.scan_iter(match=f"{prefix}:*"))
        if keys:
            connection.delete(*keys)


@pytest.mark.parametrize(
    ("forwarded", "address"),
    [
        ("198.51.100.1", "198.51.100.1"),
        ("10.9.9.9, 198.51.100.2", "198.51.100.2"),
        ("", "127.0.0.1"),
    ],
)
def test_behind_a_proxy_the_address_is_the_one_the_proxy_appended(rf, forwarded, address):
    request = rf.get("/", HTTP_X_FORWARDED_FOR=forwarded, REMOTE_ADDR="127.0.0.1")
    assert address_behind_proxy(request) == address


def database_url(settings) -> str:
    """The test database as DATABASE_URL, for the servers started as subprocesses."""
    database = settings.DATABASES["default"]
    if database["ENGINE"].endswith("sqlite3"):
        return f"sqlite:///{database['NAME']}"
    user, host, port = database["USER"], database["HOST"] or "127.0.0.1", database["PORT"] or 5432
    return f"postgres://{user}@{host}:{port}/{database['NAME']}"


def start_gunicorn(port: int, env: dict) -> subprocess.Popen:
    command = [sys.executable, "-m", "gunicorn", "config.wsgi:application", "--workers", "1"]
    return subprocess.Popen(
        [*command, "--bind", f"127.0.0.1:{port}"],
        cwd=ROOT,
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )


def status_of(url: str) -> int:
    try:
        with urllib.request.urlopen(url, timeout=30) as reply:
            return reply.status
    except urllib.error.HTTPError as error:
        return error.code


@pytest.mark.slow
def test_the_limit_holds_across_two_server_processes(transactional_db, clips, settings, tmp_path):
    experiment = build_experiment(clips, phrase_count=1)
    participant = actions.enrol(experiment, {}, "pytest")
    ports = [free_port(), free_port()]
    env = {
        **os.environ,
        "DATABASE_URL": database_url(settings),
        "HEADMOTION_PARTICIPANT_RATE_LIMIT": "10/h",
        "HEADMOTION_MEDIA_ROOT": str(settings.MEDIA_ROOT),
        "DJANGO_ALLOWED_HOSTS": "127.0.0.1",
    }
    env.pop("REDIS_URL", None)  # the database cache, the default
    servers = [start_gunicorn(port, env) for port in ports]
    try:
        for port, server in zip(ports, servers, strict=True):
            wait_for_port(port, server)
        urls = [f"http://127.0.0.1:{port}{participant.get_absolute_url()}" for port in ports]
        answers = [status_of(urls[i % 2]) for i in range(12)]  # alternating between the two
    finally:
        for server in servers:
            server.terminate()
            server.wait(timeout=30)
    assert answers == [200] * 10 + [429, 429]


def free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def wait_for_port(port: int, server: subprocess.Popen, timeout_s: float = 60) -> None:
    deadline = time.monotonic() + timeout_s
    while True:
        try:
            socket.create_connection(("127.0.0.1", port), timeout=1).close()
            return
        except OSError:
            assert server.poll() is None, "gunicorn exited"
            assert time.monotonic() < deadline, "gunicorn did not start"
            time.sleep(0.2)
