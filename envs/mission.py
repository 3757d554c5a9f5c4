"""One closed-loop object-goal mission (``privnav navigate``): explore, ground, go, score.

Each stage is a function of its own inputs and outputs, sharing the ``Robot`` (its body, its
camera, the maps it builds from its own frames), so that a user can swap one:

1. ``explore`` (``EXPLORERS``): from a start drawn over the largest free space (``start_pose``),
   frontier exploration on the robot's own nav map, looking around (``headings`` frames) at
   every viewpoint it chooses, until no reachable frontier is left or the budget is spent:
   the default, which uses nothing the robot could not sense. ``survey`` is the PRIVILEGED
   scripted alternative (stand points from the ground-truth rooms, a start on the first).
   Every frame is segmented by the chosen perception and lifted into the semantic map (and
   fused, for the baselines' mapping); depth also updates the nav map, while driving too.
2. ``ground``: the map's voxel labels (refined by the 3D network for ``ours``), then per
   queried class goal candidates, and every cluster that gave none with its reason.
3. ``go``: the base navigates to each candidate's goal in turn (planning on known free
   space, replanning when stuck) and its stopping pose is recorded; ``go_again`` then
   drives once more to each goal whose drive failed far from it, from wherever the base
   then stands.
4. ``score_mission`` against ground truth (``envs.scoring``): a verdict per candidate,
   identity-checked grounding precision / recall beside the paper's stop rule, the chance
   reference per class, Habitat's success and SPL over every queried class present in the
   scene (a query without a candidate scores 0), exploration coverage, collisions.

Only depth and the 16x12 RGB reach perception; the oracle perception reads ground-truth
labels (experiments only, never a deployed robot). The answer key (``SceneGoals``) places the
start and scores; no stage reads it.
"""

from __future__ import annotations

import functools
import json
import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from envs.records import encode_voxels
from envs.timing import StageClock
from nav.follower import FollowerConfig, turn_to
from nav.goals import FARTHER, ConfidenceBar, approach_goal, class_id, confidence_bar, goal_candidates
from nav.navigate import navigate_to, retrace, thin_margin_planner
from nav.navmap import KNOWN_MARGIN, NavMap, NavMapConfig
from nav.planner import PlannerConfig, seed_ompl
from sim.world import BasePose, World

DEFAULT_TARGETS = ("chair", "sofa", "table", "door")
EXPLORATIONS = ("frontier", "survey")
#: the second look's frames at a cluster: facing it, and turned this far (rad) to either side
SECOND_LOOK_YAWS = (0.0, -0.5, 0.5)
#: a cluster whose approach goal is this close (m) to a place already looked from is not
#: visited again: chairs round one table share a look
SECOND_LOOK_MERGE_M = 0.75
#: the only fields of a mission's metrics that may differ between two runs of the same mission
#: (at another machine load, in another process): measured times, never used to decide
TIMING_FIELDS = ("seconds", "plan_ms_median", "stage_seconds")


