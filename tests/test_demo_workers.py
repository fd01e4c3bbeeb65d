"""scripts/demo.py's worker processes: one llvmpipe rasteriser thread each unless the user says."""

import pytest

from scripts import demo


@pytest.mark.parametrize(("value", "given"), [(None, "1"), ("4", "4"), ("0", "0")])
def test_each_worker_gets_one_llvmpipe_thread_unless_set(monkeypatch, value, given):
    if value is None:
        monkeypatch.delenv("LP_NUM_THREADS", raising=False)
    else:
        monkeypatch.setenv("LP_NUM_THREADS", value)
    monkeypatch.setenv("HEADMOTION_SOMETHING", "kept")
    env = demo.worker_env()
    assert env["LP_NUM_THREADS"] == given
    assert env["HEADMOTION_SOMETHING"] == "kept"


def test_a_worker_that_died_is_restarted_and_the_demo_says_so(monkeypatch, capsys):
    import subprocess
    import sys

    def sleeper(*extra):
        return subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])

    monkeypatch.setattr(demo, "start_worker", sleeper)
    workers = [sleeper(), sleeper()]
    try:
        assert demo.restart_dead_workers(workers) == 0
        dead = workers[1]
        dead.kill()
        dead.wait()
        assert demo.restart_dead_workers(workers) == 1
        assert workers[1] is not dead and workers[1].poll() is None and workers[0].poll() is None
        assert (
            "a task worker stopped (killed by signal 9); starting another"
            in capsys.readouterr().out
        )
    finally:
        for process in workers:
            process.kill()
            process.wait()
