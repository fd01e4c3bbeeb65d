"""The request log and the requests refused before any view runs.

Each request gets an id of the server's own; an error answer carries it (``X-Request-ID``, and on
the error page, so a participant can quote it). The log line names the route pattern
(``p/<str:code>/``), never the path, so no participant code or Prolific id reaches the log.
"""

import logging
import secrets
import time

from django.core.signals import got_request_exception
from django.dispatch import receiver

from evaluation.lib import errors

log = logging.getLogger("evaluation.requests")


def route_of(request) -> str:
    """The URL pattern that matched (``p/<str:code>/``), or ``-``: never the path itself."""
    match = getattr(request, "resolver_match", None)
    return match.route if match is not None else "-"


class RequestLogMiddleware:
    """Gives each request an id and logs one line for every answer of 400 or above."""

    def __init__(self, get_response):
        self.get_response = get_response

    def __call__(self, request):
        request.request_id = secrets.token_hex(6)
        started = time.monotonic()
        response = self.get_response(request)
        if response.status_code >= 400:
            response["X-Request-ID"] = request.request_id
            level = logging.ERROR if response.status_code >= 500 else logging.WARNING
            log.log(
                level,
                "request=%s %s %s status=%d ms=%d",
                request.request_id,
                request.method,
                route_of(request),
                response.status_code,
                (time.monotonic() - started) * 1000,
            )
        return response


@receiver(got_request_exception)
def log_exception(sender, request=None, **kwargs):
    """The traceback of an unhandled exception, under the request's id (Django's own log line,
    which names the path, is switched off in the settings)."""
    log.exception(
        "request=%s unhandled exception in %s",
        getattr(request, "request_id", "-"),
        route_of(request) if request is not None else "-",
    )


NUL = "\x00"


class RejectNulBytesMiddleware:
    """400 for a NUL character in the path, the query string or a header.

    PostgreSQL text cannot hold NUL: a participant code or a Prolific id with ``%00`` in it
    reached a database lookup and answered 500 there (SQLite stores it). No real browser or
    crowdsourcing platform sends one, so it is refused before any view looks anything up.
    """

    def __init__(self, get_response):
        self.get_response = get_response

    def __call__(self, request):
        query = request.META.get("QUERY_STRING", "")
        headers = (
            v for k, v in request.META.items() if k.startswith("HTTP_") and isinstance(v, str)
        )
        if (
            NUL in request.path_info
            or NUL in query
            or "%00" in query
            or any(NUL in value for value in headers)
        ):
            return errors.bad_request_page(request, "The address or a header holds a NUL byte.")
        return self.get_response(request)
