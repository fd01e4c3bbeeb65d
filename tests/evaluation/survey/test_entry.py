"""/s/<experiment code>/: consent, enrolment, resuming, closed experiments."""

import pytest

from django.contrib.auth.models import User

from evaluation.models import Experiment, Participant


def entry_url(experiment, query=""):
    return experiment.get_absolute_url() + query


def test_it_shows_the_consent_page(client, experiment):
    response = client.get(entry_url(experiment))
    assert response.status_code == 200
    assert b'name="consent"' in response.content and b"Head Motion Survey" in response.content
    assert Participant.objects.count() == 0


def test_the_consent_page_counts_phrases_as_the_pages_do_and_says_how_to_come_back(
    client, experiment
):
    content = " ".join(client.get(entry_url(experiment)).content.decode().split())
    assert "for 3 phrases: one page per phrase, numbered &ldquo;Phrase 1 / 3&rdquo;" in content
    assert "in the same browser, or from Prolific in the same submission" in content
    assert "your own link, which every phrase page shows" in content


def test_the_consent_page_counts_each_attention_checks_page_and_the_time(client, db, clips):
    from tests.evaluation.factories import add_attention_check, build_experiment

    experiment = build_experiment(clips, phrase_count=3, design="pairwise")
    add_attention_check(experiment, clips, 100)
    content = " ".join(client.get(entry_url(experiment)).content.decode().split())
    assert "on each of 4 pages, numbered &ldquo;Page 1 / 4&rdquo;" in content
    # 4 pages of two 1-s clips and one answer: 60 + 2 * 8 * 1 + 5 * 4 = 96 s.
    assert "It takes about 2 minutes" in content


def test_consenting_enrols_a_participant_and_goes_to_their_page(client, experiment):
    response = client.post(entry_url(experiment), {"consent": "on"}, HTTP_USER_AGENT="Test/1.0")
    participant = Participant.objects.get()
    assert response.status_code == 302 and response.url == f"/p/{participant.code}/"
    assert participant.user_agent == "Test/1.0" and participant.consented_at is not None


def test_it_asks_again_without_consent(client, experiment):
    response = client.post(entry_url(experiment), {})
    assert response.status_code == 200 and b"Please tick the box" in response.content
    assert Participant.objects.count() == 0


def test_it_keeps_the_prolific_ids_from_the_query_string(client, experiment):
    query = "?PROLIFIC_PID=pid-1&STUDY_ID=study-2&SESSION_ID=session-3"
    client.post(entry_url(experiment, query), {"consent": "on"})
    participant = Participant.objects.get()
    assert (participant.prolific_pid, participant.study_id, participant.session_id) == (
        "pid-1", "study-2", "session-3",
    )  # fmt: skip


def test_coming_back_with_the_same_link_resumes(client, experiment):
    client.post(entry_url(experiment), {"consent": "on"})
    response = client.get(entry_url(experiment))
    assert (
        response.status_code == 302 and response.url == Participant.objects.get().get_absolute_url()
    )


@pytest.mark.parametrize(
    "status, code, text",
    [("closed", 410, b"survey is closed"), ("draft", 403, b"not open yet")],
)
def test_a_closed_or_draft_experiment_says_so_politely(client, experiment, status, code, text):
    """Closed is 410 Gone; a draft is 403 until it opens. Both show the experiment's own page."""
    Experiment.objects.filter(pk=experiment.pk).update(status=status)
    for method in (client.get, client.post):
        response = method(entry_url(experiment), {"consent": "on"})
        assert response.status_code == code and text in response.content
    assert Participant.objects.count() == 0


def test_staff_can_pilot_a_draft_experiment(client, experiment):
    Experiment.objects.filter(pk=experiment.pk).update(status="draft")
    client.force_login(User.objects.create_user("researcher", is_staff=True))
    assert client.post(entry_url(experiment), {"consent": "on"}).status_code == 302


def test_a_bad_code_is_404(client, db):
    assert client.get("/s/no-such-code/").status_code == 404


def test_the_wrong_method_is_405(client, experiment):
    assert client.put(entry_url(experiment)).status_code == 405
