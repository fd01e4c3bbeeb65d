"""Benchmark: encoder settings for the stimuli, timed and checked for quality against lossless.

    python -m bench.bench_encode [--repeats 2] [--quick]
    python -m bench.bench_encode --cbr [--repeats 1]


Renders the render benchmark's 9-second clip (225 frames, 480 px) once into memory, in the
layout the renderer hands the encoders (RGBA, bottom row first), writes it losslessly (FFV1) as
the reference, then encodes the same frames with each candidate setting through
:class:`renderer.video.VideoWriter`, as a clip is made. For each it prints the median wall time,
the encoder's CPU seconds (what competes with rendering on two cores), the file size, and SSIM
and PSNR against the reference (ffmpeg's ssim and psnr filters, both sides in yuv444p). The
current default of each codec is the baseline; the choice printed at the end is the candidate
with the fewest CPU seconds whose SSIM is at least the baseline's (less 0.0005) and whose file is
at most 5 % larger. ``docs/encoding.md`` keeps the table and the choice.

``--cbr`` compares the stimuli's constant bitrate with filler (the blinding) at several bits per
pixel against CRF 20, each row with its size less the filler NAL units
(:func:`renderer.media_sizes.mp4_payload_sizes`): the table of encoding.md's "Constant bitrate".
"""

import argparse
import os
import re
import resource
import statistics
import subprocess
import tempfile
import time
from dataclasses import dataclass, replace
from pathlib import Path

os.environ.setdefault("PYOPENGL_PLATFORM", "egl")

import numpy as np  # noqa: E402

from bench.bench_render import FPS, SECONDS, test_motion  # noqa: E402
from renderer import media_sizes  # noqa: E402
from renderer.render import HeadRenderer, RenderSettings  # noqa: E402
from renderer.video import REFERENCE_FORMAT, EncodeSettings, VideoWriter, ffmpeg_exe  # noqa: E402

# Constant quality (CRF), which the candidates vary; stimuli use constant bitrate (encoding.md).
BASELINE = EncodeSettings(
    crf_h264=20, h264_cbr_bits_per_pixel=None, h264_preset="veryfast", crf_vp9=33, vp9_cpu_used=8
)
SSIM_SLACK = 0.0005
SIZE_SLACK = 1.05


@dataclass(frozen=True)
class Result:
    fmt: str
    label: str
    encode: EncodeSettings
    wall_s: float
    cpu_s: float
    size_kb: float
    ssim: float
    psnr_db: float


def candidates(quick: bool) -> list[tuple[str, str, EncodeSettings]]:
    """(format, label, settings): the baseline first for each codec."""
    out = [("mp4", "baseline veryfast crf20", BASELINE)]
    presets = (
        ("superfast", "veryfast") if quick else ("ultrafast", "superfast", "veryfast", "faster")
    )
    crfs = (20, 23) if quick else (18, 20, 22, 23, 24)
    for preset in presets:
        for crf in crfs:
            for tune in (None, "animation"):
                for threads in (0, 1):
                    settings = replace(BASELINE, h264_preset=preset, crf_h264=crf, h264_tune=tune)
                    settings = replace(settings, threads=threads)
                    if settings == BASELINE:
                        continue
                    label = f"{preset} crf{crf}" + (f" tune={tune}" if tune else "")
                    label += f" threads={threads or 'auto'}"
                    out.append(("mp4", label, settings))
    out.append(("webm", "baseline rt cpu8 crf33", BASELINE))
    for cpu_used in (7, 8) if quick else (6, 7, 8):
        for crf in (33, 36) if quick else (30, 33, 36, 38):
            for threads in (0, 1, 2):
                settings = replace(BASELINE, vp9_cpu_used=cpu_used, crf_vp9=crf, threads=threads)
                if settings == BASELINE:
                    continue
                label = f"rt cpu{cpu_used} crf{crf} threads={threads or 'auto'}"
                out.append(("webm", label, settings))
    return out


def render_raw_frames(n_frames: int, settings: RenderSettings) -> list[np.ndarray]:
    """The clip's frames as the renderer gives them to the encoders."""
    with HeadRenderer(settings) as renderer:
        frames = []
        for rotation, translation in renderer.poses(test_motion(n_frames)):
            raw = np.empty(renderer.raw_shape, np.uint8)
            frames.append(renderer.render_into(raw, rotation, translation))
        return frames


def children_cpu_s() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def encode(frames, fmt: str, path: Path, settings: EncodeSettings) -> tuple[float, float]:
    """Encode ``frames`` to ``path``; returns (wall seconds, ffmpeg CPU seconds)."""
    height, width = frames[0].shape[:2]
    cpu, start = children_cpu_s(), time.perf_counter()
    with VideoWriter(
        {fmt: path},
        size_px=(width, height),
        fps=FPS,
        n_frames=len(frames),
        encode=settings,
        pix_fmt="rgba",
        bottom_up=True,
    ) as writer:
        for frame in frames:
            writer.write(frame)
        writer.finish()
    return time.perf_counter() - start, children_cpu_s() - cpu


