"""/p/<code>/start/: the participant has read the instructions."""

from evaluation import actions


def test_it_records_the_instructions_as_read_and_goes_on(client, experiment):
    participant = actions.enrol(experiment, {}, "ua")
    response = client.post(f"/p/{participant.code}/start/")
    assert response.status_code == 302 and response.url == participant.get_absolute_url()
    participant.refresh_from_db()
    assert participant.instructions_read_at is not None
    assert b"Phrase 1 / 3" in client.get(participant.get_absolute_url()).content


def test_a_second_start_keeps_the_first_time(client, participant):
    first = participant.instructions_read_at
    client.post(f"/p/{participant.code}/start/")
    participant.refresh_from_db()
    assert participant.instructions_read_at == first


def test_a_bad_code_is_404(client, db):
    assert client.post("/p/nobody/start/").status_code == 404


def test_the_wrong_method_is_405(client, participant):
    assert client.get(f"/p/{participant.code}/start/").status_code == 405
