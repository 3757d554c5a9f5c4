"""Named scene configs (``--preset``), read from ``assets/presets/*.yaml``."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import yaml

from sim.config import from_dict
from sim.scenes.config import SceneConfig

PRESET_DIR = Path(__file__).resolve().parents[2] / "assets" / "presets"
PRESETS = tuple(sorted(p.stem for p in PRESET_DIR.glob("*.yaml")))


def preset(name: str) -> SceneConfig:
    """The SceneConfig of a named preset; ``ValueError`` lists the known ones."""
    return from_dict(SceneConfig, _fields(name), where=f"preset {name}")


def dressed_preset(name: str, style: str) -> SceneConfig:
    """The preset ``name`` in ``style``, as a mission, the env or ``navigate`` asks for it;
    ``ValueError`` when the preset names another style itself (the privacy preset keeps the
    dress its attackers were trained in), rather than silently re-dressing it."""
    own = _fields(name).get("style")
    if own is not None and own != style:
        raise ValueError(
            f"preset {name} is dressed {own!r} (assets/presets/{name}.yaml): ask for style {own}"
        )
    return replace(preset(name), style=style)


def _fields(name: str) -> dict:
    path = PRESET_DIR / f"{name}.yaml"
    if not path.is_file():
        raise ValueError(f"unknown scene preset {name!r}; known: {', '.join(PRESETS)}")
    return yaml.safe_load(path.read_text()) or {}
