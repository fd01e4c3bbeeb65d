"""The researcher's own head mesh: files made here with trimesh (a round head with a coloured
"nose" marker, at a known pivot) turn the documented way on pixels, keep their colours, and bad
files get a MeshError naming them."""

import json

import numpy as np
import pytest
import trimesh
from PIL import Image

from renderer import cli as renderer_cli
from renderer.clip import render_clip
from renderer.mesh import AXES, MAX_FACES, UNITS_M, MeshError, load_head
from renderer.render import HeadRenderer, RenderSettings
from renderer.video import probe_video
from synthesis.motion.maths import Motion

SKIN = (205, 160, 135, 255)
MARKER = (30, 60, 220, 255)  # the nose: a blue no skin has
TEXTURE_RGB = (40, 170, 60)
PIVOT = np.array([0.30, -0.20, 0.50])  # where the file puts the top of the neck
# Head frame (y up, +z facing) to the file frame of a Z-up, -y facing export (Blender's).
Y_UP_TO_Z_UP = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])


SKULL_CENTRE_Y = 0.08  # above the pivot
SKULL_RADII = (0.09, 0.125, 0.10)  # taller than deep, nose included, as a head is


def _head_parts():
    """A skull (an ellipsoid centred 8 cm above the pivot) and a nose marker in front of it,
    in the head frame with the pivot at the origin."""
    skull = trimesh.creation.icosphere(subdivisions=3, radius=1.0)
    skull.apply_scale(SKULL_RADII)
    skull.apply_translation((0.0, SKULL_CENTRE_Y, 0.0))
    skull.visual.vertex_colors = SKIN
    nose = trimesh.creation.icosphere(subdivisions=2, radius=0.02)
    nose.apply_translation((0.0, 0.08, 0.10))
    nose.visual.vertex_colors = MARKER
    return skull, nose


def _to_file_frame(rotation) -> np.ndarray:
    """The (4, 4) transform from the head frame to a file frame turned by ``rotation`` with the
    pivot at :data:`PIVOT`."""
    transform = np.eye(4)
    transform[:3, :3] = rotation
    transform[:3, 3] = PIVOT
    return transform


def write_head(path, rotation=None):
    """Write the test head to ``path`` (.glb: a scene whose nose sits on a node transform;
    .obj or .ply: one mesh with vertex colours)."""
    skull, nose = _head_parts()
    transform = _to_file_frame(np.eye(3) if rotation is None else rotation)
    if path.suffix == ".glb":
        scene = trimesh.Scene()
        scene.add_geometry(skull, node_name="skull", transform=transform)
        scene.add_geometry(nose, node_name="nose", transform=transform)
        scene.export(path)
    else:
        head = trimesh.util.concatenate([skull, nose])
        head.apply_transform(transform)
        head.export(path)
    return path


def marker_centroid(renderer, rotation_deg):
    """(column, row) of the marker's pixels in an unlit frame, found by its exact colour."""
    frame = renderer.render(rotation_deg, unlit=True).astype(int)
    mask = np.all(np.abs(frame - MARKER[:3]) <= 2, axis=-1)
    assert mask.sum() > 10, "marker not found"
    rows, cols = np.nonzero(mask)
    return cols.mean(), rows.mean()


PLACEMENTS = {
    # name: (file suffix, rotation into the file frame, load_head's up and facing)
    "glb, y-up": (".glb", np.eye(3), {"up": "+y", "facing": "+z"}),
    "obj, y-up": (".obj", np.eye(3), {"up": "+y", "facing": "+z"}),
    "ply, y-up": (".ply", np.eye(3), {"up": "+y", "facing": "+z"}),
    "glb, z-up": (".glb", Y_UP_TO_Z_UP, {"up": "+z", "facing": "-y"}),
    "obj, z-up": (".obj", Y_UP_TO_Z_UP, {"up": "+z", "facing": "-y"}),
}


