"""evaluation.clips.uploads: clips checked from their content, every problem listed, nothing half stored."""

import json
import zipfile
from collections import defaultdict
from pathlib import Path

import pytest

from evaluation import actions
from evaluation.clips import readiness
from evaluation.clips.uploads import UploadRejected, upload_clip, upload_zip
from evaluation.models import Phrase, Response, Stimulus
from renderer.video import probe_video
from tests.evaluation.factories import CONDITIONS
from tests.evaluation.upload_media import (
    csv_text,
    draft_experiment,
    upload_set,
    uploaded,
    zip_upload,
)

pytestmark = pytest.mark.django_db
NAMES = [name for name, _ in CONDITIONS]


@pytest.fixture(scope="session")
def files(tmp_path_factory):
    return upload_set(tmp_path_factory.mktemp("upload-files"))


@pytest.fixture
def empty(db):
    return draft_experiment()


def stored_files(media_root: Path) -> set[Path]:
    return {p for p in media_root.rglob("*") if p.is_file()} if media_root.exists() else set()


def good_rows(phrases=("p1", "p2")) -> list[list[str]]:
    """Per phrase a clip per condition: the 1 s clip, the 1.04 s one for the encoder-decoder."""
    return [
        [key, name, "b.mp4" if name == "encoder_decoder" else "a.mp4", f"the text of {key}"]
        for key in phrases
        for name in NAMES
    ]


def csv_zip(tmp_path, files, rows, header=("phrase", "condition", "file", "text"), extra=None):
    members = {"clips.csv": csv_text(rows, header), "a.mp4": files["a"], "b.mp4": files["b"]}
    return zip_upload(tmp_path / "clips.zip", {**members, **(extra or {})})


def rejected(call, *args, **kwargs) -> list[str]:
    with pytest.raises(UploadRejected) as info:
        call(*args, **kwargs)
    return info.value.problems


# Good uploads ------------------------------------------------------------------------------------


def test_a_csv_zip_stores_every_clip_padded_to_one_size_per_phrase(
    tmp_path, files, empty, media_root
):
    assert files["a"].stat().st_size != files["b"].stat().st_size
    stored = upload_zip(empty, csv_zip(tmp_path, files, good_rows()))

    assert (stored.clips, stored.phrases) == (8, ["p1", "p2"])
    assert Phrase.objects.get(experiment=empty, key="p2").text == "the text of p2"
    sizes = defaultdict(set)
    for stimulus in Stimulus.objects.filter(phrase__experiment=empty).select_related("phrase"):
        sizes[stimulus.phrase.key].add(stimulus.mp4.size)
        assert stimulus.frame_count == (26 if stimulus.condition.name == "encoder_decoder" else 25)
    assert {key: len(found) for key, found in sizes.items()} == {"p1": 1, "p2": 1}
    assert len(stored_files(media_root)) == 8
    assert readiness.check(empty) == []


def test_a_manifest_zip_is_read_as_import_experiment_reads_it(tmp_path, files, empty):
    manifest = {
        "slug": "ignored", "title": "ignored", "phrases_per_participant": 1,
        "conditions": [{"name": name, "role": role} for name, role in CONDITIONS],
        "phrases": [{
            "key": "m1", "text": "a manifest phrase", "timings": [["a", 0.0, 0.5]],
            "stimuli": {name: {"mp4": "clips/a.mp4", "webm": "clips/a.webm",
                               "poster": "clips/poster.png"} for name in NAMES},
        }],
    }  # fmt: skip
    archive = zip_upload(tmp_path / "m.zip", {
        "study/manifest.json": json.dumps(manifest), "study/clips/a.mp4": files["a"],
        "study/clips/a.webm": files["a_webm"], "study/clips/poster.png": files["poster"],
    })  # fmt: skip
    upload_zip(empty, archive)
    phrase = Phrase.objects.get(experiment=empty)
    assert (phrase.key, phrase.timings) == ("m1", [["a", 0.0, 0.5]])
    assert all(s.webm and s.poster for s in phrase.stimuli.all())
    assert readiness.check(empty) == []


