"""The experiment's admin page warns of an attention check that is not as long as the clips of
the pages it stands on (evaluation.clips.attention_checks.length_warnings)."""

import pytest

from django.contrib.auth.models import Permission

from tests.evaluation.factories import add_attention_check


@pytest.fixture
def page(experiment, staff):
    staff.user_permissions.add(Permission.objects.get(codename="change_experiment"))
    return f"/admin/evaluation/experiment/{experiment.pk}/change/"


def test_it_says_when_every_check_fits(client, staff, experiment, clips, page):
    add_attention_check(experiment, clips, 20)  # 1 s, as every phrase's clips
    client.force_login(staff)
    content = client.get(page).content.decode()
    assert "Every check is as long as the clips of each page it is on." in content


def test_it_names_the_check_and_the_phrases_it_stands_out_on(
    client, staff, experiment, clips, page
):
    add_attention_check(experiment, clips, 30, mp4="long_mp4")  # 1.4 s beside 1 s clips
    client.force_login(staff)
    content = client.get(page).content.decode()
    assert 'class="check-length-warnings"' in content
    assert "The attention check asking for 30 is not as long as the clips of 3 phrase(s)" in content
    assert "utt-0000 (1.40 s against 1.00 s)" in content


def test_an_experiment_without_checks_says_so(client, staff, page):
    client.force_login(staff)
    assert "No attention checks." in client.get(page).content.decode()


def test_another_researcher_is_refused(client, other_researcher, experiment, clips, page):
    add_attention_check(experiment, clips, 30, mp4="long_mp4")
    client.force_login(other_researcher)
    response = client.get(page)
    assert response.status_code == 404 and b"asking for 30" not in response.content


def test_an_outsider_is_sent_to_the_login(client, outsider, page):
    client.force_login(outsider)
    response = client.get(page)
    assert response.status_code == 302 and "/admin/login/" in response.url
