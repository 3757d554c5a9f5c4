"""Images for people: colour-mapped depth, enlarged 16x12 RGB, contact sheets, PNG writing."""

from __future__ import annotations

from io import BytesIO
from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw

from sim.scenes.export import atomic_write_bytes

# Control points of a perceptually ordered colour map (dark blue -> teal -> yellow).
_CMAP = np.array(
    [
        [48, 18, 59],
        [70, 107, 227],
        [41, 187, 236],
        [49, 242, 153],
        [163, 253, 61],
        [237, 208, 58],
        [251, 128, 34],
        [207, 46, 12],
    ],
    dtype=np.float64,
)


def depth_to_rgb(depth: np.ndarray, max_depth: float = 8.0) -> np.ndarray:
    """Colour-map metric depth to uint8 RGB; invalid (0) pixels are black."""
    t = np.clip(depth / max_depth, 0.0, 1.0) * (len(_CMAP) - 1)
    i = np.minimum(t.astype(int), len(_CMAP) - 2)
    f = (t - i)[..., None]
    rgb = _CMAP[i] * (1 - f) + _CMAP[i + 1] * f
    rgb[depth <= 0] = 0
    return rgb.astype(np.uint8)


def enlarge(rgb: np.ndarray, factor: int = 20) -> np.ndarray:
    """Nearest-neighbour enlargement, so each 16x12 pixel shows as a flat block."""
    return np.repeat(np.repeat(rgb, factor, axis=0), factor, axis=1)


def contact_sheet(
    tiles: list[np.ndarray], cols: int, labels: list[str] | None = None, pad: int = 4
) -> np.ndarray:
    """Tile equally sized uint8 RGB images into a grid with optional captions."""
    h, w = tiles[0].shape[:2]
    rows = (len(tiles) + cols - 1) // cols
    cap = 14 if labels else 0
    sheet = Image.new("RGB", (cols * (w + pad) + pad, rows * (h + pad + cap) + pad), (255, 255, 255))
    draw = ImageDraw.Draw(sheet)
    for k, tile in enumerate(tiles):
        r, c = divmod(k, cols)
        x, y = pad + c * (w + pad), pad + r * (h + pad + cap)
        sheet.paste(Image.fromarray(tile), (x, y + cap))
        if labels:
            draw.text((x, y), labels[k], fill=(0, 0, 0))
    return np.asarray(sheet)


def write_png(path: Path, rgb: np.ndarray) -> None:
    """Write a uint8 image as PNG, atomically."""
    buf = BytesIO()
    Image.fromarray(rgb).save(buf, format="PNG")
    atomic_write_bytes(path, buf.getvalue())