def test_clips_added_one_by_one_keep_the_phrase_one_size(
    files, empty, media_root, django_capture_on_commit_callbacks
):
    for name, clip in zip(NAMES, ("a", "b", "a", "b"), strict=True):
        with django_capture_on_commit_callbacks(execute=True):
            upload_clip(empty, "p1", name, {"mp4": uploaded(files[clip])}, text="one by one")
        sizes = {s.mp4.size for s in Stimulus.objects.filter(phrase__key="p1")}
        assert len(sizes) == 1
    # The smaller clips were stored anew, padded; the files they replace are gone.
    assert len(stored_files(media_root)) == 4
    for stimulus in Stimulus.objects.all():  # padding changed no frame
        assert probe_video(Path(stimulus.mp4.path)).n_frames == stimulus.frame_count
    assert readiness.check(empty) == []


def test_a_clip_replaces_the_stored_clip_of_its_condition(
    files, empty, media_root, django_capture_on_commit_callbacks
):
    upload_clip(empty, "p1", "rnn", {"mp4": uploaded(files["a"])}, text="t")
    token = Stimulus.objects.get().token
    with django_capture_on_commit_callbacks(execute=True):
        upload_clip(empty, "p1", "rnn", {"mp4": uploaded(files["b"])})
    stimulus = Stimulus.objects.get()
    assert (stimulus.token, stimulus.frame_count) == (token, 26)
    assert len(stored_files(media_root)) == 1


# Each kind of problem, with the file it is in, and nothing stored ------------------------------


def test_a_bad_zip_lists_every_problem_with_its_file_and_stores_nothing(
    tmp_path, files, empty, media_root
):
    rows = good_rows(["p1", "p2", "p3"])
    rows[1][2] = "text.mp4"  # p1 rnn: a text file named .mp4
    rows = [
        r for r in rows if not (r[0] == "p2" and r[1] == "random_rnn")
    ]  # p2: a missing condition
    rows[-1][2] = "long.mp4"  # p3 encoder_decoder: 35 frames against 25
    archive = csv_zip(
        tmp_path, files, rows, extra={"text.mp4": files["text"], "long.mp4": files["long"]}
    )

    problems = rejected(upload_zip, empty, archive)

    assert problems == [
        "clips.zip › text.mp4: not a video (ffmpeg cannot decode it as MP4)",
        "phrase 'p2': no clip for condition 'random_rnn'",
        "phrase 'p3': its clips differ in length by more than one frame (clips.zip › a.mp4: "
        "25 frames; clips.zip › long.mp4: 35 frames)",
    ]
    assert Phrase.objects.count() == 0 and Stimulus.objects.count() == 0
    assert stored_files(media_root) == set()


@pytest.mark.parametrize(
    "clip, problem",
    [
        ("text", "rnn.mp4 (MP4): not a video (ffmpeg cannot decode it as MP4)"),
        (
            "large",
            "rnn.mp4 (MP4): frame size 320x240, but 240x240 as the experiment's stored clips",
        ),
        ("fast", "rnn.mp4 (MP4): 30 frames per second, but 25 as the experiment's stored clips"),
        ("silent", "rnn.mp4 (MP4): it has no audio, and the experiment's stored clips have audio"),
        ("vp9", "rnn.mp4 (MP4): the video is VP9; an MP4 clip must be H.264"),
        ("long", "phrase 'utt-0000': its clips differ in length by more than one frame"),
    ],
)
def test_a_clip_unlike_the_stored_ones_is_refused(files, experiment, media_root, clip, problem):
    before = stored_files(media_root)
    problems = rejected(
        upload_clip, experiment, "utt-0000", "rnn", {"mp4": uploaded(files[clip], "rnn.mp4")}
    )
    assert len(problems) == 1 and problems[0].startswith(problem)
    assert stored_files(media_root) == before
    assert Stimulus.objects.get(phrase__key="utt-0000", condition__name="rnn").frame_count == 25


