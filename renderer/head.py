"""A procedural human head built from trimesh primitives, in metres, pivoting at the neck.

Coordinates: y up, +z the direction the face looks (towards the camera), x to the viewer's right
(so the head's own left ear is at +x). The origin is the pivot the head rotates about: the top of
the neck, roughly at the skull's joint with the spine, below and a little behind the ear canal.

Parts are smooth ellipsoids that overlap (no boolean operations): cranium, face and jaw, chin,
cheekbones, brow ridge, nose (bridge, tip, nostril wings), ears, fixed eyes (white, iris), brows,
short hair, and a neck stump. The face has no lips and the eyes do not move, as in the study
(section 5.1), so raters judge the motion of the head alone. Every part has its own flat colour;
the nose is a touch ruddier than the rest of the skin so that tests can find it by colour.
"""

from dataclasses import dataclass

import numpy as np
import trimesh
from scipy.spatial.transform import Rotation

SKIN_RGB = (0.84, 0.71, 0.62)
NOSE_RGB = (0.84, 0.66, 0.58)
EYE_WHITE_RGB = (0.93, 0.92, 0.89)
IRIS_RGB = (0.22, 0.16, 0.12)
BROW_RGB = (0.33, 0.25, 0.20)
HAIR_RGB = (0.30, 0.23, 0.18)


@dataclass(frozen=True)
class HeadPart:
    """One coloured piece of the head: a mesh in metres, an sRGB colour in [0, 1]."""

    name: str
    mesh: trimesh.Trimesh
    rgb: tuple[float, float, float]


@dataclass(frozen=True)
class HeadModel:
    """The parts that rotate with the head, and the neck that stays put.

    ``head_parts`` move with the motion's rotations (about the origin, the pivot) and
    translations; ``neck`` only translates.
    """

    head_parts: tuple[HeadPart, ...]
    neck: HeadPart

    def part(self, name: str) -> HeadPart:
        """The part called ``name``; raises KeyError listing the names if there is none."""
        for part in (*self.head_parts, self.neck):
            if part.name == name:
                return part
        names = ", ".join(p.name for p in (*self.head_parts, self.neck))
        raise KeyError(f"no head part {name!r}; parts are: {names}")

    @property
    def n_faces(self) -> int:
        return sum(len(p.mesh.faces) for p in (*self.head_parts, self.neck))


def _ellipsoid(
    center_m, radii_m, *, subdivisions: int, tilt_deg=(0.0, 0.0, 0.0)
) -> trimesh.Trimesh:
    """An ellipsoid: a unit icosphere scaled by ``radii_m``, tilted (XZY Euler, degrees), moved."""
    mesh = trimesh.creation.icosphere(subdivisions=subdivisions, radius=1.0)
    vertices = mesh.vertices * np.asarray(radii_m, dtype=float)
    rotation = Rotation.from_euler("XZY", tilt_deg, degrees=True)
    vertices = rotation.apply(vertices) + np.asarray(center_m, dtype=float)
    return trimesh.Trimesh(vertices=vertices, faces=mesh.faces, process=False)


def _mirrored(mesh: trimesh.Trimesh) -> trimesh.Trimesh:
    """``mesh`` reflected through the x = 0 plane, faces re-wound so normals still face out."""
    vertices = mesh.vertices * np.array([-1.0, 1.0, 1.0])
    return trimesh.Trimesh(vertices=vertices, faces=mesh.faces[:, ::-1], process=False)


def _pair(mesh: trimesh.Trimesh) -> trimesh.Trimesh:
    """``mesh`` (built on the +x side) together with its mirror image on the -x side."""
    return trimesh.util.concatenate([mesh, _mirrored(mesh)])


def _hair_cap(subdivisions: int) -> trimesh.Trimesh:
    """A close-cropped hair cap: a shell just outside the cranium above a hairline that runs
    high over the forehead and low at the nape. Below the hairline the shell shrinks inside the
    skull, so the visible hairline is where the two surfaces cross: smooth, with no cutting."""
    center_m = np.array([0.0, 0.083, -0.006])
    shell = _ellipsoid(center_m, (0.079, 0.093, 0.100), subdivisions=subdivisions)
    # Signed height above a plane through the temples that leans back (normal up and to the back).
    normal = np.array([0.0, 1.0, -0.6]) / np.linalg.norm([0.0, 1.0, -0.6])
    height_m = (shell.vertices - (0.0, 0.098, 0.02)) @ normal
    inside = np.clip(0.5 - height_m / 0.012, 0.0, 1.0)  # 0 above the hairline, 1 well below
    scale = 1.0 - 0.12 * inside[:, None]
    vertices = center_m + (shell.vertices - center_m) * scale
    return trimesh.Trimesh(vertices=vertices, faces=shell.faces, process=False)


def _tapered_face(subdivisions: int) -> trimesh.Trimesh:
    """Forehead, cheeks and jaw: an ellipsoid whose lower half narrows towards the chin and
    whose bottom slopes back, giving a jawline without a seam."""
    mesh = _ellipsoid((0.0, 0.030, 0.036), (0.067, 0.090, 0.066), subdivisions=subdivisions)
    vertices = mesh.vertices.copy()
    below_m = np.clip(0.045 - vertices[:, 1], 0.0, None)  # how far below the cheekbones
    vertices[:, 0] *= 1.0 - 0.38 * np.clip(below_m / 0.105, 0.0, 1.0) ** 1.4
    vertices[:, 2] -= 0.12 * below_m * np.clip(-vertices[:, 2] + 0.08, 0.0, None) / 0.08
    return trimesh.Trimesh(vertices=vertices, faces=mesh.faces, process=False)


