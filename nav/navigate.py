"""Going somewhere: plan on the robot's nav map, follow, replan when stuck or blocked."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np

from nav.follower import FollowerConfig, follow_path, turn_to
from nav.navmap import NavMap, fallback_margins
from nav.planner import Planner, PlannerConfig
from sim.world import World


@dataclass
class NavigationResult:
    """status: ``reached``, or the last failure (a planner status, ``stuck``, ``collision``,
    ``max_steps``, ``max_replans``). plans: every planned path; plan_ms: their planning times;
    retraces: how often the base drove back along the way it came (``navigate_to``'s ``came_by``)."""

    status: str
    driven: float = 0.0
    collisions: int = 0
    plans: list[np.ndarray] = field(default_factory=list)
    plan_ms: list[float] = field(default_factory=list)
    trajectory: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    reason: str = ""
    retraces: int = 0

    @property
    def reached(self) -> bool:
        return self.status == "reached"


#: the longest way back (m) ``navigate_to`` drives along the base's trajectory: out of a pocket
#: through the gap it has just passed, not the whole mission's way round to a goal seen long ago
RETRACE_MAX_M = 3.0


def navigate_to(
    world: World,
    navmap: NavMap,
    goal: tuple[float, float, float],
    planner: PlannerConfig | None = None,
    follower: FollowerConfig | None = None,
    on_step: Callable[[World], None] | None = None,
    max_replans: int = 4,
    tight_margin: float | None = None,
    came_by: np.ndarray | list | None = None,
) -> NavigationResult:
    """Drive to ``goal`` (x, y, yaw). Each attempt plans on the map as it is now (``on_step``
    may keep updating it from the sensors), with unknown cells as the planner config says;
    if no plan exists on known free space, unknown space is tried once before giving up, and
    then, with ``tight_margin``, the map inflated by the base's radius plus that margin only,
    and last the known free space inflated by the radius plus ``KNOWN_MARGIN``
    (``nav.navmap.fallback_margins``),
    planned by the ``grid`` planner: the gaps that only the thin margins open are a cell or two
    wide, where a sampling planner spends its budget (seconds a query) and often times out.
    With ``came_by`` (the base's trajectory, (N, 2+) world xy, newest last; read when it is
    needed, so a list that ``on_step`` extends is up to date), when no plan
    exists even so, the base drives back along it once to its latest point in the goal's free
    region, if that is at most ``RETRACE_MAX_M`` back (``retrace``), grazing allowed, and plans
    again from there: its own bumps in a
    doorway it passed can close that doorway on the map (fresh scene 10007, the oracle: 15 of
    16 goals unreachable from the bathroom it had driven into)."""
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
        used = planner
        for margin, unknown in fallback_margins(tight_margin):
            if plan.ok:
                break
            used = thin_margin_planner(planner, margin, unknown)
            plan = plan_near(navmap, used, start, goal)
        if plan.ok and used.safety_margin is not None and used.safety_margin < navmap.config.safety_margin:
            # a plan on a thin margin hugs every obstacle it passes, and the follower, which
            # cuts corners, bumps into them: keep the thin margin for the gap that needs it only
            plan.path = centre_path(navmap, plan.path, used.safety_margin, used.unknown_is_free)
        result.plan_ms.append(plan.plan_ms)
        if not plan.ok and came_by is not None and not result.retraces:
            # the goal's region on the thin map (through unknown space, as exploration planned);
            # 4-connected: two regions that touch at a corner only are apart for the grid planner
            margin = planner.safety_margin if tight_margin is None else tight_margin
            region = navmap.reachable(
                goal[0], goal[1], unknown_is_free=True, safety_margin=margin, four_connected=True
            )
            back = retrace(
                world,
                navmap,
                came_by,
                follower,
                on_step,
                margin,
                within=region,
                graze=True,
                max_m=RETRACE_MAX_M,
            )
            if back is not None:
                result.retraces += 1
                result.driven += back.distance
                result.collisions += back.collisions
                trajs.append(back.trajectory)
                continue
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
        back_off(world)
    if trajs:
        result.trajectory = np.concatenate([t.reshape(-1, 3) for t in trajs])
    return result


#: how far (m) ``back_off`` moves the base away from what it touches: past the inflation of
#: the bumped cell (radius 0.18 m plus the 0.08 m margin) from a base that touches it
BACK_OFF_M = 0.1


def back_off(world: World, distance: float = BACK_OFF_M, speed: float = 0.2) -> None:
    """Before a replan: move the base ``distance`` straight away from where it touches the
    scene (the bump sensor's contact points), turned in place to face or to back along that
    direction, whichever is the smaller turn; with no contact, straight back. Reversing along
    the heading alone moved a base that had grazed something beside it a few cm along it, and
    every replan grazed it again (validation scenes 1000-1023: 4 of the oracle's 10 misses
    were five such collisions in a row)."""
    contacts = world.contact_points()
    sign = -1.0
    if len(contacts):
        p = world.pose
        cx, cy = contacts[:, :2].mean(0)
        away = math.atan2(p.y - cy, p.x - cx)
        ahead = math.atan2(math.sin(away - p.yaw), math.cos(away - p.yaw))
        sign = 1.0 if abs(ahead) <= math.pi / 2 else -1.0
        turn_to(world, away if sign > 0 else away + math.pi)
    for _ in range(math.ceil(distance / (speed * world.robot.control_dt))):
        world.step(sign * speed, 0.0)


def retrace(
    world: World,
    navmap: NavMap,
    trajectory: np.ndarray,
    follower: FollowerConfig | None = None,
    on_step: Callable[[World], None] | None = None,
    safety_margin: float | None = None,
    step: float = 0.05,
    within: np.ndarray | None = None,
    graze: bool = False,
    max_m: float | None = None,
):
    """Drive back along the base's own ``trajectory`` (N, 2+) world xy, newest last, to the
    latest point of it that is traversable on ``navmap`` (unknown as free, at the map's margin
    or ``safety_margin``) and, if given, inside ``within`` (a boolean mask of the grid's cells).
    For a base that drove into a pocket narrower than its inflated
    footprint (the map closed round it as it went): no plan starts there, and the nearest
    traversable cell may lie farther than ``plan_near`` looks, but the way it came in fits it.
    A bump ends the drive back unless ``graze`` (the follower cuts corners of the way in, and
    the doorway that closed the map is where it grazes). Returns the ``FollowResult``, or None
    when no such point exists, it is where the base stands, or the way back to it is longer
    than ``max_m`` (validation-range scene 9902 ended its exploration so with a quarter of the
    floor unseen)."""
    xy = np.asarray(trajectory, dtype=np.float64).reshape(len(trajectory), -1)[:, :2]
    if len(xy) == 0:
        return None
    ok = navmap.traversable_at(xy, unknown_is_free=True, safety_margin=safety_margin)
    if within is not None:
        cells = navmap.spec.to_cell(xy)
        on = navmap.spec.contains(cells)
        ok &= on
        ok[on] &= within[cells[on, 0], cells[on, 1]]
    ok = np.flatnonzero(ok)
    if len(ok) == 0 or ok[-1] == len(xy) - 1:
        return None
    back = xy[ok[-1] :][::-1]
    # the control steps are a few mm apart: keep one point every ``step`` and the end
    gaps = np.linalg.norm(np.diff(back, axis=0), axis=1)
    if max_m is not None and gaps.sum() > max_m:
        return None
    keep = np.flatnonzero(np.diff(np.floor(np.concatenate([[0.0], np.cumsum(gaps)]) / step), prepend=-1) > 0)
    path = back[np.union1d(keep, [len(back) - 1])]
    if len(path) < 2:
        path = np.vstack([[world.pose.x, world.pose.y], path])
    return follow_path(world, path, follower, on_step, stop_on_collision=not graze)


def centre_path(
    navmap: NavMap, path: np.ndarray, margin: float, unknown_is_free: bool = True, step: float = 0.05
) -> np.ndarray:
    """A path planned with the thin safety ``margin``, moved away from the obstacles it passes:
    resampled every ``step``, each inner point climbs the map's clearance field (bilinear, one
    cell a move, at most four moves, so a point moves no more than 0.2 m) until it has the
    map's usual margin or clearance stops growing. The ends stay where they were. The moved
    path is kept only if every point on it, checked every half ``step``, is still traversable at
    ``margin``; else the plan is returned as it was. Without it, a plan on the thin margin
    hugs walls along its whole length, not only in the gap that needed it, and the follower
    bumped into them (validation 1000-1023: collisions doubled with the thin-margin
    fallback)."""
    from scipy import ndimage

    xy = np.asarray(path, float)[:, :2]
    seg = np.linalg.norm(np.diff(xy, axis=0), axis=1)
    along = np.concatenate([[0.0], np.cumsum(seg)])
    if along[-1] <= 2 * step:
        return path
    s = np.linspace(0.0, along[-1], int(np.ceil(along[-1] / step)) + 1)
    pts = np.stack([np.interp(s, along, xy[:, 0]), np.interp(s, along, xy[:, 1])], 1)
    c = navmap.config
    clear = navmap.clearance(unknown_is_free)
    gy, gx = np.gradient(clear)
    want = c.robot_radius + c.safety_margin
    spec = navmap.spec

    def sample(field, p):  # bilinear at world points (cell centres at origin + (i + 0.5) res)
        rc = (p[:, ::-1] - np.asarray(spec.origin)[::-1]) / spec.resolution - 0.5
        return ndimage.map_coordinates(field, rc.T, order=1, mode="nearest")

    inner = pts[1:-1].copy()
    for _ in range(4):
        have = sample(clear, inner)
        g = np.stack([sample(gx, inner), sample(gy, inner)], 1)
        norm = np.linalg.norm(g, axis=1)
        move = (have < want) & (norm > 1e-6)
        if not move.any():
            break
        moved = inner + spec.resolution * g / np.maximum(norm, 1e-6)[:, None]
        better = move & (sample(clear, moved) > have)
        inner[better] = moved[better]
    new = np.vstack([pts[:1], inner, pts[-1:]])
    # the ends are the plan's (the base may stand in an inflation it brushed): check the rest
    check = np.vstack([inner, (new[1:-2] + new[2:-1]) / 2])
    if not navmap.traversable_at(check, unknown_is_free, margin).all():
        return path
    heading = np.arctan2(np.diff(new[:, 1]), np.diff(new[:, 0]))
    yaw = np.concatenate([heading, [float(np.asarray(path)[-1, 2])]])
    return np.column_stack([new, yaw])


def thin_margin_planner(planner: PlannerConfig, margin: float, unknown_is_free: bool = True) -> PlannerConfig:
    """``planner`` on the map inflated by the base's radius plus ``margin`` only, through
    unknown space unless told otherwise, with the ``grid`` planner: the gaps that only a thin
    margin opens are a cell or two wide, where sampling spends its budget. What every
    thin-margin fallback (``nav.navmap.fallback_margins``) plans with."""
    return replace(planner, planner="grid", unknown_is_free=unknown_is_free, safety_margin=margin)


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
