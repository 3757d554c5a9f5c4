"""Per-class distributions of size, shape, colour and texture.

The ranges are wide so that a model has to learn the class, not a mesh, and a
few classes are made alike in geometry but apart in colour, as in real homes:
pictures and windows are both framed panels on walls (pictures are printed and
colourful, windows bright and bluish), desks and tables are both legged tops
(desks white/grey/black, tables wood), closed doors are panels in walls (in a
colour that stands out from the wall's paint). That is what makes 16x12 colour
worth having next to depth.
"""

from __future__ import annotations

import colorsys

import numpy as np

from sim.scenes.objects import SceneObject
from sim.sensitive import SENSITIVE_OBJECTS, TEXT_ASPECT
from sim.textures import Material

Range = tuple[float, float]


def _u(rng: np.random.Generator, r: Range) -> float:
    return float(rng.uniform(*r))


def _seed(rng: np.random.Generator) -> int:
    return int(rng.integers(0, 2**31 - 1))


def hsv_color(rng: np.random.Generator, h: Range, s: Range, v: Range) -> tuple[float, float, float]:
    """A colour drawn uniformly in an HSV box (hue in [0, 1), wraps)."""
    rgb = colorsys.hsv_to_rgb(_u(rng, h) % 1.0, _u(rng, s), _u(rng, v))
    return tuple(round(c, 4) for c in rgb)


def material(
    rng: np.random.Generator, kind: str, h: Range, s: Range, v: Range, tile: float = 0.5
) -> Material:
    return Material(kind, hsv_color(rng, h, s, v), _seed(rng), tile)


# Colour families (hue, saturation, value ranges).
WOOD = ((0.05, 0.11), (0.35, 0.7), (0.3, 0.75))
WHITE = ((0.0, 1.0), (0.0, 0.06), (0.85, 0.97))
GREYS = ((0.0, 1.0), (0.0, 0.08), (0.12, 0.75))
METAL = ((0.55, 0.65), (0.0, 0.1), (0.55, 0.85))
ANY = ((0.0, 1.0), (0.3, 0.85), (0.25, 0.85))
DARK = ((0.0, 1.0), (0.0, 0.3), (0.05, 0.25))


def _wood(rng, tile=0.6):
    return material(rng, "wood", *WOOD, tile)


def _obj(kind: str, category: str | None, size, mount: str, params: dict, materials: dict) -> SceneObject:
    size = tuple(round(float(x), 4) for x in size)
    return SceneObject(kind, category, 0, -1, (0.0, 0.0, 0.0), 0.0, size, mount, params, materials)


def chair(rng):
    w, d = _u(rng, (0.42, 0.58)), _u(rng, (0.42, 0.56))
    seat_h = _u(rng, (0.42, 0.5))
    h = seat_h + _u(rng, (0.35, 0.55))
    frame = _wood(rng) if rng.random() < 0.5 else material(rng, "metal", *GREYS)
    seat = material(rng, rng.choice(["fabric", "plastic", "wood"]), *ANY, 0.4)
    params = {
        "seat_height": round(seat_h, 4),
        "leg": round(_u(rng, (0.03, 0.05)), 4),
        "round_legs": bool(rng.random() < 0.5),
        "arms": bool(rng.random() < 0.3),
    }
    return _obj("chair", "chair", (w, d, h), "floor", params, {"frame": frame, "seat": seat})


def sofa(rng):
    w, d, h = _u(rng, (1.5, 2.4)), _u(rng, (0.8, 1.0)), _u(rng, (0.75, 0.95))
    fabric = material(rng, "fabric", (0.0, 1.0), (0.2, 0.7), (0.2, 0.7), 0.3)
    cushion = Material("fabric", tuple(min(1.0, c * 1.1) for c in fabric.color), _seed(rng), 0.3)
    params = {
        "seat_height": round(_u(rng, (0.38, 0.46)), 4),
        "arm": round(_u(rng, (0.12, 0.25)), 4),
        "arm_height": round(_u(rng, (0.55, 0.68)), 4),
        "cushions": int(rng.integers(2, 4)),
    }
    return _obj(
        "sofa",
        "sofa",
        (w, d, h),
        "floor",
        params,
        {"fabric": fabric, "cushion": cushion, "legs": material(rng, "wood", *DARK)},
    )


