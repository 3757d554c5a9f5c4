"""Scene: the generated layout of an apartment, its JSON form and its validation."""

from __future__ import annotations

import json
from dataclasses import dataclass
from functools import cached_property

import numpy as np
import trimesh
from shapely.geometry import Polygon
from shapely.geometry import box as shapely_box
from shapely.ops import unary_union

from sim.config import from_dict, to_dict
from sim.scenes.config import PASSAGE_SLACK, UNNAMED_STYLE, SceneConfig
from sim.scenes.meshes import Part
from sim.scenes.navigability import (
    ROBOT_HEIGHT,
    GridSpec,
    distance_to,
    free_space,
    largest_component,
)
from sim.scenes.objects import SceneObject, footprints_overlap

FORMAT_VERSION = 2  # 2: SceneConfig.sensitive replaced sensitive_posters; text materials by kind


class SceneValidationError(ValueError):
    """A scene breaks one of the layout rules; the message says which and where."""


@dataclass(frozen=True)
class Room:
    """A room as the rectangle between its walls' centre lines, and its kind."""

    x0: float
    y0: float
    x1: float
    y1: float
    kind: str

    def interior(self, wall_thickness: float) -> tuple[float, float, float, float]:
        t = wall_thickness / 2
        return (self.x0 + t, self.y0 + t, self.x1 - t, self.y1 - t)

    def to_json(self) -> dict:
        return {"x0": self.x0, "y0": self.y0, "x1": self.x1, "y1": self.y1, "kind": self.kind}


@dataclass(frozen=True)
class Doorway:
    """An opening in a wall between two rooms (``rooms``), centred at ``center``.

    axis: 0 when the wall runs along x, 1 when it runs along y.
    """

    center: tuple[float, float]
    axis: int
    width: float
    rooms: tuple[int, int]

    def to_json(self) -> dict:
        return {
            "center": list(self.center),
            "axis": self.axis,
            "width": self.width,
            "rooms": list(self.rooms),
        }


@dataclass(frozen=True)
class Light:
    position: tuple[float, float, float]
    color: tuple[float, float, float]


@dataclass(frozen=True)
class Lighting:
    """Per-scene lighting: ambient level and point lights (one per room)."""

    ambient: float
    lights: tuple[Light, ...]

    def to_json(self) -> dict:
        return {
            "ambient": self.ambient,
            "lights": [{"position": list(li.position), "color": list(li.color)} for li in self.lights],
        }