@dataclass(frozen=True)
class MissionConfig:
    """perception: a 2D model (``ours``, the default, or a baseline) or ``oracle`` (privileged).
    mapping: how frames become voxel labels (default: the paper's for ``ours``, lifting for the
    oracle, fusion otherwise).
    targets: queried classes. headings: frames per look-around. max_candidates: per class.
    min_confidence: clusters less sure than this give no candidate, one bar for every size
    (None: the model set's bar for the model, ``bar_for``: a ``ConfidenceBar`` by cluster size).
    sense_every: control steps between nav-map updates while driving.
    exploration: ``frontier`` (the default: the robot's own maps only) or ``survey``
    (PRIVILEGED: the scripted stand points). max_frontiers, max_explore_m: the frontier
    explorer's budget, in viewpoints after the start and in metres driven. tight_margin: the
    fallback past a gap that the nav map's usual inflation closes (a doorway, or a gap
    between furniture): when no frontier, goal cell or plan exists on the usual map, the
    explorer, grounding and the go stage try the map inflated by the base's radius plus this
    only, planned on the grid (``nav.planner``'s ``grid``: the gaps it opens are a cell or two
    wide, where sampling times out) and moved off the walls (``nav.navigate.centre_path``),
    and after it the known floor inflated by the radius plus ``KNOWN_MARGIN`` (``fallback_margins``;
    the explorer then crosses to known floor beyond such a gap, ``nav.explore.across_gap``);
    None: neither. The default, 0.04 m, was chosen on validation scenes 1000-1023 (README,
    "Navigation and the closed loop"): coverage 96.5% to 100%, and a better F1 for ``ours``
    and the fused baselines, at two to three times the collisions.
    second_look: before grounding, look again from close by at every cluster of a queried
    class that the model set's bar would drop for low confidence but that is at least this
    confident (``look_again``); None: never. Chosen on validation scenes 1000-1023
    (``docs/results/validation_second_look.json``): ``ours`` went from 93.6% / 84.6% grounding
    precision / recall to 92.8% / 86.5%, and with depth noise from 86.8% / 85.6% to 88.4% / 88.0%
    (F1 0.889 to 0.896, and 0.862 to 0.882).
    look_back: the frontier explorer, when it has no frontier left, goes back to look at floor
    it has only driven through (``explore_frontiers``); False: it stops there.
    go_again: after the go stage, each drive that failed far from its goal is tried once more,
    from wherever the robot then stands, to a goal chosen again for the same cluster on the map
    as it is then (``go_again``); False: a failed drive's stop stands.
    depth_noise: the sensor's depth noise model on (``sim.sensors.DepthNoiseConfig``).
    depth_filter: noisy depth goes through the driver's edge-preserving filter
    (``sim.sensors.DepthFilterConfig``) before anything reads it, as a structured-light camera's
    driver does; off, the raw noisy frames are read. Ideal depth has no noise to remove and is
    read as rendered. Chosen on validation scenes 1000-1023 (``docs/results/validation_noise.json``):
    the oracle's noisy row went from 91.3% / 95.7% grounding precision / recall read raw to
    94.8% / 96.2%, and ``ours``' noisy row reached 86.8% / 85.6% (README, "Depth noise").
    models: the folder of the 2D and 3D checkpoints that model names read (None: the shipped
    ``assets/models``, trained on ``home``-style scenes; ``assets/models/classic`` is the set
    trained on ``classic`` ones).
    Confidence bars belong to a model set: they come from its folder's ``min_confidence.json``
    (``privnav choose-confidence`` on a validation sweep with those models; ``confidence_bars``).
    seed: seeds the start, the depth noise and the planners' sampling, so that a mission
    repeats exactly.
    backend: the 2D model's inference backend (``perception.models.backend``: ``torch`` or
    ``onnx``; the two agree on the argmax of every pixel we have tested, not bit for bit).
    ONNX Runtime by default: it runs the network in about 0.7x of torch's time, and gave the
    same candidates and verdicts as torch on every mission compared (README, "Speed")."""

    perception: str = "ours"
    backend: str = "onnx"
    mapping: str | None = None
    targets: tuple[str, ...] = DEFAULT_TARGETS
    headings: int = 12
    max_candidates: int = 8
    min_confidence: float | None = None
    sense_every: int = 3
    exploration: str = "frontier"
    max_frontiers: int = 40
    max_explore_m: float = 250.0
    tight_margin: float | None = 0.04
    second_look: float | None = 0.5
    look_back: bool = True
    go_again: bool = True
    depth_noise: bool = False
    depth_filter: bool = True
    models: str | None = None
    seed: int = 0
    planner: PlannerConfig = field(default_factory=PlannerConfig)
    follower: FollowerConfig = field(default_factory=FollowerConfig)

    @property
    def reads_set_bar(self) -> bool:
        """Whether the mission reads its model set's confidence bar: grounding does unless
        ``min_confidence`` is given, and the second look always does."""
        return self.min_confidence is None or self.second_look is not None

    def __post_init__(self) -> None:
        from perception.models.backend import BACKENDS

        check_perception(self.perception, self.models)
        # a model set without this mapping's bar fails here, before any work: grounding reads
        # it unless min_confidence is given, and the second look always does (it looks again
        # at the clusters the set's own bar would drop, whatever bar the mission grounds with)
        if self.reads_set_bar:
            from perception.evaluate3d import default_mapping

            mapping = self.mapping or default_mapping(self.perception)
            try:
                bars = confidence_bars(self.models)
            except ValueError as e:
                raise ValueError(f"{e}{_NEEDS_BARS if self.min_confidence is not None else ''}") from None
            if mapping not in bars:
                raise ValueError(f"models: {self.models} has no confidence bar for the {mapping} mapping")
        if not self.targets:
            raise ValueError("targets: at least one class to look for")
        for t in self.targets:
            class_id(t)  # names the unknown class
        if self.headings < 1 or self.max_candidates < 1:
            raise ValueError("headings and max_candidates must be >= 1")
        if self.min_confidence is not None and not 0.0 <= self.min_confidence <= 1.0:
            raise ValueError(f"min_confidence must be in [0, 1], got {self.min_confidence}")
        if self.backend not in BACKENDS:
            raise ValueError(f"backend must be one of {', '.join(BACKENDS)}, got {self.backend!r}")
        if self.exploration not in EXPLORATIONS:
            raise ValueError(f"exploration must be 'frontier' or 'survey', got {self.exploration!r}")
        if self.tight_margin is not None and not 0.0 <= self.tight_margin <= 0.5:
            raise ValueError(f"tight_margin must be in [0, 0.5] m or None, got {self.tight_margin}")
        if self.second_look is not None and not 0.0 <= self.second_look <= 1.0:
            raise ValueError(f"second_look must be in [0, 1] or None, got {self.second_look}")
        if self.max_frontiers < 0 or not self.max_explore_m > 0:
            raise ValueError("max_frontiers must be >= 0 and max_explore_m > 0")
        for name in ("depth_noise", "depth_filter", "look_back", "go_again"):
            if not isinstance(getattr(self, name), bool):
                raise ValueError(f"{name} must be true or false, got {getattr(self, name)!r}")


def check_perception(name: str, models: str | None = None) -> None:
    """``ValueError`` naming the known models unless ``name`` is ``oracle``, a 2D model of the
    checkpoint folder ``models`` (default: the shipped ones) or a readable 2D checkpoint file
    (checked before any work: a misspelt model, a folder without it or a damaged file must not
    wait for a mission to fail)."""
    from pathlib import Path

    from perception.models import PROTOCOLS, load_checkpoint, require_files

    if name == "oracle":
        return
    if name in PROTOCOLS:
        if models is not None:
            files = checkpoint_files(name, models)
            require_files(Path(models), [path.name for path, _ in files])
            for path, kind in files:  # a damaged file fails here, not at its first mission
                st = path.stat()
                _readable_checkpoint(str(path.resolve()), st.st_mtime_ns, st.st_size, kind)
        return
    if not Path(name).is_file():
        raise ValueError(f"perception: unknown model {name!r}; known: oracle, {', '.join(PROTOCOLS)}")
    load_checkpoint(Path(name))  # ValueError: what the file is, and that a 2D checkpoint was expected


