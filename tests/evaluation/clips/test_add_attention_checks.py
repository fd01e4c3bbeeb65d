"""``manage.py add_attention_checks``: rendered or given clips become an experiment's checks."""

import io
import shutil

import pytest

from django.core.management import CommandError, call_command

from evaluation import actions
from evaluation.clips import attention_checks
from evaluation.models import AttentionCheck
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
    person = actions.enrol(experiment, {}, "pytest")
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
    person = actions.enrol(experiment, {}, "pytest")
    assert person.page_count == 3 * 4 + 1
    (position,) = person.attention_pages
    ((_, clip),) = person.clips_at(int(position))
    assert clip.instructed_score == 25


def add_long_phrase(experiment, clips):
    """A fourth phrase whose clips last 1.4 s (35 frames) where the others' last 1 s (25)."""
    from django.core.files import File
    from django.core.files.storage import default_storage

    from evaluation.models import Phrase, Stimulus

    phrase = Phrase.objects.create(experiment=experiment, key="utt-long", text="a longer phrase")
    for condition in experiment.conditions.all():
        stimulus = Stimulus(phrase=phrase, condition=condition, duration_s=1.4, frame_count=35)
        with open(clips["long_mp4"], "rb") as handle:
            stimulus.mp4.name = default_storage.save(f"stimuli/{stimulus.token}.mp4", File(handle))
        stimulus.save()
    return phrase


@pytest.mark.slow  # renders
def test_a_rendered_check_is_as_long_as_each_phrases_clips(experiment, clips):
    long_phrase = add_long_phrase(experiment, clips)
    output = run(experiment.slug, "--scores", "20", "--render", "--size-px", "32")
    assert "asking for 20 (25-35 frames, each phrase's at that phrase's length)" in output
    check = AttentionCheck.objects.get()
    by_phrase = {clip.phrase.key: clip for clip in check.clips.all()}
    assert sorted(by_phrase) == ["utt-0000", "utt-0001", "utt-0002", "utt-long"]
    for key, clip in by_phrase.items():
        frames = 35 if key == "utt-long" else 25
        assert clip.frame_count == frames == probe_video(clip.mp4.path).n_frames
        assert clip.duration_s == pytest.approx(frames / 25, abs=0.02)
        assert clip.mp4.size == clip.phrase.stimuli.first().mp4.size  # padded with its page
    assert check.frame_count == 25  # the median phrase's, for phrases added later
    person = actions.enrol(experiment, {}, "pytest", seed=3)
    (position,) = person.attention_pages
    shown = [c for _, c in person.clips_at(int(position))]
    assert len({round(c.duration_s, 1) for c in shown}) == 1  # the check is as long as its page
    assert attention_checks.length_warnings(experiment) == []
    assert long_phrase.attention_clips.get().own_frame_count == 35


@pytest.mark.slow  # renders
def test_one_length_for_every_phrase_is_warned_of_where_it_stands_out(experiment, clips):
    add_long_phrase(experiment, clips)
    err = io.StringIO()
    call_command(
        "add_attention_checks", experiment.slug, "--scores", "20", "--render",
        "--duration-s", "0.4", "--size-px", "32", stdout=io.StringIO(), stderr=err,
    )  # fmt: skip
    (warning,) = attention_checks.length_warnings(experiment)
    assert "asking for 20 is not as long as the clips of 4 phrase(s)" in warning
    assert (
        "utt-long (0.40 s against 1.40 s)" in warning
        and "utt-0000 (0.40 s against 1.00 s)" in warning
    )
    assert warning in err.getvalue()


def test_a_check_given_at_its_pages_length_is_not_warned_of(experiment, clips, tmp_path):
    shutil.copy(clips["mp4"], tmp_path / "attention-30.mp4")
    run(experiment.slug, "--scores", "30", "--from", str(tmp_path))
    assert attention_checks.length_warnings(experiment) == []
    shutil.copy(clips["long_mp4"], tmp_path / "attention-40.mp4")
    run(experiment.slug, "--scores", "40", "--from", str(tmp_path))
    (warning,) = attention_checks.length_warnings(experiment)
    assert "asking for 40" in warning and "3 phrase(s)" in warning


def test_a_rendered_check_needs_clips_to_follow(db):
    from evaluation.models import Experiment

    Experiment.objects.create(slug="empty", title="Empty")
    with pytest.raises(CommandError, match="has no clips yet"):
        run("empty", "--scores", "20", "--render")
