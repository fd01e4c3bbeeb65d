"""Querysets compiled to SQL once per process, run with new parameter values: the survey's
hottest lookups (every clip report, page load and media request makes them).

Why it exists. Django compiles a queryset to SQL on every evaluation, and for these lookups
that cost more of the server's CPU than anything else a request does. The figures, all from
docs/load.md ("Quiet machine, 2026-12-17 19:55 to 20:46 UTC"; the quiet two-core machine,
PostgreSQL; commit d300ca1 added this module):

- a py-spy 0.4.4 profile (``--gil``, 50 Hz, 25 s of a closed-loop run of
  ``python -m bench.load --mode closed --database postgres://...``) put about half the server's
  samples in Django compiling SQL; the participant with its page view and experiment (three
  models, about sixty columns) took 0.9 ms to compile, the page's stimuli 0.5 ms, every request;
- server CPU a request, without and with the compiled lookups, back to back with the Django test
  client (300 requests of each kind, twice; the script was not kept): clip report 9.6 to 10.4
  → 4.9 to 5.3 ms, media 6.5 to 7.6 → 4.2 to 4.4 ms, page load 17 to 18 → 15 to 16 ms;
- ``python -m bench.load --participants 100 --database postgres://...`` (honest pacing): gunicorn
  CPU a request 9.0 and 10.9 ms in the two runs before (docs/load.md reads the second as the
  machine's drift), 6.7 ms with them; p95 page loads 260 and 363 ms, then 90 ms.

How. :class:`CompiledQuery` compiles its queryset the first time, with placeholder values, keeps
the SQL and the compiler that made it, and after that only substitutes the values, runs the SQL
and builds the model instances as Django's own ``ModelIterable`` does (``Model.from_db``, the
field converters, ``select_related`` caches), so the objects are the ones the queryset would
give (tests/evaluation/lib/test_compiled.py compares them field by field, for every lookup here).

It relies on Django's compiler interface (``as_sql``, ``results_iter``, ``klass_info``,
``get_related_populators``), which Django 5.2 (pinned) keeps; the test above fails if a Django
upgrade changes what comes back. The setting ``COMPILED_QUERIES`` (environment
``HEADMOTION_COMPILED_QUERIES``, on by default) switches it off: every :class:`CompiledQuery`
then evaluates its plain queryset, read at each call.
"""

import threading
from collections.abc import Callable

from django.conf import settings
from django.db import connections
from django.db.models.query import get_related_populators


class CompiledQuery:
    """``make(*values)`` builds a queryset of model instances whose SQL parameters are exactly
    ``values`` (plain filters on text or integer columns, no ``in`` lists, no expressions on
    them); ``run(*values)`` gives the list the queryset would, compiling it only once per
    thread and database. ``samples`` are distinct values of the right types that mark where
    each value goes in the compiled parameters. Values are passed to the database as they are
    (a ``str`` or an ``int`` in the column's range), as Django's preparation leaves such values.

    With ``settings.COMPILED_QUERIES`` off, ``run`` and ``first`` evaluate ``make(*values)``
    through the ORM instead: the same list and objects, Django's own code path."""

    def __init__(self, make: Callable, samples: tuple):
        self._make = make
        # Values of the parameters' types that no lookup uses: they mark where each goes.
        self._samples = samples
        # One compilation per thread and database: a compiler keeps the connection it was
        # made with (for its converters), and Django's connections belong to one thread each.
        self._local = threading.local()

    def _compile(self, alias: str):
        queryset = self._make(*self._samples)
        compiler = queryset.query.get_compiler(using=alias)
        sql, params = compiler.as_sql()
        slots = []
        for param in params:
            if param not in self._samples:
                raise ValueError(f"parameter {param!r} of {sql!r} is not one of the values")
            slots.append(self._samples.index(param))
        if sorted(set(slots)) != list(range(len(self._samples))):
            raise ValueError(f"not every value is a parameter of {sql!r}")
        klass_info, select = compiler.klass_info, compiler.select
        start, end = klass_info["select_fields"][0], klass_info["select_fields"][-1] + 1
        init_list = [column[0].target.attname for column in select[start:end]]
        populators = get_related_populators(klass_info, select, alias)
        return sql, slots, compiler, klass_info["model"], (start, end), init_list, populators

    def run(self, *values, using: str = "default") -> list:
        if not settings.COMPILED_QUERIES:
            return list(self._make(*values).using(using))
        cache = self._local.__dict__.setdefault("compiled", {})
        compiled = cache.get(using)
        if compiled is None:
            compiled = cache[using] = self._compile(using)
        sql, slots, compiler, model, (start, end), init_list, populators = compiled
        with connections[using].cursor() as cursor:
            cursor.execute(sql, [values[slot] for slot in slots])
            rows = cursor.fetchall()
        objects = []
        for row in compiler.results_iter([rows]):
            obj = model.from_db(using, init_list, row[start:end])
            for populator in populators:
                populator.populate(row, obj)
            objects.append(obj)
        return objects

    def first(self, *values, using: str = "default"):
        """The first object, or None."""
        found = self.run(*values, using=using)
        return found[0] if found else None