@pytest.mark.parametrize("name", PLACEMENTS)
def test_a_positive_yaw_turns_the_nose_to_the_image_right(tmp_path, name):
    suffix, rotation, axes = PLACEMENTS[name]
    path = write_head(tmp_path / f"head{suffix}", rotation)
    head = load_head(path, pivot=PIVOT, **axes)
    with HeadRenderer(RenderSettings(size_px=160), head) as renderer:
        rest_col, rest_row = marker_centroid(renderer, (0, 0, 0))
        col, row = marker_centroid(renderer, (0, 0, 20))  # ry = +20 deg
        _, nod_row = marker_centroid(renderer, (20, 0, 0))  # rx = +20 deg
    assert abs(rest_col - 79.5) < 1.5  # facing the camera, on the midline
    assert col > rest_col + 5  # +ry: the nose towards +x, the image's right
    assert abs(row - rest_row) < 2
    assert nod_row > rest_row + 3  # +rx: a nod down moves the nose down the image


def test_the_defaults_read_the_test_head_as_y_up_facing_z(tmp_path):
    head = load_head(write_head(tmp_path / "head.glb"))
    assert (head.up, head.facing) == ("+y", "+z")
    # The pivot sits a quarter of the skull's height above its lowest point.
    low_y = PIVOT[1] + SKULL_CENTRE_Y - SKULL_RADII[1]
    high_y = PIVOT[1] + SKULL_CENTRE_Y + SKULL_RADII[1]
    np.testing.assert_allclose(head.pivot[1], low_y + 0.25 * (high_y - low_y), atol=1e-3)
    np.testing.assert_allclose(head.pivot[0], PIVOT[0], atol=1e-3)
    assert "default" in head.report and "estimated" in head.report


def test_the_defaults_take_the_longest_axis_up_and_face_minus_y_when_it_is_z(tmp_path):
    box = trimesh.creation.box(extents=(0.16, 0.20, 0.30))  # longest along z
    box.apply_translation((0.0, 0.0, 0.15))  # from z = 0 to z = 0.3
    box.export(tmp_path / "tall.ply")
    head = load_head(tmp_path / "tall.ply")
    assert (head.up, head.facing) == ("+z", "-y")
    np.testing.assert_allclose(head.pivot, (0.0, 0.0, 0.075), atol=1e-9)
    # In the head frame the box stands 0.3 m tall on y, with the pivot a quarter up.
    np.testing.assert_allclose(head.bounds_m[:, 1], (-0.075, 0.225), atol=1e-9)


def test_the_pivot_and_units_place_the_mesh_in_metres(tmp_path):
    skull, _ = _head_parts()
    skull.apply_scale(1000.0)  # millimetres
    skull.export(tmp_path / "mm.obj")
    head = load_head(tmp_path / "mm.obj", pivot=(0, 0, 0), up="+y", facing="+z", units="mm")
    np.testing.assert_allclose(head.bounds_m[:, 1], (-0.045, 0.205), atol=1e-6)
    assert "0.25 m tall" in head.report


def test_a_textured_glb_keeps_its_texture_colour(tmp_path):
    skull = trimesh.creation.icosphere(subdivisions=3, radius=0.10)
    direction = skull.vertices / 0.10
    uv = np.column_stack(
        [
            0.5 + np.arctan2(direction[:, 0], direction[:, 2]) / (2 * np.pi),
            direction[:, 1] / 2 + 0.5,
        ]
    )
    material = trimesh.visual.material.PBRMaterial(
        baseColorTexture=Image.new("RGB", (32, 32), TEXTURE_RGB),
        baseColorFactor=(255, 255, 255, 255),
        metallicFactor=0.0,
    )
    skull.visual = trimesh.visual.TextureVisuals(uv=uv, material=material)
    skull.export(tmp_path / "textured.glb")
    head = load_head(tmp_path / "textured.glb")
    assert "texture" in head.report
    with HeadRenderer(RenderSettings(size_px=96), head) as renderer:
        unlit = renderer.render((0, 0, 0), unlit=True).astype(int)
        lit = renderer.render((0, 0, 0)).astype(int)
    centre = unlit[40:56, 40:56].reshape(-1, 3)
    assert np.abs(centre - TEXTURE_RGB).max() <= 2
    lit_centre = lit[40:56, 40:56].reshape(-1, 3).mean(axis=0)
    # Lit, the head is shaded but still the texture's green, not the vertex skin or grey.
    assert lit_centre[1] > 1.5 * lit_centre[0] and lit_centre[1] > 1.5 * lit_centre[2]


