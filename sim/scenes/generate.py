"""Procedural apartments: rooms by binary space partition, doorways along a
spanning tree of the room adjacency, furniture placed per room kind.

Everything is drawn from the one ``numpy.random.Generator`` the caller passes;
the same generator state gives the same scene, byte for byte.
"""

from __future__ import annotations

import math

import numpy as np
from shapely.geometry import box as shapely_box

from sim.scenes import catalog
from sim.scenes.config import DEFAULT_STYLE, SceneConfig
from sim.scenes.navigability import ROBOT_HEIGHT
from sim.scenes.objects import SceneObject, footprints_overlap
from sim.scenes.scene import Doorway, Light, Lighting, Room, Scene, SceneValidationError
from sim.scenes.styles import restyle

ROOM_KINDS = ("living", "bedroom", "kitchen", "bathroom", "office", "dining")


class SceneGenerationError(RuntimeError):
    """No valid scene could be generated; the message gives the last reason."""


def generate(config: SceneConfig, rng: np.random.Generator, seed: int | None = None) -> Scene:
    """Generate a valid scene, retrying with fresh draws up to ``config.max_attempts`` times.

    ``seed`` is only recorded in the scene (``generate_from_seed`` passes it). A style other
    than ``classic`` re-dresses the valid scene with the generator's next draws
    (``sim.scenes.styles.restyle``), so a seed's layout is the same in every style.
    """
    reason = ""
    for _ in range(config.max_attempts):
        try:
            scene = _attempt(config, rng, seed)
            scene.validate()
            return restyle(scene, config.style, rng)
        except SceneValidationError as e:
            reason = str(e)
    raise SceneGenerationError(f"no valid scene in {config.max_attempts} attempts; last reason: {reason}")


def generate_from_seed(config: SceneConfig, seed: int) -> Scene:
    """``generate`` with ``numpy.random.default_rng(seed)``, recording the seed."""
    return generate(config, np.random.default_rng(seed), seed=seed)


#: bumped whenever a seed may give another layout; mission keys carry it, so that a resumed run
#: never keeps a result of an older layout (2: passages as wide as a door may be, which changed
#: 2 of the 644 seeds README's ranges use, 10903 and 3019)
LAYOUT_VERSION = 2


def scene_for_seed(seed: int, style: str = DEFAULT_STYLE) -> Scene:
    """The scene a dataset or experiment seed stands for: 1 to 4 rooms, by seed, in ``style``."""
    return generate_from_seed(SceneConfig(num_rooms=rooms_for_seed(seed), style=style), seed)


def rooms_for_seed(seed: int) -> int:
    """How many rooms ``scene_for_seed(seed)`` has (without generating it)."""
    return 1 + seed % 4


def _r(x: float) -> float:
    return round(float(x), 4)


# ---------------------------------------------------------------------------- layout
def _split_rooms(config: SceneConfig, rng: np.random.Generator) -> list[tuple[float, float, float, float]]:
    n, s = config.num_rooms, config.min_room_side
    area = sum(rng.uniform(*config.room_area) for _ in range(n))
    aspect = rng.uniform(1.0, 1.7)
    w = max(s, round(math.sqrt(area * aspect), 2))
    h = max(s, round(area / w, 2))
    rects = [(0.0, 0.0, w, h)]
    while len(rects) < n:
        rects.sort(key=lambda r: -(r[2] - r[0]) * (r[3] - r[1]))
        for i, (x0, y0, x1, y1) in enumerate(rects):
            along_x = (x1 - x0) >= (y1 - y0)
            lo, hi = (x0, x1) if along_x else (y0, y1)
            if hi - lo >= 2 * s:
                cut = round(
                    float(
                        np.clip(
                            rng.uniform(lo + 0.35 * (hi - lo), lo + 0.65 * (hi - lo)),
                            lo + s,
                            hi - s,
                        )
                    ),
                    2,
                )
                a, b = (
                    ((x0, y0, cut, y1), (cut, y0, x1, y1))
                    if along_x
                    else ((x0, y0, x1, cut), (x0, cut, x1, y1))
                )
                rects[i : i + 1] = [a, b]
                break
        else:
            raise SceneValidationError(f"cannot split the footprint into {n} rooms of side >= {s} m")
    return rects


