"""Building the procedural corpus end to end (eSpeak NG, motion rules, files), and the CLI."""

import json
import re

import numpy as np
import pytest

from synthesis.cli import cli
from synthesis.corpus import procedural
from synthesis.corpus.grammar import Grammar
from synthesis.corpus.store import MOTION_GRID, Corpus, build_procedural
from synthesis.motion.measures import measure
from synthesis.words.embeddings import load_default
from synthesis.words.text import prepare_words, tokenise
from synthesis.words.timing import Word


@pytest.fixture(scope="module")
def tiny_corpus(tmp_path_factory):
    return build_procedural(
        tmp_path_factory.mktemp("c") / "corpus", n_utterances=30, seed=5, workers=2
    )


def test_every_word_the_grammar_makes_is_in_the_glove_vocabulary():
    vectors = load_default()
    grammar = Grammar(np.random.default_rng(0))
    unknown = set()
    for _ in range(3000):
        words = tokenise(grammar.utterance().text()).words
        timed = [Word(w, i, i + 0.5) for i, w in enumerate(words)]
        unknown |= {w.word for w in prepare_words(timed, vectors) if w.word not in vectors}
    assert not unknown


@pytest.mark.slow
def test_a_built_corpus_has_timed_words_motion_audio_and_a_split(tiny_corpus):
    corpus = Corpus.open(tiny_corpus.root)
    assert corpus.procedural and "PROCEDURAL DATA" in corpus.manifest["notice"]
    assert len(corpus) == 30 and len(corpus.manifest["speakers"]) == 13
    for u in corpus.utterances:
        assert 2.0 <= u.duration_s <= 10.0
        assert u.motion.fps == 100 and u.motion.n_frames == round(u.duration_s * 100)
        assert u.words[0].start_s >= 0 and u.words[-1].end_s <= u.duration_s + 1e-6
        assert u.audio_path.stat().st_size > 44 + 2 * 16000
    sizes = [len(corpus.split(s)) for s in ("train", "val", "test")]
    assert sizes == [24, 3, 3]


@pytest.mark.slow
def test_the_build_is_deterministic_whatever_the_number_of_workers(tiny_corpus, tmp_path):
    again = build_procedural(tmp_path / "again", n_utterances=30, seed=5, workers=1)
    assert again.fingerprint() == tiny_corpus.fingerprint()
    a, b = tiny_corpus.utterances[7], again.utterances[7]
    np.testing.assert_array_equal(a.motion.data, b.motion.data)


def nudged_motion(*args, **kwargs):
    """The procedural motion with every sample moved by one ulp, as another CPU's vector units
    might compute it (module-level, so that the build's worker processes can unpickle it)."""
    return np.nextafter(procedural.generate_motion(*args, **kwargs), np.inf)


@pytest.mark.slow
def test_samples_an_ulp_apart_store_the_same_motion_and_fingerprint(tmp_path):
    plain = build_procedural(tmp_path / "plain", n_utterances=6, seed=5, workers=2)
    nudged = build_procedural(
        tmp_path / "nudged", n_utterances=6, seed=5, workers=2, motion_rules=nudged_motion
    )
    for a, b in zip(plain.utterances, nudged.utterances, strict=True):
        np.testing.assert_array_equal(a.motion.data, b.motion.data)
    assert nudged.fingerprint() == plain.fingerprint()
    steps = plain.utterances[0].motion.data.astype(np.float64) / MOTION_GRID
    np.testing.assert_allclose(steps, np.round(steps), atol=1e-2)  # stored on the grid


@pytest.mark.slow
def test_a_one_split_build_makes_that_split_of_the_whole_build(tiny_corpus, tmp_path):
    test_only = build_procedural(
        tmp_path / "test-only", n_utterances=30, seed=5, workers=2, split="test"
    )
    assert test_only.partial == "test" and tiny_corpus.partial is None
    assert [u.id for u in test_only.utterances] == [u.id for u in tiny_corpus.split("test")]
    assert test_only.split("train") == [] and test_only.summary()["partial"]["of"] == 30
    assert test_only.fingerprint("test") == tiny_corpus.fingerprint("test")
    assert test_only.fingerprint() != tiny_corpus.fingerprint()
    assert tiny_corpus.fingerprint("val") != tiny_corpus.fingerprint("test")
    whole = tiny_corpus.split("test")[0]
    np.testing.assert_array_equal(test_only[whole.id].motion.data, whole.motion.data)


@pytest.mark.slow
def test_build_unless_whole_keeps_a_whole_corpus_and_replaces_a_one_split_build(
    tiny_corpus, tmp_path, capsys
):
    args = ["corpus", "build", "--n", "5", "--seed", "5", "--quiet", "--no-audio"]
    out = tmp_path / "c"
    assert cli([*args, "--out", str(out), "--split", "test"]) == 0
    assert "partial     the test split only, of a 5-utterance build" in capsys.readouterr().out
    assert cli([*args, "--out", str(out), "--unless-whole"]) == 0
    assert Corpus.open(out).partial is None and len(Corpus.open(out)) == 5
    assert cli([*args, "--out", str(out), "--unless-whole"]) == 0
    assert "keeping" in capsys.readouterr().out


@pytest.mark.slow
def test_corpus_info_prints_size_duration_speakers_and_split(tiny_corpus, capsys):
    assert cli(["corpus", "info", str(tiny_corpus.root)]) == 0
    out = capsys.readouterr().out
    assert "PROCEDURAL DATA" in out
    assert "utterances  30 (30 with audio)" in out
    assert "speakers    13: spk01 (3)" in out
    assert "train 24 / val 3 / test 3" in out
    assert re.search(r"head        spread \d+\.\d deg .*, speed \d+\.\d deg/s", out)
    assert cli(["corpus", "info", str(tiny_corpus.root), "--json"]) == 0
    head = json.loads(capsys.readouterr().out)["head_motion"]
    expected = measure(u.motion for u in tiny_corpus.utterances)
    assert head["spread_deg"] == expected.spread_deg > 0
    assert head["speed_deg_per_s"] == expected.speed_deg_per_s > 0


@pytest.mark.slow
def test_features_summarises_one_utterances_input(tiny_corpus, capsys):
    uid = tiny_corpus.split("test")[0].id
    assert (
        cli(
            [
                "features",
                "--corpus",
                str(tiny_corpus.root),
                "--utterance",
                uid,
                "--kind",
                "repeated",
            ]
        )
        == 0
    )
    out = capsys.readouterr().out
    assert f"utterance {uid} (PROCEDURAL DATA)" in out
    assert "x 50 dims" in out and "unknown     none" in out


def test_corpus_info_on_a_folder_that_is_not_a_corpus_fails_clearly(tmp_path, capsys):
    assert cli(["corpus", "info", str(tmp_path)]) == 2
    assert "no manifest.json" in capsys.readouterr().err


def test_build_refuses_to_replace_an_existing_corpus(tiny_corpus, capsys):
    assert cli(["corpus", "build", "--out", str(tiny_corpus.root), "--n", "3", "--quiet"]) == 2
    assert "already exists" in capsys.readouterr().err


def test_build_rejects_a_non_positive_count():
    with pytest.raises(SystemExit):
        cli(["corpus", "build", "--n", "0"])
