"""The report page, its HTML file, the exports and the commands for the designs beyond MUSHRA
(pairwise preference, speech appropriateness, single stimulus, ranking): each works, shows its design's
figures, refuses an outsider, and exports its design's columns. SIMULATED answers."""

import csv
import io
import json

import pytest

from django.core.management import CommandError, call_command

from evaluation.analysis import exports
from tests.evaluation.results.design_answers import answer, design_experiment

DESIGNS = ["pairwise", "appropriateness", "acr", "ranking"]
# What each design's report page shows (besides the population line).
SHOWS = {
    "pairwise": ["Pairs of conditions", "ground_truth − rnn", "Bradley-Terry strengths",
                 "Win rate per pair of conditions: computed over 8 participants, 48 answers"],
    "appropriateness": ["Per condition", "MAS [95 % CI over participants]", "share preferring matched",
                        "sign test p (participants)",
                        "Mean appropriateness score per condition: computed over 8 participants"],
    "acr": ["MOS (mean)", "Design:</strong> single stimulus (ACR)",
            "Mean opinion score per condition: computed over 8 participants, 192 ratings",
            "No score rule: the study&#x27;s rule and BS.1534-3",
            "attention checks do apply to this design"],
    "ranking": ["Mean rank per condition", "Friedman test and Kendall's W", "Kendall's W = ",
                "Plackett-Luce strengths", "ground_truth − rnn", "Design:</strong> ranking",
                "Mean rank per condition, 95 % CI (1 = best)"],
}  # fmt: skip


@pytest.fixture(params=DESIGNS)
def design(request):
    return request.param


@pytest.fixture
def experiment(db, clips, design):
    experiment = design_experiment(clips, design)
    answer(experiment, 8, seed=1)
    return experiment


def page(experiment, what="report/"):
    return f"/staff/experiments/{experiment.slug}/{what}"


def rows_of(response) -> list[dict]:
    return list(csv.DictReader(io.StringIO(response.content.decode())))


@pytest.mark.slow  # a report per design, with its figures
def test_the_report_page_shows_the_designs_figures_and_no_screening_form(
    client, staff, experiment, design
):
    client.force_login(staff)
    response = client.get(page(experiment))
    assert response.status_code == 200
    content = response.content.decode()
    for text in SHOWS[design]:
        assert text in content, text
    assert "<svg" in content and "SIMULATED" not in content
    assert 'id="screening-form"' not in content and "Attention checks" not in content
    assert "webMUSHRA mushra.csv" not in content
    assert ("paired_comparison.csv" in content) == (design == "pairwise")


def test_simulated_participants_are_left_out_unless_asked_for_and_labelled(
    client, staff, experiment
):
    answer(experiment, 3, seed=9, simulated=True)
    client.force_login(staff)
    content = client.get(page(experiment)).content.decode()
    assert "Left out: 3 simulated participants (switch: simulated)" in content
    content = client.get(page(experiment), {"simulated": "1"}).content.decode()
    assert "3 of 11 participants are SIMULATED" in content
    assert "8 SIMULATED" not in content and "3 of 11 participants SIMULATED" in content


def test_the_report_file_downloads_with_its_figures(client, staff, experiment):
    client.force_login(staff)
    response = client.get(page(experiment, "report.html"))
    assert response.status_code == 200 and response.content.decode().count("<svg") >= 2
    assert "<form" not in response.content.decode()


def test_posting_screening_rules_is_refused_where_none_apply(client, staff, experiment):
    client.force_login(staff)
    response = client.post(page(experiment), {"study_threshold": "50", "attention_tolerance": "10"})
    assert response.status_code == 400
    experiment.refresh_from_db()
    assert experiment.screen_study_threshold is None


def test_an_outsider_is_sent_to_the_login(client, outsider, experiment):
    client.force_login(outsider)
    for what in ("report/", "report.html", "ratings.csv", "ratings.json"):
        response = client.get(page(experiment, what))
        assert response.status_code == 302 and "/admin/login/" in response.url, what


