"""Published layouts imported as they are laid out: BEAT2 (SMPL-X + TextGrid + WAV), GENEA 2022 /
2023 (BVH + TSV + WAV per role folder) and ZEGGS (BVH + WAV, words from a transcript by the
aligner). Every take is tiny and made here, in the corpus's own folder tree; the head's rotation
is checked against scipy's composition of the same joints."""

import json
import wave

import numpy as np
import pytest
from praatio import textgrid
from scipy.spatial.transform import Rotation

from synthesis.cli import cli
from synthesis.corpus.importer import import_recordings_report
from synthesis.corpus.layouts import detect_layout
from synthesis.motion.smplx import NO_TRANSLATIONS, read_smplx
from synthesis.words.timing import Word
from tests.synthesis.recordings import bvh_text, random_frames, upper_body, write_wav

FPS = 30
# Two phrases 1.2 s apart: a take of two utterances under the default rule (silences >= 0.5 s).
WORDS = [
    Word("hello", 0.3, 0.7),
    Word("there", 0.8, 1.2),
    Word("how", 2.4, 2.7),
    Word("are", 2.7, 2.9),
    Word("you", 2.9, 3.3),
]
DURATION_S = 4.0


def contract_rotation(motion_data: np.ndarray) -> Rotation:
    """The motion contract's rotation, R = Rx @ Rz @ Ry, from its rx, rz, ry columns."""
    return Rotation.from_euler("XZY", motion_data[:, :3].astype(np.float64), degrees=True)


def largest_angle_deg(a: Rotation, b: Rotation) -> float:
    return float(np.degrees(np.max((a.inv() * b).magnitude())))


def write_mfa_textgrid(path, words, duration_s):
    """A TextGrid as the Montreal Forced Aligner writes it: a words tier and a phones tier."""
    grid = textgrid.Textgrid(minTimestamp=0.0, maxTimestamp=duration_s)
    entries = [(w.start_s, w.end_s, w.word) for w in words]
    grid.addTier(textgrid.IntervalTier("words", entries, 0.0, duration_s))
    phones = [(w.start_s, w.end_s, w.word[:2].upper()) for w in words]
    grid.addTier(textgrid.IntervalTier("phones", phones, 0.0, duration_s))
    grid.save(str(path), format="long_textgrid", includeBlankSpaces=True)


# -- BEAT2 ----------------------------------------------------------------------------------------


def write_beat2_take(corpus, stem, seed=0):
    """smplxflame_30/<stem>.npz, textgrid/<stem>.TextGrid, wave16k/<stem>.wav; returns poses."""
    rng = np.random.default_rng(seed)
    n_frames = round(DURATION_S * FPS)
    poses = rng.normal(0, 0.25, size=(n_frames, 165))  # every joint moves, the spine too
    for folder in ("smplxflame_30", "textgrid", "wave16k"):
        (corpus / folder).mkdir(parents=True, exist_ok=True)
    np.savez(
        corpus / "smplxflame_30" / f"{stem}.npz",
        poses=poses,
        trans=rng.normal(0, 0.01, size=(n_frames, 3)),
        betas=np.zeros(300),
        expressions=np.zeros((n_frames, 100)),
        mocap_frame_rate=np.array(FPS),
        gender=np.array("neutral"),
        model=np.array("smplx2020"),
    )
    write_mfa_textgrid(corpus / "textgrid" / f"{stem}.TextGrid", WORDS, DURATION_S)
    write_wav(corpus / "wave16k" / f"{stem}.wav", DURATION_S)
    return poses


@pytest.fixture
def beat2(tmp_path):
    corpus = tmp_path / "beat_english_v2.0.0"
    poses = {
        stem: write_beat2_take(corpus, stem, seed)
        for seed, stem in enumerate(["2_scott_0_1_1", "2_scott_0_2_2", "4_lawrence_0_1_1"])
    }
    return tmp_path, poses


def test_smplx_head_is_neck_then_head_relative_to_spine3_as_scipy_composes_it(beat2):
    root, poses = beat2
    head = read_smplx(root / "beat_english_v2.0.0/smplxflame_30/2_scott_0_1_1.npz")
    p = poses["2_scott_0_1_1"]
    expected = Rotation.from_rotvec(p[:, 36:39]) * Rotation.from_rotvec(p[:, 45:48])
    assert head.chain == ("neck", "head") and head.reference == "spine3"
    assert largest_angle_deg(contract_rotation(head.motion.data), expected) < 1e-3
    assert head.motion.fps == FPS and not np.any(head.motion.translations_mm)
    assert head.warnings == (NO_TRANSLATIONS,)


