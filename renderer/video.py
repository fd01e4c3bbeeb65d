"""Frames to video files with the ffmpeg binary that imageio-ffmpeg ships.

Each output (H.264 MP4, VP9 WebM) is one ffmpeg process reading raw RGB frames from a pipe, fed
by its own writer thread, so encoding runs in parallel with rendering and several formats come
from one render pass. The audio, when given, is padded with silence or cut so that every output
lasts exactly ``n_frames / fps`` seconds. :func:`probe_video` reads back what a file holds by
parsing ``ffmpeg -i`` (imageio-ffmpeg ships no ffprobe).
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
    """Codec settings shared by every output."""

    crf_h264: int = 20  # x264 constant rate factor
    h264_preset: str = "veryfast"  # x264 speed preset
    crf_vp9: int = 33  # libvpx-vp9 constant quality
    audio_bitrate_kbps: int = 96  # AAC in MP4, Opus in WebM


def ffmpeg_command(
    fmt: str,
    out_path: Path,
    *,
    size_px: tuple[int, int],
    fps: float,
    n_frames: int,
    audio: Path | None,
    encode: EncodeSettings,
) -> list[str]:
    """The ffmpeg command line that reads ``n_frames`` raw rgb24 frames of ``size_px`` (width,
    height) from stdin and writes ``fmt`` ('mp4' or 'webm') to ``out_path``."""
    if fmt not in FORMATS:
        raise ValueError(f"unknown video format {fmt!r}; expected one of {FORMATS}")
    width, height = size_px
    rate = fps_arg(fps)
    duration_s = n_frames / fps
    command = [ffmpeg_exe(), "-hide_banner", "-loglevel", "error", "-nostdin", "-y"]
    command += ["-f", "rawvideo", "-pix_fmt", "rgb24", "-s", f"{width}x{height}", "-r", rate]
    command += ["-i", "pipe:0"]
    if audio is not None:
        command += ["-i", str(audio)]
    command += ["-map", "0:v:0"]
    if fmt == "mp4":
        command += ["-c:v", "libx264", "-preset", encode.h264_preset, "-crf", str(encode.crf_h264)]
        command += ["-pix_fmt", "yuv420p", "-movflags", "+faststart"]
    else:
        command += ["-c:v", "libvpx-vp9", "-deadline", "realtime", "-cpu-used", "8"]
        command += ["-row-mt", "1", "-lag-in-frames", "0", "-b:v", "0", "-crf", str(encode.crf_vp9)]
        command += ["-pix_fmt", "yuv420p"]
    if audio is not None:
        codec = "aac" if fmt == "mp4" else "libopus"
        # Pad short audio with silence; -t below cuts long audio: the clip lasts n_frames / fps.
        command += ["-map", "1:a:0", "-c:a", codec, "-b:a", f"{encode.audio_bitrate_kbps}k"]
        command += ["-af", "apad"]
    command += ["-r", rate, "-frames:v", str(n_frames), "-t", f"{duration_s:.6f}"]
    command += ["-f", fmt, str(out_path)]
    return command


class _FfmpegSink:
    """One ffmpeg process and the thread that feeds it frames from a small queue."""

    def __init__(self, command: list[str], label: str):
        self.label = label
        self._stderr = tempfile.TemporaryFile()
        self._process = subprocess.Popen(
            command, stdin=subprocess.PIPE, stdout=subprocess.DEVNULL, stderr=self._stderr
        )
        self._queue: queue.Queue = queue.Queue(maxsize=8)
        self._error: BaseException | None = None
        self._thread = threading.Thread(target=self._feed, name=f"ffmpeg-{label}", daemon=True)
        self._thread.start()

    def _feed(self):
        try:
            while (frame := self._queue.get()) is not None:
                self._process.stdin.write(frame)
        except BaseException as error:  # a broken pipe: ffmpeg died; its stderr says why
            self._error = error
            while self._queue.get() is not None:  # drain so put() never blocks forever
                pass
        finally:
            try:
                self._process.stdin.close()
            except OSError:
                pass

    def put(self, frame: memoryview) -> None:
        self._queue.put(frame)

    def finish(self) -> None:
        """Close the input, wait for ffmpeg; raise RuntimeError with its stderr if it failed."""
        self._queue.put(None)
        self._thread.join()
        returncode = self._process.wait()
        self._stderr.seek(0)
        stderr = self._stderr.read().decode(errors="replace").strip()
        self._stderr.close()
        if returncode != 0 or self._error is not None:
            raise RuntimeError(f"ffmpeg failed writing {self.label} (exit {returncode}): {stderr}")

    def abort(self) -> None:
        """Stop ffmpeg now (after an error elsewhere)."""
        self._process.kill()
        try:
            self._queue.put_nowait(None)
        except queue.Full:
            pass
        self._process.wait()
        self._thread.join(timeout=5)
        self._stderr.close()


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

    Exactly ``n_frames`` frames must come; ``on_frame(index, frame)`` is called for each.
    Returns the number of frames written. Raises ValueError for a wrong frame count or shape,
    RuntimeError with ffmpeg's message when an encoder fails; on any error every ffmpeg process
    is stopped (the caller removes the partial files).
    """
    if not outputs:
        raise ValueError("no outputs to encode")
    if n_frames < 1:
        raise ValueError(f"n_frames must be at least 1, got {n_frames}")
    encode = encode or EncodeSettings()
    sinks: list[_FfmpegSink] = []
    count = 0
    try:
        shape = None
        for frame in frames:
            if shape is None:
                shape = frame.shape
                if frame.ndim != 3 or frame.shape[2] != 3 or frame.dtype != np.uint8:
                    raise ValueError(
                        f"frames must be (H, W, 3) uint8, got {frame.shape} {frame.dtype}"
                    )
                size = (frame.shape[1], frame.shape[0])
                for fmt, path in outputs.items():
                    command = ffmpeg_command(
                        fmt,
                        path,
                        size_px=size,
                        fps=fps,
                        n_frames=n_frames,
                        audio=audio,
                        encode=encode,
                    )
                    sinks.append(_FfmpegSink(command, f"{fmt} {path}"))
            elif frame.shape != shape:
                raise ValueError(f"frame {count} has shape {frame.shape}, the first had {shape}")
            if count >= n_frames:
                raise ValueError(f"more than the announced {n_frames} frames")
            data = memoryview(np.ascontiguousarray(frame)).cast("B")
            for sink in sinks:
                sink.put(data)
            if on_frame is not None:
                on_frame(count, frame)
            count += 1
        if count != n_frames:
            raise ValueError(f"got {count} frames, announced {n_frames}")
        while sinks:
            sinks[0].finish()
            sinks.pop(0)
    except BaseException:
        for sink in sinks:
            sink.abort()
        raise
    return count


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
