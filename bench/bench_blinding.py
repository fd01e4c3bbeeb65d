"""Benchmark: how far a page's clips can be told apart by their sizes, read every way we know.

    python -m bench.bench_blinding [--size-px 480] [--seconds 3] [--no-browser]

Renders one phrase's clips with the project's renderer for four motions that stand for
conditions of different movement (procedural, not a model's output: the head still, a slow
3-degree nod, a smoothed sway, and a jittery random walk like a recording), with one speech-like
tone as their audio, pads each kind to one size as the clip store does
(``renderer.padding.equalise_sizes``), and prints for each clip and kind:

- ``wire``: the file's size, what ``Content-Length`` and Resource Timing say;
- ``stripped``: the file less its trailing zeros;
- ``samples``: the video track's sample sizes summed (MP4 ``stsz``, WebM block sizes), and
  whether each sample equals the first clip's;
- ``payload``: the H.264 samples less their filler NAL units (MP4 only);
- ``decoded``: Chromium's ``webkitVideoDecodedByteCount`` after a whole play (headless
  ``/usr/bin/chromium``; ``--no-browser`` leaves it out).

The spread column is (largest - smallest) / smallest over the clips. ``docs/viewing.md`` keeps
the figures ("What the blinding hides, and what it does not").
"""

import argparse
import functools
import http.server
import os
import subprocess
import tempfile
import threading
from pathlib import Path

os.environ.setdefault("PYOPENGL_PLATFORM", "egl")

import numpy as np  # noqa: E402

from renderer import media_sizes, padding  # noqa: E402
from renderer.clip import render_clip  # noqa: E402
from renderer.render import RenderSettings  # noqa: E402
from renderer.video import ffmpeg_exe  # noqa: E402
from synthesis.motion.maths import Motion  # noqa: E402

FPS = 25
CHROMIUM = "/usr/bin/chromium"
KINDS = ("mp4", "webm")


def motions(n_frames: int, seed: int = 0) -> dict[str, Motion]:
    """Four procedural motions of ``n_frames`` at ``FPS``, from still to jittery (degrees)."""
    t_s = np.arange(n_frames) / FPS
    rng = np.random.default_rng(seed)
    out = {name: np.zeros((n_frames, 6), np.float32) for name in ("still", "nod", "sway", "walk")}
    out["nod"][:, 0] = 3 * np.sin(2 * np.pi * 0.5 * t_s)
    out["sway"][:, 0] = 8 * np.sin(2 * np.pi * 0.8 * t_s)
    out["sway"][:, 2] = 12 * np.sin(2 * np.pi * 0.4 * t_s)
    out["walk"][:, :3] = np.cumsum(rng.normal(0, 1.5, (n_frames, 3)), axis=0)
    return {name: Motion(data, FPS) for name, data in out.items()}


def speech_tone(path: Path, seconds: float) -> Path:
    """A 220 Hz tone, amplitude-modulated at 4 Hz like syllables: the clips' one audio track."""
    source = f"sine=frequency=220:duration={seconds},volume='0.5+0.5*sin(8*PI*t)':eval=frame"
    subprocess.run(
        [ffmpeg_exe(), "-y", "-loglevel", "error", "-f", "lavfi", "-i", source, str(path)],
        check=True,
        capture_output=True,
    )
    return path


def phrase_clips(folder: Path, *, size_px: int, seconds: float) -> dict[str, dict[str, Path]]:
    """``{motion: {"mp4": path, "webm": path}}``: one phrase's clips, padded as stored."""
    audio = speech_tone(folder / "speech.wav", seconds)
    settings = RenderSettings(size_px=size_px)
    clips = {}
    for name, motion in motions(round(seconds * FPS)).items():
        clip = render_clip(motion, folder / name, audio=audio, settings=settings, poster="rest")
        clips[name] = {"mp4": clip.mp4, "webm": clip.webm}
    for kind in KINDS:
        padding.equalise_sizes([files[kind] for files in clips.values()])
    return clips