def _shared_edges(rooms: list[Room], min_len: float):
    """Pairs of rooms sharing a wall with at least ``min_len`` of overlap: (i, j, axis, line, lo, hi)."""
    out = []
    for i, a in enumerate(rooms):
        for j in range(i + 1, len(rooms)):
            b = rooms[j]
            for axis, (la, lb) in (
                (1, (a.x1, b.x0)),
                (1, (a.x0, b.x1)),
                (0, (a.y1, b.y0)),
                (0, (a.y0, b.y1)),
            ):
                if abs(la - lb) > 1e-6:
                    continue
                lo, hi = (
                    (max(a.y0, b.y0), min(a.y1, b.y1)) if axis == 1 else (max(a.x0, b.x0), min(a.x1, b.x1))
                )
                if hi - lo >= min_len:
                    out.append((i, j, axis, la, lo, hi))
    return out


def _doorways(rooms, config, rng) -> list[Doorway]:
    margin = 0.3
    edges = _shared_edges(rooms, config.door_width[1] + 2 * margin)
    order = rng.permutation(len(edges))
    parent = list(range(len(rooms)))

    def find(k):
        while parent[k] != k:
            k = parent[k]
        return k

    doors = []
    for e in order:
        i, j, axis, line, lo, hi = edges[e]
        joined = find(i) != find(j)
        if not joined and rng.random() > 0.2:  # a few loops, as real floor plans have
            continue
        parent[find(i)] = find(j)
        width = _r(rng.uniform(*config.door_width))
        c = _r(rng.uniform(lo + margin + width / 2, hi - margin - width / 2))
        center = (c, line) if axis == 0 else (line, c)
        doors.append(Doorway((_r(center[0]), _r(center[1])), axis, width, (i, j)))
    if len({find(k) for k in range(len(rooms))}) > 1:
        raise SceneValidationError("rooms share no wall long enough for a doorway")
    return doors


def _walls(rooms, doorways, config, height, paint, ids) -> list[SceneObject]:
    """One wall object per wall line: the outer boundary's four sides and every inner line."""
    t = config.wall_thickness
    x0, y0 = min(r.x0 for r in rooms), min(r.y0 for r in rooms)
    x1, y1 = max(r.x1 for r in rooms), max(r.y1 for r in rooms)
    segments: dict[tuple[int, float], list[tuple[float, float]]] = {}
    for r in rooms:  # collect room sides per line, merge collinear overlaps
        for axis, line, lo, hi in (
            (0, r.y0, r.x0, r.x1),
            (0, r.y1, r.x0, r.x1),
            (1, r.x0, r.y0, r.y1),
            (1, r.x1, r.y0, r.y1),
        ):
            segments.setdefault((axis, line), []).append((lo, hi))
    walls = []
    for (axis, line), spans in sorted(segments.items()):
        outer = line in ((y0, y1) if axis == 0 else (x0, x1))
        for lo, hi in _union(spans):
            if outer:  # outer walls run past the corners so that corners close
                lo, hi = lo - t / 2, hi + t / 2
            openings = []
            for d in doorways:
                along = d.center[0] if axis == 0 else d.center[1]
                across = d.center[1] if axis == 0 else d.center[0]
                if d.axis == axis and abs(across - line) < 1e-6 and lo < along < hi:
                    openings.append([_r(along - lo), d.width, config.door_height])
            mid = (lo + hi) / 2
            pos = (_r(mid), _r(line), 0.0) if axis == 0 else (_r(line), _r(mid), 0.0)
            walls.append(
                SceneObject(
                    "wall",
                    "wall",
                    next(ids),
                    -1,
                    pos,
                    0.0 if axis == 0 else _r(math.pi / 2),
                    (_r(hi - lo), t, height),
                    "structure",
                    {"openings": openings},
                    {"paint": paint},
                )
            )
    return walls


