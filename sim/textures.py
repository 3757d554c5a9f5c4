"""Procedural surface textures with fine detail.

Fine detail (wood grain, fabric weave, tile joints, printed patterns) is what a
model trained on high-resolution RGB leans on and what a 16x12 sensor integrates
away, so every surface gets some. Each texture is a pure function of a
``Material`` (kind, base colour, seed): scenes store materials, not images.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from sim.config import require
from sim.sensitive import TEXT_KINDS, text_texture

TEXTURE_KINDS = (
    "paint",
    "wood",
    "fabric",
    "tiles",
    "carpet",
    "stone",
    "metal",
    "ceramic",
    "pattern",
    "glass",
    "books",
    "plastic",
    *TEXT_KINDS,
)
TEXTURE_SIZE = 128


@dataclass(frozen=True)
class Material:
    """Appearance of a surface.

    kind: texture family, one of ``TEXTURE_KINDS``.
    color: base colour, linear RGB in [0, 1].
    seed: seed of the texture's own generator (drawn from the scene's generator).
    tile: metres covered by one texture repeat (physical scale of the detail).
    """

    kind: str
    color: tuple[float, float, float]
    seed: int
    tile: float = 0.5

    def __post_init__(self) -> None:
        require(self.kind in TEXTURE_KINDS, "material.kind", f"{self.kind!r} not in {TEXTURE_KINDS}")
        require(
            len(self.color) == 3 and all(0.0 <= c <= 1.0 for c in self.color),
            "material.color",
            f"must be 3 values in [0, 1], got {self.color}",
        )
        require(self.tile > 0, "material.tile", f"must be > 0, got {self.tile}")

    def to_json(self) -> dict:
        return {"kind": self.kind, "color": list(self.color), "seed": self.seed, "tile": self.tile}

    @classmethod
    def from_json(cls, d: dict) -> Material:
        return cls(d["kind"], tuple(d["color"]), int(d["seed"]), float(d["tile"]))


def emission(material: Material) -> float:
    """Self-illumination of a surface: glass shows the bright outdoors, a screen glows, the rest
    reflects only."""
    return {"glass": 0.6, "chat": 0.5}.get(material.kind, 0.0)


def texture_image(material: Material) -> np.ndarray:
    """The material's texture, uint8 (TEXTURE_SIZE, TEXTURE_SIZE, 3), tileable (text kinds:
    one whole sheet, ``sim.sensitive.text_texture``)."""
    return _texture(material.kind, material.color, material.seed).copy()


@lru_cache(maxsize=4096)
def _texture(kind: str, color: tuple[float, float, float], seed: int) -> np.ndarray:
    if kind in TEXT_KINDS:
        return text_texture(kind, color, seed)
    rng = np.random.default_rng(seed)
    n = TEXTURE_SIZE
    v, u = np.mgrid[0:n, 0:n].astype(np.float64) / n  # periodic coordinates in [0, 1)
    base = np.asarray(color, dtype=np.float64)
    shade = _PATTERNS[kind](u, v, rng, n)
    if shade.ndim == 2:
        img = base[None, None, :] * shade[..., None]
    else:
        img = shade
    return (np.clip(img, 0.0, 1.0) * 255.0 + 0.5).astype(np.uint8)


def _noise(rng: np.random.Generator, n: int, octaves: int = 4) -> np.ndarray:
    """Tileable value noise in [-1, 1] built from periodic low-frequency grids."""
    out = np.zeros((n, n))
    amp, total = 1.0, 0.0
    for o in range(octaves):
        cells = 4 * 2**o
        grid = rng.uniform(-1, 1, (cells, cells))
        rep = np.kron(grid, np.ones((n // cells, n // cells)))
        # cheap periodic smoothing: average with rolled copies
        k = max(1, n // cells // 2)
        rep = (rep + np.roll(rep, k, 0) + np.roll(rep, k, 1) + np.roll(np.roll(rep, k, 0), k, 1)) / 4
        out += amp * rep
        total += amp
        amp *= 0.5
    return out / total


def _paint(u, v, rng, n):
    return 0.95 + 0.05 * _noise(rng, n)


def _wood(u, v, rng, n):
    rings = rng.integers(6, 14)
    warp = 0.08 * _noise(rng, n, 3)
    grain = np.sin(2 * np.pi * (rings * v + warp * 6 + 0.3 * np.sin(2 * np.pi * u)))
    fine = rng.uniform(-1, 1, (n, 1)) * np.ones((1, n))  # streaks along the grain
    return 0.78 + 0.16 * grain + 0.06 * fine


def _fabric(u, v, rng, n):
    threads = int(rng.integers(24, 48))
    weave = np.sign(np.sin(2 * np.pi * threads * u)) * np.sign(np.sin(2 * np.pi * threads * v))
    return 0.85 + 0.07 * weave + 0.06 * _noise(rng, n)


def _tiles(u, v, rng, n):
    k = int(rng.integers(2, 5))
    cu, cv = (u * k) % 1.0, (v * k) % 1.0
    joint = (np.minimum(cu, 1 - cu) < 0.03) | (np.minimum(cv, 1 - cv) < 0.03)
    jitter = rng.uniform(0.85, 1.05, (k, k))
    tile = jitter[(v * k).astype(int) % k, (u * k).astype(int) % k]
    return np.where(joint, 0.55, tile + 0.03 * _noise(rng, n))


def _carpet(u, v, rng, n):
    return 0.82 + 0.12 * rng.uniform(-1, 1, (n, n)) + 0.06 * _noise(rng, n)


def _stone(u, v, rng, n):
    veins = np.abs(np.sin(8 * np.pi * (u + 0.5 * _noise(rng, n, 3))))
    speck = rng.uniform(-1, 1, (n, n))
    return 0.85 + 0.12 * (veins - 0.5) + 0.06 * speck


def _metal(u, v, rng, n):
    brushed = rng.uniform(-1, 1, (n, 1)) * np.ones((1, n))
    return 0.9 + 0.05 * brushed + 0.05 * np.cos(2 * np.pi * v)


def _ceramic(u, v, rng, n):
    return 0.97 + 0.03 * _noise(rng, n)


def _plastic(u, v, rng, n):
    return 0.92 + 0.04 * _noise(rng, n) + 0.02 * rng.uniform(-1, 1, (n, n))


def _glass(u, v, rng, n):
    # sky-like gradient with soft reflections: bright, bluish, little texture
    return 0.9 + 0.1 * (1 - v) + 0.05 * _noise(rng, n, 2)


def _books(u, v, rng, n):
    """Vertical book spines of random colours, heights and widths."""
    img = np.empty((n, n, 3))
    img[:] = 0.15
    x = 0
    while x < n:
        w = int(rng.integers(4, 12))
        h = rng.uniform(0.6, 1.0)
        col = rng.uniform(0.1, 0.9, 3)
        top = int(n * (1 - h))
        img[top:, x : x + w - 1] = col
        img[top + n // 8 : top + n // 8 + 2, x : x + w - 1] *= 0.5  # a band on the spine
        x += w
    return img


def _pattern(u, v, rng, n):
    """Printed artwork: random stripes, blobs and gradients in several colours."""
    img = np.empty((n, n, 3))
    img[:] = rng.uniform(0.2, 1.0, 3)
    for _ in range(int(rng.integers(3, 8))):
        col = rng.uniform(0.0, 1.0, 3)
        shape = rng.integers(3)
        if shape == 0:
            cx, cy, r = rng.uniform(0, 1, 2).tolist() + [rng.uniform(0.05, 0.3)]
            mask = (u - cx) ** 2 + (v - cy) ** 2 < r**2
        elif shape == 1:
            f, ph = rng.integers(2, 10), rng.uniform(0, 1)
            mask = np.sin(2 * np.pi * (f * (u if rng.random() < 0.5 else v) + ph)) > 0.6
        else:
            x0, y0 = rng.uniform(0, 0.7, 2)
            w, h = rng.uniform(0.1, 0.4, 2)
            mask = (u > x0) & (u < x0 + w) & (v > y0) & (v < y0 + h)
        img[mask] = col
    return img


_PATTERNS = {
    "paint": _paint,
    "wood": _wood,
    "fabric": _fabric,
    "tiles": _tiles,
    "carpet": _carpet,
    "stone": _stone,
    "metal": _metal,
    "ceramic": _ceramic,
    "pattern": _pattern,
    "glass": _glass,
    "books": _books,
    "plastic": _plastic,
}
