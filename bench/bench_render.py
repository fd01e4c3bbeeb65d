"""Benchmark: today's renderer against the one of commit 50ad6bd, naive pyrender, and the study.

    python -m bench.bench_render [--repeats 3] [--naive-frames 25] [--no-batch]

In one run it prints, as medians with the ratio to the baseline beside them:

- a 9-second clip (225 frames at 25 fps, 480 px): rendering alone, rendered and encoded to MP4,
  and to MP4 + WebM from one render pass (``render_clip``), for this tree and for the
  **baseline**, the renderer of commit ``50ad6bd`` (before the concurrent pipeline), checked out
  for the run as a temporary ``git worktree`` and run by the same Python. Each tree is timed in
  its own long-lived process; the two are timed in turn, repeat by repeat, so load on the
  machine falls on both alike;
- naive pyrender use: a new OffscreenRenderer and scene for every frame with pyrender's own
  shaders and depth read-back, encoded to MP4 the same way, on a shorter clip
  (``--naive-frames``) and compared per frame;
- the study's 36 stimuli (9 test phrases of 5 to 9 s x 4 conditions, synthesis included, from
  the corpus in ``HEADMOTION_CORPUS`` and the checkpoints in ``models/``): the baseline's
  ``python -m stimuli study`` against this tree's synthesis feeding
  :func:`renderer.batch.render_clips`, each as its own process, timed from the outside.

The goals (issue 14, on the developers' two-core machine): MP4 < 1.8 s, MP4 + WebM < 2.5 s,
36 stimuli < 60 s.
"""

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("PYOPENGL_PLATFORM", "egl")

import numpy as np  # noqa: E402

from synthesis.motion.maths import Motion  # noqa: E402

FPS = 25
SECONDS = 9
BASELINE_COMMIT = "50ad6bd"
ROOT = Path(__file__).resolve().parent.parent
MODES = ("render only (no encode)", "render + mp4", "render + mp4 + webm")
GOALS_S = {"render + mp4": 1.8, "render + mp4 + webm": 2.5, "36 stimuli": 60.0}

# Run in a child process inside either tree: only APIs that both trees have.
TIMER = """
import json, os, resource, sys, tempfile, time
os.environ.setdefault("PYOPENGL_PLATFORM", "egl")
import numpy as np
from renderer.clip import render_clip
from renderer.render import HeadRenderer, RenderSettings
from synthesis.motion.maths import Motion
motion = Motion(np.load(sys.argv[1]), 25)
out = tempfile.mkdtemp()
def run(mode):
    if mode == "render only (no encode)":
        with HeadRenderer(RenderSettings()) as renderer:
            for _ in renderer.frames(motion):
                pass
    elif mode == "render + mp4":
        render_clip(motion, out, formats=("mp4",))
    else:
        render_clip(motion, out, formats=("mp4", "webm"))
run("render + mp4")  # warm up: imports, shader compilation, file cache
print("ready", flush=True)
def cpu_s():
    return sum(
        u.ru_utime + u.ru_stime
        for u in map(resource.getrusage, (resource.RUSAGE_SELF, resource.RUSAGE_CHILDREN))
    )
for line in sys.stdin:
    cpu, start = cpu_s(), time.perf_counter()
    run(line.strip())
    print(json.dumps([time.perf_counter() - start, cpu_s() - cpu]), flush=True)
"""


def test_motion(n_frames: int) -> Motion:
    """A nod and a shake at once: every frame's pose differs."""
    t_s = np.arange(n_frames) / FPS
    data = np.zeros((n_frames, 6), dtype=np.float32)
    data[:, 0] = 12 * np.sin(2 * np.pi * 0.7 * t_s)
    data[:, 1] = 4 * np.sin(2 * np.pi * 0.3 * t_s)
    data[:, 2] = 25 * np.sin(2 * np.pi * 0.4 * t_s)
    return Motion(data, FPS)


def naive_frames(motion: Motion, settings):
    """Naive pyrender use: a new scene, mesh upload and OffscreenRenderer for every frame."""
    import pyrender

    from renderer.head import build_head
    from renderer.render import build_scene, head_pose

    head = build_head()
    for row in motion.data:
        scene, head_node, _ = build_scene(settings, head)
        scene.set_pose(head_node, head_pose(row[:3]))
        renderer = pyrender.OffscreenRenderer(settings.size_px, settings.size_px)
        color, _depth = renderer.render(scene)
        renderer.delete()
        yield np.ascontiguousarray(color)


