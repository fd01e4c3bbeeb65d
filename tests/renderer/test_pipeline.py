"""The concurrent render-and-encode path: the same frames as a serial render, valid files, and a
clean stop when an encoder dies in the middle of a clip."""

import os
import signal
import subprocess
import threading

import numpy as np
import pytest

from renderer.clip import encode_motion, render_clip
from renderer.render import HeadRenderer, RenderSettings
from renderer.video import QUEUE_FRAMES, VideoWriter, ffmpeg_exe, probe_video
from synthesis.motion.maths import Motion

SMALL = RenderSettings(size_px=96)


def turning(n_frames: int, fps: float = 25) -> Motion:
    """Every frame a different pose: a nod and a shake."""
    t_s = np.arange(n_frames) / fps
    data = np.zeros((n_frames, 6), dtype=np.float32)
    data[:, 0] = 15 * np.sin(2 * np.pi * t_s)
    data[:, 2] = 30 * np.sin(2 * np.pi * 0.5 * t_s)
    data[:, 1] = np.linspace(0, 8, n_frames)  # a slow roll: no two frames alike
    return Motion(data, fps)


def decode_rgb(path, size_px: int) -> np.ndarray:
    """Every frame of a video as (N, H, W, 3) uint8 RGB."""
    raw = subprocess.run(
        [ffmpeg_exe(), "-loglevel", "error", "-i", str(path)]
        + ["-f", "rawvideo", "-pix_fmt", "rgb24", "pipe:1"],
        check=True,
        capture_output=True,
    ).stdout
    return np.frombuffer(raw, np.uint8).reshape(-1, size_px, size_px, 3)


def ffmpeg_children() -> list[int]:
    """Process ids of this process's children that are ffmpeg (zombies included).

    Read from every process's ``stat`` (its parent's process id), not from each thread's
    ``/proc/self/task/<tid>/children``: a thread that ends between the listing and the read
    raised FileNotFoundError (CI, 2026-12-25), and a process reaped meanwhile is skipped here."""
    me, found = os.getpid(), []
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open(f"/proc/{entry}/stat") as stat:
                parent = int(stat.read().rsplit(")", 1)[1].split()[1])  # after "(comm) state"
            if parent != me:
                continue
            with open(f"/proc/{entry}/cmdline", "rb") as cmdline:
                command = cmdline.read()
        except (FileNotFoundError, ProcessLookupError):
            continue
        # A zombie's cmdline is empty: the name in stat says what it was.
        if b"ffmpeg" in command or (not command and _comm(entry).startswith("ffmpeg")):
            found.append(int(entry))
    return sorted(found)


def _comm(pid: str) -> str:
    try:
        with open(f"/proc/{pid}/comm") as comm:
            return comm.read().strip()
    except FileNotFoundError:
        return ""


def writer_threads() -> list[threading.Thread]:
    """The encoders' writer threads and the second context's thread still alive."""
    names = ("ffmpeg-", "render-odd-frames")
    return [t for t in threading.enumerate() if t.name.startswith(names) and t.is_alive()]


@pytest.mark.slow
def test_the_concurrent_path_encodes_exactly_the_frames_of_a_serial_render(tmp_path):
    # More frames than the ring holds, and two encoders reading every buffer: a buffer handed
    # back too early would show up as a wrong frame in the lossless file.
    n_frames = 3 * (QUEUE_FRAMES + 2)
    motion = turning(n_frames)
    with HeadRenderer(SMALL) as renderer:
        serial = np.stack(list(renderer.frames(motion)))
        outputs = {"mkv": tmp_path / "lossless.mkv", "mp4": tmp_path / "clip.mp4"}
        assert encode_motion(renderer, motion, outputs) == n_frames
    decoded = decode_rgb(outputs["mkv"], 96)
    assert decoded.shape == serial.shape
    np.testing.assert_array_equal(decoded, serial)
    assert len({frame.tobytes() for frame in serial}) == n_frames  # every frame differs
    assert probe_video(outputs["mp4"]).n_frames == n_frames


@pytest.mark.slow
def test_two_contexts_encode_exactly_the_frames_of_one(tmp_path):
    n_frames = 3 * (QUEUE_FRAMES + 2) + 1  # odd: the first context draws the last frame
    motion = turning(n_frames)
    with HeadRenderer(SMALL) as renderer:
        serial = np.stack(list(renderer.frames(motion)))
        outputs = {"mkv": tmp_path / "lossless.mkv"}
        assert renderer.can_have_sibling
        assert encode_motion(renderer, motion, outputs, contexts=2) == n_frames
    np.testing.assert_array_equal(decode_rgb(outputs["mkv"], 96), serial)
    assert writer_threads() == []


@pytest.mark.slow  # over 1.5 s: not in make test-quick
def test_an_error_in_the_second_context_stops_the_clip_and_leaves_nothing(tmp_path, monkeypatch):
    original = HeadRenderer.sibling

    def failing_sibling(self):
        second = original(self)

        def render_motion(motion, take):
            yield from iter([take(), take()])
            raise OSError("the second context failed")

        second.render_motion = render_motion
        return second

    monkeypatch.setattr(HeadRenderer, "sibling", failing_sibling)
    out = tmp_path / "out"
    with pytest.raises(OSError, match="the second context failed"):
        render_clip(turning(40), out, settings=SMALL, contexts=2)
    assert list(out.iterdir()) == []
    assert ffmpeg_children() == [] and writer_threads() == []
    monkeypatch.undo()
    assert render_clip(turning(6), out, settings=SMALL, contexts=2).n_frames == 6  # and after


