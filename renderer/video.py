"""Frames to video files with the ffmpeg binary that imageio-ffmpeg ships.

The stimulus formats (H.264 MP4, VP9 WebM) come from one ffmpeg process that converts each
frame once and splits it to both encoders; any other output (the lossless reference) is an
ffmpeg of its own. Each ffmpeg reads raw frames from a pipe, fed by its own writer thread from a
bounded queue (:class:`VideoWriter`), so the encoders run on the other core while the caller
renders, several formats come from one render pass, and the render loop waits on a pipe only
when an encoder has fallen a whole queue behind. Frames travel by
reference: a frame's buffer is written to every pipe and handed back to its owner (``release``)
once the last writer is done with it, so a renderer can draw into a small ring of reused arrays.
The audio, when given, is padded with silence or cut so that every output lasts exactly
``n_frames / fps`` seconds. :func:`probe_video` reads back what a file holds by parsing
``ffmpeg -i`` (imageio-ffmpeg ships no ffprobe).

The codec settings are chosen by measurement: ``python -m bench.bench_encode``, whose table is in
``docs/encoding.md``.
"""

import queue
import re
import subprocess
import tempfile
import threading
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path

import numpy as np

FORMATS = ("mp4", "webm")
# FFV1 in Matroska, lossless: the reference that the encoding benchmark and the tests compare
# the stimulus formats against; never a stimulus (browsers do not play it).
REFERENCE_FORMAT = "mkv"
PIX_FMTS = {"rgb24": 3, "rgba": 4}  # raw input layouts the pipe may carry -> bytes per pixel
QUEUE_FRAMES = 8  # frames each writer thread may hold before the render loop waits


def ffmpeg_exe() -> str:
    """Path of the ffmpeg binary bundled with imageio-ffmpeg."""
    import imageio_ffmpeg

    return imageio_ffmpeg.get_ffmpeg_exe()


def fps_arg(fps: float) -> str:
    """``fps`` as the exact rational ffmpeg should use: 25 -> '25/1', 29.97 -> '30000/1001'."""
    if not fps > 0:
        raise ValueError(f"fps must be positive, got {fps}")
    rate = Fraction(fps).limit_denominator(1001)
    return f"{rate.numerator}/{rate.denominator}"


@dataclass(frozen=True)
class EncodeSettings:
    """Codec settings shared by every output (defaults measured: ``docs/encoding.md``)."""

    crf_h264: int = 20  # x264 constant rate factor, when h264_cbr_bits_per_pixel is None
    # x264 constant bitrate with filler (the blinding: every sample of a clip of one size, length
    # and rate takes the same bytes whatever its motion), in bits per pixel of each frame; None
    # for constant quality (crf_h264). Measured: docs/encoding.md, "Constant bitrate".
    h264_cbr_bits_per_pixel: float | None = 0.15
    h264_cbr_buffer_frames: float = 1.0  # the HRD buffer, in frames' worth of the bitrate
    # the least constant bitrate, kbit/s: in a one-frame buffer a small frame's intra picture is
    # too coarse at 0.15 bit/px (an attention check's text at 128 px is unreadable for its first
    # three frames, tests/renderer/test_attention.py); 400 kbit/s is 0.98 bit/px at 128 px and
    # leaves every frame of 330 px or more at h264_cbr_bits_per_pixel
    h264_cbr_min_kbps: int = 400
    h264_preset: str = "veryfast"  # x264 speed preset
    h264_tune: str | None = None  # x264 tune (e.g. "animation"), None for none
    crf_vp9: int = 33  # libvpx-vp9 constant quality
    vp9_cpu_used: int = 8  # libvpx-vp9 speed in realtime mode (5..8; 8 is the fastest)
    threads: int = 0  # encoder threads in each ffmpeg; 0 lets each encoder choose
    audio_bitrate_kbps: int = 96  # AAC in MP4, Opus in WebM


def _input_args(size_px, fps: float, audio: Path | None, pix_fmt: str) -> list[str]:
    """ffmpeg's arguments up to its outputs: raw frames on stdin, then the audio file."""
    if pix_fmt not in PIX_FMTS:
        raise ValueError(f"unknown raw pixel format {pix_fmt!r}; expected one of {list(PIX_FMTS)}")
    width, height = size_px
    command = [ffmpeg_exe(), "-hide_banner", "-loglevel", "error", "-nostdin", "-y"]
    command += ["-f", "rawvideo", "-pix_fmt", pix_fmt, "-s", f"{width}x{height}"]
    command += ["-r", fps_arg(fps), "-i", "pipe:0"]
    if audio is not None:
        command += ["-i", str(audio)]
    return command


