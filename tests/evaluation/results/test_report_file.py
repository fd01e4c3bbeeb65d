"""/staff/experiments/<slug>/report.html: the report as one self-contained HTML file."""

import pytest

from tests.evaluation.factories import finish_participants

pytestmark = pytest.mark.engine_independent  # a rendering; the database sets the scene


def url(experiment):
    return f"/staff/experiments/{experiment.slug}/report.html"


@pytest.fixture
def finished(client, experiment):
    finish_participants(client, experiment, 4, seed=2)
    return experiment


@pytest.mark.slow  # over 1.5 s: not in make test-quick
def test_it_downloads_the_report_with_its_plots_inline(client, staff, finished):
    client.force_login(staff)
    response = client.get(url(finished))
    assert response.status_code == 200
    assert response["Content-Disposition"] == 'attachment; filename="head-motion-test-report.html"'
    content = response.content.decode()
    assert content.startswith("<!DOCTYPE html>") and content.count("<svg") == 3
    assert "Pairs of conditions" in content and "Computed over 4 participants" in content
    # Self-contained: no stylesheet, script or image fetched from elsewhere.
    assert "<link" not in content and "<script" not in content and "<img" not in content
    assert "<form" not in content


def test_an_outsider_is_sent_to_the_login(client, outsider, finished):
    client.force_login(outsider)
    response = client.get(url(finished))
    assert response.status_code == 302 and "/admin/login/" in response.url


def test_the_wrong_method_gets_405(client, staff, finished):
    client.force_login(staff)
    assert client.post(url(finished)).status_code == 405


def test_a_bad_slug_gets_404(client, staff):
    client.force_login(staff)
    assert client.get("/staff/experiments/no-such-thing/report.html").status_code == 404
