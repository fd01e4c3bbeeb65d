"""The head's rotation from SMPL-X pose parameters (BEAT2's ``.npz`` files).

A SMPL-X motion file holds ``poses`` (T, 165): the local axis-angle rotation (radians) of each of
the 55 joints of :data:`JOINT_NAMES`, three numbers a joint, each relative to its parent in
:data:`PARENTS`; ``trans`` (T, 3), the pelvis's translation in metres; ``betas``, the body's shape;
and ``mocap_frame_rate``. The head's rotation relative to the upper spine (``spine3``) is the
product of the local rotations of ``neck`` and ``head``, top first, exactly as the BVH reader
composes a neck chain (:mod:`synthesis.motion.skeleton` finds the chain and its reference), then
converted to the motion contract's ``rx, rz, ry``.

SMPL-X's axes are the contract's: y up, z out of the face, x to the body's left, so a positive x
rotation pitches the chin down, a positive y turns the head to its own left and a positive z
tilts it to its right shoulder; nothing is remapped. The rest pose (every rotation zero) is the
upright head the contract measures from.

The head's translation needs the joints' positions, which only the SMPL-X body model (its joint
regressor and the ``betas``) gives; it is not shipped here, so ``tx, ty, tz`` are zero and the
reader says so in its warnings.
"""

import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from synthesis.motion import skeleton
from synthesis.motion.maths import Motion, matrix_to_euler
from synthesis.motion.skeleton import BvhJoint

_FINGERS = ("index", "middle", "pinky", "ring", "thumb")
JOINT_NAMES = (
    "pelvis left_hip right_hip spine1 left_knee right_knee spine2 left_ankle right_ankle spine3 "
    "left_foot right_foot neck left_collar right_collar head left_shoulder right_shoulder "
    "left_elbow right_elbow left_wrist right_wrist jaw left_eye_smplhf right_eye_smplhf"
).split() + [
    f"{side}_{finger}{k}" for side in ("left", "right") for finger in _FINGERS for k in (1, 2, 3)
]
"""The 55 joints of SMPL-X, in the order of ``poses`` (the ``smplx`` package's joint_names)."""

_BODY_PARENTS = (None, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 9, 9, 12, 13, 14, 16, 17, 18, 19)
PARENTS = (
    *_BODY_PARENTS,
    15,  # jaw
    15,  # left eye
    15,  # right eye
    *(
        wrist if k == 1 else 25 + 15 * side + 3 * finger + k - 2
        for side, wrist in enumerate((20, 21))
        for finger in range(len(_FINGERS))
        for k in (1, 2, 3)
    ),
)
"""Each joint's parent (an index into :data:`JOINT_NAMES`), None for the pelvis."""

HEAD = JOINT_NAMES.index("head")
REFERENCE = JOINT_NAMES.index("spine3")

NO_TRANSLATIONS = (
    "no translations: the head's position needs the SMPL-X body model (its joint regressor and "
    "the betas), which is not read, so tx, ty, tz are 0 in every frame"
)


@dataclass(frozen=True)
class SmplxHead:
    """The head's motion read from a SMPL-X file, the joints composed, and what was decided."""

    motion: Motion
    chain: tuple[str, ...]  # the joints composed, top first
    reference: str  # the joint the rotation is relative to
    warnings: tuple[str, ...]

    def describe(self) -> str:
        return f"{' > '.join(self.chain)} relative to {self.reference} (SMPL-X)"


def _skeleton() -> list[BvhJoint]:
    """The SMPL-X tree as the joints :mod:`synthesis.motion.skeleton` walks (names and parents)."""
    return [
        BvhJoint(name, (0.0, 0.0, 0.0), parent=p)
        for name, p in zip(JOINT_NAMES, PARENTS, strict=True)
    ]


def is_smplx(path: str | Path) -> bool:
    """Whether ``path`` is an ``.npz`` with a ``poses`` array (and no ``motion`` array of ours)."""
    try:
        with np.load(path, allow_pickle=False) as archive:
            return "poses" in archive.files and "motion" not in archive.files
    except (OSError, ValueError, zipfile.BadZipFile, EOFError, AttributeError):
        return False


def head_rotation(poses: np.ndarray) -> tuple[np.ndarray, tuple[str, ...]]:
    """(T, 3) contract angles ``rx, rz, ry`` (degrees, unwrapped over time) of the head relative
    to ``spine3``, from ``poses`` (T, 165) radians, and the joints composed (top first)."""
    from scipy.spatial.transform import Rotation

    joints = _skeleton()
    reference = skeleton.neck_reference(joints, HEAD)  # spine3: the nearest joint not a neck's
    joint_chain = skeleton.chain(joints, HEAD, reference)
    rotation = Rotation.identity(len(poses))
    for index in joint_chain:
        rotation = rotation * Rotation.from_rotvec(poses[:, 3 * index : 3 * index + 3])
    angles = matrix_to_euler(rotation.as_matrix()).reshape(-1, 3)
    if len(angles):
        angles = np.unwrap(angles, period=360.0, axis=0)
    return angles, tuple(JOINT_NAMES[i] for i in joint_chain)


def read_smplx(path: str | Path) -> SmplxHead:
    """The head's motion in a SMPL-X ``.npz`` (see the module docstring).

    The frame rate is ``mocap_frame_rate`` (also ``mocap_framerate``, AMASS's spelling). Raises
    ValueError naming the file for a missing ``poses`` array or frame rate, or ``poses`` not of
    shape (T, 165) (or any (T, 3 * J) with the head inside it).
    """
    path = Path(path)
    try:
        archive = np.load(path, allow_pickle=False)
    except (OSError, ValueError, zipfile.BadZipFile, EOFError) as error:
        raise ValueError(f"{path}: not a readable .npz ({error})") from None
    with archive:
        if "poses" not in archive.files:
            raise ValueError(f"{path}: no array 'poses'; the archive has {archive.files}")
        poses = np.asarray(archive["poses"], dtype=np.float64)
        rate_key = next((k for k in ("mocap_frame_rate", "mocap_framerate") if k in archive), None)
        if rate_key is None:
            raise ValueError(
                f"{path}: no frame rate (mocap_frame_rate); the archive has {archive.files}"
            )
        fps = float(np.asarray(archive[rate_key]).reshape(()))
    if poses.ndim != 2 or poses.shape[1] % 3 or poses.shape[1] < 3 * (HEAD + 1):
        raise ValueError(
            f"{path}: 'poses' must be (T, 165) axis-angle over the 55 SMPL-X joints, "
            f"got shape {poses.shape}"
        )
    if not np.all(np.isfinite(poses)):
        raise ValueError(f"{path}: 'poses' holds NaN or infinite values")
    angles, chain = head_rotation(poses)
    data = np.concatenate([angles, np.zeros_like(angles)], axis=1)
    try:
        motion = Motion(data, fps)
    except ValueError as error:
        raise ValueError(f"{path}: {error}") from None
    return SmplxHead(motion, chain, JOINT_NAMES[REFERENCE], (NO_TRANSLATIONS,))
