"""evaluation.analysis.exports and Experiment.rating_rows: every rating out, and the report recomputed from
the exported CSV alone with SciPy."""

import csv
import io
import json
import math
from fractions import Fraction

import numpy as np
import pytest
from scipy import stats

from django.core.management import call_command

from evaluation.analysis import exports
from evaluation.analysis.population import Population
from evaluation.models import Participant
from evaluation.results import downloads
from tests.evaluation.factories import finish_participants

TOLERANCE = 1e-9
SIMULATED = Population(simulated=True)


@pytest.fixture
def finished(client, experiment):
    """Six participants who finished the 3-phrase survey; the first scores the ground truth low."""
    finish_participants(client, experiment, 6, seed=3, low_reference=1)
    return experiment


def read_csv(text: str) -> list[dict]:
    return list(csv.DictReader(io.StringIO(text)))


def recompute(rows: list[dict]) -> tuple[dict, dict]:
    """Per-condition means over ratings and over participant means, from CSV rows alone."""
    by_condition, by_participant = {}, {}
    for row in rows:
        score = float(row["score"])
        by_condition.setdefault(row["condition"], []).append(score)
        by_participant.setdefault(row["condition"], {}).setdefault(row["participant"], []).append(
            score
        )
    means = {c: float(np.mean(s)) for c, s in by_condition.items()}
    participant_means = {
        c: {p: float(np.mean(s)) for p, s in people.items()} for c, people in by_participant.items()
    }
    return means, participant_means


def assert_matches(rows: list[dict], report) -> None:
    means, participant_means = recompute(rows)
    for summary in report.conditions:
        assert summary.mean == pytest.approx(means[summary.condition], abs=TOLERANCE)
        values = list(participant_means[summary.condition].values())
        assert summary.participant_mean == pytest.approx(np.mean(values), abs=TOLERANCE)
        assert summary.sd == pytest.approx(
            np.std(
                [float(r["score"]) for r in rows if r["condition"] == summary.condition], ddof=1
            ),
            abs=TOLERANCE,
        )
    for pair in report.pairs:
        people = sorted(participant_means[pair.a])
        a = [participant_means[pair.a][p] for p in people]
        b = [participant_means[pair.b][p] for p in people]
        expected = stats.ttest_rel(a, b)
        assert pair.paired_t == pytest.approx(expected.statistic, abs=TOLERANCE)
        assert pair.paired_p == pytest.approx(expected.pvalue, abs=TOLERANCE)
        # The rank test on exact values: each participant's mean difference as a fraction of
        # integer score sums, scaled to integers by a common denominator (float means would
        # break its ties).
        own = {}
        for r in rows:
            if r["condition"] in (pair.a, pair.b):
                total, count = own.get((r["condition"], r["participant"]), (0, 0))
                own[r["condition"], r["participant"]] = (total + int(r["score"]), count + 1)
        differences = [Fraction(*own[pair.a, p]) - Fraction(*own[pair.b, p]) for p in people]
        common = math.lcm(*(d.denominator for d in differences))
        exact = [int(d * common) for d in differences]
        assert pair.wilcoxon_p == pytest.approx(stats.wilcoxon(exact).pvalue, abs=TOLERANCE)


@pytest.mark.slow  # over 1.5 s: not in make test-quick
def test_the_csv_alone_reproduces_the_reports_means_and_paired_t_tests(finished):
    rows = read_csv(downloads.export(finished, "csv").text)
    assert len(rows) == 6 * 3 * 4
    assert_matches(rows, downloads.report(finished, figures=False).before)


@pytest.mark.slow  # over 1.5 s: not in make test-quick
def test_the_csv_marks_the_screenings_exclusions_and_the_kept_rows_give_the_report_after(finished):
    finished.screen_study_threshold = 50
    finished.save()
    rows = read_csv(downloads.export(finished, "csv").text)
    report = downloads.report(finished, figures=False)
    excluded = {r["participant"] for r in rows if r["excluded"] == "True"}
    assert excluded == set(report.excluded) and len(excluded) == 1
    assert all(
        r["excluded_by"].startswith("study rule: mean ground_truth score")
        for r in rows
        if r["excluded"] == "True"
    )
    assert_matches([r for r in rows if r["excluded"] == "False"], report.after)


