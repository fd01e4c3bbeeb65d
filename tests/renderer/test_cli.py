"""The command line: rendering a motion file, and clear errors for bad files."""

import numpy as np
import pytest

from renderer.cli import cli, load_motion_file
from renderer.video import probe_video


def test_a_malformed_motion_file_gives_an_error_naming_it(tmp_path):
    broken = tmp_path / "broken.npz"
    broken.write_bytes(b"not a zip archive")
    with pytest.raises(ValueError, match="broken.npz"):
        load_motion_file(broken)


def test_a_motion_of_the_wrong_shape_gives_an_error_naming_it(tmp_path):
    path = tmp_path / "narrow.npz"
    np.savez(path, motion=np.zeros((10, 4), np.float32), fps=np.array(25.0))
    with pytest.raises(ValueError, match="narrow.npz"):
        load_motion_file(path)


def test_a_missing_motion_file_is_named(tmp_path):
    with pytest.raises(FileNotFoundError, match="nowhere.npz"):
        load_motion_file(tmp_path / "nowhere.npz")


def test_the_cli_exits_with_an_error_for_a_bad_file(tmp_path, capsys):
    broken = tmp_path / "broken.npz"
    broken.write_bytes(b"garbage")
    with pytest.raises(SystemExit) as exit_info:
        cli(["render", str(broken), "--out", str(tmp_path / "clip.mp4")])
    assert exit_info.value.code == 2
    assert "broken.npz" in capsys.readouterr().err


@pytest.mark.parametrize("argv", [["--out", "clip.avi"], ["--out", "clip.mp4", "--size", "101"]])
def test_the_cli_rejects_bad_flags(tmp_path, argv):
    motion = tmp_path / "m.npz"
    np.savez(motion, motion=np.zeros((5, 6), np.float32), fps=np.array(25.0))
    with pytest.raises(SystemExit) as exit_info:
        cli(["render", str(motion), *argv])
    assert exit_info.value.code == 2


@pytest.mark.slow
def test_the_cli_renders_mp4_and_webm(tmp_path, capsys):
    motion = tmp_path / "m.npz"
    data = np.zeros((20, 6), np.float32)
    data[:, 2] = np.linspace(-20, 20, 20)
    np.savez(motion, motion=data, fps=np.array(10.0))
    with pytest.raises(SystemExit) as exit_info:
        cli(["render", str(motion), "--out", str(tmp_path / "c.mp4"), "--webm", "--size", "64"])
    assert exit_info.value.code == 0
    assert probe_video(tmp_path / "c.mp4").n_frames == 20
    assert probe_video(tmp_path / "c.webm").fps == 10.0
    assert str(tmp_path / "c.png") in capsys.readouterr().out