@dataclass
class Scene:
    """A generated apartment: rooms, doorways, objects (walls and floors included), lights.

    ``seed`` is the seed the layout was generated from when it came from
    ``generate_from_seed``; the layout itself fully describes the scene.
    """

    config: SceneConfig
    seed: int | None
    wall_height: float
    rooms: list[Room]
    doorways: list[Doorway]
    objects: list[SceneObject]
    lighting: Lighting

    # ------------------------------------------------------------------ access
    def object(self, instance_id: int) -> SceneObject:
        for o in self.objects:
            if o.instance_id == instance_id:
                return o
        raise KeyError(f"no object with instance id {instance_id}")

    def objects_of(self, category: str) -> list[SceneObject]:
        return [o for o in self.objects if o.category == category]

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        """(xmin, ymin, xmax, ymax) of the apartment's outer wall faces."""
        t = self.config.wall_thickness / 2
        return (
            min(r.x0 for r in self.rooms) - t,
            min(r.y0 for r in self.rooms) - t,
            max(r.x1 for r in self.rooms) + t,
            max(r.y1 for r in self.rooms) + t,
        )

    @cached_property
    def parts(self) -> list[tuple[SceneObject, Part]]:
        """Every textured mesh of the scene with the object it belongs to (world frame)."""
        return [(o, p) for o in self.objects for p in o.parts()]

    def mesh(self) -> trimesh.Trimesh:
        """All geometry as one mesh (for ray casts); ``face_instance`` maps faces to instances."""
        meshes, inst = [], []
        for o, p in self.parts:
            meshes.append(p.to_trimesh())
            inst.append(np.full(len(p.faces), o.instance_id, dtype=np.int32))
        mesh = trimesh.util.concatenate(meshes)
        mesh.metadata["face_instance"] = np.concatenate(inst)
        return mesh

    def instance_classes(self) -> np.ndarray:
        """Lookup table: ``table[instance_id]`` is that instance's class (255 for 0 / ignore)."""
        return self._instance_classes.copy()

    @cached_property
    def _instance_classes(self) -> np.ndarray:  # asked for on every ground-truth frame
        lut = np.full(max(o.instance_id for o in self.objects) + 1, 255, dtype=np.uint8)
        for o in self.objects:
            lut[o.instance_id] = o.class_id
        return lut

    # ------------------------------------------------------------------ JSON
    def to_json(self) -> str:
        """Config, seed and the full layout as JSON text (stable key order, exact floats)."""
        doc = {
            "format": FORMAT_VERSION,
            "config": to_dict(self.config),
            "seed": self.seed,
            "wall_height": self.wall_height,
            "rooms": [r.to_json() for r in self.rooms],
            "doorways": [d.to_json() for d in self.doorways],
            "lighting": self.lighting.to_json(),
            "objects": [o.to_json() for o in self.objects],
        }
        return json.dumps(doc, indent=1, sort_keys=True)

    @classmethod
    def from_json(cls, text: str) -> Scene:
        """Rebuild a scene from ``to_json`` output (no generator involved)."""
        d = json.loads(text)
        if d.get("format") != FORMAT_VERSION:
            raise ValueError(f"scene format {d.get('format')!r} is not {FORMAT_VERSION}")
        return cls(
            # a scene written before styles existed was in the catalog's own dress
            config=from_dict(SceneConfig, {"style": UNNAMED_STYLE, **d["config"]}),
            seed=d["seed"],
            wall_height=float(d["wall_height"]),
            rooms=[Room(**r) for r in d["rooms"]],
            doorways=[
                Doorway(tuple(x["center"]), int(x["axis"]), float(x["width"]), tuple(x["rooms"]))
                for x in d["doorways"]
            ],
            objects=[SceneObject.from_json(o) for o in d["objects"]],
            lighting=Lighting(
                float(d["lighting"]["ambient"]),
                tuple(Light(tuple(li["position"]), tuple(li["color"])) for li in d["lighting"]["lights"]),
            ),
        )

    # ------------------------------------------------------------------ ground truth
    def grid(self, resolution: float | None = None) -> GridSpec:
        return GridSpec.covering(self.bounds, resolution or self.config.grid_resolution)

    def interior_polygon(self) -> Polygon:
        """The walkable floor: room interiors joined through their doorways."""
        t = self.config.wall_thickness
        shapes = [shapely_box(*r.interior(t)) for r in self.rooms]
        for d in self.doorways:
            hw, ht = d.width / 2, t / 2 + 0.01
            (cx, cy) = d.center
            shapes.append(
                shapely_box(cx - hw, cy - ht, cx + hw, cy + ht)
                if d.axis == 0
                else shapely_box(cx - ht, cy - hw, cx + ht, cy + hw)
            )
        return unary_union(shapes)

    def blockers(self) -> list[Polygon]:
        """The outlines of the furniture that reaches below the robot's height."""
        return [o.outline() for o in self.objects if o.mount != "structure" and o.z_range[0] < ROBOT_HEIGHT]

    def obstacles(self, spec: GridSpec) -> np.ndarray:
        """Cells covered by furniture that reaches below the robot's height."""
        return spec.rasterize(self.blockers())

    def traversable(
        self, resolution: float | None = None, radius: float | None = None
    ) -> tuple[GridSpec, np.ndarray]:
        """Grid and cells where the robot's centre may be (inside, clear of everything by its radius)."""
        spec = self.grid(resolution)
        inside = spec.rasterize([self.interior_polygon()], outline=False)
        r = self.config.robot_radius if radius is None else radius
        return spec, free_space(inside, self.obstacles(spec), spec, r)

    def navigable(
        self, resolution: float | None = None, clearance: float = 0.0
    ) -> tuple[GridSpec, np.ndarray]:
        """Grid and the largest connected set of traversable cells (``clearance`` beyond the radius)."""
        spec, free = self.traversable(resolution, radius=self.config.robot_radius + clearance)
        return spec, largest_component(free)

    def sample_free_position(self, rng: np.random.Generator, clearance: float = 0.05) -> tuple[float, float]:
        """A uniformly drawn navigable position, with ``clearance`` to spare beyond the robot radius."""
        spec, free = self.traversable(radius=self.config.robot_radius + clearance)
        cells = np.argwhere(largest_component(free))
        if len(cells) == 0:
            raise ValueError("the scene has no navigable cell for the robot")
        r, c = cells[int(rng.integers(len(cells)))]
        return (
            float(spec.origin[0] + (c + 0.5) * spec.resolution),
            float(spec.origin[1] + (r + 0.5) * spec.resolution),
        )

    # ------------------------------------------------------------------ validation
    def validate(self) -> None:
        """Check the layout rules; raise ``SceneValidationError`` naming the first broken one.

        Rules: unique instance ids; objects inside the apartment; furniture on
        the floor, wall objects against a wall, supported objects on their
        support; no two objects intersect; every room reachable from every
        other for a robot of ``config.robot_radius``; a reachable free cell
        within ``config.reach_distance`` of every object.
        """
        ids = [o.instance_id for o in self.objects]
        if len(set(ids)) != len(ids) or min(ids) < 1:
            raise SceneValidationError("instance ids must be unique and positive")
        t = self.config.wall_thickness
        inside = self.interior_polygon().buffer(1e-3)
        interiors = [shapely_box(*r.interior(t)) for r in self.rooms]
        furniture = [o for o in self.objects if o.mount in ("floor", "wall", "object")]
        for o in furniture:
            name = f"{o.kind} #{o.instance_id}"
            if not inside.contains(o.footprint()):
                raise SceneValidationError(f"{name} is not inside the apartment")
            if o.mount == "floor" and abs(o.position[2]) > 1e-6:
                raise SceneValidationError(f"{name} does not stand on the floor (z={o.position[2]:.3f})")
            if o.mount == "wall":
                back = o.footprint().exterior.coords
                if min(_distance_to_walls(np.asarray(back), interiors)) > 0.01:
                    raise SceneValidationError(f"{name} does not touch a wall")
                if o.z_range[1] > self.wall_height + 1e-6:
                    raise SceneValidationError(f"{name} reaches above the ceiling")
            if o.mount == "object":
                s = self.object(o.support) if o.support is not None else None
                if (
                    s is None
                    or not s.footprint(0.02).contains(o.footprint())
                    or o.z_range[0] < s.z_range[1] - 1e-6
                ):
                    raise SceneValidationError(f"{name} is not supported by instance {o.support}")
        for i, a in enumerate(furniture):
            for b in furniture[i + 1 :]:
                if footprints_overlap(a, b):
                    raise SceneValidationError(
                        f"{a.kind} #{a.instance_id} intersects {b.kind} #{b.instance_id}"
                    )
        self.check_reachability()

    def check_reachability(self) -> None:
        """Every room in one navigable component, joined by passages no narrower than a door may
        be; every object within reach of that component."""
        spec, free = self.traversable()
        main = largest_component(free)
        t = self.config.wall_thickness
        for k, r in enumerate(self.rooms):
            cells = spec.rasterize([shapely_box(*r.interior(t))])
            if not (main & cells).any():
                raise SceneValidationError(f"room {k} ({r.kind}) is not reachable from the others")
        self._check_passages()
        dist = distance_to(main, spec)
        reach = self.config.reach_distance
        for o in self.objects:
            if o.mount == "structure":
                continue
            cells = spec.rasterize([o.footprint(spec.resolution)])
            if not cells.any() or dist[cells].min() > reach:
                raise SceneValidationError(
                    f"{o.kind} #{o.instance_id} has no free cell within {reach} m for a robot of radius "
                    f"{self.config.robot_radius} m"
                )

    def _check_passages(self) -> None:
        """Every room joined to the others by ways at least ``2 * robot_radius + PASSAGE_SLACK`` wide.

        Measured exactly on the floor polygons (a disc of half that width must travel between
        the rooms), not on the grid: a grid's answer for a passage within a cell of the limit
        depends on how the cells happen to fall."""
        rho = self.config.robot_radius + PASSAGE_SLACK / 2
        t = self.config.wall_thickness
        blockers = self.blockers()
        room = self.interior_polygon().buffer(-rho)
        if blockers:
            room = room.difference(unary_union(blockers).buffer(rho))
        pieces = list(getattr(room, "geoms", [room]))
        interiors = [shapely_box(*r.interior(t)) for r in self.rooms]
        if not any(all(p.intersects(r) for r in interiors) for p in pieces):
            raise SceneValidationError(
                f"a room is reachable only through a passage narrower than {2 * rho:.2f} m "
                f"(the base's {2 * self.config.robot_radius:.2f} m + {PASSAGE_SLACK} m)"
            )


def _distance_to_walls(points: np.ndarray, interiors: list[Polygon]) -> list[float]:
    """Distance of each point to the nearest room-interior boundary (the wall faces)."""
    from shapely.geometry import Point

    return [min(r.exterior.distance(Point(p)) for r in interiors) for p in points]