def _output_args(
    fmt: str,
    out_path: Path,
    *,
    size_px: tuple[int, int],
    fps: float,
    n_frames: int,
    audio: Path | None,
    encode: EncodeSettings,
) -> list[str]:
    """One output's arguments after its video ``-map``: codec, audio, length, file."""
    if fmt not in (*FORMATS, REFERENCE_FORMAT):
        raise ValueError(f"unknown video format {fmt!r}; expected one of {FORMATS}")
    rate = fps_arg(fps)
    command = []
    if fmt == "mp4":
        command += ["-c:v", "libx264", "-preset", encode.h264_preset]
        command += _h264_rate_args(encode, size_px, fps)
        if encode.h264_tune:
            command += ["-tune", encode.h264_tune]
        command += ["-pix_fmt", "yuv420p", "-movflags", "+faststart"]
    elif fmt == "webm":
        command += ["-c:v", "libvpx-vp9", "-deadline", "realtime"]
        command += ["-cpu-used", str(encode.vp9_cpu_used), "-row-mt", "1", "-lag-in-frames", "0"]
        command += ["-b:v", "0", "-crf", str(encode.crf_vp9), "-pix_fmt", "yuv420p"]
    else:
        command += ["-c:v", "ffv1", "-level", "3", "-pix_fmt", "bgr0"]
    if encode.threads:
        command += ["-threads", str(encode.threads)]
    if audio is not None:
        codec = {"mp4": "aac", "webm": "libopus"}.get(fmt, "flac")
        # Pad short audio with silence; -t below cuts long audio: the clip lasts n_frames / fps.
        command += ["-map", "1:a:0", "-c:a", codec]
        if codec != "flac":
            command += ["-b:a", f"{encode.audio_bitrate_kbps}k"]
        command += ["-af", "apad"]
    command += ["-r", rate, "-frames:v", str(n_frames), "-t", f"{n_frames / fps:.6f}"]
    command += ["-f", {"mkv": "matroska"}.get(fmt, fmt), str(out_path)]
    return command


def _h264_rate_args(encode: EncodeSettings, size_px, fps: float) -> list[str]:
    """x264's rate control: constant quality, or a constant bitrate whose HRD is signalled
    (``nal-hrd=cbr``), so x264 fills every frame short of its share with filler NAL units.

    A buffer of a frame or two leaves no frame room to differ, and a fixed frame-type pattern
    (``b-adapt=0``, no scene cuts) keeps the ``ctts`` and ``stss`` tables the same for every
    motion, so a phrase's MP4s of one length come out the same size, sample for sample.
    """
    if encode.h264_cbr_bits_per_pixel is None:
        return ["-crf", str(encode.crf_h264)]
    width, height = size_px
    # x264 takes whole kbit/s (ffmpeg divides by 1000) and refuses 0; a buffer rounded up past
    # one frame lets frames differ again, so it is rounded down
    rate_kbps = round(encode.h264_cbr_bits_per_pixel * width * height * fps / 1000)
    rate_bps = 1000 * max(1, encode.h264_cbr_min_kbps, rate_kbps)
    buffer_bits = 1000 * max(1, int(rate_bps / fps * encode.h264_cbr_buffer_frames / 1000))
    rate = str(rate_bps)
    return [
        "-b:v", rate, "-minrate", rate, "-maxrate", rate, "-bufsize", str(buffer_bits),
        "-x264-params", "nal-hrd=cbr:force-cfr=1:b-adapt=0:scenecut=0",
    ]  # fmt: skip