def test_beat2_takes_are_read_cut_and_named_by_speaker(beat2, tmp_path):
    root, poses = beat2
    report = import_recordings_report(root, tmp_path / "corpus")
    assert report.layout["name"] == "beat2" and "smplxflame_30" in report.layout["reason"]
    assert [f.stem for f in report.files if f.imported] == [
        "beat_english_v2.0.0/2_scott_0_1_1",
        "beat_english_v2.0.0/2_scott_0_2_2",
        "beat_english_v2.0.0/4_lawrence_0_1_1",
    ]
    corpus = report.corpus
    assert len(corpus) == 6, "each take cut in two at its 1.2-s silence"
    first, second = (corpus[f"beat_english_v2.0.0-2_scott_0_1_1-{k}"] for k in ("01", "02"))
    assert first.speaker == second.speaker == "scott"
    assert corpus["beat_english_v2.0.0-4_lawrence_0_1_1-01"].speaker == "lawrence"
    assert [w.word for w in first.words] == ["hello", "there"]
    # The cut is in the middle of the silence (1.8 s, frame 54); the words move with it.
    assert first.motion.n_frames == 54 and second.motion.n_frames == 120 - 54
    assert second.words[0] == Word("how", pytest.approx(0.6), pytest.approx(0.9))
    assert second.extra["take"] == "beat_english_v2.0.0-2_scott_0_1_1"
    p = poses["2_scott_0_1_1"][54:]
    expected = Rotation.from_rotvec(p[:, 36:39]) * Rotation.from_rotvec(p[:, 45:48])
    assert largest_angle_deg(contract_rotation(second.motion.data), expected) < 1e-3
    with wave.open(str(second.audio_path)) as handle:
        assert handle.getnframes() == round((4.0 - 1.8) * 16000)
    item = report.files[0]
    assert NO_TRANSLATIONS in item.warnings
    assert item.read["words"]["format"] == "Praat TextGrid" and item.read["pieces"]["count"] == 2
    assert "head neck > head relative to spine3 (SMPL-X)" in item.describe()
    assert "cut into 2 utterances" in item.describe()


def test_a_beat2_take_without_its_textgrid_is_skipped_saying_where_it_looked(beat2, tmp_path):
    root, _ = beat2
    (root / "beat_english_v2.0.0/textgrid/2_scott_0_2_2.TextGrid").unlink()
    report = import_recordings_report(root, tmp_path / "corpus")
    (skipped,) = report.skipped
    assert skipped.reason == "no word timings (expected textgrid/2_scott_0_2_2.TextGrid)"


# -- GENEA ----------------------------------------------------------------------------------------

TWH = {"Hips": "b_root", "Spine3": "b_spine3", "Neck": "b_neck0", "Neck1": "b_neck1"}
TWH |= {"Head": "b_head", "LeftShoulder": "b_l_shoulder"}


def write_genea_take(folder, stem, seed=0, words=WORDS):
    """<folder>/bvh/<stem>.bvh (cm), tsv/<stem>.tsv (start, end, word), wav/<stem>.wav."""
    for sub in ("bvh", "tsv", "wav"):
        (folder / sub).mkdir(parents=True, exist_ok=True)
    joints = upper_body("ZXY", scale=0.1, names=TWH)
    values, local_r, _ = random_frames(joints, n_frames=round(DURATION_S * FPS), seed=seed)
    (folder / "bvh" / f"{stem}.bvh").write_text(bvh_text(joints, values, frame_time_s=1 / FPS))
    lines = "".join(f"{w.start_s}\t{w.end_s}\t{w.word}\n" for w in words)
    (folder / "tsv" / f"{stem}.tsv").write_text(lines)
    write_wav(folder / "wav" / f"{stem}.wav", DURATION_S)
    return local_r


@pytest.fixture
def genea2023(tmp_path):
    root = tmp_path / "genea2023_dataset"
    rotations = {}
    for split in ("trn", "val"):
        for role in ("main-agent", "interloctr"):
            stem = f"{split}_2023_v0_000_{role}"
            rotations[stem] = write_genea_take(root / split / role, stem, seed=len(rotations))
    return root, rotations


def test_genea_2023_reads_both_roles_with_the_neck_chain_and_cuts_each_take(genea2023, tmp_path):
    root, rotations = genea2023
    report = import_recordings_report(root, tmp_path / "corpus", units="cm")
    assert report.layout["name"] == "genea"
    assert len(report.files) == 4 and all(f.imported for f in report.files)
    corpus = report.corpus
    assert len(corpus) == 8
    speakers = {u.id: u.speaker for u in corpus.utterances}
    assert speakers["trn-main-agent-trn_2023_v0_000_main-agent-01"] == "main-agent"
    assert speakers["val-interloctr-val_2023_v0_000_interloctr-02"] == "interloctr"
    item = next(f for f in report.files if f.stem == "trn/main-agent/trn_2023_v0_000_main-agent")
    assert item.read["motion"]["composed"] == "b_neck0 > b_neck1 > b_head relative to b_spine3"
    assert item.read["words"]["format"] == "table (tab-separated)"
    local_r = rotations["trn_2023_v0_000_main-agent"]
    expected = Rotation.from_matrix(local_r["b_neck0"] @ local_r["b_neck1"] @ local_r["b_head"])
    got = corpus["trn-main-agent-trn_2023_v0_000_main-agent-01"]
    assert largest_angle_deg(contract_rotation(got.motion.data), expected[:54]) < 1e-3
    assert [w.word for w in got.words] == ["hello", "there"]


