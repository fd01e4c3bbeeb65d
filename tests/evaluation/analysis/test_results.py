"""evaluation.analysis.mushra_report: screening by an experiment's settings and the report over plain rows."""

import json

import pytest

from evaluation.analysis import mushra_report as results
from evaluation.analysis.mushra_report import ScreeningSettings


def rows(scores: dict[str, dict[str, list[int]]], simulated=()) -> list[dict]:
    """Rows for ``{participant: {condition: [score per phrase]}}``."""
    roles = {"ref": "reference", "sys": "system", "anc": "anchor"}
    out = []
    for participant, by_condition in scores.items():
        for condition, values in by_condition.items():
            for k, score in enumerate(values):
                out.append(
                    {"participant": participant, "phrase": f"q{k}", "condition": condition,
                     "role": roles[condition], "score": score, "position": k + 1,
                     "time_on_page_s": 10.0 + k, "simulated": participant in simulated}
                )  # fmt: skip
    return out


DATA = {
    "p1": {"ref": [95, 92], "sys": [50, 60], "anc": [10, 20]},
    "p2": {"ref": [40, 30], "sys": [55, 45], "anc": [15, 25]},
    "p3": {"ref": [89, 91], "sys": [52, 58], "anc": [95, 5]},
}


@pytest.mark.slow  # over 1.5 s: not in make test-quick
def test_no_rules_exclude_no_one():
    report = results.build_report(rows(DATA), ScreeningSettings(), figures=False)
    assert report.excluded == {} and report.rules == [] and report.n_kept == 3
    assert [s["title"] for s in report.sections] == ["All participants (no one excluded)"]


@pytest.mark.slow  # over 1.5 s: not in make test-quick
def test_each_rule_excludes_by_its_own_figures():
    settings = ScreeningSettings(study_threshold=40, bs1534_reference=True, bs1534_anchor=True)
    report = results.build_report(rows(DATA), settings, figures=False)
    assert {p: [r["rule"] for r in e] for p, e in report.excluded.items()} == {
        "p2": ["study rule", "BS.1534-3 reference rule"],
        # p3's anchor above 90 on q0 does not count: 1 of 3 raters (> 25 %) did so there.
        "p3": ["BS.1534-3 reference rule"],
    }
    # A mean exactly at the threshold stays: p2's reference mean is 35.
    at_threshold = results.build_report(rows(DATA), ScreeningSettings(35), figures=False)
    assert at_threshold.excluded == {}
    assert len(report.rules) == 3 and report.after is None
    assert "After screening 1 participants remain" in " ".join(report.notices)


@pytest.mark.slow  # over 1.5 s: not in make test-quick
def test_figures_are_inline_svg_with_what_they_are_computed_over():
    report = results.build_report(rows(DATA, simulated={"p1"}), ScreeningSettings())
    assert [f.title for f in report.figures] == [
        "Scores per condition", "Mean score per phrase", "Time on page",
    ]  # fmt: skip
    assert all(f.svg.startswith("<svg") for f in report.figures)
    assert report.figures[0].caption.endswith("1 of 3 participants SIMULATED")
    assert "1 of 3 participants are SIMULATED" in report.notices[0]


@pytest.mark.slow  # over 1.5 s: not in make test-quick
def test_the_json_form_has_no_nan():
    one = {"p1": DATA["p1"]}
    data = results.to_dict(results.build_report(rows(one), ScreeningSettings(), figures=False))
    assert data["before"] is None and data["n_participants"] == 1
    data = results.to_dict(results.build_report(rows(DATA), ScreeningSettings(), figures=False))
    text = json.dumps(data, allow_nan=False)
    assert "NaN" not in text and data["before"]["n_ratings"] == 18


def test_an_empty_experiment_reports_nothing_and_does_not_fail():
    report = results.build_report([], ScreeningSettings(study_threshold=50))
    assert report.n_participants == 0 and report.figures == [] and report.before is None
    assert "this experiment has 0 (0 ratings)" in report.notices[0]
    assert report.n_kept == 0 and report.sections == []


ANSWERS = [
    {"participant": "p1", "position": 1, "instructed": 20, "score": 30},
    {"participant": "p2", "position": 2, "instructed": 20, "score": 31},
    {"participant": "p3", "position": 1, "instructed": 80, "score": 80},
    {"participant": "p3", "position": 2, "instructed": 20, "score": 5},
]


def test_attention_answers_are_judged_one_by_one_with_the_tolerance_inclusive():
    outcome = results.attention_outcome(ANSWERS, tolerance=10)
    assert outcome.summary == {
        "p1": "passed: answered 30, instructed 20",
        "p2": "failed: answered 31, instructed 20",
        "p3": "passed: answered 80, instructed 80; failed: answered 5, instructed 20",
    }
    assert outcome.failed == {"p2", "p3"}


@pytest.mark.slow  # over 1.5 s: not in make test-quick
def test_attention_failures_are_excluded_only_when_switched_on():
    off = results.build_report(rows(DATA), ScreeningSettings(), False, ANSWERS)
    assert off.excluded == {} and off.attention["p2"].startswith("failed")
    on = ScreeningSettings(exclude_attention_failures=True)
    report = results.build_report(rows(DATA), on, False, ANSWERS)
    assert {p: [r["rule"] for r in e] for p, e in report.excluded.items()} == {
        "p2": ["attention check"], "p3": ["attention check"],
    }  # fmt: skip
    assert "attention check p3: passed" in results.format_text(report)
    assert results.to_dict(report)["attention"]["p1"] == "passed: answered 30, instructed 20"
