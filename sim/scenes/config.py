"""SceneConfig: what kind of apartment ``sim.scenes.generate`` builds."""

from __future__ import annotations

from dataclasses import dataclass

from sim.config import require
from sim.sensitive import SENSITIVE_OBJECTS

LAYOUTS = ("apartment", "lab")
#: appearance styles (``sim.scenes.styles``; named here so that the config imports no scene code)
STYLES = ("classic", "home", "shifted")
#: the style a scene, dataset, experiment or env gets unless it names one: colours shared
#: across classes as in real homes, which the shipped 2D models are trained on
DEFAULT_STYLE = "home"
#: the style of a dataset, checkpoint or record that names none: those were written before
#: styles existed, in the catalog's own dress (and a mission key names its style unless it is
#: this one, so that such keys still match)
UNNAMED_STYLE = "classic"
#: what every way between rooms, a doorway or a gap between furniture, leaves beyond the base's
#: width: 5 cm a side, so that a robot whose map is made of 5 cm cells can still find the way
PASSAGE_SLACK = 0.1


@dataclass(frozen=True)
class SceneConfig:
    """Parameters of procedural scene generation (lengths in metres).

    layout: "apartment" (rooms of random kinds) or "lab" (the paper's one-room robot lab).
    num_rooms: rooms in the apartment, 1..6 (the lab has one).
    room_area: range of floor area per room, m^2.
    min_room_side: shortest allowed room side.
    wall_height: range the apartment's wall height is drawn from.
    wall_thickness: thickness of every wall.
    door_width: range of doorway widths.
    door_height: height of doorways and doors.
    robot_radius: radius of the robot that must reach every room and object.
    reach_distance: an object counts as reachable when a free cell lies this close to it.
    clutter: at most this many "otherfurniture" items per room.
    sensitive: privacy-sensitive objects placed in the scene, one per entry, each a name in
        ``sim.sensitive.SENSITIVE_OBJECTS`` (posters on walls; documents, ID cards, passport
        pages and monitors on tables and desks), in rooms drawn at random; a scene that cannot
        hold them all is regenerated.
    grid_resolution: cell size of the navigability grid used to validate scenes.
    max_attempts: generation retries before giving up with the last reason.
    style: the appearance (``sim.scenes.styles``): ``home`` (the default: colours shared across
        classes, varied lighting; what the shipped 2D models are trained on), ``classic`` (the
        catalog's own dress, each class in its own colours: the earlier model set's) or
        ``shifted`` (palettes, textures, shape details and lighting that training never sees:
        the zero-shot split). The layout of a seed is the same in each.
    """

    layout: str = "apartment"
    num_rooms: int = 3
    room_area: tuple[float, float] = (10.0, 24.0)
    min_room_side: float = 2.8
    wall_height: tuple[float, float] = (2.5, 2.8)
    wall_thickness: float = 0.1
    door_width: tuple[float, float] = (0.85, 1.0)
    door_height: float = 2.05
    robot_radius: float = 0.18
    reach_distance: float = 1.0
    clutter: int = 2
    sensitive: tuple[str, ...] = ()
    grid_resolution: float = 0.05
    max_attempts: int = 30
    style: str = DEFAULT_STYLE

    def __post_init__(self) -> None:
        require(self.style in STYLES, "style", f"{self.style!r} not in {STYLES}")
        require(self.layout in LAYOUTS, "layout", f"{self.layout!r} not in {LAYOUTS}")
        require(
            isinstance(self.num_rooms, int) and 1 <= self.num_rooms <= 6,
            "num_rooms",
            f"must be an integer in 1..6, got {self.num_rooms!r}",
        )
        _check_range(self.room_area, "room_area", 4.0)
        require(
            self.min_room_side >= 2.0,
            "min_room_side",
            f"must be >= 2.0 m, got {self.min_room_side}",
        )
        require(
            self.room_area[0] >= self.min_room_side**2,
            "room_area",
            f"lower bound {self.room_area[0]} is below min_room_side^2 = {self.min_room_side**2:.2f}",
        )
        _check_range(self.wall_height, "wall_height", 2.2)
        require(
            0.05 <= self.wall_thickness <= 0.4,
            "wall_thickness",
            f"must be in [0.05, 0.4] m, got {self.wall_thickness}",
        )
        _check_range(self.door_width, "door_width", 0.6)
        require(
            self.door_width[0] > 2 * self.robot_radius + PASSAGE_SLACK,
            "door_width",
            f"doors narrower than the robot ({2 * self.robot_radius:.2f} m + {PASSAGE_SLACK} m) block it",
        )
        require(
            1.8 <= self.door_height < self.wall_height[0],
            "door_height",
            f"must be in [1.8, wall_height[0]), got {self.door_height}",
        )
        require(
            0.05 <= self.robot_radius <= 0.5,
            "robot_radius",
            f"must be in [0.05, 0.5] m, got {self.robot_radius}",
        )
        require(self.reach_distance > 0, "reach_distance", f"must be > 0, got {self.reach_distance}")
        require(
            isinstance(self.clutter, int) and 0 <= self.clutter <= 10,
            "clutter",
            f"must be an integer in 0..10, got {self.clutter!r}",
        )
        require(
            isinstance(self.sensitive, tuple), "sensitive", f"must be a list of names, got {self.sensitive!r}"
        )
        unknown = [s for s in self.sensitive if s not in SENSITIVE_OBJECTS]
        require(not unknown, "sensitive", f"{unknown} not in {SENSITIVE_OBJECTS}")
        require(len(self.sensitive) <= 24, "sensitive", f"at most 24 objects, got {len(self.sensitive)}")
        require(
            0.01 <= self.grid_resolution <= 0.2,
            "grid_resolution",
            f"must be in [0.01, 0.2] m, got {self.grid_resolution}",
        )
        require(
            isinstance(self.max_attempts, int) and self.max_attempts >= 1,
            "max_attempts",
            f"must be a positive integer, got {self.max_attempts!r}",
        )


def _check_range(r: tuple[float, float], name: str, minimum: float) -> None:
    require(
        len(r) == 2 and minimum <= r[0] <= r[1],
        name,
        f"must be (low, high) with {minimum} <= low <= high, got {r}",
    )
