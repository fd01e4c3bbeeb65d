"""A cache of integer counts in one database table, one statement per operation: where the
participant rate limits count when no Redis is set (``config.settings``).

Why not Django's ``DatabaseCache``: django-ratelimit counts with ``cache.add`` then
``cache.incr``, and on the database cache those cost 11 queries a request (a ``COUNT(*)`` of
the whole table before every write, savepoints, a read then a write for ``incr``), over half the
queries of a clip report, and the read-then-write ``incr`` can lose a count when two requests
race. Here ``add`` is one ``INSERT ... ON CONFLICT`` and ``incr`` one
``UPDATE ... SET value = value + n ... RETURNING``, atomic on SQLite (3.35 or later) and
PostgreSQL alike; expired rows are deleted every :data:`CULL_EVERY` adds a process makes.
Measured with ``python -m bench.load --mode closed`` (docs/load.md).

Only integers are stored (the rate limits store nothing else); any other value raises TypeError.
"""

import itertools
import threading
import time

from django.apps import apps
from django.core.cache.backends.base import DEFAULT_TIMEOUT, BaseCache
from django.db import connections, router

CULL_EVERY = 1000  # adds between deletions of expired rows, per process

# The statements; {table} is the quoted table name, the columns are quoted ("key" is a keyword).
SET = (
    'INSERT INTO {table} ("key", "value", "expires") VALUES (%s, %s, %s) '
    'ON CONFLICT ("key") DO UPDATE SET "value" = excluded."value", "expires" = excluded."expires"'
)
ADD = SET + ' WHERE {table}."expires" <= %s'  # replaces only an expired count
INCR = (
    'UPDATE {table} SET "value" = "value" + %s WHERE "key" = %s AND "expires" > %s '
    'RETURNING "value"'
)
GET = 'SELECT "value" FROM {table} WHERE "key" = %s AND "expires" > %s'
TOUCH = 'UPDATE {table} SET "expires" = %s WHERE "key" = %s AND "expires" > %s'
DELETE = 'DELETE FROM {table} WHERE "key" = %s'
CLEAR = "DELETE FROM {table}"
CULL = 'DELETE FROM {table} WHERE "expires" <= %s'


class CounterCache(BaseCache):
    """``CACHES`` backend ``evaluation.lib.counters.CounterCache``; rows in :class:`RateCount`'s
    table, on the database the router picks for writing it."""

    def __init__(self, location, params):
        super().__init__(params)
        self._adds = itertools.count(1)
        self._lock = threading.Lock()

    # The table and the connection ---------------------------------------------------------

    @staticmethod
    def _model():
        # By name from the app registry: a cache backend is built before the models may be
        # imported, and evaluation.models imports evaluation.lib (compiled queries).
        return apps.get_model("evaluation", "RateCount")

    def _run(self, sql: str, params: list, fetch: bool):
        model = self._model()
        connection = connections[router.db_for_write(model)]
        with connection.cursor() as cursor:
            cursor.execute(
                sql.format(table=connection.ops.quote_name(model._meta.db_table)), params
            )
            return cursor.fetchone() if fetch else cursor.rowcount

    def _execute(self, sql: str, params: list) -> int:
        """Run ``sql`` (``{table}`` in it is the table) and return the rows it changed."""
        return self._run(sql, params, fetch=False)

    def _fetch(self, sql: str, params: list):
        """Run ``sql`` and return its first row, or None."""
        return self._run(sql, params, fetch=True)

    def _expiry(self, timeout) -> float:
        expires = self.get_backend_timeout(timeout)  # seconds since the epoch, None for never
        return float("inf") if expires is None else expires

    @staticmethod
    def _count(value) -> int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise TypeError(f"CounterCache holds integer counts only, not {type(value).__name__}")
        return value

    # The cache API --------------------------------------------------------------------------

    def add(self, key, value, timeout=DEFAULT_TIMEOUT, version=None):
        """Store ``value`` unless ``key`` holds a count that has not expired; True if stored."""
        key, value = self.make_and_validate_key(key, version=version), self._count(value)
        now = time.time()
        added = self._execute(ADD, [key, value, self._expiry(timeout), now]) == 1
        if added:
            with self._lock:
                cull = next(self._adds) % CULL_EVERY == 0
            if cull:
                self._execute(CULL, [now])
        return added

    def incr(self, key, delta=1, version=None):
        """Add ``delta`` to the count at ``key`` and return the new count; ValueError if none."""
        key, delta = self.make_and_validate_key(key, version=version), self._count(delta)
        row = self._fetch(INCR, [delta, key, time.time()])
        if row is None:
            raise ValueError(f"Key '{key}' not found")
        return row[0]

    def get(self, key, default=None, version=None):
        key = self.make_and_validate_key(key, version=version)
        row = self._fetch(GET, [key, time.time()])
        return default if row is None else row[0]

    def set(self, key, value, timeout=DEFAULT_TIMEOUT, version=None):
        key, value = self.make_and_validate_key(key, version=version), self._count(value)
        self._execute(SET, [key, value, self._expiry(timeout)])

    def touch(self, key, timeout=DEFAULT_TIMEOUT, version=None):
        key = self.make_and_validate_key(key, version=version)
        return self._execute(TOUCH, [self._expiry(timeout), key, time.time()]) == 1

    def delete(self, key, version=None):
        key = self.make_and_validate_key(key, version=version)
        return self._execute(DELETE, [key]) == 1

    def has_key(self, key, version=None):
        return self.get(key, version=version) is not None

    def clear(self):
        self._execute(CLEAR, [])
