"""The admin's upload page, ready check and opening of an experiment (staff only)."""

import pytest

from django.contrib.auth.models import Permission, User

from evaluation.models import Phrase, Stimulus
from tests.evaluation.clips.test_uploads import csv_zip, good_rows, stored_files
from tests.evaluation.upload_media import draft_experiment, upload_set, uploaded

pytestmark = pytest.mark.django_db


@pytest.fixture(scope="session")
def files(tmp_path_factory):
    return upload_set(tmp_path_factory.mktemp("upload-page-files"))


@pytest.fixture
def draft(db):
    return draft_experiment()


@pytest.fixture
def admin_client(client):
    client.force_login(User.objects.create_superuser("admin", "admin@example.org", "pw"))
    return client


def url(experiment):
    return f"/admin/evaluation/experiment/{experiment.pk}/upload/"


def test_the_page_shows_both_forms_and_what_is_missing(admin_client, draft):
    content = admin_client.get(url(draft)).content.decode()
    assert "A ZIP of clips" in content and "One clip" in content
    assert "It has no phrases" in content


def test_the_experiment_page_links_to_it(admin_client, draft):
    content = admin_client.get(f"/admin/evaluation/experiment/{draft.pk}/change/").content.decode()
    assert url(draft) in content and "Not ready" in content


def test_an_outsider_is_sent_to_the_login(client, draft, outsider):
    client.force_login(outsider)
    response = client.get(url(draft))
    assert response.status_code == 302 and "/admin/login/" in response.url


def test_staff_without_the_right_to_change_experiments_are_refused(client, draft, staff):
    draft.owner = staff
    draft.save()
    client.force_login(staff)
    assert client.get(url(draft)).status_code == 403
    staff.user_permissions.add(Permission.objects.get(codename="change_experiment"))
    client.force_login(User.objects.get(pk=staff.pk))
    assert client.get(url(draft)).status_code == 200


def test_the_wrong_method_gets_405_and_a_bad_id_404(admin_client, draft):
    assert admin_client.put(url(draft)).status_code == 405
    assert admin_client.get("/admin/evaluation/experiment/999999/upload/").status_code == 404


@pytest.mark.slow  # over 1.5 s: not in make test-quick
def test_a_good_zip_is_stored_and_shown_on_the_experiment_page(
    admin_client, tmp_path, files, draft
):
    archive = csv_zip(tmp_path, files, good_rows(["p1", "p2"]))
    response = admin_client.post(url(draft), {"upload": "zip", "zip-archive": archive})
    assert response.status_code == 302 and response.url.endswith(f"/{draft.pk}/change/")
    page = admin_client.get(response.url).content.decode()
    assert "Stored 8 clip(s) for 2 phrase(s): p1, p2." in page
    assert "Ready: every phrase has a clip for every condition." in page
    assert page.count("25 frames (1.00 s): MP4") == 6 and "26 frames (1.04 s): MP4" in page


def test_a_bad_zip_lists_its_problems_and_stores_nothing(
    admin_client, tmp_path, files, draft, media_root
):
    rows = good_rows(["p1"])
    rows[0][2] = "text.mp4"
    archive = csv_zip(tmp_path, files, rows, extra={"text.mp4": files["text"]})
    response = admin_client.post(url(draft), {"upload": "zip", "zip-archive": archive})
    assert response.status_code == 400
    content = response.content.decode()
    assert "Nothing was stored. 1 problem to fix:" in content
    assert "clips.zip › text.mp4: not a video (ffmpeg cannot decode it as MP4)" in content
    assert Phrase.objects.count() == 0 and stored_files(media_root) == set()


def test_one_clip_for_a_new_phrase_needs_its_text(admin_client, files, draft, media_root):
    post = {"upload": "clip", "clip-new_phrase": "p9", "clip-condition": "rnn",
            "clip-mp4": uploaded(files["a"])}  # fmt: skip
    response = admin_client.post(url(draft), post)
    assert (
        response.status_code == 400 and "A new phrase needs its text." in response.content.decode()
    )
    post["clip-mp4"], post["clip-text"] = uploaded(files["a"]), "Nine."
    assert admin_client.post(url(draft), post).status_code == 302
    assert Stimulus.objects.get().phrase.text == "Nine."


