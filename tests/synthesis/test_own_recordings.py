"""The whole study on your own recordings: a folder of made-up BVH + WAV + timing files, imported,
two tiny models trained on it, the study's stimuli made from it, and a survey that serves them."""

import json
import re
from io import StringIO

import pytest

from django.core.management import call_command

from evaluation import actions
from synthesis.cli import cli
from tests.synthesis.recordings import TIMING_WRITERS, write_recording

UTTERANCES = [
    [("yes", 0.3, 0.7), ("i", 0.8, 0.9), ("think", 0.9, 1.3), ("so", 1.3, 1.8)],
    [("no", 0.2, 0.6), ("not", 0.7, 1.0), ("really", 1.0, 1.6), ("well", 2.0, 2.4)],
    [("maybe", 0.4, 0.9), ("we", 1.0, 1.2), ("can", 1.2, 1.5), ("go", 1.5, 2.0), ("yes", 2.2, 2.7)],
]


@pytest.fixture
def recordings(tmp_path):
    """Six takes of two speakers, 3 to 4.25 s, with audio, timings in every format in turn."""
    root = tmp_path / "recordings"
    formats = list(TIMING_WRITERS)
    for index in range(6):
        speaker = ("alice", "bob")[index % 2]
        words = UTTERANCES[index % len(UTTERANCES)]
        duration_s = 3.0 + 0.25 * index
        timing = formats[index % len(formats)]
        write_recording(root / speaker, f"take{index:02d}", words, duration_s, timing, seed=index)
    return root


@pytest.mark.slow
@pytest.mark.django_db
@pytest.mark.engine_independent  # the pipeline; its import is tested on both databases
def test_a_folder_of_recordings_becomes_a_survey_that_serves_their_clips(
    recordings, tmp_path, settings, capsys, client
):
    from evaluation.models import Experiment
    from renderer.render import RenderSettings
    from stimuli.study import CONDITIONS, build
    from synthesis.corpus.store import Corpus

    corpus, models, cache = tmp_path / "corpus", tmp_path / "models", tmp_path / "cache"
    assert cli(["corpus", "import", str(recordings), "--out", str(corpus), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["totals"]["imported"] == 6 and report["corpus"]["split"] == {
        "train": 4, "val": 1, "test": 1,
    }  # fmt: skip

    fast = ["--epochs", "1", "--batch-size", "4", "--threads", "1", "--quiet"]
    data = ["--corpus", str(corpus), "--cache", str(cache)]
    rnn = ["--model", "rnn", "--arch", "8F-8R", "--out", str(models / "rnn.pt")]
    encdec = ["--model", "encdec", "--hidden", "8", "--out", str(models / "encdec.pt")]
    assert cli(["train", *data, *fast, *rnn]) == 0
    assert "the model will not be good" in capsys.readouterr().err
    assert cli(["train", *data, *fast, *encdec]) == 0
    capsys.readouterr()
    evaluate = ["evaluate", *data, "--models-dir", str(models), "--models", "rnn", "encdec"]
    assert cli([*evaluate, "--json"]) == 0
    evaluation = json.loads(capsys.readouterr().out)
    assert evaluation["n_sequences"] == 1 and "need at least 2 sequences" in evaluation["note"]

    options = dict(workers=1, log=lambda message: None, render=RenderSettings(size_px=64))
    manifest, _ = build(
        corpus, models, tmp_path / "stimuli", n_phrases=1, min_s=2, max_s=6, **options
    )
    settings.MEDIA_ROOT = tmp_path / "media"
    call_command("import_experiment", str(manifest), "--open", stdout=StringIO())

    experiment = Experiment.objects.get()
    (phrase,) = experiment.phrases.all()
    (test_utterance,) = Corpus.open(corpus).split("test")
    assert phrase.key == test_utterance.id and phrase.text == test_utterance.transcript
    participant = actions.enrol(experiment, {}, "ua")
    client.post(f"/p/{participant.code}/start/")
    page = client.get(participant.get_absolute_url())
    assert page.status_code == 200 and b"Phrase 1 / 1" in page.content
    tokens = re.findall(r"/m/([\w-]+)\.mp4", page.content.decode())
    assert len(set(tokens)) == len(CONDITIONS)
    clip = client.get(f"/m/{tokens[0]}.mp4")
    assert clip.status_code == 200 and clip["Content-Type"] == "video/mp4"
    assert len(b"".join(clip.streaming_content)) > 1000


def test_the_stimuli_command_says_how_to_ask_for_fewer_phrases(recordings, tmp_path, capsys):
    from stimuli.cli import cli as stimuli_cli

    assert cli(["corpus", "import", str(recordings), "--out", str(tmp_path / "c"), "--json"]) == 0
    capsys.readouterr()
    argv = ["study", "--corpus", str(tmp_path / "c"), "--out", str(tmp_path / "stimuli")]
    assert stimuli_cli(argv) == 2
    err = capsys.readouterr().err
    assert (
        "the test split has 0 utterances of 5 to 9 s with audio; the study's experiment needs 9"
        in err
    )
    assert "(--phrases, --min-s and --max-s ask for other ones)" in err
    with pytest.raises(SystemExit):
        stimuli_cli([*argv, "--phrases", "0"])
    assert "--phrases must be at least 1" in capsys.readouterr().err
