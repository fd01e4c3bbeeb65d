"""A labelled PNG grid of frames from a synthetic nod and a synthetic shake."""

import os
from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw

from renderer.render import RENDER_LOCK, HeadRenderer, RenderSettings

NOD_AMPLITUDE_DEG = 20.0
SHAKE_AMPLITUDE_DEG = 35.0


def nod_and_shake_poses(n_columns: int) -> list[tuple[str, list[tuple[float, float, float]]]]:
    """Rows of (rx, rz, ry) poses: a pitch sine (nod) and a yaw sine (shake), each sampled at
    ``n_columns`` phases over one period."""
    phases = np.linspace(0.0, 2.0 * np.pi, n_columns, endpoint=False) + np.pi / 2
    nod = [(NOD_AMPLITUDE_DEG * np.sin(p), 0.0, 0.0) for p in phases]
    shake = [(0.0, 0.0, SHAKE_AMPLITUDE_DEG * np.sin(p)) for p in phases]
    return [("nod (pitch rx)", nod), ("shake (yaw ry)", shake)]


def make_contact_sheet(
    out_path: Path,
    *,
    n_columns: int = 6,
    tile_px: int = 240,
    settings: RenderSettings | None = None,
    head=None,
) -> Path:
    """Render the nod and shake rows and save them, labelled, as a PNG at ``out_path`` (written
    to a temporary name first), of the built-in head or of ``head`` (a
    :class:`renderer.mesh.HeadMesh`). Returns ``out_path``. Raises ValueError for
    ``n_columns < 1``."""
    if n_columns < 1:
        raise ValueError(f"n_columns must be at least 1, got {n_columns}")
    out_path = Path(out_path)
    rows = nod_and_shake_poses(n_columns)
    label_px = 22
    sheet = Image.new("RGB", (n_columns * tile_px, len(rows) * (tile_px + label_px)), "white")
    draw = ImageDraw.Draw(sheet)
    with RENDER_LOCK, HeadRenderer(settings, head) as renderer:
        for r, (title, poses) in enumerate(rows):
            top = r * (tile_px + label_px)
            for c, pose in enumerate(poses):
                frame = Image.fromarray(renderer.render(pose)).resize(
                    (tile_px, tile_px), Image.LANCZOS
                )
                sheet.paste(frame, (c * tile_px, top + label_px))
                rx, _, ry = pose
                angle = f"rx {rx:+.0f}" if title.startswith("nod") else f"ry {ry:+.0f}"
                draw.text((c * tile_px + 6, top + 5), f"{title}: {angle} deg", fill="black")
    out_path.parent.mkdir(parents=True, exist_ok=True)
    partial = out_path.with_name(f".{out_path.name}.part")
    sheet.save(partial, format="PNG")
    os.replace(partial, out_path)
    return out_path
