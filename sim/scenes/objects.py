"""Scene objects: one instance of a class, its pose and parameters, and its meshes.

An object is stored as parameters (size, style numbers, materials), never as
meshes: ``build_parts`` turns the parameters into textured meshes
deterministically, so a scene's JSON is small and regenerates byte-identically.

Object frame: origin at the centre of the footprint at the object's base,
x along the width, y along the depth with +y the object's front, z up.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import shapely
from shapely.geometry import Point, Polygon

from sim.classes import IGNORE, class_index
from sim.scenes.meshes import Part, box, cylinder, merge, pose_matrix, sheet, wave_panel
from sim.sensitive import TEXT_KINDS
from sim.textures import Material

#: how an object is held up
MOUNTS = ("floor", "wall", "object", "structure")


@dataclass
class SceneObject:
    """One object instance of a scene.

    kind: builder name (``"chair"``, ``"round_table"``, ``"wall"``, ...).
    category: ScanNet class name, or ``None`` for surfaces outside the taxonomy.
    instance_id: unique positive id within the scene.
    room: index of the room it belongs to (-1 for apartment-wide structure).
    position: (x, y, z) of the object frame's origin in the world.
    yaw: rotation about z, radians.
    size: (width, depth, height) of the object's bounding box in its own frame.
    mount: one of ``MOUNTS``; ``support`` names the instance it stands on for "object".
    params: style parameters of the builder (JSON scalars and lists).
    materials: role -> Material.
    """

    kind: str
    category: str | None
    instance_id: int
    room: int
    position: tuple[float, float, float]
    yaw: float
    size: tuple[float, float, float]
    mount: str
    params: dict[str, Any] = field(default_factory=dict)
    materials: dict[str, Material] = field(default_factory=dict)
    support: int | None = None

    @property
    def class_id(self) -> int:
        """ScanNet 20-class index, or 255 (ignore) for untaxonomised surfaces."""
        return IGNORE if self.category is None else class_index(self.category)

    @property
    def matrix(self) -> np.ndarray:
        return pose_matrix(*self.position, self.yaw)

    def footprint(self, grow: float = 0.0) -> Polygon:
        """Oriented bounding rectangle on the floor plane, optionally grown by ``grow``."""
        w, d = self.size[0] / 2 + grow, self.size[1] / 2 + grow
        corners = np.array([[-w, -d], [w, -d], [w, d], [-w, d]])
        c, s = np.cos(self.yaw), np.sin(self.yaw)
        xy = corners @ np.array([[c, s], [-s, c]]) + np.asarray(self.position[:2])
        return Polygon(xy)

    @property
    def round(self) -> bool:
        """Round in plan (round tables): it collides and blocks as its circle, not its box."""
        return bool(self.params.get("round", False))

    def outline(self, grow: float = 0.0) -> Polygon:
        """The floor-plane shape the object blocks: its circle if round, else its footprint
        rectangle (placement keeps using the rectangle, a conservative cover)."""
        if self.round:
            return Point(self.position[:2]).buffer(self.size[0] / 2 + grow, 32)
        return self.footprint(grow)

    @property
    def z_range(self) -> tuple[float, float]:
        return (self.position[2], self.position[2] + self.size[2])

    def parts(self) -> list[Part]:
        """Textured meshes in world coordinates."""
        local = BUILDERS[self.kind](self)
        m = self.matrix
        return [p.transformed(m) for p in merge(local)]

    def text_face(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, tuple[float, float]] | None:
        """The sheet of private text this object shows, in world coordinates: ``(centre,
        right, up, (width, height))`` with the sheet's front facing ``right x up``; ``None`` for
        objects without one."""
        local = _text_sheet(self)
        if local is None:
            return None
        centre, right, up, size = local
        m = self.matrix
        return m[:3, :3] @ centre + m[:3, 3], m[:3, :3] @ right, m[:3, :3] @ up, size

    def colliders(self) -> list[tuple[np.ndarray, np.ndarray, float]]:
        """Collision boxes ``(centre, half_size, yaw)`` in world coordinates.

        Furniture collides as its bounding box: the base is taller than any gap
        under a table, so the box is what it would hit (a round object's box is the
        cylinder's; ``World`` makes it a cylinder). Walls collide per segment.
        """
        if self.kind == "wall":
            m = self.matrix
            return [(m[:3, :3] @ c + m[:3, 3], s / 2, self.yaw) for c, s in _wall_pieces(self)]
        if self.mount == "floor" or self.kind == "curtain":
            c = np.array([*self.position[:2], self.position[2] + self.size[2] / 2])
            return [(c, np.asarray(self.size) / 2, self.yaw)]
        return []

    def to_json(self) -> dict:
        return {
            "kind": self.kind,
            "category": self.category,
            "instance_id": self.instance_id,
            "room": self.room,
            "position": list(self.position),
            "yaw": self.yaw,
            "size": list(self.size),
            "mount": self.mount,
            "support": self.support,
            "params": self.params,
            "materials": {k: m.to_json() for k, m in self.materials.items()},
        }

    @classmethod
    def from_json(cls, d: dict) -> SceneObject:
        return cls(
            kind=d["kind"],
            category=d["category"],
            instance_id=int(d["instance_id"]),
            room=int(d["room"]),
            position=tuple(d["position"]),
            yaw=float(d["yaw"]),
            size=tuple(d["size"]),
            mount=d["mount"],
            support=d["support"],
            params=d["params"],
            materials={k: Material.from_json(m) for k, m in d["materials"].items()},
        )


def footprints_overlap(a: SceneObject, b: SceneObject, tol: float = 1e-3) -> bool:
    """True when the bounding boxes of two objects intersect by more than ``tol``."""
    za, zb = a.z_range, b.z_range
    if min(za[1], zb[1]) - max(za[0], zb[0]) <= tol:
        return False
    inter = shapely.intersection(a.footprint(-tol), b.footprint(-tol))
    return inter.area > tol * tol


# --------------------------------------------------------------------------- builders
# Each builder returns parts in the object frame from ``obj.size``/``params``/``materials``.


def _legs(mat: Material, w: float, d: float, h: float, t: float, round_: bool, inset: float) -> list[Part]:
    out = []
    for sx in (-1, 1):
        for sy in (-1, 1):
            c = (sx * (w / 2 - inset - t / 2), sy * (d / 2 - inset - t / 2), h / 2)
            out.append(cylinder(mat, t / 2, h, c, 12) if round_ else box(mat, (t, t, h), c))
    return out


def build_chair(o: SceneObject) -> list[Part]:
    w, d, h = o.size
    p, m = o.params, o.materials
    seat_h, seat_t, leg_t = p["seat_height"], 0.05, p["leg"]
    parts = _legs(m["frame"], w, d, seat_h - seat_t, leg_t, p["round_legs"], 0.01)
    parts.append(box(m["seat"], (w, d, seat_t), (0, 0, seat_h - seat_t / 2)))
    back_t = 0.04
    parts.append(box(m["seat"], (w, back_t, h - seat_h), (0, -d / 2 + back_t / 2, (seat_h + h) / 2)))
    if p["arms"]:
        for sx in (-1, 1):
            parts.append(box(m["frame"], (0.04, d * 0.8, 0.04), (sx * (w / 2 - 0.02), 0, seat_h + 0.2)))
            parts.append(box(m["frame"], (0.04, 0.04, 0.2), (sx * (w / 2 - 0.02), d * 0.35, seat_h + 0.1)))
    return parts


def build_sofa(o: SceneObject) -> list[Part]:
    w, d, h = o.size
    p, m = o.params, o.materials
    seat_h, arm_w, back_d = p["seat_height"], p["arm"], 0.2
    parts = [box(m["fabric"], (w, d - back_d, seat_h - 0.1), (0, back_d / 2, (seat_h - 0.1) / 2 + 0.1))]
    parts.append(box(m["fabric"], (w, back_d, h - 0.1), (0, -d / 2 + back_d / 2, (h - 0.1) / 2 + 0.1)))
    for sx in (-1, 1):
        parts.append(
            box(
                m["fabric"],
                (arm_w, d - back_d, p["arm_height"] - 0.1),
                (sx * (w / 2 - arm_w / 2), back_d / 2, (p["arm_height"] - 0.1) / 2 + 0.1),
            )
        )
    n = int(p["cushions"])
    cw = (w - 2 * arm_w) / n
    for i in range(n):
        cx = -w / 2 + arm_w + cw * (i + 0.5)
        parts.append(box(m["cushion"], (cw - 0.02, d - back_d - 0.05, 0.1), (cx, back_d / 2, seat_h + 0.05)))
    parts += _legs(m["legs"], w, d, 0.1, 0.05, False, 0.03)
    return parts


def build_table(o: SceneObject) -> list[Part]:
    w, d, h = o.size
    p, m = o.params, o.materials
    top_t = p["top"]
    parts: list[Part] = []
    if p["round"]:
        parts.append(cylinder(m["top"], w / 2, top_t, (0, 0, h - top_t / 2), 32))
        parts.append(cylinder(m["legs"], 0.04, h - top_t, (0, 0, (h - top_t) / 2), 12))
        parts.append(cylinder(m["legs"], w / 4, 0.03, (0, 0, 0.015), 24))
    else:
        parts.append(box(m["top"], (w, d, top_t), (0, 0, h - top_t / 2)))
        parts += _legs(m["legs"], w, d, h - top_t, p["leg"], p["round_legs"], 0.04)
        if p["apron"]:
            for sy in (-1, 1):
                parts.append(
                    box(m["legs"], (w - 0.1, 0.02, 0.08), (0, sy * (d / 2 - 0.05), h - top_t - 0.04))
                )
    return parts


def build_desk(o: SceneObject) -> list[Part]:
    w, d, h = o.size
    p, m = o.params, o.materials
    top_t = 0.03
    parts = [box(m["top"], (w, d, top_t), (0, 0, h - top_t / 2))]
    for sx in (-1, 1):
        side_w = p["pedestal"] if (sx > 0 and p["pedestal"] > 0) else 0.03
        parts.append(
            box(
                m["body"],
                (side_w, d - 0.02, h - top_t),
                (sx * (w / 2 - side_w / 2), 0, (h - top_t) / 2),
            )
        )
        if side_w > 0.1:  # drawer fronts with handles
            for k in range(3):
                z = (h - top_t) * (k + 0.5) / 3
                parts.append(box(m["handle"], (0.1, 0.015, 0.015), (sx * (w / 2 - side_w / 2), d / 2, z)))
    parts.append(box(m["body"], (w - 0.06, 0.02, 0.35), (0, -d / 2 + 0.02, h - top_t - 0.2)))
    if p["monitor"]:
        parts.append(box(m["screen"], (0.5, 0.03, 0.32), (0, -d / 4, h + 0.25)))
        parts.append(box(m["handle"], (0.05, 0.05, 0.1), (0, -d / 4, h + 0.05)))
    return parts


def build_bed(o: SceneObject) -> list[Part]:
    w, d, h = o.size
    p, m = o.params, o.materials
    frame_h = 0.3
    parts = [box(m["frame"], (w, d - 0.06, frame_h), (0, 0.03, frame_h / 2))]
    parts.append(box(m["sheet"], (w - 0.06, d - 0.12, p["mattress"]), (0, 0.03, frame_h + p["mattress"] / 2)))
    parts.append(box(m["frame"], (w, 0.06, h), (0, -d / 2 + 0.03, h / 2)))  # headboard
    top = frame_h + p["mattress"]
    n = 2 if w > 1.2 else 1
    for i in range(n):
        x = (i + 0.5) * w / n - w / 2
        parts.append(box(m["pillow"], (w / n - 0.15, 0.35, 0.12), (x, -d / 2 + 0.3, top + 0.06)))
    parts.append(box(m["blanket"], (w - 0.02, d * 0.55, 0.04), (0, d * 0.2, top + 0.02)))
    return parts


def build_cabinet(o: SceneObject) -> list[Part]:
    w, d, h = o.size
    p, m = o.params, o.materials
    parts = [box(m["body"], (w, d - 0.02, h - 0.08), (0, -0.01, (h - 0.08) / 2 + 0.08))]
    parts.append(box(m["handle"], (w - 0.04, d - 0.06, 0.08), (0, -0.03, 0.04)))  # plinth
    n = int(p["doors"])
    dw = w / n
    for i in range(n):
        cx = -w / 2 + dw * (i + 0.5)
        parts.append(box(m["door"], (dw - 0.01, 0.02, h - 0.1), (cx, d / 2 - 0.01, (h - 0.1) / 2 + 0.09)))
        hx = cx + (dw / 2 - 0.06) * (1 if i % 2 == 0 else -1)
        parts.append(box(m["handle"], (0.02, 0.02, 0.12), (hx, d / 2 + 0.01, h * 0.6)))
    return parts


def build_bookshelf(o: SceneObject) -> list[Part]:
    w, d, h = o.size
    p, m = o.params, o.materials
    t = 0.025
    parts = [box(m["frame"], (t, d, h), (sx * (w / 2 - t / 2), 0, h / 2)) for sx in (-1, 1)]
    parts.append(box(m["frame"], (w, 0.01, h), (0, -d / 2 + 0.005, h / 2)))
    n = int(p["shelves"])
    gap = (h - t) / n
    for i in range(n + 1):
        parts.append(box(m["frame"], (w - 2 * t, d - 0.01, t), (0, 0.005, i * gap + t / 2)))
    for i in range(n):
        if p["filled"][i]:
            bh = gap - t - 0.04
            parts.append(
                box(
                    m["books"],
                    (w - 2 * t - 0.02, d * 0.7, bh),
                    (0, -d * 0.1, i * gap + t + bh / 2),
                    faces=((1, 1), (2, 1)),
                )
            )
    return parts


def build_counter(o: SceneObject) -> list[Part]:
    w, d, h = o.size
    m = o.materials
    top_t = 0.04
    parts = [box(m["top"], (w, d, top_t), (0, 0, h - top_t / 2))]
    parts.append(box(m["body"], (w, d - 0.05, h - top_t - 0.1), (0, -0.025, (h - top_t - 0.1) / 2 + 0.1)))
    parts.append(box(m["handle"], (w, d - 0.1, 0.1), (0, -0.05, 0.05)))
    n = max(1, int(round(w / 0.6)))
    for i in range(n):
        cx = -w / 2 + w * (i + 0.5) / n
        parts.append(
            box(
                m["door"],
                (w / n - 0.01, 0.02, h - top_t - 0.14),
                (cx, d / 2 - 0.035, (h - top_t) / 2 + 0.05),
            )
        )
        parts.append(box(m["handle"], (0.12, 0.02, 0.02), (cx, d / 2 - 0.015, h - top_t - 0.08)))
    return parts


def build_refrigerator(o: SceneObject) -> list[Part]:
    w, d, h = o.size
    m = o.materials
    split = o.params["split"]
    parts = [box(m["body"], (w, d - 0.03, h), (0, -0.015, h / 2))]
    parts.append(box(m["body"], (w - 0.01, 0.03, h * split - 0.01), (0, d / 2 - 0.015, h * split / 2)))
    parts.append(
        box(
            m["body"],
            (w - 0.01, 0.03, h * (1 - split) - 0.01),
            (0, d / 2 - 0.015, h * (1 + split) / 2),
        )
    )
    for z0, z1 in ((0.1, split - 0.05), (split + 0.05, 0.95)):
        parts.append(
            box(
                m["handle"],
                (0.03, 0.04, h * (z1 - z0)),
                (w / 2 - 0.08, d / 2 + 0.02, h * (z0 + z1) / 2),
            )
        )
    return parts


def build_toilet(o: SceneObject) -> list[Part]:
    w, d, h = o.size
    m = o.materials
    tank_d = 0.2
    parts = [box(m["ceramic"], (w, tank_d, h - 0.38), (0, -d / 2 + tank_d / 2, 0.38 + (h - 0.38) / 2))]
    parts.append(box(m["ceramic"], (w * 0.6, d - tank_d, 0.3), (0, tank_d / 2, 0.15)))
    parts.append(cylinder(m["ceramic"], w / 2, 0.1, (0, tank_d / 2 + 0.03, 0.35), 24))
    parts.append(cylinder(m["seat"], w / 2 - 0.02, 0.02, (0, tank_d / 2 + 0.03, 0.41), 24))
    return parts


def build_sink(o: SceneObject) -> list[Part]:
    w, d, h = o.size
    m = o.materials
    parts = [box(m["body"], (w, d - 0.02, h - 0.05), (0, -0.01, (h - 0.05) / 2))]
    rim = 0.04
    parts.append(box(m["ceramic"], (w, rim, 0.05), (0, d / 2 - rim / 2, h - 0.025)))
    parts.append(box(m["ceramic"], (w, rim, 0.05), (0, -d / 2 + rim / 2, h - 0.025)))
    for sx in (-1, 1):
        parts.append(box(m["ceramic"], (rim, d - 2 * rim, 0.05), (sx * (w / 2 - rim / 2), 0, h - 0.025)))
    parts.append(box(m["basin"], (w - 2 * rim, d - 2 * rim, 0.01), (0, 0, h - 0.045)))
    parts.append(box(m["tap"], (0.04, 0.12, 0.04), (0, -d / 2 + 0.1, h + 0.12)))
    parts.append(cylinder(m["tap"], 0.015, 0.12, (0, -d / 2 + 0.05, h + 0.06), 10))
    return parts


def build_bathtub(o: SceneObject) -> list[Part]:
    w, d, h = o.size
    m = o.materials
    t = 0.07
    parts = [box(m["ceramic"], (w, d, 0.06), (0, 0, 0.03))]
    for sy in (-1, 1):
        parts.append(box(m["ceramic"], (w, t, h), (0, sy * (d / 2 - t / 2), h / 2)))
    for sx in (-1, 1):
        parts.append(box(m["ceramic"], (t, d - 2 * t, h), (sx * (w / 2 - t / 2), 0, h / 2)))
    parts.append(box(m["inner"], (w - 2 * t, d - 2 * t, 0.01), (0, 0, 0.065)))
    return parts


def build_curtain(o: SceneObject) -> list[Part]:
    w, d, h = o.size
    p, m = o.params, o.materials
    parts = [wave_panel(m["fabric"], w, h - 0.03, d * 0.8, int(p["folds"]), (0, 0, (h - 0.03) / 2))]
    parts.append(cylinder(m["rod"], 0.015, 0.02, (0, 0, h - 0.01), 8))
    parts.append(box(m["rod"], (w, 0.03, 0.03), (0, -d / 2 + 0.015, h - 0.015)))
    return parts


# --------------------------------------------------------------------------- private text
# Where each text-carrying builder puts its sheet, as (centre, right, up, size) in the object
# frame; read from the object's front (+y), so "right" is -x. One definition for the builder
# and for ``SceneObject.text_face`` (the audit's close views aim at it).
_READ_RIGHT = (-1.0, 0.0, 0.0)
MONITOR_HOUSING = 0.03  # depth of a monitor's screen housing (m)
MONITOR_BACK = 0.04  # from the back of a monitor's footprint to its housing: room for the neck


def _text_sheet(o: SceneObject):
    face = o.materials.get("face")
    if face is None or face.kind not in TEXT_KINDS:
        return None
    w, d, h = o.size
    if o.kind == "picture":  # a poster: the framed panel's face
        f = o.params["frame"]
        return np.array([0.0, 0.0, h / 2]), _READ_RIGHT, (0.0, 0.0, 1.0), (w - 2 * f, h - 2 * f)
    if o.kind == "sheet":  # lying on a table, its top read from the front edge
        return np.array([0.0, 0.0, h]), _READ_RIGHT, (0.0, -1.0, 0.0), (w, d)
    if o.kind == "monitor":
        p = o.params
        y = -d / 2 + MONITOR_BACK + MONITOR_HOUSING + 0.001  # just in front of the housing
        centre = np.array([0.0, y, p["stand"] + p["bezel"] + p["screen_h"] / 2])
        return centre, _READ_RIGHT, (0.0, 0.0, 1.0), (p["screen_w"], p["screen_h"])
    raise ValueError(f"{o.kind} #{o.instance_id} has a text face but no sheet geometry")


def build_sheet(o: SceneObject) -> list[Part]:
    """Documents, ID cards and passport pages: a thin card on its support, text face up."""
    w, d, h = o.size
    centre, right, up, size = _text_sheet(o)
    edges = ((0, 1), (0, -1), (1, 1), (1, -1), (2, -1))  # the top is the sheet
    return [
        box(o.materials["edge"], (w, d, h), (0, 0, h / 2), faces=edges),
        sheet(o.materials["face"], size, centre, right, up),
    ]


def build_monitor(o: SceneObject) -> list[Part]:
    """A monitor on a stand near the back of its footprint, screen (a chat window) to the front."""
    w, d, h = o.size
    p, m = o.params, o.materials
    housing_y = -d / 2 + MONITOR_BACK + MONITOR_HOUSING / 2
    housing_h = p["screen_h"] + 2 * p["bezel"]
    parts = [
        box(m["body"], (min(w, 0.25), d, 0.015), (0, 0, 0.0075)),
        box(m["body"], (0.05, 0.03, p["stand"]), (0, -d / 2 + MONITOR_BACK - 0.015, p["stand"] / 2)),
        box(m["body"], (w, MONITOR_HOUSING, housing_h), (0, housing_y, p["stand"] + housing_h / 2)),
    ]
    centre, right, up, size = _text_sheet(o)
    return parts + [sheet(m["face"], size, centre, right, up)]


def build_wall_panel(o: SceneObject) -> list[Part]:
    """Pictures, posters and windows: a framed flat panel on a wall (front +y)."""
    w, d, h = o.size
    p, m = o.params, o.materials
    f = p["frame"]
    if (text := _text_sheet(o)) is not None:
        parts = [sheet(m["face"], text[3], *text[:3])]
    else:
        parts = [box(m["face"], (w - 2 * f, d * 0.5, h - 2 * f), (0, -d * 0.25, h / 2), faces=((1, 1),))]
    for sz in (-1, 1):
        parts.append(box(m["frame"], (w, d, f), (0, 0, h / 2 + sz * (h / 2 - f / 2))))
    for sx in (-1, 1):
        parts.append(box(m["frame"], (f, d, h - 2 * f), (sx * (w / 2 - f / 2), 0, h / 2)))
    for i in range(1, int(p.get("mullions_x", 0)) + 1):  # window glazing bars
        x = -w / 2 + w * i / (p["mullions_x"] + 1)
        parts.append(box(m["frame"], (0.03, d * 0.6, h - 2 * f), (x, -d * 0.2, h / 2)))
    for i in range(1, int(p.get("mullions_z", 0)) + 1):
        z = h * i / (p["mullions_z"] + 1)
        parts.append(box(m["frame"], (w - 2 * f, d * 0.6, 0.03), (0, -d * 0.2, z)))
    if p.get("sill"):
        parts.append(box(m["frame"], (w + 0.1, d + 0.1, 0.03), (0, 0.05, -0.015)))
    return parts


def build_door_leaf(o: SceneObject) -> list[Part]:
    """A closed door leaf, or one opened flat against a wall (front +y)."""
    w, d, h = o.size
    m = o.materials
    parts = [box(m["panel"], (w, d, h), (0, 0, h / 2))]
    for sz in (0.3, 0.7):  # raised panels
        parts.append(box(m["panel"], (w - 0.2, d + 0.01, h * 0.3), (0, 0, h * sz)))
    hx = w / 2 - 0.08
    parts.append(box(m["handle"], (0.12, d + 0.08, 0.025), (hx, 0, 1.0)))
    return parts


def build_door_frame(o: SceneObject) -> list[Part]:
    """Jambs and head around a doorway; the frame's depth spans the wall."""
    w, d, h = o.size
    m = o.materials
    t = 0.06
    parts = [box(m["frame"], (t, d, h), (sx * (w / 2 - t / 2), 0, h / 2)) for sx in (-1, 1)]
    parts.append(box(m["frame"], (w, d, t), (0, 0, h - t / 2)))
    return parts


def build_plant(o: SceneObject) -> list[Part]:
    w, d, h = o.size
    m = o.materials
    pot_h = min(0.4, h * 0.35)
    parts = [cylinder(m["pot"], w * 0.35, pot_h, (0, 0, pot_h / 2), 16)]
    parts.append(cylinder(m["leaves"], w / 2, h - pot_h, (0, 0, pot_h + (h - pot_h) / 2), 7))
    return parts


def build_lamp(o: SceneObject) -> list[Part]:
    w, d, h = o.size
    m = o.materials
    return [
        cylinder(m["base"], w * 0.35, 0.03, (0, 0, 0.015), 16),
        cylinder(m["base"], 0.015, h - 0.3, (0, 0, (h - 0.3) / 2), 8),
        cylinder(m["shade"], w / 2, 0.3, (0, 0, h - 0.15), 16),
    ]


def build_block(o: SceneObject) -> list[Part]:
    """Boxes, stools, bins, radiators: a box with a lid line."""
    w, d, h = o.size
    m = o.materials
    if o.params.get("round"):
        return [
            cylinder(m["body"], w / 2, h, (0, 0, h / 2), 20),
            cylinder(m["lid"], w / 2 + 0.005, 0.02, (0, 0, h - 0.01), 20),
        ]
    return [
        box(m["body"], (w, d, h - 0.02), (0, 0, (h - 0.02) / 2)),
        box(m["lid"], (w + 0.01, d + 0.01, 0.02), (0, 0, h - 0.01)),
    ]


def build_slab(o: SceneObject) -> list[Part]:
    """Floors and ceilings: a horizontal box whose top (floor) or bottom (ceiling) is the surface."""
    return [box(o.materials["surface"], o.size, (0, 0, o.size[2] / 2))]


def _wall_pieces(o: SceneObject) -> list[tuple[np.ndarray, np.ndarray]]:
    """Boxes of a wall line around its openings, as (local centre, full size)."""
    length, t, h = o.size
    spans = []  # (x0, x1, z0, z1) along the wall's local x
    x = -length / 2
    for off, width, top in sorted(o.params["openings"]):
        a, b = -length / 2 + off - width / 2, -length / 2 + off + width / 2
        spans.append((x, a, 0.0, h))
        spans.append((a, b, top, h))
        x = b
    spans.append((x, length / 2, 0.0, h))
    return [
        (np.array([(x0 + x1) / 2, 0.0, (z0 + z1) / 2]), np.array([x1 - x0, t, z1 - z0]))
        for x0, x1, z0, z1 in spans
        if x1 - x0 > 1e-6 and z1 - z0 > 1e-6
    ]


def build_wall(o: SceneObject) -> list[Part]:
    return [box(o.materials["paint"], size, centre) for centre, size in _wall_pieces(o)]


BUILDERS = {
    "chair": build_chair,
    "sofa": build_sofa,
    "table": build_table,
    "desk": build_desk,
    "bed": build_bed,
    "cabinet": build_cabinet,
    "bookshelf": build_bookshelf,
    "counter": build_counter,
    "refrigerator": build_refrigerator,
    "toilet": build_toilet,
    "sink": build_sink,
    "bathtub": build_bathtub,
    "curtain": build_curtain,
    "picture": build_wall_panel,
    "sheet": build_sheet,
    "monitor": build_monitor,
    "window": build_wall_panel,
    "door": build_door_leaf,
    "door_frame": build_door_frame,
    "plant": build_plant,
    "lamp": build_lamp,
    "block": build_block,
    "floor": build_slab,
    "ceiling": build_slab,
    "wall": build_wall,
}
