"""The system checks of settings that must agree (config/checks.py): each fires when its settings
disagree, with its id and a hint, and stays quiet when they agree."""

import pytest

from django.core import checks
from django.test import override_settings

from config import checks as deployment

PRODUCTION = {"PRODUCTION": True, "SESSION_COOKIE_SECURE": True, "CSRF_COOKIE_SECURE": True}
POSTGRES = {"default": {"ENGINE": "django.db.backends.postgresql", "NAME": "x"}}
SQLITE = {"default": {"ENGINE": "django.db.backends.sqlite3", "NAME": "x"}}
RQ = {"default": {"BACKEND": "django_tasks_rq.RQBackend"}}
LOCMEM = {"default": {"BACKEND": "django.core.cache.backends.locmem.LocMemCache"}}
DB_CACHE = {"default": {"BACKEND": "django.core.cache.backends.db.DatabaseCache", "LOCATION": "t"}}
COUNTER_CACHE = {"rate_limits": {"BACKEND": "evaluation.lib.counters.CounterCache"}}
ON_DEFAULT = {"RATELIMIT_USE_CACHE": "default"}
REDIS_CACHE = {
    "default": {"BACKEND": "django.core.cache.backends.redis.RedisCache", "LOCATION": "redis://x"}
}


def ids(check) -> list[str]:
    found = check(None)
    assert all(message.hint for message in found)
    return [message.id for message in found]


@pytest.mark.parametrize(
    ("check", "bad", "good", "expected"),
    [
        (
            deployment.https_cookies_in_production,
            {**PRODUCTION, "SESSION_COOKIE_SECURE": False},
            PRODUCTION,
            "headmotion.E001",
        ),
        (
            deployment.https_cookies_in_production,
            {**PRODUCTION, "CSRF_COOKIE_SECURE": False},
            {"PRODUCTION": False, "CSRF_COOKIE_SECURE": False},
            "headmotion.E001",
        ),
        (
            deployment.redis_task_backend_has_a_url,
            {"TASKS": RQ, "REDIS_URL": "", "RQ_QUEUES": {}},
            {"TASKS": RQ, "REDIS_URL": "redis://127.0.0.1:6379/0"},
            "headmotion.E002",
        ),
        (
            deployment.redis_task_backend_has_a_url,
            {"TASKS": {"default": {"BACKEND": "some.RedisBackend"}}},
            {"TASKS": RQ, "RQ_QUEUES": {"default": {"URL": "redis://127.0.0.1:6379/0"}}},
            "headmotion.E002",
        ),
        (
            deployment.media_and_static_roots_apart,
            {"MEDIA_ROOT": "/srv/var/static/media", "STATIC_ROOT": "/srv/var/static"},
            {"MEDIA_ROOT": "/srv/var/media", "STATIC_ROOT": "/srv/var/static"},
            "headmotion.E003",
        ),
        (
            deployment.media_and_static_roots_apart,
            {"MEDIA_ROOT": "/srv/var", "STATIC_ROOT": "/srv/var/staticfiles"},
            {"MEDIA_ROOT": "/srv/var/media", "STATIC_ROOT": "/srv/var/mediafiles"},
            "headmotion.E003",
        ),
        (
            deployment.debug_not_open_to_any_host,
            {"DEBUG": True, "ALLOWED_HOSTS": ["*"]},
            {"DEBUG": True, "ALLOWED_HOSTS": ["localhost"]},
            "headmotion.E004",
        ),
        (
            deployment.clips_not_muted_in_production,
            {**PRODUCTION, "SURVEY_MUTE_CLIPS": True},
            {"PRODUCTION": False, "SURVEY_MUTE_CLIPS": True},
            "headmotion.W001",
        ),
        (
            deployment.production_database_is_postgresql,
            {**PRODUCTION, "DATABASES": SQLITE},
            {**PRODUCTION, "DATABASES": POSTGRES},
            "headmotion.W002",
        ),
        (
            deployment.rate_limits_counted_in_a_shared_cache,
            {"CACHES": LOCMEM, **ON_DEFAULT},
            {"CACHES": DB_CACHE, **ON_DEFAULT},
            "headmotion.E005",
        ),
        (
            deployment.rate_limits_counted_in_a_shared_cache,
            {"CACHES": LOCMEM, "RATELIMIT_USE_CACHE": "rate_limits"},  # no such cache
            {"CACHES": {**LOCMEM, **COUNTER_CACHE}, "RATELIMIT_USE_CACHE": "rate_limits"},
            "headmotion.E005",
        ),
        (
            deployment.rate_limits_counted_in_a_shared_cache,
            {"CACHES": LOCMEM, "PARTICIPANT_RATE_LIMIT": "600/m", **ON_DEFAULT},
            {"CACHES": REDIS_CACHE, **ON_DEFAULT},
            "headmotion.E005",
        ),
        (
            deployment.rate_limits_counted_in_a_shared_cache,
            {
                "CACHES": LOCMEM,
                "PARTICIPANT_RATE_LIMIT": None,
                "ENTRY_RATE_LIMIT": "1/s",
                **ON_DEFAULT,
            },
            {
                "CACHES": LOCMEM,
                "PARTICIPANT_RATE_LIMIT": None,
                "ENTRY_RATE_LIMIT": None,
                **ON_DEFAULT,
            },
            "headmotion.E005",
        ),
        (
            deployment.task_workers_elsewhere_share_the_media,
            {"TASKS": RQ, "MEDIA_STORAGE": "local"},
            {"TASKS": RQ, "MEDIA_STORAGE": "s3"},
            "headmotion.W003",
        ),
    ],
)
@pytest.mark.filterwarnings("ignore:Overriding setting DATABASES")
def test_each_check_fires_only_when_its_settings_disagree(check, bad, good, expected):
    with override_settings(**bad):
        assert ids(check) == [expected]
    with override_settings(**good):
        assert ids(check) == []


def test_the_checks_are_registered_and_quiet_in_development():
    messages = checks.run_checks()
    assert not [m for m in messages if m.id.startswith("headmotion.")]
    registered = {c.__name__ for c in checks.registry.registry.get_checks()}
    assert "production_database_is_postgresql" in registered


@pytest.mark.filterwarnings("ignore:Overriding setting DATABASES")
def test_warnings_and_errors_are_told_apart():
    with override_settings(**PRODUCTION, DATABASES=SQLITE, SURVEY_MUTE_CLIPS=True):
        levels = {m.id: m.level for m in checks.run_checks() if m.id.startswith("headmotion.")}
    assert levels == {"headmotion.W001": checks.WARNING, "headmotion.W002": checks.WARNING}
