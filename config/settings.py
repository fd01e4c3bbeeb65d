"""Django settings, read from the environment (see docs/configuration.md)."""

from datetime import timedelta
from pathlib import Path

import dj_database_url
from csp.constants import NONE, SELF

from django.core.exceptions import ImproperlyConfigured

from config.env import env_bool, env_choice, env_float, env_int, env_list, env_rate, env_str
from synthesis import paths

BASE_DIR = Path(__file__).resolve().parent.parent
# Relative to the project, whatever the working folder (synthesis.paths owns the default).
VAR_DIR = BASE_DIR / paths.var_dir()

# "production" refuses to start without a secret key and allowed hosts of its own and turns on
# HTTPS-only cookies, HSTS and the redirect to HTTPS (docs/deployment.md).
PROFILE = env_choice("DJANGO_SETTINGS_PROFILE", ("development", "production"), "development")
PRODUCTION = PROFILE == "production"

DEBUG = env_bool("DJANGO_DEBUG", False)
if PRODUCTION:
    SECRET_KEY = env_str("DJANGO_SECRET_KEY")  # no default: ImproperlyConfigured names it
    ALLOWED_HOSTS = env_list("DJANGO_ALLOWED_HOSTS", [])
    if not ALLOWED_HOSTS:
        raise ImproperlyConfigured("Set DJANGO_ALLOWED_HOSTS (comma-separated) in production.")
    if DEBUG:
        raise ImproperlyConfigured("DJANGO_DEBUG must be off in production.")
else:
    # Only good for local runs; production refuses to start without DJANGO_SECRET_KEY.
    SECRET_KEY = env_str(
        "DJANGO_SECRET_KEY", "insecure-local-development-key-change-me-0123456789abcdefghijklmnop"
    )
    ALLOWED_HOSTS = env_list("DJANGO_ALLOWED_HOSTS", ["127.0.0.1", "localhost", "testserver"])

INSTALLED_APPS = [
    "django.contrib.admin",
    "django.contrib.auth",
    "django.contrib.contenttypes",
    "django.contrib.sessions",
    "django.contrib.messages",
    "django.contrib.staticfiles",
    "csp",
    # Before django_tasks_db and django_rq: its db_worker and rqworker commands (the libraries'
    # own, with a heartbeat; evaluation.clips.heartbeat) are the ones manage.py runs.
    "evaluation",
    "django_tasks",
    "django_tasks_db",
    "django_rq",  # manage.py rqworker, for the Redis task queue (TASKS_BACKEND)
    "django_tasks_rq",
    "django_ratelimit",  # its own checks of the cache (see SILENCED_SYSTEM_CHECKS)
    "config.apps.DeploymentConfig",  # the settings' own system checks (config/checks.py)
    "axes",  # admin login throttling
]

MIDDLEWARE = [
    "evaluation.lib.middleware.RequestLogMiddleware",
    "evaluation.lib.middleware.RejectNulBytesMiddleware",  # after the log, so a refusal is logged
    "django.middleware.security.SecurityMiddleware",
    "csp.middleware.CSPMiddleware",
    "whitenoise.middleware.WhiteNoiseMiddleware",  # the survey's CSS and JS, from STATIC_ROOT
    "django.contrib.sessions.middleware.SessionMiddleware",
    "django.middleware.common.CommonMiddleware",
    "django.middleware.csrf.CsrfViewMiddleware",
    "django.contrib.auth.middleware.AuthenticationMiddleware",
    "django.contrib.messages.middleware.MessageMiddleware",
    "django.middleware.clickjacking.XFrameOptionsMiddleware",
    "axes.middleware.AxesMiddleware",  # last, as django-axes asks: answers a locked-out login
]

ROOT_URLCONF = "config.urls"
WSGI_APPLICATION = "config.wsgi.application"

TEMPLATES = [
    {
        "BACKEND": "django.template.backends.django.DjangoTemplates",
        "DIRS": [BASE_DIR / "templates"],
        "APP_DIRS": True,
        "OPTIONS": {
            "context_processors": [
                "django.template.context_processors.request",
                "django.contrib.auth.context_processors.auth",
                "django.contrib.messages.context_processors.messages",
            ],
        },
    },
]

