"""Images for people: colour-mapped depth with its colour bar, enlarged 16x12 RGB, contact
sheets, metric axes for top-down maps, class legends, labels that keep off markers, PNG writing."""

from __future__ import annotations

import functools
import math
from collections.abc import Iterable, Sequence
from io import BytesIO
from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw, ImageFont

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


@functools.cache
def font(size: int = 12) -> ImageFont.FreeTypeFont:
    """Pillow's bundled scalable font: the same glyphs on every machine, no system font needed."""
    return ImageFont.load_default(size=size)


def depth_colorbar(height: int, max_depth: float = 8.0, width: int = 16) -> np.ndarray:
    """A vertical colour bar of :func:`depth_to_rgb`'s map beside its scale in metres (0 m at
    the bottom, ``max_depth`` at the top, a tick every metre) under a "depth (m)" title."""
    title, pad = 18, 6
    bar_h = max(height - title - 2 * pad, 40)
    canvas = Image.new("RGB", (width + 52, height), (255, 255, 255))
    depths = np.linspace(max_depth, 0.0, bar_h)[:, None].repeat(width, 1)
    bar = depth_to_rgb(np.maximum(depths, 1e-3), max_depth)  # 0 m is a colour here, not "invalid"
    canvas.paste(Image.fromarray(bar), (4, title + pad))
    draw = ImageDraw.Draw(canvas)
    draw.text((2, 2), "depth (m)", fill=(0, 0, 0), font=font(11))
    step = 1 if max_depth <= 10 else 2
    for d in range(0, int(max_depth) + 1, step):
        y = title + pad + round((1 - d / max_depth) * (bar_h - 1))
        draw.line([(4 + width, y), (8 + width, y)], fill=(0, 0, 0))
        draw.text((11 + width, y), f"{d}", fill=(0, 0, 0), font=font(11), anchor="lm")
    return np.asarray(canvas)


def with_depth_colorbar(image: np.ndarray, max_depth: float = 8.0) -> np.ndarray:
    """``image`` (holding depth pictures of :func:`depth_to_rgb`) with the colour bar at its right."""
    bar = depth_colorbar(min(image.shape[0], 320), max_depth)
    column = np.full((image.shape[0], bar.shape[1], 3), 255, np.uint8)
    column[: bar.shape[0]] = bar
    return np.concatenate([image, column], axis=1)


def class_legend(classes: Iterable[int], width: int, unlabelled: str | None = None) -> np.ndarray:
    """Swatches in the ScanNet palette and class names, wrapped into rows ``width`` px wide;
    ``unlabelled``: also a black swatch with this text (pictures that draw ignore as black)."""
    from sim.classes import CLASS_NAMES, PALETTE

    items = [(tuple(int(v) for v in PALETTE[c]), CLASS_NAMES[c]) for c in classes]
    if unlabelled:
        items.append(((0, 0, 0), unlabelled))
    f = font(12)
    probe = ImageDraw.Draw(Image.new("RGB", (1, 1)))
    rows, x, row = [[]], 4, 0
    for colour, name in items:
        w = 18 + int(probe.textlength(name, font=f)) + 12
        if x + w > width and rows[row]:
            rows.append([])
            row, x = row + 1, 4
        rows[row].append((x, colour, name))
        x += w
    canvas = Image.new("RGB", (width, 18 * len(rows) + 6), (255, 255, 255))
    draw = ImageDraw.Draw(canvas)
    for r, items_in_row in enumerate(rows):
        y = 4 + 18 * r
        for x, colour, name in items_in_row:
            draw.rectangle([x, y + 1, x + 12, y + 13], fill=colour, outline=(60, 60, 60))
            draw.text((x + 17, y), name, fill=(0, 0, 0), font=f)
    return np.asarray(canvas)


def stack(images: Sequence[np.ndarray]) -> np.ndarray:
    """Images one below the other on white, left-aligned."""
    width = max(im.shape[1] for im in images)
    return np.concatenate(
        [np.pad(im, ((0, 0), (0, width - im.shape[1]), (0, 0)), constant_values=255) for im in images]
    )


def _tick_step(extent: float) -> float:
    """The smallest of 0.5, 1, 2, 5, 10 m giving at most 12 ticks over ``extent`` metres."""
    return next(s for s in (0.5, 1.0, 2.0, 5.0, 10.0) if extent / s <= 12)


