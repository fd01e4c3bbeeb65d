"""Rate limits on the participant endpoints, which a real participant never meets (docs/limits.md).

django-ratelimit counts the requests in fixed windows in Django's cache (Redis, or a table in the
database: config.settings), so every gunicorn worker and every machine shares one count. Keys:

- ``participant``: the participant code in the URL (``/p/<code>/...``), one count per
  participant whatever their address, so a lab or a NAT behind one address limits nobody;
- ``media``: the browser's session (a participant's clips and posters), or the address for a
  request that has no session;
- ``entry``: the address, for the consent page, the one way in before a participant exists,
  with a generous limit (``ENTRY_RATE_LIMIT``).

Over the limit the answer is 429 with ``Retry-After`` (the seconds left in the window) and a plain
page, and one log line names the group and the rate, never the key. If the cache cannot be read
the request goes through and the failure is logged: a broken counter must not lock participants
out of a paid study.
"""

import functools
import logging

from django_ratelimit.core import get_usage

from django.conf import settings
from django.shortcuts import render

from evaluation.survey.access import SESSION_KEY

log = logging.getLogger("evaluation.survey.ratelimits")

MESSAGE = (
    "Too many requests came from this browser in a short time. Please wait {seconds} seconds, "
    "then reload the page: your answers so far are kept."
)


def address_behind_proxy(request) -> str:
    """The client's address as the proxy in front appended it to ``X-Forwarded-For`` (the last
    entry: earlier ones are the client's own claim). ``RATELIMIT_IP_META_KEY`` behind a proxy."""
    forwarded = request.META.get("HTTP_X_FORWARDED_FOR", "")
    return forwarded.rsplit(",", 1)[-1].strip() or request.META["REMOTE_ADDR"]


def _participant_key(group, request):
    return request.resolver_match.kwargs["code"]


def _session_key(request) -> str | None:
    """The browser's session key if it names a stored session (a made-up cookie does not)."""
    request.session.get(SESSION_KEY)  # loads the session: an unknown key becomes None
    return request.session.session_key


def limited(group: str):
    """Decorate a participant view with the limit of ``group`` (``participant``, ``media`` or
    ``entry``): 429 past it."""

    def decorator(view):
        @functools.wraps(view)
        def wrapper(request, *args, **kwargs):
            refusal = _refusal(request, group)
            return refusal if refusal is not None else view(request, *args, **kwargs)

        return wrapper

    return decorator


def _refusal(request, group: str):
    rate, key = _rate_and_key(request, group)
    if rate is None:
        return None
    try:
        usage = get_usage(request, group=group, key=key, rate=rate, increment=True)
    except Exception:  # the cache is down: count nothing rather than refuse everyone
        log.exception("rate limit %s: the cache could not be read; request let through", group)
        return None
    if usage is None or not usage["should_limit"]:
        return None
    seconds = max(usage["time_left"], 1)
    log.warning("rate limit %s: over %s; answered 429, retry after %d s", group, rate, seconds)
    context = {
        "status": 429,
        "message": MESSAGE.format(seconds=seconds),
        "request_id": getattr(request, "request_id", ""),
    }
    response = render(request, "evaluation/error.html", context, status=429)
    response["Retry-After"] = str(seconds)
    return response


def _rate_and_key(request, group: str):
    """``(rate, key)`` for ``group``; rate None when that limit is off."""
    if group == "entry":
        return settings.ENTRY_RATE_LIMIT, "ip"
    if group == "participant":
        return settings.PARTICIPANT_RATE_LIMIT, _participant_key
    session = _session_key(request)
    if session is None:  # no session: counted by address, as the way in is
        return settings.ENTRY_RATE_LIMIT, "ip"
    return settings.PARTICIPANT_RATE_LIMIT, lambda group, request: session