def timed(function, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


class BaselineTree:
    """A temporary ``git worktree`` of the baseline commit, removed on exit."""

    def __init__(self, commit: str):
        self.commit = commit
        self._tmp = tempfile.TemporaryDirectory(prefix="bench-baseline-")
        self.path = Path(self._tmp.name) / "tree"

    def __enter__(self):
        subprocess.run(
            ["git", "-C", str(ROOT), "worktree", "add", "--detach", str(self.path), self.commit],
            check=True,
            capture_output=True,
        )
        return self

    def __exit__(self, *exc):
        subprocess.run(
            ["git", "-C", str(ROOT), "worktree", "remove", "--force", str(self.path)],
            capture_output=True,
        )
        self._tmp.cleanup()


def tree_env(tree: Path) -> dict:
    return {**os.environ, "PYTHONPATH": str(tree), "PYOPENGL_PLATFORM": "egl"}


class ClipTimer:
    """A child process in ``tree`` that times one clip mode per request."""

    def __init__(self, tree: Path, motion_path: Path):
        self._process = subprocess.Popen(
            [sys.executable, "-c", TIMER, str(motion_path)],
            cwd=tree,
            env=tree_env(tree),
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            text=True,
        )
        if self._process.stdout.readline().strip() != "ready":
            raise RuntimeError(f"the clip timer in {tree} did not start")

    def time(self, mode: str) -> tuple[float, float]:
        """(wall seconds, CPU seconds of the process and its ffmpeg children) of one run."""
        self._process.stdin.write(mode + "\n")
        self._process.stdin.flush()
        wall_s, cpu_s = json.loads(self._process.stdout.readline())
        return wall_s, cpu_s

    def close(self):
        self._process.stdin.close()
        self._process.wait()


def batch_child(corpus_dir: Path, models_dir: Path, out: Path) -> None:
    """This tree's study: synthesis (as ``stimuli.study`` has it) feeding render_clips."""
    from renderer.batch import RenderJob, render_clips
    from stimuli.study import CONDITIONS, RECORDING, choose_phrases, condition_motions
    from synthesis.corpus.store import Corpus
    from synthesis.learning.synthesize import checkpoint_for

    phrases = choose_phrases(Corpus.open(corpus_dir))
    checkpoints = {m: checkpoint_for(m, models_dir)[0] for _, _, m in CONDITIONS if m}

    def jobs():
        for index, utterance in enumerate(phrases):
            truth_path = out / utterance.id / f"{RECORDING}.npz"
            for name, motion in condition_motions(
                utterance, index, checkpoints, truth_path
            ).items():
                yield RenderJob(
                    motion, out / utterance.id, stem=name, audio=utterance.audio_path, poster="rest"
                )

    failed = [r for r in render_clips(jobs()) if not r.ok]
    if failed:
        raise SystemExit(f"{len(failed)} clips failed, the first: {failed[0].error}")


def time_batch(tree: Path, corpus_dir: Path, models_dir: Path, baseline: bool) -> float:
    with tempfile.TemporaryDirectory() as out:
        if baseline:
            command = ["-m", "stimuli", "study", "--corpus", str(corpus_dir)]
            command += ["--models", str(models_dir), "--out", out]
        else:
            command = ["-m", "bench.bench_render", "--batch-child", out]
            command += ["--corpus", str(corpus_dir), "--models", str(models_dir)]
        start = time.perf_counter()
        subprocess.run(
            [sys.executable, *command],
            cwd=tree,
            env=tree_env(tree),
            check=True,
            capture_output=True,
        )
        seconds = time.perf_counter() - start
        n_clips = len(list(Path(out).glob("*/*.mp4")))
        if n_clips != 36:
            raise RuntimeError(f"{tree}: {n_clips} MP4 clips made, expected 36")
        return seconds


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3, help="runs per measurement (median)")
    parser.add_argument("--naive-frames", type=int, default=25, help="frames for the naive path")
    parser.add_argument("--batch-repeats", type=int, default=1, help="runs of the 36 stimuli")
    parser.add_argument("--no-batch", action="store_true", help="skip the 36 stimuli")
    parser.add_argument("--baseline", default=BASELINE_COMMIT, help="commit of the baseline")
    parser.add_argument("--corpus", type=Path, help="corpus folder (default HEADMOTION_CORPUS)")
    parser.add_argument("--models", type=Path, default=ROOT / "models", help="checkpoints")
    parser.add_argument("--batch-child", type=Path, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.repeats < 1 or args.naive_frames < 1 or args.batch_repeats < 1:
        parser.error("--repeats, --naive-frames and --batch-repeats must be at least 1")
    corpus = args.corpus or os.environ.get("HEADMOTION_CORPUS")
    # Absolute: the baseline's study runs in its own worktree, where a relative path is wrong.
    corpus = str(Path(corpus).resolve()) if corpus else None
    if args.batch_child:
        batch_child(Path(corpus), args.models, args.batch_child)
        return
    if not args.no_batch and not corpus:
        print("no corpus (--corpus or HEADMOTION_CORPUS): the 36 stimuli are skipped")
        args.no_batch = True

    from renderer.render import RenderSettings
    from renderer.video import encode_video

    settings = RenderSettings()
    n_frames = FPS * SECONDS
    rows = {}  # name -> (ours_s, baseline_s or None, frames)
    cpu = {}  # name -> (ours CPU s, baseline CPU s), for the single clips
    with tempfile.TemporaryDirectory() as tmp, BaselineTree(args.baseline) as base:
        motion_path = Path(tmp) / "motion.npy"
        np.save(motion_path, test_motion(n_frames).data)
        ours, theirs = ClipTimer(ROOT, motion_path), ClipTimer(base.path, motion_path)
        times = {mode: ([], []) for mode in MODES}
        for _ in range(args.repeats):
            for mode in MODES:
                times[mode][1].append(theirs.time(mode))
                times[mode][0].append(ours.time(mode))
        ours.close()
        theirs.close()
        for mode, (new, old) in times.items():
            rows[mode] = (
                statistics.median(t[0] for t in new),
                statistics.median(t[0] for t in old),
                n_frames,
            )
            cpu[mode] = (statistics.median(t[1] for t in new), statistics.median(t[1] for t in old))
        short = test_motion(args.naive_frames)
        naive_s = timed(
            lambda: encode_video(
                naive_frames(short, settings),
                {"mp4": Path(tmp) / "naive.mp4"},
                n_frames=args.naive_frames,
                fps=FPS,
            ),
            args.repeats,
        )
        rows[f"naive + mp4 ({args.naive_frames} frames)"] = (naive_s, None, args.naive_frames)
        if not args.no_batch:
            new, old = [], []
            for _ in range(args.batch_repeats):
                old.append(time_batch(base.path, Path(corpus), args.models, baseline=True))
                new.append(time_batch(ROOT, Path(corpus), args.models, baseline=False))
            rows["36 stimuli (synthesis included)"] = (
                statistics.median(new),
                statistics.median(old),
                None,
            )

    print(
        f"{SECONDS}-s clip, {n_frames} frames at {FPS} fps, {settings.size_px} px, "
        f"{os.cpu_count()} CPUs, median of {args.repeats} (36 stimuli: of {args.batch_repeats}); "
        f"baseline: commit {args.baseline}"
    )
    print(f"  {'wall time':34s} {'this tree':>10s} {'baseline':>10s} {'speed-up':>9s}")
    for name, (new, old, frames) in rows.items():
        line = f"  {name:34s} {new:8.2f} s"
        line += f" {old:8.2f} s {old / new:8.2f}x" if old is not None else " " * 21
        if frames:
            line += f"  {frames / new:6.1f} fps"
        print(line)
    print(
        f"  {'CPU time (process + ffmpeg)':34s} {'this tree':>10s} {'baseline':>10s} {'ratio':>9s}"
    )
    for name, (new, old) in cpu.items():
        print(f"  {name:34s} {new:8.2f} s {old:8.2f} s {old / new:8.2f}x")
    naive_name = f"naive + mp4 ({args.naive_frames} frames)"
    per_frame = rows["render + mp4"][0] / n_frames
    print(
        f"  speed-up over naive (mp4, per frame): {rows[naive_name][0] / args.naive_frames / per_frame:.1f}x"
    )
    for key, goal in GOALS_S.items():
        name = next((n for n in rows if n.startswith(key)), None)
        if name is not None:
            new = rows[name][0]
            print(
                f"  goal {key} < {goal:g} s: {new:.2f} s ({'met' if new < goal else 'NOT met'} here)"
            )


if __name__ == "__main__":
    main()