def metric_axes(image: np.ndarray, origin: tuple[float, float], metres_per_px: float) -> np.ndarray:
    """A top-down image framed by axes in metres of the world frame: x along the bottom, y up
    the left. ``origin`` is the world (x, y) of the image's bottom-left corner."""
    h, w = image.shape[:2]
    left, bottom, top, right = 46, 36, 22, 14
    canvas = Image.new("RGB", (left + w + right, top + h + bottom), (255, 255, 255))
    canvas.paste(Image.fromarray(image), (left, top))
    draw = ImageDraw.Draw(canvas)
    draw.rectangle([left - 1, top - 1, left + w, top + h], outline=(0, 0, 0))
    f = font(11)
    x0, y0 = origin
    step = _tick_step(max(w, h) * metres_per_px)
    for k in range(math.ceil(x0 / step), math.floor((x0 + w * metres_per_px) / step) + 1):
        px = left + (k * step - x0) / metres_per_px
        draw.line([(px, top + h), (px, top + h + 5)], fill=(0, 0, 0))
        draw.text((px, top + h + 7), f"{k * step:g}", fill=(0, 0, 0), font=f, anchor="mt")
    for k in range(math.ceil(y0 / step), math.floor((y0 + h * metres_per_px) / step) + 1):
        py = top + h - (k * step - y0) / metres_per_px
        draw.line([(left - 6, py), (left - 1, py)], fill=(0, 0, 0))
        draw.text((left - 8, py), f"{k * step:g}", fill=(0, 0, 0), font=f, anchor="rm")
    draw.text((left + w / 2, top + h + 21), "x (m)", fill=(0, 0, 0), font=f, anchor="mt")
    draw.text((4, 4), "y (m)", fill=(0, 0, 0), font=f)
    return np.asarray(canvas)


def draw_labels(
    img: Image.Image,
    labels: Sequence[tuple[float, float, str]],
    keep_off: Sequence[tuple[float, float, float, float]] = (),
    size: int = 12,
) -> None:
    """Write each (x, y, text) near its point without covering a box of ``keep_off`` (the
    markers), another label or the image's edge: the first free place of eight directions at
    growing distance, on a white box, with a leader line when it had to move away."""
    draw = ImageDraw.Draw(img)
    f = font(size)
    taken = [tuple(b) for b in keep_off]

    def free(box) -> bool:
        inside = box[0] >= 0 and box[1] >= 0 and box[2] <= img.width and box[3] <= img.height
        return inside and not any(
            box[0] < b[2] and b[0] < box[2] and box[1] < b[3] and b[1] < box[3] for b in taken
        )

    for x, y, text in labels:
        w = draw.textlength(text, font=f) + 4
        h = size + 3
        choice = None
        for r in (8, 16, 28, 44, 64):
            for dx, dy in ((r, -h / 2), (-r - w, -h / 2), (-w / 2, -r - h), (-w / 2, r),
                           (r, -r - h), (-r - w, -r - h), (r, r), (-r - w, r)):  # fmt: skip
                box = (x + dx, y + dy, x + dx + w, y + dy + h)
                if free(box):
                    choice = (r, box)
                    break
            if choice:
                break
        if choice is None:  # nowhere free: beside the point, as before
            choice = (8, (x + 8, y - h / 2, x + 8 + w, y + h / 2))
        r, box = choice
        if r > 8:  # a leader from the label to the edge of the point's own marker, not across it
            cx, cy = min(max(x, box[0]), box[2]), min(max(y, box[1]), box[3])
            own = [b for b in keep_off if b[0] <= x <= b[2] and b[1] <= y <= b[3]]
            end = (cx, cy)
            for t in np.linspace(0.0, 1.0, 41):
                ex, ey = cx + (x - cx) * t, cy + (y - cy) * t
                if any(b[0] <= ex <= b[2] and b[1] <= ey <= b[3] for b in own):
                    break
                end = (ex, ey)
            draw.line([(cx, cy), end], fill=(60, 60, 60), width=1)
        draw.rectangle(box, fill=(255, 255, 255), outline=(150, 150, 150))
        draw.text((box[0] + 2, box[1] + 1), text, fill=(0, 0, 0), font=f)
        taken.append(box)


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
            draw.text((x, y), labels[k], fill=(0, 0, 0), font=font(12))
    return np.asarray(sheet)


def write_png(path: Path, rgb: np.ndarray) -> None:
    """Write a uint8 image as PNG, atomically."""
    buf = BytesIO()
    Image.fromarray(rgb).save(buf, format="PNG")
    atomic_write_bytes(path, buf.getvalue())
