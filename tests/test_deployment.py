"""The production profile: it refuses to start half-configured and passes check --deploy."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).parents[1]
# The checks read the database's engine, never connect: no server need be listening here.
POSTGRES = "postgres://postgres@127.0.0.1:5999/nowhere"
SECRET = "a-production-secret-0123456789-abcdefghijklmnopqrstuvwxyz-ABCDEFGHIJ"


def manage(*args: str, **env: str) -> subprocess.CompletedProcess:
    clean = {k: v for k, v in os.environ.items() if not k.startswith("DJANGO_")}
    return subprocess.run(
        [sys.executable, "manage.py", *args],
        cwd=ROOT,
        env={**clean, "DJANGO_SETTINGS_PROFILE": "production", **env},
        capture_output=True,
        text=True,
    )


@pytest.mark.slow  # over 1.5 s: not in make test-quick
def test_check_deploy_passes_with_no_warning_in_production():
    result = manage(
        "check", "--deploy", "--fail-level", "WARNING",
        DJANGO_SECRET_KEY=SECRET, DJANGO_ALLOWED_HOSTS="survey.example.org",
        DATABASE_URL=POSTGRES,
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    assert "no issues" in result.stdout


@pytest.mark.slow  # over 1.5 s: not in make test-quick
def test_check_deploy_warns_of_sqlite_in_production():
    result = manage(
        "check", "--deploy", "--fail-level", "WARNING",
        DJANGO_SECRET_KEY=SECRET, DJANGO_ALLOWED_HOSTS="survey.example.org", DATABASE_URL="",
    )  # fmt: skip
    assert result.returncode != 0
    assert "headmotion.W002" in result.stderr + result.stdout


@pytest.mark.parametrize(
    ("env", "named"),
    [
        ({"DJANGO_ALLOWED_HOSTS": "survey.example.org"}, "DJANGO_SECRET_KEY"),
        ({"DJANGO_SECRET_KEY": SECRET}, "DJANGO_ALLOWED_HOSTS"),
        (
            {"DJANGO_SECRET_KEY": SECRET, "DJANGO_ALLOWED_HOSTS": "x.org", "DJANGO_DEBUG": "1"},
            "DJANGO_DEBUG",
        ),
        ({"DJANGO_SETTINGS_PROFILE": "staging"}, "DJANGO_SETTINGS_PROFILE"),
    ],
)
def test_production_refuses_to_start_half_configured(env, named):
    result = manage("check", **env)
    assert result.returncode != 0
    assert named in result.stderr and "ImproperlyConfigured" in result.stderr


@pytest.mark.engine_independent  # a response header
def test_every_page_carries_the_content_security_policy(client, db):
    policy = client.get("/")["Content-Security-Policy"]
    assert "script-src 'self'" in policy and "frame-ancestors 'none'" in policy
    assert "unsafe-inline" not in policy


@pytest.mark.slow  # over 1.5 s: not in make test-quick
def test_check_deploy_passes_with_redis_tasks_and_s3_media():
    result = manage(
        "check", "--deploy", "--fail-level", "WARNING",
        DJANGO_SECRET_KEY=SECRET, DJANGO_ALLOWED_HOSTS="survey.example.org",
        DATABASE_URL=POSTGRES, REDIS_URL="redis://127.0.0.1:5998/0",
        TASKS_BACKEND="django_tasks_rq.RQBackend", HEADMOTION_MEDIA_STORAGE="s3",
        HEADMOTION_S3_BUCKET="survey-media",
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    assert "no issues" in result.stdout


@pytest.mark.slow  # over 1.5 s: not in make test-quick
def test_the_redis_task_queue_without_a_redis_address_is_an_error_that_says_what_to_set():
    result = manage(
        "check", "--deploy",
        DJANGO_SECRET_KEY=SECRET, DJANGO_ALLOWED_HOSTS="survey.example.org",
        DATABASE_URL=POSTGRES, REDIS_URL="", TASKS_BACKEND="django_tasks_rq.RQBackend",
    )  # fmt: skip
    assert result.returncode != 0
    assert "headmotion.E002" in result.stderr and "Set REDIS_URL" in result.stderr
    assert "Traceback" not in result.stderr


def test_s3_media_without_a_bucket_refuses_to_start_and_names_the_variable():
    result = manage(
        "check",
        DJANGO_SECRET_KEY=SECRET, DJANGO_ALLOWED_HOSTS="survey.example.org",
        DATABASE_URL=POSTGRES, HEADMOTION_MEDIA_STORAGE="s3",
    )  # fmt: skip
    assert result.returncode != 0 and "HEADMOTION_S3_BUCKET" in result.stderr