def _union(spans):
    spans = sorted(spans)
    out = [list(spans[0])]
    for lo, hi in spans[1:]:
        if lo <= out[-1][1] + 1e-6:
            out[-1][1] = max(out[-1][1], hi)
        else:
            out.append([lo, hi])
    return [tuple(s) for s in out]


# ---------------------------------------------------------------------------- furnishing
class _Placer:
    """Places objects into a room: against walls, free-standing, or hung, collision-free."""

    def __init__(self, scene: Scene, room_index: int, keepout, rng, ids):
        self.scene, self.k, self.rng, self.ids = scene, room_index, rng, ids
        room = scene.rooms[room_index]
        self.interior = room.interior(scene.config.wall_thickness)
        self.keepout = keepout
        x0, y0, x1, y1 = self.interior
        ox0, oy0 = min(r.x0 for r in scene.rooms), min(r.y0 for r in scene.rooms)
        ox1, oy1 = max(r.x1 for r in scene.rooms), max(r.y1 for r in scene.rooms)
        # sides: (start xy, direction, inward normal, length, is exterior)
        self.sides = [
            ((x0, y0), (1, 0), (0, 1), x1 - x0, room.y0 == oy0),
            ((x1, y1), (-1, 0), (0, -1), x1 - x0, room.y1 == oy1),
            ((x1, y0), (0, 1), (-1, 0), y1 - y0, room.x1 == ox1),
            ((x0, y1), (0, -1), (1, 0), y1 - y0, room.x0 == ox0),
        ]

    def _fits(self, o: SceneObject) -> bool:
        if not shapely_box(*self.interior).buffer(1e-4).contains(o.footprint()):
            return False
        if o.z_range[0] < ROBOT_HEIGHT and any(o.footprint().intersects(k) for k in self.keepout):
            return False
        return not any(footprints_overlap(o, p) for p in self.scene.objects if p.mount != "structure")

    def _commit(self, o: SceneObject) -> SceneObject:
        o.instance_id = next(self.ids)
        o.room = self.k
        self.scene.objects.append(o)
        if o.mount == "floor" and not _still_reachable(self.scene):
            self.scene.objects.pop()
            return None
        return o

    def _at(self, o, x, y, z, yaw):
        o.position, o.yaw = (_r(x), _r(y), _r(z)), _r(yaw)
        return o

    def against_wall(
        self,
        o: SceneObject,
        tries: int = 30,
        exterior: bool | None = None,
        z: float = 0.0,
        gap: float = 0.01,
    ) -> SceneObject | None:
        w, d = o.size[0], o.size[1]
        sides = [s for s in self.sides if exterior is None or s[4] == exterior]
        if not sides:
            return None
        for _ in range(tries):
            (sx, sy), (dx, dy), (nx, ny), length, _ = sides[int(self.rng.integers(len(sides)))]
            if length < w + 0.02:
                continue
            a = self.rng.uniform(w / 2 + 0.01, length - w / 2 - 0.01)
            cx = sx + dx * a + nx * (d / 2 + gap)
            cy = sy + dy * a + ny * (d / 2 + gap)
            self._at(o, cx, cy, z, math.atan2(ny, nx) - math.pi / 2)
            if self._fits(o):
                return self._commit(o)
        return None

    def free(self, o: SceneObject, tries: int = 30, margin: float = 0.5) -> SceneObject | None:
        x0, y0, x1, y1 = self.interior
        w, d = o.size[0], o.size[1]
        r = math.hypot(w, d) / 2 + margin
        if x1 - x0 < 2 * r or y1 - y0 < 2 * r:
            return None
        for _ in range(tries):
            yaw = float(self.rng.integers(4)) * math.pi / 2 + self.rng.normal(0, 0.1)
            self._at(o, self.rng.uniform(x0 + r, x1 - r), self.rng.uniform(y0 + r, y1 - r), 0.0, yaw)
            if self._fits(o):
                return self._commit(o)
        return None

    def around(self, table: SceneObject, o: SceneObject) -> SceneObject | None:
        """A chair at one of a table's sides, facing it."""
        w, d = table.size[0], table.size[1]
        for _ in range(12):
            side = int(self.rng.integers(4))
            along = self.rng.uniform(-0.3, 0.3)
            off = o.size[1] / 2 + self.rng.uniform(0.05, 0.2)
            lx, ly, face = [
                (along * w, -d / 2 - off, math.pi / 2),
                (along * w, d / 2 + off, -math.pi / 2),
                (-w / 2 - off, along * d, 0.0),
                (w / 2 + off, along * d, math.pi),
            ][side]
            c, s = math.cos(table.yaw), math.sin(table.yaw)
            x = table.position[0] + c * lx - s * ly
            y = table.position[1] + s * lx + c * ly
            self._at(o, x, y, 0.0, table.yaw + face - math.pi / 2)
            if self._fits(o):
                return self._commit(o)
        return None

    def on(self, support: SceneObject, o: SceneObject, yaw_offset: float = 0.0) -> SceneObject | None:
        """Hang/stand ``o`` on top of ``support`` (centred)."""
        o.mount, o.support = "object", support.instance_id
        self._at(
            o,
            support.position[0],
            support.position[1],
            support.z_range[1] + 0.02,
            support.yaw + yaw_offset,
        )
        return self._commit(o) if self._fits(o) else None

    def on_top(self, support: SceneObject, o: SceneObject, tries: int = 20) -> SceneObject | None:
        """Lay ``o`` somewhere on ``support``'s top, its front towards one of the support's
        sides, clear of what already lies there."""
        o.mount, o.support = "object", support.instance_id
        top = support.outline(-0.02)
        w, d = support.size[0] / 2, support.size[1] / 2
        for _ in range(tries):
            lx, ly = self.rng.uniform(-w, w), self.rng.uniform(-d, d)
            c, s = math.cos(support.yaw), math.sin(support.yaw)
            x, y = support.position[0] + c * lx - s * ly, support.position[1] + s * lx + c * ly
            yaw = support.yaw + float(self.rng.integers(4)) * math.pi / 2 + self.rng.normal(0.0, 0.15)
            self._at(o, x, y, support.z_range[1], yaw)
            if top.contains(o.footprint()) and self._fits(o):
                return self._commit(o)
        return None


