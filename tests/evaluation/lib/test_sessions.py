"""The session store: a database outage while saving a session is the server's error (500),
a session deleted meanwhile is still Django's UpdateError (400)."""

from unittest import mock

import pytest

from django.contrib.sessions.backends.base import UpdateError
from django.contrib.sessions.models import Session
from django.db import OperationalError

from evaluation.lib.sessions import SessionStore

pytestmark = pytest.mark.django_db(transaction=True)


def test_a_session_deleted_meanwhile_is_still_an_update_error():
    store = SessionStore()
    store["seen"] = 1
    store.save()
    Session.objects.filter(session_key=store.session_key).delete()
    store["seen"] = 2
    with pytest.raises(UpdateError):
        store.save()


def test_a_database_outage_while_saving_raises_the_outage_not_an_update_error():
    store = SessionStore()
    store["seen"] = 1
    store.save()
    store["seen"] = 2
    lost = OperationalError("server closed the connection unexpectedly")
    with mock.patch.object(Session, "save", side_effect=lost), pytest.raises(OperationalError):
        store.save()
    assert SessionStore(store.session_key)["seen"] == 1  # nothing half written


def test_the_survey_uses_this_store(settings):
    assert settings.SESSION_ENGINE == "evaluation.lib.sessions"
