"""The simulator stores through the survey's own functions: for every design, a participant who
takes the survey through its views (the Django test client: consent, instructions, each page
shown, every clip's play reported, the answer set and submitted) and a participant made by
``manage.py simulate_participants`` leave the same rows, table by table, row for row, apart
from the values: the same tables, the same number of rows in each, the same columns filled.

A row the simulator writes another way (a table the survey never writes, a column it leaves
empty that the survey fills) fails here."""

import io
from collections import Counter
from datetime import timedelta

import numpy as np
import pytest

from django.core.management import call_command
from django.urls import reverse

from evaluation.designs import DESIGNS
from evaluation.management.commands.simulate_participants import PLAY_SLACK_S, Truth
from evaluation.models import (
    AttentionAnswer,
    ClipEvent,
    PageView,
    PairAnswer,
    Participant,
    Rating,
    Response,
    SliderValue,
)
from tests.evaluation.factories import add_attention_check
from tests.evaluation.results.design_answers import design_experiment

# Each participation table, and how a participant's rows in it are found.
TABLES = {
    Participant: "pk",
    PageView: "participant",
    ClipEvent: "page_view__participant",
    SliderValue: "page_view__participant",
    Response: "participant",
    Rating: "response__participant",
    PairAnswer: "response__participant",
    AttentionAnswer: "response__participant",
}


def rows_apart_from_values(participant) -> dict:
    """``{table: Counter of each row's filled columns}`` over every table ``participant`` has a
    row in: what the rows are, without what they hold."""
    shape = {}
    for model, path in TABLES.items():
        columns = [field.attname for field in model._meta.concrete_fields]
        rows = model.objects.filter(**{path: participant.pk}).values(*columns)
        filled = Counter(frozenset(c for c in columns if row[c] is not None) for row in rows)
        if filled:
            shape[model.__name__] = filled
    return shape


def take_survey(client, experiment) -> Participant:
    """A participant who consents, reads the instructions and takes every page through the
    survey's views as the page's script does: it reports each clip's whole play, then each
    slider's value or the pair's answer, then submits. Each page was shown two minutes before
    its reports arrive (its first showing is moved back), so that the server's viewing bound
    holds without waiting the clips' length."""
    client.post(reverse("evaluation:entry", args=[experiment.code]), {"consent": "on"})
    participant = Participant.objects.get(experiment=experiment, simulated=False)
    client.post(reverse("evaluation:start", args=[participant.code]))
    design, truth = experiment.design_kind, _truth(experiment)
    rng = np.random.default_rng(1)
    for position in range(1, participant.page_count + 1):
        assert client.get(participant.get_absolute_url()).status_code == 200
        PageView.objects.filter(participant=participant, position=position).update(
            first_shown_at=PageView.objects.get(participant=participant, position=position)
            .first_shown_at - timedelta(minutes=2)
        )  # fmt: skip
        clips = participant.clips_at(position)
        start_ms = 1.7e12
        for k, (letter, clip) in enumerate(clips):
            end_ms = start_ms + (clip.duration_s + PLAY_SLACK_S) * 1000
            for report in (
                {"event": "start", "play": 1, "seq": 3 * k + 1, "client_ms": start_ms},
                {"event": "end", "play": 1, "seq": 3 * k + 2, "client_ms": end_ms,
                 "covered_s": clip.duration_s},
            ):  # fmt: skip
                url = reverse("evaluation:clip_event", args=[participant.code, position, letter])
                assert client.post(url, report).status_code == 204
            start_ms = end_ms + 500
        scores = {name: 60 for name in truth.means}
        answer = design.simulated_answer(truth, rng, clips, scores)
        submitted = _answer_reports(client, participant, position, clips, answer)
        page_url = reverse("evaluation:submit_page", args=[participant.code, position])
        response = client.post(page_url, submitted)
        assert response.status_code == 302, response.content.decode()[:2000]
    participant.refresh_from_db()
    assert participant.is_complete
    return participant


def _answer_reports(client, participant, position, clips, answer) -> dict:
    """Report the page's answer as its script does (a slider report per clip, or the pair's one
    answer) and return the Submit's POST data."""
    if isinstance(answer, dict):  # a score per clip
        data = {}
        for k, (letter, _) in enumerate(clips):
            url = reverse("evaluation:clip_event", args=[participant.code, position, letter])
            report = {"event": "slider", "value": answer[letter], "seq": 3 * k + 3}
            assert client.post(url, report).status_code == 204
            data |= {f"score_{letter}": answer[letter], f"seq_{letter}": 3 * k + 3}
        return data
    if isinstance(answer, int):  # one answer about the page's pair
        url = reverse("evaluation:page_answer", args=[participant.code, position])
        report = {"answer": answer, "seq": 3 * len(clips) + 1}
        assert client.post(url, report).status_code == 204
        return {"answer": answer}
    raise AssertionError(f"no survey page sends an answer like {answer!r}: add it here")


def _truth(experiment) -> Truth:
    conditions = list(experiment.shown_conditions().values_list("name", "role"))
    return Truth({name: 60.0 for name, _ in conditions}, conditions)


@pytest.mark.parametrize("design", list(DESIGNS))
def test_a_simulated_participant_leaves_the_rows_a_survey_participant_does(
    client, db, clips, design
):
    experiment = design_experiment(clips, design, phrase_count=2)
    add_attention_check(experiment, clips, instructed_score=100)  # a score every design asks
    person = take_survey(client, experiment)
    call_command(
        "simulate_participants", experiment.slug, n=1, low_reference=0, stdout=io.StringIO()
    )
    simulated = Participant.objects.get(experiment=experiment, simulated=True)

    survey_rows, simulated_rows = rows_apart_from_values(person), rows_apart_from_values(simulated)
    assert simulated.page_count == person.page_count > 1
    assert set(simulated_rows) == set(survey_rows)
    for table, rows in survey_rows.items():
        assert simulated_rows[table] == rows, table
    assert "AttentionAnswer" in survey_rows  # the check's page is compared too
    assert {"Rating", "PairAnswer"} & set(survey_rows), "the answers are compared too"