def quality(path: Path, reference: Path) -> tuple[float, float]:
    """(SSIM, PSNR dB) of ``path`` against ``reference`` over all frames, in yuv444p."""
    graph = (
        "[0:v]format=yuv444p,split[a1][a2];[1:v]format=yuv444p,split[b1][b2];"
        "[a1][b1]ssim;[a2][b2]psnr"
    )
    result = subprocess.run(
        [ffmpeg_exe(), "-hide_banner", "-nostdin", "-i", str(path), "-i", str(reference)]
        + ["-lavfi", graph, "-f", "null", "-"],
        capture_output=True,
        text=True,
    )
    ssim = re.search(r"SSIM .*All:([\d.]+)", result.stderr)
    psnr = re.search(r"PSNR .*average:([\d.]+|inf)", result.stderr)
    if result.returncode != 0 or not ssim or not psnr:
        raise RuntimeError(f"ffmpeg could not compare {path}: {result.stderr[-500:]}")
    return float(ssim.group(1)), float(psnr.group(1))


# Bits per pixel of each frame that --cbr compares (EncodeSettings.h264_cbr_bits_per_pixel).
CBR_BITS_PER_PIXEL = (0.10, 0.15, 0.20, 0.30)


def cbr_candidates() -> list[tuple[str, str, EncodeSettings]]:
    """(format, label, settings): CRF 20 (the baseline), then each constant bitrate."""
    out = [("mp4", "baseline veryfast crf20", BASELINE)]
    for bits in CBR_BITS_PER_PIXEL:
        settings = replace(BASELINE, h264_cbr_bits_per_pixel=bits)
        out.append(("mp4", f"cbr {bits:.2f} bit/px", settings))
    return out


def choose(results: list[Result], fmt: str) -> Result:
    """The candidate with the fewest CPU seconds at the baseline's quality and size."""
    rows = [r for r in results if r.fmt == fmt]
    base = rows[0]
    fit = [
        r
        for r in rows
        if r.ssim >= base.ssim - SSIM_SLACK and r.size_kb <= base.size_kb * SIZE_SLACK
    ]
    return min(fit, key=lambda r: r.cpu_s)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=2, help="encodes per candidate (median)")
    parser.add_argument("--quick", action="store_true", help="a smaller grid of candidates")
    parser.add_argument(
        "--cbr", action="store_true", help="constant bitrates with filler against CRF 20 instead"
    )
    args = parser.parse_args()
    if args.repeats < 1:
        parser.error("--repeats must be at least 1")
    n_frames = FPS * SECONDS
    frames = render_raw_frames(n_frames, RenderSettings())
    results = []
    with tempfile.TemporaryDirectory() as tmp:
        reference = Path(tmp) / f"reference.{REFERENCE_FORMAT}"
        encode(frames, REFERENCE_FORMAT, reference, BASELINE)
        grid = cbr_candidates() if args.cbr else candidates(args.quick)
        for index, (fmt, label, settings) in enumerate(grid):
            path = Path(tmp) / f"c{index}.{fmt}"
            timings = [encode(frames, fmt, path, settings) for _ in range(args.repeats)]
            ssim, psnr = quality(path, reference)
            row = Result(
                fmt=fmt,
                label=label,
                encode=settings,
                wall_s=statistics.median(t[0] for t in timings),
                cpu_s=statistics.median(t[1] for t in timings),
                size_kb=path.stat().st_size / 1024,
                ssim=ssim,
                psnr_db=psnr,
            )
            results.append(row)
            payload = sum(media_sizes.mp4_payload_sizes(path)) / 1024 if fmt == "mp4" else None
            print(
                f"{fmt:4s} {label:42s} {row.wall_s:5.2f} s  cpu {row.cpu_s:5.2f} s  "
                f"{row.size_kb:6.0f} KiB  SSIM {row.ssim:.5f}  PSNR {row.psnr_db:5.2f} dB"
                + (f"  without filler {payload:6.0f} KiB" if payload is not None else ""),
                flush=True,
            )
    if args.cbr:
        return
    print(
        f"\n{SECONDS}-s clip, {n_frames} frames, 480 px, {os.cpu_count()} CPUs, median of "
        f"{args.repeats}; chosen: fewest CPU s with SSIM >= baseline - {SSIM_SLACK} "
        f"and size <= baseline x {SIZE_SLACK}"
    )
    for fmt in ("mp4", "webm"):
        base = next(r for r in results if r.fmt == fmt)
        best = choose(results, fmt)
        print(
            f"  {fmt}: {best.label}: cpu {best.cpu_s:.2f} s ({base.cpu_s / best.cpu_s:.2f}x "
            f"less than {base.label}), wall {best.wall_s:.2f} s ({base.wall_s / best.wall_s:.2f}x), "
            f"{best.size_kb:.0f} KiB vs {base.size_kb:.0f}, SSIM {best.ssim:.5f} vs {base.ssim:.5f}"
        )


if __name__ == "__main__":
    main()