def test_the_open_action_opens_only_ready_experiments_and_says_why(admin_client, draft, experiment):
    response = admin_client.post(
        "/admin/evaluation/experiment/",
        {"action": "open_experiments", "_selected_action": [draft.pk, experiment.pk]},
        follow=True,
    )
    content = response.content.decode()
    assert "My study was not opened: It has no phrases" in content
    assert "Opened 1 experiment(s)." in content
    draft.refresh_from_db()
    assert draft.status == "draft"


def test_the_change_form_refuses_to_open_an_experiment_that_is_not_ready(admin_client, draft):
    page = f"/admin/evaluation/experiment/{draft.pk}/change/"
    post = {
        "slug": draft.slug, "title": draft.title, "scale": "study", "slider_start": 50,
        "phrases_per_participant": 2, "status": "open", "created_at_0": "2026-12-17",
        "created_at_1": "10:00:00", "attention_tolerance": 10,
        "conditions-TOTAL_FORMS": 0, "conditions-INITIAL_FORMS": 0,
        "attention_checks-TOTAL_FORMS": 0, "attention_checks-INITIAL_FORMS": 0,
    }  # fmt: skip
    response = admin_client.post(page, post)
    assert response.status_code == 200  # the form again, with its error
    assert "It cannot open yet:" in response.content.decode()
    draft.refresh_from_db()
    assert draft.status == "draft"


def test_stimuli_are_not_added_or_edited_outside_the_upload_page(admin_client, experiment):
    assert admin_client.get("/admin/evaluation/stimulus/add/").status_code == 403
    stimulus = Stimulus.objects.first()
    content = admin_client.get(f"/admin/evaluation/stimulus/{stimulus.pk}/change/").content.decode()
    assert 'type="file"' not in content


def test_an_upload_over_the_limit_is_not_read_to_its_end(
    admin_client, files, draft, settings, media_root
):
    settings.STIMULUS_UPLOAD_MAX_BYTES = 20_000
    archive = uploaded(files["a"], "big.zip")
    archive.file.write(b"\0" * 50_000)
    archive.file.seek(0)
    response = admin_client.post(url(draft), {"upload": "zip", "zip-archive": archive})
    assert response.status_code == 400
    assert "The upload is over the limit of 20000 bytes; it was not read to its end." in (
        response.content.decode()
    )
    assert Phrase.objects.count() == 0 and stored_files(media_root) == set()


@pytest.mark.parametrize("example", ["clips.csv", "manifest.json"])
def test_the_pages_example_laid_out_as_a_zip_stores_every_clip(
    admin_client, draft, files, tmp_path, example
):
    import csv
    import io
    import json

    from tests.evaluation.upload_media import zip_upload

    page = admin_client.get(url(draft)).content.decode()
    assert 'id="upload-examples"' in page and f"upload/example/{example}" in page
    answer = admin_client.get(f"{url(draft)}example/{example}")
    assert answer.status_code == 200
    assert answer["Content-Disposition"] == f'attachment; filename="{example}"'
    text = answer.content.decode()
    if example == "clips.csv":
        rows = list(csv.DictReader(io.StringIO(text)))
        named = [(r["file"], r["webm"], r["poster"]) for r in rows]
    else:
        phrases = json.loads(text)["phrases"]
        named = [(s["mp4"], s["webm"], s["poster"]) for p in phrases for s in p["stimuli"].values()]
    media = {}
    for mp4, webm, poster in named:
        media |= {mp4: files["a"], webm: files["a_webm"], poster: files["poster"]}
    archive = zip_upload(tmp_path / "clips.zip", {example: text, **media})
    response = admin_client.post(url(draft), {"upload": "zip", "zip-archive": archive})
    assert response.status_code == 302, response.content.decode()[-3000:]
    conditions = draft.conditions.count()
    assert Stimulus.objects.filter(phrase__experiment=draft).count() == 2 * conditions
    assert set(Phrase.objects.values_list("key", flat=True)) == {"greeting", "weather"}


def test_an_unknown_example_is_404(admin_client, draft):
    assert admin_client.get(f"{url(draft)}example/other.txt").status_code == 404