def test_the_first_clips_of_an_experiment_set_the_format_for_the_rest(tmp_path, files, empty):
    rows = good_rows(["p1"])
    rows[2][2] = "large.mp4"
    archive = csv_zip(tmp_path, files, rows, extra={"large.mp4": files["large"]})
    assert rejected(upload_zip, empty, archive) == [
        "clips.zip › large.mp4: frame size 320x240, but 240x240 as clips.zip › a.mp4"
    ]


def test_a_webm_must_hold_vp9_and_a_poster_must_be_a_png(files, empty, media_root):
    problems = rejected(upload_clip, empty, "p1", "rnn", {
        "mp4": uploaded(files["a"]), "webm": uploaded(files["b"], "b.webm"),
        "poster": uploaded(files["text"], "poster.png"),
    }, text="t")  # fmt: skip
    assert problems == [
        "b.webm (WebM): the video is H.264; a WebM clip must be VP9",
        "poster.png (poster): not an image (a poster must be a PNG)",
    ]
    assert stored_files(media_root) == set()


def test_an_upload_over_the_size_limit_is_refused_unread(files, empty, settings, media_root):
    settings.STIMULUS_UPLOAD_MAX_BYTES = files["a"].stat().st_size - 1
    problems = rejected(upload_clip, empty, "p1", "rnn", {"mp4": uploaded(files["a"])}, text="t")
    assert len(problems) == 1 and "over the upload limit" in problems[0]
    assert problems[0].startswith("a.mp4: ")
    assert stored_files(media_root) == set() and Phrase.objects.count() == 0


def test_a_zip_that_unpacks_past_the_limit_is_refused(tmp_path, files, empty, settings):
    settings.STIMULUS_UPLOAD_MAX_BYTES = 1024 * 1024
    archive = csv_zip(tmp_path, files, good_rows(["p1"]), extra={"zeros.bin": b"\0" * 8_000_000})
    assert archive.size < 1024 * 1024
    assert rejected(upload_zip, empty, archive) == [
        "clips.zip: unpacks to 7.7 MiB, over the upload limit of 1.0 MiB"
    ]


def test_a_zip_with_too_many_files_is_refused(tmp_path, files, empty, settings):
    settings.STIMULUS_UPLOAD_MAX_FILES = 3
    archive = csv_zip(tmp_path, files, good_rows(["p1"]), extra={"x.txt": "x", "y.txt": "y"})
    assert rejected(upload_zip, empty, archive) == ["clips.zip: 5 files, over the limit of 3"]


def test_a_zip_whose_member_lies_about_its_size_is_refused(tmp_path, files, empty):
    path = tmp_path / "lies.zip"
    csv_zip(tmp_path, files, good_rows(["p1"]))
    (tmp_path / "clips.zip").rename(path)
    with zipfile.ZipFile(path, "a", zipfile.ZIP_DEFLATED) as archive:
        archive.writestr("big.bin", b"\0" * 100_000)
    data = bytearray(path.read_bytes())
    # Rewrite big.bin's declared size (local header and central directory) to 10 bytes.
    with zipfile.ZipFile(path) as archive:
        info = archive.getinfo("big.bin")
    central = data.rfind(b"PK\x01\x02", 0, data.rfind(b"big.bin"))
    for offset in (info.header_offset + 22, central + 24):
        data[offset : offset + 4] = (10).to_bytes(4, "little")
    path.write_bytes(bytes(data))
    # zipfile stops at the declared size, so the member fails its CRC check instead.
    problems = rejected(upload_zip, empty, uploaded(path, "lies.zip"))
    assert problems == [
        "lies.zip › big.bin: cannot be unpacked (damaged, or an unsupported compression)"
    ]


