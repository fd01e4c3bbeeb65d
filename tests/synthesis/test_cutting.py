"""Long takes cut into utterances: where the rule cuts, what each piece holds, and that every
piece of a take lands in the take's split."""

import wave

import pytest

from synthesis.corpus.cutting import MAX_EDGE_SILENCE_S, CutRule, cut_points, cut_take
from synthesis.corpus.importer import import_recordings_report
from synthesis.corpus.store import split_groups, split_ids
from synthesis.words.timing import Word
from tests.synthesis.recordings import write_recording

FPS = 25


def words(*spans):
    return [Word(f"w{i}", start, end) for i, (start, end) in enumerate(spans)]


@pytest.mark.parametrize(
    ("silence_s", "rule", "cuts"),
    [
        (0.49, CutRule(), []),
        (0.5, CutRule(), [0]),
        (0.8, CutRule(min_silence_s=1.0), []),
        (0.8, CutRule(min_silence_s=None), []),
    ],
)
def test_a_take_is_cut_at_silences_of_at_least_the_set_length(silence_s, rule, cuts):
    assert cut_points(words((0.0, 1.0), (1.0 + silence_s, 2.0)), rule) == cuts


def test_a_sentence_end_cuts_without_a_silence_and_a_comma_does_not():
    spoken = [Word("yes,", 0.0, 0.4), Word("right.", 0.4, 0.8), Word("go", 0.8, 1.2)]
    assert cut_points(spoken, CutRule()) == [1]
    assert cut_points(spoken, CutRule(sentences=False)) == []
    assert cut_points(spoken, CutRule(), ends={0}) == [0], "ends given from a transcript"


def test_pieces_share_the_frame_in_the_middle_of_a_silence_and_carry_shifted_words():
    take = words((0.2, 1.0), (1.6, 2.0), (2.1, 2.6))
    first, second = cut_take(take, n_frames=75, fps=FPS, rule=CutRule())
    assert (first.first_frame, first.end_frame) == (0, 32)  # the middle, 1.3 s, is frame 32.5
    assert (second.first_frame, second.end_frame) == (32, 75)
    assert second.start_s == 32 / FPS and first.words == take[:1]
    assert [round(w.start_s, 6) for w in second.words] == [round(1.6 - 1.28, 6), round(0.82, 6)]


def test_a_long_silence_keeps_at_most_the_edge_on_each_side():
    take = words((0.0, 1.0), (9.0, 10.0))
    first, second = cut_take(take, n_frames=250, fps=FPS, rule=CutRule())
    assert first.end_s == pytest.approx(1.0 + MAX_EDGE_SILENCE_S)
    assert second.start_s == pytest.approx(9.0 - MAX_EDGE_SILENCE_S)
    assert second.words[0].start_s == pytest.approx(MAX_EDGE_SILENCE_S)


def test_a_take_with_nothing_to_cut_is_one_piece_of_all_its_frames():
    (piece,) = cut_take(words((0.5, 1.0), (1.1, 1.5)), n_frames=60, fps=FPS, rule=CutRule())
    assert (piece.first_frame, piece.end_frame, piece.start_s) == (0, 60, 0.0)


def test_split_groups_is_split_ids_when_each_id_is_its_own_take():
    ids = [f"u{i:02d}" for i in range(23)]
    assert split_groups({i: i for i in ids}, seed=3) == split_ids(ids, seed=3)


LONG_TAKE = [("yes", 0.2, 0.6), ("no", 1.4, 1.8), ("well", 2.6, 3.0), ("so", 3.8, 4.2)]


def test_every_piece_of_a_take_lands_in_its_split(tmp_path):
    root = tmp_path / "recordings"
    for index in range(10):
        write_recording(root / "alice", f"take{index:02d}", LONG_TAKE, 4.5, seed=index)
    report = import_recordings_report(root, tmp_path / "corpus", units="cm")
    corpus = report.corpus
    assert len(corpus) == 40 and report.totals()["utterances"] == 40
    split_of = {u.id: name for name in ("train", "val", "test") for u in corpus.split(name)}
    by_take: dict[str, set[str]] = {}
    for utterance in corpus.utterances:
        by_take.setdefault(utterance.extra["take"], set()).add(split_of[utterance.id])
    assert len(by_take) == 10 and all(len(splits) == 1 for splits in by_take.values())
    assert {name: len(corpus.split(name)) for name in ("train", "val", "test")} == {
        "train": 32, "val": 4, "test": 4,
    }  # fmt: skip
    piece = corpus["alice-take03-02"]  # "no", 1.4 to 1.8 s: cut in the middle of each silence
    assert piece.extra["piece"] == {"index": 2, "of": 4, "start_s": 1.0, "end_s": 2.2}
    with wave.open(str(piece.audio_path)) as handle:
        assert handle.getnframes() / handle.getframerate() == pytest.approx(1.2, abs=1e-3)
    manifest = corpus.manifest["import"]
    assert manifest["cut_rule"].startswith("takes cut at silences of at least 0.5 s")
