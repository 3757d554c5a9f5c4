"""Agents that act through ``privnav/ObjectNav-v0``, and their evaluation (``privnav eval-agent``).

``ModularAgent`` is the nav issue's pipeline behind the env's interface: from each
observation (depth, 16x12 RGB, gps, compass) it updates its own semantic map and nav map
in the episode's start frame, looks around first, then heads for the best goal candidate
of the goal class (or, while there is none, the nearest frontier), planning with OMPL and
turning the path into STOP / MOVE_FORWARD / TURN_LEFT / TURN_RIGHT; it stops at the goal.
``RandomAgent`` is the floor. A trained Stable-Baselines3 policy (``envs.rl.SB3Agent``) is
the third kind. Each agent makes the env it acts in (``make_env``): the modular agent's
perception reads 640x480 float depth, the others take the agents' mode (``AGENT_MODE``).
"""

from __future__ import annotations

import math
import time

import numpy as np

from envs.mission import bar_for, confidence_bars
from envs.objectnav import (
    AGENT_MODE,
    FORWARD_STEP,
    MOVE_FORWARD,
    STOP,
    TURN_ANGLE,
    TURN_LEFT,
    TURN_RIGHT,
    ObjectNavEnv,
)
from sim.classes import CLASS_NAMES

#: where no frontier is left, exploration goes on with frontier regions down to this many cells
#: and frontier cells this near (m) an earlier viewpoint; where no cluster passes even a bar of
#: 0, one of this many voxels is the guess (the steps left would otherwise be lost to a STOP)
FINE_FRONTIER_CELLS, FINE_VISITED_RADIUS, GUESS_MIN_VOXELS = 3, 0.4, 10


class RandomAgent:
    """Uniform over MOVE_FORWARD / TURN_LEFT / TURN_RIGHT; STOPs with probability 2%."""

    def __init__(self, seed: int = 0):
        self.rng = np.random.default_rng(seed)

    def make_env(self, **kwargs) -> ObjectNavEnv:
        """The env it acts in (the agents' mode: it reads nothing, so the cheapest render)."""
        return ObjectNavEnv(**{**AGENT_MODE, **kwargs})

    def reset(self) -> None:
        pass

    def act(self, obs: dict) -> int:
        if self.rng.random() < 0.02:
            return STOP
        return int(self.rng.choice([MOVE_FORWARD, TURN_LEFT, TURN_RIGHT]))


