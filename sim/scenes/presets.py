"""Named scene configs (``--preset``), read from ``assets/presets/*.yaml``."""

from __future__ import annotations

from pathlib import Path

import yaml

from sim.config import from_dict
from sim.scenes.config import SceneConfig

PRESET_DIR = Path(__file__).resolve().parents[2] / "assets" / "presets"
PRESETS = tuple(sorted(p.stem for p in PRESET_DIR.glob("*.yaml")))


def preset(name: str) -> SceneConfig:
    """The SceneConfig of a named preset; ``ValueError`` lists the known ones."""
    path = PRESET_DIR / f"{name}.yaml"
    if not path.is_file():
        raise ValueError(f"unknown scene preset {name!r}; known: {', '.join(PRESETS)}")
    return from_dict(SceneConfig, yaml.safe_load(path.read_text()) or {}, where=f"preset {name}")
