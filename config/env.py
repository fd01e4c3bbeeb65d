"""Typed readers for settings that come from the environment; a bad value fails loudly."""

import os
import re

from django.core.exceptions import ImproperlyConfigured


def env_str(name: str, default: str | None = None) -> str:
    value = os.environ.get(name, default)
    if value is None:
        raise ImproperlyConfigured(f"Set the environment variable {name}.")
    return value


def env_bool(name: str, default: bool) -> bool:
    raw = os.environ.get(name)
    if raw is None or raw == "":
        return default
    lowered = raw.strip().lower()
    if lowered in {"1", "true", "yes", "on"}:
        return True
    if lowered in {"0", "false", "no", "off"}:
        return False
    raise ImproperlyConfigured(f"{name} must be a boolean (1/0, true/false, yes/no), got {raw!r}.")


def env_int(name: str, default: int, minimum: int | None = None) -> int:
    raw = os.environ.get(name)
    if raw is None or raw == "":
        return default
    try:
        value = int(raw)
    except ValueError:
        raise ImproperlyConfigured(f"{name} must be an integer, got {raw!r}.") from None
    if minimum is not None and value < minimum:
        raise ImproperlyConfigured(f"{name} must be at least {minimum}, got {value}.")
    return value


def env_float(name: str, default: float, minimum: float | None = None) -> float:
    raw = os.environ.get(name)
    if raw is None or raw == "":
        return default
    try:
        value = float(raw)
    except ValueError:
        raise ImproperlyConfigured(f"{name} must be a number, got {raw!r}.") from None
    if value != value or (minimum is not None and value < minimum):  # NaN, or below
        raise ImproperlyConfigured(f"{name} must be a number of at least {minimum}, got {raw!r}.")
    return value


def env_choice(name: str, choices: tuple[str, ...], default: str) -> str:
    raw = os.environ.get(name) or default
    if raw not in choices:
        raise ImproperlyConfigured(f"{name} must be one of {', '.join(choices)}, got {raw!r}.")
    return raw


def env_list(name: str, default: list[str]) -> list[str]:
    raw = os.environ.get(name)
    if raw is None or raw == "":
        return default
    return [item.strip() for item in raw.split(",") if item.strip()]


RATE_PATTERN = re.compile(r"^[1-9]\d*/(?:[1-9]\d*)?[smhd]$")


def env_rate(name: str, default: str) -> str | None:
    """A request rate as django-ratelimit reads it (``600/m``: 600 a minute; ``100/5m``: 100 in
    five minutes; units s, m, h, d), or None for ``off``."""
    raw = (os.environ.get(name) or default).strip().lower()
    if raw == "off":
        return None
    if not RATE_PATTERN.match(raw):
        raise ImproperlyConfigured(
            f"{name} must be a rate such as 600/m or 100/5m (units s, m, h, d) or off, got {raw!r}."
        )
    return raw
