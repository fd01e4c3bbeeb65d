"""What the participant rate limit costs a request, in the database cache and in Redis.

    python -m bench.bench_ratelimit [--requests 300] [--repeats 5] [--redis redis://127.0.0.1:6379/13]

Serves one participant page (the instructions: a database read and a template) through Django's
test client, in a scratch SQLite database under a temporary folder, with the limit off (the
baseline), then counted in the database cache, then in Redis (when one answers). Prints the
median time per request over ``--repeats`` runs of ``--requests`` requests and each one's ratio
to the baseline measured in the same run. The limit is set so high that no request is refused.
"""

import argparse
import os
import statistics
import sys
import tempfile
import time

from evaluation import actions


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--requests", type=int, default=300, help="requests per run")
    parser.add_argument("--repeats", type=int, default=5, help="runs per setting (median)")
    parser.add_argument("--redis", default="redis://127.0.0.1:6379/13", help="Redis to try")
    args = parser.parse_args(argv)

    folder = tempfile.mkdtemp(prefix="bench-ratelimit-")
    os.makedirs(os.path.join(folder, "staticfiles"))  # WhiteNoise warns without it
    os.environ.update(HEADMOTION_VAR_DIR=folder, DATABASE_URL="")
    os.environ.pop("REDIS_URL", None)
    os.environ.setdefault("DJANGO_SETTINGS_MODULE", "config.settings")
    import django

    django.setup()
    from django.core.management import call_command
    from django.test import Client
    from django.test.utils import override_settings, setup_test_environment

    from evaluation.models import Experiment, Phrase

    setup_test_environment()
    call_command("migrate", verbosity=0)
    experiment = Experiment.objects.create(
        slug="bench", title="Bench", status="open", phrases_per_participant=1
    )
    Phrase.objects.create(experiment=experiment, key="p1", text="a phrase")
    participant = actions.enrol(experiment, {}, "bench")
    url = participant.get_absolute_url()
    client = Client()

    def run(**overrides) -> float:
        with override_settings(**overrides):
            times = []
            for _ in range(args.repeats):
                started = time.perf_counter()
                for _ in range(args.requests):
                    assert client.get(url).status_code == 200
                times.append((time.perf_counter() - started) / args.requests)
            return statistics.median(times)

    high = "1000000/m"
    results = {"limit off (baseline)": run(PARTICIPANT_RATE_LIMIT=None)}
    results["database cache (SQLite)"] = run(PARTICIPANT_RATE_LIMIT=high)
    redis_cache = {
        "default": {
            "BACKEND": "django.core.cache.backends.redis.RedisCache",
            "LOCATION": args.redis,
            "KEY_PREFIX": f"bench-{os.getpid()}",
        }
    }
    try:
        import redis

        redis.Redis.from_url(args.redis).ping()
        results["Redis cache"] = run(PARTICIPANT_RATE_LIMIT=high, CACHES=redis_cache)
        connection = redis.Redis.from_url(args.redis)
        keys = list(connection.scan_iter(match=f"bench-{os.getpid()}:*"))
        if keys:
            connection.delete(*keys)
    except Exception as error:  # no Redis here: the other two still mean something
        print(f"Redis skipped: {error}", file=sys.stderr)
    baseline = results["limit off (baseline)"]
    print(f"participant page, median of {args.repeats} x {args.requests} requests")
    for name, seconds in results.items():
        print(f"  {name:26s} {seconds * 1000:7.2f} ms/request  {seconds / baseline:5.2f}x")
    return 0


if __name__ == "__main__":
    sys.exit(main())
