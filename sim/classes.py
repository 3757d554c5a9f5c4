"""The ScanNet 20-class benchmark taxonomy: names, NYU40 ids, colours.

Indices 0..19 follow ScanNet's ``VALID_CLASS_IDS`` order; 255 is ``IGNORE``
(surfaces outside the taxonomy, e.g. the ceiling, and pixels that see nothing).
"""

from __future__ import annotations

import numpy as np

CLASS_NAMES: tuple[str, ...] = (
    "wall",
    "floor",
    "cabinet",
    "bed",
    "chair",
    "sofa",
    "table",
    "door",
    "window",
    "bookshelf",
    "picture",
    "counter",
    "desk",
    "curtain",
    "refrigerator",
    "shower curtain",
    "toilet",
    "sink",
    "bathtub",
    "otherfurniture",
)
NUM_CLASSES = len(CLASS_NAMES)
IGNORE = 255

#: ScanNet's NYU40 ids of the 20 benchmark classes (``VALID_CLASS_IDS``).
NYU40_IDS: tuple[int, ...] = (1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 14, 16, 24, 28, 33, 34, 36, 39)

#: ScanNet's colour palette for the 20 classes (from its ``create_color_palette``).
PALETTE = np.array(
    [
        (174, 199, 232),
        (152, 223, 138),
        (31, 119, 180),
        (255, 187, 120),
        (188, 189, 34),
        (140, 86, 75),
        (255, 152, 150),
        (214, 39, 40),
        (197, 176, 213),
        (148, 103, 189),
        (196, 156, 148),
        (23, 190, 207),
        (247, 182, 210),
        (219, 219, 141),
        (255, 127, 14),
        (158, 218, 229),
        (44, 160, 44),
        (112, 128, 144),
        (227, 119, 194),
        (82, 84, 163),
    ],
    dtype=np.uint8,
)
IGNORE_COLOR = np.array((0, 0, 0), dtype=np.uint8)

_INDEX = {name: i for i, name in enumerate(CLASS_NAMES)}


def class_index(name: str) -> int:
    """Index 0..19 of a class name; raises ``ValueError`` naming unknown classes."""
    try:
        return _INDEX[name]
    except KeyError:
        raise ValueError(f"unknown class {name!r}; known: {', '.join(CLASS_NAMES)}") from None


def colorize(labels: np.ndarray) -> np.ndarray:
    """Map an integer label array (0..19, 255 ignore) to ScanNet RGB colours."""
    lut = np.zeros((256, 3), dtype=np.uint8)
    lut[:NUM_CLASSES] = PALETTE
    lut[IGNORE] = IGNORE_COLOR
    return lut[np.asarray(labels, dtype=np.uint8)]
