"""synthesis.learning.networks and .checkpoints: the architecture grammar, parameter counts, the
models, checkpoints."""

import math

import numpy as np
import pytest
import torch

from synthesis.learning.checkpoints import LoadedModel, load_checkpoint, save_checkpoint
from synthesis.learning.networks import (
    EncoderDecoder,
    EncoderDecoderConfig,
    HeadMotionRNN,
    Layer,
    RNNConfig,
    count_parameters,
    parse_arch,
)
from synthesis.motion.maths import NormStats

# Table 4.5 of the study.
TABLE_4_5_ARCHS = (
    "100R 200R 300R 200F-100R 300F-200R 200R-100R 200R-200R 300F-200F-100R 200F-200F-200R "
    "300F-200R-100R 300F-200R-200R 300F-200F-100F-100R 200F-100F-100R-100R 200F-200F-200R-100R "
    "300F-300F-200R-200R 300F-200F-100F-100F-100R 300F-200F-100F-100R-100R "
    "300F-200F-200F-200R-100R 300F-200F-200R-100R-100R 300F-300F-300R-200R-100R"
).split()


def hand_count(arch: str, input_dim: int = 300, outputs: int = 12) -> int:
    """PyTorch's formula: Linear n_in*n + n; a BiLSTM direction 4H(n_in + H) + 2*4H (b_ih, b_hh)."""
    total, width = 0, input_dim
    for token in arch.split("-"):
        units, kind = int(token[:-1]), token[-1]
        if kind == "F":
            total += width * units + units
            width = units
        else:
            total += 2 * (4 * units * (width + units) + 2 * 4 * units)
            width = 2 * units
    return total + width * outputs + outputs


def test_parse_arch_reads_the_study_best():
    assert parse_arch("300F-200R-200R") == [Layer("F", 300), Layer("R", 200), Layer("R", 200)]


@pytest.mark.parametrize(
    "name", ["300X", "", "-200R", "200R-", "0F", "200r", "R", "300F--200R", " 100R"]
)
def test_it_rejects_malformed_architecture_names(name):
    with pytest.raises(ValueError, match="architecture"):
        parse_arch(name)


@pytest.mark.parametrize(
    ("arch", "expected", "study_millions"),
    [
        # 90,300 + 2*401,600 + 2*481,600 + 4,812
        ("300F-200R-200R", 90_300 + 803_200 + 963_200 + 4_812, 1.86),
        # 2*(4*100*(300+100) + 800) + 200*12 + 12
        ("100R", 321_600 + 2_412, 0.32),
    ],
)
def test_parameter_count_matches_the_hand_count(arch, expected, study_millions):
    model = HeadMotionRNN(RNNConfig(arch=arch, input_dim=300))
    assert count_parameters(model) == expected == hand_count(arch)
    # Keras had one LSTM bias vector where PyTorch has two; both round to the study's figure.
    keras = expected - sum(2 * 4 * int(t[:-1]) for t in arch.split("-") if t.endswith("R"))
    assert round(expected / 1e6, 2) == round(keras / 1e6, 2) == study_millions


@pytest.mark.parametrize("arch", TABLE_4_5_ARCHS)
def test_every_study_architecture_builds_and_predicts_12_features(arch):
    model = HeadMotionRNN(RNNConfig(arch=arch, input_dim=300)).eval()
    assert count_parameters(model) == hand_count(arch)
    assert model(torch.zeros(2, 7, 300)).shape == (2, 7, 12)


def test_weights_are_xavier_uniform_and_biases_zero(seed):
    model = HeadMotionRNN(RNNConfig(arch="300F-200R", input_dim=300))
    first = model.layers[0].weight.detach()
    assert float(first.abs().max()) <= math.sqrt(6 / (300 + 300)) + 1e-6
    assert float(model.layers[1].forward_lstm.bias_ih_l0.detach().abs().sum()) == 0.0
    assert float(model.output.bias.detach().abs().sum()) == 0.0