def test_an_obj_keeps_its_mtl_colour(tmp_path):
    skull = trimesh.creation.icosphere(subdivisions=2, radius=0.10)
    skull.visual = trimesh.visual.TextureVisuals(
        material=trimesh.visual.material.SimpleMaterial(diffuse=(200, 40, 160, 255))
    )
    skull.export(tmp_path / "coloured.obj")
    assert (tmp_path / "material.mtl").is_file()
    head = load_head(tmp_path / "coloured.obj")
    with HeadRenderer(RenderSettings(size_px=64), head) as renderer:
        frame = renderer.render((0, 0, 0), unlit=True).astype(int)
    assert np.abs(frame[32, 32] - (200, 40, 160)).max() <= 2


def test_face_colours_become_vertex_colours(tmp_path):
    box = trimesh.creation.box(extents=(0.15, 0.22, 0.18))
    box.visual.face_colors = MARKER
    box.export(tmp_path / "faces.ply")
    head = load_head(tmp_path / "faces.ply")
    assert head.meshes[0].visual.kind == "vertex"
    with HeadRenderer(RenderSettings(size_px=64), head) as renderer:
        frame = renderer.render((0, 0, 0), unlit=True).astype(int)
    assert np.abs(frame[32, 32] - MARKER[:3]).max() <= 2


def _write_no_faces(path):
    path.write_text(
        "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
        "property float z\nend_header\n0 0 0\n1 0 0\n0 1 0\n"
    )


def _write_too_many_faces(path):
    faces = np.tile([0, 1, 2], (MAX_FACES + 1, 1))
    vertices = [[0.0, 0.0, 0.0], [0.1, 0.0, 0.0], [0.0, 0.1, 0.0]]
    trimesh.Trimesh(vertices, faces, process=False).export(path)


def _write_nan_vertex(path):
    sphere = trimesh.creation.icosphere(subdivisions=1)
    vertices = sphere.vertices.copy()
    vertices[5] = np.nan
    trimesh.Trimesh(vertices, sphere.faces, process=False).export(path)


def _write_scene_without_mesh(path):
    gltf = {"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}]}
    path.write_text(json.dumps({**gltf, "nodes": [{"name": "empty"}]}))


BAD_FILES = {
    "no faces": ("points.ply", _write_no_faces, "no faces"),
    "too many faces": ("dense.glb", _write_too_many_faces, f"over the limit of {MAX_FACES}"),
    "a NaN vertex": ("nan.glb", _write_nan_vertex, "1 vertices are not finite"),
    "a NaN vertex in an OBJ": ("nan.obj", _write_nan_vertex, "1 vertices are not finite"),
    "a scene without a mesh": ("empty.gltf", _write_scene_without_mesh, "holds no mesh"),
    "garbage named .glb": ("garbage.glb", lambda p: p.write_bytes(b"\x00junk" * 40), "cannot be"),
    "an unknown format": ("head.stl", lambda p: p.write_bytes(b"solid"), "unknown mesh format"),
    "a missing file": ("nowhere.glb", lambda p: None, "no such file"),
}


@pytest.mark.parametrize("case", BAD_FILES)
def test_a_file_that_cannot_be_a_head_gets_a_mesh_error_naming_it(tmp_path, case):
    name, write, problem = BAD_FILES[case]
    write(tmp_path / name)
    with pytest.raises(MeshError, match=problem) as error:
        load_head(tmp_path / name)
    assert str(tmp_path / name) in str(error.value)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"up": "y"}, "up must be one of"),
        ({"facing": "front"}, "facing must be one of"),
        ({"up": "+y", "facing": "-y"}, "different axes"),
        ({"pivot": (0.0, np.nan, 0.0)}, "pivot"),
        ({"units": "inch"}, "units"),
    ],
)
def test_it_rejects_bad_choices_naming_the_file(tmp_path, kwargs, match):
    path = write_head(tmp_path / "head.glb")
    with pytest.raises(MeshError, match=match) as error:
        load_head(path, **kwargs)
    assert str(path) in str(error.value)


