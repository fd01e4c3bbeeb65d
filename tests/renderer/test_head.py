"""The procedural head: its parts, proportions and size."""

import numpy as np
import pytest

from renderer.head import build_head


@pytest.fixture(scope="module")
def head():
    return build_head()


def test_it_has_the_parts_that_make_a_head(head):
    names = {p.name for p in head.head_parts} | {head.neck.name}
    assert {"cranium", "face", "nose", "ears", "eye_whites", "irises", "neck"} <= names


def test_the_nose_is_the_frontmost_part(head):
    nose_front_m = head.part("nose").mesh.vertices[:, 2].max()
    for part in head.head_parts:
        if part.name != "nose":
            assert part.mesh.vertices[:, 2].max() < nose_front_m, part.name


def test_the_pivot_is_below_the_eyes_and_behind_the_face(head):
    eyes = head.part("eye_whites").mesh.vertices
    assert eyes[:, 1].min() > 0.03  # eyes well above the pivot at y = 0
    assert eyes[:, 2].min() > 0.05  # and well in front of it


def test_ears_sit_on_both_sides(head):
    x = head.part("ears").mesh.vertices[:, 0]
    assert x.min() < -0.06 and x.max() > 0.06


@pytest.mark.parametrize("detail", [2, 3, 4])
def test_the_mesh_stays_modest(detail):
    assert 1_000 < build_head(detail).n_faces < 40_000


@pytest.mark.parametrize("detail", [1, 5, "3"])
def test_it_rejects_an_unknown_detail(detail):
    with pytest.raises(ValueError, match="detail"):
        build_head(detail)


def test_asking_for_a_missing_part_lists_the_parts(head):
    with pytest.raises(KeyError, match="cranium"):
        head.part("lips")


def test_normals_point_outwards(head):
    for part in (*head.head_parts, head.neck):
        for piece in part.mesh.split(only_watertight=False):
            outward = piece.vertices - piece.vertices.mean(axis=0)
            agreement = np.einsum("ij,ij->i", piece.vertex_normals, outward)
            assert np.mean(agreement > 0) > 0.95, part.name


def test_the_neck_is_most_of_the_skull_wide_and_widens_towards_the_shoulders(head):
    neck = head.part("neck").mesh.vertices
    skull_width_m = np.ptp(head.part("cranium").mesh.vertices[:, 0])
    under_jaw = neck[np.abs(neck[:, 1] + 0.06) < 0.01]
    at_frame_bottom = neck[np.abs(neck[:, 1] + 0.14) < 0.01]
    assert 0.7 < np.ptp(under_jaw[:, 0]) / skull_width_m < 0.9
    assert np.ptp(at_frame_bottom[:, 0]) > 1.1 * np.ptp(under_jaw[:, 0])
