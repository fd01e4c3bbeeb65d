"""evaluation.lib.compiled: a query compiled once gives what its queryset gives, on either
database, for every compiled lookup in the app; with ``COMPILED_QUERIES`` off the survey runs
on the plain ORM."""

import importlib
import pkgutil
import threading

import pytest

from django.contrib.auth.models import AnonymousUser
from django.db import connection
from django.test.utils import CaptureQueriesContext

import evaluation
from evaluation.lib.compiled import CompiledQuery
from evaluation.models import PageView, Participant, Stimulus
from evaluation.models.participants import _PAGE_STIMULI
from evaluation.survey import access
from tests.evaluation.factories import post_report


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


# Every CompiledQuery in the app, by "module.NAME", with the values to run it with: each a case
# that finds rows and one that finds none. ``shown`` is a participant with page 1 on show.
CASES = {
    "evaluation.survey.access._PARTICIPANT": lambda shown: [(shown.code,), ("nobody",)],
    "evaluation.survey.access._PARTICIPANT_AND_VIEW": lambda shown: [
        (shown.code, 1),
        (shown.code, 2),  # never shown: no view
    ],
    "evaluation.survey.access._STIMULUS_BY_TOKEN": lambda shown: [
        (Stimulus.objects.filter(phrase__experiment=shown.experiment).first().token,),
        ("no-such-token",),
    ],
    "evaluation.models.participants._PAGE_STIMULI": lambda shown: [
        (shown.phrase_order[0],),  # the page's four stimuli
        (987_654_320,),
    ],
}


def compiled_queries() -> dict[str, CompiledQuery]:
    """Every CompiledQuery at the top level of a module of the app (migrations aside), by
    "module.NAME"."""
    found = {}
    for info in pkgutil.walk_packages(evaluation.__path__, "evaluation."):
        if ".migrations" in info.name:
            continue
        for name, value in vars(importlib.import_module(info.name)).items():
            if isinstance(value, CompiledQuery):
                found.setdefault(id(value), (f"{info.name}.{name}", value))
    return dict(found.values())


def _named(dotted: str) -> CompiledQuery:
    module, name = dotted.rsplit(".", 1)
    return getattr(importlib.import_module(module), name)


def tree(obj) -> dict | None:
    """``obj`` as plain data: its model, database, field values and, the same way down, the
    related objects cached on it (those ``select_related`` filled in)."""
    if obj is None:
        return None
    return {
        "model": type(obj),
        "db": obj._state.db,
        "adding": obj._state.adding,
        "fields": fields(obj),
        "related": {name: tree(rel) for name, rel in obj._state.fields_cache.items()},
    }


def test_every_compiled_query_in_the_app_has_a_case():
    # A new CompiledQuery needs its case in CASES, so the comparison below covers it.
    assert set(compiled_queries()) == set(CASES)


@pytest.mark.parametrize("name", sorted(CASES))
def test_the_compiled_path_gives_the_orms_objects(shown, settings, name):
    query = _named(name)
    for values, finds in zip(CASES[name](shown), (True, False), strict=True):
        settings.COMPILED_QUERIES = False
        with CaptureQueriesContext(connection) as orm_queries:
            want = query.run(*values)
        settings.COMPILED_QUERIES = True
        with CaptureQueriesContext(connection) as compiled_sql:
            got = query.run(*values)
        assert type(got) is list and type(want) is list
        assert bool(want) is finds
        assert [o.pk for o in got] == [o.pk for o in want]
        assert [tree(o) for o in got] == [tree(o) for o in want]
        assert len(compiled_sql) == len(orm_queries) == 1
        assert tree(query.first(*values)) == tree(want[0] if want else None)
        if finds:
            assert want[0]._state.fields_cache  # select_related did fill something in


def test_what_select_related_filled_in_needs_no_query_on_either_path(shown, settings):
    for switch in (True, False):
        settings.COMPILED_QUERIES = switch
        view = access._PARTICIPANT_AND_VIEW.first(shown.code, 1)
        stimuli = _PAGE_STIMULI.run(shown.phrase_order[0])
        with CaptureQueriesContext(connection) as queries:
            assert view.participant.experiment.pk == shown.experiment_id
            assert {s.phrase.pk for s in stimuli} == {shown.phrase_order[0]}
        assert len(queries) == 0


@pytest.fixture
def orm_only(settings, monkeypatch):
    """``COMPILED_QUERIES`` off, and compiling an error: only the ORM path may run."""
    settings.COMPILED_QUERIES = False

    def refuse(self, alias):
        raise AssertionError("compiled with COMPILED_QUERIES off")

    monkeypatch.setattr(CompiledQuery, "_compile", refuse)


def test_with_the_switch_off_a_participant_takes_part(client, participant, orm_only):
    page = client.get(participant.get_absolute_url())
    assert page.status_code == 200
    letter = participant.clips_at(1)[0][0]
    start = {"event": "start", "play": 1, "seq": 1, "client_ms": 1.7e12}
    assert post_report(client, participant, letter, start).status_code == 204
    assert PageView.objects.get(participant=participant, position=1).clip_events.count() == 1


def test_with_the_switch_off_media_are_served(client, participant, orm_only):
    stimulus = Stimulus.objects.filter(phrase__experiment=participant.experiment).first()
    response = client.get(f"/m/{stimulus.token}.mp4")
    assert response.status_code == 200 and response["Content-Type"] == "video/mp4"
    assert client.get("/m/no-such-token.mp4").status_code == 404


def test_the_switch_is_read_at_each_call(participant, settings, monkeypatch):
    compiled_for = []
    compile_sql = CompiledQuery._compile

    def counted(self, alias):
        compiled_for.append(alias)
        return compile_sql(self, alias)

    monkeypatch.setattr(CompiledQuery, "_compile", counted)
    query = CompiledQuery(
        lambda code: Participant.objects.filter(code=code).order_by()[:1], samples=("sample",)
    )
    settings.COMPILED_QUERIES = False
    assert query.first(participant.code).pk == participant.pk
    assert compiled_for == []
    settings.COMPILED_QUERIES = True
    assert query.first(participant.code).pk == participant.pk
    assert compiled_for == ["default"]