def test_every_column_is_there_with_the_letter_the_participant_saw(finished):
    rows = read_csv(downloads.export(finished, "csv").text)
    assert list(rows[0]) == exports.LONG_COLUMNS
    for participant in Participant.objects.filter(experiment=finished):
        for position in range(1, 4):
            shown = {s.condition.name: letter for letter, s in participant.clips_at(position)}
            mine = [
                r
                for r in rows
                if r["participant"] == participant.code and r["position"] == str(position)
            ]
            assert {r["condition"]: r["letter"] for r in mine} == shown
    first = rows[0]
    assert first["experiment"] == finished.slug and first["study_id"] == "STUDY"
    assert first["prolific_pid"].startswith("PID") and first["simulated"] == "False"
    assert first["submitted_at"].endswith("+00:00") and float(first["time_on_page_s"]) > 100
    assert first["play_count"] == "1" and float(first["seconds_played"]) == pytest.approx(1.2)
    assert first["attention_check"] == ""


def test_simulated_participants_are_left_out_unless_asked_for(finished):
    call_command("simulate_participants", finished.slug, "--n", "3", stdout=io.StringIO())
    without = read_csv(downloads.export(finished, "csv").text)
    with_simulated = read_csv(downloads.export(finished, "csv", SIMULATED).text)
    assert len(without) == 72 and len(with_simulated) == 72 + 3 * 12
    assert sum(r["simulated"] == "True" for r in with_simulated) == 3 * 12
    assert {r["simulated"] for r in without} == {"False"}
    assert downloads.export(finished, "csv", SIMULATED).filename.endswith(
        "-ratings-with-simulated.csv"
    )


POPULATIONS = [Population(simulated=s, in_progress=p) for s in (False, True) for p in (False, True)]


@pytest.fixture
def mixed(client, finished):
    """The six who finished, two simulated participants and one person still on page 2 of 3."""
    call_command("simulate_participants", finished.slug, "--n", "2", stdout=io.StringIO())
    finish_participants(
        client, finished, 1, seed=9, pages=1,
        ids=lambda i: {"prolific_pid": "HALFWAY", "study_id": "STUDY", "session_id": "H"},
    )  # fmt: skip
    return finished


@pytest.mark.parametrize("population", POPULATIONS, ids=lambda p: p.suffix() or "default")
def test_the_report_and_every_export_cover_the_same_participants(mixed, population):
    report = downloads.report(mixed, figures=False, population=population)
    expected = 6 + 2 * population.simulated + population.in_progress
    assert report.n_participants == expected
    assert report.population == population.describe()
    assert population.describe() in report.caption_before
    rows = read_csv(downloads.export(mixed, "csv", population).text)
    assert len({r["participant"] for r in rows}) == expected
    assert ("HALFWAY" in {r["prolific_pid"] for r in rows}) == population.in_progress
    assert {r["completed"] for r in rows} == {"True"} | (
        {"False"} if population.in_progress else set()
    )
    assert_matches(rows, report.before)
    data = json.loads(downloads.export(mixed, "json", population).text)
    assert [r["participant"] for r in data["ratings"]] == [r["participant"] for r in rows]
    assert data["experiment"]["population"] == population.describe()
    # The counts are of the participants exported, not of everyone enrolled (6 + 2 + 1).
    assert data["experiment"]["participants"] == expected
    assert data["experiment"]["completed"] == expected - population.in_progress
    assert data["experiment"]["enrolled"] == 9
    mushra = read_csv(downloads.export(mixed, "mushra", population).text)
    assert [(r["session_uuid"], r["rating_score"]) for r in mushra] == [
        (r["participant"], r["score"]) for r in rows
    ]
    left_out = (not population.simulated, not population.in_progress)
    assert ("2 simulated participants" in report.left_out) == left_out[0]
    assert ("1 person still taking the survey" in report.left_out) == left_out[1]


