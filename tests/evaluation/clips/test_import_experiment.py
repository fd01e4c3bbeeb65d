"""The import_experiment command: a good manifest is stored; any bad one leaves nothing behind."""

from io import StringIO

import pytest

from django.core.management import CommandError, call_command

from evaluation import actions
from evaluation.models import Condition, Experiment, Phrase, Response, Stimulus
from tests.evaluation.factories import manifest_data, write_manifest

pytestmark = pytest.mark.django_db


def run_import(path, *flags):
    out = StringIO()
    call_command("import_experiment", str(path), *flags, stdout=out)
    return out.getvalue()


def stored_files(media_root):
    return (
        sorted(p.name for p in media_root.rglob("*") if p.is_file()) if media_root.exists() else []
    )


def assert_nothing_stored(media_root):
    assert Experiment.objects.count() == 0
    assert Stimulus.objects.count() == 0
    assert stored_files(media_root) == []


def test_it_imports_a_good_manifest_and_prints_the_link(tmp_path, clips, media_root):
    output = run_import(write_manifest(tmp_path, manifest_data(clips)), "--open")
    experiment = Experiment.objects.get()
    assert output.strip().splitlines()[-1] == f"/s/{experiment.code}/"
    assert experiment.status == "open" and experiment.scale == "study"
    assert experiment.code != experiment.slug
    assert list(experiment.conditions.values_list("name", "role")) == [
        ("ground_truth", "reference"), ("rnn", "system"),
        ("random_rnn", "system"), ("encoder_decoder", "system"),
    ]  # fmt: skip
    assert Phrase.objects.count() == 3 and Stimulus.objects.count() == 12
    stimulus = Stimulus.objects.first()
    assert (stimulus.frame_count, stimulus.duration_s) == (25, 1.0)
    assert stimulus.mp4.name == f"stimuli/{stimulus.token}.mp4"
    assert stimulus.webm.name == f"stimuli/{stimulus.token}.webm"
    assert stimulus.mp4.read() == clips["mp4"].read_bytes()
    assert Phrase.objects.first().timings == [["phrase", 0.1, 0.4], ["number", 0.45, 0.8]]
    # 12 stimuli x (mp4, webm, poster) + 3 phrase audio files, none named after a condition.
    files = stored_files(media_root)
    assert len(files) == 39
    assert not any(name in f for f in files for name in ("truth", "rnn", "encoder", "utt"))


def test_owner_gives_the_experiment_to_a_staff_account(tmp_path, clips, django_user_model):
    researcher = django_user_model.objects.create_user("ana", password="pw", is_staff=True)
    django_user_model.objects.create_user("visitor", password="pw")
    path = write_manifest(tmp_path, manifest_data(clips))
    for name in ("nobody", "visitor"):
        with pytest.raises(CommandError, match=f"--owner '{name}': no staff account"):
            run_import(path, "--owner", name)
    assert not Experiment.objects.exists()  # refused before anything was stored
    run_import(path, "--owner", "ana")
    assert Experiment.objects.get().owner == researcher


def test_without_open_the_experiment_is_a_draft(tmp_path, clips):
    run_import(write_manifest(tmp_path, manifest_data(clips)))
    assert Experiment.objects.get().status == "draft"


def test_paths_are_relative_to_the_manifest_folder(tmp_path, clips):
    data = manifest_data(clips, phrase_count=1)
    for files in data["phrases"][0]["stimuli"].values():
        files["mp4"] = "../" + clips["mp4"].parent.name + "/one.mp4"
    folder = clips["mp4"].parent.parent / "manifest-folder"
    folder.mkdir(exist_ok=True)
    run_import(write_manifest(folder, data))
    assert Stimulus.objects.count() == 4


def break_unknown_condition(data):
    data["phrases"][1]["stimuli"]["wavenet"] = data["phrases"][1]["stimuli"]["rnn"]
    return "phrases[1].stimuli.wavenet: unknown condition"


def break_missing_condition(data):
    del data["phrases"][2]["stimuli"]["rnn"]
    return "phrases[2].stimuli: missing condition 'rnn'"


def break_missing_file(data):
    data["phrases"][0]["stimuli"]["rnn"]["mp4"] = "nowhere/clip.mp4"
    return "phrases[0].stimuli.rnn.mp4: file not found:"


def break_role(data):
    data["conditions"][3]["role"] = "baseline"
    return "conditions[3].role: must be one of reference, system, anchor, got 'baseline'"


def break_bands(data):
    data["score_bands"] = "likert"
    return "score_bands: must be one of study, bs1534, got 'likert'"


def break_slider(data):
    data["slider_start"] = 150
    return "slider_start: must be between 0 and 100, got 150"


def break_per_participant(data):
    data["phrases_per_participant"] = 9
    return "phrases_per_participant: must be between 1 and the 3 phrases given, got 9"


def break_timings(data):
    data["phrases"][1]["timings"] = [["late", 0.5, 0.9], ["early", 0.1, 0.3]]
    return "phrases[1].timings[1]: times must be in order and non-overlapping"


def break_duplicate_key(data):
    data["phrases"][2]["key"] = data["phrases"][0]["key"]
    return "phrases[2].key: duplicate phrase key 'utt-0000'"


def break_missing_title(data):
    del data["title"]
    return "title: missing"


