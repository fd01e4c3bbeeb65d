"""Videos: frame count, fps, size, audio, duration; errors leave no files behind."""

import subprocess

import numpy as np
import pytest

from renderer.clip import render_clip
from renderer.render import RenderSettings
from renderer.video import encode_video, ffmpeg_exe, fps_arg, probe_video
from synthesis.motion.maths import Motion

SMALL = RenderSettings(size_px=96)


def nod(n_frames: int, fps: float) -> Motion:
    t_s = np.arange(n_frames) / fps
    data = np.zeros((n_frames, 6), dtype=np.float32)
    data[:, 0] = 15 * np.sin(2 * np.pi * t_s)
    return Motion(data, fps)


def tone(path, duration_s: float):
    subprocess.run(
        [ffmpeg_exe(), "-y", "-loglevel", "error", "-f", "lavfi"]
        + ["-i", f"sine=frequency=220:duration={duration_s}", str(path)],
        check=True,
    )
    return path


@pytest.mark.parametrize(
    "fps, expected",
    [(25, "25/1"), (29.97, "2997/100"), (30000 / 1001, "30000/1001"), (120.0, "120/1")],
)
def test_fps_becomes_an_exact_rational(fps, expected):
    assert fps_arg(fps) == expected


@pytest.mark.slow
@pytest.mark.parametrize("audio_s", [None, 1.0, 4.0])
def test_a_clip_lasts_exactly_as_long_as_its_motion(tmp_path, audio_s):
    audio = tone(tmp_path / "a.wav", audio_s) if audio_s else None
    clip = render_clip(nod(50, 25), tmp_path / "out", audio=audio, settings=SMALL)
    assert clip.duration_s == 2.0
    for path, codec, audio_codec in ((clip.mp4, "h264", "aac"), (clip.webm, "vp9", "opus")):
        info = probe_video(path)
        assert (info.n_frames, info.fps, info.width, info.height) == (50, 25.0, 96, 96)
        assert info.video_codec == codec
        assert info.audio_codec == (audio_codec if audio else None)
        assert info.duration_s == pytest.approx(2.0, abs=0.03)
    assert clip.poster.read_bytes().startswith(b"\x89PNG")
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == [
        "clip.mp4",
        "clip.png",
        "clip.webm",
    ]


def test_a_failed_encode_leaves_no_files(tmp_path):
    not_audio = tmp_path / "noise.wav"
    not_audio.write_text("this is not a wav file")
    out = tmp_path / "out"
    with pytest.raises(RuntimeError, match="ffmpeg failed"):
        render_clip(nod(10, 25), out, audio=not_audio, formats=("mp4",), settings=SMALL)
    assert list(out.iterdir()) == []


@pytest.mark.parametrize(
    "kwargs, error, match",
    [
        ({"formats": ("avi",)}, ValueError, "formats"),
        ({"formats": ()}, ValueError, "formats"),
        ({"stem": "../escape"}, ValueError, "stem"),
        ({"audio": "missing.wav"}, FileNotFoundError, "missing.wav"),
        ({"poster": "middle"}, ValueError, "poster"),
    ],
)
def test_render_clip_rejects_bad_arguments(tmp_path, kwargs, error, match):
    with pytest.raises(error, match=match):
        render_clip(nod(5, 25), tmp_path, settings=SMALL, **kwargs)


def test_encode_video_rejects_a_wrong_frame_count(tmp_path):
    frames = [np.zeros((32, 32, 3), np.uint8)] * 3
    with pytest.raises(ValueError, match="got 3 frames, announced 4"):
        encode_video(frames, {"mp4": tmp_path / "x.mp4"}, n_frames=4, fps=25)


def test_probe_names_a_file_without_video(tmp_path):
    bogus = tmp_path / "bogus.mp4"
    bogus.write_bytes(b"\x00" * 100)
    with pytest.raises(ValueError, match="bogus.mp4"):
        probe_video(bogus)


@pytest.mark.slow  # over 1.5 s: not in make test-quick
def test_rest_posters_are_the_same_for_every_motion_and_first_frame_posters_are_not(tmp_path):
    from PIL import Image

    still = Motion(np.zeros((3, 6), np.float32), 25)
    turned = Motion(np.tile(np.float32([10, 5, 20, 0, 0, 0]), (3, 1)), 25)
    kw = dict(formats=("mp4",), settings=SMALL)

    def poster(motion, kind, stem):
        clip = render_clip(motion, tmp_path, stem=stem, poster=kind, **kw)
        return np.asarray(Image.open(clip.poster))

    np.testing.assert_array_equal(poster(still, "rest", "a"), poster(turned, "rest", "b"))
    assert not np.array_equal(poster(still, "first", "c"), poster(turned, "first", "d"))
