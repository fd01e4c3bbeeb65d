"""The import report: per file what was read, skipped and why, warnings; totals; --json; and
what the commands say about a small corpus."""

import json

import numpy as np
import pytest

from synthesis.cli import cli
from synthesis.corpus.importer import import_recordings_report
from synthesis.corpus.store import Corpus, split_ids
from tests.synthesis.recordings import write_recording, write_wav

WORDS = [("yes", 0.2, 0.6), ("i", 0.7, 0.8), ("think", 0.8, 1.2), ("no", 1.4, 1.9)]


@pytest.fixture
def folder(tmp_path):
    root = tmp_path / "recordings"
    write_recording(root / "alice", "take01", WORDS, 2.5, timing="textgrid")
    write_recording(root / "alice", "take02", WORDS, 2.5, timing="google", audio=False)
    write_recording(root / "bob", "take03", WORDS, 2.5, timing="gentle")
    write_recording(root / "bob", "take04", WORDS, 2.5, timing="spaces")
    return root


def test_each_file_says_what_was_read_and_what_it_warns(folder, tmp_path):
    report = import_recordings_report(folder, tmp_path / "corpus")
    by_stem = {f.stem: f for f in report.files}
    assert all(f.imported for f in report.files) and len(report.corpus) == 4
    take01 = by_stem["alice/take01"]
    assert take01.read["motion"]["chain"] == ["Neck", "Neck1", "Head"]
    assert take01.read["motion"]["composed"] == "Neck > Neck1 > Head relative to Spine3"
    assert take01.read["motion"]["units"] == "cm" and take01.read["motion"]["units_guessed"]
    assert take01.read["motion"]["fps"] == 30 and take01.read["words"]["format"] == "Praat TextGrid"
    assert any("guessed cm" in w for w in take01.warnings)
    assert "no audio (.wav)" in " ".join(by_stem["alice/take02"].warnings)
    assert by_stem["alice/take02"].read["words"]["format"] == "Google Speech-to-Text"
    gentle = by_stem["bob/take03"]
    assert gentle.read["words"] == {"count": 4, "format": "Gentle", "end_s": 1.9}
    assert any("skipped 1 of 5 words that Gentle did not align" in w for w in gentle.warnings)
    assert by_stem["bob/take04"].read["words"]["format"] == "table (space-separated)"
    assert report.totals() == {
        "stems": 4, "imported": 4, "skipped": 0, "warnings": 6, "with_audio": 3,
        "words": 16, "motion_s": 10.0, "utterances": 4,
    }  # fmt: skip
    manifest = Corpus.open(tmp_path / "corpus").manifest["import"]
    assert manifest["warnings"]["alice/take02"] and manifest["relative_to"] == "auto"


def test_the_composed_nod_reaches_the_corpus_in_degrees_and_mm(folder, tmp_path):
    corpus = import_recordings_report(folder, tmp_path / "corpus").corpus
    motion = corpus["alice-take01"].motion
    frames = np.arange(motion.n_frames) / motion.fps
    nodding = (frames >= 0.2) & (frames < 0.6)
    assert np.abs(motion.rotations_deg[nodding, 0]).max() > 8  # 9 degrees over three joints
    # The neck's rotations move the head in front of the spine: millimetres, not centimetres.
    assert 2 < np.abs(motion.translations_mm[nodding, 2]).max() < 50


def test_given_units_and_a_world_reference_are_used(folder, tmp_path):
    report = import_recordings_report(folder, tmp_path / "corpus", units="cm", relative_to=None)
    take01 = next(f for f in report.files if f.stem == "alice/take01")
    assert (
        take01.read["motion"]["chain"][0] == "Hips" and not take01.read["motion"]["units_guessed"]
    )
    assert not any("guessed" in w for w in take01.warnings)


