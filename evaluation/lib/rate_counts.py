"""The table behind :class:`evaluation.lib.counters.CounterCache` (the participant rate limits'
counts when no Redis is set), beside its counter. A model of the ``evaluation`` app: Django
registers it when :mod:`evaluation.models` imports it; the counter reads it by name from the app
registry, because a cache backend may be built before the models are imported."""

from django.db import models


class RateCount(models.Model):
    """One count of :class:`evaluation.lib.counters.CounterCache` (the participant rate limits'
    counts when no Redis is set): a cache key, its integer value, and when it expires (seconds
    since the epoch, so that every database compares it the same way)."""

    key = models.CharField(max_length=255, primary_key=True)
    value = models.BigIntegerField()
    expires = models.FloatField(db_index=True)

    def __str__(self):
        return f"{self.key} = {self.value}"
