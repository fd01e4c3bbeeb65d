"""evaluation.compiled: a query compiled once gives what its queryset gives, on either database."""

import threading

import pytest

from django.contrib.auth.models import AnonymousUser
from django.db import connection
from django.test.utils import CaptureQueriesContext

from evaluation import access
from evaluation.compiled import CompiledQuery
from evaluation.models import _PAGE_STIMULI, PageView, Participant, Stimulus


def fields(obj) -> dict:
    return {f.attname: getattr(obj, f.attname) for f in obj._meta.concrete_fields}


@pytest.fixture
def shown(client, participant):
    client.get(participant.get_absolute_url())  # page 1 on show: its PageView exists
    return participant


def test_the_participant_and_view_are_those_the_orm_finds(shown):
    want = PageView.objects.select_related("participant__experiment").get(
        participant__code=shown.code, position=1
    )
    with CaptureQueriesContext(connection) as queries:
        participant, view = access.participant_and_view(shown.code, 1)
        experiment = participant.experiment  # from the same query
    assert len(queries) == 1
    assert fields(view) == fields(want)
    assert fields(participant) == fields(want.participant)
    assert fields(experiment) == fields(want.participant.experiment)
    # JSON columns come back decoded, as the ORM gives them
    assert participant.phrase_order == want.participant.phrase_order
    assert isinstance(participant.phrase_order, list)


def test_a_page_never_shown_gives_the_participant_and_no_view(participant):
    found, view = access.participant_and_view(participant.code, 2)
    assert view is None and found.pk == participant.pk


def test_an_unknown_code_is_404(db):
    from django.http import Http404

    with pytest.raises(Http404):
        access.participant_for_code("no-such-code")
    with pytest.raises(Http404):
        access.participant_and_view("no-such-code", 1)


def test_the_page_stimuli_are_the_orms_in_condition_order(participant):
    phrase_id = participant.phrase_order[0]
    want = list(
        Stimulus.objects.filter(phrase_id=phrase_id)
        .select_related("phrase")
        .order_by("condition_id")
    )
    got = _PAGE_STIMULI.run(phrase_id)
    assert [fields(s) for s in got] == [fields(s) for s in want]
    with CaptureQueriesContext(connection) as queries:
        assert {s.phrase.pk for s in got} == {phrase_id}
        assert got[0].mp4.name == want[0].mp4.name  # file fields work as the ORM's do
    assert len(queries) == 0


def test_a_media_token_finds_its_stimulus_and_experiment(participant):
    stimulus = Stimulus.objects.filter(phrase__experiment=participant.experiment).first()
    found = access.stimulus_for_media(stimulus.token, AnonymousUser())
    assert found.pk == stimulus.pk
    assert fields(found.phrase.experiment) == fields(participant.experiment)


def test_each_thread_compiles_its_own_and_gets_the_same(participant):
    query = CompiledQuery(
        lambda code: Participant.objects.filter(code=code).order_by()[:1],
        samples=("sample",),
    )
    assert query.first(participant.code).pk == participant.pk
    seen = []

    def other_thread():
        try:
            seen.append(query.first("nobody"))
        finally:
            connection.close()

    thread = threading.Thread(target=other_thread)
    thread.start()
    thread.join()
    assert seen == [None]


def test_values_must_be_the_querys_parameters(db):
    # A value the compiled SQL does not carry is refused, and so is a parameter that is no value.
    missing = CompiledQuery(lambda code: Participant.objects.filter(code__isnull=False)[:1], ("x",))
    with pytest.raises(ValueError, match="not every value"):
        missing.run("x")
    twice = CompiledQuery(
        lambda code: Participant.objects.filter(code=code, prolific_pid="other")[:1], ("x",)
    )
    with pytest.raises(ValueError, match="not one of the values"):
        twice.run("x")
