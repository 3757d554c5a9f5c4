"""Exports of a scene's ground truth: labelled PLY mesh and top-down class map."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import numpy as np
import trimesh
from PIL import Image, ImageDraw

from sim.classes import CLASS_NAMES, IGNORE, PALETTE, colorize
from sim.scenes.scene import Scene


def atomic_write_bytes(path: Path, data: bytes) -> None:
    """Write to a temporary file beside ``path`` then rename: never a half-written file."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes 0600; give the file the usual mode
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _solid_boxes(scene: Scene) -> list[tuple[int, np.ndarray, np.ndarray, np.ndarray]]:
    """(instance, centre, half size, rotation) of every solid box: wall pieces and furniture."""
    boxes = []
    for o in scene.objects:
        if o.kind == "wall":
            pieces = o.colliders()
        elif o.mount in ("floor", "wall") and o.kind not in ("curtain",):
            pieces = [
                (np.array([*o.position[:2], o.position[2] + o.size[2] / 2]), np.asarray(o.size) / 2, o.yaw)
            ]
        else:
            continue
        for c, half, yaw in pieces:
            rot = np.array([[np.cos(yaw), -np.sin(yaw), 0], [np.sin(yaw), np.cos(yaw), 0], [0, 0, 1]])
            boxes.append((o.instance_id, np.asarray(c), np.asarray(half), rot))
    return boxes


def _hidden_faces(scene: Scene, instance: int, part, boxes, eps: float = 0.01) -> np.ndarray:
    """Faces no camera can see: just in front of them lies the floor's underside or
    another object's solid body (a cabinet's back against a wall, a bottom on the floor)."""
    tri = part.vertices[part.faces]
    normal = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    normal /= np.maximum(np.linalg.norm(normal, axis=1, keepdims=True), 1e-12)
    probe = tri.mean(1) + eps * normal
    hidden = probe[:, 2] < 0.0
    for inst, c, half, rot in boxes:
        if inst == instance:
            continue
        local = (probe - c) @ rot
        hidden |= np.all(np.abs(local) < half, axis=1)
    return hidden


def labelled_mesh(scene: Scene, max_edge: float = 0.1) -> trimesh.Trimesh:
    """The ground-truth mesh with per-vertex ``label`` (0..19, 255) and ``instance``.

    Like a ScanNet reconstruction it holds only surfaces a camera can see: the
    ceiling and faces hidden against the floor, walls or other furniture are
    left out (they would count as never-observed vertices otherwise). Faces are
    subdivided to at most ``max_edge`` so that metrics over vertices (ScanNet's 3D
    protocol) weigh surfaces by area.
    """
    verts, faces, labels, insts = [], [], [], []
    offset = 0
    boxes = _solid_boxes(scene)
    for o, p in scene.parts:
        if o.category is None:
            continue
        keep = ~_hidden_faces(scene, o.instance_id, p, boxes)
        if not keep.any():
            continue
        used, remap = np.unique(p.faces[keep], return_inverse=True)  # drop vertices of hidden faces
        v, f = trimesh.remesh.subdivide_to_size(p.vertices[used], remap.reshape(-1, 3), max_edge=max_edge)
        verts.append(v)
        faces.append(f + offset)
        labels.append(np.full(len(v), o.class_id, dtype=np.uint8))
        insts.append(np.full(len(v), o.instance_id, dtype=np.int32))
        offset += len(v)
    label = np.concatenate(labels)
    mesh = trimesh.Trimesh(np.concatenate(verts), np.concatenate(faces), process=False)
    colors = np.concatenate([colorize(label), np.full((len(label), 1), 255, np.uint8)], axis=1)
    mesh.visual = trimesh.visual.ColorVisuals(mesh, vertex_colors=colors)
    mesh.vertex_attributes["label"] = label.astype(np.uint16)
    mesh.vertex_attributes["instance"] = np.concatenate(insts)
    return mesh


def write_ply(scene: Scene, path: Path, max_edge: float = 0.1) -> None:
    """Labelled ground-truth mesh as binary PLY (x, y, z, red, green, blue, alpha, label, instance)."""
    data = labelled_mesh(scene, max_edge).export(file_type="ply", include_attributes=True)
    atomic_write_bytes(path, data)


def topdown_labels(scene: Scene, resolution: float = 0.02) -> tuple[np.ndarray, tuple[float, float]]:
    """Top-down class map: each cell shows the class of the highest surface under
    the ceiling (floor, furniture, walls); returns (labels[rows, cols], origin xy)."""
    spec = scene.grid(resolution)
    labels = np.full(spec.shape, IGNORE, dtype=np.uint8)
    # painter's algorithm: floors, then objects by top height, then walls on top
    order = sorted(
        (o for o in scene.objects if o.category is not None),
        key=lambda o: (o.kind != "floor", o.kind == "wall" or o.kind == "door_frame", o.z_range[1]),
    )
    for o in order:
        if o.kind == "wall":
            polys = []
            for c, half, yaw in o.colliders():
                from shapely.affinity import rotate
                from shapely.geometry import box as sbox

                polys.append(
                    rotate(
                        sbox(c[0] - half[0], c[1] - half[1], c[0] + half[0], c[1] + half[1]),
                        yaw,
                        use_radians=True,
                    )
                )
            # doorway lintels do not reach the floor: keep the gap visible
            polys = [p for p, (c, half, _) in zip(polys, o.colliders(), strict=True) if c[2] - half[2] < 0.5]
        else:
            polys = [o.outline()]
        labels[spec.rasterize(polys)] = o.class_id
    return labels[::-1], (spec.origin[0], spec.origin[1])


def topdown_png(scene: Scene, path: Path, resolution: float = 0.02) -> None:
    """Top-down ground-truth map in ScanNet colours, on axes in metres, with a legend of the
    classes present."""
    from sim.viz import font, metric_axes

    labels, origin = topdown_labels(scene, resolution)
    img = Image.fromarray(metric_axes(colorize(labels), origin, resolution))
    present = [c for c in range(len(CLASS_NAMES)) if (labels == c).any()]
    legend_w = 150
    canvas = Image.new(
        "RGB", (img.width + legend_w, max(img.height, 16 * len(present) + 30)), (255, 255, 255)
    )
    canvas.paste(img, (0, 0))
    draw = ImageDraw.Draw(canvas)
    for i, c in enumerate(present):
        y = 22 + 16 * i  # level with the top of the map inside its axes
        draw.rectangle(
            [img.width + 6, y, img.width + 18, y + 12],
            fill=tuple(int(v) for v in PALETTE[c]),
            outline=(60, 60, 60),
        )
        draw.text((img.width + 24, y - 1), CLASS_NAMES[c], fill=(0, 0, 0), font=font(12))
    from io import BytesIO

    buf = BytesIO()
    canvas.save(buf, format="PNG")
    atomic_write_bytes(path, buf.getvalue())