# SQLite in WAL mode by default; PostgreSQL (or any database) when DATABASE_URL says so.
# An empty DATABASE_URL counts as unset (dj_database_url.config would give an empty dict).
DATABASES = {
    "default": dj_database_url.parse(
        env_str("DATABASE_URL", "") or f"sqlite:///{VAR_DIR / 'db.sqlite3'}",
        # Kept for 10 minutes: opening a connection per request was about a fifth of the server's
        # samples in a profile of a closed-loop SQLite run (docs/load.md).
        conn_max_age=env_int("DATABASE_CONN_MAX_AGE", 600),
        # A kept connection (DATABASE_CONN_MAX_AGE > 0) is tested before a request uses it, so
        # one that a database restart killed is replaced instead of failing that request
        # (tests/load/test_faults.py restarts PostgreSQL under load).
        conn_health_checks=True,
    )
}
if DATABASES["default"]["ENGINE"] == "django.db.backends.sqlite3":
    DATABASES["default"].setdefault("OPTIONS", {})
    DATABASES["default"]["OPTIONS"].update(
        {
            "init_command": "PRAGMA journal_mode=WAL; PRAGMA synchronous=NORMAL;",
            "transaction_mode": "IMMEDIATE",
            "timeout": 20,
        }
    )
    # Tests on a file, not in memory: an in-memory database shared between threads locks whole
    # tables and fails at once ("database table is locked"), so the concurrency tests and the
    # live server of the browser tests need a file, where the timeout above applies.
    DATABASES["default"].setdefault("TEST", {"NAME": str(VAR_DIR / "test-db.sqlite3")})
    VAR_DIR.mkdir(parents=True, exist_ok=True)  # SQLite makes its file, not the folder

# The survey's hottest lookups compiled to SQL once per process (evaluation.lib.compiled gives
# the figures: a clip report's server CPU about halved). Off: the plain ORM queries, the way back
# should a Django upgrade change the internals it rebuilds.
COMPILED_QUERIES = env_bool("HEADMOTION_COMPILED_QUERIES", True)

DEFAULT_AUTO_FIELD = "django.db.models.BigAutoField"

# Sessions in the database, as Django's default, but a database outage while saving one answers
# 500 rather than 400 (evaluation/lib/sessions.py says why).
SESSION_ENGINE = "evaluation.lib.sessions"

# Admin login throttled (django-axes): the sixth wrong password for one username from one address
# locks that pair out for 15 minutes (a right password too) and answers 429; a success resets the
# count. Failures are rows in the database (axes' own tables), so every gunicorn worker sees them.
AUTHENTICATION_BACKENDS = [
    "axes.backends.AxesStandaloneBackend",  # first: refuses a locked-out pair before any check
    "django.contrib.auth.backends.ModelBackend",
]
AXES_FAILURE_LIMIT = env_int("AXES_FAILURE_LIMIT", 5, minimum=1)
AXES_COOLOFF_TIME = timedelta(minutes=env_int("AXES_COOLOFF_MINUTES", 15, minimum=1))
AXES_LOCKOUT_PARAMETERS = [["username", "ip_address"]]
AXES_RESET_ON_SUCCESS = True
BEHIND_PROXY = env_bool("DJANGO_BEHIND_PROXY", False)
if BEHIND_PROXY:  # the client's address from the proxy's header
    AXES_IPWARE_PROXY_COUNT = 1
    AXES_IPWARE_META_PRECEDENCE_ORDER = ["HTTP_X_FORWARDED_FOR", "REMOTE_ADDR"]
    # The participants' rate limits too: the address the proxy appended (evaluation.survey.ratelimits)
    RATELIMIT_IP_META_KEY = "evaluation.survey.ratelimits.address_behind_proxy"

AUTH_PASSWORD_VALIDATORS = [
    {"NAME": "django.contrib.auth.password_validation.MinimumLengthValidator"},
]

LANGUAGE_CODE = "en-gb"
TIME_ZONE = "UTC"
USE_I18N = True
USE_TZ = True

STATIC_URL = "static/"
STATICFILES_DIRS = [BASE_DIR / "static"]
STATIC_ROOT = VAR_DIR / "staticfiles"

MEDIA_URL = "media/"
MEDIA_ROOT = Path(env_str("HEADMOTION_MEDIA_ROOT", str(VAR_DIR / "media")))

# Media (clips, posters, attention checks, phrase audio) go through Django's storage API: a
# folder (MEDIA_ROOT) by default, S3-compatible object storage with HEADMOTION_MEDIA_STORAGE=s3.
# Either way the survey serves them itself, under their tokens, with byte ranges
# (evaluation.survey.views.stimulus_media): the bucket stays private and no browser sees its address.
MEDIA_STORAGE = env_choice("HEADMOTION_MEDIA_STORAGE", ("local", "s3"), "local")
if MEDIA_STORAGE == "s3":
    _MEDIA_BACKEND = {
        "BACKEND": "storages.backends.s3.S3Storage",
        "OPTIONS": {
            "bucket_name": env_str("HEADMOTION_S3_BUCKET"),  # no default: the error names it
            "endpoint_url": env_str("HEADMOTION_S3_ENDPOINT_URL", "") or None,  # MinIO, Ceph ...
            "region_name": env_str("HEADMOTION_S3_REGION", "") or None,
            "location": env_str("HEADMOTION_S3_PREFIX", ""),  # a key prefix inside the bucket
            "addressing_style": env_str("HEADMOTION_S3_ADDRESSING_STYLE", "") or None,
            "default_acl": None,  # objects stay private, as the bucket's policy says
            "file_overwrite": False,  # a name already taken gets a new one, as in a folder
        },
    }  # credentials: boto3's own chain (AWS_ACCESS_KEY_ID/AWS_SECRET_ACCESS_KEY, a role ...)
