"""``manage.py add_attention_checks``: rendered or given clips become an experiment's checks."""

import io
import shutil

import pytest

from django.core.management import CommandError, call_command

from evaluation.models import AttentionCheck, Participant
from renderer.video import probe_video


def run(*args):
    out = io.StringIO()
    call_command("add_attention_checks", *args, stdout=out)
    return out.getvalue()


@pytest.mark.slow  # over 1.5 s: not in make test-quick
def test_it_renders_one_check_per_score(experiment):
    output = run(experiment.slug, "--scores", "20", "80", "--render",
                 "--duration-s", "0.4", "--size-px", "64")  # fmt: skip
    checks = list(experiment.attention_checks.order_by("instructed_score"))
    assert [c.instructed_score for c in checks] == [20, 80]
    assert "asking for 20 (10 frames, 0.40 s)" in output
    for check in checks:
        assert check.frame_count == 10 and check.duration_s == pytest.approx(0.4)
        assert probe_video(check.mp4.path).n_frames == 10
        assert check.webm and check.poster
        assert check.token not in check.mp4.name  # the stored name is not the browser's token


@pytest.mark.slow  # over 1.5 s: not in make test-quick
def test_participants_enrolled_afterwards_meet_every_check(experiment):
    run(experiment.slug, "--scores", "20", "80", "--render", "--duration-s", "0.2",
        "--size-px", "32")  # fmt: skip
    person = Participant.enrol(experiment, {}, "pytest")
    assert sorted(person.attention_pages.values()) == sorted(
        experiment.attention_checks.values_list("pk", flat=True)
    )
    sizes = sorted(len(person.clips_at(p)) for p in range(1, person.page_count + 1))
    assert sizes == [4, 5, 5]


def test_it_takes_given_files(experiment, clips, tmp_path):
    shutil.copy(clips["mp4"], tmp_path / "attention-30.mp4")
    shutil.copy(clips["poster"], tmp_path / "attention-30.png")
    run(experiment.slug, "--scores", "30", "--from", str(tmp_path))
    check = AttentionCheck.objects.get()
    assert check.frame_count == 25 and check.poster and not check.webm


def test_a_missing_file_or_bad_score_or_slug_is_refused(experiment, tmp_path):
    with pytest.raises(CommandError, match="no such file"):
        run(experiment.slug, "--scores", "30", "--from", str(tmp_path))
    with pytest.raises(CommandError, match="0..100"):
        run(experiment.slug, "--scores", "101", "--render")
    with pytest.raises(CommandError, match="no experiment"):
        run("nope", "--scores", "30", "--render")
    assert not AttentionCheck.objects.exists()


def test_the_sliders_starting_value_is_refused(experiment):
    with pytest.raises(CommandError, match="where the sliders start"):
        run(experiment.slug, "--scores", str(experiment.slider_start), "--render")


def test_a_score_the_experiments_design_cannot_ask_for_is_refused(experiment, clips, tmp_path):
    experiment.design = "pairwise"
    experiment.save()
    with pytest.raises(CommandError, match="a pair page's check asks for its own clip"):
        run(experiment.slug, "--scores", "30", "--render")
    shutil.copy(clips["mp4"], tmp_path / "attention-100.mp4")
    run(experiment.slug, "--scores", "100", "--from", str(tmp_path))  # MUSHRA's 50 rule: not here
    assert AttentionCheck.objects.get().instructed_score == 100


@pytest.mark.slow  # a render
def test_a_single_stimulus_check_is_rendered_with_its_category(experiment):
    experiment.design = "acr"
    experiment.save()
    run(experiment.slug, "--scores", "25", "--render", "--duration-s", "0.2", "--size-px", "32")
    person = Participant.enrol(experiment, {}, "pytest")
    assert person.page_count == 3 * 4 + 1
    (position,) = person.attention_pages
    ((_, clip),) = person.clips_at(int(position))
    assert clip.instructed_score == 25