def _still_reachable(scene: Scene) -> bool:
    """Rooms stay connected and every object keeps a reachable free cell nearby."""
    try:
        scene.check_reachability()
    except SceneValidationError:
        return False
    return True


def _doorway_keepouts(scene: Scene, room_index: int):
    """Floor in front of doorways and doors stays free, so rooms stay connected."""
    out = []
    for d in scene.doorways:
        if room_index in d.rooms:
            hw, depth = d.width / 2 + 0.25, 1.0
            cx, cy = d.center
            out.append(
                shapely_box(cx - hw, cy - depth, cx + hw, cy + depth)
                if d.axis == 0
                else shapely_box(cx - depth, cy - hw, cx + depth, cy + hw)
            )
    for o in scene.objects:
        if o.kind == "door" and o.room == room_index:
            out.append(o.footprint().buffer(0.9))
    return out


def _hang_wall_items(p: _Placer, rng, wall_h: float, windows: int, pictures: int) -> None:
    for _ in range(windows):
        win = catalog.window(rng)
        sill = _r(rng.uniform(0.8, 1.0))
        if sill + win.size[2] > wall_h - 0.2:
            continue
        placed = p.against_wall(win, exterior=True, z=sill, gap=0.0)
        if placed is not None and rng.random() < 0.6:  # curtains on both sides of it
            for side in (-1, 1):
                cw = _r(rng.uniform(0.25, 0.45))
                cur = catalog.curtain(rng, cw, _r(min(wall_h - 0.05, sill + win.size[2] + 0.25)))
                c, s = math.cos(placed.yaw), math.sin(placed.yaw)
                off = side * (placed.size[0] / 2 + 0.06 + cw / 2)
                back = -placed.size[1] / 2 + cur.size[1] / 2  # back of the curtain on the wall face
                x = placed.position[0] + c * off - s * back
                y = placed.position[1] + s * off + c * back
                p._at(cur, x, y, 0.0, placed.yaw)
                if p._fits(cur):
                    p._commit(cur)
    for _ in range(pictures):
        pic = catalog.picture(rng)
        p.against_wall(pic, z=_r(rng.uniform(1.2, 1.9 - pic.size[2] / 3)), gap=0.0)


