"""Django's database session store, except that a database outage is not blamed on the browser.

Django's store turns any database error while saving a session into ``UpdateError``, which
SessionMiddleware answers with 400 ("the session was deleted before the request completed").
That is right when the session's row is gone (a concurrent logout), wrong when the database is
down or restarting: the participant was told their request was bad, and a monitor saw no 5xx.
Here the outage's own error goes on, so the request answers 500 (the server's fault; "please try
again"), as every other request made during the outage does. Found by tests/load/test_faults.py
(PostgreSQL restarted under load).
"""

from django.contrib.sessions.backends.base import UpdateError
from django.contrib.sessions.backends.db import SessionStore as DatabaseSessionStore
from django.db import InterfaceError, OperationalError


class SessionStore(DatabaseSessionStore):
    def save(self, must_create=False):
        try:
            super().save(must_create)
        except UpdateError as error:
            outage = error.__context__
            if isinstance(outage, OperationalError | InterfaceError):
                raise outage from None
            raise