def ffmpeg_command(
    fmt: str,
    out_path: Path,
    *,
    size_px: tuple[int, int],
    fps: float,
    n_frames: int,
    audio: Path | None,
    encode: EncodeSettings,
    pix_fmt: str = "rgb24",
    bottom_up: bool = False,
) -> list[str]:
    """The ffmpeg command line that reads ``n_frames`` raw frames of ``size_px`` (width, height)
    in ``pix_fmt`` (a key of :data:`PIX_FMTS`) from stdin and writes ``fmt`` ('mp4', 'webm' or
    :data:`REFERENCE_FORMAT`) to ``out_path``. ``bottom_up`` frames (OpenGL's row order) are
    flipped by ffmpeg's vflip, which moves row pointers and copies nothing."""
    output = _output_args(
        fmt, out_path, size_px=size_px, fps=fps, n_frames=n_frames, audio=audio, encode=encode
    )
    command = _input_args(size_px, fps, audio, pix_fmt) + ["-map", "0:v:0"]
    if bottom_up:
        command += ["-vf", "vflip"]
    return command + output


def ffmpeg_split_command(
    outputs: dict[str, Path],
    *,
    size_px: tuple[int, int],
    fps: float,
    n_frames: int,
    audio: Path | None,
    encode: EncodeSettings,
    pix_fmt: str = "rgb24",
    bottom_up: bool = False,
) -> list[str]:
    """One ffmpeg for several yuv420p outputs (``outputs``: format -> path, from
    :data:`FORMATS`): the frames are flipped and converted to yuv420p once, then ``split`` to
    every encoder, each in its own thread (ffmpeg 7). Against one ffmpeg per format this saves
    a conversion and a pipe's copy of every frame per extra format (``docs/encoding.md``)."""
    if len(outputs) < 2 or not set(outputs) <= set(FORMATS):
        raise ValueError(f"a split needs two or more of {FORMATS}, got {sorted(outputs)}")
    labels = [f"[v{i}]" for i in range(len(outputs))]
    chain = ["vflip"] if bottom_up else []
    chain += ["format=yuv420p", f"split={len(outputs)}"]
    command = _input_args(size_px, fps, audio, pix_fmt)
    command += ["-filter_complex", "[0:v]" + ",".join(chain) + "".join(labels)]
    for label, (fmt, path) in zip(labels, outputs.items(), strict=True):
        command += ["-map", label]
        command += _output_args(
            fmt, path, size_px=size_px, fps=fps, n_frames=n_frames, audio=audio, encode=encode
        )
    return command


class _Shared:
    """A frame buffer written to several pipes: ``release`` runs once, after the last write."""

    def __init__(self, users: int, release: Callable[[], None]):
        self._users = users
        self._release = release
        self._lock = threading.Lock()

    def done(self) -> None:
        with self._lock:
            self._users -= 1
            last = self._users == 0
        if last:
            self._release()


class _FfmpegSink:
    """One ffmpeg process and the writer thread that feeds it frames from a bounded queue."""

    def __init__(self, command: list[str], label: str, queue_frames: int):
        self.label = label
        self._stderr = tempfile.TemporaryFile()
        self._process = subprocess.Popen(
            command, stdin=subprocess.PIPE, stdout=subprocess.DEVNULL, stderr=self._stderr
        )
        self._queue: queue.Queue = queue.Queue(maxsize=queue_frames)
        self.failed = threading.Event()  # set when a write failed: ffmpeg died
        self._thread = threading.Thread(target=self._feed, name=f"ffmpeg-{label}", daemon=True)
        self._thread.start()

    def _feed(self):
        try:
            while (item := self._queue.get()) is not None:
                data, shared = item
                try:
                    self._process.stdin.write(data)
                finally:
                    if shared is not None:
                        shared.done()
        except BaseException:  # a broken pipe: ffmpeg died; its stderr says why
            self.failed.set()
            # Drain, handing buffers back, so that neither put() nor the buffers' owner waits.
            while (item := self._queue.get()) is not None:
                if item[1] is not None:
                    item[1].done()
        finally:
            try:
                self._process.stdin.close()
            except OSError:
                pass

    def put(self, data: memoryview, shared: _Shared | None) -> None:
        self._queue.put((data, shared))

    def _stderr_text(self) -> str:
        if not self._stderr.closed:
            self._stderr.seek(0)
            self._stderr_read = self._stderr.read().decode(errors="replace").strip()
            self._stderr.close()
        return self._stderr_read

    def finish(self) -> None:
        """Close the input, wait for ffmpeg; raise RuntimeError with its stderr if it failed."""
        self._queue.put(None)
        self._thread.join()
        returncode = self._process.wait()
        stderr = self._stderr_text()
        if returncode != 0 or self.failed.is_set():
            raise RuntimeError(f"ffmpeg failed writing {self.label} (exit {returncode}): {stderr}")

    def abort(self) -> str:
        """Stop ffmpeg now (after an error elsewhere), reap it and its writer thread; returns
        what ffmpeg wrote on stderr."""
        self._process.kill()
        try:  # the writer drains after the kill breaks its pipe, so this finds room
            self._queue.put(None, timeout=10)
        except queue.Full:
            pass
        self._process.wait()
        self._thread.join(timeout=10)
        return self._stderr_text()


