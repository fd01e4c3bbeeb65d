"""synthesis.learning.train: training lowers the validation loss, early stopping, resuming."""

import numpy as np
import pytest
import torch

from synthesis.learning.checkpoints import load_checkpoint, read_checkpoint, strip_checkpoint
from synthesis.learning.dataset import prepare
from synthesis.learning.losses import LossFunction
from synthesis.learning.train import TrainConfig, check_config, evaluate_loss, train
from tests.synthesis.fakes import TinyCorpus, tiny_vectors


@pytest.fixture(scope="module")
def data():
    return prepare(TinyCorpus(), tiny_vectors(), input_kind="repeated", cache_dir=None)


def tiny(**overrides) -> TrainConfig:
    values = dict(arch="16F-16R", batch_size=8, learning_rate=1e-2, max_epochs=6, patience=10)
    values.update(progress=False, threads=1, dropout=0.1)
    values.update(overrides)
    return TrainConfig(**values)


def test_training_lowers_the_validation_loss(data):
    result = train(tiny(max_epochs=8), data)
    losses = [h["val_loss"] for h in result.history]
    assert result.best_val_loss < 0.8 * losses[0]
    assert not result.loaded.model.training


def test_early_stopping_fires_and_restores_the_best_weights(data):
    # A learning rate this high stops improving within a few epochs.
    result = train(tiny(max_epochs=60, patience=2, learning_rate=0.05, min_delta=1e-3), data)
    assert result.stopped_early
    assert len(result.history) == result.best_epoch + 2 < 60
    again = evaluate_loss("rnn", result.loaded.model, data.splits["val"], LossFunction("mse"), 8)
    assert again == pytest.approx(result.best_val_loss, rel=1e-5)


def test_the_same_seed_trains_the_same_model(data):
    a = train(tiny(max_epochs=2), data)
    b = train(tiny(max_epochs=2), data)
    assert [h["val_loss"] for h in a.history] == [h["val_loss"] for h in b.history]


def test_a_resumed_run_matches_an_uninterrupted_one(data, tmp_path):
    straight = train(tiny(max_epochs=4, out=str(tmp_path / "a.pt")), data)
    train(tiny(max_epochs=2, out=str(tmp_path / "b.pt")), data)
    resumed = train(tiny(max_epochs=4, out=str(tmp_path / "b.pt"), resume=True), data)
    assert len(resumed.history) == 4
    np.testing.assert_allclose(
        [h["val_loss"] for h in resumed.history],
        [h["val_loss"] for h in straight.history],
        rtol=1e-5,
    )


def test_a_training_checkpoint_holds_the_best_weights_and_the_resume_state(data, tmp_path):
    path = tmp_path / "rnn.pt"
    result = train(tiny(max_epochs=3, out=str(path)), data)
    checkpoint = read_checkpoint(path)
    assert list(checkpoint) == [
        *("format", "model", "config", "input_kind", "target", "embedding", "norm_out"),
        *("train_variance", "mean_pose", "seed", "data_fingerprint", "split_fingerprints"),
        *("fps", "metrics", "state_dict", "created", "versions", "resume", "epoch", "best"),
    ]
    assert list(checkpoint["resume"]) == [
        *("train_config", "model_config", "model_state", "optimizer", "best", "history"),
        *("epoch", "numpy_rng", "torch_rng", "finished"),
    ]
    assert checkpoint["resume"]["finished"] and checkpoint["epoch"] == 3
    # make demo checks the test split's against a corpus built for that split only
    assert sorted(checkpoint["split_fingerprints"]) == ["test", "train", "val"]
    assert checkpoint["best"] == checkpoint["resume"]["best"]["epoch"] == result.best_epoch
    for key, value in result.loaded.model.state_dict().items():
        torch.testing.assert_close(checkpoint["state_dict"][key], value)


@pytest.mark.parametrize("model", ["encdec", "encdec_attention"])
def test_encoder_decoders_train_and_write_loadable_checkpoints(data, tmp_path, model):
    path = tmp_path / f"{model}.pt"
    result = train(tiny(model=model, hidden=16, max_epochs=2, out=str(path)), data)
    loaded = load_checkpoint(path)
    assert loaded.kind == model and loaded.metrics["epochs"] == 2
    assert loaded.embedding["dim"] == 8 and loaded.input_kind == "repeated"
    for key, value in result.loaded.model.state_dict().items():
        torch.testing.assert_close(loaded.model.state_dict()[key], value)


def test_a_stripped_checkpoint_is_smaller_still_loads_and_cannot_resume(data, tmp_path):
    path = tmp_path / "rnn.pt"
    train(tiny(max_epochs=1, out=str(path)), data)
    before = path.stat().st_size
    strip_checkpoint(path)
    assert path.stat().st_size < before
    load_checkpoint(path)
    with pytest.raises(ValueError, match="no resume state"):
        train(tiny(max_epochs=2, out=str(path), resume=True), data)


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        ({"model": "transformer"}, "unknown model"),
        ({"loss": "l1"}, "unknown loss"),
        ({"patience": 0}, "patience"),
        ({"resume": True}, "resume needs"),
    ],
)
def test_it_rejects_impossible_settings(overrides, message):
    with pytest.raises(ValueError, match=message):
        check_config(tiny(**overrides))


def test_the_angle_loss_needs_absolute_targets():
    relative = prepare(TinyCorpus(12), tiny_vectors(), target="relative", cache_dir=None)
    with pytest.raises(ValueError, match="absolute"):
        check_config(tiny(loss="angle"), relative)


@pytest.mark.slow
def test_train_and_evaluate_commands_on_a_tiny_procedural_corpus(tmp_path, capsys):
    import json

    from synthesis.cli import cli
    from synthesis.corpus.store import build_procedural

    build_procedural(tmp_path / "corpus", n_utterances=40, audio=False, workers=1)
    common = ["--corpus", str(tmp_path / "corpus"), "--cache", str(tmp_path / "cache")]
    fast = ["--epochs", "2", "--threads", "1", "--quiet", "--batch-size", "8"]
    models = tmp_path / "models"
    assert cli(["train", *common, *fast, "--arch", "8F-8R", "--out", str(models / "rnn.pt")]) == 0
    assert (
        cli(
            [
                "train",
                "--model",
                "encdec",
                "--hidden",
                "8",
                *common,
                *fast,
                "--out",
                str(models / "encdec.pt"),
            ]
        )
        == 0
    )
    capsys.readouterr()
    argv = ["evaluate", *common, "--models-dir", str(models), "--json"]
    assert cli([*argv, "--write-metrics", str(models / "metrics.json")]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["procedural"] and report["n_sequences"] == 4
    assert {row["model"] for row in report["rows"]} == {
        "mean_pose",
        "rnn",
        "rnn_random_words",
        "encdec",
    }
    assert json.loads((models / "metrics.json").read_text()) == report
