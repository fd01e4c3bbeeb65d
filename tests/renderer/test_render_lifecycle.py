"""Opening and closing renderers (each test owns the process's only open renderer)."""

import pytest

from renderer.render import HeadRenderer, RenderSettings


def test_a_closed_renderer_refuses_to_render():
    r = HeadRenderer(RenderSettings(size_px=64))
    r.close()
    r.close()
    with pytest.raises(RuntimeError, match="closed"):
        r.render((0, 0, 0))


def test_renderers_can_be_opened_one_after_another():
    for _ in range(3):
        with HeadRenderer(RenderSettings(size_px=64)) as r:
            assert r.render((0, 0, 10)).shape == (64, 64, 3)