def _furnish(scene: Scene, k: int, rng, ids) -> None:
    room = scene.rooms[k]
    p = _Placer(scene, k, _doorway_keepouts(scene, k), rng, ids)
    kind, cfg, wall_h = room.kind, scene.config, scene.wall_height
    n = lambda lo, hi: int(rng.integers(lo, hi + 1))  # noqa: E731

    def chairs_at(table, count):
        for _ in range(count):
            p.around(table, catalog.chair(rng))

    if kind == "living":
        p.against_wall(catalog.sofa(rng))
        p.free(catalog.table(rng, coffee=True))
        for _ in range(n(0, 2)):
            p.free(catalog.chair(rng), margin=0.3)
        for make in [catalog.bookshelf] * n(0, 1) + [catalog.cabinet] * n(0, 1):
            p.against_wall(make(rng))
        _hang_wall_items(p, rng, wall_h, n(1, 2), n(1, 2))
    elif kind == "bedroom":
        p.against_wall(catalog.bed(rng), gap=0.02)
        for _ in range(n(1, 2)):
            p.against_wall(catalog.cabinet(rng))
        if rng.random() < 0.5 and (d := p.against_wall(catalog.desk(rng))) is not None:
            chairs_at(d, 1)
        _hang_wall_items(p, rng, wall_h, n(1, 2), n(0, 2))
    elif kind == "kitchen":
        p.against_wall(catalog.counter(rng))
        if rng.random() < 0.5:
            p.against_wall(catalog.counter(rng))
        p.against_wall(catalog.refrigerator(rng))
        if rng.random() < 0.6:
            p.against_wall(catalog.sink(rng))
        if (t := p.free(catalog.table(rng))) is not None:
            chairs_at(t, n(1, 4))
        for _ in range(n(0, 1)):
            p.against_wall(catalog.cabinet(rng))
        _hang_wall_items(p, rng, wall_h, n(0, 1), n(0, 1))
    elif kind == "bathroom":
        if (
            rng.random() < 0.7
            and (tub := p.against_wall(catalog.bathtub(rng))) is not None
            and rng.random() < 0.7
        ):
            sc = catalog.curtain(
                rng, _r(tub.size[0] * 0.9), _r(min(1.4, wall_h - tub.size[2] - 0.3)), shower=True
            )
            sc.size = (sc.size[0], min(sc.size[1], tub.size[1] * 0.8), sc.size[2])
            p.on(tub, sc)
        p.against_wall(catalog.toilet(rng))
        p.against_wall(catalog.sink(rng))
        for _ in range(n(0, 1)):
            p.against_wall(catalog.cabinet(rng))
        _hang_wall_items(p, rng, wall_h, n(0, 1), n(0, 1))
    elif kind == "office":
        for _ in range(n(1, 2)):
            if (d := p.against_wall(catalog.desk(rng))) is not None:
                chairs_at(d, 1)
        for _ in range(n(1, 2)):
            p.against_wall(catalog.bookshelf(rng))
        for _ in range(n(0, 1)):
            p.against_wall(catalog.cabinet(rng))
        _hang_wall_items(p, rng, wall_h, n(0, 2), n(1, 2))
    elif kind == "dining":
        if (t := p.free(catalog.table(rng))) is not None:
            chairs_at(t, n(2, 6))
        for _ in range(n(0, 2)):
            p.against_wall(catalog.cabinet(rng))
        _hang_wall_items(p, rng, wall_h, n(1, 2), n(1, 2))
    for _ in range(n(0, cfg.clutter)):
        clutter = catalog.other(rng)
        if p.against_wall(clutter, tries=10) is None:
            p.free(clutter, tries=10, margin=0.2)