def checkpoint_files(name: str, models: str | None = None) -> list:
    """(path, checkpoint kind) of each checkpoint file a mission of perception ``name`` reads
    from the model set ``models`` (default: the shipped one): its 2D model and, where its
    mapping has one, the 3D refinement; none for the oracle; a checkpoint file given as the
    perception is itself."""
    from pathlib import Path

    from perception.checkpoints import REFINEMENT_3D, SEGMENTATION_2D
    from perception.evaluate3d import REFINERS, default_mapping
    from perception.models import ASSET_DIR, PROTOCOLS

    if name == "oracle":
        return []
    folder = Path(models) if models is not None else ASSET_DIR
    model = folder / f"{PROTOCOLS[name][0]}.pt" if name in PROTOCOLS else Path(name)
    refiner = REFINERS.get(default_mapping(name))
    return [(model, SEGMENTATION_2D)] + ([(folder / refiner, REFINEMENT_3D)] if refiner else [])


@functools.lru_cache(maxsize=64)
def _readable_checkpoint(path: str, mtime_ns: int, size: int, kind: str) -> None:
    """``ValueError`` in one line unless the file is a checkpoint of ``kind``; cached by the
    file's identity, since an experiment checks the same set once per mission it loads."""
    from perception.checkpoints import read_checkpoint

    read_checkpoint(path, kind)


#: why a mission that gives its own min_confidence still needs the set's bars
_NEEDS_BARS = " (the second look reads the set's own bar even with min_confidence given: turn it off)"


def bar_for(bars: dict[str, ConfidenceBar], mapping: str, perception: str) -> ConfidenceBar:
    """The bar a model grounds with in a set's ``bars`` (``confidence_bars``): its own
    (``"<mapping>:<perception>"``, where several models share the mapping and each had its bar
    chosen on its own validation missions), else its mapping's; ``KeyError`` where the set has
    neither."""
    own = bars.get(f"{mapping}:{perception}")
    return own if own is not None else bars[mapping]


def confidence_bars(models: str | None = None) -> dict[str, ConfidenceBar]:
    """Per mapping, the mean class probability below which a cluster gives no goal candidate
    (``nav.goals.ConfidenceBar``: by cluster size and by class), for the model set in the
    checkpoint folder ``models`` (None: the shipped ``assets/models``): the bars ``privnav
    choose-confidence`` wrote to its ``min_confidence.json`` from a validation sweep with those
    models (best F1 of the identity-checked grounding precision and recall; each entry's sweep
    is in the file's ``sources``). ``ValueError`` when the file is missing or names no bar."""
    from perception.models import ASSET_DIR

    path = (ASSET_DIR if models is None else Path(models)) / "min_confidence.json"
    if not path.is_file():
        raise ValueError(
            f"models: {models} has no min_confidence.json: run its validation sweep and "
            "`privnav choose-confidence --out` there, or give min_confidence"
        )
    stat = path.stat()
    return _read_bars(str(path.resolve()), stat.st_mtime_ns, stat.st_size)


@functools.lru_cache(maxsize=16)
def _read_bars(path: str, mtime_ns: int, size: int) -> dict[str, ConfidenceBar]:
    """``confidence_bars``' parse, cached by the file's identity: a sweep reads its set's bars
    once per mission key and once per mission."""
    try:
        chosen = {k: v["chosen"] for k, v in json.loads(Path(path).read_text())["mappings"].items()}
    except (ValueError, KeyError, TypeError):
        raise ValueError(f"models: {path} is not a choose-confidence result") from None
    bars = {k: confidence_bar(v) for k, v in chosen.items()}
    # refine3d_nolift, which no default runs, keeps refine3d's bar
    if "refine3d" in bars:
        bars.setdefault("refine3d_nolift", bars["refine3d"])
    return bars


@dataclass(frozen=True)
class FirstDrive:
    """A record's first drive, kept when ``go_again`` drives to it once more: Habitat's
    episode for a query ends at its first stop, so success and SPL are scored on this."""

    stop: tuple[float, float, float]
    status: str
    driven: float
    path: np.ndarray


@dataclass
class CandidateRecord:
    """One goal candidate: its cluster (voxel centres ``points``), goal, where the robot stopped
    and how it got there; ``verdict`` and the instances are filled in by scoring."""

    cls: str
    goal: tuple[float, float, float] | None
    stop: tuple[float, float, float] | None
    size: int
    confidence: float
    status: str
    driven: float
    plan_ms: list[float]
    path: np.ndarray
    points: np.ndarray
    collisions: int = 0
    went_again: bool = False
    first_drive: FirstDrive | None = None  # set when the record went again (``go_again``)
    verdict: str = "no_stop"
    instance: int | None = None
    cluster_instance: int | None = None
    cluster_bbox: list[float] | None = None
    stop_in_region: bool | None = None

    @property
    def valid(self) -> bool:
        return self.verdict == "valid"

    @property
    def episode(self) -> tuple[tuple[float, float, float] | None, str, float]:
        """(stop, status, driven) of the first drive: what Habitat's success and SPL score."""
        d = self.first_drive
        return (self.stop, self.status, self.driven) if d is None else (d.stop, d.status, d.driven)


@dataclass
class MissionResult:
    metrics: dict
    candidates: list[CandidateRecord]
    semantic_map: object
    voxel_labels: np.ndarray
    navmap: NavMap
    frames: list  # SurveyFrame (depth, 16x12 RGB, pose; labels only for the oracle)
    mapping_trajectory: np.ndarray
    end: tuple[float, float, float] | None = None  # the robot's pose when the mission ended
    goals: object = None  # the scene's answer key (envs.scoring.SceneGoals), for scoring pictures
    exploration: object = None  # Exploration: the explorer's viewpoints, path and end


def _stands(scene, headings: int) -> list[tuple[float, float]]:
    from perception.mapping import survey_poses

    seen, out = set(), []
    for p in survey_poses(scene, headings):
        if (p.x, p.y) not in seen:
            seen.add((p.x, p.y))
            out.append((p.x, p.y))
    return out


