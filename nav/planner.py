"""Path planning on the navigation map with OMPL (the ``ompl`` 2.x wheel, nanobind API).

The state space is SE2 (a differential-drive base: position and heading; Dubins
or Reeds-Shepp for car-like bases), bounded by the map. A state is valid where
the inflated map lets the base's centre be. The objective is path length; the
solution is simplified (shortcutting, smoothing) and densified. Every outcome is
a ``PlanResult`` whose ``status`` names what happened: a failure is a status
with its reason, never an exception out of OMPL.

Nothing here waits on the clock: the search stops on an iteration budget (OMPL's
termination condition is asked once per planner iteration, and counts), so the same
seed gives the same path on a quiet and on a loaded machine. ``plan_ms`` is measured,
never used to decide.
"""

from __future__ import annotations

import functools
import math
import time
from dataclasses import dataclass, field

import numpy as np

from nav.navmap import NavMap, capped_distance

#: OMPL's PRM* is not offered: it grows its roadmap in a second thread, so neither an iteration
#: budget (asked from two threads) nor its paths would repeat for a seed. ``grid`` is the
#: shortest 4-connected route through the map's free cells (scikit-image's minimum-cost
#: path), shortcut by OMPL's path simplifier: complete on the grid, so it passes the one-cell
#: gaps of a thin-margin map where a sampling planner spends its whole budget (the narrow
#: passage problem), in milliseconds; SE2 only.
PLANNERS = ("rrtconnect", "rrtstar", "bitstar", "informedrrtstar", "grid")
SPACES = ("se2", "dubins", "reedsshepp")


@dataclass(frozen=True)
class PlannerConfig:
    """planner: one of PLANNERS. space: one of SPACES (turning_radius for the car-like ones).
    max_iterations: the search budget of one query, in planner iterations (never seconds, so
    that a loaded machine plans the same path): a plan is only attempted when the map shows
    start and goal in one free region, and narrow doorways of a robot-built map can take a
    sampling planner many iterations; past the budget the answer is ``timeout``. 100,000 was
    chosen on validation scenes 1004 and 1007: 20,000 left 4 queries of scene 1007 in
    ``timeout`` (and its recall at 0.33, against 0.80), 300,000 changed nothing more. The
    asymptotically optimal planners (rrtstar, bitstar, informedrrtstar) refine until the
    budget is spent, so give them a smaller one.
    unknown_is_free: plan through unknown cells (exploration).
    safety_margin: the inflation beyond the base's radius to plan with (m; None: the nav map's
    own, ``NavMapConfig.safety_margin``): exploration plans with a smaller one through a gap
    that the usual margin closes.
    check_step: motion validity check step (m; a tenth of a cell: a segment cuts no more of a
    blocked cell's corner than that).
    simplify: shortcut and smooth the solution. waypoint_spacing: densified path spacing (m)."""

    planner: str = "rrtconnect"
    space: str = "se2"
    turning_radius: float = 0.3
    max_iterations: int = 100_000
    unknown_is_free: bool = False
    safety_margin: float | None = None
    check_step: float = 0.005
    simplify: bool = True
    waypoint_spacing: float = 0.1

    def __post_init__(self) -> None:
        if self.planner not in PLANNERS:
            raise ValueError(f"planner must be one of {PLANNERS}, got {self.planner!r}")
        if self.space not in SPACES:
            raise ValueError(f"space must be one of {SPACES}, got {self.space!r}")
        if self.planner == "grid" and self.space != "se2":
            raise ValueError(f"the grid planner plans straight segments: space se2 only, got {self.space!r}")
        if isinstance(self.max_iterations, bool) or not isinstance(self.max_iterations, int):
            raise TypeError(f"max_iterations must be an int, got {self.max_iterations!r}")
        if self.max_iterations < 1:
            raise ValueError(f"max_iterations must be >= 1, got {self.max_iterations}")
        if self.safety_margin is not None and not 0.0 <= self.safety_margin <= 0.5:
            raise ValueError(f"safety_margin must be in [0, 0.5] m, got {self.safety_margin}")
        if not 0 < self.check_step <= 0.1:
            raise ValueError(f"check_step must be in (0, 0.1] m, got {self.check_step}")


@dataclass
class PlanResult:
    """status: ``solved``, or why not: ``invalid_start``, ``invalid_goal``, ``unreachable``
    (start and goal in different free components), ``timeout``. path: (N, 3) x, y, yaw."""

    status: str
    path: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    length: float = 0.0
    plan_ms: float = 0.0
    reason: str = ""

    @property
    def ok(self) -> bool:
        return self.status == "solved"


def _quiet_ompl() -> None:
    from ompl import util as ou

    ou.setLogLevel(ou.LOG_ERROR)


_next_seed: int | None = None


