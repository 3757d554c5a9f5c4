"""Going somewhere: plan on the robot's nav map, follow, replan when stuck or blocked."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np

from nav.follower import FollowerConfig, follow_path
from nav.navmap import NavMap
from nav.planner import Planner, PlannerConfig
from sim.world import World


@dataclass
class NavigationResult:
    """status: ``reached``, or the last failure (a planner status, ``stuck``, ``collision``,
    ``max_steps``, ``max_replans``). plans: every planned path; plan_ms: their planning times."""

    status: str
    driven: float = 0.0
    collisions: int = 0
    plans: list[np.ndarray] = field(default_factory=list)
    plan_ms: list[float] = field(default_factory=list)
    trajectory: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    reason: str = ""

    @property
    def reached(self) -> bool:
        return self.status == "reached"


def navigate_to(
    world: World,
    navmap: NavMap,
    goal: tuple[float, float, float],
    planner: PlannerConfig | None = None,
    follower: FollowerConfig | None = None,
    on_step: Callable[[World], None] | None = None,
    max_replans: int = 4,
    tight_margin: float | None = None,
) -> NavigationResult:
    """Drive to ``goal`` (x, y, yaw). Each attempt plans on the map as it is now (``on_step``
    may keep updating it from the sensors), with unknown cells as the planner config says;
    if no plan exists on known free space, unknown space is tried once before giving up, and
    then, with ``tight_margin``, the map inflated by the base's radius plus that margin only."""
    planner = planner or PlannerConfig()
    result = NavigationResult("max_replans")
    trajs = []
    for attempt in range(max_replans + 1):
        p = world.pose
        start = (p.x, p.y, p.yaw)
        if math.hypot(goal[0] - p.x, goal[1] - p.y) <= (follower or FollowerConfig()).goal_tolerance:
            result.status = "reached"
            break
        plan = plan_near(navmap, planner, start, goal)
        if not plan.ok and not planner.unknown_is_free:
            plan = plan_near(navmap, replace(planner, unknown_is_free=True), start, goal)
        if not plan.ok and tight_margin is not None:
            tight = replace(planner, unknown_is_free=True, safety_margin=tight_margin)
            plan = plan_near(navmap, tight, start, goal)
        result.plan_ms.append(plan.plan_ms)
        if not plan.ok:
            result.status, result.reason = plan.status, plan.reason
            break
        result.plans.append(plan.path)
        # a bump ends the attempt: ``on_step`` may have put the obstacle on the map, so the
        # next plan goes round it
        f = follow_path(world, plan.path, follower, on_step, stop_on_collision=True)
        result.driven += f.distance
        result.collisions += f.collisions
        trajs.append(f.trajectory)
        if f.reached:
            result.status = "reached"
            break
        result.status, result.reason = f.status, f"attempt {attempt + 1}: {f.status}"
        for _ in range(3):  # back off before replanning
            world.step(-0.2, 0.0)
    if trajs:
        result.trajectory = np.concatenate([t.reshape(-1, 3) for t in trajs])
    return result


def plan_near(navmap: NavMap, config: PlannerConfig, start, goal):
    """A ``PlanResult`` from ``start`` to ``goal`` (x, y, yaw) on the map as it is: from
    ``start``, or, when the base stands inside an obstacle's inflation (it
    brushed past it), from the nearest traversable cell, with the base's own position
    prepended to the path; likewise to the nearest traversable cell of ``goal``."""
    free = {"unknown_is_free": config.unknown_is_free, "safety_margin": config.safety_margin}
    near = navmap.nearest_traversable(start[0], start[1], **free)
    # the map may have grown round the goal since it was chosen: go to the nearest free cell
    goal_near = navmap.nearest_traversable(goal[0], goal[1], 0.3, **free)
    if goal_near is not None:
        goal = (goal_near[0], goal_near[1], goal[2])
    planner = Planner(navmap, config)
    if near is None or near == (start[0], start[1]):
        return planner.plan(start, goal)
    plan = planner.plan((near[0], near[1], start[2]), goal)
    if plan.ok:
        plan.path = np.vstack([[start[0], start[1], start[2]], plan.path])
    return plan
