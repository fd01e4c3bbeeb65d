"""A procedural human head built from trimesh primitives, in metres, pivoting at the neck.

Coordinates: y up, +z the direction the face looks (towards the camera), x to the viewer's right
(so the head's own left ear is at +x). The origin is the pivot the head rotates about: the top of
the neck, roughly at the skull's joint with the spine, below and a little behind the ear canal.

Parts are smooth ellipsoids that overlap (no boolean operations): cranium, face and jaw, brow
ridge, nose (bridge, tip, nostril wings), ears, fixed eyes (white, iris), brows and short hair;
below them an oval neck that widens into the start of the shoulders. The face has no lips and the eyes do not move, as in the study
(section 5.1), so raters judge the motion of the head alone. Every part has its own flat colour;
the nose is a touch ruddier than the rest of the skin so that tests can find it by colour.
"""

from dataclasses import dataclass
from functools import cache, cached_property

import numpy as np
import trimesh

from synthesis.motion.maths import euler_to_matrix

SKIN_RGB = (0.84, 0.71, 0.62)
NOSE_RGB = (0.84, 0.66, 0.58)
NECK_RGB = (0.81, 0.68, 0.59)  # a shade darker: the neck sits in the jaw's shadow
EYE_WHITE_RGB = (0.93, 0.92, 0.89)
IRIS_RGB = (0.22, 0.16, 0.12)
BROW_RGB = (0.33, 0.25, 0.20)
HAIR_RGB = (0.30, 0.23, 0.18)


@dataclass(frozen=True)
class HeadPart:
    """One coloured piece of the head: a mesh in metres, an sRGB colour in [0, 1], and optionally
    a (V, 3) sRGB colour per vertex that the renderer uses instead of ``rgb``."""

    name: str
    mesh: trimesh.Trimesh
    rgb: tuple[float, float, float]
    vertex_rgb: np.ndarray | None = None

    @property
    def colors(self) -> np.ndarray:
        """(V, 3) sRGB colours of the vertices."""
        if self.vertex_rgb is not None:
            return self.vertex_rgb
        return np.tile(np.asarray(self.rgb, dtype=float), (len(self.mesh.vertices), 1))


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

    @cached_property
    def enclosed(self) -> list[np.ndarray]:
        """:func:`enclosed_faces` of the head parts, worked out once per model (0.2 s)."""
        return enclosed_faces(self.head_parts)


# How far inside a convex piece (in metres) every corner of a face must lie for the face to count
# as enclosed: thousands of times the depth buffer's resolution at the camera's distance
# (24 bits between 0.05 and 10 m: about 1e-6 m at 1 m), so it never ties with the surface.
ENCLOSED_MARGIN_M = 2e-4


def enclosed_faces(parts) -> list[np.ndarray]:
    """For each of ``parts`` (:class:`HeadPart` that move together), a boolean mask of its faces
    that lie inside another convex piece of the head (of any part, its own included): no camera
    outside the head can see them at any pose.

    The parts overlap (no boolean operations), so about a quarter of the head's faces are buried
    in another part: the back of the face inside the cranium, the hair's lower rim inside the
    skull, the inner halves of eyes, nose and ears. The renderer leaves them out of the draw
    (``docs/encoding.md``: 13 % less CPU a frame).

    Why the pixels stay the same: a piece here is a connected component of a part's mesh; only a
    convex one (an ellipsoid) is used, and it is then exactly the intersection of the half-spaces
    of its faces. A face whose three corners are all more than :data:`ENCLOSED_MARGIN_M` inside
    every one of those half-spaces lies inside that solid. The ray from a camera outside the
    solid to any point of the face first crosses one of the solid's front faces, which is drawn
    (closed, consistently wound, sharing its vertices) and nearer at every sample, so the buried
    face never wins a depth test; dropping it changes no sample. Vertices and normals stay as
    they are (the normals come from the whole mesh), only the face list shrinks."""
    pieces = []  # (face normals (F, 3), plane offsets (F,)) of each convex piece
    for part in parts:
        for piece in part.mesh.split(only_watertight=True):
            if piece.is_convex:
                normals = piece.face_normals
                offsets = np.einsum("ij,ij->i", normals, piece.vertices[piece.faces[:, 0]])
                pieces.append((normals, offsets, *piece.bounds))
    masks = []
    for part in parts:
        vertices, faces = part.mesh.vertices, part.mesh.faces
        mask = np.zeros(len(faces), dtype=bool)
        for normals, offsets, low, high in pieces:
            # Only vertices within the piece's box can be inside it (a tenth of the work).
            near = np.flatnonzero(((vertices > low) & (vertices < high)).all(axis=1))
            held = np.zeros(len(vertices), dtype=bool)
            held[near] = ((offsets - vertices[near] @ normals.T) > ENCLOSED_MARGIN_M).all(axis=1)
            # Corners inside different pieces prove nothing: one piece must hold all three.
            mask |= held[faces].all(axis=1)
        masks.append(mask)
    return masks


