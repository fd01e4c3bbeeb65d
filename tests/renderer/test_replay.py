"""A clip's frames: pyrender draws the first, the others replay its GL calls with only the poses
changed (``renderer.render._PoseReplay``). The replayed pixels must be pyrender's own, for the
built-in head and for a researcher's mesh of several primitives with a texture."""

import numpy as np
import pytest
import trimesh
from PIL import Image

from renderer.mesh import load_head
from renderer.render import HeadRenderer, RenderSettings, head_pose, head_poses
from synthesis.motion.maths import Motion

# Poses whose head box moves a long way from frame to frame, with translations (mm).
SWEEP = np.array(
    [
        [0, 0, 0, 0, 0, 0],
        [0, 0, -60, 0, 0, 0],
        [0, 0, 60, 30, 0, 0],
        [25, 20, -40, -20, 15, 10],
        [-20, -25, 45, 0, -10, -20],
        [0, 0, 0, 0, 0, 0],
    ],
    dtype=np.float32,
)
# A few pixels may differ between any two renders of one scene (llvmpipe's threads split the
# frame into tiles in an order of their own; the box resolve's test allows the same).
SAME = 2


def motion_frames(renderer, motion):
    """A clip's frames through :meth:`HeadRenderer.render_motion`, each made upright RGB as
    :meth:`HeadRenderer.render` gives it."""
    shape = renderer.raw_shape
    return [
        np.ascontiguousarray(raw[::-1, :, :3])
        for raw in renderer.render_motion(motion, lambda: np.empty(shape, np.uint8))
    ]


def pyrender_frames(renderer, rows):
    """The same rows, each drawn through pyrender's own pass."""
    translate = renderer.settings.translations
    return [renderer.render(row[:3], row[3:] if translate else None) for row in rows]


def assert_same(got_frames, want_frames):
    for index, (got, want) in enumerate(zip(got_frames, want_frames, strict=True)):
        differing = np.any(got != want, axis=-1).sum()
        assert differing <= SAME, f"frame {index}: {differing} pixels differ from pyrender's"


@pytest.mark.parametrize("translations", [False, True])
def test_a_clips_replayed_frames_are_pyrenders_pixels(translations):
    with HeadRenderer(RenderSettings(size_px=160, translations=translations)) as renderer:
        want = pyrender_frames(renderer, SWEEP)
        got = motion_frames(renderer, Motion(SWEEP, 25))
    assert_same(got, want)
    # and the frames do differ: each pose was drawn, not the first one again
    assert all(np.any(a != b, axis=-1).sum() > 100 for a, b in zip(got, got[1:-1], strict=False))


def test_translations_reach_the_replayed_frames_only_when_asked():
    still = SWEEP.copy()
    still[:, 3:] = 0
    with HeadRenderer(RenderSettings(size_px=160, translations=True)) as renderer:
        moved, unmoved = (motion_frames(renderer, Motion(r, 25)) for r in (SWEEP, still))
    with HeadRenderer(RenderSettings(size_px=160)) as renderer:
        ignored = motion_frames(renderer, Motion(SWEEP, 25))
    assert np.any(moved[2] != unmoved[2], axis=-1).sum() > 100
    assert_same(ignored, unmoved)


def test_pyrenders_pass_after_a_clip_draws_its_own_pose(tmp_path):
    # The replay sets the model matrix behind the uniform cache's back, which must forget it:
    # with one primitive to a program, the value cached at the clip's first frame would
    # otherwise skip drawing that pose again. (The built-in head's head and neck share a
    # program, so there the cache changes at every draw anyway.)
    skull = trimesh.creation.icosphere(subdivisions=3, radius=0.10)
    nose = trimesh.creation.icosphere(subdivisions=2, radius=0.02)
    nose.apply_translation((0.0, 0.0, 0.10))
    skull.visual.vertex_colors = (205, 160, 135, 255)
    nose.visual.vertex_colors = (30, 60, 220, 255)
    trimesh.util.concatenate([skull, nose]).export(tmp_path / "head.ply")
    head = load_head(tmp_path / "head.ply", up="+y", facing="+z", pivot=(0.0, -0.1, 0.0))
    rows = SWEEP[[2, 1]]
    with HeadRenderer(RenderSettings(size_px=128), head) as renderer:
        assert len(renderer._head_node.mesh.primitives) == 1
        first = renderer.render(rows[0, :3])
        motion_frames(renderer, Motion(rows, 25))
        again = renderer.render(rows[0, :3])
    assert_same([again], [first])


def test_a_textured_mesh_of_several_primitives_replays_its_pixels(tmp_path):
    skull = trimesh.creation.icosphere(subdivisions=3, radius=0.10)
    nose = trimesh.creation.icosphere(subdivisions=2, radius=0.02)
    nose.apply_translation((0.0, 0.0, 0.10))
    # Two textures, so that each primitive must bind its own: stripes and a plain blue.
    stripes = np.zeros((32, 32, 3), np.uint8)
    stripes[:, ::4] = (40, 170, 60)
    stripes[:, 1::4] = (200, 40, 40)
    for mesh, texture in ((skull, stripes), (nose, np.full((8, 8, 3), (30, 60, 220), np.uint8))):
        points = mesh.vertices - mesh.vertices.mean(axis=0)
        direction = points / np.linalg.norm(points, axis=1, keepdims=True)
        uv = np.column_stack(
            [
                0.5 + np.arctan2(direction[:, 0], direction[:, 2]) / (2 * np.pi),
                direction[:, 1] / 2 + 0.5,
            ]
        )
        mesh.visual = trimesh.visual.TextureVisuals(
            uv=uv,
            material=trimesh.visual.material.PBRMaterial(
                baseColorTexture=Image.fromarray(texture), metallicFactor=0.0
            ),
        )
    scene = trimesh.Scene()
    scene.add_geometry(skull, node_name="skull")
    scene.add_geometry(nose, node_name="nose")
    scene.export(tmp_path / "head.glb")
    head = load_head(tmp_path / "head.glb", up="+y", facing="+z", pivot=(0.0, -0.1, 0.0))
    with HeadRenderer(RenderSettings(size_px=128), head) as renderer:
        assert len(renderer._head_node.mesh.primitives) == 2
        want = pyrender_frames(renderer, SWEEP)
        got = motion_frames(renderer, Motion(SWEEP, 25))
    rgb = want[0].astype(int)
    blue = (rgb[..., 2] > 1.5 * rgb[..., 0]) & (rgb[..., 2] > 1.5 * rgb[..., 1])
    green = (rgb[..., 1] > 1.5 * rgb[..., 0]) & (rgb[..., 1] > 1.5 * rgb[..., 2])
    assert blue.sum() > 20 and green.sum() > 20  # each primitive shows its own texture
    assert_same(got, want)


def test_head_poses_are_head_pose_row_by_row(seed):
    rotations = np.random.uniform(-60, 60, size=(9, 3))
    translations = np.random.uniform(-50, 50, size=(9, 3))
    poses = head_poses(rotations, translations)
    for rotation, translation, pose in zip(rotations, translations, poses, strict=True):
        np.testing.assert_array_equal(pose, head_pose(rotation, translation))
    assert np.array_equal(head_poses(rotations)[:, :3, 3], np.zeros((9, 3)))


@pytest.mark.parametrize(
    "rotations, translations",
    [(np.zeros(3), None), (np.zeros((4, 2)), None), (np.zeros((4, 3)), np.zeros((3, 3)))],
)
def test_head_poses_refuses_arrays_of_another_shape(rotations, translations):
    with pytest.raises(ValueError, match="must have shape"):
        head_poses(rotations, translations)
