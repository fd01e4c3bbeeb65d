"""The marking scheme as a participant reads it: no score is printed in two bands."""

import re

import pytest

from django.utils import timezone

from evaluation import actions
from evaluation.models import Experiment, Participant


@pytest.mark.parametrize(
    "scale, ranges",
    [
        ("study", [(0, 24), (25, 49), (50, 74), (75, 100)]),
        ("bs1534", [(0, 19), (20, 39), (40, 59), (60, 79), (80, 100)]),
    ],
)
def test_the_printed_bands_do_not_overlap(client, experiment, scale, ranges):
    Experiment.objects.filter(pk=experiment.pk).update(scale=scale)
    participant = actions.enrol(experiment, {}, "pytest")
    for when in (None, timezone.now()):  # the instructions, then the first phrase page
        Participant.objects.filter(pk=participant.pk).update(instructions_read_at=when)
        page = client.get(participant.get_absolute_url()).content.decode()
        printed = re.findall(r'class="band-range">(\d+)&ndash;(\d+)<', page)
        assert [(int(a), int(b)) for a, b in printed] == ranges
