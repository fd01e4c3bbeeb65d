"""Benchmark: a clip drawn by one OpenGL context against two (``render_clip(contexts=...)``).

    python -m bench.bench_contexts [--repeats 5]

The render benchmark's 9-second clip (225 frames, 480 px) rendered and encoded to MP4 and to
MP4 + WebM, with one context and with two, alternated repeat by repeat in one process so that
the machine's drift falls on both alike; it prints the medians of wall and CPU time (this
process and its ffmpeg children) and the ratio of one context's to two's.
"""

import argparse
import os
import resource
import statistics
import tempfile
import time

os.environ.setdefault("PYOPENGL_PLATFORM", "egl")

from bench.bench_render import FPS, SECONDS, test_motion  # noqa: E402

FORMATS = {"render + mp4": ("mp4",), "render + mp4 + webm": ("mp4", "webm")}


def cpu_s() -> float:
    return sum(
        u.ru_utime + u.ru_stime
        for u in map(resource.getrusage, (resource.RUSAGE_SELF, resource.RUSAGE_CHILDREN))
    )


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5, help="runs per measurement (median)")
    args = parser.parse_args()
    if args.repeats < 1:
        parser.error("--repeats must be at least 1")

    from renderer.clip import render_clip

    motion = test_motion(FPS * SECONDS)
    print(
        f"{SECONDS}-s clip, {motion.n_frames} frames, 480 px, {os.cpu_count()} CPUs, "
        f"median of {args.repeats}, one and two contexts alternated in one process"
    )
    print(
        f"  {'':22s} {'one wall':>9s} {'two wall':>9s} {'speed-up':>9s} {'one CPU':>8s} {'two CPU':>8s}"
    )
    with tempfile.TemporaryDirectory() as out:
        render_clip(motion, out, formats=("mp4",), contexts=2)  # warm up both paths
        for name, formats in FORMATS.items():
            runs = {1: [], 2: []}
            for _ in range(args.repeats):
                for contexts, times in runs.items():
                    cpu, start = cpu_s(), time.perf_counter()
                    render_clip(motion, out, formats=formats, contexts=contexts)
                    times.append((time.perf_counter() - start, cpu_s() - cpu))
            (one_s, one_cpu), (two_s, two_cpu) = (
                (statistics.median(t[0] for t in r), statistics.median(t[1] for t in r))
                for r in runs.values()
            )
            print(
                f"  {name:22s} {one_s:7.2f} s {two_s:7.2f} s {one_s / two_s:8.2f}x"
                f" {one_cpu:6.2f} s {two_cpu:6.2f} s"
            )


if __name__ == "__main__":
    main()