@pytest.mark.parametrize(
    "member", ["../evil.mp4", "/etc/evil.mp4", "a/../../evil.mp4", "C:/evil.mp4", "a\\..\\evil.mp4"]
)
def test_a_member_outside_the_zip_is_refused_and_nothing_is_written_there(
    tmp_path, files, empty, member, media_root
):
    archive = csv_zip(tmp_path, files, good_rows(["p1"]), extra={member: files["a"]})
    problems = rejected(upload_zip, empty, archive)
    assert problems == [
        f"clips.zip › {member}: a path outside the ZIP (absolute, '..' or a drive); not unpacked"
    ]
    assert not (tmp_path.parent / "evil.mp4").exists()
    assert stored_files(media_root) == set()


@pytest.mark.parametrize(
    "header, rows, problem",
    [
        (("phrase", "file"), [["p1", "a.mp4"]], "clips.zip › clips.csv: line 1: missing column(s) condition"),
        (("phrase", "condition", "file", "colour"), [], "clips.zip › clips.csv: line 1: unknown column(s) colour"),
        (None, [["p1", "rnn", ""]], "clips.zip › clips.csv, line 2: empty file"),
        (None, [["p1", "rnn", "a.mp4", "t", "extra"]], "clips.zip › clips.csv, line 2: 5 values for 4 columns"),
        (None, [["p1", "rnn", "missing.mp4", "t"]], "clips.zip › clips.csv, line 2: file 'missing.mp4' is not in the ZIP"),
        (None, [["p1", "vocoder", "a.mp4", "t"]], "clips.zip › clips.csv, line 2: unknown condition 'vocoder' (the experiment's: 'ground_truth', 'rnn', 'random_rnn', 'encoder_decoder')"),
        (None, [["p1", "rnn", "a.mp4", ""]], "clips.zip › clips.csv, line 2: unknown phrase 'p1': give its text to add it to the experiment"),
        (None, [["p1", "rnn", "a.mp4", "t"], ["p1", "rnn", "a.mp4", "t"]], "clips.zip › clips.csv, line 3: a second clip for phrase 'p1' and condition 'rnn'"),
        (None, [["p1", "rnn", "a.mp4", "t"], ["p1", "random_rnn", "a.mp4", "u"]], "clips.zip › clips.csv, line 3: another text for phrase 'p1' than an earlier row gives"),
    ],
)  # fmt: skip
def test_bad_csv_rows_are_named_by_line(tmp_path, files, empty, media_root, header, rows, problem):
    header = header or ("phrase", "condition", "file", "text")
    problems = rejected(upload_zip, empty, csv_zip(tmp_path, files, rows, header))
    assert any(p.startswith(problem) for p in problems), problems
    assert Phrase.objects.count() == 0 and stored_files(media_root) == set()


def test_a_zip_without_an_index_or_not_a_zip_at_all_is_refused(tmp_path, files, empty):
    assert rejected(upload_zip, empty, zip_upload(tmp_path / "x.zip", {"a.mp4": files["a"]})) == [
        "clips.zip: no manifest.json and no .csv listing the clips (phrase,condition,file)"
    ]
    assert rejected(upload_zip, empty, uploaded(files["a"], "clips.zip")) == [
        "clips.zip: not a ZIP file"
    ]


def test_a_manifest_in_the_zip_is_checked_and_its_problems_named(tmp_path, files, empty):
    manifest = {
        "slug": "x", "title": "x", "phrases_per_participant": 1,
        "conditions": [{"name": "ground_truth", "role": "system"}],
        "phrases": [{"key": "m1", "text": "t", "stimuli": {"ground_truth": {"mp4": "../a.mp4"}}}],
    }  # fmt: skip
    archive = zip_upload(tmp_path / "m.zip", {"manifest.json": json.dumps(manifest)})
    problems = rejected(upload_zip, empty, archive)
    assert problems[0].startswith(
        "clips.zip › manifest.json: phrases[0].stimuli.ground_truth.mp4: file not found"
    )


