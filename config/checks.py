"""System checks for settings that must agree (``manage.py check``; docs/configuration.md).

Each has an id ``headmotion.E…`` (the server should not run so) or ``headmotion.W…`` (it runs,
but not as documented) and a hint that says what to set. None of them touches the database.
"""

from pathlib import Path

from django.conf import settings
from django.core.checks import Error, Warning, register

SQLITE = "django.db.backends.sqlite3"


def _inside(inner: Path, outer: Path) -> bool:
    inner, outer = Path(inner).resolve(), Path(outer).resolve()
    return inner == outer or outer in inner.parents


@register()
def https_cookies_in_production(app_configs, **kwargs):
    if not getattr(settings, "PRODUCTION", False):
        return []
    if settings.SESSION_COOKIE_SECURE and settings.CSRF_COOKIE_SECURE:
        return []
    return [
        Error(
            "The production profile sends session or CSRF cookies over plain HTTP.",
            hint="Set SESSION_COOKIE_SECURE and CSRF_COOKIE_SECURE to True (the production "
            "profile does so; something overrode them).",
            id="headmotion.E001",
        )
    ]


NOT_SHARED_CACHES = (
    "django.core.cache.backends.locmem.LocMemCache",
    "django.core.cache.backends.dummy.DummyCache",
    "django.core.cache.backends.filebased.FileBasedCache",
)


def _redis_backends() -> list[str]:
    backends = getattr(settings, "TASKS", {}).values()
    return [b["BACKEND"] for b in backends if "redis" in b["BACKEND"].lower() or
            "_rq" in b["BACKEND"].lower()]  # fmt: skip


@register()
def redis_task_backend_has_a_url(app_configs, **kwargs):
    redis = _redis_backends()
    if not redis:
        return []
    queues = getattr(settings, "RQ_QUEUES", {}) or {}
    if getattr(settings, "REDIS_URL", "") or any(
        q.get("URL") or q.get("HOST") for q in queues.values()
    ):
        return []
    return [
        Error(
            f"The task backend {redis[0]} needs Redis, but no Redis address is set.",
            hint="Set REDIS_URL (or RQ_QUEUES with a URL), e.g. redis://127.0.0.1:6379/0, or "
            "TASKS_BACKEND=django_tasks_db.DatabaseBackend for the database queue.",
            id="headmotion.E002",
        )
    ]


@register()
def rate_limits_counted_in_a_shared_cache(app_configs, **kwargs):
    if settings.PARTICIPANT_RATE_LIMIT is None and settings.ENTRY_RATE_LIMIT is None:
        return []
    alias = settings.RATELIMIT_USE_CACHE
    backend = settings.CACHES.get(alias, {}).get("BACKEND", f"no cache (CACHES has no {alias!r})")
    if alias in settings.CACHES and backend not in NOT_SHARED_CACHES:
        return []
    return [
        Error(
            f"The participant rate limits count in {backend}, which the gunicorn workers do not "
            "share (or which counts nothing): each worker would allow the whole limit.",
            hint="Leave CACHES as config.settings sets it (Redis with REDIS_URL, else the "
            "database), or set HEADMOTION_PARTICIPANT_RATE_LIMIT=off and "
            "HEADMOTION_ENTRY_RATE_LIMIT=off.",
            id="headmotion.E005",
        )
    ]


@register()
def task_workers_elsewhere_share_the_media(app_configs, **kwargs):
    if not _redis_backends() or getattr(settings, "MEDIA_STORAGE", "local") != "local":
        return []
    return [
        Warning(
            "Tasks go to Redis workers, which may run on other machines, but media are stored "
            f"in a local folder ({settings.MEDIA_ROOT}): clips a worker renders there are not "
            "seen by web servers on other machines.",
            hint="Set HEADMOTION_MEDIA_STORAGE=s3 (and HEADMOTION_S3_BUCKET), or make "
            "HEADMOTION_MEDIA_ROOT a folder that every machine mounts.",
            id="headmotion.W003",
        )
    ]


@register()
def media_and_static_roots_apart(app_configs, **kwargs):
    media, static = settings.MEDIA_ROOT, settings.STATIC_ROOT
    if not media or not static:
        return []
    if not (_inside(media, static) or _inside(static, media)):
        return []
    return [
        Error(
            f"MEDIA_ROOT ({media}) and STATIC_ROOT ({static}) overlap: collectstatic would serve "
            "stored stimuli as public static files, or overwrite them.",
            hint="Point HEADMOTION_MEDIA_ROOT at a folder outside STATIC_ROOT (the default is "
            "var/media beside var/staticfiles).",
            id="headmotion.E003",
        )
    ]


@register()
def debug_not_open_to_any_host(app_configs, **kwargs):
    if not (settings.DEBUG and "*" in settings.ALLOWED_HOSTS):
        return []
    return [
        Error(
            "DEBUG is on and ALLOWED_HOSTS admits any host: anyone who reaches the server sees "
            "debug pages with the settings and stack traces.",
            hint="Turn DJANGO_DEBUG off, or list the hosts in DJANGO_ALLOWED_HOSTS.",
            id="headmotion.E004",
        )
    ]


@register()
def clips_not_muted_in_production(app_configs, **kwargs):
    if not (getattr(settings, "PRODUCTION", False) and settings.SURVEY_MUTE_CLIPS):
        return []
    return [
        Warning(
            "SURVEY_MUTE_CLIPS is on in production: participants would rate the clips without "
            "their speech.",
            hint="Unset SURVEY_MUTE_CLIPS; it is for the headless browser tests.",
            id="headmotion.W001",
        )
    ]


@register()
def production_database_is_postgresql(app_configs, **kwargs):
    if not getattr(settings, "PRODUCTION", False):
        return []
    if settings.DATABASES["default"]["ENGINE"] != SQLITE:
        return []
    return [
        Warning(
            "The production profile runs on SQLite; the documented production database is "
            "PostgreSQL (several gunicorn workers write at once).",
            hint="Set DATABASE_URL, e.g. postgres://user:password@db-host:5432/headmotion.",
            id="headmotion.W002",
        )
    ]


@register()
def real_viewing_clock_in_production(app_configs, **kwargs):
    scale = getattr(settings, "SURVEY_VIEWING_CLOCK_SCALE", 1.0)
    if not getattr(settings, "PRODUCTION", False) or scale == 1.0:
        return []
    return [
        Error(
            f"HEADMOTION_VIEWING_CLOCK_SCALE is {scale:g} in production: the server would count "
            "a clip as watched after a fraction of its length.",
            hint="Unset HEADMOTION_VIEWING_CLOCK_SCALE; it is for bench/load and the fault tests.",
            id="headmotion.E006",
        )
    ]