def test_motion_that_goes_on_after_the_words_is_kept_or_trimmed_and_says_which(tmp_path):
    root = tmp_path / "recordings"
    write_recording(root, "long", WORDS, 8.0, timing="textgrid")
    kept = import_recordings_report(root, tmp_path / "kept").files[0]
    assert "kept all the motion: it lasts 8.00 s but the words end at 1.90 s" in kept.warnings[-1]
    trimmed = import_recordings_report(root, tmp_path / "trimmed", trim=True)
    assert "trimmed the motion from 8.00 s to 2.90 s" in trimmed.files[0].warnings[-1]
    utterance = trimmed.corpus["long"]
    assert utterance.duration_s == pytest.approx(2.9, abs=0.04)
    import wave

    with wave.open(str(utterance.audio_path)) as handle:
        assert handle.getnframes() / handle.getframerate() == pytest.approx(2.9, abs=0.04)


def test_a_corpus_without_audio_or_big_enough_for_a_split_is_named(tmp_path):
    root = tmp_path / "recordings"
    write_recording(root, "only", WORDS, 2.5, audio=False)
    report = import_recordings_report(root, tmp_path / "corpus")
    assert any("no recording has audio" in w for w in report.warnings)
    assert any("only 1 recording(s): training needs at least 3" in w for w in report.warnings)


def test_audio_that_does_not_match_the_motion_is_reported(tmp_path):
    root = tmp_path / "recordings"
    write_recording(root, "take", WORDS, 2.5)
    write_wav(root / "take.wav", 1.0)
    (item,) = import_recordings_report(root, tmp_path / "corpus").files
    assert "audio lasts 1.00 s, the motion 2.50 s" in item.warnings


def test_the_cli_prints_what_it_read_and_the_totals(folder, tmp_path, capsys):
    assert cli(["corpus", "import", str(folder), "--out", str(tmp_path / "c")]) == 0
    out, err = capsys.readouterr()
    assert "read alice/take01: 75 frames at 30 fps (2.50 s); head Neck > Neck1 > Head" in out
    assert "4 imported, 0 skipped, 6 warnings" in out
    assert "warning alice/take02: no audio (.wav)" in err


def test_the_cli_json_report_is_json_alone(folder, tmp_path, capsys):
    argv = ["corpus", "import", str(folder), "--out", str(tmp_path / "c"), "--units", "cm"]
    assert cli([*argv, "--json"]) == 0
    out, err = capsys.readouterr()
    report = json.loads(out)
    assert report["totals"]["imported"] == 4 and report["corpus"]["utterances"] == 4
    assert report["options"]["units"] == "cm" and err == ""


def test_corpus_info_prints_plain_numbers(folder, tmp_path, capsys):
    import_recordings_report(folder, tmp_path / "corpus")
    capsys.readouterr()
    assert cli(["corpus", "info", str(tmp_path / "corpus")]) == 0
    out = capsys.readouterr().out
    assert "motion      30 fps native" in out and "[" not in out


@pytest.mark.parametrize(
    ("n", "sizes"), [(3, [1, 1, 1]), (4, [2, 1, 1]), (5, [3, 1, 1]), (2, [2, 0, 0])]
)
def test_a_small_corpus_still_gets_one_utterance_in_each_split(n, sizes):
    split = split_ids([f"u{i}" for i in range(n)], seed=0)
    assert [len(split[name]) for name in ("train", "val", "test")] == sizes


def test_features_on_a_corpus_without_a_test_split_says_what_to_do(tmp_path, capsys):
    root = tmp_path / "recordings"
    write_recording(root, "one", WORDS, 2.5)
    write_recording(root, "two", WORDS, 2.5)
    import_recordings_report(root, tmp_path / "corpus")
    argv = ["features", "--corpus", str(tmp_path / "corpus"), "--embedding", "glove-6b-50d"]
    assert cli(argv) == 2
    err = capsys.readouterr().err
    assert "the test split is empty (train 2 / val 0 / test 0)" in err
    assert "--utterance (for example one)" in err
