"""Wrappers for agents built on privnav's modular pipeline."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from sim.classes import IGNORE


class SemanticMapObservation(gym.ObservationWrapper):
    """Adds the perception stack's maps, egocentric around the agent, to the observation:
    ``semantic_map`` (S, S) uint8 (class of the highest labelled voxel below 2 m per 5 cm cell, by
    the lifted labels (fused for the baselines),
    255 none) and ``nav_map`` (S, S) uint8 (0 free, 1 occupied, 2 unknown), rows along the
    agent's +y (left), columns along +x (forward) of the episode start frame, the agent at the
    centre. The maps are built from the same depth and 16x12 RGB the agent sees, by a 2D model."""

    def __init__(self, env: gym.Env, perception: str = "ours", size: int = 128):
        super().__init__(env)
        from envs.agents import ModularAgent

        # the maps are built as the missions build them: metric depth at the camera's own
        # 640x480 intrinsics and the 16x12 RGB image; any other mode would map garbage silently
        base = env.unwrapped
        mode = {
            "depth_size": (getattr(base, "depth_size", None), (640, 480)),
            "depth_format": (getattr(base, "depth_format", None), "float"),
            "normalize_depth": (getattr(base, "normalize_depth", None), False),
            "rgb_format": (getattr(base, "rgb_format", None), "image"),
        }
        off = [f"{k}={got!r}" for k, (got, want) in mode.items() if got != want]
        if off:
            raise ValueError(
                "SemanticMapObservation needs the env's default observations (640x480 metric depth, "
                f"16x12 RGB image), got {', '.join(off)}"
            )
        self.size = size
        self._agent = ModularAgent(perception)
        self.observation_space = spaces.Dict(
            {
                **env.observation_space.spaces,
                "semantic_map": spaces.Box(0, 255, (size, size), np.uint8),
                "nav_map": spaces.Box(0, 2, (size, size), np.uint8),
            }
        )

    def reset(self, **kwargs):
        self._agent.reset()
        return super().reset(**kwargs)

    def observation(self, obs: dict) -> dict:
        from sim.camera import CameraConfig

        a = self._agent
        (x, y, _), pose = a._pose(obs)
        a.navmap.mark_footprint(x, y)
        a.navmap.integrate(obs["depth"][..., 0], CameraConfig().K, pose)
        a._capture(obs, pose)
        spec = a.navmap.spec
        r, c = spec.to_cell(np.array([x, y]))
        h = self.size // 2
        # the lifted (or, for the baselines' mapping, fused) labels: refining every step would
        # cost more than the step
        sem = a.smap.topdown_on(spec, a.smap.labels("fused" if a.fusion else "lifted"))

        def window(grid: np.ndarray, fill: int) -> np.ndarray:
            out = np.full((self.size, self.size), fill, np.uint8)
            r0, c0 = r - h, c - h
            rs, cs = max(r0, 0), max(c0, 0)
            re, ce = min(r0 + self.size, grid.shape[0]), min(c0 + self.size, grid.shape[1])
            if rs < re and cs < ce:
                out[rs - r0 : re - r0, cs - c0 : ce - c0] = grid[rs:re, cs:ce]
            return out

        return {**obs, "semantic_map": window(sem, IGNORE), "nav_map": window(a.navmap.grid, 2)}


class DiscreteGoal(gym.Wrapper):
    """For RL libraries: ``objectgoal`` as a ``Discrete(NUM_CLASSES)`` index (Stable-Baselines3
    one-hot encodes a Discrete entry; a Box index would reach the policy as one float), and
    ``info["is_success"]`` on the last step of an episode (SB3 logs its mean as
    ``rollout/success_rate``)."""

    def __init__(self, env: gym.Env):
        super().__init__(env)
        from sim.classes import NUM_CLASSES

        self.observation_space = spaces.Dict(
            {**env.observation_space.spaces, "objectgoal": spaces.Discrete(NUM_CLASSES)}
        )

    @staticmethod
    def goal_index(obs: dict) -> dict:
        """An env observation with ``objectgoal`` as this wrapper gives it."""
        return {**obs, "objectgoal": int(obs["objectgoal"][0])}

    def reset(self, **kwargs):
        obs, info = self.env.reset(**kwargs)
        return self.goal_index(obs), info

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        if terminated or truncated:
            info = {**info, "is_success": bool(info["success"])}
        return self.goal_index(obs), reward, terminated, truncated, info
