"""stimuli.pipeline: text -> speech and timings -> motion -> clip, and motion files -> clip."""

import imageio_ffmpeg
import numpy as np
import pytest

from stimuli import pipeline
from synthesis.motion.files import save_motion
from synthesis.motion.maths import Motion

SMALL = {"size_px": 64}


@pytest.fixture(scope="module")
def spoken(tmp_path_factory):
    return pipeline.speak_phrase("Yes, I think so.", tmp_path_factory.mktemp("tts") / "p.wav")


def test_speak_phrase_gives_audio_timings_and_frames(spoken):
    assert spoken.audio.stat().st_size > 1000
    assert [w for w, _, _ in spoken.timings] == ["yes", "i", "think", "so"]
    assert spoken.n_frames == pipeline.frames_for(pipeline.wav_seconds(spoken.audio))


def test_text_with_no_words_is_refused(tmp_path):
    with pytest.raises(pipeline.ClipError, match="'  ...  '"):
        pipeline.speak_phrase("  ...  ", tmp_path / "x.wav")


def test_a_clip_takes_one_source_of_motion(spoken):
    with pytest.raises(pipeline.ClipError, match="not both"):
        pipeline.ClipSpec(spoken.timings, spoken.audio, spoken.n_frames)


@pytest.mark.slow
@pytest.mark.parametrize("model", ["rnn", "rnn_random_words", "encdec"])
def test_a_model_clip_has_the_phrases_length(spoken, tmp_path, model):
    spec = pipeline.ClipSpec(
        spoken.timings, spoken.audio, spoken.n_frames, model=model, random_words_seed=1,
        render=SMALL,
    )  # fmt: skip
    seen = []
    clip = pipeline.make_clip(spec, tmp_path, progress=lambda done, total: seen.append(done))
    assert clip.n_frames == spoken.n_frames == seen[-1]
    frames, _ = imageio_ffmpeg.count_frames_and_secs(str(clip.mp4))
    assert frames == spoken.n_frames
    assert clip.webm.stat().st_size > 0 and clip.poster.stat().st_size > 0


def test_a_motion_file_is_cut_or_held_to_the_phrase(spoken, tmp_path):
    path = tmp_path / "m.csv"
    save_motion(path, Motion(np.ones((spoken.n_frames - 3, 6), np.float32), 25))
    spec = pipeline.ClipSpec(spoken.timings, spoken.audio, spoken.n_frames, motion_path=path)
    motion = pipeline.file_motion(spec)
    assert motion.n_frames == spoken.n_frames
    assert np.all(motion.data[-1] == 1)


def test_a_motion_file_of_another_length_is_refused(spoken, tmp_path):
    path = tmp_path / "long.npz"
    save_motion(path, Motion(np.zeros((spoken.n_frames + 40, 6), np.float32), 25))
    spec = pipeline.ClipSpec(spoken.timings, spoken.audio, spoken.n_frames, motion_path=path)
    with pytest.raises(pipeline.ClipError, match="long.npz: the motion lasts"):
        pipeline.file_motion(spec)


def trailing_run(data: np.ndarray) -> int:
    """How many frames at the end equal the last one (1 when the head never freezes)."""
    same = np.all(data == data[-1], axis=1)[::-1]
    return int(np.argmin(same)) if not same.all() else len(data)


def test_another_phrases_motion_is_checked_against_it_then_cut_never_held(spoken, tmp_path):
    """A mismatched clip: the recording of a longer phrase, cut to this phrase; the head never
    freezes at the end (no run of equal last frames longer than the source has)."""
    source_frames = spoken.n_frames + 30
    path = tmp_path / "other.npz"
    data = np.arange(source_frames * 6, dtype=np.float32).reshape(source_frames, 6)
    save_motion(path, Motion(data, 25))
    spec = pipeline.ClipSpec(
        spoken.timings, spoken.audio, spoken.n_frames, motion_path=path,
        source_frames=source_frames,
    )  # fmt: skip
    motion = pipeline.file_motion(spec)
    assert motion.n_frames == spoken.n_frames
    assert np.array_equal(motion.data, data[: spoken.n_frames])
    assert trailing_run(motion.data) == 1 == trailing_run(data)
    wrong = pipeline.ClipSpec(
        spoken.timings, spoken.audio, spoken.n_frames, motion_path=path,
        source_frames=source_frames + 40,
    )  # fmt: skip
    with pytest.raises(pipeline.ClipError, match="other.npz: the motion lasts"):
        pipeline.file_motion(wrong)


@pytest.mark.parametrize("short_by", [1, 10])
def test_a_shorter_source_is_refused_never_held(spoken, tmp_path, short_by):
    source_frames = spoken.n_frames - short_by
    path = tmp_path / "short.npz"
    save_motion(path, Motion(np.ones((source_frames, 6), np.float32), 25))
    spec = pipeline.ClipSpec(
        spoken.timings, spoken.audio, spoken.n_frames, motion_path=path,
        source_frames=source_frames,
    )  # fmt: skip
    with pytest.raises(pipeline.ClipError, match="short.npz: .* only ever cut, never held"):
        pipeline.file_motion(spec)


def test_a_broken_motion_file_is_named(spoken, tmp_path):
    path = tmp_path / "broken.bvh"
    path.write_text("HIERARCHY\nnonsense")
    spec = pipeline.ClipSpec(spoken.timings, spoken.audio, spoken.n_frames, motion_path=path)
    with pytest.raises(pipeline.ClipError, match="broken.bvh"):
        pipeline.file_motion(spec)


@pytest.mark.slow
def test_a_bvh_file_makes_a_clip(spoken, tmp_path):
    path = tmp_path / "take.bvh"
    t = np.arange(spoken.n_frames) / 25
    data = np.zeros((spoken.n_frames, 6), np.float32)
    data[:, 0] = 5 * np.sin(2 * np.pi * t)
    save_motion(path, Motion(data, 25))
    spec = pipeline.ClipSpec(
        spoken.timings, spoken.audio, spoken.n_frames, motion_path=path, render=SMALL
    )
    clip = pipeline.make_clip(spec, tmp_path / "out")
    assert clip.n_frames == spoken.n_frames and clip.mp4.exists()
