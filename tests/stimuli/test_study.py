"""stimuli.study: from a tiny corpus and tiny models to a manifest that import_experiment stores."""

import json
from io import StringIO
from types import SimpleNamespace

import imageio_ffmpeg
import pytest

from django.core.management import call_command

from stimuli.cli import cli
from stimuli.pipeline import ClipSpec, motion_for
from stimuli.study import (
    CONDITIONS,
    STUDY_SLUG,
    StimuliError,
    build,
    choose_phrases,
    condition_motions,
    definition,
)

# The tiny corpus's test split: two utterances of 2.45 s and 2.92 s (seed 0, 20 utterances).
TINY_PHRASES = dict(n_phrases=2, min_s=2.0, max_s=3.5)


def fake_corpus(durations, audio=True):
    utterances = [
        SimpleNamespace(id=f"u{i}", duration_s=d, audio_path="a.wav" if audio else None)
        for i, d in enumerate(durations)
    ]
    return SimpleNamespace(split=lambda name: utterances if name == "test" else [])


def test_it_draws_phrases_of_the_right_length_with_audio_in_corpus_order():
    corpus = fake_corpus([4.0, 5.0, 6.5, 9.0, 9.5, 7.0, 8.0])
    picks = choose_phrases(corpus, n=3)
    assert all(5.0 <= u.duration_s <= 9.0 for u in picks)
    assert [u.id for u in picks] == sorted(u.id for u in picks)
    assert [u.id for u in choose_phrases(corpus, n=3)] == [u.id for u in picks]


def test_it_says_how_many_phrases_the_test_split_has_when_too_few():
    with pytest.raises(StimuliError, match="has 2 utterances of 5 to 9 s with audio; .* needs 9"):
        choose_phrases(fake_corpus([5.5, 6.0, 12.0]))
    with pytest.raises(StimuliError, match="has 0 utterances"):
        choose_phrases(fake_corpus([5.5, 6.0], audio=False), n=1)


def test_the_default_render_settings_leave_the_stamp_as_it_was():
    from renderer.render import RenderSettings
    from stimuli.study import _changed_settings

    assert _changed_settings(RenderSettings()) == {}
    assert _changed_settings(RenderSettings(size_px=64)) == {"size_px": 64}


def test_the_command_line_reports_a_folder_that_is_no_corpus(tmp_path, capsys):
    assert cli(["study", "--corpus", str(tmp_path / "nothing"), "--out", str(tmp_path)]) == 2
    error = capsys.readouterr().err
    assert error.startswith("error: ") and "not a corpus" in error


@pytest.fixture(scope="module")
def tiny_corpus(tmp_path_factory):
    from synthesis.corpus.store import build_procedural

    return build_procedural(
        tmp_path_factory.mktemp("corpus") / "corpus", n_utterances=20, seed=0, workers=2
    )


@pytest.fixture(scope="module")
def tiny_models(tiny_corpus, tmp_path_factory):
    """rnn.pt and encdec.pt trained for one epoch on the tiny corpus with GloVe 6B 50-d."""
    from synthesis.learning.dataset import prepare
    from synthesis.learning.train import TrainConfig, train
    from synthesis.words.embeddings import load_default

    folder = tmp_path_factory.mktemp("models")
    data = prepare(tiny_corpus, load_default(), cache_dir=None)
    common = dict(batch_size=8, max_epochs=1, progress=False, threads=1)
    train(TrainConfig(model="rnn", arch="8F-8R", out=str(folder / "rnn.pt"), **common), data)
    train(TrainConfig(model="encdec", hidden=8, out=str(folder / "encdec.pt"), **common), data)
    return folder


@pytest.mark.slow
def test_the_command_line_says_when_the_corpus_has_too_few_phrases(
    tiny_corpus, tiny_models, tmp_path, capsys
):
    argv = ["study", "--corpus", str(tiny_corpus.root), "--models", str(tiny_models)]
    assert cli([*argv, "--out", str(tmp_path / "stimuli")]) == 2
    assert capsys.readouterr().err.startswith("error: the test split has ")
    assert not (tmp_path / "stimuli").exists()


@pytest.mark.slow  # its tiny_models fixture trains two models
def test_the_command_makes_each_motion_as_the_apps_clip_jobs_do(tiny_corpus, tiny_models, tmp_path):
    """``python -m stimuli study`` and the app's tasks (which take :func:`definition`) make every
    condition's motion from the same inputs by the same function: the same frames."""
    import numpy as np

    study = definition(tiny_corpus.root, tiny_models, tmp_path / "app", **TINY_PHRASES)
    utterances = choose_phrases(tiny_corpus, 2, min_s=2.0, max_s=3.5)
    checkpoints = {m: tiny_models / name for _, _, m, name in study.conditions if m}
    for index, (utterance, phrase) in enumerate(zip(utterances, study.phrases, strict=True)):
        motions = condition_motions(utterance, index, checkpoints, tmp_path / f"{index}.npz")
        for name, _role, model, checkpoint in study.conditions:
            as_the_app = ClipSpec(  # the fields a study ClipJob carries to its worker
                timings=phrase.timings,
                audio=phrase.audio,
                n_frames=motions[name].n_frames,
                model=model,
                checkpoint=tiny_models / checkpoint if model else None,
                random_words_seed=phrase.random_words_seed,
                motion_path=None if model else phrase.motion,
            )
            assert np.array_equal(motion_for(as_the_app).data, motions[name].data), name


