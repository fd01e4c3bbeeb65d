"""python -m synthesis as a user runs it: machine-readable output is JSON alone on stdout."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from synthesis.cli import build_parser, cli
from synthesis.corpus.store import build_procedural

ROOT = Path(__file__).parents[2]


def run(*argv: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "synthesis", *argv], cwd=ROOT, capture_output=True, text=True
    )


def test_every_command_is_on_one_parser():
    commands = build_parser()._subparsers._group_actions[0].choices
    assert set(commands) == {
        "corpus",
        "features",
        "train",
        "evaluate",
        "synthesize",
        "sweep",
        "align",
    }


@pytest.mark.slow
def test_evaluate_json_is_only_json_on_stdout_with_warnings_on_stderr(tmp_path):
    """A model trained on another corpus makes evaluate warn; the warning must not reach stdout."""
    build_procedural(tmp_path / "trained_on", n_utterances=30, audio=False, workers=1)
    build_procedural(tmp_path / "scored_on", n_utterances=30, seed=1, audio=False, workers=1)
    models = tmp_path / "models"
    fast = ["--epochs", "1", "--threads", "1", "--quiet", "--batch-size", "8", "--arch", "8F-8R"]
    trained = ["--corpus", str(tmp_path / "trained_on"), "--cache", str(tmp_path / "cache")]
    assert cli(["train", *trained, *fast, "--out", str(models / "rnn.pt")]) == 0

    scored = ["--corpus", str(tmp_path / "scored_on"), "--cache", str(tmp_path / "cache")]
    result = run("evaluate", *scored, "--models-dir", str(models), "--models", "rnn", "--json")

    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout)
    assert {row["model"] for row in report["rows"]} >= {"rnn", "mean_pose"}
    assert "rnn was trained on other data" in result.stderr
