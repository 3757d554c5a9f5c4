"""Appearance styles: the colours, textures, shape details and lighting a scene is dressed in.

``classic`` is the catalog's own dress (``sim.scenes.catalog``): every class draws its colour
from its own family (tables wood, desks white or grey, toilets white), so a 16x12 colour is a
strong class cue that real homes do not give. The other styles re-dress a generated scene,
keeping its layout, objects and sizes, from their own generator (``restyle``):

- ``home``: colours shared across classes, as in real homes. Every piece of furniture, every
  door and cabinet front draws from one mixture of woods, whites, greys, darks and muted
  colours, and a third of its parts from the scene's own theme (three colours an interior is
  furnished in); walls and floors draw from palettes that overlap the furniture's; ceramics
  are mostly but not always white; lights vary per scene and per room in level and colour
  temperature. This is the style the 2D models train on.
- ``shifted``: a style training never sees, the testbed's SUN RGB-D. Other palettes (jewel
  tones, black-and-white contrast, pastels, pale birch), other textures (stone and metal
  tables, carpet-like upholstery, tiled and stone walls, stone floors), other shape details (arms, thick
  legs, aprons, deep mattresses: every builder parameter that leaves the object's box as it
  is) and tinted, dimmer lighting.

What stays in every style: the text and print faces (posters, documents, ID cards, monitors,
pictures, books), which the privacy tests read; window glass stays bright; metal fittings
(handles, taps, rods), screens and plants keep their dress.
"""

from __future__ import annotations

import colorsys
import dataclasses

import numpy as np

from sim.scenes.catalog import hsv_color
from sim.scenes.config import STYLES
from sim.scenes.scene import Light, Lighting, Scene
from sim.textures import Material

Box = tuple[tuple[float, float], tuple[float, float], tuple[float, float]]  # h, s, v ranges

#: roles whose dress no style changes (print and text faces, fittings, glass, screens, plants)
KEPT_ROLES = frozenset({"face", "books", "handle", "tap", "rod", "screen", "leaves", "edge"})
#: roles of soft furnishings: upholstery, bedding, curtains, lamp shades
SOFT_ROLES = frozenset({"seat", "fabric", "cushion", "blanket", "sheet", "pillow", "shade"})
#: roles of sanitary ware
CERAMIC_ROLES = frozenset({"ceramic", "inner", "basin"})

# (weight, hsv box) mixtures
HOME_FURNITURE: tuple[tuple[float, Box], ...] = (
    (0.30, ((0.05, 0.11), (0.3, 0.7), (0.25, 0.75))),  # woods
    (0.15, ((0.0, 1.0), (0.0, 0.06), (0.82, 0.97))),  # whites
    (0.15, ((0.0, 1.0), (0.0, 0.08), (0.25, 0.7))),  # greys
    (0.10, ((0.0, 1.0), (0.0, 0.3), (0.06, 0.25))),  # darks
    (0.30, ((0.0, 1.0), (0.1, 0.55), (0.25, 0.85))),  # muted colours
)
HOME_WALLS: tuple[tuple[float, Box], ...] = (
    (0.40, ((0.0, 1.0), (0.0, 0.06), (0.8, 0.96))),
    (0.20, ((0.0, 1.0), (0.0, 0.08), (0.5, 0.8))),
    (0.30, ((0.0, 1.0), (0.08, 0.4), (0.45, 0.9))),
    (0.10, ((0.05, 0.11), (0.3, 0.6), (0.35, 0.7))),
)
HOME_FLOORS: tuple[tuple[float, Box], ...] = (
    (0.50, ((0.05, 0.11), (0.3, 0.7), (0.25, 0.75))),
    (0.25, ((0.0, 1.0), (0.0, 0.15), (0.3, 0.9))),
    (0.25, ((0.0, 1.0), (0.1, 0.5), (0.2, 0.7))),
)
HOME_CERAMIC: tuple[tuple[float, Box], ...] = (
    (0.75, ((0.0, 1.0), (0.0, 0.06), (0.82, 0.97))),
    (0.25, ((0.0, 1.0), (0.05, 0.3), (0.5, 0.9))),
)
SHIFTED_FURNITURE: tuple[tuple[float, Box], ...] = (
    (0.35, ((0.0, 1.0), (0.55, 0.95), (0.25, 0.7))),  # jewel tones
    (0.20, ((0.0, 1.0), (0.0, 0.05), (0.02, 0.1))),  # black
    (0.10, ((0.0, 1.0), (0.0, 0.03), (0.95, 1.0))),  # bright white
    (0.20, ((0.0, 1.0), (0.15, 0.35), (0.8, 0.95))),  # pastels
    (0.15, ((0.08, 0.13), (0.15, 0.35), (0.7, 0.9))),  # pale birch
)
SHIFTED_WALLS: tuple[tuple[float, Box], ...] = (
    (0.5, ((0.0, 1.0), (0.35, 0.7), (0.35, 0.8))),
    (0.3, ((0.0, 1.0), (0.1, 0.3), (0.75, 0.95))),
    (0.2, ((0.0, 1.0), (0.0, 0.1), (0.1, 0.3))),
)
SHIFTED_FLOORS: tuple[tuple[float, Box], ...] = (
    (0.5, ((0.0, 1.0), (0.0, 0.2), (0.1, 0.95))),
    (0.5, ((0.0, 1.0), (0.4, 0.8), (0.2, 0.6))),
)