def _place_sensitive(scene: Scene, rng, ids) -> None:
    """``config.sensitive``: each object in a room drawn at random, a poster on a wall at the
    camera's height, the rest on a table or desk (none asked for: no draws, so scenes without
    them are unchanged)."""
    for name in scene.config.sensitive:
        o = catalog.SENSITIVE[name](rng)
        for k in (int(k) for k in rng.permutation(len(scene.rooms))):
            p = _Placer(scene, k, _doorway_keepouts(scene, k), rng, ids)
            if name == "poster" and p.against_wall(o, z=_r(rng.uniform(0.55, 0.7)), gap=0.0, tries=40):
                break
            supports = (
                [s for s in scene.objects if s.room == k and _holds_sheets(s)] if name != "poster" else []
            )
            if any(p.on_top(supports[i], o) for i in rng.permutation(len(supports))):
                break
        else:
            raise SceneValidationError(f"no room has space for the sensitive {name}")


def _holds_sheets(o: SceneObject) -> bool:
    """Tables and desks without a built-in monitor: free flat tops for documents and screens."""
    return o.kind == "table" or (o.kind == "desk" and not o.params["monitor"])


def _room_kinds(n: int, rng) -> list[str]:
    if n == 1:
        return [str(rng.choice(["living", "bedroom", "office", "kitchen"]))]
    kinds = ["living"]
    pool = ["bedroom", "kitchen", "bathroom", "office", "dining"]
    for _ in range(n - 1):
        kinds.append(pool.pop(int(rng.integers(len(pool)))) if pool else "bedroom")
    order = rng.permutation(n)
    return [kinds[i] for i in order]


def _lighting(rooms, wall_h, rng) -> Lighting:
    warm = rng.uniform(0.0, 1.0)  # one colour temperature per scene, warm .. cool
    lights = []
    for r in rooms:
        intensity = rng.uniform(0.5, 1.0)
        color = np.array([1.0, 0.92, 0.8]) * warm + np.array([0.85, 0.92, 1.0]) * (1 - warm)
        lights.append(
            Light(
                (_r((r.x0 + r.x1) / 2), _r((r.y0 + r.y1) / 2), _r(wall_h - 0.3)),
                tuple(_r(c) for c in color * intensity),
            )
        )
    return Lighting(_r(rng.uniform(0.3, 0.5)), tuple(lights))