@pytest.mark.slow
@pytest.mark.django_db
@pytest.mark.engine_independent  # the build; its import is tested on both databases
def test_the_built_stimuli_import_as_the_studys_experiment(
    tiny_corpus, tiny_models, tmp_path, settings
):
    from evaluation.models import Experiment, Stimulus
    from renderer.render import RenderSettings

    settings.MEDIA_ROOT = tmp_path / "media"
    out = tmp_path / "stimuli"
    options = dict(workers=1, log=lambda message: None, render=RenderSettings(size_px=64))
    manifest, rebuilt = build(tiny_corpus.root, tiny_models, out, **options, **TINY_PHRASES)
    assert rebuilt and manifest == out / "manifest.json"
    stamp = json.loads((out / "stamp.json").read_text())
    assert stamp["render"] == {"size_px": 64}
    assert build(tiny_corpus.root, tiny_models, out, **options, **TINY_PHRASES) == (manifest, False)

    call_command("import_experiment", str(manifest), "--open", stdout=StringIO())

    experiment = Experiment.objects.get()
    utterances = tiny_corpus.split("test")
    assert experiment.slug == STUDY_SLUG and experiment.status == Experiment.Status.OPEN
    assert experiment.phrases_per_participant == 2 and experiment.scale == "study"
    assert list(experiment.conditions.values_list("name", "role")) == [
        (name, role) for name, role, _ in CONDITIONS
    ]
    phrases = list(experiment.phrases.order_by("key"))
    assert [p.key for p in phrases] == sorted(u.id for u in utterances)
    for phrase in phrases:
        utterance = next(u for u in utterances if u.id == phrase.key)
        assert phrase.text == utterance.transcript
        assert phrase.timings == [[w.word, w.start_s, w.end_s] for w in utterance.words]
        assert phrase.audio and (settings.MEDIA_ROOT / phrase.audio.name).is_file()
        stimuli = list(Stimulus.objects.filter(phrase=phrase))
        assert len(stimuli) == len(CONDITIONS)
        assert len({s.frame_count for s in stimuli}) == 1
        assert abs(stimuli[0].frame_count - utterance.duration_s * 25) <= 1
        for stimulus in stimuli:
            for field in (stimulus.mp4, stimulus.webm, stimulus.poster):
                assert (settings.MEDIA_ROOT / field.name).is_file()
        # Blind by size too: the clips our renderer made are padded to one size per kind, and
        # each still decodes to the phrase's frame count.
        for kind in ("mp4", "webm", "poster"):
            files = [settings.MEDIA_ROOT / getattr(s, kind).name for s in stimuli]
            assert len({f.stat().st_size for f in files}) == 1, kind
            if kind != "poster":
                for f in files:
                    frames, _ = imageio_ffmpeg.count_frames_and_secs(str(f))
                    assert frames == stimuli[0].frame_count


@pytest.mark.slow
def test_a_clip_that_does_not_render_fails_the_build_naming_it(tiny_corpus, tiny_models, tmp_path):
    import shutil

    from renderer.render import RenderSettings
    from stimuli.study import ClipsFailed
    from synthesis.corpus.store import Corpus

    corpus = Corpus.open(shutil.copytree(tiny_corpus.root, tmp_path / "corpus"))
    broken, kept = choose_phrases(corpus, n=2, min_s=2.0, max_s=3.5)
    broken.audio_path.write_bytes(b"RIFF, but not a WAV file")  # its 4 clips cannot get audio
    out = tmp_path / "stimuli"
    said = []
    options = dict(workers=2, log=said.append, render=RenderSettings(size_px=64))
    with pytest.raises(ClipsFailed, match=rf"4 of 8 clips did not render, in {out}: ") as failure:
        build(corpus.root, tiny_models, out, **options, **TINY_PHRASES)
    for name, _, _ in CONDITIONS:
        assert f"{broken.id}/{name}: " in str(failure.value)
        assert f"{kept.id}/{name}" not in str(failure.value)
        assert (out / kept.id / f"{name}.mp4").is_file()  # the others are kept
        assert not (out / broken.id / f"{name}.mp4").exists()
    assert sum("FAILED" in line for line in said) == 4
    assert not (out / "manifest.json").exists() and not (out / "stamp.json").exists()
