"""The bench/test-only viewing clock scale: it speeds the server's viewing clock, and production
refuses it (at start, and by system check headmotion.E006 should something override it)."""

import os
import subprocess
import sys
from datetime import timedelta
from pathlib import Path

import pytest

from config.checks import real_viewing_clock_in_production
from evaluation.models import PageView

ROOT = Path(__file__).resolve().parents[3]
SECRET = "a-production-secret-0123456789-abcdefghijklmnopqrstuvwxyz-ABCDEFGHIJ"


def manage_check(**env: str) -> subprocess.CompletedProcess:
    clean = {k: v for k, v in os.environ.items() if not k.startswith(("DJANGO_", "HEADMOTION_V"))}
    return subprocess.run(
        [sys.executable, "manage.py", "check"],
        cwd=ROOT,
        env={**clean, **env},
        capture_output=True,
        text=True,
    )


def test_the_production_profile_refuses_to_start_with_a_scaled_clock():
    result = manage_check(
        DJANGO_SETTINGS_PROFILE="production", DJANGO_SECRET_KEY=SECRET,
        DJANGO_ALLOWED_HOSTS="survey.example.org", HEADMOTION_VIEWING_CLOCK_SCALE="10",
    )  # fmt: skip
    assert result.returncode != 0
    assert "HEADMOTION_VIEWING_CLOCK_SCALE is for benchmarks and tests only" in result.stderr


@pytest.mark.parametrize("value", ["0.5", "fast", "nan"])
def test_a_clock_scale_below_1_or_not_a_number_is_refused(value):
    result = manage_check(HEADMOTION_VIEWING_CLOCK_SCALE=value)
    assert result.returncode != 0
    assert "HEADMOTION_VIEWING_CLOCK_SCALE must be a number" in result.stderr


def test_the_system_check_catches_a_scaled_clock_in_production(settings):
    settings.PRODUCTION = True
    settings.SURVEY_VIEWING_CLOCK_SCALE = 10.0
    assert [e.id for e in real_viewing_clock_in_production(None)] == ["headmotion.E006"]
    settings.SURVEY_VIEWING_CLOCK_SCALE = 1.0
    assert real_viewing_clock_in_production(None) == []
    settings.PRODUCTION, settings.SURVEY_VIEWING_CLOCK_SCALE = False, 10.0
    assert real_viewing_clock_in_production(None) == []


def test_a_scaled_clock_counts_viewing_seconds_faster(settings, participant):
    view = PageView.show(participant, 1)
    one_second_later = view.first_shown_at + timedelta(seconds=1)
    assert view.seconds_since(one_second_later) == 1.0
    settings.SURVEY_VIEWING_CLOCK_SCALE = 20.0
    assert view.seconds_since(one_second_later) == 20.0
