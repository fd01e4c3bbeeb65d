"""Pixels: the head turns, nods and rolls the documented way; settings are checked."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from renderer.head import NOSE_RGB
from renderer.render import HeadRenderer, RenderSettings, head_pose
from synthesis.motion.maths import Motion


@pytest.fixture(scope="module")
def renderer():
    with HeadRenderer(RenderSettings(size_px=240)) as r:
        yield r


def nose_centroid(renderer, rotation_deg, translation_mm=None):
    """(column, row) of the nose's pixels, found by its flat colour in an unlit frame."""
    frame = renderer.render(rotation_deg, translation_mm, unlit=True).astype(int)
    target = np.round(np.array(NOSE_RGB) * 255).astype(int)
    mask = np.all(np.abs(frame - target) <= 2, axis=-1)
    assert mask.sum() > 20, "nose not found"
    rows, cols = np.nonzero(mask)
    return cols.mean(), rows.mean()


def test_a_frame_is_square_rgb_with_the_head_in_the_middle(renderer):
    frame = renderer.render((0, 0, 0))
    assert frame.shape == (240, 240, 3) and frame.dtype == np.uint8
    background = np.round(np.array(RenderSettings().background_rgb) * 255)
    head = np.any(np.abs(frame.astype(int) - background) > 3, axis=-1)
    assert 0.15 < head.mean() < 0.6
    assert head[120, 120]  # the centre of the frame is head, not background
    assert frame[head].std() > 10  # shaded, not a flat silhouette


def test_the_nose_sits_on_the_vertical_midline_at_rest(renderer):
    col, _ = nose_centroid(renderer, (0, 0, 0))
    assert abs(col - 119.5) < 2


def test_a_yaw_to_the_participants_left_moves_the_nose_left(renderer):
    rest_col, rest_row = nose_centroid(renderer, (0, 0, 0))
    col, row = nose_centroid(renderer, (0, 0, -25))  # ry < 0
    assert col < rest_col - 10
    assert abs(row - rest_row) < 5


def test_a_pitch_down_moves_the_nose_down(renderer):
    rest_col, rest_row = nose_centroid(renderer, (0, 0, 0))
    col, row = nose_centroid(renderer, (20, 0, 0))  # rx > 0
    assert row > rest_row + 5  # image rows grow downwards
    assert abs(col - rest_col) < 2


def test_a_positive_roll_tips_the_head_to_the_image_left(renderer):
    rest_col, _ = nose_centroid(renderer, (0, 0, 0))
    col, _ = nose_centroid(renderer, (0, 20, 0))  # rz > 0: the nose, above the pivot, swings to -x
    assert col < rest_col - 3


def test_translations_apply_only_when_asked(renderer):
    motion = Motion(np.array([[0, 0, 0, 40, 0, 0]], dtype=np.float32), fps=25)
    moved = next(renderer.frames(motion))
    assert np.array_equal(moved, renderer.render((0, 0, 0)))
    rest_col, _ = nose_centroid(renderer, (0, 0, 0))
    col, _ = nose_centroid(renderer, (0, 0, 0), (40, 0, 0))
    assert col > rest_col + 5  # +x is the image's right


def test_rendering_the_same_pose_twice_gives_the_same_pixels(renderer):
    first = renderer.render((5, -3, 12))
    renderer.render((-10, 0, 0))
    assert np.array_equal(first, renderer.render((5, -3, 12)))


