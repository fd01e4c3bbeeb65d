"""The one write path of each state change (evaluation.actions), and the admin pages built from
the design registry: every link of each design's admin and results pages answers."""

import re

import pytest

from django.core.files.storage import default_storage
from django.core.management import call_command

from evaluation import actions
from evaluation.designs import DESIGNS
from evaluation.models import ClipJob, Experiment
from tests.evaluation.factories import add_attention_check, add_mismatched_twins, build_experiment

CHECK_SCORES = {"mushra": 20, "acr": 25}  # else a pair page's 100


def stored_files(root) -> set[str]:
    return {str(p.relative_to(root)) for p in root.rglob("*") if p.is_file()}


def designed(clips, design: str) -> Experiment:
    experiment = build_experiment(clips, phrase_count=3, design=design)
    if DESIGNS[design].makes_mismatches:
        add_mismatched_twins(experiment, clips)
    add_attention_check(experiment, clips, CHECK_SCORES.get(design, 100))
    return experiment


@pytest.mark.django_db
def test_deleting_an_experiment_leaves_none_of_its_files(
    clips, media_root, django_capture_on_commit_callbacks
):
    experiment = designed(clips, "appropriateness")
    other = build_experiment(clips, phrase_count=1, slug="other")
    phrase, condition = experiment.phrases.first(), experiment.conditions.first()
    staged = default_storage.save("jobs/staged/clip.mp4", open(clips["mp4"], "rb"))
    motion = default_storage.save("jobs/motion/clip.npz", open(clips["mp4"], "rb"))
    ClipJob.objects.create(experiment=experiment, phrase=phrase, condition=condition,
                           source="motion", motion=motion, staged={"mp4": staged})  # fmt: skip
    phrase.mismatch_outside = {
        "audio": default_storage.save("audio/outside.wav", open(clips["mp4"], "rb"))
    }
    phrase.save()
    kept = set(actions.owned_files(other))
    before = stored_files(media_root)
    assert {staged, motion, phrase.mismatch_outside["audio"]} <= before
    with django_capture_on_commit_callbacks(execute=True):
        actions.delete_experiment(experiment)
    assert stored_files(media_root) == kept
    assert not Experiment.objects.filter(slug=experiment.slug).exists()


@pytest.mark.django_db
@pytest.mark.parametrize("design", list(DESIGNS))
def test_every_link_of_a_designs_admin_and_results_pages_answers(
    client, clips, django_user_model, design
):
    admin = django_user_model.objects.create_superuser("admin", password="pw")
    client.force_login(admin)
    experiment = designed(clips, design)
    call_command(
        "simulate_participants", experiment.slug, "--n", "3", stdout=open("/dev/null", "w")
    )
    start = [
        "/admin/evaluation/experiment/",
        f"/admin/evaluation/experiment/{experiment.pk}/change/",
        f"/staff/experiments/{experiment.slug}/report/?simulated=1",
    ]
    seen, queue = set(), list(start)
    while queue:
        url = queue.pop()
        if url in seen:
            continue
        seen.add(url)
        response = client.get(url)
        assert response.status_code not in (404, 500), url
        if "text/html" not in response.get("Content-Type", "") or "attachment" in response.get(
            "Content-Disposition", ""
        ):
            continue
        for href in re.findall(r'href="([^"#]+)"', response.content.decode()):
            href = href.replace("&amp;", "&")
            on_page = href.startswith(("/admin/evaluation/experiment/", "/staff/"))
            if (
                on_page
                and "logout" not in href
                and "delete" not in href
                and "/history/" not in href
            ):
                queue.append(href)
    assert any("/ratings." in url for url in seen)
