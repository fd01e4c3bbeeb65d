"""/staff/experiments/<slug>/ratings.<csv|json|mushra>: the exports as downloads."""

import csv
import io
import json

import pytest

from django.core.management import call_command

from tests.evaluation.factories import finish_participants


def url(experiment, fmt="csv"):
    return f"/staff/experiments/{experiment.slug}/ratings.{fmt}"


@pytest.fixture
def finished(client, experiment):
    finish_participants(client, experiment, 2)
    call_command("simulate_participants", experiment.slug, "--n", "2", stdout=io.StringIO())
    return experiment


@pytest.mark.parametrize(
    ("fmt", "filename"),
    [("csv", "head-motion-test-ratings.csv"), ("json", "head-motion-test-ratings.json"),
     ("mushra", "head-motion-test-mushra.csv")],
)  # fmt: skip
def test_it_downloads_each_format(client, staff, finished, fmt, filename):
    client.force_login(staff)
    response = client.get(url(finished, fmt))
    assert response.status_code == 200
    assert response["Content-Disposition"] == f'attachment; filename="{filename}"'
    text = response.content.decode()
    count = len(json.loads(text)["ratings"]) if fmt == "json" else len(text.splitlines()) - 1
    assert count == 2 * 12


def test_simulated_participants_come_only_when_asked_for(client, staff, finished):
    client.force_login(staff)
    response = client.get(url(finished), {"simulated": "1"})
    rows = list(csv.DictReader(io.StringIO(response.content.decode())))
    assert len(rows) == 4 * 12 and sum(r["simulated"] == "True" for r in rows) == 2 * 12


def test_an_outsider_is_sent_to_the_login(client, outsider, finished):
    client.force_login(outsider)
    response = client.get(url(finished))
    assert response.status_code == 302 and "/admin/login/" in response.url


def test_the_wrong_method_gets_405(client, staff, finished):
    client.force_login(staff)
    assert client.post(url(finished)).status_code == 405


def test_a_bad_slug_or_format_gets_404(client, staff, finished):
    client.force_login(staff)
    assert client.get("/staff/experiments/no-such-thing/ratings.csv").status_code == 404
    assert client.get(url(finished, "xlsx")).status_code == 404
