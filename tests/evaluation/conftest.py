"""Fixtures for the survey tests: real clips made once per session, media in a temporary folder."""

import pytest

from evaluation import actions
from tests.evaluation.media import make_clip_set


@pytest.fixture(scope="session")
def clips(tmp_path_factory):
    """Generated media: ``mp4``/``webm`` (1 s), ``long_mp4`` (1.4 s), ``poster``, ``wav``, ``text``."""
    return make_clip_set(tmp_path_factory.mktemp("clips"))


@pytest.fixture(scope="session")
def uneven(tmp_path_factory):
    """Clips and posters whose sizes differ between conditions (``factories.uneven_media``)."""
    from tests.evaluation.factories import uneven_media

    return uneven_media(tmp_path_factory.mktemp("uneven"))


@pytest.fixture(autouse=True)
def media_root(settings, tmp_path):
    """Every test stores media in its own empty folder."""
    settings.MEDIA_ROOT = tmp_path / "media"
    return settings.MEDIA_ROOT


@pytest.fixture
def experiment(db, clips):
    """An open experiment: 3 phrases x the study's 4 conditions, with real clip files."""
    from tests.evaluation.factories import build_experiment

    return build_experiment(clips, phrase_count=3)


@pytest.fixture
def participant(experiment):
    """A participant of ``experiment`` who has consented and read the instructions."""
    from django.utils import timezone

    enrolled = actions.enrol(experiment, {}, "pytest")
    enrolled.instructions_read_at = timezone.now()
    enrolled.save()
    return enrolled


@pytest.fixture
def staff(django_user_model, request):
    """A researcher: staff, not superuser, who owns the test's ``experiment`` when the test
    has one (a researcher sees only their own experiments: evaluation.models.ownership)."""
    user = django_user_model.objects.create_user("researcher", password="pw", is_staff=True)
    if "experiment" in request.fixturenames:
        experiment = request.getfixturevalue("experiment")
        experiment.owner = user
        experiment.save(update_fields=["owner"])
    return user


@pytest.fixture
def other_researcher(django_user_model):
    """A researcher with every permission of the survey's models, who owns none of the test's
    experiments."""
    from django.contrib.auth.models import Permission

    user = django_user_model.objects.create_user("other", password="pw", is_staff=True)
    user.user_permissions.set(Permission.objects.filter(content_type__app_label="evaluation"))
    return user


@pytest.fixture
def outsider(django_user_model):
    """A logged-in user who is not staff."""
    return django_user_model.objects.create_user("outsider", password="pw")
