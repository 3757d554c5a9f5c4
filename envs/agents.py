"""Agents that act through ``privnav/ObjectNav-v0``, and their evaluation (``privnav eval-agent``).

``ModularAgent`` is the nav issue's pipeline behind the env's interface: from each
observation (depth, 16x12 RGB, gps, compass) it updates its own semantic map and nav map
in the episode's start frame, looks around first, then heads for the best goal candidate
of the goal class (or, while there is none, the nearest frontier), planning with OMPL and
turning the path into STOP / MOVE_FORWARD / TURN_LEFT / TURN_RIGHT; it stops at the goal.
``RandomAgent`` is the floor.
"""

from __future__ import annotations

import math

import numpy as np

from envs.mission import MIN_CONFIDENCE
from envs.objectnav import MOVE_FORWARD, STOP, TURN_ANGLE, TURN_LEFT, TURN_RIGHT
from sim.classes import CLASS_NAMES


class RandomAgent:
    """Uniform over MOVE_FORWARD / TURN_LEFT / TURN_RIGHT; STOPs with probability 2%."""

    def __init__(self, seed: int = 0):
        self.rng = np.random.default_rng(seed)

    def reset(self) -> None:
        pass

    def act(self, obs: dict) -> int:
        if self.rng.random() < 0.02:
            return STOP
        return int(self.rng.choice([MOVE_FORWARD, TURN_LEFT, TURN_RIGHT]))


class ModularAgent:
    """Map, ground, plan, follow: privnav's modular pipeline as a Gymnasium agent.

    perception: a 2D model name (it sees depth and the 16x12 RGB only). replan_every: actions
    between plans. stop_distance: STOP this close to the chosen goal (m)."""

    def __init__(self, perception: str = "ours", replan_every: int = 4, stop_distance: float = 0.3):
        from perception.evaluate3d import predictor_for

        if perception == "oracle":
            raise ValueError("the env's observations carry no labels: the modular agent needs a 2D model")
        self._predict = predictor_for(perception)
        self.replan_every, self.stop_distance = replan_every, stop_distance
        self.reset()

    def reset(self) -> None:
        from nav.navmap import NavMap, NavMapConfig
        from perception.semantic_map import SemanticMap

        self.smap = SemanticMap()
        self.navmap = NavMap((0.0, 0.0), NavMapConfig())
        self.steps, self.path, self.goal, self.visited = 0, None, None, []

    def _pose(self, obs: dict):
        from sim.world import BasePose, RobotConfig, camera_pose

        x, y = (float(v) for v in obs["gps"])
        yaw = float(obs["compass"][0])
        return (x, y, yaw), camera_pose(BasePose(x, y, yaw), RobotConfig())

    def _integrate(self, obs: dict, pose: np.ndarray) -> None:
        from perception.mapping import SurveyFrame
        from sim.camera import CameraConfig

        depth = obs["depth"][..., 0]
        K = CameraConfig().K
        probs, feats = self._predict(SurveyFrame(depth, obs["rgb"], pose, K, None, None))
        self.smap.integrate(depth, K, pose, probs, feats, obs["rgb"])
        self.smap.fuse_view(depth, K, pose, probs)
        self.navmap.integrate(depth, K, pose)

    def _choose_goal(self, xy, cls: str):
        from nav.explore import next_frontier
        from nav.goals import goal_candidates

        if len(self.smap):
            cands = [
                c
                for c in goal_candidates(
                    self.smap,
                    self.navmap,
                    cls,
                    xy,
                    labels=self.smap.labels("fused"),
                    probabilities=self.smap.probabilities("fused"),
                    min_confidence=MIN_CONFIDENCE["fused"],
                )
                if c.reachable
            ]
            if cands:
                return cands[0].goal, True
        f = next_frontier(self.navmap, xy, self.visited)
        if f is not None:
            self.visited.append(f)
            return (f[0], f[1], 0.0), False
        return None, False

    def act(self, obs: dict) -> int:
        from nav.planner import Planner, PlannerConfig

        (x, y, yaw), pose = self._pose(obs)
        self.navmap.mark_footprint(x, y)
        self._integrate(obs, pose)
        self.steps += 1
        if self.steps <= round(2 * math.pi / TURN_ANGLE):  # look around first
            return TURN_LEFT
        cls = CLASS_NAMES[int(obs["objectgoal"][0])]
        if self.path is None or self.steps % self.replan_every == 0:
            self.goal, is_object = self._choose_goal((x, y), cls)
            self.is_object = is_object
            if self.goal is None:
                return STOP
            plan = Planner(self.navmap, PlannerConfig(unknown_is_free=True)).plan((x, y, yaw), self.goal)
            self.path = plan.path[:, :2] if plan.ok else None
            if self.path is None:
                return TURN_LEFT
        if self.is_object and math.hypot(self.goal[0] - x, self.goal[1] - y) <= self.stop_distance:
            return STOP
        # the first waypoint at least one forward step ahead
        d = np.hypot(self.path[:, 0] - x, self.path[:, 1] - y)
        ahead = np.flatnonzero(d >= 0.25)
        tx, ty = self.path[ahead[0]] if len(ahead) else self.path[-1]
        err = math.atan2(
            math.sin(math.atan2(ty - y, tx - x) - yaw), math.cos(math.atan2(ty - y, tx - x) - yaw)
        )
        if abs(err) > TURN_ANGLE / 2:
            return TURN_LEFT if err > 0 else TURN_RIGHT
        if not self.is_object and math.hypot(self.goal[0] - x, self.goal[1] - y) <= 0.3:
            self.path = None  # frontier reached: choose again
            return TURN_LEFT
        return MOVE_FORWARD


def evaluate_agent(
    episodes: str,
    agent: str = "modular",
    perception: str = "ours",
    limit: int = 0,
    max_steps: int = 500,
    progress: bool = True,
) -> dict:
    """Mean success, SPL, soft SPL and final distance to goal of an agent over an episode file."""
    from tqdm import tqdm

    from envs.episodes import load_episodes
    from envs.objectnav import ObjectNavEnv

    eps = load_episodes(episodes)
    n = len(eps) if limit <= 0 else min(limit, len(eps))
    if agent == "modular":
        policy = ModularAgent(perception)
    elif agent == "random":
        policy = RandomAgent()
    else:
        raise ValueError(f"--agent must be modular or random, got {agent!r}")
    env = ObjectNavEnv(episodes=episodes, max_steps=max_steps)
    rows = []
    for _ in tqdm(range(n), desc=f"eval-agent ({agent})", unit="episode", disable=not progress):
        obs, info = env.reset()
        policy.reset()
        done = False
        while not done:
            obs, _, term, trunc, info = env.step(policy.act(obs))
            done = term or trunc
        rows.append(info)
    env.close()

    def mean(k):
        return float(np.mean([r[k] for r in rows]))

    return {
        "agent": agent,
        "episodes": n,
        "success": mean("success"),
        "spl": mean("spl"),
        "soft_spl": mean("soft_spl"),
        "distance_to_goal": mean("distance_to_goal"),
        "per_episode": [
            {
                k: r[k]
                for k in ("episode_id", "object_category", "success", "spl", "soft_spl", "distance_to_goal")
            }
            for r in rows
        ],
    }
