"""Experiments have owners: a researcher sees, changes, makes clips for and downloads only the
experiments they own or collaborate on; superusers see all (evaluation.models.ownership)."""

import pytest

from django.contrib.auth.models import Permission
from django.urls import reverse

from evaluation.models import Experiment
from tests.evaluation.factories import finish_participants


@pytest.fixture
def theirs(client, experiment, staff):
    """``experiment``, owned by ``staff``, with two participants who finished."""
    finish_participants(client, experiment, 2)
    return experiment


def staff_pages(experiment) -> list[str]:
    slug, pk = experiment.slug, experiment.pk
    return [
        f"/staff/experiments/{slug}/report/",
        f"/staff/experiments/{slug}/report.html",
        f"/staff/experiments/{slug}/ratings.csv",
        f"/staff/experiments/{slug}/ratings.json",
        f"/staff/experiments/{slug}/ratings.mushra",
        f"/staff/experiments/{slug}/report/?simulated=1",
        reverse("admin:evaluation_experiment_change", args=[pk]),
        reverse("admin:evaluation_experiment_delete", args=[pk]),
        reverse("admin:evaluation_experiment_history", args=[pk]),
        reverse("admin:evaluation_experiment_upload", args=[pk]),
        reverse("admin:evaluation_experiment_tasks", args=[pk]),
    ]


def test_another_researcher_gets_404_on_every_staff_page_and_download(
    client, theirs, other_researcher
):
    client.force_login(other_researcher)
    for page in staff_pages(theirs):
        assert client.get(page).status_code == 404, page
    posts = [
        reverse("admin:evaluation_tasks_text", args=[theirs.pk]),
        reverse("admin:evaluation_tasks_models", args=[theirs.pk]),
        f"/staff/experiments/{theirs.slug}/report/",
    ]
    for page in posts:
        assert client.post(page, {"phrases": "Hello."}).status_code == 404, page
    assert not theirs.clip_jobs.exists()


def test_the_admin_lists_only_a_researchers_own_rows(client, theirs, other_researcher, clips):
    from tests.evaluation.factories import build_experiment

    mine = build_experiment(clips, phrase_count=1, slug="mine")
    mine.owner = other_researcher
    mine.save()
    client.force_login(other_researcher)
    listing = client.get("/admin/evaluation/experiment/").content.decode()
    assert "mine" in listing and theirs.slug not in listing
    for model in ("participant", "response", "rating", "pageview"):
        page = client.get(f"/admin/evaluation/{model}/")
        assert page.status_code == 200
        assert page.context["cl"].result_count == 0, model  # only theirs has participants
    for model, experiment_of in (
        ("condition", lambda row: row.experiment_id),
        ("phrase", lambda row: row.experiment_id),
        ("stimulus", lambda row: row.phrase.experiment_id),
    ):
        rows = client.get(f"/admin/evaluation/{model}/").context["cl"].result_list
        assert rows and {experiment_of(row) for row in rows} == {mine.pk}, model
    # the experiment filter offers only their own
    assert theirs.title not in client.get("/admin/evaluation/participant/").content.decode()


def test_a_collaborator_sees_and_downloads_what_the_owner_does(client, theirs, other_researcher):
    theirs.collaborators.add(other_researcher)
    client.force_login(other_researcher)
    for page in staff_pages(theirs):
        if "/delete/" in page:
            continue
        assert client.get(page).status_code == 200, page
    rows = client.get(f"/staff/experiments/{theirs.slug}/ratings.csv").content.decode()
    assert rows.count("\n") == 1 + 2 * 12
    # a collaborator cannot hand the experiment on or change who else sees it
    form = client.get(reverse("admin:evaluation_experiment_change", args=[theirs.pk]))
    assert "owner" not in form.context["adminform"].form.fields
    assert "collaborators" not in form.context["adminform"].form.fields


def test_a_superuser_sees_every_experiment_and_an_unowned_one_is_theirs_only(
    client, experiment, django_user_model, other_researcher
):
    assert experiment.owner is None
    client.force_login(other_researcher)
    assert client.get(f"/staff/experiments/{experiment.slug}/report/").status_code == 404
    boss = django_user_model.objects.create_superuser("boss", password="pw")
    client.force_login(boss)
    for page in staff_pages(experiment):
        if "/delete/" in page:
            continue
        assert client.get(page).status_code == 200, page
    assert list(Experiment.objects.visible_to(boss)) == [experiment]


def test_a_new_experiment_is_its_makers(client, other_researcher):
    client.force_login(other_researcher)
    answer = client.post(
        reverse("admin:evaluation_experiment_add"),
        {
            "slug": "new-one", "title": "New one", "design": "mushra", "scale": "study",
            "slider_start": "50",
            "phrases_per_participant": "9", "status": "draft", "created_at_0": "2026-12-24",
            "created_at_1": "10:00:00", "attention_tolerance": "10",
            "conditions-TOTAL_FORMS": "0", "conditions-INITIAL_FORMS": "0",
            "attention_checks-TOTAL_FORMS": "0", "attention_checks-INITIAL_FORMS": "0",
        },
    )  # fmt: skip
    assert answer.status_code == 302, answer.content.decode()[:2000]
    assert Experiment.objects.get(slug="new-one").owner == other_researcher


def test_the_sites_machinery_is_for_superusers_only_in_the_admin(client, django_user_model):
    researcher = django_user_model.objects.create_user("r", password="pw", is_staff=True)
    researcher.user_permissions.set(Permission.objects.all())
    client.force_login(researcher)
    index = client.get("/admin/").content.decode()
    assert "Evaluation" in index
    for section in ("Django_Rq", "Django-RQ", "Axes", "Tasks Database", "Access attempts"):
        assert section not in index, section
    boss = django_user_model.objects.create_superuser("boss", password="pw")
    client.force_login(boss)
    assert "Access attempts" in client.get("/admin/").content.decode()


def test_a_twins_condition_is_chosen_among_the_experiments_own(
    client, theirs, other_researcher, clips
):
    from tests.evaluation.factories import build_experiment

    mine = build_experiment(clips, phrase_count=1, slug="mine", design="appropriateness")
    mine.owner = other_researcher
    mine.save()
    client.force_login(other_researcher)
    form = client.get(f"/admin/evaluation/experiment/{mine.pk}/change/").context[
        "inline_admin_formsets"
    ]
    (conditions,) = [f for f in form if f.formset.model.__name__ == "Condition"]
    choices = conditions.formset.forms[0].fields["matched"].queryset
    assert set(choices) == set(mine.conditions.all())
    assert not set(choices) & set(theirs.conditions.all())
