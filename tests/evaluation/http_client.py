"""What the tests of hostile and oversized requests share: a browser-like client, the form token
of a page, and the request log's lines."""

import re

from django.test import Client


def strict_client() -> Client:
    """A browser-like client: CSRF checks on, server errors answered rather than raised."""
    return Client(enforce_csrf_checks=True, raise_request_exception=False)


def csrf_token(client, url) -> str:
    page = client.get(url).content.decode()
    return re.search(r'name="csrfmiddlewaretoken" value="([^"]+)"', page).group(1)


def request_lines(caplog) -> list[str]:
    return [r.getMessage() for r in caplog.records if r.name == "evaluation.requests"]
