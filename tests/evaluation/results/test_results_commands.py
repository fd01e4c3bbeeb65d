"""manage.py simulate_participants, export_ratings and report."""

import csv
import io
import json

import pytest
from scipy import stats

from django.core.management import CommandError, call_command

from evaluation.analysis.simulation import DEFAULT_MEANS
from evaluation.models import (
    ClipEvent,
    PageView,
    Participant,
    Rating,
    Response,
    SliderValue,
    viewing,
)


def run(*args) -> str:
    out = io.StringIO()
    call_command(*args, stdout=out, stderr=io.StringIO())
    return out.getvalue()


def test_simulate_participants_adds_completed_simulated_raters_with_their_evidence(experiment):
    assert "Added 20 SIMULATED participants" in run("simulate_participants", experiment.slug)
    people = Participant.objects.filter(experiment=experiment)
    assert people.count() == 20 and all(p.simulated and p.is_complete for p in people)
    assert Response.objects.count() == 20 * 3 and Rating.objects.count() == 20 * 3 * 4
    assert PageView.objects.count() == 60 and SliderValue.objects.count() == 240
    assert ClipEvent.objects.count() == 2 * 240
    # Each stored page passes the survey's own check of the server's record.
    person = people.first()
    for response in person.responses.all():
        clips = person.clips_at(response.position)
        record = PageView.objects.get(participant=person, position=response.position).record(clips)
        scores = {letter: response.ratings.get(stimulus=s).score for letter, s in clips}
        assert viewing.refusals(record, scores) == []
        assert response.time_on_page_s >= sum(s.duration_s for _, s in clips)


def test_simulated_means_follow_the_studys_order(experiment):
    run("simulate_participants", experiment.slug, "--n", "40", "--low-reference", "0")
    means = {
        name: stats.tmean([r.score for r in Rating.objects.filter(stimulus__condition__name=name)])
        for name in DEFAULT_MEANS
    }
    assert means["ground_truth"] > means["rnn"] > means["random_rnn"] > means["encoder_decoder"]
    for name, expected in DEFAULT_MEANS.items():
        assert means[name] == pytest.approx(expected, abs=4)


def test_the_seed_makes_the_scores_repeatable(experiment):
    run("simulate_participants", experiment.slug, "--n", "2", "--seed", "7")
    first = sorted(Rating.objects.values_list("score", flat=True))
    Participant.objects.all().delete()
    run("simulate_participants", experiment.slug, "--n", "2", "--seed", "7")
    assert sorted(Rating.objects.values_list("score", flat=True)) == first


def test_a_mean_can_be_set_per_condition(experiment):
    run(
        "simulate_participants", experiment.slug, "--n", "2", "--mean", "rnn=100", "--noise-sd", "0"
    )
    assert set(
        Rating.objects.filter(stimulus__condition__name="rnn").values_list("score", flat=True)
    ) <= {95, 96, 97, 98, 99, 100}


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["no-such"], "no experiment with slug 'no-such'"),
        (["head-motion-test", "--mean", "nobody=3"], "no condition named nobody"),
        (["head-motion-test", "--mean", "rnn"], "--mean takes NAME=SCORE"),
        (["head-motion-test", "--n", "0"], "--n must be at least 1"),
        (["head-motion-test", "--n", "2", "--low-reference", "3"], "--low-reference between"),
    ],
)
def test_simulate_participants_refuses_bad_arguments(experiment, args, message):
    with pytest.raises(CommandError, match=message):
        run("simulate_participants", *args)


def test_export_ratings_writes_each_format_to_a_file_or_the_terminal(experiment, tmp_path):
    run("simulate_participants", experiment.slug, "--n", "3")
    assert run("export_ratings", experiment.slug).count("\n") == 1  # header only: all simulated
    out = tmp_path / "ratings.csv"
    run("export_ratings", experiment.slug, "--include-simulated", "--out", str(out))
    rows = list(csv.DictReader(out.open()))
    assert len(rows) == 36 and {r["simulated"] for r in rows} == {"True"}
    mushra = run("export_ratings", experiment.slug, "--format", "mushra", "--include-simulated")
    assert mushra.startswith("session_test_id,participant_id,session_uuid,trial_id,rating_stimulus")
    data = json.loads(
        run("export_ratings", experiment.slug, "--format", "json", "--include-simulated")
    )
    assert len(data["ratings"]) == 36 and data["experiment"]["simulated_included"] is True


def test_export_ratings_refuses_an_unknown_experiment(db):
    with pytest.raises(CommandError, match="no experiment with slug"):
        run("export_ratings", "no-such")


@pytest.mark.slow  # over 1.5 s: not in make test-quick
def test_report_prints_the_tables_and_the_screening(experiment):
    run("simulate_participants", experiment.slug, "--n", "8")
    experiment.screen_study_threshold = 40
    experiment.save()
    assert "left out: 8 simulated participants" in run("report", experiment.slug)
    text = run("report", experiment.slug, "--simulated")
    assert "NOTICE: 8 of 8 participants are SIMULATED" in text
    assert "Before screening: computed over 8 participants" in text
    assert "After screening: computed over 6 participants" in text
    assert "ground_truth - rnn" in text and "Model: anova_rm" in text
    assert text.count("excluded ") == 2


@pytest.mark.slow  # over 1.5 s: not in make test-quick
def test_report_json_agrees_with_the_export(experiment):
    run("simulate_participants", experiment.slug, "--n", "5")
    data = json.loads(run("report", experiment.slug, "--json", "--simulated"))
    rows = list(csv.DictReader(io.StringIO(run("export_ratings", experiment.slug, "--simulated"))))
    for condition in data["before"]["conditions"]:
        scores = [float(r["score"]) for r in rows if r["condition"] == condition["condition"]]
        assert condition["mean"] == pytest.approx(sum(scores) / len(scores), abs=1e-9)
    assert data["n_participants"] == 5 and data["n_simulated"] == 5


def test_report_with_no_ratings_says_what_is_missing(experiment):
    text = run("report", experiment.slug)
    assert "need at least 2 participants" in text
    data = json.loads(run("report", experiment.slug, "--json"))
    assert data["before"] is None and data["n_participants"] == 0


def test_a_simulated_participant_says_so_wherever_it_is_named(
    experiment, client, django_user_model
):
    run("simulate_participants", experiment.slug, "--n", "1")
    person = Participant.objects.get()
    assert str(person) == f"{person.code} (simulated)"
    client.force_login(django_user_model.objects.create_superuser("admin", "a@example.org", "pw"))
    for model in ("participant", "response", "rating"):
        content = client.get(f"/admin/evaluation/{model}/").content.decode()
        assert "(simulated)" in content or 'class="field-simulated"' in content, model
    assert "(simulated) page 1" in client.get("/admin/evaluation/response/").content.decode()