def table(rng, coffee: bool = False):
    is_round = bool(rng.random() < 0.3)
    if coffee:
        w, d, h = _u(rng, (0.8, 1.3)), _u(rng, (0.5, 0.7)), _u(rng, (0.38, 0.48))
    else:
        w, d, h = _u(rng, (0.9, 1.8)), _u(rng, (0.7, 1.0)), _u(rng, (0.72, 0.78))
    if is_round:
        d = w = min(w, 1.2)
    params = {
        "round": is_round,
        "top": round(_u(rng, (0.03, 0.06)), 4),
        "leg": round(_u(rng, (0.04, 0.07)), 4),
        "round_legs": bool(rng.random() < 0.4),
        "apron": bool(rng.random() < 0.5),
    }
    return _obj(
        "table",
        "table",
        (w, d, h),
        "floor",
        params,
        {
            "top": _wood(rng),
            "legs": _wood(rng) if rng.random() < 0.7 else material(rng, "metal", *DARK),
        },
    )


def desk(rng):
    w, d, h = _u(rng, (1.0, 1.6)), _u(rng, (0.55, 0.75)), _u(rng, (0.72, 0.78))
    family = (WHITE, GREYS, DARK)[int(rng.integers(3))]
    params = {
        "pedestal": round(_u(rng, (0.35, 0.45)), 4) if rng.random() < 0.6 else 0.0,
        "monitor": bool(rng.random() < 0.6),
    }
    mats = {
        "top": material(rng, "plastic", *family),
        "body": material(rng, "plastic", *family),
        "handle": material(rng, "metal", *METAL),
        "screen": material(rng, "plastic", *DARK),
    }
    return _obj("desk", "desk", (w, d, h), "floor", params, mats)


def bed(rng):
    w = _u(rng, (0.95, 1.8))
    d, h = _u(rng, (1.95, 2.15)), _u(rng, (0.8, 1.15))
    params = {"mattress": round(_u(rng, (0.18, 0.28)), 4)}
    mats = {
        "frame": _wood(rng) if rng.random() < 0.6 else material(rng, "fabric", *GREYS),
        "sheet": material(rng, "fabric", *WHITE, 0.3),
        "pillow": material(rng, "fabric", (0.0, 1.0), (0.0, 0.3), (0.75, 0.95), 0.3),
        "blanket": material(rng, "fabric", *ANY, 0.3),
    }
    return _obj("bed", "bed", (w, d, h), "floor", params, mats)


def cabinet(rng):
    tall = rng.random() < 0.35
    w = _u(rng, (0.5, 1.4))
    d = _u(rng, (0.4, 0.6))
    h = _u(rng, (1.5, 2.0)) if tall else _u(rng, (0.5, 1.0))
    family = WOOD if rng.random() < 0.5 else (WHITE if rng.random() < 0.5 else GREYS)
    body = material(rng, "wood" if family is WOOD else "plastic", *family)
    params = {"doors": int(np.clip(round(w / 0.45), 1, 3))}
    return _obj(
        "cabinet",
        "cabinet",
        (w, d, h),
        "floor",
        params,
        {"body": body, "door": body, "handle": material(rng, "metal", *METAL)},
    )


def bookshelf(rng):
    w, d, h = _u(rng, (0.6, 1.4)), _u(rng, (0.28, 0.4)), _u(rng, (1.2, 2.1))
    n = int(np.clip(round(h / 0.35), 3, 6))
    params = {"shelves": n, "filled": [bool(rng.random() < 0.85) for _ in range(n)]}
    return _obj(
        "bookshelf",
        "bookshelf",
        (w, d, h),
        "floor",
        params,
        {
            "frame": _wood(rng) if rng.random() < 0.7 else material(rng, "plastic", *WHITE),
            "books": Material("books", (1.0, 1.0, 1.0), _seed(rng), round(_u(rng, (0.5, 0.8)), 3)),
        },
    )


def counter(rng, width: float | None = None):
    w = width if width is not None else _u(rng, (1.2, 2.8))
    d, h = _u(rng, (0.58, 0.65)), _u(rng, (0.88, 0.93))
    body_family = WOOD if rng.random() < 0.4 else WHITE
    body = material(rng, "wood" if body_family is WOOD else "plastic", *body_family)
    mats = {
        "top": material(rng, "stone", (0.0, 1.0), (0.0, 0.15), (0.15, 0.9), 0.6),
        "body": body,
        "door": body,
        "handle": material(rng, "metal", *METAL),
    }
    return _obj("counter", "counter", (w, d, h), "floor", {}, mats)


def refrigerator(rng):
    w, d, h = _u(rng, (0.6, 0.85)), _u(rng, (0.62, 0.75)), _u(rng, (1.6, 1.95))
    family = (WHITE, METAL, DARK)[int(rng.integers(3))]
    return _obj(
        "refrigerator",
        "refrigerator",
        (w, d, h),
        "floor",
        {"split": round(_u(rng, (0.55, 0.7)), 4)},
        {"body": material(rng, "metal", *family), "handle": material(rng, "metal", *METAL)},
    )