class ModularAgent:
    """Map, explore, ground, plan, follow: a mission's pipeline as a Gymnasium agent.

    As in a mission (``envs.mission``): it looks around (``headings`` frames, a TURN_LEFT each),
    lifting each frame's 2D predictions into its semantic map; then grounds the goal class
    under the mission's mapping (``refine3d`` for ``ours``, with the shipped set's confidence
    bar, ``envs.mission.confidence_bars``) and heads for the best reachable candidate, or, while
    there is none, for the nearest reachable frontier of its own nav map, where it looks around
    again. Depth updates the nav map at every step; a MOVE_FORWARD that does not move marks the
    cell ahead occupied. Paths are planned with OMPL on the nav map (unknown space free) and
    followed as TURN_LEFT / TURN_RIGHT / MOVE_FORWARD; it STOPs at the candidate's goal, or when
    no frontier is left. Everything is in the episode's start frame, from gps and compass.

    A goal it makes no headway to (``stall_steps`` actions without getting 0.1 m nearer) is
    given up for the next, or, within ``near`` m of an object goal, stopped at: the base is as
    near as the furniture lets it. Each episode plans with the same OMPL seeds (``seed``).

    Where the nav map's inflation closes every way to a goal or a frontier (a narrow doorway
    of its own map), it tries again on the map inflated by ``tight_margin`` only, as a
    mission's ``tight_margin`` does; once no frontier is left it goes on to small openings
    and to floor beside earlier viewpoints (``FINE_FRONTIER_CELLS``), and only then guesses.
    The path is followed towards its first point a forward step ahead of the point nearest
    the base (``follow_step``). It is kept while it stays usable (``path_usable``): a plan is
    made for a new goal, when the map has closed the path ahead, when the base has left it,
    and at the latest every ``replan_every`` actions (None: never for age alone); planning was
    half of the agent's time when it replanned every 4 actions.

    perception: a 2D model name (it sees depth and the 16x12 RGB only); backend: its inference
    backend. stop_distance: STOP this close to the goal (m).
    """

    def __init__(
        self,
        perception: str = "ours",
        backend: str = "torch",
        headings: int = 12,
        replan_every: int | None = None,
        stop_distance: float = 0.3,
        stall_steps: int = 24,
        near: float = 0.6,
        tight_margin: float | None = 0.04,
        seed: int = 0,
    ):
        from perception.evaluate3d import default_mapping, load_refiners, predictor_for, reads_fusion
        from perception.semantic_map import SemanticMap

        if perception == "oracle":
            raise ValueError("the env's observations carry no labels: the modular agent needs a 2D model")
        self.mapping = default_mapping(perception)
        self.fusion = reads_fusion(self.mapping)
        # lifting reads every stride-th pixel: predict only those, unless fusion reads the rest
        self._predict = predictor_for(perception, backend, 1 if self.fusion else SemanticMap().stride)
        self._refiner = load_refiners([self.mapping]).get(self.mapping)
        self.min_confidence = bar_for(confidence_bars(), self.mapping, perception)
        self.headings, self.replan_every, self.stop_distance = headings, replan_every, stop_distance
        self.stall_steps, self.near, self.seed = stall_steps, near, seed
        self.tight_margin = tight_margin
        from nav.planner import PlannerConfig

        self.planner = PlannerConfig(unknown_is_free=True)
        # the fallback for a goal the usual inflation closes off (None: none)
        self.tight_planner = (
            None if tight_margin is None else PlannerConfig(unknown_is_free=True, safety_margin=tight_margin)
        )
        self.reset()

    def make_env(self, **kwargs) -> ObjectNavEnv:
        """The env it acts in: the sensor's 640x480 float depth, which its 2D model reads."""
        return ObjectNavEnv(**kwargs)

    def reset(self) -> None:
        from nav.navmap import NavMap, NavMapConfig
        from nav.planner import seed_ompl
        from perception.semantic_map import SemanticMap

        seed_ompl(self.seed)
        self.smap = SemanticMap()
        self.navmap = NavMap((0.0, 0.0), NavMapConfig())
        self.steps, self.path, self.goal, self.is_object = 0, None, None, False
        self.planned_at, self.path_margin = 0, None  # the step of the last plan, its margin
        self.looks_left, self.visited, self.last = self.headings, [(0.0, 0.0)], None
        self.unreachable: list[tuple[float, float]] = []  # object goals no plan reached
        self.plans: list[str] = []  # each plan's status
        self.best = (math.inf, 0)  # nearest the current goal has been, and at which step

    def _pose(self, obs: dict):
        from sim.world import BasePose, RobotConfig, camera_pose

        x, y = (float(v) for v in obs["gps"])
        yaw = float(obs["compass"][0])
        return (x, y, yaw), camera_pose(BasePose(x, y, yaw), RobotConfig())

    def _capture(self, obs: dict, pose: np.ndarray) -> None:
        """One frame's 2D predictions into the semantic map (lifted; fused too where the
        mapping reads fusion)."""
        from perception.mapping import SurveyFrame
        from sim.camera import CameraConfig

        depth = obs["depth"][..., 0]
        K = CameraConfig().K
        probs, feats = self._predict(SurveyFrame(depth, obs["rgb"], pose, K, None, None))
        self.smap.integrate(depth, K, pose, probs, feats, obs["rgb"])
        if self.fusion:
            self.smap.fuse_view(depth, K, pose, probs)

    def _choose_goal(self, xy, cls: str) -> None:
        """The best reachable candidate of ``cls`` under the mapping, else the nearest
        reachable frontier (``_next_frontier``); with no frontier left, the most confident
        cluster of ``cls`` whatever its confidence, then whatever its size down to
        ``GUESS_MIN_VOXELS`` (a guess scores no worse than stopping elsewhere), else nothing
        (``goal`` None: STOP)."""
        from perception.evaluate3d import voxel_predictions

        # the refinement runs once per choice, for the bar and for the fallback below
        predictions = voxel_predictions(self.smap, self.mapping, self._refiner) if len(self.smap) else None
        found = self._candidates(xy, cls, predictions, self.min_confidence)
        if found:
            self._set_goal(found[0].goal, True)
            return
        self._next_frontier(xy)
        if self.goal is None:
            found = self._candidates(xy, cls, predictions, 0.0) or self._candidates(
                xy, cls, predictions, 0.0, GUESS_MIN_VOXELS
            )
            if found:
                self._set_goal(found[0].goal, True)

    def _candidates(self, xy, cls: str, predictions, min_confidence, min_voxels: int = 40) -> list:
        from nav.goals import goal_candidates

        if predictions is None:
            return []
        labels, probs = predictions
        found = goal_candidates(
            self.smap,
            self.navmap,
            cls,
            xy,
            labels,
            probs,
            min_voxels=min_voxels,
            min_confidence=min_confidence,
        )
        return [g for g in found if all(math.dist(g.goal[:2], u) > 0.3 for u in self.unreachable)]

    def _look(self, obs: dict, pose: np.ndarray, xy, cls: str) -> int | None:
        """A look-around step: a frame into the map, then TURN_LEFT until ``headings`` frames
        are in; after the last, the goal is chosen again (None: go on following)."""
        self._capture(obs, pose)
        self.looks_left -= 1
        if self.looks_left > 0:
            return TURN_LEFT
        self._choose_goal(xy, cls)
        return None

    def act(self, obs: dict) -> int:
        from sim.camera import CameraConfig

        (x, y, yaw), pose = self._pose(obs)
        last = self.last
        if last is not None and last[2] == MOVE_FORWARD and math.hypot(x - last[0], y - last[1]) < 0.05:
            # blocked: something the depth missed is ahead
            self.navmap.mark_occupied(np.array([[x + 0.35 * math.cos(yaw), y + 0.35 * math.sin(yaw)]]))
            self.path = None
        self.navmap.mark_footprint(x, y)
        self.navmap.integrate(obs["depth"][..., 0], CameraConfig().K, pose)
        self.steps += 1
        cls = CLASS_NAMES[int(obs["objectgoal"][0])]
        action = self._act((x, y, yaw), pose, obs, cls)
        self.last = (x, y, action)
        return action

    def _act(self, xyyaw, pose, obs, cls) -> int:
        from nav.navigate import plan_near

        x, y, yaw = xyyaw
        if self.looks_left > 0:
            a = self._look(obs, pose, (x, y), cls)
            if a is not None:
                return a
        for _ in range(3):  # a goal that cannot be planned to is given up for the next
            if self.goal is None:
                return STOP
            d = math.hypot(self.goal[0] - x, self.goal[1] - y)
            if self.is_object and d <= self.stop_distance:
                return STOP
            if d < self.best[0] - 0.1:
                self.best = (d, self.steps)
            elif self.steps - self.best[1] > self.stall_steps:  # no headway
                if self.is_object and d <= self.near:
                    return STOP
                self._give_up((x, y), cls)
                continue
            if not self.is_object and d <= 0.3:  # at the frontier: look around there
                self.looks_left = self.headings
                return self._look(obs, pose, (x, y), cls) or TURN_LEFT
            if not self._keep_path((x, y)):
                config = self.planner
                plan = plan_near(self.navmap, config, (x, y, yaw), self.goal)
                if not plan.ok and self.tight_planner is not None:  # a gap the inflation closes
                    config = self.tight_planner
                    plan = plan_near(self.navmap, config, (x, y, yaw), self.goal)
                self.plans.append(plan.status)
                self.path = plan.path[:, :2] if plan.ok else None
                self.planned_at, self.path_margin = self.steps, config.safety_margin
            if self.path is not None:
                break
            self._give_up((x, y), cls)
        else:
            return TURN_LEFT
        return follow_step(self.path, xyyaw, self._last_action())

    def _keep_path(self, xy) -> bool:
        """Whether the current path is followed on without a new plan."""
        if self.path is None:
            return False
        if self.replan_every is not None and self.steps - self.planned_at >= self.replan_every:
            return False
        return path_usable(self.path, xy, lambda p: self.navmap.traversable_at(p, True, self.path_margin))

    def _last_action(self) -> int | None:
        return None if self.last is None else self.last[2]

    def _give_up(self, xy, cls: str) -> None:
        """The current goal cannot be reached: choose again without it (a frontier stays
        visited)."""
        if self.is_object:
            self.unreachable.append(self.goal[:2])
        self._choose_goal(xy, cls)

    def _next_frontier(self, xy) -> None:
        from nav.explore import next_frontier

        f = next_frontier(self.navmap, xy, self.visited)
        if f is None and self.tight_margin is not None:  # behind a gap the inflation closes
            f = next_frontier(self.navmap, xy, self.visited, safety_margin=self.tight_margin)
        if f is None:  # small openings, and floor just beside earlier viewpoints
            f = next_frontier(
                self.navmap,
                xy,
                self.visited,
                min_cells=FINE_FRONTIER_CELLS,
                visited_radius=FINE_VISITED_RADIUS,
                safety_margin=self.tight_margin,
            )
        self._set_goal(None if f is None else (f[0], f[1], 0.0), False)
        if f is not None:
            self.visited.append(f)

    def _set_goal(self, goal, is_object: bool) -> None:
        self.goal, self.is_object, self.path = goal, is_object, None
        self.best = (math.inf, self.steps)


