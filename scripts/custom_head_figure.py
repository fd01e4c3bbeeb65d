"""docs/custom-head.png: the nod-and-shake contact sheet of a head mesh that is not ours.

The mesh is built here with trimesh, as a researcher's export might arrive: a GLB, Z-up and
facing -y (Blender's convention), in centimetres, with a base colour texture (skin and hair) on
the skull and vertex colours on the jaw, eyes, nose and ears, and its pivot (the top of the
neck) at a known point. It is loaded through ``renderer.mesh.load_head`` with those choices given, exactly as
``python -m renderer contact-sheet --head ... --up +z --facing=-y --head-units cm --pivot ...``
would, and drawn by ``renderer.contact_sheet``. Run: ``python -m scripts.custom_head_figure``.
"""

import argparse
import tempfile
from pathlib import Path

import numpy as np
import trimesh
from PIL import Image

# The parts are built in the head frame (metres, y up, +z facing, pivot at the origin) and
# turned into the file's frame by this rotation, scaled to centimetres and moved to the pivot.
HEAD_TO_FILE = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])  # y-up to z-up
FILE_PIVOT_CM = (0.0, 2.0, 150.0)  # where the file puts the top of the neck, in centimetres
SKIN_RGB, HAIR_RGB = (214, 170, 140), (70, 45, 30)


def _ellipsoid(center_m, radii_m, rgba=None, subdivisions=3) -> trimesh.Trimesh:
    mesh = trimesh.creation.icosphere(subdivisions=subdivisions, radius=1.0)
    mesh.apply_scale(radii_m)
    mesh.apply_translation(center_m)
    if rgba is not None:
        mesh.visual.vertex_colors = rgba
    return mesh


def _textured_skull() -> trimesh.Trimesh:
    """The skull with a spherical UV map and a texture: skin, with hair over the crown and back."""
    center_m, radii_m = np.array([0.0, 0.085, 0.0]), np.array([0.078, 0.11, 0.095])
    skull = _ellipsoid(center_m, radii_m, subdivisions=4)
    direction = (skull.vertices - center_m) / radii_m
    uv = np.column_stack(
        [
            0.5 + np.arctan2(direction[:, 0], direction[:, 2]) / (2 * np.pi),
            0.5 + np.arcsin(np.clip(direction[:, 1], -1, 1)) / np.pi,
        ]
    )
    width, height = 256, 128
    u = (np.arange(width) + 0.5) / width
    v = 1.0 - (np.arange(height) + 0.5) / height  # image rows run down, v runs up
    # Hairline: high over the forehead (u = 0.5 faces +z), low at the back of the head.
    hairline_v = 0.35 + 0.43 * (1 + np.cos(2 * np.pi * (u - 0.5))) / 2
    hair = v[:, None] > hairline_v[None, :]
    texture = np.where(hair[..., None], HAIR_RGB, SKIN_RGB).astype(np.uint8)
    material = trimesh.visual.material.PBRMaterial(
        baseColorTexture=Image.fromarray(texture),
        baseColorFactor=(255, 255, 255, 255),
        metallicFactor=0.0,
        roughnessFactor=0.8,
    )
    skull.visual = trimesh.visual.TextureVisuals(uv=uv, material=material)
    return skull


def build_scene() -> trimesh.Scene:
    """The head as a scene of several meshes, in the file's frame (Z-up, -y facing, cm)."""
    skin, nose = (*SKIN_RGB, 255), (200, 142, 116, 255)
    white, iris = (238, 236, 230, 255), (60, 90, 120, 255)
    parts = {
        "skull": _textured_skull(),
        "jaw": _ellipsoid((0.0, 0.03, 0.03), (0.062, 0.06, 0.06), skin),
        "nose": _ellipsoid((0.0, 0.065, 0.1), (0.012, 0.024, 0.018), nose, 2),
        "ears": trimesh.util.concatenate(
            [
                _ellipsoid((s * 0.078, 0.075, -0.005), (0.011, 0.028, 0.016), skin, 2)
                for s in (-1, 1)
            ]
        ),
        "eyes": trimesh.util.concatenate(
            [_ellipsoid((s * 0.03, 0.095, 0.078), (0.013,) * 3, white, 2) for s in (-1, 1)]
        ),
        "irises": trimesh.util.concatenate(
            [_ellipsoid((s * 0.03, 0.095, 0.0905), (0.006, 0.006, 0.002), iris, 2) for s in (-1, 1)]
        ),
    }
    to_file = np.eye(4)
    to_file[:3, :3] = 100.0 * HEAD_TO_FILE  # metres to centimetres
    to_file[:3, 3] = FILE_PIVOT_CM
    scene = trimesh.Scene()
    for name, mesh in parts.items():
        scene.add_geometry(mesh, node_name=name, transform=to_file)  # kept on the nodes
    return scene


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("docs/custom-head.png"), help="PNG path")
    parser.add_argument("--mesh-out", type=Path, help="also keep the GLB here")
    args = parser.parse_args(argv)

    from renderer.contact_sheet import make_contact_sheet  # OpenGL: only when drawing
    from renderer.mesh import load_head

    with tempfile.TemporaryDirectory() as folder:
        mesh_path = args.mesh_out or Path(folder) / "custom-head.glb"
        build_scene().export(mesh_path)
        head = load_head(mesh_path, pivot=FILE_PIVOT_CM, up="+z", facing="-y", units="cm")
        print(head.report)
        print(make_contact_sheet(args.out, head=head))


if __name__ == "__main__":
    main()
