"""A researcher in Chromium sets up an experiment in the admin, uploads a ZIP of clips and sees them;
uploads a bad ZIP and sees every problem listed and nothing stored; opens the experiment."""

import pytest
from playwright.sync_api import expect

from django.contrib.auth.models import User

from evaluation.models import Experiment, Phrase, Stimulus
from tests.evaluation.browser.test_accessibility import AXE
from tests.evaluation.clips.test_uploads import csv_zip, good_rows, stored_files
from tests.evaluation.factories import CONDITIONS
from tests.evaluation.upload_media import upload_set

pytestmark = [pytest.mark.browser, pytest.mark.slow, pytest.mark.engine_independent]

# As test_accessibility's, without axe's preloading of the admin's style sheets, which applies
# inline styles that the content-security policy (rightly) refuses.
RUN_AXE = """async () => (await axe.run(document, {resultTypes: ["violations"], preload: false}))
  .violations.map(v => `${v.id} (${v.impact}): ${v.nodes.map(n => n.target.join(" ")).join(", ")}`)"""


def violations(page) -> list[str]:
    page.evaluate(AXE.read_text())
    return page.evaluate(RUN_AXE)


@pytest.fixture
def zips(tmp_path):
    """A good ZIP (two phrases x four conditions) and a bad one (a text file named .mp4, a
    missing condition, clips of different lengths), as files on disk."""
    files = upload_set(tmp_path / "files")
    good = csv_zip(tmp_path, files, good_rows(["p1", "p2"]))
    (tmp_path / "good.zip").write_bytes(good.read())
    rows = good_rows(["p3", "p4", "p5"])
    rows[1][2] = "text.mp4"  # p3 rnn
    rows = [r for r in rows if not (r[0] == "p4" and r[1] == "random_rnn")]
    rows[-1][2] = "long.mp4"  # p5 encoder_decoder
    bad = csv_zip(
        tmp_path, files, rows, extra={"text.mp4": files["text"], "long.mp4": files["long"]}
    )
    (tmp_path / "bad.zip").write_bytes(bad.read())
    return tmp_path / "good.zip", tmp_path / "bad.zip"


def log_in(page, live_server):
    User.objects.create_superuser("admin", "admin@example.org", "pw")
    page.goto(f"{live_server.url}/admin/login/?next=/admin/")
    page.get_by_label("Username").fill("admin")
    page.get_by_label("Password").fill("pw")
    page.get_by_role("button", name="Log in").click()


def create_experiment(page, live_server) -> Experiment:
    page.goto(f"{live_server.url}/admin/evaluation/experiment/add/")
    page.get_by_label("Slug").fill("my-study")
    page.get_by_label("Title").fill("My study")
    page.get_by_label("Phrases per participant").fill("2")
    for i, (name, role) in enumerate(CONDITIONS):
        page.get_by_text("Add another Condition").click()
        page.locator(f"#id_conditions-{i}-name").fill(name)
        page.locator(f"#id_conditions-{i}-role").select_option(role)
    page.get_by_role("button", name="Save and continue editing").click()
    expect(page.get_by_text("was added successfully")).to_be_visible()
    expect(page.get_by_text("It has no phrases")).to_be_visible()
    return Experiment.objects.get(slug="my-study")


def test_an_admin_uploads_clips_sees_the_problems_of_a_bad_zip_and_opens_the_study(
    page, live_server, transactional_db, zips, media_root
):
    good, bad = zips
    log_in(page, live_server)
    experiment = create_experiment(page, live_server)
    assert list(experiment.conditions.values_list("name", "role")) == CONDITIONS

    page.get_by_role("link", name="Upload clips", exact=True).click()
    page.get_by_label("ZIP of clips").set_input_files(good)
    page.get_by_role("button", name="Upload the ZIP").click()
    expect(page.get_by_text("Stored 8 clip(s) for 2 phrase(s): p1, p2.")).to_be_visible()
    table = page.locator("table.experiment-clips")
    expect(table.locator("tbody tr")).to_have_count(2)
    expect(table.get_by_text("missing")).to_have_count(0)
    expect(page.get_by_text("Ready: every phrase has a clip for every condition.")).to_be_visible()
    assert Stimulus.objects.filter(phrase__experiment=experiment).count() == 8
    stored_before = stored_files(media_root)

    page.get_by_role("link", name="Upload clips", exact=True).click()
    page.get_by_label("ZIP of clips").set_input_files(bad)
    page.get_by_role("button", name="Upload the ZIP").click()
    problems = page.locator("#upload-problems li")
    expect(page.get_by_text("Nothing was stored. 3 problems to fix:")).to_be_visible()
    expect(problems).to_have_text([
        "bad.zip › text.mp4: not a video (ffmpeg cannot decode it as MP4)",
        "phrase 'p4': no clip for condition 'random_rnn'",
        "phrase 'p5': its clips differ in length by more than one frame (bad.zip › a.mp4: "
        "25 frames; bad.zip › long.mp4: 35 frames)",
    ])  # fmt: skip
    assert violations(page) == []
    assert Phrase.objects.filter(experiment=experiment).count() == 2
    assert Stimulus.objects.filter(phrase__experiment=experiment).count() == 8
    assert stored_files(media_root) == stored_before

    page.get_by_role("link", name="Back to the experiment").click()
    page.get_by_label("Status").select_option("open")
    page.get_by_role("button", name="Save and continue editing").click()
    expect(page.get_by_text("was changed successfully")).to_be_visible()
    experiment.refresh_from_db()
    assert experiment.status == "open"