def test_the_long_csv_and_json_have_the_designs_columns(client, staff, experiment, design):
    client.force_login(staff)
    response = client.get(page(experiment, "ratings.csv"))
    assert response.status_code == 200
    header = response.content.decode().splitlines()[0].split(",")
    rows = rows_of(response)
    expected = {
        "pairwise": exports.PAIR_COLUMNS,
        "appropriateness": exports.APPROPRIATENESS_COLUMNS,
        "acr": exports.LONG_COLUMNS,
        "ranking": exports.RANKING_COLUMNS,
    }[design]
    assert header == expected
    pages = 6 * 4 if design in ("acr", "ranking") else 6  # a row per clip, or per pair page
    assert len(rows) == 8 * pages and {r["simulated"] for r in rows} == {"False"}
    if design == "acr":
        assert {r["letter"] for r in rows} == {"A"} and {r["excluded"] for r in rows} == {"False"}
        assert {int(r["score"]) for r in rows} <= {1, 2, 3, 4, 5}
    if design == "appropriateness":
        for row in rows:
            matched = row[row["matched_side"]]
            assert matched == row["condition"] and not matched.endswith("_mismatched")
            sign = 1 if row["matched_side"] == "left" else -1
            assert int(row["score"]) == sign * int(row["answer"])
    if design == "ranking":  # each page's four clips ranked 1..4, each rank once
        pages_of = {}
        for r in rows:
            pages_of.setdefault((r["participant"], r["position"]), []).append(int(r["rank"]))
        assert len(pages_of) == 8 * 6
        assert all(sorted(ranks) == [1, 2, 3, 4] for ranks in pages_of.values())
    data = json.loads(client.get(page(experiment, "ratings.json")).content)
    records = data[{"acr": "ratings", "ranking": "rankings"}.get(design, "answers")]
    assert len(records) == len(rows) and list(records[0]) == expected
    assert data["experiment"]["design"] == design


def test_formats_that_do_not_fit_the_design_are_a_404_that_says_so(
    client, staff, experiment, design
):
    client.force_login(staff)
    response = client.get(page(experiment, "ratings.mushra"))
    assert response.status_code == 404
    assert f"does not fit this experiment's design ({design}" in response.content.decode()
    if design != "pairwise":
        assert client.get(page(experiment, "ratings.paired")).status_code == 404


@pytest.mark.parametrize("design", ["pairwise"])
def test_pairwise_answers_in_webmushras_paired_comparison_shape(client, staff, experiment):
    client.force_login(staff)
    response = client.get(page(experiment, "ratings.paired"))
    assert response.status_code == 200
    assert response["Content-Disposition"].endswith('-paired_comparison.csv"')
    assert response.content.decode().splitlines()[0].split(",") == exports.PAIRED_COMPARISON_COLUMNS
    rows = rows_of(response)
    assert len(rows) == 8 * 6
    long_rows = rows_of(client.get(page(experiment, "ratings.csv")))
    for row, long in zip(rows, long_rows, strict=True):
        assert row["participant_id"] == long["participant"] and row["trial_id"] == long["phrase"]
        assert {row["choice_reference"], row["choice_non_reference"]} == {
            long["left"],
            long["right"],
        }
        if "ground_truth" in (long["left"], long["right"]):
            assert row["choice_reference"] == "ground_truth"  # the reference role's condition
        value = int(long["answer"]) * (1 if row["choice_reference"] == long["left"] else -1)
        assert (
            row["choice_answer"]
            == {1: "correct", -1: "incorrect", 0: "undecided"}[(value > 0) - (value < 0)]
        )
        assert (
            f"(answer {long['answer']}); left {long['left']}, right {long['right']}"
            in (row["choice_comment"])
        )


@pytest.mark.slow  # three reports through the command
def test_the_report_command_prints_each_designs_report(experiment, design):
    out = io.StringIO()
    call_command("report", experiment.slug, "--json", stdout=out)
    data = json.loads(out.getvalue())
    assert data["design"] == design and data["n_participants"] == 8
    key = {"pairwise": "strengths", "appropriateness": "by_condition", "acr": "before",
           "ranking": "mean_ranks"}[design]  # fmt: skip
    assert data[key]
    out = io.StringIO()
    call_command("report", experiment.slug, stdout=out)
    first = {"pairwise": "Design: pairwise preference", "appropriateness": "Design: speech appropriateness",
             "acr": "Design: single stimulus", "ranking": "Design: ranking"}[design]  # fmt: skip
    assert first in out.getvalue()


def test_export_ratings_writes_the_designs_columns_and_refuses_a_format_that_does_not_fit(
    experiment, design
):
    out = io.StringIO()
    call_command("export_ratings", experiment.slug, stdout=out)
    assert out.getvalue().splitlines()[0].startswith("experiment,participant,simulated")
    with pytest.raises(CommandError, match="does not fit this experiment's design"):
        call_command("export_ratings", experiment.slug, "--format", "mushra", stdout=io.StringIO())


@pytest.mark.parametrize("design", ["pairwise"])
def test_people_still_taking_the_survey_come_only_when_asked_for(client, staff, experiment):
    answer(experiment, 1, seed=5, pages=2)
    client.force_login(staff)
    assert len(rows_of(client.get(page(experiment, "ratings.csv")))) == 8 * 6
    rows = rows_of(client.get(page(experiment, "ratings.csv"), {"in_progress": "1"}))
    assert len(rows) == 8 * 6 + 2 and sum(r["completed"] == "False" for r in rows) == 2
    content = client.get(page(experiment)).content.decode()
    assert "Left out: 1 person still taking the survey (switch: in_progress)" in content
