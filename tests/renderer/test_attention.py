"""Attention-check clips: the instruction is in the frames, the clip has the frames it says."""

import imageio_ffmpeg
import numpy as np
import pytest
from PIL import Image

from renderer.attention import instruction, render_attention_clip, text_overlay
from renderer.render import HeadRenderer, RenderSettings
from renderer.video import probe_video

SIZE_PX = 128


def decoded_frames(path):
    reader = imageio_ffmpeg.read_frames(str(path))
    meta = next(reader)
    width, height = meta["size"]
    return [np.frombuffer(f, np.uint8).reshape(height, width, 3) for f in reader]


@pytest.fixture(scope="module")
def clip(tmp_path_factory):
    out = tmp_path_factory.mktemp("attention")
    return render_attention_clip(
        20, out, duration_s=0.4, fps=25, formats=("mp4",), settings=RenderSettings(size_px=SIZE_PX)
    )


def test_the_instruction_names_the_score():
    assert instruction(20) == "Set this slider to 20"


def test_the_clip_decodes_to_its_frame_count(clip):
    assert clip.n_frames == 10 and clip.duration_s == pytest.approx(0.4)
    assert probe_video(clip.mp4).n_frames == 10
    assert len(decoded_frames(clip.mp4)) == 10


def test_every_frame_shows_the_text_in_its_band(clip):
    _, (left, top, right, bottom) = text_overlay(instruction(20), SIZE_PX)
    for frame in decoded_frames(clip.mp4):
        band = frame[top:bottom, left:right].astype(int)
        bright = (band.min(axis=-1) > 180).mean()  # white letters on the dark band
        dark = (band.max(axis=-1) < 60).mean()
        assert 0.02 < bright < 0.5 and dark > 0.4


def test_drawing_the_text_changes_only_the_band():
    draw, (_, top, _, _) = text_overlay(instruction(80), SIZE_PX)
    plain = np.full((SIZE_PX, SIZE_PX, 3), 200, np.uint8)
    drawn = draw(plain)
    assert np.array_equal(drawn[:top], plain[:top])
    assert not np.array_equal(drawn[top:], plain[top:])
    assert not np.array_equal(draw(plain), text_overlay(instruction(20), SIZE_PX)[0](plain))


def test_the_poster_is_every_stimuluss_rest_pose_poster_without_text(clip):
    poster = np.asarray(Image.open(clip.poster).convert("RGB"))
    with HeadRenderer(RenderSettings(size_px=SIZE_PX)) as renderer:
        rest = renderer.render(np.zeros(3))
    assert np.array_equal(poster, rest)  # what render_clip(poster="rest") writes for any clip


@pytest.mark.parametrize("score", [-1, 101])
def test_it_rejects_scores_outside_0_100(tmp_path, score):
    with pytest.raises(ValueError, match="instructed_score"):
        render_attention_clip(score, tmp_path)


@pytest.mark.parametrize(
    "design, score, words",
    [
        ("mushra", 20, "Set this slider to 20"),
        ("pairwise", 100, "Choose this clip: much better"),
        ("appropriateness", 100, "Choose this clip: much better"),
        ("acr", 25, "Answer: Poor"),
        ("acr", 100, "Answer: Excellent"),
        ("ranking", 100, "Rank this clip first"),
    ],
)
def test_a_check_says_what_its_designs_page_asks(design, score, words):
    from evaluation.designs import DESIGNS

    assert DESIGNS[design].instruction(score) == words
    assert DESIGNS[design].score_problem(score) is None


@pytest.mark.parametrize(
    "design, score, problem",
    [
        ("pairwise", 20, "its score is 100, got 20"),
        ("acr", 30, "0 Bad, 25 Poor, 50 Fair, 75 Good, 100 Excellent; got 30"),
        ("mushra", 101, "must be in 0..100, got 101"),
    ],
)
def test_a_score_a_design_cannot_ask_for_is_named(design, score, problem):
    from evaluation.designs import DESIGNS

    assert problem in DESIGNS[design].score_problem(score)