def start_pose(scene, config: MissionConfig, goals=None) -> BasePose:
    """Where the robot is put down (episode setup, not the robot: it reads the answer key's free
    space as Habitat puts a start on its navmesh). ``frontier`` exploration: a free cell with
    the base's clearance, uniform over the apartment's largest connected free space (no rule
    on its distance to the goals, unlike an episode's), a uniform yaw; seeded by
    ``config.seed``, so the robot starts with no knowledge; the base is put down again
    elsewhere if the physics rejects the cell.
    ``survey`` (PRIVILEGED): the first scripted stand, facing -x."""
    from envs.episodes import START_TRIES
    from envs.scoring import SceneGoals

    if config.exploration == "survey":
        x, y = _stands(scene, config.headings)[0]
        return BasePose(x, y, -math.pi)
    goals = SceneGoals(scene) if goals is None else goals
    labels = goals.free_components
    if not labels.any():
        raise ValueError("the scene has no free cell to start in")
    largest = 1 + int(np.argmax(np.bincount(labels.ravel())[1:]))
    cells = np.argwhere(labels == largest)
    rng = np.random.default_rng(config.seed)
    world = World(scene)
    for _ in range(START_TRIES):
        r, c = cells[int(rng.integers(len(cells)))]
        x, y = goals.centres[r, c]
        pose = BasePose(float(x), float(y), float(rng.uniform(-math.pi, math.pi)))
        try:
            world.reset(pose)
        except ValueError:  # the physics' collision shapes are finer than the grid
            continue
        return pose
    raise ValueError(f"no collision-free start in {START_TRIES} draws")


class Robot:
    """The robot during a mission, shared by its stages: the body (``world``), the camera,
    the maps it builds from its own frames (``navmap``, ``smap``) and the record of what it
    did (frames, trajectory, plan times, collisions, where the time went). Only depth and the
    16x12 RGB reach perception; the oracle's labels are the privileged exception."""

    def __init__(self, scene, config: MissionConfig, start: BasePose):
        from perception.evaluate3d import default_mapping, predictor_for, reads_fusion
        from perception.semantic_map import SemanticMap
        from sim.sensors import DepthFilterConfig, DepthNoiseConfig, Sensor, SensorConfig

        self.config = config
        self.clock = StageClock()
        self.mapping = config.mapping or default_mapping(config.perception)
        self.fusion = reads_fusion(self.mapping)
        self.oracle = config.perception == "oracle"
        self.world = World(scene)
        self.world.reset(start)
        self.navmap = NavMap(
            (start.x, start.y),
            NavMapConfig(robot_radius=self.world.robot.radius, robot_height=self.world.robot.height),
        )
        # the floor the captured (segmented) frames took in: what the object search looked over
        self.looked = NavMap((start.x, start.y), self.navmap.config)
        self.smap = SemanticMap()
        # lifting reads every stride-th pixel: predict only those, unless fusion reads the rest
        self.predictor = predictor_for(
            config.perception, config.backend, 1 if self.fusion else self.smap.stride, config.models
        )
        noise = DepthNoiseConfig() if config.depth_noise else None
        rng = np.random.default_rng([config.seed, 1]) if noise else None
        smooth = DepthFilterConfig() if noise and config.depth_filter else None
        self.sensor = Sensor(self.world, SensorConfig(noise=noise, depth_filter=smooth), rng)
        self.frames: list = []
        self.trajectory: list[tuple[float, float, float]] = []
        self.plan_ms: list[float] = []
        self.collisions = 0
        self.retraces = 0  # drives back along the way it came, when no plan reached a goal
        self._steps = 0
        self._predictions = None  # (frames captured, (labels, probs)) of voxel_predictions

    def sense_while_driving(self, w: World) -> None:
        """Each control step: the footprint and any bump go on the nav map; every
        ``sense_every``-th step a depth frame does too."""
        self._steps += 1
        p = w.pose
        self.trajectory.append((p.x, p.y, p.yaw))
        bumps = w.contact_points()
        if len(bumps):  # the bumper felt an obstacle the camera missed (too low, too close)
            self.navmap.mark_occupied(bumps[:, :2])
        with self.clock("navmap"):
            self.navmap.mark_footprint(p.x, p.y)
        if self._steps % self.config.sense_every == 0:
            step = self.navmap.pixel_stride
            with self.clock("render"):
                depth, K, pose = self.sensor.observe_depth(stride=step)
            with self.clock("navmap"):
                self.navmap.integrate(depth, K, pose, stride=step)

    def capture(self) -> None:
        """One frame into both maps: segmented by the perception and lifted (and fused, for
        the mappings that read fusion)."""
        from perception.mapping import SurveyFrame

        with self.clock("render"):
            obs = self.sensor.observe()
            label = self.sensor.privileged_ground_truth().semantic if self.oracle else None
        frame = SurveyFrame(obs.depth, obs.rgb, obs.pose, obs.K, label, None)
        with self.clock("2d"):
            probs, feats = self.predictor(frame)
        with self.clock("integrate"):
            self.smap.integrate(obs.depth, obs.K, obs.pose, probs, feats, obs.rgb)
            if self.fusion:
                self.smap.fuse_view(obs.depth, obs.K, obs.pose, probs)
        with self.clock("navmap"):
            seen = self.navmap.frame_points(obs.depth, obs.K, obs.pose)  # the maps share a config
            self.navmap.mark_frame(seen)
            self.looked.mark_frame(seen)
        self.frames.append(SurveyFrame(obs.depth, obs.rgb, obs.pose, obs.K, None, None))

    def voxel_predictions(self) -> tuple[np.ndarray, np.ndarray]:
        """The map's voxel labels and class probabilities under the mission's mapping (the 3D
        refinement for ``ours``), computed again only when a frame was captured since."""
        from perception.evaluate3d import load_refiners, voxel_predictions

        if self._predictions is None or self._predictions[0] != len(self.frames):
            with self.clock("refine"):
                refiner = load_refiners([self.mapping], self.config.models).get(self.mapping)
                self._predictions = (len(self.frames), voxel_predictions(self.smap, self.mapping, refiner))
        return self._predictions[1]

    def go(self, goal: tuple[float, float, float], planner: PlannerConfig):
        """Plan and drive to ``goal`` (x, y, yaw), sensing on the way (``nav.navigate``)."""
        with self.clock("follow"):
            nav = navigate_to(
                self.world,
                self.navmap,
                goal,
                planner,
                self.config.follower,
                self.sense_while_driving,
                tight_margin=self.config.tight_margin,
                came_by=self.trajectory,
            )
        self.plan_ms += nav.plan_ms
        self.collisions += nav.collisions
        self.retraces += nav.retraces
        return nav

    def look_around(self) -> None:
        """Turn through ``headings`` evenly spaced yaws, a frame at each."""
        self.navmap.mark_footprint(self.world.pose.x, self.world.pose.y)
        n = self.config.headings
        for h in range(n):
            with self.clock("follow"):
                turn_to(self.world, -math.pi + 2 * math.pi * h / n)
            self.capture()

    def close(self) -> None:
        self.sensor.close()