else:
    _MEDIA_BACKEND = {"BACKEND": "django.core.files.storage.FileSystemStorage"}
STORAGES = {
    "default": _MEDIA_BACKEND,
    "staticfiles": {"BACKEND": "django.contrib.staticfiles.storage.StaticFilesStorage"},
}

# Redis, when several machines share the work: the task queue (django-tasks-rq) and the cache
# that counts the participants' request rates. Unset: the database does both.
REDIS_URL = env_str("REDIS_URL", "")

# Background jobs (rendering, synthesis): the django-tasks backport, on the database queue
# (django-tasks-db, one machine) or on Redis through RQ (TASKS_BACKEND=django_tasks_rq.RQBackend,
# REDIS_URL; workers: manage.py rqworker --job-class django_tasks_rq.Job QUEUE ...).
# "default" is always one: a task is checked against the queue it was defined with, "default"
TASK_QUEUES = sorted({"default", *env_list("HEADMOTION_TASK_QUEUES", [])})
TASKS = {
    "default": {
        "BACKEND": env_str("TASKS_BACKEND", "django_tasks_db.DatabaseBackend"),
        "QUEUES": TASK_QUEUES,
    }
}
# A task worker not seen for this many seconds is taken as lost: the clips pages warn when no
# worker lives while tasks wait, and the clip it was rendering is queued again
# (evaluation.clips.heartbeat; each worker writes its heartbeat every few seconds).
TASK_WORKER_LOST_S = env_float("HEADMOTION_TASK_WORKER_LOST_S", 60.0, minimum=1.0)
# django-tasks-rq also looks results up through the "default" queue's connection. Without
# REDIS_URL none: the RQ backend then fails its checks (headmotion.E002 says what to set).
RQ_QUEUES = {name: {"URL": REDIS_URL} for name in TASK_QUEUES} if REDIS_URL else {}

# The cache: shared by every gunicorn worker and machine. Redis when REDIS_URL is set;
# otherwise a table in the database, made by `manage.py createcachetable` (and by every
# `migrate`: config.apps).
if REDIS_URL:
    CACHES = {
        "default": {
            "BACKEND": "django.core.cache.backends.redis.RedisCache",
            "LOCATION": REDIS_URL,
            "KEY_PREFIX": "headmotion",
        }
    }
else:
    CACHES = {
        "default": {
            "BACKEND": "django.core.cache.backends.db.DatabaseCache",
            "LOCATION": "headmotion_cache",
            "OPTIONS": {"MAX_ENTRIES": 200_000},
        },
        # The rate limits' counts without Redis: one statement per count, atomic
        # (evaluation.lib.counters says why not the database cache above).
        "rate_limits": {"BACKEND": "evaluation.lib.counters.CounterCache"},
    }

# Participant rate limits (django-ratelimit; evaluation.survey.ratelimits, docs/limits.md). Per
# participant: every request under /p/<code>/ and the media a browser session fetches. Per
# address: the consent page, the one way in before a participant exists, generous for a lab or
# a NAT that puts many participants behind one address. "off" switches a limit off.
PARTICIPANT_RATE_LIMIT = env_rate("HEADMOTION_PARTICIPANT_RATE_LIMIT", "600/m")
ENTRY_RATE_LIMIT = env_rate("HEADMOTION_ENTRY_RATE_LIMIT", "300/m")
RATELIMIT_USE_CACHE = "default" if REDIS_URL else "rate_limits"
# django-ratelimit knows the django-redis package, not Django's own RedisCache (whose counts are
# atomic: Redis INCR) nor evaluation.lib.counters (atomic too: one UPDATE ... RETURNING), and flags
# both. config.checks has the project's own check of the rate limits' cache.
SILENCED_SYSTEM_CHECKS = ["django_ratelimit.W001", "django_ratelimit.E003"]