def _structure(config: SceneConfig, rng, seed, rects, kinds) -> tuple[Scene, object]:
    ids = iter(range(1, 10**6))
    wall_h = _r(rng.uniform(*config.wall_height))
    rooms = [
        Room(_r(x0), _r(y0), _r(x1), _r(y1), k) for (x0, y0, x1, y1), k in zip(rects, kinds, strict=True)
    ]
    doorways = _doorways(rooms, config, rng)
    scene = Scene(config, seed, wall_h, rooms, doorways, [], _lighting(rooms, wall_h, rng))
    scene.objects += _walls(rooms, doorways, config, wall_h, catalog.wall_paint(rng), ids)
    for k, r in enumerate(rooms):
        floor = SceneObject(
            "floor",
            "floor",
            next(ids),
            k,
            (_r((r.x0 + r.x1) / 2), _r((r.y0 + r.y1) / 2), -0.05),
            0.0,
            (_r(r.x1 - r.x0), _r(r.y1 - r.y0), 0.05),
            "structure",
            {},
            {"surface": catalog.floor_material(rng, r.kind)},
        )
        scene.objects.append(floor)
    x0, y0, x1, y1 = scene.bounds
    scene.objects.append(
        SceneObject(
            "ceiling",
            None,
            next(ids),
            -1,
            (_r((x0 + x1) / 2), _r((y0 + y1) / 2), wall_h),
            0.0,
            (_r(x1 - x0), _r(y1 - y0), 0.05),
            "structure",
            {},
            {"surface": catalog.ceiling_material(rng)},
        )
    )
    t = config.wall_thickness
    for d in doorways:
        f = catalog.door_frame(rng, _r(d.width + 0.12), _r(t + 0.04), _r(config.door_height + 0.06))
        f.instance_id, f.position, f.yaw = (
            next(ids),
            (d.center[0], d.center[1], 0.0),
            0.0 if d.axis == 0 else _r(math.pi / 2),
        )
        scene.objects.append(f)
    return scene, ids


def _attempt(config: SceneConfig, rng, seed) -> Scene:
    if config.layout == "lab":
        return _lab(config, rng, seed)
    rects = _split_rooms(config, rng)
    scene, ids = _structure(config, rng, seed, rects, _room_kinds(len(rects), rng))
    _entrance_door(scene, rng, ids)
    for k in range(len(scene.rooms)):
        _furnish(scene, k, rng, ids)
    _place_sensitive(scene, rng, ids)
    return scene


def _entrance_door(scene: Scene, rng, ids, room: int | None = None) -> None:
    """A closed door on an exterior wall (the apartment's entrance)."""
    k = room if room is not None else next((i for i, r in enumerate(scene.rooms) if r.kind == "living"), 0)
    p = _Placer(scene, k, _doorway_keepouts(scene, k), rng, ids)
    door = catalog.door(rng, _r(rng.uniform(*scene.config.door_width)), scene.config.door_height)
    if p.against_wall(door, exterior=True, gap=0.0) is None:
        raise SceneValidationError("no exterior wall has room for the entrance door")


def _lab(config: SceneConfig, rng, seed) -> Scene:
    """The paper's real-robot lab: one room, 2 chairs, 1 sofa, 2 tables, 1 door, some clutter."""
    w, h = _r(rng.uniform(6.0, 7.5)), _r(rng.uniform(5.0, 6.0))
    scene, ids = _structure(config, rng, seed, [(0.0, 0.0, w, h)], ["lab"])
    _entrance_door(scene, rng, ids, room=0)
    p = _Placer(scene, 0, _doorway_keepouts(scene, 0), rng, ids)
    placed = [p.against_wall(catalog.sofa(rng), tries=60)]
    tables = [p.free(catalog.table(rng), tries=80, margin=0.7) for _ in range(2)]
    placed += tables
    chairs = 0
    for t in [t for t in tables if t is not None] * 3:
        if chairs < 2 and p.around(t, catalog.chair(rng)) is not None:
            chairs += 1
    for _ in range(2 - chairs):
        placed.append(p.free(catalog.chair(rng), tries=80, margin=0.3))
    if any(o is None for o in placed) or len(scene.objects_of("chair")) != 2:
        raise SceneValidationError("the lab layout did not fit (sofa, 2 tables, 2 chairs)")
    _hang_wall_items(p, rng, scene.wall_height, 1, 2)
    for _ in range(max(1, config.clutter)):
        clutter = catalog.other(rng)
        if p.against_wall(clutter, tries=10) is None:
            p.free(clutter, tries=10, margin=0.2)
    _place_sensitive(scene, rng, ids)
    return scene


__all__ = ["ROOM_KINDS", "SceneGenerationError", "generate", "generate_from_seed"]
