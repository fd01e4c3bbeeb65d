"""Real short clips for the survey tests, made with the ffmpeg that imageio-ffmpeg ships."""

import subprocess
from pathlib import Path

import imageio_ffmpeg

FPS = 25

# A light disc swaying on a dark square: enough to see that a clip plays.
_PICTURE = (
    "color=c=black:s=240x240:r={fps}:d={duration},format=yuv420p,"
    "geq=lum='if(lt(hypot(X-120-50*sin(2*PI*T),Y-110),55),210,70)':cb=128:cr=128"
)
_TONE = "sine=frequency=440:sample_rate=48000:duration={duration}"
_CODECS = {
    ".mp4": ["-c:v", "libx264", "-pix_fmt", "yuv420p", "-preset", "ultrafast", "-c:a", "aac"],
    ".webm": ["-c:v", "libvpx-vp9", "-deadline", "realtime", "-cpu-used", "8", "-c:a", "libopus"],
}


def _ffmpeg(*args: str) -> None:
    command = [imageio_ffmpeg.get_ffmpeg_exe(), "-hide_banner", "-loglevel", "error", "-y", *args]
    try:
        subprocess.run(command, check=True, capture_output=True)
    except subprocess.CalledProcessError as error:
        raise RuntimeError(f"ffmpeg failed: {error.stderr.decode(errors='replace')}") from None


def make_clip(path: Path, duration_s: float) -> Path:
    """Write a ``duration_s`` clip at 25 fps with a 440 Hz tone; codec from the suffix."""
    _ffmpeg(
        "-f", "lavfi", "-i", _PICTURE.format(fps=FPS, duration=duration_s),
        "-f", "lavfi", "-i", _TONE.format(duration=duration_s),
        *_CODECS[path.suffix], "-t", str(duration_s), "-shortest", str(path),
    )  # fmt: skip
    return path


def make_clip_set(folder: Path) -> dict[str, Path]:
    """The files the survey tests use: 1 s and 1.4 s clips (mp4 + webm), a poster and a WAV."""
    folder.mkdir(parents=True, exist_ok=True)
    files = {
        "mp4": make_clip(folder / "one.mp4", 1.0),
        "webm": make_clip(folder / "one.webm", 1.0),
        "long_mp4": make_clip(folder / "long.mp4", 1.4),
        "poster": folder / "poster.png",
        "wav": folder / "speech.wav",
        "text": folder / "not-a-video.mp4",
    }
    _ffmpeg("-i", str(files["mp4"]), "-frames:v", "1", str(files["poster"]))
    _ffmpeg("-f", "lavfi", "-i", _TONE.format(duration=1.0), str(files["wav"]))
    files["text"].write_text("this is not a video\n")
    return files
