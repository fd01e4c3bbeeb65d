"""Error pages: every 4xx/5xx answers with a plain page (its log line: evaluation.lib.middleware).

Django's own error views are wrapped in ``requires_csrf_token``, which reads ``request.POST``;
for a body Django cannot decode (a form posted as ``charset=latin-1``) that raises again inside
the 400 handler and turns the answer into a 500. These views never touch the request body.

The page shows the request's id (evaluation.lib.middleware), so a participant can quote it.
"""

from django.shortcuts import render

MESSAGES = {
    400: "The request could not be read. Please go back and try again.",
    403: "This page cannot be shown to you. If you followed a link from a study, please use it again.",
    404: "There is no such page. Please check the link you were given.",
    405: "This page cannot be used that way.",
    500: "Something went wrong on the server. Nothing you sent was stored; please try again later.",
}


def _error_page(request, status: int, message: str | None = None):
    context = {"status": status, "message": message or MESSAGES.get(status, MESSAGES[400])}
    context["request_id"] = getattr(request, "request_id", "")
    return render(request, "evaluation/error.html", context, status=status)


def bad_request(request, exception=None):
    return _error_page(request, 400)


def bad_request_page(request, message: str):
    """A 400 page that says what was wrong with the request."""
    return _error_page(request, 400, message)


def unavailable_page(request, message: str):
    """A 503 page that says why the page cannot be had now (nothing was stored)."""
    return _error_page(request, 503, message)


def permission_denied(request, exception=None):
    return _error_page(request, 403)


def page_not_found(request, exception=None):
    return _error_page(request, 404)


def server_error(request):
    return _error_page(request, 500)


def csrf_failure(request, reason=""):
    """``CSRF_FAILURE_VIEW``: an expired or missing form token (often a page left open)."""
    return _error_page(
        request, 403, "This form has expired. Please reload the page and submit it again."
    )
