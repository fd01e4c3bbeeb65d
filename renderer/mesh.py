"""The researcher's own head: a mesh file (glTF/GLB, OBJ or PLY) loaded through trimesh and
placed in the renderer's head frame, so that it turns like the built-in head.

The head frame (see :mod:`renderer.head` and :mod:`renderer.render`): metres, y up, +z the
direction the face looks (towards the camera), x to the viewer's right, the pivot (the top of
the neck) at the origin. :func:`load_head` maps a file into it from three choices, each given by
the researcher or left to its documented default:

- ``up``, the file's axis that points to the top of the head (``"+x"`` .. ``"-z"``). Default:
  the positive direction of the axis along which the mesh is longest (near ties, within 1 %,
  go to y, then z).
- ``facing``, the file's axis the face looks along. Default: ``"+z"`` (glTF's front, and most
  Y-up exports); ``"-y"`` when ``up`` is the z axis (Blender's front view and other Z-up
  exports). A mesh whose face looks another way must say so.
- ``pivot``, the point the head turns about, in the file's coordinates and units. Default: a
  quarter of the mesh's height above its lowest point (along ``up``), at the centre of its
  bounding box in the two other directions: about where the top of the neck sits in a head cut
  off under the chin. A mesh that comes with a neck or shoulders should give its pivot.

Everything in the file turns with the head (there is no separate neck, unlike the built-in head).
A scene's node transforms are applied (its meshes flattened into the file's world frame), and
materials, base colour textures, vertex colours and face colours are kept; face colours become
vertex colours, which the renderer interpolates. :attr:`HeadMesh.report` says what was chosen.

A file that cannot be a head raises :class:`MeshError` (a ValueError) naming the file and the
problem: a missing or unreadable file, an unknown format, no mesh in its scene, no faces, more
than ``max_faces`` faces (:data:`MAX_FACES` by default), vertices that are not finite, or face
indices past the last vertex; so does a bad ``up``, ``facing``, ``pivot`` or ``units``.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    import trimesh

# trimesh (with SciPy and networkx) is imported by the functions that read a mesh: the survey
# app's admin form imports this module's constants, and trimesh at the top cost every process
# that starts Django about 1.1 s (``python -X importtime manage.py check``, 2026-12-23).

FORMATS = {".glb": "glb", ".gltf": "gltf", ".obj": "obj", ".ply": "ply"}
# Every face is lit per vertex on a software rasteriser: 300 000 faces render at a few frames
# per second at 480 px on a laptop core; a head needs far fewer (the built-in one has 10 000).
MAX_FACES = 300_000
AXES = ("+x", "-x", "+y", "-y", "+z", "-z")
UNITS_M = {"m": 1.0, "cm": 0.01, "mm": 0.001}  # metres per unit of the file
PIVOT_HEIGHT_FRACTION = 0.25  # default pivot: this fraction of the height above the lowest point


class MeshError(ValueError):
    """A mesh file that cannot be rendered as a head; the message names the file and why."""


@dataclass(frozen=True)
class HeadMesh:
    """A head from a file, in the head frame (metres, pivot at the origin, y up, +z facing).

    ``meshes`` are ready for :func:`pyrender.Mesh.from_trimesh`. ``up``, ``facing`` and
    ``pivot`` are the choices in the file's own axes and units, each with where it came from
    (``"given"`` or the default's rule) in ``chosen``.
    """

    path: Path
    meshes: tuple[trimesh.Trimesh, ...]
    up: str
    facing: str
    pivot: tuple[float, float, float]
    units: str
    chosen: dict[str, str]

    @property
    def n_faces(self) -> int:
        return sum(len(m.faces) for m in self.meshes)

    @property
    def bounds_m(self) -> np.ndarray:
        """(2, 3) lowest and highest corner of the head at rest, in the head frame."""
        corners = np.array([m.bounds for m in self.meshes])
        return np.stack([corners[:, 0].min(axis=0), corners[:, 1].max(axis=0)])

    @property
    def radius_m(self) -> float:
        """The largest distance of any vertex from the pivot: how far the head can reach."""
        return float(max(np.linalg.norm(m.vertices, axis=1).max() for m in self.meshes))

    @property
    def report(self) -> str:
        """What was loaded and chosen, in a few lines for a log or a terminal."""
        kinds = sorted({_colour_kind(m) for m in self.meshes})
        height_m = float(np.ptp(self.bounds_m[:, 1]))
        pivot = ", ".join(f"{v:.4g}" for v in self.pivot)
        return "\n".join(
            [
                f"head mesh {self.path}: {len(self.meshes)} mesh(es), {self.n_faces} faces, "
                f"colours from {', '.join(kinds)}",
                f"  up {self.up} ({self.chosen['up']}), facing {self.facing} "
                f"({self.chosen['facing']})",
                f"  pivot ({pivot}) in the file's units ({self.chosen['pivot']})",
                f"  {height_m:.3g} m tall, reading the file's units as {self.units}",
            ]
        )


def _colour_kind(mesh: trimesh.Trimesh) -> str:
    visual = mesh.visual
    if visual.kind == "texture":
        if (
            getattr(visual.material, "baseColorTexture", None) is not None
            or getattr(visual.material, "image", None) is not None
        ):
            return "a texture"
        return "a material colour"
    if visual.kind == "vertex":
        return "vertex colours"
    return "no colour (drawn in skin colour)"


def _axis_vector(axis: str) -> np.ndarray:
    vector = np.zeros(3)
    vector["xyz".index(axis[1])] = 1.0 if axis[0] == "+" else -1.0
    return vector


def _read_meshes(path: Path) -> list[trimesh.Trimesh]:
    """The file's triangle meshes with the scene's transforms applied, as trimesh read them.
    Raises MeshError for a file trimesh cannot read, or one with no triangle mesh in it."""
    import trimesh

    try:
        # process=False: keep the vertices, normals and UVs exactly as the file has them.
        scene = trimesh.load_scene(path, file_type=FORMATS[path.suffix.lower()], process=False)
        geometries = scene.dump()
    except Exception as error:  # trimesh raises many types for malformed files
        raise MeshError(
            f"{path}: cannot be read as {path.suffix.lower()[1:]}: {error or type(error).__name__}"
        ) from error
    meshes = [g for g in geometries if isinstance(g, trimesh.Trimesh)]
    if not meshes and any(isinstance(g, trimesh.PointCloud) for g in geometries):
        # trimesh reads vertices without faces as a point cloud.
        raise MeshError(f"{path}: its mesh has no faces (only vertices)")
    if not meshes:
        raise MeshError(f"{path}: holds no mesh (its scene has none)")
    return meshes


def _check(path: Path, meshes: list[trimesh.Trimesh], max_faces: int) -> None:
    n_faces = sum(len(m.faces) for m in meshes)
    if n_faces == 0:
        raise MeshError(f"{path}: its mesh has no faces")
    if n_faces > max_faces:
        raise MeshError(
            f"{path}: {n_faces} faces, over the limit of {max_faces}; decimate the mesh first"
        )
    n_bad = sum(int((~np.isfinite(m.vertices)).any(axis=1).sum()) for m in meshes)
    if n_bad:
        raise MeshError(f"{path}: {n_bad} vertices are not finite (NaN or infinite coordinates)")
    for m in meshes:
        if len(m.faces) and (m.faces.min() < 0 or m.faces.max() >= len(m.vertices)):
            raise MeshError(f"{path}: a face refers to a vertex that does not exist")
    corners = np.array([m.bounds for m in meshes])
    if np.ptp(np.concatenate(corners), axis=0).max() <= 0:
        raise MeshError(f"{path}: the mesh has no size (all its vertices coincide)")


def _renderable(mesh: trimesh.Trimesh) -> trimesh.Trimesh:
    """``mesh`` with a visual pyrender draws smoothly: face colours become vertex colours, and a
    texture image without UV coordinates gives way to its material's main colour."""
    import trimesh

    visual = mesh.visual
    if visual.kind == "face":
        mesh.visual = trimesh.visual.ColorVisuals(mesh, vertex_colors=visual.vertex_colors)
    elif visual.kind == "texture" and visual.uv is None and _colour_kind(mesh) == "a texture":
        colour = visual.material.main_color
        mesh.visual = trimesh.visual.ColorVisuals(mesh, vertex_colors=colour)
    return mesh


def load_head(
    path,
    *,
    pivot=None,
    up: str | None = None,
    facing: str | None = None,
    units: str = "m",
    max_faces: int = MAX_FACES,
) -> HeadMesh:
    """Load the mesh file at ``path`` (.glb, .gltf, .obj or .ply) as a head.

    ``pivot`` is (x, y, z) in the file's coordinates and units; ``up`` and ``facing`` are axes of
    the file (``"+x"`` .. ``"-z"``), on different axes; ``units`` is ``"m"``, ``"cm"`` or
    ``"mm"`` (it matters only for translations, given in millimetres). Each left as None takes
    its default (module docstring). Raises :class:`MeshError`, naming the file, for a file that
    cannot be a head or a choice that is not one of these.
    """
    path = Path(path)
    if units not in UNITS_M:
        raise MeshError(f"{path}: units must be one of {tuple(UNITS_M)}, got {units!r}")
    for name, axis in (("up", up), ("facing", facing)):
        if axis is not None and axis not in AXES:
            raise MeshError(f"{path}: {name} must be one of {AXES}, got {axis!r}")
    if path.suffix.lower() not in FORMATS:
        raise MeshError(
            f"{path}: unknown mesh format {path.suffix or '(no suffix)'!r}; "
            f"use one of {', '.join(FORMATS)}"
        )
    if not path.is_file():
        raise MeshError(f"{path}: no such file")
    meshes = _read_meshes(path)
    _check(path, meshes, max_faces)

    vertices = np.concatenate([m.vertices for m in meshes])
    low, high = vertices.min(axis=0), vertices.max(axis=0)
    chosen = {}
    if up is None:
        extents = high - low
        # Near ties (within 1 %) go to y, then z: a round test head stays y-up.
        longest = next(i for i in (1, 2, 0) if extents[i] >= 0.99 * extents.max())
        up, chosen["up"] = f"+{'xyz'[longest]}", "default: the longest axis"
    else:
        chosen["up"] = "given"
    if facing is None:
        facing = "-y" if up[1] == "z" else "+z"
        chosen["facing"] = "default: -y for a z-up mesh, else +z"
    else:
        chosen["facing"] = "given"
    if up[1] == facing[1]:
        raise MeshError(f"{path}: up ({up}) and facing ({facing}) must be different axes")

    # Rows: the file's vectors that become the head frame's x, y and z.
    up_v, facing_v = _axis_vector(up), _axis_vector(facing)
    rotation = np.stack([np.cross(up_v, facing_v), up_v, facing_v])
    if pivot is None:
        upright_low, upright_high = np.sort(np.stack([rotation @ low, rotation @ high]), axis=0)
        estimate = (upright_low + upright_high) / 2
        estimate[1] = upright_low[1] + PIVOT_HEIGHT_FRACTION * (upright_high[1] - upright_low[1])
        pivot = rotation.T @ estimate
        chosen["pivot"] = (
            "estimated: a quarter of the height above the lowest point, centred; "
            "give the pivot for a mesh with a neck or shoulders"
        )
    else:
        pivot = np.asarray(pivot, dtype=float)
        if pivot.shape != (3,) or not np.isfinite(pivot).all():
            raise MeshError(f"{path}: pivot must be three finite numbers, got {pivot!r}")
        chosen["pivot"] = "given"

    transform = np.eye(4)
    transform[:3, :3] = UNITS_M[units] * rotation
    transform[:3, 3] = -UNITS_M[units] * rotation @ pivot
    placed = tuple(_renderable(m.copy().apply_transform(transform)) for m in meshes)
    return HeadMesh(
        path=path,
        meshes=placed,
        up=up,
        facing=facing,
        pivot=tuple(float(v) for v in pivot),
        units=units,
        chosen=chosen,
    )
