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


def test_people_still_taking_the_survey_come_only_when_asked_for(client, staff, finished):
    halfway = {"prolific_pid": "HALFWAY", "study_id": "STUDY", "session_id": "H"}
    finish_participants(client, finished, 1, seed=5, pages=2, ids=lambda i: halfway)
    client.force_login(staff)
    rows = list(csv.DictReader(io.StringIO(client.get(url(finished)).content.decode())))
    assert len(rows) == 2 * 12 and {r["completed"] for r in rows} == {"True"}
    response = client.get(url(finished), {"in_progress": "1"})
    rows = list(csv.DictReader(io.StringIO(response.content.decode())))
    assert len(rows) == 2 * 12 + 2 * 4 and sum(r["completed"] == "False" for r in rows) == 8
    assert response["Content-Disposition"].endswith('-ratings-with-in-progress.csv"')
    assert "still taking it" in response["X-Population"]


@pytest.mark.parametrize("path", ["ratings.csv", "ratings.mushra", "report/", "report.html"])
@pytest.mark.parametrize("query", [{"simulated": "maybe"}, {"in_progress": "2"}])
def test_a_population_switch_it_cannot_read_is_a_400_naming_it(
    client, staff, finished, path, query
):
    client.force_login(staff)
    response = client.get(f"/staff/experiments/{finished.slug}/{path}", query)
    assert response.status_code == 400
    ((name, value),) = query.items()
    assert f"{name}={value!r}" in response.content.decode()


def test_the_report_pages_links_carry_its_population(client, staff, finished):
    client.force_login(staff)
    page = f"/staff/experiments/{finished.slug}/report/"
    content = client.get(page, {"simulated": "1"}).content.decode()
    assert f'href="{url(finished)}?simulated=1"' in content
    assert f'href="/staff/experiments/{finished.slug}/report.html?simulated=1"' in content
    assert 'name="simulated" value="1" checked' in content
    response = client.post(
        f"{page}?simulated=1&in_progress=1", {"study_threshold": "", "attention_tolerance": "10"}
    )
    assert response.status_code == 302 and response.url == f"{page}?simulated=1&in_progress=1"
    response = client.get(f"/staff/experiments/{finished.slug}/report.html", {"simulated": "1"})
    assert response["Content-Disposition"].endswith('-report-with-simulated.html"')
    assert "simulated participants included" in response.content.decode()
