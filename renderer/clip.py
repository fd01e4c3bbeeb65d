"""One clip from one motion: :func:`render_clip` renders it, with its audio, into video files
and a poster in a folder; ``python -m renderer render`` and the render benchmark call it.

Every file is written under a hidden temporary name in the destination folder and renamed into
place with ``os.replace`` only when all of them are complete, so a crash or an error never leaves
a partial file under a final name; on failure the temporary files are removed. Renders in one
process are serialised (:data:`renderer.render.RENDER_LOCK`), so the function is safe to call
from a background worker's threads; separate worker processes each have their own context.
"""

import logging
import os
import queue
import secrets
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from PIL import Image

from renderer.mesh import HeadMesh, load_head
from renderer.render import RENDER_LOCK, HeadRenderer, RenderSettings, upright
from renderer.video import FORMATS, VideoWriter

log = logging.getLogger(__name__)
POSTERS = ("first", "rest")


class FrameRing:
    """A few preallocated frame buffers handed round between the render loop and the encoders'
    writer threads: :meth:`take` waits until one is free, ``give`` (called by the last writer
    done with it) hands it back. Nothing is allocated or copied per frame."""

    def __init__(self, shape: tuple[int, ...], count: int):
        self._free: queue.SimpleQueue = queue.SimpleQueue()
        for _ in range(count):
            self._free.put(np.empty(shape, np.uint8))

    def take(self) -> np.ndarray:
        return self._free.get()

    def give(self, buffer: np.ndarray) -> None:
        self._free.put(buffer)


def encode_motion(
    renderer: HeadRenderer,
    motion,
    outputs: dict[str, Path],
    *,
    audio: Path | None = None,
    overlay: Callable[[np.ndarray], np.ndarray] | None = None,
    progress: Callable[[int, int], None] | None = None,
    first_frame: Callable[[np.ndarray], None] | None = None,
) -> int:
    """Render every row of ``motion`` with ``renderer`` and encode the frames into ``outputs``
    (format -> path) concurrently: this thread only draws and reads back into a ring of reused
    buffers; each encoder's writer thread and ffmpeg process take the raw buffer as OpenGL left
    it (RGBA, bottom row first; ffmpeg flips it). ``overlay(frame)`` draws on each (H, W, 3)
    top-down frame; ``first_frame(frame)`` gets a copy of the first (the poster), run while the
    encoders finish. Returns the number of frames. On any error every encoder is stopped and
    reaped; the caller removes the partial files."""
    n_frames = motion.n_frames
    size = renderer.settings.size_px
    with VideoWriter(
        outputs,
        size_px=(size, size),
        fps=motion.fps,
        n_frames=n_frames,
        audio=audio,
        encode=renderer.settings.encode,
        pix_fmt="rgba",
        bottom_up=True,
    ) as writer:
        # Two more buffers than a writer queues: one being drawn, one being written to a pipe.
        ring = FrameRing(renderer.raw_shape, writer.queue_frames + 2)
        first = None
        for index, buffer in enumerate(renderer.render_motion(motion, ring.take)):
            if overlay is not None:
                upright(buffer)[...] = overlay(np.ascontiguousarray(upright(buffer)))
            if index == 0 and first_frame is not None:
                first = np.ascontiguousarray(upright(buffer))
            writer.write(buffer, release=lambda buffer=buffer: ring.give(buffer))
            if progress is not None:
                progress(index + 1, n_frames)
        if first is not None:
            first_frame(first)
        return writer.finish()


@dataclass(frozen=True)
class RenderedClip:
    """The files :func:`render_clip` made (None for a format not asked for) and the clip's
    length: ``duration_s == n_frames / fps`` exactly, for the video and its audio."""

    mp4: Path | None
    webm: Path | None
    poster: Path
    n_frames: int
    fps: float
    duration_s: float

    @property
    def files(self) -> list[Path]:
        return [p for p in (self.mp4, self.webm, self.poster) if p is not None]


