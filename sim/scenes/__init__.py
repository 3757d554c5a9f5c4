"""Procedural indoor scenes: ``generate(config, rng) -> Scene``."""

from sim.scenes.config import SceneConfig
from sim.scenes.generate import (
    SceneGenerationError,
    generate,
    generate_from_seed,
    rooms_for_seed,
    scene_for_seed,
)
from sim.scenes.objects import SceneObject
from sim.scenes.presets import PRESETS, dressed_preset, preset
from sim.scenes.scene import Doorway, Lighting, Room, Scene, SceneValidationError

__all__ = [
    "PRESETS",
    "Doorway",
    "Lighting",
    "Room",
    "Scene",
    "SceneConfig",
    "SceneGenerationError",
    "SceneObject",
    "SceneValidationError",
    "generate",
    "generate_from_seed",
    "rooms_for_seed",
    "scene_for_seed",
    "dressed_preset",
    "preset",
]
