"""A researcher in Chromium: logs in, opens the report of an experiment with simulated
participants, changes the screening rule, downloads the CSV."""

import csv
import io
from pathlib import Path

import pytest
from playwright.sync_api import expect

from django.core.management import call_command

from tests.evaluation.browser.test_accessibility import violations

pytestmark = [pytest.mark.browser, pytest.mark.slow, pytest.mark.engine_independent]


def test_an_admin_reads_the_report_changes_the_screening_and_downloads_the_csv(
    page, live_server, survey, django_user_model
):
    call_command("simulate_participants", survey.slug, "--n", "10", stdout=io.StringIO())
    django_user_model.objects.create_superuser("admin", "admin@example.org", "pw")
    page.goto(f"{live_server.url}/admin/login/?next=/admin/")
    page.get_by_label("Username").fill("admin")
    page.get_by_label("Password").fill("pw")
    page.get_by_role("button", name="Log in").click()
    page.goto(f"{live_server.url}/admin/evaluation/experiment/{survey.pk}/change/")
    page.get_by_role("link", name="Report", exact=True).click()
    # By default the report covers people who completed the survey: here no one.
    expect(page.get_by_text("Left out: 10 simulated participants")).to_be_visible()
    page.get_by_label("simulated participants", exact=True).check()
    page.get_by_role("button", name="Show").click()

    expect(page.get_by_text("10 of 10 participants are SIMULATED")).to_be_visible()
    expect(page.get_by_role("heading", name="Per condition")).to_be_visible()
    expect(page.get_by_role("heading", name="Pairs of conditions")).to_be_visible()
    expect(page.locator("table.pairs tbody tr")).to_have_count(6)
    expect(page.locator("#figures svg")).to_have_count(3)
    expect(page.locator("#figures svg").first).to_be_visible()
    expect(page.locator("#excluded")).to_have_text("No one is excluded.")
    assert violations(page) == []

    page.get_by_label("Study rule: exclude a participant whose mean reference score is below").fill(
        "40"
    )
    page.get_by_role("button", name="Save and recompute").click()
    expect(page.get_by_text("Screening rules saved")).to_be_visible()
    expect(page.get_by_role("heading", name="Excluded participants (2)")).to_be_visible()
    expect(page.locator("#excluded tbody tr")).to_have_count(2)
    expect(page.get_by_role("heading", name="After screening")).to_be_visible()
    excluded = set(page.locator("#excluded tbody code").all_inner_texts())

    with page.expect_download() as info:  # the downloads cover the report's participants
        page.get_by_role("link", name="Ratings (CSV)").click()
    download = info.value
    assert download.suggested_filename == "head-motion-test-ratings-with-simulated.csv"
    rows = list(csv.DictReader(io.StringIO(Path(download.path()).read_text())))
    assert len(rows) == 10 * 3 * 4
    marked = {r["participant"].removeprefix("'") for r in rows if r["excluded"] == "True"}
    assert marked == excluded
