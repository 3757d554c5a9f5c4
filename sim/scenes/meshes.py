"""Textured mesh primitives for parametric furniture.

A ``Part`` is a triangle mesh with one material and per-vertex texture
coordinates in metres (so texture detail has a physical scale). Primitives
duplicate vertices per face: flat shading and seam-free UVs need it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import trimesh

from sim.textures import Material


@dataclass
class Part:
    """One textured triangle mesh of an object, in the frame it was built in."""

    vertices: np.ndarray  # (N, 3) float64
    faces: np.ndarray  # (M, 3) int64, counter-clockwise seen from outside
    uv: np.ndarray  # (N, 2) float64, metres along the surface
    material: Material

    def transformed(self, matrix: np.ndarray) -> Part:
        v = self.vertices @ matrix[:3, :3].T + matrix[:3, 3]
        return Part(v, self.faces, self.uv, self.material)

    def to_trimesh(self) -> trimesh.Trimesh:
        return trimesh.Trimesh(self.vertices, self.faces, process=False)


def pose_matrix(x: float, y: float, z: float, yaw: float) -> np.ndarray:
    """4x4 transform: rotation ``yaw`` about z, then translation."""
    c, s = np.cos(yaw), np.sin(yaw)
    m = np.eye(4)
    m[:2, :2] = [[c, -s], [s, c]]
    m[:3, 3] = (x, y, z)
    return m


_BOX_FACES = (
    # (axis, sign): the face whose outward normal is sign * e_axis
    (0, 1),
    (0, -1),
    (1, 1),
    (1, -1),
    (2, 1),
    (2, -1),
)


def box(material: Material, size, center=(0.0, 0.0, 0.0), yaw: float = 0.0, faces=None) -> Part:
    """Axis-aligned box (rotated by ``yaw`` about its centre's z axis).

    ``faces`` optionally limits the box to some of its six faces, given as
    ``(axis, sign)`` pairs (e.g. leave out faces hidden against a wall).
    """
    half = np.asarray(size, dtype=np.float64) / 2.0
    verts, tris, uvs = [], [], []
    for axis, sign in faces or _BOX_FACES:
        a, b = (axis + 1) % 3, (axis + 2) % 3
        if sign < 0:
            a, b = b, a  # keep counter-clockwise winding seen from outside
        quad = np.zeros((4, 3))
        quad[:, axis] = sign * half[axis]
        quad[:, a] = np.array([-1, 1, 1, -1]) * half[a]
        quad[:, b] = np.array([-1, -1, 1, 1]) * half[b]
        base = len(verts) * 4
        verts.append(quad)
        uvs.append(np.stack([quad[:, a] + half[a], quad[:, b] + half[b]], axis=1))
        tris.append(np.array([[0, 1, 2], [0, 2, 3]]) + base)
    part = Part(np.concatenate(verts), np.concatenate(tris), np.concatenate(uvs), material)
    return part.transformed(pose_matrix(*center, yaw))


def sheet(material: Material, size, center, right, up) -> Part:
    """A flat rectangle that shows one whole texture upright: its texture's u runs along
    ``right`` and v along ``up`` (unit vectors), the front faces ``right x up``.

    Unlike ``box`` faces (texture in metres, tiled), a sheet maps its texture once across
    itself, for surfaces that carry a picture of their own: posters, documents, screens.
    """
    w, h = size
    c, r, u = (np.asarray(x, dtype=np.float64) for x in (center, right, up))
    s = np.array([-1.0, 1.0, 1.0, -1.0])
    t = np.array([-1.0, -1.0, 1.0, 1.0])
    verts = c + (s[:, None] * r * w + t[:, None] * u * h) / 2
    uv = np.stack([(s + 1) / 2, (t + 1) / 2], axis=1) * material.tile  # one repeat: uv / tile in [0, 1]
    return Part(verts, np.array([[0, 1, 2], [0, 2, 3]]), uv, material)


def cylinder(
    material: Material, radius: float, height: float, center=(0.0, 0.0, 0.0), segments: int = 20
) -> Part:
    """Vertical cylinder (axis z) centred at ``center``."""
    t = np.linspace(0.0, 2 * np.pi, segments + 1)
    x, y = radius * np.cos(t), radius * np.sin(t)
    h = height / 2.0
    side_v = np.concatenate(
        [np.stack([x, y, np.full_like(x, -h)], 1), np.stack([x, y, np.full_like(x, h)], 1)]
    )
    side_uv = np.concatenate(
        [
            np.stack([t * radius, np.zeros_like(t)], 1),
            np.stack([t * radius, np.full_like(t, height)], 1),
        ]
    )
    n1 = segments + 1
    i = np.arange(segments)
    side_f = np.concatenate([np.stack([i, i + 1, i + 1 + n1], 1), np.stack([i, i + 1 + n1, i + n1], 1)])
    parts_v, parts_f, parts_uv = [side_v], [side_f], [side_uv]
    offset = len(side_v)
    for sign in (1, -1):
        ring = np.stack([x[:-1], y[:-1], np.full(segments, sign * h)], 1)
        cap_v = np.concatenate([[[0.0, 0.0, sign * h]], ring])
        j = np.arange(segments)
        fan = np.stack([np.zeros(segments, int), 1 + j, 1 + (j + 1) % segments], 1)
        if sign < 0:
            fan = fan[:, [0, 2, 1]]
        parts_v.append(cap_v)
        parts_f.append(fan + offset)
        parts_uv.append(cap_v[:, :2] + radius)
        offset += len(cap_v)
    part = Part(np.concatenate(parts_v), np.concatenate(parts_f), np.concatenate(parts_uv), material)
    return part.transformed(pose_matrix(*center, 0.0))


def wave_panel(
    material: Material,
    width: float,
    height: float,
    depth: float,
    folds: int,
    center=(0.0, 0.0, 0.0),
    columns: int = 48,
) -> Part:
    """A pleated vertical sheet (curtains): a sine-folded surface in the x-z plane, both sides."""
    x = np.linspace(-width / 2, width / 2, columns + 1)
    y = (depth / 2) * np.sin(np.linspace(0, 2 * np.pi * folds, columns + 1))
    s = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(x), np.diff(y)))])
    bottom = np.stack([x, y, np.full_like(x, -height / 2)], 1)
    top = np.stack([x, y, np.full_like(x, height / 2)], 1)
    v = np.concatenate([bottom, top])
    uv = np.concatenate([np.stack([s, np.zeros_like(s)], 1), np.stack([s, np.full_like(s, height)], 1)])
    n1 = columns + 1
    i = np.arange(columns)
    front = np.concatenate([np.stack([i, i + 1, i + 1 + n1], 1), np.stack([i, i + 1 + n1, i + n1], 1)])
    back = front[:, [0, 2, 1]] + len(v)
    part = Part(np.concatenate([v, v]), np.concatenate([front, back]), np.concatenate([uv, uv]), material)
    return part.transformed(pose_matrix(*center, 0.0))


def merge(parts: list[Part]) -> list[Part]:
    """Merge parts that share a material into one mesh each (fewer draw calls)."""
    groups: dict[Material, list[Part]] = {}
    for p in parts:
        groups.setdefault(p.material, []).append(p)
    merged = []
    for material, group in groups.items():
        offsets = np.cumsum([0] + [len(p.vertices) for p in group[:-1]])
        merged.append(
            Part(
                np.concatenate([p.vertices for p in group]),
                np.concatenate([p.faces + o for p, o in zip(group, offsets, strict=True)]),
                np.concatenate([p.uv for p in group]),
                material,
            )
        )
    return merged