def _boxed_in(navmap: NavMap, pose: BasePose, margins: list) -> bool:
    """Whether no traversable cell lies near the base at any of ``margins`` (None: the map's)."""
    return all(
        navmap.nearest_traversable(pose.x, pose.y, unknown_is_free=True, safety_margin=m) is None
        for m in margins
    )


@dataclass
class Exploration:
    """What an explorer did: ``mode``, the viewpoints it looked around at, the path it drove
    (m), why it ended (``no_frontier``, ``max_frontiers``, ``max_explore_m`` or ``survey``) and
    how often it drove back out of a pocket its map had closed round it (``retraces``),
    across a gap that only the known margin opens (``gap_crossings``) and back to floor it
    had only driven through (``look_backs``)."""

    mode: str
    viewpoints: list[tuple[float, float]]
    path_m: float
    ended: str
    retraces: int = 0
    gap_crossings: int = 0
    look_backs: int = 0


def explore_frontiers(robot: Robot, progress: bool = False) -> Exploration:
    """Frontier exploration on the robot's own nav map (``nav.explore``): look around where
    it stands, then drive to the nearest reachable frontier and look around there, until no
    reachable frontier is left or the config's budget (``max_frontiers`` viewpoints,
    ``max_explore_m`` metres) is spent. When no frontier is reachable, it looks once more on the
    map inflated by ``tight_margin`` only, and drives there with that margin (``grid`` planner).
    When it stands where no plan can start even so (it drove into a pocket that the map closed
    round it), it first drives back along its own trajectory (``nav.navigate.retrace``). Last,
    it crosses a gap that only the known margin opens to known floor it has not stood on, next
    to frontiers (``nav.explore.across_gap``). When none of those is left, it goes back to
    look at floor it has only driven through (``nav.explore.unlooked_regions`` of
    ``robot.looked``; the usual margin, then the thin one). Uses nothing the robot could not
    sense."""
    from tqdm import tqdm

    from nav.explore import across_gap, next_frontier, unlooked_regions

    c = robot.config
    explore = PlannerConfig(**{**c.planner.__dict__, "unknown_is_free": True})
    tight = None if c.tight_margin is None else thin_margin_planner(explore, c.tight_margin)
    margins = [None] if c.tight_margin is None else [None, c.tight_margin]  # the map's, the thin one
    p = robot.world.pose
    viewpoints, path, ended = [(p.x, p.y)], 0.0, "no_frontier"
    retraced, retraces, crossings, look_backs = False, 0, 0, 0
    robot.look_around()
    bar = tqdm(total=c.max_frontiers, desc="exploring (frontiers)", unit="goal", disable=not progress)
    while True:
        if len(viewpoints) > c.max_frontiers:
            ended = "max_frontiers"
            break
        if path >= c.max_explore_m:
            ended = "max_explore_m"
            break
        p = robot.world.pose
        planner = explore
        goal = next_frontier(robot.navmap, (p.x, p.y), viewpoints)
        if goal is None and c.tight_margin is not None:
            goal = next_frontier(robot.navmap, (p.x, p.y), viewpoints, safety_margin=c.tight_margin)
            planner = tight
        if goal is None and not retraced and _boxed_in(robot.navmap, p, margins):
            # no plan starts where it stands: go back the way it came in, then look again
            back = None
            for margin in margins:
                with robot.clock("follow"):
                    back = retrace(
                        robot.world,
                        robot.navmap,
                        robot.trajectory,
                        c.follower,
                        robot.sense_while_driving,
                        margin,
                    )
                if back is not None:
                    break
            if back is not None:
                path += back.distance
                robot.collisions += back.collisions
                retraced = True
                retraces += 1
                continue
        if goal is None and c.tight_margin is not None:
            # the last resort: known floor beyond a gap the thin map closes, at the known margin
            goal = across_gap(robot.navmap, (p.x, p.y), c.tight_margin, viewpoints)
            planner = thin_margin_planner(explore, KNOWN_MARGIN, unknown_is_free=False)
            crossings += goal is not None
        if goal is None and c.look_back:
            unlooked = unlooked_regions(robot.navmap, robot.looked)
            goal, planner = next_frontier(robot.navmap, (p.x, p.y), viewpoints, regions=unlooked), explore
            if goal is None and c.tight_margin is not None:
                goal = next_frontier(
                    robot.navmap, (p.x, p.y), viewpoints, safety_margin=c.tight_margin, regions=unlooked
                )
                planner = tight
            look_backs += goal is not None
        if goal is None:
            break
        viewpoints.append(goal)
        path += robot.go((*goal, p.yaw), planner).driven
        retraced = False
        robot.look_around()
        bar.update()
    bar.close()
    return Exploration("frontier", viewpoints, path, ended, retraces, crossings, look_backs)


