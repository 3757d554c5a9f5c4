"""Path following on the MuJoCo base: pure pursuit turned into (linear, angular) commands.

The follower steers towards a look-ahead point on the path, slows down when the
heading error is large (a differential drive turns in place), and stops within
``goal_tolerance`` of the end. It reports being stuck (no progress over a window
of steps) and collisions, so the caller can replan; ``navigate_to`` does that.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from sim.world import World


@dataclass(frozen=True)
class FollowerConfig:
    """lookahead: pure-pursuit distance (m). speed: cruise speed (m/s). turn_gain: angular
    command per rad of heading error. goal_tolerance: stop this close to the end (m).
    stuck_steps, stuck_progress: stuck if what is left of the path (from its point nearest the
    base) shrinks by less than this over that many steps. max_steps: give up after this many control steps."""

    lookahead: float = 0.35
    speed: float = 0.5
    turn_gain: float = 2.0
    goal_tolerance: float = 0.15
    stuck_steps: int = 30
    stuck_progress: float = 0.05
    max_steps: int = 1500


@dataclass
class FollowResult:
    """status: ``reached``, ``stuck``, ``collision`` or ``max_steps``."""

    status: str
    steps: int
    distance: float  # driven (m)
    collisions: int
    trajectory: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))

    @property
    def reached(self) -> bool:
        return self.status == "reached"


def _wrap(a: float) -> float:
    return math.atan2(math.sin(a), math.cos(a))


def follow_path(
    world: World,
    path: np.ndarray,
    config: FollowerConfig | None = None,
    on_step: Callable[[World], None] | None = None,
    stop_on_collision: bool = True,
) -> FollowResult:
    """Drive ``world``'s base along ``path`` (N, 2+) world xy; ``on_step`` is called after
    every control step (e.g. to sense and map)."""
    c = config or FollowerConfig()
    path = np.asarray(path, dtype=np.float64)[:, :2]
    if len(path) == 0:
        raise ValueError("path is empty")
    seg = np.linalg.norm(np.diff(path, axis=0), axis=1)
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    total = cum[-1]
    traj, driven, collisions = [], 0.0, 0
    progress_hist: list[float] = []
    last = world.pose
    for step in range(c.max_steps):
        p = world.pose
        here = np.array([p.x, p.y])
        # progress along the path: its point nearest the base
        gaps = np.linalg.norm(path - here, axis=1)
        near = int(np.argmin(gaps))
        s_near = cum[near]
        to_go = float(gaps[-1])
        # what is left to drive, along the path: the straight line to its end did not shrink
        # on a detour (a path that leaves the goal behind first), and five such "stuck"
        # attempts ended a query (validation scene 1007)
        left = total - s_near + float(gaps[near])
        if to_go <= c.goal_tolerance:
            return FollowResult("reached", step, driven, collisions, np.array(traj).reshape(-1, 3))
        target_s = min(s_near + c.lookahead, total)
        k = min(int(np.searchsorted(cum, target_s)), len(path) - 1)
        target = path[k] if to_go > c.lookahead else path[-1]
        err = _wrap(math.atan2(target[1] - p.y, target[0] - p.x) - p.yaw)
        linear = c.speed * max(0.0, math.cos(err)) ** 4 * min(1.0, to_go / c.lookahead + 0.3)
        touched = world.step(linear, c.turn_gain * err)
        collisions += int(touched)
        now = world.pose
        driven += math.hypot(now.x - last.x, now.y - last.y)
        last = now
        traj.append((now.x, now.y, now.yaw))
        if on_step is not None:
            on_step(world)
        if touched and stop_on_collision:
            return FollowResult("collision", step + 1, driven, collisions, np.array(traj))
        progress_hist.append(left)
        if len(progress_hist) > c.stuck_steps:
            if progress_hist[-c.stuck_steps - 1] - left < c.stuck_progress:
                return FollowResult("stuck", step + 1, driven, collisions, np.array(traj))
    return FollowResult("max_steps", c.max_steps, driven, collisions, np.array(traj).reshape(-1, 3))


def turn_to(world: World, yaw: float, tolerance: float = 0.05, max_steps: int = 60) -> int:
    """Turn in place to ``yaw``; returns the control steps taken."""
    for step in range(max_steps):
        err = _wrap(yaw - world.pose.yaw)
        if abs(err) <= tolerance:
            return step
        world.step(0.0, float(np.clip(3.0 * err, -world.robot.max_angular, world.robot.max_angular)))
    return max_steps