class VideoWriter:
    """Encodes frames into every file in ``outputs`` (format -> path) at once: one ffmpeg for
    the stimulus formats together (:func:`ffmpeg_split_command`) and one for any other file,
    each fed by its own writer thread from a queue of ``queue_frames`` frames.

    Frames are C-contiguous uint8 arrays of (height, width, channels) with ``pix_fmt``'s
    channels (:data:`PIX_FMTS`), rows top first unless ``bottom_up``. :meth:`write` only queues
    the frame: it must stay unchanged until ``release`` (when given) is called, after the last
    encoder has read it. Use as a context manager: leaving it by an exception stops every ffmpeg
    and reaps the processes and threads; :meth:`finish` waits for the files.
    """

    def __init__(
        self,
        outputs: dict[str, Path],
        *,
        size_px: tuple[int, int],
        fps: float,
        n_frames: int,
        audio: Path | None = None,
        encode: EncodeSettings | None = None,
        pix_fmt: str = "rgb24",
        bottom_up: bool = False,
        queue_frames: int = QUEUE_FRAMES,
    ):
        if not outputs:
            raise ValueError("no outputs to encode")
        if n_frames < 1:
            raise ValueError(f"n_frames must be at least 1, got {n_frames}")
        encode = encode or EncodeSettings()
        width, height = size_px
        self.frame_shape = (height, width, PIX_FMTS.get(pix_fmt, 0))
        self.n_frames = n_frames
        self.queue_frames = queue_frames
        self.count = 0
        self._sinks: list[_FfmpegSink] = []
        common = dict(
            size_px=size_px,
            fps=fps,
            n_frames=n_frames,
            audio=audio,
            encode=encode,
            pix_fmt=pix_fmt,
            bottom_up=bottom_up,
        )
        # The stimulus formats share one ffmpeg (one conversion, one pipe); others get their own.
        stimuli = {fmt: path for fmt, path in outputs.items() if fmt in FORMATS}
        try:
            if len(stimuli) > 1:
                label = " + ".join(f"{fmt} {path}" for fmt, path in stimuli.items())
                command = ffmpeg_split_command(stimuli, **common)
                self._sinks.append(_FfmpegSink(command, label, queue_frames))
            for fmt, path in outputs.items():
                if len(stimuli) > 1 and fmt in stimuli:
                    continue
                command = ffmpeg_command(fmt, path, **common)
                self._sinks.append(_FfmpegSink(command, f"{fmt} {path}", queue_frames))
        except BaseException:
            self.abort()
            raise

    def __enter__(self):
        return self

    def __exit__(self, exc_type, exc, tb):
        if exc_type is not None:
            self.abort()

    def write(self, frame: np.ndarray, release: Callable[[], None] | None = None) -> None:
        """Queue ``frame`` for every encoder. Raises ValueError for a wrong shape or one frame
        too many, RuntimeError (with ffmpeg's message) as soon as an encoder has died."""
        if frame.shape != self.frame_shape or frame.dtype != np.uint8:
            raise ValueError(
                f"frame {self.count} is {frame.shape} {frame.dtype}, expected {self.frame_shape} uint8"
            )
        if self.count >= self.n_frames:
            raise ValueError(f"more than the announced {self.n_frames} frames")
        for sink in self._sinks:
            if sink.failed.is_set():
                sink.finish()  # raises with ffmpeg's stderr
        data = memoryview(np.ascontiguousarray(frame)).cast("B")
        shared = _Shared(len(self._sinks), release) if release is not None else None
        for sink in self._sinks:
            sink.put(data, shared)
        self.count += 1

    def finish(self) -> int:
        """Wait for every file; returns the number of frames written. Raises ValueError when
        fewer frames than announced came, RuntimeError when an encoder failed."""
        if self.count != self.n_frames:
            raise ValueError(f"got {self.count} frames, announced {self.n_frames}")
        while self._sinks:
            self._sinks[0].finish()
            self._sinks.pop(0)
        return self.count

    def abort(self) -> None:
        """Stop every encoder now; safe to call twice."""
        while self._sinks:
            self._sinks.pop().abort()