def explore_survey(robot: Robot, progress: bool = False) -> Exploration:
    """PRIVILEGED: the scripted survey, stand points placed from the ground-truth rooms and
    free grid (``perception.mapping.survey_poses``), nearest first."""
    from tqdm import tqdm

    explore = PlannerConfig(**{**robot.config.planner.__dict__, "unknown_is_free": True})
    remaining = _stands(robot.world.scene, robot.config.headings)
    viewpoints, path = [], 0.0
    bar = tqdm(total=len(remaining), desc="mapping (survey)", unit="stand", disable=not progress)
    while remaining:
        p = robot.world.pose
        x, y = remaining.pop(int(np.argmin([math.hypot(x - p.x, y - p.y) for x, y in remaining])))
        path += robot.go((x, y, p.yaw), explore).driven
        viewpoints.append((x, y))
        robot.look_around()
        bar.update()
    bar.close()
    return Exploration("survey", viewpoints, path, "survey")


#: ``MissionConfig.exploration`` -> explorer(robot, progress) -> Exploration
EXPLORERS = {"frontier": explore_frontiers, "survey": explore_survey}


@dataclass
class Grounding:
    """Per queried class, its goal candidates (most confident first), and every cluster of a
    queried class that gave none (``GoalCandidate.dropped`` says why); the voxel labels used."""

    candidates: dict[str, list]
    dropped: list
    labels: np.ndarray


def _clusters(robot: Robot, cls: str, min_confidence, with_dropped: bool = False) -> list:
    """``goal_candidates`` of ``cls`` on the robot's maps as they are, from where it stands."""
    labels, probs = robot.voxel_predictions()
    p = robot.world.pose
    return goal_candidates(
        robot.smap,
        robot.navmap,
        cls,
        (p.x, p.y),
        labels,
        probs,
        min_confidence=min_confidence,
        with_dropped=with_dropped,
        tight_margin=robot.config.tight_margin,
    )


def ground(robot: Robot, min_confidence: ConfidenceBar) -> Grounding:
    """The map's voxel labels under the mission's mapping (the 3D refinement for ``ours``),
    then each queried class's clusters as goal candidates from where the robot is now."""
    c = robot.config
    candidates, dropped = {}, []
    for cls in c.targets:
        found = _clusters(robot, cls, min_confidence, with_dropped=True)
        kept = [g for g in found if g.dropped is None]
        candidates[cls] = kept[: c.max_candidates]
        dropped += [g for g in found if g.dropped is not None]
    return Grounding(candidates, dropped, robot.voxel_predictions()[0])


def look_again(robot: Robot, unsure_below: ConfidenceBar, progress: bool = False) -> int:
    """Active perception before grounding: every cluster of a queried class less confident than
    ``unsure_below`` (for its size and class), but at least ``config.second_look``, is looked at again from
    its approach goal (``goal_candidates``' stopping cell, facing it), in ``SECOND_LOOK_YAWS``
    frames; nearest first, and a cluster whose goal lies within ``SECOND_LOOK_MERGE_M`` of a goal
    already looked from is not visited again. A close view adds voxels and evidence, so a real
    object's cluster grows and its confidence firms up, and a wrong one's does not. Returns how
    many places it looked from."""
    from tqdm import tqdm

    c = robot.config
    if c.second_look is None:
        return 0
    unsure = []
    for cls in c.targets:
        found = _clusters(robot, cls, c.second_look)
        unsure += [g for g in found if g.confidence < unsure_below(g.size, g.cls)]
    looked: list[tuple[float, float]] = []
    bar = tqdm(total=len(unsure), desc="second looks", unit="cluster", disable=not progress)
    while unsure:
        p = robot.world.pose
        cand = unsure.pop(int(np.argmin([math.hypot(g.goal[0] - p.x, g.goal[1] - p.y) for g in unsure])))
        bar.update()
        if any(math.hypot(cand.goal[0] - x, cand.goal[1] - y) <= SECOND_LOOK_MERGE_M for x, y in looked):
            continue
        looked.append(cand.goal[:2])
        robot.go(cand.goal, c.planner)
        for dyaw in SECOND_LOOK_YAWS:
            with robot.clock("follow"):
                turn_to(robot.world, cand.goal[2] + dyaw)
            robot.capture()
    bar.close()
    return len(looked)


def go(robot: Robot, grounding: Grounding, progress: bool = False):
    """Drive to every candidate's goal, class by class, and record where the robot stopped.
    Returns (records, queries): queries maps each class to (index of its first record or
    None, the robot's pose when its query began), for Habitat's success and SPL."""
    from tqdm import tqdm

    centres = robot.smap.centres()
    records: list[CandidateRecord] = []
    queries: dict[str, tuple[int | None, tuple[float, float, float]]] = {}
    for cls in tqdm(robot.config.targets, desc="goals", unit="class", disable=not progress):
        p = robot.world.pose
        cands = grounding.candidates[cls]
        queries[cls] = (len(records) if cands else None, (p.x, p.y, p.yaw))
        for cand in cands:
            nav = robot.go(cand.goal, robot.config.planner)
            with robot.clock("follow"):
                turn_to(robot.world, cand.goal[2])
            s = robot.world.pose
            records.append(
                CandidateRecord(
                    cls,
                    cand.goal,
                    (s.x, s.y, s.yaw),
                    cand.size,
                    cand.confidence,
                    nav.status,
                    nav.driven,
                    nav.plan_ms,
                    nav.trajectory,
                    centres[cand.voxels],
                    nav.collisions,
                )
            )
    return records, queries


