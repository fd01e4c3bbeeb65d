"""synthesis.motion.measures: how much a head moves, checked on motions whose figures are known."""

import math

import numpy as np
import pytest

from synthesis.motion.maths import Motion
from synthesis.motion.measures import lag_angles, measure, window_spreads


def turning(degrees_per_s: float, seconds: float, fps: float = 100.0, axis: int = 2) -> Motion:
    """A head turning at a constant rate about one axis (column 0 rx, 1 rz, 2 ry)."""
    n = round(seconds * fps)
    data = np.zeros((n, 6), np.float32)
    data[:, axis] = degrees_per_s * np.arange(n) / fps - degrees_per_s * (n - 1) / fps / 2
    return Motion(data, fps)


def test_a_still_head_has_no_spread_and_no_speed():
    figures = measure([Motion(np.zeros((250, 6), np.float32), 25)])
    assert figures.spread_deg == pytest.approx(0, abs=1e-6)
    assert figures.speed_deg_per_s == pytest.approx(0, abs=1e-6)


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_a_steady_turn_has_its_rate_as_speed_and_a_uniform_spread(axis):
    rate, fps = 10.0, 100.0
    motion = turning(rate, 4.0, fps, axis)  # one window of 400 frames
    (spread,) = window_spreads(motion)
    # the frames' angles from the middle one are uniform: RMS = step * sqrt((n^2 - 1) / 12)
    n, step = 400, rate / fps
    assert spread == pytest.approx(step * math.sqrt((n * n - 1) / 12), rel=1e-4)
    assert np.allclose(lag_angles(motion), rate * 0.2, atol=1e-3)
    assert measure([motion]).speed_deg_per_s == pytest.approx(rate, rel=1e-4)


def test_windows_are_four_seconds_the_last_takes_the_rest_and_short_ones_are_whole():
    assert len(window_spreads(turning(5, 9.9))) == 2  # 4 s, then 5.9 s
    assert len(window_spreads(turning(5, 12.0))) == 3
    assert len(window_spreads(turning(5, 2.5))) == 1
    figures = measure([turning(5, 9.9), turning(5, 2.5)])
    assert figures.windows == 3 and figures.pairs == (990 - 20) + (250 - 20)


def test_an_utterance_shorter_than_the_lag_adds_no_pair():
    assert len(lag_angles(turning(5, 0.1))) == 0
    assert math.isnan(measure([]).speed_deg_per_s) and math.isnan(measure([]).spread_deg)