def turn_towards(bearing: float, last_action: int | None = None) -> int | None:
    """The turn that brings a bearing (rad, from the heading) nearer, or None when it is within
    half a turn, or when the turn would undo ``last_action``: a turn of the physics is a little
    more than ``TURN_ANGLE``, so a bearing just past half of it either way had the base turn
    back and forth for ever."""
    err = math.atan2(math.sin(bearing), math.cos(bearing))
    if abs(err) <= TURN_ANGLE / 2:
        return None
    turn = TURN_LEFT if err > 0 else TURN_RIGHT
    undo = TURN_RIGHT if turn == TURN_LEFT else TURN_LEFT
    if abs(err) < TURN_ANGLE and last_action == undo:
        return None
    return turn


#: a path is planned again once the base is this far (m) from its nearest point
OFF_PATH = 0.5


def path_usable(path: np.ndarray, xy, is_free) -> bool:
    """Whether a path (N, 2+) can still be followed from ``xy``: the base is within ``OFF_PATH``
    of it, and every point past the one nearest the base is free (``is_free``: (M, 2) points ->
    (M,) bool, the map as it is now; the nearest point is skipped, as a path planned from
    inside an obstacle's inflation starts at the base's own position)."""
    d = np.hypot(path[:, 0] - xy[0], path[:, 1] - xy[1])
    nearest = int(np.argmin(d))
    if d[nearest] > OFF_PATH:
        return False
    ahead = path[nearest + 1 :, :2]
    return bool(np.all(is_free(ahead))) if len(ahead) else True