def encode_video(
    frames: Iterable[np.ndarray],
    outputs: dict[str, Path],
    *,
    n_frames: int,
    fps: float,
    audio: Path | None = None,
    encode: EncodeSettings | None = None,
    on_frame: Callable[[int, np.ndarray], None] | None = None,
) -> int:
    """Encode ``frames`` ((H, W, 3) uint8 RGB, all the same size) into every file in
    ``outputs`` (format -> path, formats from :data:`FORMATS`) at ``fps``, muxing ``audio``
    (any file ffmpeg reads, e.g. WAV) when given, from one pass over the frames.

    Exactly ``n_frames`` frames must come; ``on_frame(index, frame)`` is called for each. Each
    frame must stay unchanged after it is yielded (a new array per frame, as
    :meth:`renderer.render.HeadRenderer.frames` gives). Returns the number of frames written.
    Raises ValueError for a wrong frame count or shape, RuntimeError with ffmpeg's message when
    an encoder fails; on any error every ffmpeg process is stopped (the caller removes the
    partial files).
    """
    if not outputs:
        raise ValueError("no outputs to encode")
    if n_frames < 1:
        raise ValueError(f"n_frames must be at least 1, got {n_frames}")
    writer = None
    try:
        for index, frame in enumerate(frames):
            if writer is None:
                if frame.ndim != 3 or frame.shape[2] != 3 or frame.dtype != np.uint8:
                    raise ValueError(
                        f"frames must be (H, W, 3) uint8, got {frame.shape} {frame.dtype}"
                    )
                writer = VideoWriter(
                    outputs,
                    size_px=(frame.shape[1], frame.shape[0]),
                    fps=fps,
                    n_frames=n_frames,
                    audio=audio,
                    encode=encode,
                )
            writer.write(frame)
            if on_frame is not None:
                on_frame(index, frame)
        if writer is None:
            raise ValueError(f"got 0 frames, announced {n_frames}")
        return writer.finish()
    except BaseException:
        if writer is not None:
            writer.abort()
        raise


@dataclass(frozen=True)
class VideoInfo:
    """What :func:`probe_video` found in a file."""

    n_frames: int
    fps: float
    width: int
    height: int
    video_codec: str
    audio_codec: str | None  # None when the file has no audio stream
    duration_s: float  # the container's duration (ffmpeg prints it to 10 ms)


def probe_video(path: Path) -> VideoInfo:
    """Read a video's first video stream (frame count by decoding, fps, size, codec),
    audio codec and duration by parsing ffmpeg's output. Raises FileNotFoundError for a
    missing file, ValueError naming the file when it holds no readable video stream."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"no such video file: {path}")
    # Decode every frame of the first video stream (counting what a player would show); the
    # final "frame=" of -progress is the count, the stream lines on stderr the rest.
    result = subprocess.run(
        [ffmpeg_exe(), "-hide_banner", "-nostdin", "-i", str(path)]
        + ["-map", "0:v:0", "-f", "null", "-progress", "pipe:1", "-nostats", "-"],
        capture_output=True,
        text=True,
    )
    log = result.stderr
    video = re.search(r"Stream #0:\d+.*?: Video: (\w+).*?, (\d+)x(\d+)[, ].*?([\d.]+) fps", log)
    if result.returncode != 0 or video is None:
        raise ValueError(f"{path}: no readable video stream ({log.strip()[-500:]})")
    audio = re.search(r"Stream #0:\d+.*?: Audio: (\w+)", log)
    frames = re.findall(r"^frame=(\d+)$", result.stdout, flags=re.MULTILINE)
    duration = re.search(r"Duration: (\d+):(\d+):([\d.]+)", log)
    hours, minutes, seconds = duration.groups() if duration else ("0", "0", "nan")
    return VideoInfo(
        n_frames=int(frames[-1]) if frames else 0,
        fps=float(video.group(4)),
        width=int(video.group(2)),
        height=int(video.group(3)),
        video_codec=video.group(1),
        audio_codec=audio.group(1) if audio else None,
        duration_s=int(hours) * 3600 + int(minutes) * 60 + float(seconds),
    )