def readings(path: Path) -> dict[str, object]:
    """Every size reading of one clip that needs no browser; ``video`` is its sample sizes."""
    if path.suffix == ".mp4":
        tracks = media_sizes.mp4_sample_sizes(path)
        payload = sum(media_sizes.mp4_payload_sizes(path))
    else:
        tracks, payload = media_sizes.webm_block_sizes(path), None
    return {
        "wire": path.stat().st_size,
        "stripped": media_sizes.stripped_size(path),
        "samples": sum(tracks["video"]),
        "payload": payload,
        "video": tracks["video"],
        "audio": tracks.get("audio"),
    }


def decoded_byte_counts(paths: list[Path], browser=None) -> list[int]:
    """Chromium's ``webkitVideoDecodedByteCount`` for each file after a whole muted play, in
    ``browser`` (a Playwright Chromium; one is launched when None). A test passes the suite's
    session browser: Playwright's sync API cannot start twice in one thread."""
    root = Path(os.path.commonpath([p.parent for p in paths]))
    handler = functools.partial(_QuietHandler, directory=str(root))
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    base = f"http://127.0.0.1:{server.server_port}"
    try:
        if browser is not None:
            return _play_each(browser, base, root, paths)
        from playwright.sync_api import sync_playwright

        args = ["--headless", "--no-sandbox", "--disable-gpu", "--mute-audio"]
        args += ["--autoplay-policy=no-user-gesture-required"]
        with sync_playwright() as playwright:
            launched = playwright.chromium.launch(executable_path=CHROMIUM, args=args)
            try:
                return _play_each(launched, base, root, paths)
            finally:
                launched.close()
    finally:
        server.shutdown()
        server.server_close()


def _play_each(browser, base: str, root: Path, paths: list[Path]) -> list[int]:
    context = browser.new_context()
    try:
        page = context.new_page()
        page.goto(f"{base}/")
        return [
            page.evaluate(_PLAY_WHOLE, f"{base}/{p.relative_to(root).as_posix()}") for p in paths
        ]
    finally:
        context.close()


_PLAY_WHOLE = """async (url) => {
  const video = document.createElement("video");
  video.muted = true;
  video.playbackRate = 4;
  document.body.append(video);
  const ended = new Promise((resolve, reject) => {
    video.onended = resolve;
    video.onerror = () => reject(new Error("cannot play " + url + ": " + video.error.message));
  });
  video.src = url;
  await video.play();
  await ended;
  const count = video.webkitVideoDecodedByteCount;
  video.remove();
  return count;
}"""


class _QuietHandler(http.server.SimpleHTTPRequestHandler):
    def log_message(self, *args) -> None:
        pass


def spread(values: list[int]) -> str:
    low, high = min(values), max(values)
    return "equal" if low == high else f"{100 * (high - low) / low:.1f} %"


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--size-px", type=int, default=480, help="clip width and height")
    parser.add_argument("--seconds", type=float, default=3.0, help="each clip's length")
    parser.add_argument("--no-browser", action="store_true", help="skip Chromium's byte count")
    args = parser.parse_args(argv)
    if args.seconds <= 0:
        parser.error("--seconds must be positive")
    with tempfile.TemporaryDirectory(prefix="bench-blinding-") as folder:
        clips = phrase_clips(Path(folder), size_px=args.size_px, seconds=args.seconds)
        print(f"{len(clips)} clips of {args.seconds:g} s at {args.size_px} px, padded per kind")
        for kind in KINDS:
            paths = [files[kind] for files in clips.values()]
            rows = {name: readings(files[kind]) for name, files in clips.items()}
            if not args.no_browser:
                for row, count in zip(rows.values(), decoded_byte_counts(paths), strict=True):
                    row["decoded"] = count
            columns = [c for c in ("wire", "stripped", "samples", "payload", "decoded")]
            columns = [c for c in columns if rows["still"].get(c) is not None]
            print(f"\n{kind:8}" + "".join(f"{c:>12}" for c in columns) + "  samples as still's")
            for name, row in rows.items():
                same = row["video"] == rows["still"]["video"]
                cells = "".join(f"{row[c]:>12}" for c in columns)
                print(f"{name:8}{cells}  {'yes' if same else 'no'}")
            spreads = "".join(f"{spread([r[c] for r in rows.values()]):>12}" for c in columns)
            print(f"{'spread':8}{spreads}")
            audio = [row["audio"] for row in rows.values()]
            print(f"audio samples equal in every clip: {all(a == audio[0] for a in audio)}")


if __name__ == "__main__":
    main()