def render_clip(
    motion,
    out_dir: Path,
    *,
    audio: Path | None = None,
    stem: str = "clip",
    formats=FORMATS,
    settings: RenderSettings | None = None,
    progress: Callable[[int, int], None] | None = None,
    poster: str = "first",
    overlay: Callable[[np.ndarray], np.ndarray] | None = None,
    head: str | Path | HeadMesh | None = None,
) -> RenderedClip:
    """Render ``motion`` (a :class:`synthesis.motion.maths.Motion`: (T, 6) rows at ``motion.fps``) to
    ``out_dir/<stem>.mp4``, ``<stem>.webm`` (those in ``formats``) and the poster
    ``<stem>.png`` (the first frame), with ``audio`` (a WAV or anything ffmpeg reads) muxed in,
    padded with silence or cut to the motion's length.

    ``poster`` is "first" (the clip's first frame) or "rest" (the head at the rest pose, the same
    picture for every clip: what a blind experiment wants, so that no poster hints at its
    condition). ``overlay(frame)`` (when given) returns each rendered frame with something drawn
    on it before encoding (an attention check's instruction); a "rest" poster is left without it.
    ``progress(frames_done, n_frames)`` is called after each frame. ``head`` is the built-in
    head (None), a mesh file loaded with :func:`renderer.mesh.load_head`'s defaults (its report
    is logged), or a :class:`renderer.mesh.HeadMesh` already loaded with chosen pivot and axes.
    Existing files of the same names are replaced. Raises ValueError for an empty motion, unknown
    formats or a stem that is not a plain file name; :class:`renderer.mesh.MeshError` (a
    ValueError) for a mesh file that cannot be a head; FileNotFoundError for a missing audio
    file; RuntimeError with ffmpeg's message when encoding fails.
    """
    if poster not in POSTERS:
        raise ValueError(f"poster must be one of {POSTERS}, got {poster!r}")
    formats = tuple(formats)
    unknown = [f for f in formats if f not in FORMATS]
    if unknown or not formats or len(set(formats)) != len(formats):
        raise ValueError(f"formats must be distinct values from {FORMATS}, got {formats!r}")
    if not stem or Path(stem).name != stem or stem.startswith("."):
        raise ValueError(f"stem must be a plain file name, got {stem!r}")
    if motion.n_frames < 1:
        raise ValueError("the motion has no frames")
    if audio is not None:
        audio = Path(audio)
        if not audio.is_file():
            raise FileNotFoundError(f"no such audio file: {audio}")
    if isinstance(head, str | Path):
        head = load_head(head)
        log.info("%s", head.report)
    settings = settings or RenderSettings()
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)

    token = secrets.token_hex(4)
    final = {fmt: out_dir / f"{stem}.{fmt}" for fmt in (*formats, "png")}
    temporary = {fmt: out_dir / f".{stem}.{token}.part.{fmt}" for fmt in final}
    n_frames = motion.n_frames

    try:
        with RENDER_LOCK, HeadRenderer(settings, head) as renderer:
            if poster == "rest":
                rest = renderer.render(np.zeros(3))
                Image.fromarray(rest).save(temporary["png"], format="PNG")
            encode_motion(
                renderer,
                motion,
                {fmt: temporary[fmt] for fmt in formats},
                audio=audio,
                overlay=overlay,
                progress=progress,
                first_frame=(
                    (lambda frame: Image.fromarray(frame).save(temporary["png"], format="PNG"))
                    if poster == "first"
                    else None
                ),
            )
        for fmt in final:
            os.replace(temporary[fmt], final[fmt])
    finally:
        for path in temporary.values():
            path.unlink(missing_ok=True)
    return RenderedClip(
        mp4=final.get("mp4"),
        webm=final.get("webm"),
        poster=final["png"],
        n_frames=n_frames,
        fps=motion.fps,
        duration_s=n_frames / motion.fps,
    )
