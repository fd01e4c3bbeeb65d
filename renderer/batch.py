"""Many clips across the cores: :func:`render_clips` renders a list of :class:`RenderJob` in a
pool of worker processes, each with its own OpenGL context, and reports every job's outcome.

Why processes and how many: one clip keeps about one core and a half busy (the render loop
in Python, llvmpipe's rasteriser threads, and one ffmpeg per format with its own threads), so
two clips at a time fill two cores; more workers than cores only add context switches and
memory. llvmpipe starts one rasteriser thread per core in every process by default, so with
several workers each is told to use fewer (``LP_NUM_THREADS``, set in the worker before OpenGL
loads). ``python -m bench.bench_render --batch-workers`` measured the defaults
(``docs/encoding.md``).

A job that fails (bad audio, an encoder that dies) is reported with its error and leaves no
file behind (see :func:`renderer.clip.render_clip`); the other jobs go on. A worker process that
dies outright (killed, out of memory, a crash in the OpenGL driver) breaks the whole pool, and
every job not yet finished in it with it, so those jobs run once more, each alone in a fresh
worker process: only a job whose own worker dies again is reported failed, with the worker's
exit status (a CI run of 2026-12-23 lost 10 of 12 clips to one such death, not reproduced in
nine runs since).
"""

import logging
import os
import signal
import time
from collections.abc import Callable, Iterable
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from multiprocessing import get_context
from pathlib import Path

from renderer.clip import RenderedClip
from renderer.render import RenderSettings
from renderer.video import FORMATS

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class RenderJob:
    """One clip for :func:`render_clips`: the arguments of :func:`renderer.clip.render_clip`."""

    motion: object  # a synthesis.motion.maths.Motion, or the path of a motion file
    out_dir: Path
    stem: str = "clip"
    audio: Path | None = None
    formats: tuple[str, ...] = FORMATS
    settings: RenderSettings | None = None
    poster: str = "first"  # "first" or "rest", as render_clip takes it


@dataclass(frozen=True)
class ClipResult:
    """What became of one job: the clip, or the error that stopped it."""

    job: RenderJob
    clip: RenderedClip | None  # None when the job failed
    error: str | None  # "ExceptionType: message" when the job failed, else None
    seconds: float  # wall time of the job in its worker (0 when its worker died first)

    @property
    def ok(self) -> bool:
        return self.error is None


def default_workers() -> int:
    """Clips rendered at once unless told: one per core."""
    return max(1, os.cpu_count() or 1)


def _init_worker(llvmpipe_threads: int) -> None:
    # Read by Mesa when the first OpenGL context is made, i.e. after this runs in the worker.
    os.environ["LP_NUM_THREADS"] = str(llvmpipe_threads)


def _run(job: RenderJob) -> tuple[RenderedClip | None, str | None, float]:
    """Render one job in a worker; never raises, so one bad job cannot stop the batch."""
    start = time.perf_counter()
    try:
        from renderer.clip import render_clip
        from synthesis.motion.files import load_motion

        motion = job.motion
        if isinstance(motion, str | Path):
            motion = load_motion(Path(motion))
        clip = render_clip(
            motion,
            Path(job.out_dir),
            audio=job.audio,
            stem=job.stem,
            formats=job.formats,
            settings=job.settings,
            poster=job.poster,
            contexts=1,  # the batch keeps every core busy with a clip of its own
        )
        return clip, None, time.perf_counter() - start
    except Exception as error:  # reported with the job; the batch goes on
        return None, f"{type(error).__name__}: {error}", time.perf_counter() - start


def _run_and_send(job: RenderJob, llvmpipe_threads: int, connection) -> None:
    """The body of a one-job worker process: render, and send the outcome back."""
    _init_worker(llvmpipe_threads)
    connection.send(_run(job))
    connection.close()


def _exit_status(exitcode: int | None) -> str:
    if exitcode is not None and exitcode < 0:
        try:
            return f"killed by {signal.Signals(-exitcode).name}"
        except ValueError:
            return f"killed by signal {-exitcode}"
    return f"exit code {exitcode}"