@pytest.mark.parametrize(
    "breaker",
    [
        break_unknown_condition, break_missing_condition, break_missing_file, break_role,
        break_bands, break_slider, break_per_participant, break_timings, break_duplicate_key,
        break_missing_title,
    ],
)  # fmt: skip
def test_a_bad_manifest_is_reported_with_its_json_path_and_stores_nothing(
    breaker, tmp_path, clips, media_root
):
    data = manifest_data(clips)
    expected = breaker(data)
    with pytest.raises(CommandError) as caught:
        run_import(write_manifest(tmp_path, data), "--open")
    assert expected in str(caught.value)
    assert_nothing_stored(media_root)


def test_it_reports_every_problem_at_once(tmp_path, clips):
    data = manifest_data(clips)
    expected = [break_role(data), break_bands(data), break_missing_file(data)]
    with pytest.raises(CommandError) as caught:
        run_import(write_manifest(tmp_path, data))
    assert all(message in str(caught.value) for message in expected)


def test_it_refuses_a_phrase_whose_clips_differ_by_more_than_a_frame(tmp_path, clips, media_root):
    data = manifest_data(clips)
    data["phrases"][2]["stimuli"]["encoder_decoder"]["mp4"] = str(clips["long_mp4"])
    with pytest.raises(
        CommandError,
        match=r"phrases\[2\]: its clips differ in length by more than one frame \(.*encoder_decoder.mp4: 35 frames",
    ):
        run_import(write_manifest(tmp_path, data))
    assert_nothing_stored(media_root)


def test_it_refuses_a_file_ffmpeg_cannot_read(tmp_path, clips, media_root):
    data = manifest_data(clips)
    data["phrases"][0]["stimuli"]["rnn"]["mp4"] = str(clips["text"])
    with pytest.raises(CommandError, match=r"phrases\[0\].stimuli.rnn.mp4: ffmpeg cannot read"):
        run_import(write_manifest(tmp_path, data))
    assert_nothing_stored(media_root)


@pytest.mark.parametrize(
    "text, problem", [("{not json", "not valid JSON"), ("[1, 2]", "JSON object")]
)
def test_it_refuses_a_file_that_is_not_a_manifest(tmp_path, text, problem):
    path = tmp_path / "manifest.json"
    path.write_text(text)
    with pytest.raises(CommandError, match=problem):
        run_import(path)


def test_a_failure_while_storing_removes_the_files_already_copied(
    tmp_path, clips, media_root, monkeypatch
):
    def fail(*args, **kwargs):
        raise RuntimeError("disk full")

    original_save = Stimulus.save
    calls = {"n": 0}

    def save_then_fail(self, *args, **kwargs):
        calls["n"] += 1
        if calls["n"] == 5:
            fail()
        return original_save(self, *args, **kwargs)

    monkeypatch.setattr(Stimulus, "save", save_then_fail)
    with pytest.raises(RuntimeError, match="disk full"):
        run_import(write_manifest(tmp_path, manifest_data(clips)))
    assert_nothing_stored(media_root)


def test_an_existing_slug_is_refused_without_replace(tmp_path, clips):
    path = write_manifest(tmp_path, manifest_data(clips))
    run_import(path)
    with pytest.raises(CommandError, match="'head-motion-test' exists; pass --replace"):
        run_import(path)
    assert Experiment.objects.count() == 1


def test_replace_swaps_the_experiment_keeping_its_link_and_dropping_old_files(
    tmp_path, clips, media_root, django_capture_on_commit_callbacks
):
    path = write_manifest(tmp_path, manifest_data(clips))
    run_import(path)
    old = Experiment.objects.get()
    old_files = set(stored_files(media_root))
    data = manifest_data(clips, phrase_count=2, title="Second version")
    with django_capture_on_commit_callbacks(execute=True):
        run_import(write_manifest(tmp_path, data), "--replace", "--open")
    new = Experiment.objects.get()
    assert (new.title, new.code, new.phrases.count()) == ("Second version", old.code, 2)
    assert not old_files & set(stored_files(media_root))
    assert Condition.objects.count() == 4


def test_replace_is_refused_once_the_experiment_has_responses(tmp_path, clips):
    path = write_manifest(tmp_path, manifest_data(clips))
    run_import(path, "--open")
    experiment = Experiment.objects.get()
    participant = actions.enrol(experiment, {}, "test")
    Response.objects.create(participant=participant, phrase=experiment.phrases.first(), position=1)
    with pytest.raises(CommandError, match="already has responses"):
        run_import(path, "--replace")
    assert Experiment.objects.get().pk == experiment.pk


def test_a_manifest_sets_the_design_and_the_mismatched_twins(tmp_path, clips, media_root):
    data = manifest_data(clips, design="appropriateness")
    data["conditions"][3]["mismatched_of"] = "rnn"  # encoder_decoder stands in for a twin
    run_import(write_manifest(tmp_path, data))
    experiment = Experiment.objects.get()
    assert experiment.design == "appropriateness"
    twin = experiment.conditions.get(name="encoder_decoder")
    assert twin.matched == experiment.conditions.get(name="rnn")
    assert [c.name for c in experiment.shown_conditions()] == ["ground_truth", "rnn", "random_rnn"]
    assert Condition.objects.filter(matched__isnull=False).count() == 1