def test_padding_does_not_change_a_sequence_prediction(seed):
    model = HeadMotionRNN(RNNConfig(arch="8F-8R-8R", input_dim=5)).eval()
    short, long = torch.randn(1, 6, 5), torch.randn(1, 10, 5)
    padded = torch.cat([torch.cat([short, torch.zeros(1, 4, 5)], dim=1), long])
    out = model(padded, torch.tensor([6, 10]))
    torch.testing.assert_close(out[0, :6], model(short)[0])
    torch.testing.assert_close(out[1], model(long)[0])


@pytest.mark.parametrize("attention", [False, True])
def test_encoder_decoder_emits_the_frames_asked_for(seed, attention):
    config = EncoderDecoderConfig(
        input_dim=5, hidden=8, attention=attention, use_durations=attention
    )
    model = EncoderDecoder(config).eval()
    words, lengths = torch.randn(2, 4, 5), torch.tensor([4, 2])
    durations, timing = torch.rand(2, 4), torch.rand(2, 9, 2)
    free = model(words, lengths, 9, durations_s=durations, timing=timing)
    assert free.shape == (2, 9, 12)
    forced = model(
        words, lengths, 9, targets=torch.randn(2, 9, 12), durations_s=durations, timing=timing
    )
    assert forced.shape == (2, 9, 12)


def test_teacher_forcing_on_own_outputs_reproduces_free_running(seed):
    model = EncoderDecoder(EncoderDecoderConfig(input_dim=5, hidden=8, attention=True)).eval()
    words, lengths = torch.randn(1, 3, 5), torch.tensor([3])
    free = model(words, lengths, 6)
    forced = model(words, lengths, 6, targets=free)
    torch.testing.assert_close(forced, free)


def test_encoder_decoder_with_durations_needs_timing(seed):
    model = EncoderDecoder(EncoderDecoderConfig(input_dim=5, hidden=8, use_durations=True))
    with pytest.raises(ValueError, match="use_durations"):
        model(torch.randn(1, 3, 5), torch.tensor([3]), 4)


def _loaded(model, kind, config) -> LoadedModel:
    return LoadedModel(
        kind=kind,
        model=model.eval(),
        config=config,
        input_kind="interpolated",
        target="absolute",
        embedding={"name": "tiny", "dim": 5, "fingerprint": "abc"},
        norm_out=NormStats(np.zeros(12), np.ones(12)),
        train_variance=np.full(12, 2.0),
        mean_pose=np.arange(6.0),
        seed=7,
        data_fingerprint="corpus-fp",
        metrics={"val_loss": 0.5},
        split_fingerprints={"test": "test-fp"},
    )


@pytest.mark.parametrize("kind", ["rnn", "encdec", "encdec_attention"])
def test_a_checkpoint_round_trips_and_predicts_identically(seed, tmp_path, kind):
    if kind == "rnn":
        config = RNNConfig(arch="8F-8R", input_dim=5)
        model = HeadMotionRNN(config)
    else:
        config = EncoderDecoderConfig(input_dim=5, hidden=8, attention=kind != "encdec")
        model = EncoderDecoder(config)
    path = save_checkpoint(tmp_path / "m.pt", _loaded(model, kind, config))
    loaded = load_checkpoint(path)
    assert loaded.kind == kind and loaded.config == config and loaded.seed == 7
    assert loaded.metrics == {"val_loss": 0.5} and loaded.data_fingerprint == "corpus-fp"
    assert loaded.split_fingerprints == {"test": "test-fp"}
    np.testing.assert_array_equal(loaded.train_variance, np.full(12, 2.0))
    assert not loaded.model.training
    x, lengths = torch.randn(2, 6, 5), torch.tensor([6, 4])
    with torch.no_grad():
        if kind == "rnn":
            torch.testing.assert_close(loaded.model(x, lengths), model(x, lengths), rtol=0, atol=0)
        else:
            torch.testing.assert_close(
                loaded.model(x, lengths, 5), model(x, lengths, 5), rtol=0, atol=0
            )


def test_loading_a_file_that_is_not_a_checkpoint_names_it(tmp_path):
    path = tmp_path / "other.pt"
    torch.save({"weights": torch.zeros(2)}, path)
    with pytest.raises(ValueError, match="other.pt is not a headmotion-checkpoint/1"):
        load_checkpoint(path)
    with pytest.raises(FileNotFoundError, match="missing.pt"):
        load_checkpoint(tmp_path / "missing.pt")