@pytest.mark.parametrize("contexts", [0, 3, "2"])
def test_render_clip_refuses_a_context_count_it_cannot_use(tmp_path, contexts):
    with pytest.raises(ValueError, match="contexts must be 1 or 2"):
        render_clip(turning(3), tmp_path, settings=SMALL, contexts=contexts)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.slow
def test_clips_are_yuv420p_h264_with_faststart_and_vp9(tmp_path):
    clip = render_clip(turning(20), tmp_path, settings=SMALL)
    for path, codec in ((clip.mp4, "h264"), (clip.webm, "vp9")):
        log = subprocess.run(
            [ffmpeg_exe(), "-hide_banner", "-i", str(path)], capture_output=True, text=True
        ).stderr
        assert f"Video: {codec}" in log and "yuv420p" in log
    data = clip.mp4.read_bytes()
    assert 0 < data.index(b"moov") < data.index(b"mdat")  # faststart: the index comes first


@pytest.mark.slow
def test_an_encoder_dying_mid_clip_stops_the_clip_and_leaves_nothing(tmp_path):
    out = tmp_path / "out"
    killed = []

    def kill_one_encoder(done, total):
        if done == 5:
            victim = ffmpeg_children()[-1]
            os.kill(victim, signal.SIGKILL)
            killed.append(victim)

    with pytest.raises(RuntimeError, match="ffmpeg failed"):
        render_clip(turning(150), out, settings=SMALL, progress=kill_one_encoder, contexts=2)
    assert killed
    assert list(out.iterdir()) == []  # no final names, no temporary files
    assert ffmpeg_children() == []  # every ffmpeg reaped, the killed one and the other
    assert writer_threads() == []


def test_the_writer_refuses_frames_of_the_wrong_shape_and_stops_its_encoders(tmp_path):
    with pytest.raises(ValueError, match=r"frame 0 is \(8, 8, 3\)"):
        with VideoWriter({"mp4": tmp_path / "x.mp4"}, size_px=(16, 16), fps=25, n_frames=2) as w:
            w.write(np.zeros((8, 8, 3), np.uint8))
    assert ffmpeg_children() == []
    assert writer_threads() == []


def test_the_writer_hands_each_buffer_back_once_every_encoder_has_it(tmp_path):
    released = []
    outputs = {"mp4": tmp_path / "x.mp4", "webm": tmp_path / "x.webm"}
    frames = [np.full((16, 16, 3), i * 20, np.uint8) for i in range(6)]
    with VideoWriter(outputs, size_px=(16, 16), fps=25, n_frames=6) as writer:
        for index, frame in enumerate(frames):
            writer.write(frame, release=lambda index=index: released.append(index))
        assert writer.finish() == 6
    assert sorted(released) == list(range(6))
    assert probe_video(outputs["webm"]).n_frames == 6


def test_the_stimulus_formats_share_one_ffmpeg_and_get_the_frames_one_each_would(tmp_path):
    frames = [np.full((32, 32, 3), (i * 37) % 256, np.uint8) for i in range(12)]
    frames = [np.ascontiguousarray(np.roll(f, i, axis=1)) for i, f in enumerate(frames)]
    shared = {"mp4": tmp_path / "shared.mp4", "webm": tmp_path / "shared.webm"}
    counts = []
    with VideoWriter(shared, size_px=(32, 32), fps=25, n_frames=12) as writer:
        counts.append(len(ffmpeg_children()))
        for frame in frames:
            writer.write(frame)
        writer.finish()
    assert counts == [1]
    for fmt in ("mp4", "webm"):  # the same encoder, alone, from the same frames
        alone = tmp_path / f"alone.{fmt}"
        with VideoWriter({fmt: alone}, size_px=(32, 32), fps=25, n_frames=12) as writer:
            for frame in frames:
                writer.write(frame)
            writer.finish()
        np.testing.assert_array_equal(decode_rgb(shared[fmt], 32), decode_rgb(alone, 32))


def test_a_reference_file_gets_its_own_ffmpeg_beside_the_shared_one(tmp_path):
    outputs = {f: tmp_path / f"x.{f}" for f in ("mp4", "webm", "mkv")}
    with VideoWriter(outputs, size_px=(16, 16), fps=25, n_frames=2) as writer:
        assert len(ffmpeg_children()) == 2
        for _ in range(2):
            writer.write(np.zeros((16, 16, 3), np.uint8))
        writer.finish()
    assert all(probe_video(path).n_frames == 2 for path in outputs.values())


@pytest.mark.parametrize(
    "lp_threads, cores, expected",
    [(None, 2, 2), (None, 1, 1), ("2", 2, 2), ("1", 2, 1), ("0", 8, 1), ("", 2, 2)],
)
def test_a_clip_gets_two_contexts_only_where_a_core_would_otherwise_wait(
    monkeypatch, lp_threads, cores, expected
):
    from renderer.clip import default_contexts

    if lp_threads is None:
        monkeypatch.delenv("LP_NUM_THREADS", raising=False)
    else:
        monkeypatch.setenv("LP_NUM_THREADS", lp_threads)
    monkeypatch.setattr(os, "cpu_count", lambda: cores)
    assert default_contexts() == expected
