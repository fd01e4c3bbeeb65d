"""The rate limits' counter cache (evaluation.lib.counters): the cache API's meaning for integer
counts, expiry, one statement per count, and counts that no race loses, on the test database
(SQLite, then PostgreSQL in CI)."""

import threading
import time

import pytest

from django.core.cache import caches
from django.db import connection, connections
from django.test.utils import CaptureQueriesContext

from evaluation.lib import counters
from evaluation.models import RateCount


@pytest.fixture
def cache(db):
    return caches["rate_limits"]


def test_add_stores_only_where_no_live_count_is(cache):
    assert cache.add("k", 1, 60) is True
    assert cache.add("k", 5, 60) is False
    assert cache.get("k") == 1


def test_incr_counts_and_needs_a_count(cache):
    cache.add("k", 1, 60)
    assert [cache.incr("k") for _ in range(3)] == [2, 3, 4]
    assert cache.incr("k", 10) == 14
    with pytest.raises(ValueError, match="not found"):
        cache.incr("missing")


def test_an_expired_count_is_gone_and_add_replaces_it(cache):
    cache.set("k", 7, 60)
    RateCount.objects.filter(key=cache.make_key("k")).update(expires=time.time() - 1)
    assert cache.get("k") is None and cache.get("k", 0) == 0 and not cache.has_key("k")
    with pytest.raises(ValueError):
        cache.incr("k")
    assert cache.add("k", 1, 60) is True and cache.get("k") == 1


def test_set_touch_delete_and_clear(cache):
    cache.set("a", 3, None)  # never expires
    assert RateCount.objects.get(key=cache.make_key("a")).expires == float("inf")
    cache.set("a", 4, 60)
    assert cache.get("a") == 4
    assert cache.touch("a", 120) is True and cache.touch("missing") is False
    assert cache.delete("a") is True and cache.delete("a") is False
    cache.set("b", 1)
    cache.clear()
    assert not RateCount.objects.exists()


@pytest.mark.parametrize("value", ["1", 1.5, True, None, [1]])
def test_only_integers_are_stored(cache, value):
    with pytest.raises(TypeError, match="integer counts only"):
        cache.set("k", value)


def test_expired_counts_are_culled_every_so_many_adds(cache, monkeypatch):
    monkeypatch.setattr(counters, "CULL_EVERY", 3)
    cache.set("old", 1, 60)
    RateCount.objects.filter(key=cache.make_key("old")).update(expires=time.time() - 1)
    for i in range(3):
        cache.add(f"new{i}", 1, 60)
    assert not RateCount.objects.filter(key=cache.make_key("old")).exists()
    assert RateCount.objects.count() == 3


def test_a_count_costs_one_statement(cache):
    with CaptureQueriesContext(connection) as queries:
        cache.add("k", 1, 60)
    assert len(queries) == 1
    with CaptureQueriesContext(connection) as queries:
        assert cache.add("k", 1, 60) is False
        cache.incr("k")
    assert len(queries) == 2


@pytest.mark.slow
def test_no_count_is_lost_when_threads_race(transactional_db):
    """8 threads x 50 counts of one key, each thread on its own connection: exactly 400,
    as django-ratelimit counts (add, else incr)."""
    cache = caches["rate_limits"]
    barrier, counts = threading.Barrier(8), []

    def count():
        try:
            barrier.wait()
            for _ in range(50):
                counts.append(1 if cache.add("k", 1, 60) else cache.incr("k"))
        finally:
            connections.close_all()

    threads = [threading.Thread(target=count) for _ in range(8)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert cache.get("k") == 400
    assert sorted(counts) == list(range(1, 401))  # every count seen once: none lost, none twice


def test_on_postgresql_the_counts_skip_the_write_ahead_log(db):
    """An unlogged table (migration 0008): committing a count waits for no disk flush."""
    if connection.vendor != "postgresql":
        pytest.skip("PostgreSQL only (CI's second run)")
    with connection.cursor() as cursor:
        cursor.execute(
            "SELECT relpersistence FROM pg_class WHERE relname = %s", [RateCount._meta.db_table]
        )
        assert cursor.fetchone() == ("u",)