def go_again(robot: Robot, records: list[CandidateRecord], progress: bool = False) -> int:
    """After the go stage: each drive that failed (status not ``reached``) and stopped farther
    than ``FARTHER`` from its goal is tried once more, in the order driven, from wherever the
    robot then stands, to the goal ``approach_goal`` chooses again for the same cluster on the
    nav map as it is then. A stop within ``FARTHER`` of its goal is as near its object as a
    goal of the farther rung, and stands. A drive that collisions ended had
    ``navigate_to``'s replans from one place: where furniture pins the base, every replan
    bumps the same way (fresh scene 11306, the oracle: three drives, five collisions each,
    from one spot by a table), and from elsewhere, later, another way
    opens; a goal the map has since closed (``invalid_goal``) is chosen again. The record
    then holds the new goal, the stop, status and path of the second drive, both drives'
    distance, collisions and planning times, and its first drive (``FirstDrive``): grounding
    scores the second stop, Habitat's success and SPL the first (the query's episode ended
    there; the second drive starts wherever the other goals left the robot). Returns how
    many drives went again."""
    from tqdm import tqdm

    failed = [
        r
        for r in records
        if r.status != "reached" and math.hypot(r.goal[0] - r.stop[0], r.goal[1] - r.stop[1]) > FARTHER
    ]
    went = 0
    for r in tqdm(failed, desc="going again", unit="goal", disable=not progress):
        p = robot.world.pose
        goal = approach_goal(robot.navmap, r.points, (p.x, p.y), tight_margin=robot.config.tight_margin)
        if goal is None:
            continue
        nav = robot.go(goal, robot.config.planner)
        with robot.clock("follow"):
            turn_to(robot.world, goal[2])
        s = robot.world.pose
        r.first_drive = FirstDrive(r.stop, r.status, r.driven, r.path)
        r.goal, r.stop, r.status, r.went_again = goal, (s.x, s.y, s.yaw), nav.status, True
        r.driven += nav.driven
        r.plan_ms = r.plan_ms + nav.plan_ms
        r.path = nav.trajectory.reshape(-1, 3)  # the first drive's is in first_drive
        r.collisions += nav.collisions
        went += 1
    return went


def run_mission(scene, config: MissionConfig, progress: bool = True, explorer=None) -> MissionResult:
    """Run one mission in ``scene`` and score it: explore -> look again -> ground -> go ->
    go again -> score. explorer:
    a function (robot, progress) -> ``Exploration`` to use instead of ``config.exploration``'s
    (``EXPLORERS``); it may drive and capture through the ``Robot`` it is given."""
    from envs.scoring import SceneGoals

    t_start = time.time()
    seed_ompl(config.seed)
    goals = SceneGoals(scene)  # the answer key: the start's placement and scoring only
    start = start_pose(scene, config, goals)
    robot = Robot(scene, config, start)
    try:
        exploration = (explorer or EXPLORERS[config.exploration])(robot, progress)
        own = config.min_confidence
        # the set's own bar, where grounding or the second look reads it (a set whose bars are
        # still to be chosen runs with a bar given and the second look off)
        bars = confidence_bars(config.models) if config.reads_set_bar else None
        shipped = bar_for(bars, robot.mapping, config.perception) if bars is not None else None
        min_confidence = shipped if own is None else confidence_bar(own)
        # the clusters looked at again are those the model set's own bar would drop, whatever
        # bar this mission grounds with: a sweep with no bar (``privnav choose-confidence``)
        # then sees the maps a default mission sees
        second_looks = look_again(robot, shipped, progress)
        grounding = ground(robot, min_confidence)
        records, queries = go(robot, grounding, progress)
        went_again = go_again(robot, records, progress) if config.go_again else 0
        p = robot.world.pose
        end = (p.x, p.y, p.yaw)
    finally:
        robot.close()
    score = score_mission(scene, records, queries, robot.navmap, list(config.targets), goals)
    metrics = {
        **score,
        "exploration": exploration.mode,
        "explore_ended": exploration.ended,
        "explore_path_m": round(exploration.path_m, 3),
        "viewpoints": len(exploration.viewpoints),
        "retraces": exploration.retraces + robot.retraces,
        "gap_crossings": exploration.gap_crossings,
        "look_backs": exploration.look_backs,
        "second_looks": second_looks,
        "went_again": went_again,
        "coverage": coverage(robot.navmap, goals, (start.x, start.y)),
        # the floor the object search looked over: driving-time depth reaches robot.navmap only
        "semantic_coverage": coverage(robot.looked, goals, (start.x, start.y)),
        "start": [round(start.x, 3), round(start.y, 3), round(start.yaw, 3)],
        "depth_noise": config.depth_noise,
        "depth_filter": config.depth_noise and config.depth_filter,
        "models": config.models,
        "collisions": int(robot.collisions),
        "plan_ms_median": float(np.median(robot.plan_ms)) if robot.plan_ms else None,
        "path_length": float(sum(r.driven for r in records)),
        "perception": config.perception,
        "backend": config.backend,
        "mapping": robot.mapping,
        "min_confidence": min_confidence.as_json(),
        "targets": list(config.targets),
        "frames": len(robot.frames),
        "voxels": len(robot.smap),
        "voxel_size": robot.smap.voxel_size,
        "seconds": round(time.time() - t_start, 1),
        "stage_seconds": robot.clock.split(sum(robot.plan_ms) / 1000),
        "candidates": [
            {
                "class": r.cls,
                "goal": [round(v, 3) for v in r.goal],
                "stop": [round(v, 3) for v in r.stop],
                "verdict": r.verdict,
                "valid": r.valid,
                "instance": r.instance,
                "cluster_instance": r.cluster_instance,
                "cluster_bbox": r.cluster_bbox,
                "stop_in_region": r.stop_in_region,
                "cluster_voxels": encode_voxels(r.points, robot.smap.voxel_size),
                "status": r.status,
                "size": r.size,
                "confidence": round(r.confidence, 3),
                "driven": round(r.driven, 3),
                "collisions": r.collisions,
                "went_again": r.went_again,
                "first_drive": None
                if r.first_drive is None
                else {
                    "stop": [round(v, 3) for v in r.first_drive.stop],
                    "status": r.first_drive.status,
                    "driven": round(r.first_drive.driven, 3),
                },
            }
            for r in records
        ],
        "dropped": dropped_clusters(scene, grounding.dropped, robot.smap.centres(), list(config.targets)),
    }
    trajectory = np.array(robot.trajectory).reshape(-1, 3)
    return MissionResult(
        metrics,
        records,
        robot.smap,
        grounding.labels,
        robot.navmap,
        robot.frames,
        trajectory,
        end,
        goals,
        exploration,
    )


