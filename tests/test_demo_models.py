"""scripts/demo.py's check that the models were trained on the corpus it shows: by the test
split's fingerprint they record, which a one-split build shares with the whole corpus."""

import pytest

from scripts import demo
from synthesis.learning import checkpoints
from tests.synthesis.test_corpus import write_corpus


@pytest.fixture
def corpus(tmp_path, monkeypatch):
    corpus = write_corpus(tmp_path / "corpus")
    monkeypatch.setattr(demo, "CORPUS", corpus.root)
    monkeypatch.setattr(demo, "MODELS", tmp_path / "models")
    (tmp_path / "models").mkdir()
    for name in ("rnn", "encdec"):
        (tmp_path / "models" / f"{name}.pt").touch()
    return corpus


def recording(monkeypatch, checkpoint: dict) -> None:
    """Every checkpoint the demo reads is ``checkpoint``."""
    monkeypatch.setattr(checkpoints, "read_checkpoint", lambda path: checkpoint)


def test_models_that_record_the_test_split_are_checked_by_it(corpus, monkeypatch, capsys):
    split_fingerprints = {"test": corpus.fingerprint("test"), "train": "other"}
    recording(
        monkeypatch,
        {"data_fingerprint": "a-bigger-corpus", "split_fingerprints": split_fingerprints},
    )
    assert demo.trained_on(checkpoints.read_checkpoint(None), corpus) == (
        corpus.fingerprint("test"),
        corpus.fingerprint("test"),
    )
    demo.ensure_models(procedural=True)
    assert "warning" not in capsys.readouterr().out


def test_older_models_are_checked_by_the_whole_corpus(corpus, monkeypatch, capsys):
    recording(monkeypatch, {"data_fingerprint": corpus.fingerprint()})
    demo.ensure_models(procedural=True)
    assert "warning" not in capsys.readouterr().out


def test_models_of_another_test_split_are_warned_about_or_refused(corpus, monkeypatch, capsys):
    recording(monkeypatch, {"data_fingerprint": "x", "split_fingerprints": {"test": "elsewhere"}})
    demo.ensure_models(procedural=True)
    out = capsys.readouterr().out
    assert (
        "warning:" in out
        and f"trained on corpus elsewhere, this corpus is {corpus.fingerprint('test')}" in out
    )
    with pytest.raises(SystemExit, match="error: .* trained on corpus elsewhere"):
        demo.ensure_models(procedural=False)