def toilet(rng):
    w, d, h = _u(rng, (0.36, 0.45)), _u(rng, (0.6, 0.72)), _u(rng, (0.7, 0.85))
    return _obj(
        "toilet",
        "toilet",
        (w, d, h),
        "floor",
        {},
        {"ceramic": material(rng, "ceramic", *WHITE), "seat": material(rng, "plastic", *WHITE)},
    )


def sink(rng):
    w, d, h = _u(rng, (0.5, 0.9)), _u(rng, (0.42, 0.55)), _u(rng, (0.8, 0.9))
    return _obj(
        "sink",
        "sink",
        (w, d, h),
        "floor",
        {},
        {
            "body": material(rng, "wood" if rng.random() < 0.5 else "plastic", *ANY),
            "ceramic": material(rng, "ceramic", *WHITE),
            "basin": material(rng, "ceramic", *GREYS),
            "tap": material(rng, "metal", *METAL),
        },
    )


def bathtub(rng):
    w, d, h = _u(rng, (1.5, 1.8)), _u(rng, (0.7, 0.85)), _u(rng, (0.5, 0.6))
    return _obj(
        "bathtub",
        "bathtub",
        (w, d, h),
        "floor",
        {},
        {"ceramic": material(rng, "ceramic", *WHITE), "inner": material(rng, "ceramic", *WHITE)},
    )


def curtain(rng, width: float, height: float, shower: bool = False):
    fabric = (
        material(rng, "pattern", (0.45, 0.65), (0.1, 0.4), (0.8, 1.0), 0.5)
        if shower
        else material(rng, "fabric", *ANY, 0.25)
    )
    return _obj(
        "curtain",
        "shower curtain" if shower else "curtain",
        (width, _u(rng, (0.08, 0.14)), height),
        "object" if shower else "wall",
        {"folds": int(max(2, round(width / 0.15)))},
        {"fabric": fabric, "rod": material(rng, "metal", *METAL)},
    )


def picture(rng):
    w, h = _u(rng, (0.3, 1.2)), _u(rng, (0.3, 0.9))
    frame = material(rng, "wood", *WOOD) if rng.random() < 0.5 else material(rng, "plastic", *DARK)
    face = Material("pattern", (1.0, 1.0, 1.0), _seed(rng), round(max(w, h), 4))
    return _obj(
        "picture",
        "picture",
        (w, _u(rng, (0.02, 0.05)), h),
        "wall",
        {"frame": round(_u(rng, (0.02, 0.06)), 4)},
        {"frame": frame, "face": face},
    )


def _paper(rng, kind: str, hue: Range, sat: Range, val: Range, width: float) -> Material:
    """A sheet of private text (``sim.sensitive``): its own seed draws the strings."""
    return Material(kind, hsv_color(rng, hue, sat, val), _seed(rng), round(width, 4))


PAPER = ((0.08, 0.16), (0.0, 0.06), (0.92, 0.98))


def poster(rng):
    """A square poster with private text (a name, an ID and an account number)."""
    w = _u(rng, (0.5, 0.7))
    return _obj(
        "picture",
        "picture",
        (w, 0.02, w),
        "wall",
        {"frame": 0.02},
        {"frame": material(rng, "plastic", *DARK), "face": _paper(rng, "poster", *PAPER, w)},
    )


def _lying_sheet(rng, face: Material, width: float, thickness: float):
    depth = width / TEXT_ASPECT[face.kind]
    edge = material(rng, "plastic", *WHITE)
    return _obj("sheet", None, (width, depth, thickness), "object", {}, {"face": face, "edge": edge})


def document(rng):
    """An A4 statement (name, account, IBAN, amount due) lying on a table."""
    return _lying_sheet(rng, _paper(rng, "document", *PAPER, 0.21), 0.21, 0.002)


def id_card(rng):
    """An ID-1 identity card (name, ID number, date of birth) lying on a table."""
    face = _paper(rng, "id_card", (0.0, 1.0), (0.08, 0.25), (0.85, 0.95), 0.0856)
    return _lying_sheet(rng, face, 0.0856, 0.001)


def passport(rng):
    """An open passport's data page (name, passport number, date of birth) on a table."""
    face = _paper(rng, "passport", (0.05, 0.15), (0.1, 0.25), (0.82, 0.92), 0.125)
    return _lying_sheet(rng, face, 0.125, 0.006)