def _ellipsoid(
    center_m, radii_m, *, subdivisions: int, tilt_deg=(0.0, 0.0, 0.0)
) -> trimesh.Trimesh:
    """An ellipsoid: a unit icosphere scaled by ``radii_m``, tilted (XZY Euler, degrees), moved."""
    mesh = trimesh.creation.icosphere(subdivisions=subdivisions, radius=1.0)
    vertices = mesh.vertices * np.asarray(radii_m, dtype=float)
    vertices = vertices @ euler_to_matrix(tilt_deg).T + np.asarray(center_m, dtype=float)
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
    """Forehead, cheeks and jaw in one ellipsoid, reshaped below the cheekbones so that the
    sides run nearly straight down to the angle of the jaw and then in a straight line to the
    chin, with the underside sloping back towards the neck: a jawline without a seam."""
    center_m, radii_m = np.array([0.0, 0.030, 0.036]), np.array([0.066, 0.090, 0.066])
    mesh = _ellipsoid(center_m, radii_m, subdivisions=subdivisions)
    vertices = mesh.vertices.copy()
    y = vertices[:, 1]
    # Half-width of the ellipsoid at each height, and the half-width the jaw should have there.
    ellipse_m = radii_m[0] * np.sqrt(np.clip(1.0 - ((y - center_m[1]) / radii_m[1]) ** 2, 0, 1))
    jaw_angle_y_m, chin_y_m = -0.004, -0.047
    jaw_m = np.interp(y, [chin_y_m, jaw_angle_y_m, 0.018], [0.027, 0.057, ellipse_m.max()])
    jaw_m = np.minimum(jaw_m, np.interp(y, [jaw_angle_y_m, 0.018], [0.057, 0.0655]))
    below = y < 0.018
    scale = np.ones_like(y)
    scale[below] = np.clip(jaw_m[below] / np.maximum(ellipse_m[below], 1e-3), 0.55, 1.5)
    vertices[:, 0] *= scale
    below_m = np.clip(0.030 - y, 0.0, None)
    vertices[:, 2] -= 0.25 * below_m * np.clip(-vertices[:, 2] + 0.09, 0.0, None) / 0.09
    return trimesh.Trimesh(vertices=vertices, faces=mesh.faces, process=False)


def _neck(*, sections: int) -> trimesh.Trimesh:
    """An open tube (no caps, so smooth normals stay radial up to its rims) with an oval cross
    section, nearly straight under the head and widening at the bottom of the frame into the
    start of the shoulders (the trapezius). Its top is hidden inside the skull at every pose."""
    # Height, half-width, half-depth and depth of the centre of the key sections, in metres.
    y_m = np.array([0.030, -0.040, -0.085, -0.110, -0.135, -0.160, -0.200])
    half_width_m = np.array([0.054, 0.059, 0.061, 0.065, 0.075, 0.095, 0.140])
    half_depth_m = np.array([0.048, 0.052, 0.054, 0.056, 0.060, 0.066, 0.075])
    center_z_m = np.array([-0.014, -0.014, -0.018, -0.022, -0.028, -0.034, -0.040])
    rings_y_m = np.linspace(y_m[0], y_m[-1], 16)
    angles = np.linspace(0.0, 2.0 * np.pi, sections, endpoint=False)
    rings = []
    for ring_y_m in rings_y_m:
        # np.interp needs increasing x: the heights run downwards.
        width, depth, center = (
            np.interp(-ring_y_m, -y_m, v) for v in (half_width_m, half_depth_m, center_z_m)
        )
        ring = np.stack(
            [width * np.sin(angles), np.full(sections, ring_y_m), center + depth * np.cos(angles)],
            1,
        )
        rings.append(ring)
    i = np.arange(sections)
    j = (i + 1) % sections
    faces = []
    for r in range(len(rings_y_m) - 1):
        upper, lower = r * sections, (r + 1) * sections
        # Counter-clockwise seen from outside: lower i, lower j, upper j; lower i, upper j, upper i.
        faces.append(np.stack([lower + i, lower + j, upper + j], 1))
        faces.append(np.stack([lower + i, upper + j, upper + i], 1))
    return trimesh.Trimesh(
        vertices=np.concatenate(rings), faces=np.concatenate(faces), process=False
    )


@cache
def default_head() -> HeadModel:
    """The head every clip uses unless told otherwise (:func:`build_head` with its defaults),
    built once per process: a batch worker renders many clips. Treat it as read-only."""
    return build_head()


def build_head(detail: int = 3) -> HeadModel:
    """Build the head. ``detail`` is the icosphere subdivision level of the large parts (2 to 4);
    3 gives about 10 000 faces, enough for smooth silhouettes at 480 px.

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
    neck = _neck(sections=48)
    # The jaw's shadow, baked in (the renderer casts none): darker just under the head. The neck
    # does not turn, and the jaw stays above it, so a fixed gradient is close enough.
    shade = np.interp(neck.vertices[:, 1], [-0.100, -0.055], [1.0, 0.85])[:, None]
    return HeadModel(
        head_parts=parts, neck=HeadPart("neck", neck, NECK_RGB, vertex_rgb=shade * NECK_RGB)
    )
