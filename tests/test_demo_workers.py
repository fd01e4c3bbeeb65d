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