def _tube(
    *, radius_m: float, bottom_y_m: float, top_y_m: float, center_z_m: float, sections: int
) -> trimesh.Trimesh:
    """An open vertical tube (no caps, so smooth normals stay radial up to its rims)."""
    angles = np.linspace(0.0, 2.0 * np.pi, sections, endpoint=False)
    ring = np.stack([radius_m * np.sin(angles), np.zeros(sections), radius_m * np.cos(angles)], 1)
    ring[:, 2] += center_z_m
    bottom = ring + (0.0, bottom_y_m, 0.0)
    top = ring + (0.0, top_y_m, 0.0)
    i = np.arange(sections)
    j = (i + 1) % sections
    # Counter-clockwise seen from outside: bottom i, bottom j, top j; bottom i, top j, top i.
    faces = np.concatenate(
        [np.stack([i, j, j + sections], 1), np.stack([i, j + sections, i + sections], 1)]
    )
    return trimesh.Trimesh(vertices=np.concatenate([bottom, top]), faces=faces, process=False)


def build_head(detail: int = 3) -> HeadModel:
    """Build the head. ``detail`` is the icosphere subdivision level of the large parts (2 to 4);
    3 gives about 13 000 faces, enough for smooth silhouettes at 480 px.

    Raises ValueError for a ``detail`` outside 2..4.
    """
    if detail not in (2, 3, 4):
        raise ValueError(f"detail must be 2, 3 or 4, got {detail!r}")
    big, small = detail, max(detail - 1, 1)

    cranium = _ellipsoid((0.0, 0.080, -0.005), (0.075, 0.090, 0.097), subdivisions=big)
    face = trimesh.util.concatenate(
        [
            # Forehead to chin in one tapered ellipsoid, so the jaw has no seam.
            _tapered_face(big),
            # Chin.
            _ellipsoid((0.0, -0.036, 0.066), (0.026, 0.019, 0.020), subdivisions=small),
            # Cheekbones, nearly flush with the face.
            _pair(_ellipsoid((0.038, 0.042, 0.061), (0.026, 0.019, 0.022), subdivisions=small)),
            # Brow ridge over the eyes; the sockets are the hollow between it and the cheeks.
            _ellipsoid((0.0, 0.083, 0.082), (0.046, 0.013, 0.016), subdivisions=small),
        ]
    )
    nose = trimesh.util.concatenate(
        [
            # Bridge, leaning out towards the tip.
            _ellipsoid(
                (0.0, 0.052, 0.099),
                (0.0085, 0.026, 0.012),
                subdivisions=small,
                tilt_deg=(-20, 0, 0),
            ),
            _ellipsoid((0.0, 0.031, 0.114), (0.0105, 0.0095, 0.0095), subdivisions=small),
            # Nostril wings.
            _pair(_ellipsoid((0.0095, 0.029, 0.104), (0.008, 0.007, 0.009), subdivisions=small)),
        ]
    )
    ears = _pair(
        trimesh.util.concatenate(
            [
                _ellipsoid(
                    (0.074, 0.055, -0.005),
                    (0.010, 0.031, 0.018),
                    subdivisions=small,
                    tilt_deg=(12, 0, -20),
                ),
                # Lobe.
                _ellipsoid((0.076, 0.028, 0.000), (0.007, 0.010, 0.009), subdivisions=small),
            ]
        )
    )
    eye_center_m = np.array([0.031, 0.064, 0.082])
    eye_radius_m = 0.0125
    eye_whites = _pair(_ellipsoid(eye_center_m, (eye_radius_m,) * 3, subdivisions=small))
    # The iris: a flattened disc on the front of the eyeball, looking straight ahead.
    irises = _pair(
        _ellipsoid(
            eye_center_m + (0.0, 0.0, eye_radius_m * 0.93),
            (0.0058, 0.0058, 0.0016),
            subdivisions=small,
        )
    )
    brows = _pair(
        _ellipsoid(
            (0.032, 0.086, 0.091),
            (0.020, 0.0042, 0.0065),
            subdivisions=small,
            tilt_deg=(0, -8, 12),
        )
    )
    neck = _tube(radius_m=0.055, bottom_y_m=-0.40, top_y_m=0.02, center_z_m=-0.012, sections=40)

    parts = (
        HeadPart("cranium", cranium, SKIN_RGB),
        HeadPart("face", face, SKIN_RGB),
        HeadPart("nose", nose, NOSE_RGB),
        HeadPart("ears", ears, SKIN_RGB),
        HeadPart("eye_whites", eye_whites, EYE_WHITE_RGB),
        HeadPart("irises", irises, IRIS_RGB),
        HeadPart("brows", brows, BROW_RGB),
        HeadPart("hair", _hair_cap(big), HAIR_RGB),
    )
    return HeadModel(head_parts=parts, neck=HeadPart("neck", neck, SKIN_RGB))
