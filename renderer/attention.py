"""Attention-check clips: the head, gently nodding, with an instruction drawn into every frame.

A participant who watches the clip reads "Set this slider to 20" and sets it; one who rates
without watching cannot know the value. The clip is rendered like any stimulus (same size,
codecs and rest-pose poster, see :func:`renderer.clip.render_clip`), so nothing but its frames
tells it apart; the text is drawn with Pillow, not ffmpeg's ``drawtext`` (the bundled ffmpeg is
not built with it).
"""

from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw, ImageFont

from renderer.clip import RenderedClip, render_clip
from renderer.render import RenderSettings
from renderer.video import FORMATS
from synthesis.motion.maths import Motion

NOD_DEG = 3.0  # amplitude of the gentle nod, so the clip looks alive
NOD_PERIOD_S = 2.5


def nodding_motion(duration_s: float, fps: float) -> Motion:
    """A slow nod of :data:`NOD_DEG` degrees lasting ``duration_s`` (rounded to whole frames)."""
    n_frames = max(1, round(duration_s * fps))
    t = np.arange(n_frames) / fps
    data = np.zeros((n_frames, 6), dtype=np.float32)
    data[:, 0] = NOD_DEG * np.sin(2 * np.pi * t / NOD_PERIOD_S)
    return Motion(data, fps)


def text_overlay(text: str, size_px: int):
    """A function drawing ``text`` in a dark band along the bottom of a (size_px, size_px, 3) frame.

    Returns ``(draw, box)``: ``draw(frame) -> frame`` and the band's (left, top, right, bottom)
    in pixels, where the text lies.
    """
    font = ImageFont.load_default(size=max(10, size_px // 16))
    measure = ImageDraw.Draw(Image.new("RGB", (1, 1)))
    left, top, right, bottom = measure.textbbox((0, 0), text, font=font)
    margin = size_px // 40 + 2
    band_top = size_px - (bottom - top) - 3 * margin
    box = (0, band_top, size_px, size_px)
    x = (size_px - (right - left)) // 2 - left
    y = band_top + margin - top

    def draw(frame: np.ndarray) -> np.ndarray:
        picture = Image.fromarray(frame)
        pen = ImageDraw.Draw(picture)
        pen.rectangle(box, fill=(20, 20, 24))
        pen.text((x, y), text, font=font, fill=(255, 255, 255))
        return np.asarray(picture)

    return draw, box


def instruction(instructed_score: int) -> str:
    """A slider's check in words: the default words of :func:`render_attention_clip` (each study
    design has its own: ``evaluation.designs``)."""
    return f"Set this slider to {instructed_score}"


def render_attention_clip(
    instructed_score: int,
    out_dir: Path,
    *,
    duration_s: float = 6.0,
    fps: float = 25.0,
    stem: str = "attention",
    formats=FORMATS,
    settings: RenderSettings | None = None,
    words: str | None = None,
) -> RenderedClip:
    """Render an attention check asking for ``instructed_score`` (0 to 100) to ``out_dir``,
    saying ``words`` (the instruction of its design's pages, which the caller knows; by default
    a slider's, "Set this slider to 20").

    The files are those of :func:`render_clip` with a rest-pose poster (the same picture as every
    stimulus's). Raises ValueError for a score outside 0..100 or a duration under one frame.
    """
    if not 0 <= instructed_score <= 100:
        raise ValueError(f"instructed_score must be in 0..100, got {instructed_score}")
    if duration_s * fps < 1:
        raise ValueError(f"duration_s must last at least one frame, got {duration_s}")
    settings = settings or RenderSettings()
    words = words or instruction(instructed_score)
    draw, _ = text_overlay(words, settings.size_px)
    return render_clip(
        nodding_motion(duration_s, fps),
        out_dir,
        stem=stem,
        formats=formats,
        settings=settings,
        poster="rest",
        overlay=draw,
    )
