"""config.env.env_rate: the rate-limit settings read as django-ratelimit reads rates, or off."""

import pytest

from django.core.exceptions import ImproperlyConfigured

from config.env import env_rate


@pytest.mark.parametrize(
    ("value", "expected"),
    [(None, "600/m"), ("", "600/m"), ("100/5m", "100/5m"), ("20/H", "20/h"), (" off ", None)],
)
def test_it_reads_a_rate_or_off(monkeypatch, value, expected):
    if value is None:
        monkeypatch.delenv("RATE", raising=False)
    else:
        monkeypatch.setenv("RATE", value)
    assert env_rate("RATE", "600/m") == expected


@pytest.mark.parametrize("value", ["600", "600/minute", "0/m", "10/0m", "-1/m", "no"])
def test_a_bad_rate_fails_loudly_with_the_variables_name(monkeypatch, value):
    monkeypatch.setenv("RATE", value)
    with pytest.raises(ImproperlyConfigured, match="RATE must be a rate such as 600/m"):
        env_rate("RATE", "600/m")