def seed_ompl(seed: int | None) -> None:
    """Make planning repeat exactly: after this, the k-th Planner built samples from seed
    ``seed + k``, whatever ran before in the process (OMPL hands each new planner a seed from
    one process-wide generator, which ``Planner`` reseeds just before building its own).
    ``None`` returns to OMPL's own seeding."""
    global _next_seed
    _next_seed = None if seed is None else int(seed)


def _reseed_ompl() -> None:
    global _next_seed
    if _next_seed is None:
        return
    from ompl import util as ou

    level = ou.getLogLevel()
    ou.setLogLevel(ou.LOG_NONE)  # OMPL logs an error when reseeding after its first planner
    ou.RNG.setSeed(_next_seed + 1)  # 0 would mean "random" to OMPL
    ou.setLogLevel(level)
    _next_seed += 1


def path_length(xy: np.ndarray) -> float:
    """Length (m) of a polyline (N, 2+)."""
    return float(np.linalg.norm(np.diff(np.asarray(xy)[:, :2], axis=0), axis=1).sum()) if len(xy) > 1 else 0.0


class Planner:
    """Plans on one NavMap; build it again (cheap) when the map changes."""

    def __init__(self, navmap: NavMap, config: PlannerConfig | None = None):
        from ompl import base as ob
        from ompl import geometric as og

        _quiet_ompl()
        _reseed_ompl()
        self.navmap, self.config = navmap, config or PlannerConfig()
        c = self.config
        self.free = navmap.traversable(c.unknown_is_free, c.safety_margin)
        from scipy import ndimage

        self._components = ndimage.label(self.free, structure=np.ones((3, 3)))[0]
        spec = navmap.spec
        if c.space == "se2":
            space = ob.SE2StateSpace()
        elif c.space == "dubins":
            space = ob.DubinsStateSpace(c.turning_radius)
        else:
            space = ob.ReedsSheppStateSpace(c.turning_radius)
        bounds = ob.RealVectorBounds(2)
        bounds.setLow(0, spec.origin[0])
        bounds.setHigh(0, spec.origin[0] + spec.shape[1] * spec.resolution)
        bounds.setLow(1, spec.origin[1])
        bounds.setHigh(1, spec.origin[1] + spec.shape[0] * spec.resolution)
        space.setBounds(bounds)
        self._space = space
        self._ss = og.SimpleSetup(space)
        self._ss.setStateValidityChecker(self._valid)
        si = self._ss.getSpaceInformation()
        si.setStateValidityCheckingResolution(c.check_step / space.getMaximumExtent())
        if c.space == "se2":  # straight segments in the plane: checked in one numpy call each
            self._validator = _grid_motion_validator_class()(si, space, self.free, spec)
            si.setMotionValidator(self._validator)
        self._ss.setOptimizationObjective(ob.PathLengthOptimizationObjective(si))
        planner = self._make_planner(og, si)
        if planner is not None:
            self._ss.setPlanner(planner)
        self._si = si

    def _make_planner(self, og, si):
        name = self.config.planner
        if name == "grid":
            return None  # no OMPL planner: ``_grid_route`` searches, OMPL's simplifier shortens
        return {
            "rrtconnect": og.RRTConnect,
            "rrtstar": og.RRTstar,
            "bitstar": og.BITstar,
            "informedrrtstar": og.InformedRRTstar,
        }[name](si)

    def _cell_free(self, x: float, y: float) -> bool:
        spec = self.navmap.spec
        c = int(math.floor((x - spec.origin[0]) / spec.resolution))
        r = int(math.floor((y - spec.origin[1]) / spec.resolution))
        return 0 <= r < spec.shape[0] and 0 <= c < spec.shape[1] and bool(self.free[r, c])

    def _valid(self, state) -> bool:
        return self._cell_free(state.getX(), state.getY())

    def _state(self, x: float, y: float, yaw: float):
        s = self._space.allocState()
        s.setX(float(x))
        s.setY(float(y))
        s.setYaw(float((yaw + math.pi) % (2 * math.pi) - math.pi))  # OMPL's SO2 bounds are [-pi, pi)
        return s

    def plan(self, start: tuple[float, float, float], goal: tuple[float, float, float]) -> PlanResult:
        """A collision-free path from start (x, y, yaw) to goal (x, y, yaw)."""
        t0 = time.perf_counter()

        def done(status: str, reason: str = "", path=None) -> PlanResult:
            p = np.zeros((0, 3)) if path is None else path
            return PlanResult(status, p, path_length(p), 1000 * (time.perf_counter() - t0), reason)

        for name, (x, y, yaw) in (("start", start), ("goal", goal)):
            if not all(math.isfinite(v) for v in (x, y, yaw)):
                raise ValueError(f"{name} must be finite, got {(x, y, yaw)}")
        if not self._cell_free(start[0], start[1]):
            return done("invalid_start", f"start ({start[0]:.2f}, {start[1]:.2f}) is not traversable")
        if not self._cell_free(goal[0], goal[1]):
            return done("invalid_goal", f"goal ({goal[0]:.2f}, {goal[1]:.2f}) is not traversable")
        a, b = self.navmap.cell(*start[:2]), self.navmap.cell(*goal[:2])
        if self._components[a] != self._components[b]:
            return done("unreachable", "start and goal lie in different free regions of the map")
        if self.config.planner == "grid":
            route = self._grid_route(start, goal)
            if not len(route):  # the components join through a diagonal step only
                return done("unreachable", "no 4-connected route between start and goal")
            return done("solved", path=route)
        from ompl import base as ob

        ss = self._ss
        ss.clear()
        ss.setStartAndGoalStates(self._state(*start), self._state(*goal))
        budget = self.config.max_iterations
        asked = [0]

        def spent() -> bool:  # OMPL asks once per iteration: count, never time
            asked[0] += 1
            return asked[0] > budget

        solved = ss.solve(ob.PlannerTerminationCondition(spent))
        if not ss.haveExactSolutionPath():
            return done("timeout", f"no exact solution in {budget} iterations ({solved})")
        if self.config.simplify:
            ss.simplifySolution()
        return done("solved", path=self._densified(ss.getSolutionPath()))

    def _grid_route(self, start, goal) -> np.ndarray:
        """The ``grid`` planner's path: the shortest 4-connected route between the start's and
        the goal's cells (4-connected, so each step between cell centres stays inside two free
        cells), from the start's exact position to the goal's, every segment valid, then OMPL's
        simplifier (``simplifyMax``: shortcuts and smoothing, an iteration budget) and the
        usual densifying; empty when the 8-connected components join through a diagonal step
        only. Called only when the components say a route exists."""
        from ompl import geometric as og
        from skimage.graph import route_through_array

        cost = np.where(self.free, 1.0, np.inf)  # scikit-image: infinite cost is impassable
        a, b = self.navmap.cell(*start[:2]), self.navmap.cell(*goal[:2])
        try:
            cells, _ = route_through_array(cost, a, b, fully_connected=False, geometric=True)
        except ValueError:  # joined through a diagonal only: no 4-connected route
            return np.zeros((0, 3))
        rows, cols = np.asarray(cells).T
        xy = self.navmap.spec.cell_centres()[rows, cols]
        xy = np.vstack([start[:2], xy[1:-1], goal[:2]]) if len(xy) > 2 else np.array([start[:2], goal[:2]])
        heading = np.arctan2(np.diff(xy[:, 1]), np.diff(xy[:, 0]))
        yaws = np.concatenate([[start[2]], heading[:-1], [goal[2]]]) if len(xy) > 2 else [start[2], goal[2]]
        if not self._si.isSetup():  # what solve() does first: sets the check resolution
            self._si.setup()
        path = og.PathGeometric(self._si)
        for (x, y), yaw in zip(xy, yaws, strict=True):
            path.append(self._state(x, y, yaw))
        if self.config.simplify:
            og.PathSimplifier(self._si).simplifyMax(path)
        return self._densified(path)

    def _densified(self, path) -> np.ndarray:
        """(N, 3) states of an OMPL path interpolated every ``waypoint_spacing`` metres."""
        n = int(math.ceil(path_length(_states(path)) / self.config.waypoint_spacing)) + 1
        path.interpolate(max(2, n))
        return _states(path)


