"""Participants are who their browser says: a Prolific id alone opens nobody's pages, a browser
enrols once however often consent is posted, and opening a link never moves a browser."""

import threading

import pytest

from django.db import connections
from django.test import Client

from evaluation import actions
from evaluation.models import Participant
from evaluation.survey.access import SESSION_KEY

PID = "?PROLIFIC_PID=pid-1&STUDY_ID=study-2&SESSION_ID=session-3"


def entry(experiment, query=""):
    return experiment.get_absolute_url() + query


@pytest.fixture
def prolific_participant(client, experiment):
    client.post(entry(experiment, PID), {"consent": "on"})
    return Participant.objects.get(prolific_pid="pid-1")


def test_a_prolific_id_alone_does_not_open_the_participant(experiment, prolific_participant):
    visitor, url = Client(), entry(experiment, "?PROLIFIC_PID=pid-1")
    for response in (visitor.get(url), visitor.post(url, {"consent": "on"})):
        assert (
            response.status_code == 403 and b"already has a survey in progress" in response.content
        )
        assert prolific_participant.code.encode() not in response.content
    assert visitor.get(prolific_participant.get_absolute_url()).status_code == 200  # own link only
    assert Participant.objects.count() == 1


def test_the_same_prolific_id_and_session_resume_in_another_browser(
    experiment, prolific_participant
):
    response = Client().get(entry(experiment, PID))
    assert response.status_code == 302 and response.url == prolific_participant.get_absolute_url()


def test_a_finished_prolific_id_with_another_session_is_refused(experiment, prolific_participant):
    Participant.objects.filter(pk=prolific_participant.pk).update(
        completed_at=prolific_participant.consented_at
    )
    query = "?PROLIFIC_PID=pid-1&STUDY_ID=study-2&SESSION_ID=another-session"
    response = Client().get(entry(experiment, query))
    assert response.status_code == 403 and b"already completed this survey" in response.content
    assert prolific_participant.completion_code.encode() not in response.content


def test_opening_another_participants_link_does_not_move_the_session(client, experiment):
    client.post(entry(experiment), {"consent": "on"})
    mine = Participant.objects.get()
    other = actions.enrol(experiment, {}, "elsewhere")
    client.get(other.get_absolute_url())
    assert client.session[SESSION_KEY][experiment.code] == mine.code
    response = client.get(entry(experiment))
    assert response.url == mine.get_absolute_url()


def test_the_consent_page_starts_a_session(client, experiment):
    client.get(entry(experiment))
    assert client.session.session_key is not None


@pytest.mark.django_db(transaction=True)
def test_five_concurrent_consents_from_one_browser_make_one_participant(experiment):
    browser = Client()
    browser.get(entry(experiment))  # the consent page, as a browser shows it first
    cookies = browser.cookies
    start = threading.Barrier(5)
    answers = []

    def post():
        twin = Client()
        twin.cookies = cookies
        start.wait()
        answers.append(twin.post(entry(experiment), {"consent": "on"}))
        connections.close_all()

    threads = [threading.Thread(target=post) for _ in range(5)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()

    (participant,) = Participant.objects.all()
    assert [a.status_code for a in answers] == [302] * 5
    assert {a.url for a in answers} == {participant.get_absolute_url()}