def test_genea_2022_without_role_folders_and_speakers_from_speakers_csv(tmp_path):
    root = tmp_path / "genea2022"
    write_genea_take(root / "trn", "trn_2022_v1_000")
    write_genea_take(root / "trn", "trn_2022_v1_001", seed=1)
    (root / "speakers.csv").write_text("stem,speaker,style\ntrn_2022_v1_001,alice,chat\n")
    corpus = import_recordings_report(root, tmp_path / "corpus").corpus
    speakers = {u.id: (u.speaker, u.style) for u in corpus.utterances}
    assert speakers["trn-trn_2022_v1_000-01"] == ("unknown", "unknown")
    assert speakers["trn-trn_2022_v1_001-02"] == ("alice", "chat")


# -- ZEGGS ----------------------------------------------------------------------------------------

ZEGGS_TEXT = "Yes, I think so. We should go home now."


@pytest.fixture
def zeggs(tmp_path):
    """Two ZEGGS takes spoken by eSpeak NG, only the first with its transcript beside it, and
    the first's mirror (its BVH alone: it uses the first's audio and transcript)."""
    from synthesis.words.tts import speak

    root = tmp_path / "zeggs"
    root.mkdir()
    speech = speak(ZEGGS_TEXT)
    joints = upper_body("ZXY", scale=0.1)
    duration_s = len(speech.samples) / speech.sample_rate
    for stem in ("001_Neutral_0_x_1_0", "011_Happy_0_x_1_0", "001_Neutral_0_mirror_x_1_0"):
        if "mirror" not in stem:
            speech.write_wav(root / f"{stem}.wav")
        values, _, _ = random_frames(joints, n_frames=round(duration_s * FPS))
        (root / f"{stem}.bvh").write_text(bvh_text(joints, values, frame_time_s=1 / FPS))
    (root / "001_Neutral_0_x_1_0.txt").write_text(ZEGGS_TEXT + "\n")
    return root


def test_zeggs_words_come_from_the_aligner_and_a_take_without_transcript_is_skipped(
    zeggs, tmp_path, capsys
):
    assert cli(["corpus", "import", str(zeggs), "--out", str(tmp_path / "c"), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["layout"]["name"] == "zeggs"
    files = {f["stem"]: f for f in report["files"]}
    skipped = files["011_Happy_0_x_1_0"]
    assert not skipped["imported"]
    assert skipped["reason"].startswith("no words: no transcript (011_Happy_0_x_1_0.txt)")
    taken = files["001_Neutral_0_x_1_0"]
    assert taken["read"]["words"]["format"] == "transcript aligned (PocketSphinx)"
    # The full stop after "so" cuts the take, though eSpeak NG pauses there less than 0.5 s.
    assert taken["read"]["pieces"]["count"] == 2
    from synthesis.corpus.store import Corpus

    corpus = Corpus.open(tmp_path / "c")
    first, second = corpus["001_Neutral_0_x_1_0-01"], corpus["001_Neutral_0_x_1_0-02"]
    assert first.transcript == "yes i think so" and second.transcript == "we should go home now"
    assert first.style == "Neutral" and second.words[0].start_s < 0.6
    # The mirror is the same recording: the original's words, and the original's split.
    mirror = corpus["001_Neutral_0_mirror_x_1_0-02"]
    assert mirror.words == second.words and mirror.extra["take"] == "001_Neutral_0_x_1_0"
    split_of = {u.id: name for name in ("train", "val", "test") for u in corpus.split(name)}
    assert len({split_of[u.id] for u in corpus.utterances}) == 1


def test_zeggs_from_the_command_line_prints_the_layout_and_the_skip(zeggs, tmp_path, capsys):
    assert cli(["corpus", "import", str(zeggs), "--out", str(tmp_path / "c")]) == 0
    out, err = capsys.readouterr()
    assert out.startswith("layout zeggs (3 of 3 BVH files named as ZEGGS names them)")
    assert "takes cut at silences of at least 0.5 s and after words that end a sentence" in out
    assert "skipped 011_Happy_0_x_1_0: no words: no transcript" in err
    assert "2 imported, 1 skipped" in out and "; 4 utterances" in out
    argv = ["corpus", "import", str(zeggs), "--out", str(tmp_path / "c"), "--force"]
    assert cli([*argv, "--no-sentence-cuts"]) == 0
    out = capsys.readouterr().out
    assert "takes cut at silences of at least 0.5 s;" in out and "; 2 utterances" in out


# -- detection ------------------------------------------------------------------------------------


def test_a_folder_of_takes_matched_by_stem_is_the_plain_layout(tmp_path):
    (tmp_path / "alice").mkdir()
    (tmp_path / "alice" / "take01.bvh").write_text("")
    assert detect_layout(tmp_path)[0] == "plain"


def test_an_unknown_layout_is_refused_by_the_command_line(tmp_path, capsys):
    with pytest.raises(SystemExit):
        cli(["corpus", "import", str(tmp_path), "--out", str(tmp_path / "c"), "--layout", "x"])
    assert "invalid choice: 'x'" in capsys.readouterr().err