def follow_step(path: np.ndarray, xyyaw, last_action: int | None = None) -> int:
    """The env action that follows a path (N, 2+) from the pose (x, y, yaw): towards its first
    point at least one forward step ahead, past the point of the path nearest the base (the
    path's start lies behind once the base has moved along it), turning first where the
    bearing is more than half a turn off (``turn_towards``)."""
    x, y, yaw = xyyaw
    d = np.hypot(path[:, 0] - x, path[:, 1] - y)
    nearest = int(np.argmin(d))
    ahead = nearest + np.flatnonzero(d[nearest:] >= FORWARD_STEP)
    tx, ty = path[ahead[0], :2] if len(ahead) else path[-1, :2]
    return turn_towards(math.atan2(ty - y, tx - x) - yaw, last_action) or MOVE_FORWARD


def make_agent(agent: str, perception: str = "ours", seed: int = 0):
    """``modular``, ``random`` or ``sb3:DIR`` (a run folder of ``privnav train-agent``)."""
    if agent == "modular":
        return ModularAgent(perception)
    if agent == "random":
        return RandomAgent(seed)
    if agent.startswith("sb3:"):
        from envs.rl import SB3Agent

        return SB3Agent(agent[4:], seed=seed)
    raise ValueError(f"--agent must be modular, random or sb3:DIR, got {agent!r}")


def evaluate_agent(
    episodes: str,
    agent: str = "modular",
    perception: str = "ours",
    limit: int = 0,
    max_steps: int = 500,
    progress: bool = True,
    seed: int = 0,
) -> dict:
    """Mean success, SPL, soft SPL and final distance to goal of an agent over an episode file,
    and its env steps per second (acting included)."""
    from tqdm import tqdm

    from envs.episodes import load_episodes

    eps = load_episodes(episodes)
    n = len(eps) if limit <= 0 else min(limit, len(eps))
    policy = make_agent(agent, perception, seed)
    env = policy.make_env(episodes=episodes, max_steps=max_steps)
    rows, steps, t0 = [], 0, time.perf_counter()
    for _ in tqdm(range(n), desc=f"eval-agent ({agent})", unit="episode", disable=not progress):
        obs, info = env.reset()
        policy.reset()
        done = False
        while not done:
            obs, _, term, trunc, info = env.step(policy.act(obs))
            done = term or trunc
            steps += 1
        rows.append(info)
    elapsed = time.perf_counter() - t0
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
        "steps": steps,
        "steps_per_s": steps / elapsed,
        "max_steps": max_steps,
        "per_episode": [
            {
                k: r[k]
                for k in ("episode_id", "object_category", "success", "spl", "soft_spl", "distance_to_goal")
            }
            for r in rows
        ],
    }
