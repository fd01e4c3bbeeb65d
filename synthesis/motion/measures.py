"""How much a head moves: its spread and its speed, the same way for any corpus.

Both are taken on the head's rotation (the motion's Euler angles, already relative to the upper
body; the BVH reader composes a neck chain into it) as rotations, not angle by angle, so that
they do not depend on the Euler convention:

- **spread**: in each 4-s window (:data:`WINDOW_S`; the whole utterance when it is shorter) the
  RMS of each frame's geodesic angle from the window's mean rotation (SciPy's
  ``Rotation.mean``, the chordal L2 mean); the windows' values averaged;
- **speed**: the mean geodesic angle between frames 0.2 s apart (:data:`LAG_S`), per second.

Issue 24 measured two public speakers this way at 7.9 and 12.5 degrees of spread and 21.5 and
29.0 degrees per second; the procedural corpus measured 3.8 degrees and 15.1 degrees per second
with its first rules and 9.0 and 25.6 once calibrated (``procedural/2``; PROCEDURAL DATA).
``python -m synthesis corpus info`` prints both figures for any corpus.
"""

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from synthesis.motion.maths import Motion

WINDOW_S = 4.0
LAG_S = 0.2


@dataclass(frozen=True)
class MotionMeasures:
    spread_deg: float  # mean over windows of the RMS angle from the window's mean rotation
    speed_deg_per_s: float  # mean angle between frames LAG_S apart, divided by LAG_S
    windows: int  # windows the spread averages
    pairs: int  # frame pairs the speed averages

    def to_dict(self) -> dict:
        return {
            "spread_deg": self.spread_deg,
            "speed_deg_per_s": self.speed_deg_per_s,
            "windows": self.windows,
            "frame_pairs": self.pairs,
        }


def _rotations(motion: Motion):
    from scipy.spatial.transform import Rotation

    # [rx, rz, ry], intrinsic x then z then y (synthesis.motion.maths.euler_to_matrix)
    return Rotation.from_euler("XZY", motion.rotations_deg.astype(np.float64), degrees=True)


def window_spreads(motion: Motion, window_s: float = WINDOW_S) -> list[float]:
    """The spread of each window of ``motion`` (see the module docstring), in degrees. The
    windows are consecutive; the last takes the frames left over (so it is 4 to 8 s long), and
    an utterance shorter than a window is one window."""
    rotations = _rotations(motion)
    size = max(1, round(window_s * motion.fps))
    n_windows = max(1, len(rotations) // size)
    spreads = []
    for i in range(n_windows):
        end = (i + 1) * size if i < n_windows - 1 else len(rotations)
        window = rotations[i * size : end]
        angles = (window * window.mean().inv()).magnitude()
        spreads.append(float(np.degrees(np.sqrt(np.mean(angles**2)))))
    return spreads


def lag_angles(motion: Motion, lag_s: float = LAG_S) -> np.ndarray:
    """The geodesic angles (degrees) between frames ``lag_s`` apart."""
    rotations = _rotations(motion)
    lag = max(1, round(lag_s * motion.fps))
    if len(rotations) <= lag:
        return np.zeros(0)
    return np.degrees((rotations[lag:] * rotations[:-lag].inv()).magnitude())


def measure(motions: Iterable[Motion]) -> MotionMeasures:
    """Spread and speed over ``motions`` (a corpus's utterances): every window and every frame
    pair counts once, whichever utterance it is in."""
    spreads, angles = [], []
    for motion in motions:
        spreads += window_spreads(motion)
        angles.append(lag_angles(motion))
    joined = np.concatenate(angles) if angles else np.zeros(0)
    return MotionMeasures(
        spread_deg=float(np.mean(spreads)) if spreads else float("nan"),
        speed_deg_per_s=float(joined.mean() / LAG_S) if len(joined) else float("nan"),
        windows=len(spreads),
        pairs=len(joined),
    )