def test_head_pose_follows_the_motion_contract(seed):
    angles = np.random.uniform(-40, 40, size=3)  # rx, rz, ry
    rx, rz, ry = (
        Rotation.from_euler(a, v, degrees=True).as_matrix()
        for a, v in zip("xzy", angles, strict=False)
    )
    pose = head_pose(angles, (10.0, -20.0, 5.0))
    np.testing.assert_allclose(pose[:3, :3], rx @ rz @ ry, atol=1e-12)
    np.testing.assert_allclose(pose[:3, 3], (0.010, -0.020, 0.005))


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"size_px": 481}, "size_px"),
        ({"size_px": 8}, "size_px"),
        ({"background_rgb": (255, 255, 255)}, "background_rgb"),
        ({"background_rgb": (0.5, 0.5)}, "background_rgb"),
        ({"camera_yfov_deg": 0.0}, "camera_yfov_deg"),
        ({"skin_roughness": 2.0}, "skin_roughness"),
        ({"crf_h264": 60}, "crf_h264"),
    ],
)
def test_it_rejects_bad_settings(kwargs, match):
    with pytest.raises(ValueError, match=match):
        RenderSettings(**kwargs)


def test_a_second_open_renderer_is_refused(renderer):
    with pytest.raises(RuntimeError, match="another HeadRenderer is open"):
        HeadRenderer(RenderSettings(size_px=64))


def full_resolve_frames(renderer, poses):
    """Frames of ``poses`` with the whole frame resolved each time (no screen-space box)."""
    bounds, renderer._resolve_bounds = renderer._resolve_bounds, None
    try:
        return [renderer.render(pose) for pose in poses]
    finally:
        bounds.reset()
        renderer._resolve_bounds = bounds


# A sweep whose head box moves a long way from frame to frame: where the head was must go back
# to background.
SWEEP = [(0, 0, 0), (0, 0, -60), (0, 0, 60), (25, 20, -40), (-20, -25, 45), (0, 0, 0)]


def test_resolving_only_the_heads_box_gives_the_full_frames_pixels(renderer):
    expected = full_resolve_frames(renderer, SWEEP)
    renderer._resolve_bounds.reset()
    for pose, want in zip(SWEEP, expected, strict=True):
        got = renderer.render(pose)
        differing = np.any(got != want, axis=-1).sum()
        assert differing <= 2, f"pose {pose}: {differing} pixels differ from a full resolve"


def test_the_heads_box_holds_every_pixel_that_is_not_background(renderer):
    background = np.round(np.array(RenderSettings().background_rgb) * 255)
    for pose, frame in zip(SWEEP, full_resolve_frames(renderer, SWEEP), strict=True):
        renderer.scene.set_pose(renderer._head_node, head_pose(pose))
        x0, y0, x1, y1 = renderer._resolve_bounds._current(renderer.scene)
        rows, cols = np.nonzero(np.any(frame.astype(int) != background, axis=-1))
        gl_rows = renderer.settings.size_px - 1 - rows  # OpenGL counts rows from the bottom
        assert cols.min() >= x0 and cols.max() < x1, pose
        assert gl_rows.min() >= y0 and gl_rows.max() < y1, pose
        # and the box is tight: it saves work only if it is much smaller than the frame
        assert (x1 - x0) * (y1 - y0) < 0.8 * renderer.settings.size_px**2, pose
    renderer._resolve_bounds.reset()


def test_a_changed_light_or_material_still_reaches_the_shader(renderer):
    # Programs skip a uniform whose value they already hold; a changed one must still be set.
    light = next(n.light for n in renderer.scene.light_nodes if n.light.intensity == 1.5)
    material = next(iter(renderer._head_node.mesh.primitives)).material
    before = renderer.render((0, 0, 10))
    light.intensity = 0.0
    dimmer = renderer.render((0, 0, 10))
    light.intensity = 1.5
    material.baseColorFactor = np.array([0.5, 0.5, 0.5, 1.0])
    darker = renderer.render((0, 0, 10))
    material.baseColorFactor = np.array([1.0, 1.0, 1.0, 1.0])
    after = renderer.render((0, 0, 10))
    assert dimmer.astype(int).sum() < before.astype(int).sum() * 0.95
    assert darker.astype(int).sum() < before.astype(int).sum() * 0.95
    assert np.any(after != before, axis=-1).sum() <= 2