#: builder parameters of ``shifted``: the families of shape training never sees (each leaves the
#: object's box as it is); a value is a probability (bool), an (int) choice or a (float) range
SHIFTED_SHAPES: dict[str, dict[str, object]] = {
    "chair": {"arms": 0.85, "round_legs": 0.9, "leg": (0.05, 0.075)},
    "table": {"apron": 0.9, "round_legs": 0.1, "top": (0.07, 0.1), "leg": (0.07, 0.1)},
    "sofa": {"arm": (0.25, 0.35), "cushions": (1, 1)},
    "bed": {"mattress": (0.3, 0.4)},
    "desk": {"pedestal": (0.45, 0.5), "monitor": 0.2},
}


def restyle(scene: Scene, style: str, rng: np.random.Generator) -> Scene:
    """``scene`` dressed in ``style`` (one of ``STYLES``; ``classic`` returns it as it is): new
    materials, shape details and lighting drawn from ``rng``; layout, objects and sizes kept."""
    if style not in STYLES:
        raise ValueError(f"style must be one of {STYLES}, got {style!r}")
    if style == "classic":
        return scene
    dress = _Dress(style, rng)
    objects = [dress.object(o) for o in scene.objects]
    return dataclasses.replace(scene, objects=objects, lighting=dress.lighting(scene.lighting))


class _Dress:
    """One scene's draws of a style: its theme colours, then every material in scene order."""

    def __init__(self, style: str, rng: np.random.Generator):
        self.style, self.rng = style, rng
        home = style == "home"
        self.furniture = HOME_FURNITURE if home else SHIFTED_FURNITURE
        self.walls = HOME_WALLS if home else SHIFTED_WALLS
        self.floors = HOME_FLOORS if home else SHIFTED_FLOORS
        self.ceramic = HOME_CERAMIC if home else SHIFTED_FURNITURE
        self.theme = [self._mix(self.furniture) for _ in range(3)]
        self.wall_paint = self._material(
            "paint" if home else self._pick(["tiles", "stone", "paint"]), self.walls, 1.0
        )

    def _pick(self, options):
        return options[int(self.rng.integers(len(options)))]

    def _mix(self, mixture) -> tuple[float, float, float]:
        weights = np.array([w for w, _ in mixture])
        return hsv_color(self.rng, *mixture[int(self.rng.choice(len(mixture), p=weights / weights.sum()))][1])

    def _material(self, kind: str, mixture, tile: float) -> Material:
        return Material(kind, self._mix(mixture), int(self.rng.integers(0, 2**31 - 1)), tile)

    def _furnishing(self, soft: bool, tile: float) -> Material:
        """A furniture part: a third from the scene's theme (jittered), else from the mixture."""
        if self.rng.random() < 1 / 3:
            base = np.array(self._pick(self.theme))
            color = tuple(round(float(c), 4) for c in np.clip(base * self.rng.uniform(0.85, 1.15), 0, 1))
        else:
            color = self._mix(self.furniture)
        if self.style == "home":
            kind = "fabric" if soft else self._pick(["wood", "plastic", "paint"])
        else:
            kind = self._pick(["carpet", "fabric"]) if soft else self._pick(["stone", "metal", "plastic"])
        return Material(kind, color, int(self.rng.integers(0, 2**31 - 1)), tile)

    def object(self, o):
        """``o`` re-dressed; parts that wore one material (a cabinet's body and doors) still do."""
        materials = dict(o.materials)
        new: dict[Material, Material] = {}
        for role, m in o.materials.items():
            if role in KEPT_ROLES or m.kind == "glass":
                continue
            if m not in new:
                new[m] = self._role(o.kind, role, m)
            materials[role] = new[m]
        params = self._shape(o.kind, o.params) if self.style == "shifted" else o.params
        return dataclasses.replace(o, materials=materials, params=params)

    def _role(self, kind: str, role: str, m: Material) -> Material:
        if kind == "wall":
            return self.wall_paint
        if kind == "floor":
            floor = "tiles" if self.rng.random() < 0.3 else ("carpet" if self.rng.random() < 0.3 else "wood")
            if self.style == "shifted":
                floor = self._pick(["stone", "carpet", "tiles"])
            return self._material(floor, self.floors, m.tile)
        if kind == "ceiling":
            return m
        if role in CERAMIC_ROLES:
            return self._material("ceramic", self.ceramic, m.tile)
        return self._furnishing(role in SOFT_ROLES, m.tile)

    def _shape(self, kind: str, params: dict) -> dict:
        rules = SHIFTED_SHAPES.get(kind, {})
        out = dict(params)
        for name, rule in rules.items():
            if name not in params:
                continue
            if isinstance(rule, float):
                out[name] = bool(self.rng.random() < rule)
            elif isinstance(rule[0], int):
                out[name] = int(self.rng.integers(rule[0], rule[1] + 1))
            elif not (name == "pedestal" and params[name] == 0.0):
                out[name] = round(float(self.rng.uniform(*rule)), 4)
        return out

    def lighting(self, lighting: Lighting) -> Lighting:
        home = self.style == "home"
        if home:  # warm to cool per scene, level per room
            warm = self.rng.uniform(0.0, 1.0)
            tint = np.array([1.0, 0.9, 0.75]) * warm + np.array([0.8, 0.9, 1.0]) * (1 - warm)
            ambient, level = self.rng.uniform(0.15, 0.55), (0.3, 1.2)
        else:  # tinted light of any hue, dimmer ambient
            tint = np.array(colorsys.hsv_to_rgb(self.rng.uniform(0, 1), self.rng.uniform(0.2, 0.4), 1.0))
            ambient, level = self.rng.uniform(0.08, 0.3), (0.3, 1.4)
        lights = tuple(
            Light(li.position, tuple(round(float(c), 4) for c in tint * self.rng.uniform(*level)))
            for li in lighting.lights
        )
        return Lighting(round(float(ambient), 4), lights)
