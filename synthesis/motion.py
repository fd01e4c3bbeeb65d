"""Head motion: the (T, 6) array contract and the maths on it.

A motion is a ``float32`` array of shape ``(T, 6)``: columns ``rx, rz, ry`` are intrinsic Euler
angles in degrees applied in the order x, then z, then y (``R = Rx @ Rz @ Ry``), absolute from one
rest orientation; columns ``tx, ty, tz`` are translations in millimetres. The frame rate travels
with the array in :class:`Motion`; nothing here assumes one silently.
"""

from dataclasses import dataclass

import numpy as np

COLUMNS = ("rx", "rz", "ry", "tx", "ty", "tz")
UNITS = ("deg", "deg", "deg", "mm", "mm", "mm")


@dataclass(frozen=True)
class Motion:
    """A head-motion clip: ``data`` of shape (T, 6) float32 and its frame rate ``fps``."""

    data: np.ndarray
    fps: float

    def __post_init__(self):
        data = np.asarray(self.data, dtype=np.float32)
        if data.ndim != 2 or data.shape[1] != 6:
            raise ValueError(f"motion must have shape (T, 6), got {data.shape}")
        if not np.all(np.isfinite(data)):
            raise ValueError("motion contains NaN or infinite values")
        if not (self.fps > 0):
            raise ValueError(f"fps must be positive, got {self.fps}")
        object.__setattr__(self, "data", data)
        object.__setattr__(self, "fps", float(self.fps))

    @property
    def n_frames(self) -> int:
        return self.data.shape[0]

    @property
    def duration_s(self) -> float:
        return self.n_frames / self.fps

    @property
    def rotations_deg(self) -> np.ndarray:
        """(T, 3) Euler angles rx, rz, ry in degrees."""
        return self.data[:, :3]

    @property
    def translations_mm(self) -> np.ndarray:
        """(T, 3) translations tx, ty, tz in millimetres."""
        return self.data[:, 3:]