# Request limits (docs/limits.md). A phrase page with 26 clips posts 27 fields (score_A
# to score_Z and the form token) in under 1 KiB; a clip report 4 fields. Bodies over the size
# limit, or with more fields, are answered 400 before any view runs. The field count stays at
# Django's 1000: the admin's pages of a page view list every clip event as an inline row.
# File uploads (the admin's stimuli) do not count towards the body limit; files larger than
# FILE_UPLOAD_MAX_MEMORY_SIZE are streamed to a temporary file instead of held in memory.
DATA_UPLOAD_MAX_MEMORY_SIZE = env_int("DJANGO_DATA_UPLOAD_MAX_BYTES", 256 * 1024, minimum=1024)
DATA_UPLOAD_MAX_NUMBER_FIELDS = env_int("DJANGO_DATA_UPLOAD_MAX_FIELDS", 1000, minimum=30)
FILE_UPLOAD_MAX_MEMORY_SIZE = env_int("DJANGO_FILE_UPLOAD_MAX_MEMORY_BYTES", 2_621_440, minimum=0)
# The admin's clip uploads (evaluation.clips.uploads): the most bytes one upload may hold (a ZIP's
# unpacked contents count too) and the most files a ZIP may hold; over either, it is refused.
STIMULUS_UPLOAD_MAX_BYTES = env_int("HEADMOTION_UPLOAD_MAX_BYTES", 512 * 1024 * 1024, minimum=1)
STIMULUS_UPLOAD_MAX_FILES = env_int("HEADMOTION_UPLOAD_MAX_FILES", 2000, minimum=1)
# Reading stops once a request's files pass STIMULUS_UPLOAD_MAX_BYTES (no more reaches the disk).
FILE_UPLOAD_HANDLERS = [
    "evaluation.clips.uploads.UploadLimitHandler",
    "django.core.files.uploadhandler.MemoryFileUploadHandler",
    "django.core.files.uploadhandler.TemporaryFileUploadHandler",
]

LOGIN_URL = "admin:login"
CSRF_FAILURE_VIEW = "evaluation.lib.errors.csrf_failure"

# One line on standard error for every 4xx/5xx answer, with the request's id and the route
# pattern, never the path (evaluation.lib.errors). Django's request and security loggers name the
# path, which holds participant codes, so they are replaced by that line.
LOGGING = {
    "version": 1,
    "disable_existing_loggers": False,
    "formatters": {
        "plain": {"format": "%(asctime)s %(levelname)s %(name)s %(message)s"},
    },
    "handlers": {
        "stderr": {"class": "logging.StreamHandler", "formatter": "plain"},
    },
    "loggers": {
        "evaluation": {"level": "INFO"},  # to the root's handler
        "django.request": {"handlers": [], "level": "CRITICAL", "propagate": False},
        "django.security": {"handlers": [], "level": "CRITICAL", "propagate": False},
    },
    "root": {"handlers": ["stderr"], "level": "WARNING"},
}

# Bench and test only: the viewing clock runs this many times faster than real time, so that a
# load run (bench/load) or a fault test can play a page's clips "to their end" in a fraction of
# their length and still pass evaluation.models.viewing's rule. The production profile refuses any
# value but 1 (system check headmotion.E006).
SURVEY_VIEWING_CLOCK_SCALE = env_float("HEADMOTION_VIEWING_CLOCK_SCALE", 1.0, minimum=1.0)
if PRODUCTION and SURVEY_VIEWING_CLOCK_SCALE != 1.0:
    raise ImproperlyConfigured("HEADMOTION_VIEWING_CLOCK_SCALE is for benchmarks and tests only.")

# The survey: mute the clips' audio (the browser tests run headless without a sound device).
SURVEY_MUTE_CLIPS = env_bool("SURVEY_MUTE_CLIPS", False)

# A content-security policy for every page: scripts, styles, media and images from this server
# only, no inline script (the survey's pages have none: one file per page under static/js), no
# framing, forms posting only here. The report page's inline SVG plots carry style attributes;
# that view allows inline styles for itself (csp_update), nothing else does.
CONTENT_SECURITY_POLICY = {
    "DIRECTIVES": {
        "default-src": [SELF],
        "script-src": [SELF],
        "style-src": [SELF],
        "img-src": [SELF, "data:"],
        "media-src": [SELF],
        "connect-src": [SELF],
        "object-src": [NONE],
        "base-uri": [SELF],
        "frame-ancestors": [NONE],
        "form-action": [SELF],
    }
}

if PRODUCTION:
    SECURE_SSL_REDIRECT = env_bool("DJANGO_SECURE_SSL_REDIRECT", True)
    if BEHIND_PROXY:  # a TLS-terminating proxy in front of gunicorn
        SECURE_PROXY_SSL_HEADER = ("HTTP_X_FORWARDED_PROTO", "https")
    SESSION_COOKIE_SECURE = True
    CSRF_COOKIE_SECURE = True
    SECURE_HSTS_SECONDS = env_int("DJANGO_HSTS_SECONDS", 31_536_000)
    SECURE_HSTS_INCLUDE_SUBDOMAINS = True
    SECURE_HSTS_PRELOAD = env_bool("DJANGO_HSTS_PRELOAD", True)
