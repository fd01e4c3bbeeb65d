"""/admin/login/ is throttled (django-axes): wrong passwords for one username from one address
lock that pair out for the cool-off, a right password included; other addresses are unaffected."""

from datetime import timedelta

import pytest
from axes.models import AccessAttempt
from axes.utils import reset

from django.conf import settings
from django.contrib.auth.models import User
from django.utils import timezone

LOGIN = "/admin/login/?next=/admin/"


@pytest.fixture
def admin_user(db, settings):
    settings.PASSWORD_HASHERS = ["django.contrib.auth.hashers.MD5PasswordHasher"]  # fast tries
    User.objects.create_superuser("admin", "admin@example.org", "right-password")
    yield
    reset()  # no failure of one test counts in the next


def log_in(client, password, address="10.0.0.1"):
    return client.post(LOGIN, {"username": "admin", "password": password}, REMOTE_ADDR=address)


def test_the_limit_is_five_wrong_passwords_and_fifteen_minutes(settings):
    assert settings.AXES_FAILURE_LIMIT == 5
    assert settings.AXES_COOLOFF_TIME == timedelta(minutes=15)


def test_after_five_wrong_passwords_the_sixth_try_is_refused_even_when_right(client, admin_user):
    for _ in range(settings.AXES_FAILURE_LIMIT - 1):
        assert log_in(client, "wrong").status_code == 200  # the form again, with its error
    assert log_in(client, "wrong").status_code == 429  # the fifth answers the lockout
    refused = log_in(client, "right-password")
    assert refused.status_code == 429
    assert "_auth_user_id" not in client.session
    assert client.get("/admin/").status_code == 302  # still sent to the login


def test_a_locked_out_pair_logs_in_after_the_cool_off(client, admin_user):
    for _ in range(settings.AXES_FAILURE_LIMIT):
        log_in(client, "wrong")
    assert log_in(client, "right-password").status_code == 429
    past = timezone.now() - settings.AXES_COOLOFF_TIME - timedelta(minutes=1)
    AccessAttempt.objects.update(attempt_time=past)
    response = log_in(client, "right-password")
    assert response.status_code == 302 and response.url == "/admin/"


def test_another_address_is_not_locked_out(client, admin_user):
    for _ in range(settings.AXES_FAILURE_LIMIT):
        log_in(client, "wrong")
    response = log_in(client, "right-password", address="10.0.0.2")
    assert response.status_code == 302


def test_a_right_password_resets_the_count(client, admin_user):
    for _ in range(settings.AXES_FAILURE_LIMIT - 1):
        log_in(client, "wrong")
    assert log_in(client, "right-password").status_code == 302
    client.logout()
    for _ in range(settings.AXES_FAILURE_LIMIT - 1):
        assert log_in(client, "wrong").status_code == 200
