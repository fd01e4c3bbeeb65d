"""/staff/experiments/<slug>/report/: the results report, and the screening form that changes it."""

import io

import pytest

from django.core.management import call_command

from evaluation.models import Experiment
from tests.evaluation.factories import finish_participants


def url(experiment):
    return f"/staff/experiments/{experiment.slug}/report/"


@pytest.fixture
def finished(client, experiment):
    finish_participants(client, experiment, 5, seed=1, low_reference=1)
    return experiment


@pytest.mark.slow  # over 1.5 s: not in make test-quick
@pytest.mark.engine_independent  # the report's tables and model; its rows' query is test_exports.py's
def test_it_shows_the_tables_the_model_and_the_figures(client, staff, finished):
    client.force_login(staff)
    response = client.get(url(finished))
    assert response.status_code == 200
    content = response.content.decode()
    for text in (
        "Per condition", "Pairs of conditions", "ground_truth − rnn", "Holm p",
        "follow-up n (80 % power)", "repeated-measures ANOVA", "complete design",
        "Computed over 5 participants, 60 ratings", "No one is excluded.", "<svg",
        "Scores per condition: computed over",
    ):  # fmt: skip
        assert text in content, text
    assert "SIMULATED" not in content


@pytest.mark.slow  # over 1.5 s: not in make test-quick
def test_it_says_when_participants_are_simulated(client, staff, finished):
    call_command("simulate_participants", finished.slug, "--n", "3", stdout=io.StringIO())
    client.force_login(staff)
    content = client.get(url(finished)).content.decode()
    assert "SIMULATED" not in content  # by default the report covers people who completed it
    assert "Left out: 3 simulated participants (switch: simulated)" in content
    content = client.get(url(finished), {"simulated": "1"}).content.decode()
    assert "3 of 8 participants are SIMULATED" in content
    assert "simulated participants included" in content


@pytest.mark.slow  # over 1.5 s: not in make test-quick
def test_changing_the_screening_rule_changes_the_excluded_list(client, staff, finished):
    client.force_login(staff)
    post = {"study_threshold": "50", "attention_tolerance": "10"}
    response = client.post(url(finished), post)
    assert response.status_code == 302 and response.url == url(finished)
    finished.refresh_from_db()
    assert finished.screen_study_threshold == 50
    content = client.get(url(finished)).content.decode()
    assert "Excluded participants (1)" in content and "After screening" in content
    assert "after excluding 1 participants (study rule: 1)" in content

    client.post(url(finished), {"study_threshold": "", "attention_tolerance": "10"})
    finished.refresh_from_db()
    assert finished.screen_study_threshold is None
    assert "Excluded participants (0)" in client.get(url(finished)).content.decode()


@pytest.mark.slow  # over 1.5 s: not in make test-quick
def test_a_bad_threshold_is_refused_and_nothing_changes(client, staff, finished):
    client.force_login(staff)
    response = client.post(url(finished), {"study_threshold": "101", "attention_tolerance": "10"})
    assert response.status_code == 400
    finished.refresh_from_db()
    assert finished.screen_study_threshold is None


@pytest.mark.slow  # over 1.5 s: not in make test-quick
def test_a_rule_without_its_condition_says_so(client, staff, finished):
    finished.screen_bs1534_anchor = True
    finished.save()
    client.force_login(staff)
    content = client.get(url(finished)).content.decode()
    assert "BS.1534-3 anchor rule not applied: it needs exactly one condition with role" in content


def test_fewer_than_two_participants_says_what_is_missing(client, staff, experiment):
    client.force_login(staff)
    response = client.get(url(experiment))
    assert response.status_code == 200
    assert "The statistics need at least 2 participants with ratings; this experiment has 0" in (
        response.content.decode()
    )
    finish_participants(client, experiment, 1)
    client.force_login(staff)
    content = client.get(url(experiment)).content.decode()
    assert "this experiment has 1 (12 ratings)" in content


def test_the_experiments_admin_page_links_to_it(client, finished, django_user_model):
    client.force_login(django_user_model.objects.create_superuser("admin", "a@example.org", "pw"))
    content = client.get(f"/admin/evaluation/experiment/{finished.pk}/change/").content.decode()
    assert url(finished) in content and f"/staff/experiments/{finished.slug}/ratings.csv" in content
    # The screening settings are edited there too.
    for field in ("screen_study_threshold", "screen_bs1534_reference", "screen_bs1534_anchor",
                  "attention_tolerance"):  # fmt: skip
        assert f'name="{field}"' in content


def test_an_outsider_is_sent_to_the_login(client, outsider, finished):
    client.force_login(outsider)
    response = client.get(url(finished))
    assert response.status_code == 302 and "/admin/login/" in response.url
    response = client.post(url(finished), {"study_threshold": "90", "attention_tolerance": "1"})
    assert response.status_code == 302
    assert Experiment.objects.get().screen_study_threshold is None


def test_the_wrong_method_gets_405(client, staff, finished):
    client.force_login(staff)
    assert client.put(url(finished)).status_code == 405


def test_a_bad_slug_gets_404(client, staff):
    client.force_login(staff)
    assert client.get("/staff/experiments/no-such-thing/report/").status_code == 404


@pytest.mark.slow  # over 1.5 s: not in make test-quick
@pytest.mark.engine_independent  # the report's tables and model; its rows' query is test_exports.py's
def test_an_incomplete_design_gets_the_mixed_model_and_says_why(client, staff, experiment):
    experiment.phrases_per_participant = 2  # each participant sees 2 of the 3 phrases
    experiment.save()
    finish_participants(client, experiment, 6, seed=4)
    client.force_login(staff)
    content = client.get(url(experiment)).content.decode()
    assert "a linear mixed model with crossed random intercepts" in content
    assert "incomplete design, so a mixed model instead of AnovaRM" in content
    assert "Wald χ²(3)" in content
