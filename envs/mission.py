"""One closed-loop object-goal mission (``privnav navigate``): map, ground, go, score.

1. Mapping: the base drives the survey route (the scripted stand points of
   ``perception.mapping.survey_poses``, the deterministic default for benchmarks,
   or frontier exploration), planning each leg on its own nav map (unknown space
   allowed) and following it; at each stand it turns through the survey's
   headings. Every frame is segmented by the chosen perception and lifted into
   the semantic map (and fused, for the baselines' mapping); depth also updates
   the nav map, while driving too.
2. Grounding: for each queried class, goal candidates from the semantic map.
3. Going: the base navigates to each candidate's goal in turn (planning on known
   free space, replanning when stuck) and its stopping pose is recorded.
4. Scoring against ground truth (``score_mission``, ``envs.scoring``): a verdict per
   candidate, identity-checked grounding precision / recall beside the paper's stop rule,
   the chance reference per class, and Habitat's success and SPL over every queried class
   present in the scene (a query without a candidate scores 0), collisions.

Only depth and the 16x12 RGB reach perception; the oracle perception reads
ground-truth labels (experiments only, never a deployed robot).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from envs.timing import StageClock
from nav.follower import FollowerConfig, turn_to
from nav.goals import class_id, goal_candidates
from nav.navigate import navigate_to
from nav.navmap import NavMap, NavMapConfig
from nav.planner import PlannerConfig, seed_ompl
from sim.world import BasePose, World

DEFAULT_TARGETS = ("chair", "sofa", "table", "door")
#: the only fields of a mission's metrics that may differ between two runs of the same mission
#: (at another machine load, in another process): measured times, never used to decide
TIMING_FIELDS = ("seconds", "plan_ms_median", "stage_seconds")
#: per mapping, the mean class probability below which a cluster gives no goal candidate.
#: Chosen on validation scenes 1000-1007 by ``privnav choose-confidence`` (best F1 of the
#: identity-checked grounding precision and recall; docs/results/min_confidence.json, from
#: assets/experiments/validation.yaml) for the baselines' fused maps and the paper's refined
#: ones (sharper probabilities, a higher bar); lifted maps (the oracle's) keep every cluster.
MIN_CONFIDENCE = {"lifted": 0.0, "fused": 0.45, "refine3d": 0.7, "refine3d_nolift": 0.7}


@dataclass(frozen=True)
class MissionConfig:
    """perception: a 2D model (``ours``, the default, or a baseline) or ``oracle`` (privileged).
    mapping: how frames become voxel labels (default: the paper's for ``ours``, lifting for the
    oracle, fusion otherwise).
    targets: queried classes. headings: views per survey stand. max_candidates: per class.
    min_confidence: clusters less sure than this give no candidate (None: ``MIN_CONFIDENCE``
    of the mapping).
    sense_every: control steps between nav-map updates while driving. exploration: ``survey``
    (the scripted stand points, deterministic: the benchmark default) or ``frontier``
    (frontier-based exploration on the robot's own map, at most ``max_frontiers`` goals).
    seed: seeds the planners' sampling, so that a mission repeats exactly."""

    perception: str = "ours"
    mapping: str | None = None
    targets: tuple[str, ...] = DEFAULT_TARGETS
    headings: int = 12
    max_candidates: int = 8
    min_confidence: float | None = None
    sense_every: int = 3
    exploration: str = "survey"
    max_frontiers: int = 20
    seed: int = 0
    planner: PlannerConfig = field(default_factory=PlannerConfig)
    follower: FollowerConfig = field(default_factory=FollowerConfig)

    def __post_init__(self) -> None:
        check_perception(self.perception)
        if not self.targets:
            raise ValueError("targets: at least one class to look for")
        for t in self.targets:
            class_id(t)  # names the unknown class
        if self.headings < 1 or self.max_candidates < 1:
            raise ValueError("headings and max_candidates must be >= 1")
        if self.min_confidence is not None and not 0.0 <= self.min_confidence <= 1.0:
            raise ValueError(f"min_confidence must be in [0, 1], got {self.min_confidence}")
        if self.exploration not in ("survey", "frontier"):
            raise ValueError(f"exploration must be 'survey' or 'frontier', got {self.exploration!r}")


def check_perception(name: str) -> None:
    """``ValueError`` naming the known models unless ``name`` is ``oracle``, a shipped 2D model
    or a readable 2D checkpoint file (checked before any work: a misspelt model or a damaged
    file must not wait for a mission to fail)."""
    from pathlib import Path

    from perception.models import PROTOCOLS, load_checkpoint

    if name == "oracle" or name in PROTOCOLS:
        return
    if not Path(name).is_file():
        raise ValueError(f"perception: unknown model {name!r}; known: oracle, {', '.join(PROTOCOLS)}")
    load_checkpoint(Path(name))  # ValueError: what the file is, and that a 2D checkpoint was expected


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
    verdict: str = "no_stop"
    instance: int | None = None
    cluster_instance: int | None = None
    cluster_bbox: list[float] | None = None

    @property
    def valid(self) -> bool:
        return self.verdict == "valid"


@dataclass
class MissionResult:
    metrics: dict
    candidates: list[CandidateRecord]
    semantic_map: object
    voxel_labels: np.ndarray
    navmap: NavMap
    frames: list  # SurveyFrame (depth, 16x12 RGB, pose; labels only for the oracle)
    mapping_trajectory: np.ndarray
    goals: object = None  # the scene's answer key (envs.scoring.SceneGoals), for scoring pictures


def _stands(scene, headings: int) -> list[tuple[float, float]]:
    from perception.mapping import survey_poses

    seen, out = set(), []
    for p in survey_poses(scene, headings):
        if (p.x, p.y) not in seen:
            seen.add((p.x, p.y))
            out.append((p.x, p.y))
    return out


def run_mission(scene, config: MissionConfig, progress: bool = True) -> MissionResult:
    """Run one mission in ``scene`` and score it."""
    from tqdm import tqdm

    from perception.evaluate3d import (
        default_mapping,
        load_refiners,
        predictor_for,
        reads_fusion,
        voxel_predictions,
    )
    from perception.mapping import SurveyFrame
    from perception.semantic_map import SemanticMap
    from sim.sensors import Sensor

    t_start = time.time()
    clock = StageClock()
    seed_ompl(config.seed)
    mapping = config.mapping or default_mapping(config.perception)
    fusion = reads_fusion(mapping)
    min_confidence = MIN_CONFIDENCE[mapping] if config.min_confidence is None else config.min_confidence
    predictor = predictor_for(config.perception)
    refiner = load_refiners([mapping]).get(mapping)
    oracle = config.perception == "oracle"
    world = World(scene)
    stands = _stands(scene, config.headings)
    world.reset(BasePose(stands[0][0], stands[0][1], 0.0))
    navmap = NavMap(stands[0], NavMapConfig(robot_radius=world.robot.radius, robot_height=world.robot.height))
    smap = SemanticMap()
    frames: list[SurveyFrame] = []
    trajectory = []
    plan_ms: list[float] = []
    collisions = 0

    with Sensor(world) as sensor:
        steps = [0]

        def sense_while_driving(w: World) -> None:
            steps[0] += 1
            p = w.pose
            trajectory.append((p.x, p.y, p.yaw))
            bumps = w.contact_points()
            if len(bumps):  # the bumper felt an obstacle the camera missed (too low, too close)
                navmap.mark_occupied(bumps[:, :2])
            with clock("navmap"):
                navmap.mark_footprint(p.x, p.y)
            if steps[0] % config.sense_every == 0:
                with clock("render"):
                    obs = sensor.observe()
                with clock("navmap"):
                    navmap.integrate(obs.depth, obs.K, obs.pose)

        def capture() -> None:
            with clock("render"):
                obs = sensor.observe()
                label = sensor.privileged_ground_truth().semantic if oracle else None
            frame = SurveyFrame(obs.depth, obs.rgb, obs.pose, obs.K, label, None)
            with clock("2d"):
                probs, feats = predictor(frame)
            with clock("integrate"):
                smap.integrate(obs.depth, obs.K, obs.pose, probs, feats, obs.rgb)
                if fusion:
                    smap.fuse_view(obs.depth, obs.K, obs.pose, probs)
            with clock("navmap"):
                navmap.integrate(obs.depth, obs.K, obs.pose)
            frames.append(SurveyFrame(obs.depth, obs.rgb, obs.pose, obs.K, None, None))

        # 1. mapping
        explore = PlannerConfig(**{**config.planner.__dict__, "unknown_is_free": True})

        def go_and_look(x: float, y: float) -> None:
            nonlocal plan_ms, collisions
            with clock("follow"):
                nav = navigate_to(
                    world, navmap, (x, y, world.pose.yaw), explore, config.follower, sense_while_driving
                )
            plan_ms += nav.plan_ms
            collisions += nav.collisions
            navmap.mark_footprint(world.pose.x, world.pose.y)
            for h in range(config.headings):
                with clock("follow"):
                    turn_to(world, -math.pi + 2 * math.pi * h / config.headings)
                capture()

        if config.exploration == "survey":
            remaining = list(stands)
            bar = tqdm(total=len(stands), desc="mapping (survey)", unit="stand", disable=not progress)
            while remaining:
                p = world.pose
                j = int(np.argmin([math.hypot(x - p.x, y - p.y) for x, y in remaining]))
                go_and_look(*remaining.pop(j))
                bar.update()
        else:
            from nav.explore import next_frontier

            bar = tqdm(
                total=config.max_frontiers, desc="mapping (frontiers)", unit="goal", disable=not progress
            )
            go_and_look(*stands[0])
            visited = [stands[0]]
            for _ in range(config.max_frontiers):
                goal = next_frontier(navmap, (world.pose.x, world.pose.y), visited)
                if goal is None:
                    break
                visited.append(goal)
                go_and_look(*goal)
                bar.update()
        bar.close()
        with clock("refine"):
            labels, probs = voxel_predictions(smap, mapping, refiner)

        # 2-3. grounding and going
        records: list[CandidateRecord] = []
        queries: dict[str, tuple[int | None, tuple[float, float, float]]] = {}
        centres = smap.centres()
        for cls in tqdm(config.targets, desc="goals", unit="class", disable=not progress):
            p = world.pose
            cands = goal_candidates(
                smap, navmap, cls, (p.x, p.y), labels, probs, min_confidence=min_confidence
            )
            cands = cands[: config.max_candidates]
            queries[cls] = (len(records) if cands else None, (p.x, p.y, p.yaw))
            for cand in cands:
                points = centres[cand.voxels]
                if cand.goal is None:
                    records.append(
                        CandidateRecord(
                            cls,
                            None,
                            None,
                            cand.size,
                            cand.confidence,
                            "no_goal",
                            0.0,
                            [],
                            np.zeros((0, 3)),
                            points,
                        )
                    )
                    continue
                with clock("follow"):
                    nav = navigate_to(
                        world, navmap, cand.goal, config.planner, config.follower, sense_while_driving
                    )
                    turn_to(world, cand.goal[2])
                s = world.pose
                plan_ms += nav.plan_ms
                collisions += nav.collisions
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
                        points,
                        nav.collisions,
                    )
                )

    # 4. scoring
    from envs.scoring import SceneGoals

    goals = SceneGoals(scene)
    score = score_mission(scene, records, queries, navmap, list(config.targets), goals)
    metrics = {
        **score,
        "collisions": int(collisions),
        "plan_ms_median": float(np.median(plan_ms)) if plan_ms else None,
        "path_length": float(sum(r.driven for r in records)),
        "perception": config.perception,
        "mapping": mapping,
        "min_confidence": min_confidence,
        "targets": list(config.targets),
        "frames": len(frames),
        "voxels": len(smap),
        "seconds": round(time.time() - t_start, 1),
        "stage_seconds": clock.split(sum(plan_ms) / 1000),
        "candidates": [
            {
                "class": r.cls,
                "goal": None if r.goal is None else [round(v, 3) for v in r.goal],
                "stop": None if r.stop is None else [round(v, 3) for v in r.stop],
                "verdict": r.verdict,
                "valid": r.valid,
                "instance": r.instance,
                "cluster_instance": r.cluster_instance,
                "cluster_bbox": r.cluster_bbox,
                "status": r.status,
                "size": r.size,
                "confidence": round(r.confidence, 3),
                "driven": round(r.driven, 3),
                "collisions": r.collisions,
            }
            for r in records
        ],
    }
    trajectory = np.array(trajectory).reshape(-1, 3)
    return MissionResult(metrics, records, smap, labels, navmap, frames, trajectory, goals)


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
        r.verdict, r.instance, r.cluster_instance, r.cluster_bbox = (
            s.verdict,
            s.instance,
            s.cluster_instance,
            s.cluster_bbox,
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
        r = None if first is None else records[first]
        shortest = goals.distance_to(cls, start[:2])
        ok = r is not None and query_success(goals, cls, r.stop, r.status)
        per_query.append(
            {
                "class": cls,
                "success": float(ok),
                "spl": spl(ok, shortest, 0.0 if r is None else r.driven),
                "shortest": round(shortest, 3),
                "driven": 0.0 if r is None else round(r.driven, 3),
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