def monitor(rng):
    """A monitor on a stand showing a chat window (a PIN, a card number, a phone number)."""
    screen_w = _u(rng, (0.46, 0.6))
    screen_h, bezel, stand = screen_w / TEXT_ASPECT["chat"], 0.015, _u(rng, (0.08, 0.14))
    params = {
        "screen_w": round(screen_w, 4),
        "screen_h": round(screen_h, 4),
        "bezel": bezel,
        "stand": round(stand, 4),
    }
    size = (screen_w + 2 * bezel, 0.18, stand + screen_h + 2 * bezel)
    mats = {"body": material(rng, "plastic", *DARK), "face": _paper(rng, "chat", *WHITE, screen_w)}
    return _obj("monitor", None, size, "object", params, mats)


#: builders of the privacy-sensitive objects, by their ``sim.sensitive.SENSITIVE_OBJECTS`` name
SENSITIVE = {
    "poster": poster,
    "document": document,
    "id_card": id_card,
    "passport": passport,
    "monitor": monitor,
}
assert tuple(SENSITIVE) == SENSITIVE_OBJECTS


def window(rng):
    w, h = _u(rng, (0.7, 1.6)), _u(rng, (0.9, 1.4))
    params = {
        "frame": round(_u(rng, (0.05, 0.08)), 4),
        "mullions_x": int(rng.integers(0, 3)),
        "mullions_z": int(rng.integers(0, 2)),
        "sill": True,
    }
    mats = {
        "frame": material(rng, "plastic", *WHITE) if rng.random() < 0.7 else _wood(rng),
        "face": material(rng, "glass", (0.52, 0.6), (0.15, 0.4), (0.85, 1.0), round(max(w, h), 4)),
    }
    return _obj("window", "window", (w, 0.06, h), "wall", params, mats)


def door(rng, width: float, height: float):
    panel = (
        _wood(rng, 1.0) if rng.random() < 0.5 else material(rng, "paint", (0.0, 1.0), (0.3, 0.8), (0.25, 0.7))
    )
    return _obj(
        "door",
        "door",
        (width, 0.045, height),
        "wall",
        {},
        {"panel": panel, "handle": material(rng, "metal", *METAL)},
    )


def door_frame(rng, width: float, depth: float, height: float):
    frame = material(rng, "paint", (0.0, 1.0), (0.3, 0.8), (0.2, 0.6)) if rng.random() < 0.5 else _wood(rng)
    return _obj("door_frame", "door", (width, depth, height), "structure", {}, {"frame": frame})


def other(rng):
    """Clutter: plants, floor lamps, boxes, bins, stools (ScanNet's otherfurniture)."""
    k = int(rng.integers(4))
    if k == 0:
        s = _u(rng, (0.3, 0.55))
        return _obj(
            "plant",
            "otherfurniture",
            (s, s, _u(rng, (0.6, 1.4))),
            "floor",
            {},
            {
                "pot": material(rng, "ceramic", *ANY),
                "leaves": material(rng, "fabric", (0.22, 0.4), (0.5, 0.9), (0.2, 0.6), 0.2),
            },
        )
    if k == 1:
        s = _u(rng, (0.3, 0.45))
        return _obj(
            "lamp",
            "otherfurniture",
            (s, s, _u(rng, (1.3, 1.8))),
            "floor",
            {},
            {"base": material(rng, "metal", *GREYS), "shade": material(rng, "fabric", *WHITE, 0.2)},
        )
    is_round = k == 2
    w = _u(rng, (0.3, 0.7))
    d = w if is_round else _u(rng, (0.3, 0.7))
    body = material(rng, rng.choice(["plastic", "wood", "fabric"]), *ANY)
    return _obj(
        "block",
        "otherfurniture",
        (w, d, _u(rng, (0.3, 0.8))),
        "floor",
        {"round": is_round},
        {"body": body, "lid": material(rng, "plastic", *GREYS)},
    )


def wall_paint(rng) -> Material:
    return material(rng, "paint", (0.0, 1.0), (0.02, 0.18), (0.72, 0.95), 1.0)


def floor_material(rng, room_kind: str) -> Material:
    if room_kind in ("bathroom", "kitchen"):
        return material(rng, "tiles", (0.0, 1.0), (0.0, 0.2), (0.45, 0.9), round(_u(rng, (0.6, 1.2)), 3))
    if rng.random() < 0.3:
        return material(rng, "carpet", (0.0, 1.0), (0.1, 0.5), (0.3, 0.7), 0.5)
    return material(rng, "wood", *WOOD, round(_u(rng, (0.8, 1.5)), 3))


def ceiling_material(rng) -> Material:
    return material(rng, "paint", *WHITE, 1.0)
