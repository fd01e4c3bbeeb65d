"""A small render task for the Redis queue test (tests/evaluation/test_redis_tasks.py).

The app's own render task is being written in evaluation/tasks.py; once it lands, the test will
push that task instead of this one (the lead points it there after merging). Until then this
one renders through the same function the app uses, renderer.clip.render_clip, at a small size.
"""

import subprocess
from pathlib import Path

import numpy as np
from django_tasks import task

from renderer.clip import render_clip
from renderer.render import RenderSettings
from renderer.video import ffmpeg_exe
from synthesis.motion.maths import Motion

SIZE_PX = 96


@task()
def render_nod(out_dir: str, n_frames: int, fps: float = 25.0) -> dict:
    """Render a nodding head for ``n_frames`` frames with a tone as its audio into ``out_dir``;
    returns the MP4's path and the frame count the renderer reports."""
    folder = Path(out_dir)
    folder.mkdir(parents=True, exist_ok=True)
    audio = folder / "tone.wav"
    subprocess.run(
        [ffmpeg_exe(), "-y", "-loglevel", "error", "-f", "lavfi"]
        + ["-i", f"sine=frequency=220:duration={n_frames / fps}", str(audio)],
        check=True,
        capture_output=True,
    )
    t_s = np.arange(n_frames) / fps
    data = np.zeros((n_frames, 6), dtype=np.float32)
    data[:, 0] = 15 * np.sin(2 * np.pi * t_s)  # rx: the chin down and up once a second
    clip = render_clip(
        Motion(data, fps),
        folder,
        audio=audio,
        formats=("mp4",),
        settings=RenderSettings(size_px=SIZE_PX),
    )
    return {"mp4": str(clip.mp4), "n_frames": clip.n_frames}