def test_a_manifest_condition_with_another_role_is_refused(tmp_path, files, empty):
    manifest = {
        "slug": "x", "title": "x", "phrases_per_participant": 1,
        "conditions": [{"name": name, "role": "anchor"} for name in NAMES],
        "phrases": [{"key": "m1", "text": "t",
                     "stimuli": {name: {"mp4": "a.mp4"} for name in NAMES}}],
    }  # fmt: skip
    archive = zip_upload(
        tmp_path / "m.zip", {"manifest.json": json.dumps(manifest), "a.mp4": files["a"]}
    )
    problems = rejected(upload_zip, empty, archive)
    assert problems[0] == (
        "clips.zip › manifest.json: condition 'ground_truth' has the role 'anchor', "
        "the experiment's 'reference'"
    )


def test_the_stimuli_of_an_experiment_with_responses_are_not_changed(files, experiment, media_root):
    participant = actions.enrol(experiment, {}, "test")
    Response.objects.create(participant=participant, phrase=experiment.phrases.first(), position=1)
    before = stored_files(media_root)
    problems = rejected(upload_clip, experiment, "utt-0000", "rnn", {"mp4": uploaded(files["a"])})
    assert problems == [
        "Head Motion Survey: phrase(s) 'utt-0000' of 'head-motion-test' are in the pages of "
        "participants, and someone has answered: their clips cannot change (no clip is "
        "replaced, added or padded again); give the new clips to a new phrase (a new key), or "
        "make a new experiment"
    ]
    assert stored_files(media_root) == before


@pytest.mark.parametrize(
    "index, content, problem",
    [
        ("clips.csv", "phrase,condition,file\np1,rnn,a.mp4\x00\n", "clips.zip › clips.csv: holds NUL bytes"),
        ("clips.csv", "phrase,condition,file\np1,rnn,\"" + "x" * 200_000 + "\"\n", "clips.zip › clips.csv: not a readable CSV"),
        ("clips.csv", f"phrase,condition,file,text\n{'k' * 101},rnn,a.mp4,t\n", "clips.zip › clips.csv, line 2: a phrase key of 1 to 100"),
        ("manifest.json", "[" * 100_000, "clips.zip › manifest.json: nested too deeply to read"),
    ],
)  # fmt: skip
def test_hostile_index_files_get_a_problem_not_an_error(
    tmp_path, files, empty, index, content, problem
):
    archive = zip_upload(tmp_path / "h.zip", {index: content, "a.mp4": files["a"]})
    problems = rejected(upload_zip, empty, archive)
    assert problems[0].startswith(problem), problems
    assert Phrase.objects.count() == 0


def test_a_bad_file_named_by_several_rows_is_reported_once(tmp_path, files, empty):
    rows = [["p1", name, "text.mp4", "t"] for name in NAMES]
    archive = csv_zip(tmp_path, files, rows, extra={"text.mp4": files["text"]})
    assert rejected(upload_zip, empty, archive) == [
        "clips.zip › text.mp4: not a video (ffmpeg cannot decode it as MP4)"
    ]


def test_a_failure_while_storing_leaves_the_stored_clips_as_they_were(
    tmp_path, files, experiment, media_root, monkeypatch, django_capture_on_commit_callbacks
):
    before = {path: path.read_bytes() for path in stored_files(media_root)}
    rows_before = list(Stimulus.objects.values_list("pk", "mp4", "frame_count"))
    original_save, calls = Stimulus.save, {"n": 0}

    def save_then_fail(self, *args, **kwargs):
        calls["n"] += 1
        if calls["n"] == 3:
            raise RuntimeError("disk full")
        return original_save(self, *args, **kwargs)

    monkeypatch.setattr(Stimulus, "save", save_then_fail)
    rows = [["utt-0000", name, "b.mp4", ""] for name in NAMES]  # larger: the phrase is re-padded
    with django_capture_on_commit_callbacks(execute=True), pytest.raises(RuntimeError):
        upload_zip(experiment, csv_zip(tmp_path, files, rows))
    assert list(Stimulus.objects.values_list("pk", "mp4", "frame_count")) == rows_before
    assert {path: path.read_bytes() for path in stored_files(media_root)} == before