def test_the_cli_offers_the_axes_and_units_the_loader_takes():
    assert renderer_cli.AXES == AXES
    assert renderer_cli.UNITS == tuple(UNITS_M)


def test_the_cli_needs_head_for_the_head_options(tmp_path):
    motion = tmp_path / "m.npz"
    np.savez(motion, motion=np.zeros((5, 6), np.float32), fps=np.array(25.0))
    with pytest.raises(SystemExit) as exit_info:
        renderer_cli.cli(["render", str(motion), "--out", "c.mp4", "--up", "+z"])
    assert exit_info.value.code == 2


def test_the_cli_names_a_bad_head_file(tmp_path, capsys):
    motion = tmp_path / "m.npz"
    np.savez(motion, motion=np.zeros((5, 6), np.float32), fps=np.array(25.0))
    (tmp_path / "broken.glb").write_bytes(b"not a glb")
    with pytest.raises(SystemExit) as exit_info:
        renderer_cli.cli(
            [
                "render",
                str(motion),
                "--out",
                str(tmp_path / "c.mp4"),
                "--head",
                str(tmp_path / "broken.glb"),
            ]
        )
    assert exit_info.value.code == 2
    assert "broken.glb" in capsys.readouterr().err
    assert not (tmp_path / "c.mp4").exists()


@pytest.mark.slow
def test_the_cli_renders_a_z_up_head_and_prints_what_it_chose(tmp_path, capsys):
    path = write_head(tmp_path / "head.glb", Y_UP_TO_Z_UP)
    motion = tmp_path / "m.npz"
    data = np.zeros((12, 6), np.float32)
    data[:, 2] = np.linspace(0, 20, 12)
    np.savez(motion, motion=data, fps=np.array(12.0))
    pivot = [str(v) for v in PIVOT]
    argv = ["render", str(motion), "--out", str(tmp_path / "c.mp4"), "--size", "96"]
    argv += ["--head", str(path), "--pivot", *pivot, "--up", "+z", "--facing=-y"]
    with pytest.raises(SystemExit) as exit_info:
        renderer_cli.cli(argv)
    assert exit_info.value.code == 0
    out = capsys.readouterr().out
    assert f"head mesh {path}" in out and "up +z (given), facing -y (given)" in out
    assert probe_video(tmp_path / "c.mp4").n_frames == 12
    poster = np.asarray(Image.open(tmp_path / "c.png")).astype(int)
    assert (np.abs(poster - MARKER[:3]).max(axis=-1) <= 40).sum() > 10  # the nose, lit


@pytest.mark.slow
def test_render_clip_takes_a_head_file_and_keeps_the_built_in_head_by_default(tmp_path):
    motion = Motion(np.zeros((3, 6), np.float32), fps=25)
    path = write_head(tmp_path / "head.obj")
    custom = render_clip(motion, tmp_path, stem="custom", formats=("mp4",), head=path)
    built_in = render_clip(motion, tmp_path, stem="built_in", formats=("mp4",))
    assert probe_video(custom.mp4).n_frames == 3
    custom_poster = np.asarray(Image.open(custom.poster)).astype(int)
    built_in_poster = np.asarray(Image.open(built_in.poster)).astype(int)
    assert (np.abs(custom_poster - MARKER[:3]).max(axis=-1) <= 40).sum() > 10
    assert (np.abs(built_in_poster - MARKER[:3]).max(axis=-1) <= 40).sum() == 0
