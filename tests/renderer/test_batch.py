"""Batches of clips across worker processes: every job rendered, a failing job reported."""

import time

import numpy as np
import pytest

from renderer.batch import RenderJob, render_clips
from renderer.render import RenderSettings
from renderer.video import probe_video
from synthesis.motion.files import save_motion
from synthesis.motion.maths import Motion

SMALL = RenderSettings(size_px=64)


def yaw(n_frames: int, degrees: float) -> Motion:
    data = np.zeros((n_frames, 6), dtype=np.float32)
    data[:, 2] = np.linspace(0, degrees, n_frames)
    return Motion(data, 25)


@pytest.mark.slow
def test_every_job_is_rendered_and_a_failing_job_is_reported_without_losing_the_others(tmp_path):
    not_audio = tmp_path / "noise.wav"
    not_audio.write_text("this is not a wav file")
    motion_file = tmp_path / "from_file.npz"
    save_motion(motion_file, yaw(12, -20))
    jobs = [
        RenderJob(yaw(10, 20), tmp_path / "a", stem="left", settings=SMALL),
        RenderJob(yaw(20, 10), tmp_path / "a", stem="bad", audio=not_audio, settings=SMALL),
        RenderJob(motion_file, tmp_path / "b", stem="from_file", settings=SMALL, poster="rest"),
        RenderJob(yaw(30, 5), tmp_path / "b", stem="long", formats=("mp4",), settings=SMALL),
    ]
    seen = []
    results = render_clips(jobs, workers=2, progress=lambda d, t, r: seen.append((d, t)))

    assert [r.job for r in results] == jobs  # in the caller's order, longest started first
    assert [r.ok for r in results] == [True, False, True, True]
    assert "ffmpeg failed" in results[1].error and "noise.wav" in results[1].error
    assert sorted(p.name for p in (tmp_path / "a").iterdir()) == [
        "left.mp4",
        "left.png",
        "left.webm",
    ]
    for result, n_frames in ((results[0], 10), (results[2], 12), (results[3], 30)):
        assert result.clip.n_frames == n_frames
        for path in (result.clip.mp4, result.clip.webm):
            if path is not None:
                assert probe_video(path).n_frames == n_frames
    assert results[3].clip.webm is None
    assert seen == [(1, 4), (2, 4), (3, 4), (4, 4)]


@pytest.mark.slow
def test_jobs_from_a_generator_start_as_they_come(tmp_path):
    def jobs():
        for i in range(3):
            yield RenderJob(
                yaw(5 + i, 10), tmp_path, stem=f"c{i}", formats=("mp4",), settings=SMALL
            )

    results = render_clips(jobs(), workers=2, llvmpipe_threads=1)
    assert [r.clip.n_frames for r in results] == [5, 6, 7]


def test_render_clips_rejects_no_workers(tmp_path):
    with pytest.raises(ValueError, match="workers"):
        render_clips([], workers=0)


class _KillsItsWorker:
    """Unpickled in the worker, it ends that process at once, as a crash in OpenGL would."""

    def __reduce__(self):
        import os

        return (os._exit, (3,))


class _KillsItsWorkerFirst(_KillsItsWorker):
    n_frames = 1000  # the longest job of a list, so it starts first and the others wait behind it


def test_a_job_whose_worker_dies_is_reported_as_failed_with_its_exit_status(tmp_path):
    results = render_clips([RenderJob(_KillsItsWorker(), tmp_path, settings=SMALL)], workers=1)
    assert not results[0].ok
    assert results[0].error == "WorkerDied: its worker process died (exit code 3)"


@pytest.mark.slow
def test_a_dying_worker_takes_no_other_clip_with_it(tmp_path, caplog):
    # The killer and the clips pending behind it share a pool, which breaks when it dies: they
    # run again each in a worker of its own, and only the killer fails.
    jobs = [RenderJob(yaw(n, 10), tmp_path, stem=f"c{n}", settings=SMALL) for n in (4, 5, 6)]
    jobs.insert(1, RenderJob(_KillsItsWorkerFirst(), tmp_path, stem="killer", settings=SMALL))
    seen = []
    results = render_clips(jobs, workers=1, progress=lambda d, t, r: seen.append((d, t)))
    assert [r.ok for r in results] == [True, False, True, True]
    assert [r.clip.n_frames for r in results if r.ok] == [4, 5, 6]
    assert results[1].error.endswith("(exit code 3)")
    assert seen == [(1, 4), (2, 4), (3, 4), (4, 4)]
    assert "a render worker died" in caplog.text


@pytest.mark.slow
def test_a_job_from_a_generator_after_its_pool_broke_still_renders(tmp_path):
    def jobs():
        yield RenderJob(_KillsItsWorker(), tmp_path, stem="killer", settings=SMALL)
        time.sleep(3)  # long enough for the pool to see its worker die
        yield RenderJob(yaw(5, 10), tmp_path, stem="after", settings=SMALL)

    results = render_clips(jobs(), workers=1)
    assert [r.ok for r in results] == [False, True]
