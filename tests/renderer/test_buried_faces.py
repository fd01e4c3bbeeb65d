"""The faces buried inside another part of the head are left out of the draw, and no pixel
shows it (renderer.head.enclosed_faces)."""

import numpy as np
import pytest
from scipy.spatial import ConvexHull

import renderer.head
from renderer.head import ENCLOSED_MARGIN_M, build_head, default_head, enclosed_faces
from renderer.render import HeadRenderer, RenderSettings

# Large turns, nods, rolls and a translation: each shows another side of the buried faces.
POSES = [
    ((0, 0, 0), None),
    ((0, 0, -70), None),
    ((0, 0, 70), None),
    ((35, 0, 0), None),
    ((-35, 0, 0), None),
    ((25, 30, -40), None),
    ((-20, -25, 160), None),
    ((10, 5, 25), (20.0, -15.0, 40.0)),
]


def frames(head):
    with HeadRenderer(RenderSettings(size_px=240, translations=True), head) as r:
        return [r.render(rotation, translation) for rotation, translation in POSES]


def test_about_a_quarter_of_the_heads_faces_are_buried():
    head = build_head()
    buried = sum(int(mask.sum()) for mask in head.enclosed)
    total = sum(len(part.mesh.faces) for part in head.head_parts)
    assert 0.2 < buried / total < 0.4
    assert [len(m) for m in head.enclosed] == [len(p.mesh.faces) for p in head.head_parts]


def test_every_buried_face_lies_inside_a_convex_piece_of_another_part():
    head = build_head()
    # Each convex piece as Qhull's half-spaces (unit normal n, offset d: n.x + d <= 0 inside),
    # worked out apart from the renderer's own planes.
    hulls = [
        ConvexHull(piece.vertices).equations
        for part in head.head_parts
        for piece in part.mesh.split(only_watertight=True)
        if piece.is_convex
    ]
    for part, mask in zip(head.head_parts, head.enclosed, strict=True):
        corners = part.mesh.vertices[part.mesh.faces[mask]].reshape(-1, 3)
        depth = np.stack([-(corners @ eq[:, :3].T + eq[:, 3]).min(axis=1) for eq in hulls])
        held = (depth.reshape(len(hulls), -1, 3) > ENCLOSED_MARGIN_M * 0.99).all(axis=2)
        assert held.any(axis=0).all(), part.name


def test_leaving_them_out_changes_no_pixel(monkeypatch):
    culled = frames(build_head())
    monkeypatch.setattr(
        renderer.head,
        "enclosed_faces",
        lambda parts: [np.zeros(len(p.mesh.faces), dtype=bool) for p in parts],
    )
    whole = build_head()
    assert not any(mask.any() for mask in whole.enclosed)
    for (pose, _), got, want in zip(POSES, culled, frames(whole), strict=True):
        # Two renderers of the same scene can differ in a pixel or two (llvmpipe's threads); a
        # visible face left out changes hundreds.
        differing = np.any(got != want, axis=-1).sum()
        assert differing <= 4, f"pose {pose}: {differing} pixels differ"


def test_a_part_with_no_convex_piece_buries_nothing_and_hides_nothing():
    head = build_head()
    hair = head.part("hair")  # the hair cap is shrunk below the hairline: not convex
    (mask,) = enclosed_faces([hair])
    assert not mask.any()


def test_the_default_head_is_built_once():
    assert default_head() is default_head()
    assert default_head().n_faces == build_head().n_faces


@pytest.mark.parametrize("detail", [2, 4])
def test_other_details_bury_faces_too(detail):
    head = build_head(detail)
    assert sum(int(mask.sum()) for mask in head.enclosed) > 0.1 * head.n_faces