@functools.cache
def _grid_motion_validator_class():
    """``ob.MotionValidator`` subclass that checks a straight SE2 segment at the same points as
    OMPL's DiscreteMotionValidator (``validSegmentCount`` steps, x and y interpolated as OMPL
    does), but in one numpy call: the default validator calls the Python state checker once
    per point (every 5 mm), which was a third of a mission's time. A few of the points are
    looked at first in plain Python (``MOTION_PROBES``), which rejects most blocked motions
    without numpy's per-call cost. Identical answers, so identical paths for a seed. (Built on
    first use: ompl is imported lazily.)"""
    from ompl import base as ob

    class GridMotionValidator(ob.MotionValidator):
        def __init__(self, si, space, free: np.ndarray, spec):
            super().__init__(si)
            self._space = space
            # Python floats and ints: numpy scalars made the per-call arithmetic slower
            self._ox, self._oy = float(spec.origin[0]), float(spec.origin[1])
            self._res = float(spec.resolution)
            # a blocked border: every index a point of the map's bounds gives, less one or
            # plus one, lands on the padded grid, so one gather needs no on-grid mask
            self._padded = np.pad(free, 1, constant_values=False)
            self._rows, self._cols = self._padded.shape
            # each cell's distance (cells) to the nearest blocked cell centre: every point of a
            # segment whose length plus a cell diagonal is under the clearance of the cell of
            # one of its ends lies in a free cell (its cell centre is nearer to that end's than
            # any blocked one), so the segment is free without looking at its points
            # (any lower bound keeps the answers exact: the clearance only skips the check of
            # segments it proves free; measured up to CLEARANCE_CAP_M, the border exactly)
            inner = capped_distance(~free, int(math.ceil(CLEARANCE_CAP_M / self._res)))
            r, c = np.arange(self._rows), np.arange(self._cols)
            border = np.minimum.outer(np.minimum(r, r[::-1]), np.minimum(c, c[::-1]))
            self._clearance = np.minimum(np.pad(inner, 1), border)
            self._fractions: dict[int, np.ndarray] = {}  # validSegmentCount -> the inner t
            self._free = self._padded.tobytes()  # row-major, for the probes' scalar lookups

        def checkMotion(self, s1, s2, *last_valid) -> bool:  # noqa: N802 (OMPL's name)
            if last_valid:  # the (lastValid) overload: none of PLANNERS calls it on SE2
                raise NotImplementedError("checkMotion with lastValid")
            x1, y1, x2, y2 = s1.getX(), s1.getY(), s2.getX(), s2.getY()
            ox, oy, res, rows, cols = self._ox, self._oy, self._res, self._rows, self._cols
            # padded indices of both ends (clamped onto the border off the map's bounds)
            r2 = min(max(math.floor((y2 - oy) / res) + 1, 0), rows - 1)
            c2 = min(max(math.floor((x2 - ox) / res) + 1, 0), cols - 1)
            padded = self._padded
            # the end state first: most motions a planner rejects end blocked
            if not padded[r2, c2]:
                return False
            r1 = min(max(math.floor((y1 - oy) / res) + 1, 0), rows - 1)
            c1 = min(max(math.floor((x1 - ox) / res) + 1, 0), cols - 1)
            clearance = self._clearance
            reach = math.hypot(x2 - x1, y2 - y1) / res + CLEAR_SLACK
            if clearance[r1, c1] > reach or clearance[r2, c2] > reach:
                return True
            n = self._space.validSegmentCount(s1, s2)
            inside = 0 < r1 < rows - 1 and 0 < c1 < cols - 1 and 0 < r2 < rows - 1 and 0 < c2 < cols - 1
            if inside:
                # most motions left are long ones that a planner rejects, as they cross a wall
                # somewhere: a few inner points in plain Python (OMPL's point i of n, as the
                # numpy check below computes it) find most walls at a fraction of numpy's
                # per-call cost (the same answer: a blocked inner point is a failed check)
                free = self._free
                for j in range(1, MOTION_PROBES + 1):
                    i = n * j // (MOTION_PROBES + 1)
                    if i:
                        f = i / n
                        r = math.floor((y1 + (y2 - y1) * f - oy) / res) + 1
                        if not free[r * cols + math.floor((x1 + (x2 - x1) * f - ox) / res) + 1]:
                            return False
            t = self._fractions.get(n)
            if t is None:
                t = self._fractions[n] = np.arange(1, n, dtype=np.float64) / n
            # the inner points as OMPL interpolates them (its division, so the same cells)
            c = np.floor((x1 + (x2 - x1) * t - ox) / res).astype(np.intp)
            r = np.floor((y1 + (y2 - y1) * t - oy) / res).astype(np.intp)
            c += 1
            r += 1
            if not inside:
                # an end off the map's bounds (no planner's state is): clamp onto the border;
                # the ufuncs, not np.clip, whose Python wrapper cost more than the check itself
                c = np.minimum(np.maximum(c, 0), cols - 1)
                r = np.minimum(np.maximum(r, 0), rows - 1)
            # between two ends within the bounds every inner point is within them too
            return bool(padded[r, c].all())

    return GridMotionValidator


#: how far (m) the motion validator's clearance is measured: beyond it, a segment's points are
#: checked one by one (the same answer, more slowly)
CLEARANCE_CAP_M = 2.0

#: inner points of a motion, evenly spaced, that the validator looks at one by one before it
#: checks all of them (15: 0.3x the validator's time on a mission's motions; 7 and 31: 0.34x)
MOTION_PROBES = 15

#: cells added to a segment's length for its points' cells to lie within the start cell's
#: clearance: a cell diagonal (sqrt 2), rounded up against floating point
CLEAR_SLACK = 1.5


def _states(path) -> np.ndarray:
    """(N, 3) x, y, yaw of an OMPL geometric path."""
    states = [path.getState(i) for i in range(path.getStateCount())]
    return np.array([[s.getX(), s.getY(), s.getYaw()] for s in states])