def dropped_clusters(scene, dropped: list, centres: np.ndarray, targets: list[str]) -> list[dict]:
    """The clusters that gave no candidate, as ``--json`` reports them: class, reason, size,
    confidence, and (scored, never used) the instance they are made of and their box."""
    from envs.scoring import cluster_instance, scene_instances

    instances = scene_instances(scene, targets)
    out = []
    for g in dropped:
        points = centres[g.voxels]
        # of its own class's instances, as a candidate's: a sofa cluster is no chair's
        own = [i for i in instances if i.cls == g.cls]
        out.append(
            {
                "class": g.cls,
                "reason": g.dropped,
                "size": g.size,
                "confidence": round(g.confidence, 3),
                "cluster_instance": cluster_instance(points, own),
                "cluster_bbox": [round(float(v), 3) for v in (*points.min(0), *points.max(0))],
            }
        )
    return out


def coverage(navmap: NavMap, goals, start) -> float | None:
    """Scored, never used: the share of the ground truth's floor reachable from ``start``
    (the base's free cells connected to it) that a nav map of the robot's holds as free:
    ``coverage`` of ``Robot.navmap``, ``semantic_coverage`` of ``Robot.looked``."""
    cell = goals.cell(start[:2])
    labels = goals.free_components
    if cell is None or labels[cell] == 0:
        return None
    reachable = labels == labels[cell]
    return round(float((explored_cells(navmap, goals.spec) & reachable).sum() / reachable.sum()), 4)


def explored_cells(navmap: NavMap, spec) -> np.ndarray:
    """The cells of a ground-truth grid ``spec`` that the robot's nav map holds as free."""
    from nav.navmap import FREE

    centres = spec.cell_centres().reshape(-1, 2)
    cells = navmap.spec.to_cell(centres)
    on = navmap.spec.contains(cells)
    out = np.zeros(len(centres), bool)
    out[on] = navmap.grid[cells[on, 0], cells[on, 1]] == FREE
    return out.reshape(spec.shape)


def score_mission(
    scene, records: list[CandidateRecord], queries: dict, navmap: NavMap, targets, goals=None
) -> dict:
    """Score a mission's candidates against the scene's answer key (``envs.scoring``), filling
    each record's verdict. ``queries``: per queried class, (index of its first record or None,
    the robot's pose when the query began). goals: the scene's ``SceneGoals`` (built here when
    None; pass it to reuse its cached regions). Returns grounding (identity-checked and stop
    rule), per class with the chance reference, and Habitat's success and SPL per query."""
    from envs.scoring import CandidateView, SceneGoals, chance_stop_precision, grounding, query_success, spl

    goals = SceneGoals(scene) if goals is None else goals
    score = grounding(
        [CandidateView(r.cls, None if r.stop is None else r.stop[:2], r.points) for r in records],
        goals,
        targets,
    )
    for r, s in zip(records, score.pop("scored"), strict=True):
        r.verdict, r.instance, r.cluster_instance, r.cluster_bbox, r.stop_in_region = (
            s.verdict,
            s.instance,
            s.cluster_instance,
            s.cluster_bbox,
            s.in_region,
        )
    explored = explored_cells(navmap, goals.spec)
    absent = [c for c in targets if not scene.objects_of(c)]
    per_query = []
    for cls in targets:
        score["per_class"][cls]["chance_stop_precision"] = (
            None if cls in absent else chance_stop_precision(goals, cls, explored)
        )
        if cls in absent:
            continue
        first, start = queries[cls]
        # Habitat's episode ends at the query's first stop: a second drive (``go_again``)
        # comes after every other goal and counts for grounding only
        stop, status, driven = (None, None, 0.0) if first is None else records[first].episode
        # rounded as recorded, and SPL from the recorded values: a record rescores exactly
        shortest, driven = round(goals.distance_to(cls, start[:2]), 3), round(driven, 3)
        ok = query_success(goals, cls, stop, status)
        per_query.append(
            {
                "class": cls,
                "success": float(ok),
                "spl": spl(ok, shortest, driven),
                "shortest": shortest,
                "driven": driven,
                "start": [round(v, 3) for v in start],
            }
        )
    # a random stop's stop precision, weighted as the candidates are
    chance = [(s["generated"], s["chance_stop_precision"]) for s in score["per_class"].values()]
    chance = [(g, c) for g, c in chance if g and c is not None]
    weight = sum(g for g, _ in chance)
    return {
        **score,
        "chance_stop_precision": sum(g * c for g, c in chance) / weight if weight else None,
        "success": float(np.mean([q["success"] for q in per_query])) if per_query else None,
        "spl": float(np.mean([q["spl"] for q in per_query])) if per_query else None,
        "per_query": per_query,
        "absent_classes": absent,
    }