def _run_alone(
    job: RenderJob, llvmpipe_threads: int
) -> tuple[RenderedClip | None, str | None, float]:
    """Render one job in a worker process of its own, so that its death takes no other job with
    it and its exit status is known (a process pool tells neither)."""
    context = get_context("spawn")
    receive, send = context.Pipe(duplex=False)
    process = context.Process(target=_run_and_send, args=(job, llvmpipe_threads, send))
    process.start()
    send.close()  # only the child holds the sending end: its death ends recv() with EOFError
    try:
        outcome = receive.recv()
    except EOFError:
        outcome = None
    finally:
        receive.close()
        process.join()
    if outcome is None:
        return None, f"WorkerDied: its worker process died ({_exit_status(process.exitcode)})", 0.0
    return outcome


def render_clips(
    jobs: Iterable[RenderJob],
    *,
    workers: int | None = None,
    llvmpipe_threads: int | None = None,
    progress: Callable[[int, int, ClipResult], None] | None = None,
) -> list[ClipResult]:
    """Render every job, ``workers`` at a time (default :func:`default_workers`) in worker
    processes. A list of jobs is started longest motion first, so that the last clips do not
    leave a core idle; any other iterable (a generator that synthesises the motions) is started
    job by job as it yields, so that making the next motions overlaps rendering the last ones.

    ``llvmpipe_threads`` is each worker's rasteriser thread count (default: the cores shared
    among the workers, at least 1). ``progress(done, total, result)`` is called in this process
    as each job ends, once every job has been started. Jobs lost with a worker that died run
    once more, each in a worker process of its own, after the others. Returns one
    :class:`ClipResult` per job, in the order of ``jobs``; it raises only for bad arguments
    (ValueError) or an error raised by the ``jobs`` iterable itself, never for a failing job.
    """
    workers = default_workers() if workers is None else workers
    if workers < 1:
        raise ValueError(f"workers must be at least 1, got {workers}")
    if llvmpipe_threads is None:
        llvmpipe_threads = max(1, (os.cpu_count() or 1) // workers)
    if llvmpipe_threads < 0:
        raise ValueError(f"llvmpipe_threads must be at least 0, got {llvmpipe_threads}")
    if isinstance(jobs, list | tuple):
        by_length = sorted(range(len(jobs)), key=lambda i: -getattr(jobs[i].motion, "n_frames", 0))
        indexed = ((i, jobs[i]) for i in by_length)
    else:
        indexed = enumerate(jobs)
    started: dict[int, RenderJob] = {}
    results: dict[int, ClipResult] = {}
    orphaned: list[int] = []  # jobs lost with a pool that broke: they run again, each alone
    done = 0

    def finish(index: int, clip, error, seconds) -> None:
        nonlocal done
        done += 1
        results[index] = ClipResult(started[index], clip, error, seconds)
        if progress is not None:
            progress(done, len(started), results[index])

    pool = ProcessPoolExecutor(
        workers,
        mp_context=get_context("spawn"),
        initializer=_init_worker,
        initargs=(llvmpipe_threads,),
    )
    with pool:
        futures = {}
        for index, job in indexed:
            started[index] = job
            try:
                futures[pool.submit(_run, job)] = index
            except BrokenProcessPool:  # a worker died while the jobs were still coming
                orphaned.append(index)
        for future in as_completed(futures):
            index = futures[future]
            try:
                finish(index, *future.result())
            except BrokenProcessPool:
                orphaned.append(index)
    if orphaned:
        log.warning(
            "a render worker died and took %d unfinished clips with its pool; each runs again "
            "in a worker of its own",
            len(orphaned),
        )
        with ThreadPoolExecutor(workers) as threads:
            again = {threads.submit(_run_alone, started[i], llvmpipe_threads): i for i in orphaned}
            for future in as_completed(again):
                finish(again[future], *future.result())
    return [results[i] for i in range(len(started))]