@pytest.mark.parametrize(
    "population, expected",
    [
        (
            Population(),
            "1 simulated participants still taking the survey (switches: simulated and in_progress)",
        ),
        (Population(simulated=True), "1 person still taking the survey (switch: in_progress)"),
        (Population(in_progress=True), "1 simulated participants (switch: simulated)"),
    ],
    ids=["default", "with-simulated", "with-in-progress"],
)
def test_the_left_out_line_names_the_switches_that_bring_each_one_in(
    client, finished, population, expected
):
    finish_participants(
        client, finished, 1, seed=9, pages=1,
        ids=lambda i: {"prolific_pid": "HALFWAY", "study_id": "STUDY", "session_id": "H"},
    )  # fmt: skip
    Participant.objects.filter(prolific_pid="HALFWAY").update(simulated=True)
    assert downloads.left_out(finished, population) == expected
    assert downloads.left_out(finished, Population(simulated=True, in_progress=True)) == ""


def test_the_json_export_holds_the_same_ratings(finished):
    data = json.loads(downloads.export(finished, "json").text)
    rows = read_csv(downloads.export(finished, "csv").text)
    assert data["experiment"]["slug"] == finished.slug and len(data["ratings"]) == len(rows)
    assert [r["score"] for r in data["ratings"]] == [int(r["score"]) for r in rows]
    assert data["ratings"][0]["excluded"] is False


def test_the_mushra_csv_has_webmushras_header_and_names_the_reference(finished):
    text = downloads.export(finished, "mushra").text
    # current webMUSHRA's service/write.php: session_test_id, the participant fields (here one),
    # session_uuid, then the trial's columns
    assert text.splitlines()[0] == (
        "session_test_id,participant_id,session_uuid,trial_id,rating_stimulus,rating_score,"
        "rating_time,rating_comment"
    )
    rows = read_csv(text)
    codes = set(Participant.objects.values_list("code", flat=True))
    assert {r["session_uuid"] for r in rows} == codes
    assert all(r["session_uuid"] == r["participant_id"] for r in rows)
    assert {r["session_test_id"] for r in rows} == {finished.slug}
    assert {r["rating_stimulus"] for r in rows} == {
        "reference", "rnn", "random_rnn", "encoder_decoder",
    }  # fmt: skip
    assert all(int(r["rating_time"]) > 100_000 for r in rows)  # milliseconds


@pytest.mark.parametrize("start", ["=", "+", "-", "@"])
def test_a_text_field_that_a_spreadsheet_would_run_gets_a_quote(client, experiment, start):
    finish_participants(
        client, experiment, 1,
        ids=lambda i: {"prolific_pid": f"{start}HYPERLINK(1)", "study_id": "", "session_id": ""},
    )  # fmt: skip
    rows = read_csv(downloads.export(experiment, "csv").text)
    assert rows[0]["prolific_pid"] == f"'{start}HYPERLINK(1)"


def test_numbers_are_never_quoted():
    assert exports.spreadsheet_safe(-3) == -3 and exports.spreadsheet_safe("-3") == "'-3"
    assert exports.spreadsheet_safe("utt-0001") == "utt-0001"


def test_an_unknown_format_is_refused(experiment):
    with pytest.raises(ValueError, match="format must be one of"):
        downloads.export(experiment, "xlsx")


def test_the_attention_check_column_holds_each_participants_answers():
    rows = [{"participant": "p1", "score": 40}, {"participant": "p2", "score": 50}]
    records = exports.long_records(rows, {}, {"p1": "failed: answered 50, instructed 20"})
    assert [r["attention_check"] for r in records] == ["failed: answered 50, instructed 20", ""]
    assert "failed: answered 50, instructed 20" in exports.to_csv(records)
