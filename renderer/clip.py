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
import threading
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from PIL import Image

from renderer.mesh import HeadMesh, load_head
from renderer.render import RENDER_LOCK, HeadRenderer, RenderSettings, upright
from renderer.video import FORMATS, VideoWriter
from synthesis.motion.maths import Motion

log = logging.getLogger(__name__)
POSTERS = ("first", "rest")


class _Stopped(Exception):
    """The helper thread of :func:`two_context_frames` was told to stop."""


def default_contexts() -> int:
    """Contexts a clip is drawn with unless told: two where there are two cores to share, one
    in a process told to use at most one rasteriser thread (``LP_NUM_THREADS`` 0 or 1: the
    layout of one worker process per core, as the batch and the app's workers run, where every
    core already has a clip of its own and a second context adds threads, not speed)."""
    lp_threads = os.environ.get("LP_NUM_THREADS", "").strip()
    if lp_threads.isdigit() and int(lp_threads) <= 1:
        return 1
    return 2 if (os.cpu_count() or 1) >= 2 else 1


def _check_contexts(contexts) -> None:
    if contexts not in (1, 2):
        raise ValueError(f"contexts must be 1 or 2, got {contexts!r}")


def two_context_frames(
    renderer: HeadRenderer, motion, take: Callable[[], np.ndarray], *, poll_s: float = 0.05
) -> Iterator[np.ndarray]:
    """The frames of :meth:`HeadRenderer.render_motion`, in order, drawn alternately by
    ``renderer`` (the even frames, in this thread) and a :meth:`HeadRenderer.sibling` in a
    helper thread (the odd frames), so that Mesa's rasteriser draws one frame while the other
    thread works out and submits the next: 15 % less wall time for the same CPU time when only
    rendering, measured in ``docs/encoding.md``. Each frame's pixels are those of one context
    alone. An error in either thread stops both and is raised here; closing the generator
    early stops and joins the helper."""
    data = np.asarray(motion.data)
    odd = Motion(data[1::2], motion.fps)
    done: queue.Queue = queue.Queue(maxsize=2)  # odd frames (or the helper's error), in order
    stop = threading.Event()

    def helper_take() -> np.ndarray:
        while True:
            if stop.is_set():
                raise _Stopped
            try:
                return take(timeout=poll_s)
            except queue.Empty:
                continue

    def put(item) -> None:
        while not stop.is_set():
            try:
                done.put(item, timeout=poll_s)
                return
            except queue.Full:
                continue
        raise _Stopped

    def helper() -> None:
        try:
            with renderer.sibling() as second:
                for buffer in second.render_motion(odd, helper_take):
                    put(buffer)
        except _Stopped:
            pass
        except BaseException as error:  # raised in the caller's thread, below
            try:
                put(error)
            except _Stopped:
                pass

    thread = None
    if len(data) > 1:
        thread = threading.Thread(target=helper, name="render-odd-frames", daemon=True)
        thread.start()
    try:
        even = renderer.render_motion(Motion(data[0::2], motion.fps), take)
        for index in range(len(data)):
            if index % 2 == 0:
                yield next(even)
            else:
                item = done.get()
                if isinstance(item, BaseException):
                    raise item
                yield item
    finally:
        stop.set()
        if thread is not None:
            thread.join()


class FrameRing:
    """A few preallocated frame buffers handed round between the render loop and the encoders'
    writer threads: :meth:`take` waits until one is free, ``give`` (called by the last writer
    done with it) hands it back. Nothing is allocated or copied per frame."""

    def __init__(self, shape: tuple[int, ...], count: int):
        self._free: queue.SimpleQueue = queue.SimpleQueue()
        for _ in range(count):
            self._free.put(np.empty(shape, np.uint8))

    def take(self, timeout: float | None = None) -> np.ndarray:
        """A free buffer; waits for one (raises queue.Empty after ``timeout`` seconds)."""
        return self._free.get(timeout=timeout)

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
    contexts: int = 1,
) -> int:
    """Render every row of ``motion`` with ``renderer`` and encode the frames into ``outputs``
    (format -> path) concurrently: this thread only draws and reads back into a ring of reused
    buffers; each encoder's writer thread and ffmpeg process take the raw buffer as OpenGL left
    it (RGBA, bottom row first; ffmpeg flips it). ``overlay(frame)`` draws on each (H, W, 3)
    top-down frame; ``first_frame(frame)`` gets a copy of the first (the poster), run while the
    encoders finish. ``contexts=2`` draws the frames alternately in two OpenGL contexts
    (:func:`two_context_frames`) where the renderer can have a sibling. Returns the number of
    frames. On any error every encoder is stopped and reaped; the caller removes the partial
    files."""
    _check_contexts(contexts)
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
        two = contexts == 2 and renderer.can_have_sibling and n_frames > 1
        # Two more buffers than a writer queues (one being drawn, one being written to a pipe),
        # and with two contexts three more: the helper's frame being drawn and two done.
        ring = FrameRing(renderer.raw_shape, writer.queue_frames + (5 if two else 2))
        first = None
        frames = (
            two_context_frames(renderer, motion, ring.take)
            if two
            else renderer.render_motion(motion, ring.take)
        )
        try:
            for index, buffer in enumerate(frames):
                if overlay is not None:
                    upright(buffer)[...] = overlay(np.ascontiguousarray(upright(buffer)))
                if index == 0 and first_frame is not None:
                    first = np.ascontiguousarray(upright(buffer))
                writer.write(buffer, release=lambda buffer=buffer: ring.give(buffer))
                if progress is not None:
                    progress(index + 1, n_frames)
        finally:
            frames.close()  # stops and joins a helper thread before the encoders are torn down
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
    contexts: int | None = None,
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
    ``contexts`` is 1 or 2 OpenGL contexts drawing alternate frames (default
    :func:`default_contexts`; a batch that keeps every core busy with clips of its own wants 1).
    Existing files of the same names are replaced. Raises ValueError for an empty motion, unknown
    formats or a stem that is not a plain file name; :class:`renderer.mesh.MeshError` (a
    ValueError) for a mesh file that cannot be a head; FileNotFoundError for a missing audio
    file; RuntimeError with ffmpeg's message when encoding fails.
    """
    contexts = default_contexts() if contexts is None else contexts
    _check_contexts(contexts)  # before any file is made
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
                contexts=contexts,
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
