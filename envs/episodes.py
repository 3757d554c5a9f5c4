"""ObjectNav episode datasets in Habitat's layout (``privnav episodes gen``).

A file (``.json.gz``) holds ``episodes`` (episode_id, scene_id, scene_seed,
start_position, start_rotation, object_category, info.geodesic_distance,
info.euclidean_distance) and ``goals_by_category`` (``"<scene_id>_<class>"`` -> goals
with object_id, object_category, position and view_points), as Habitat's ObjectNav
datasets. The scene is given by its privnav spec: ``scene_seed`` for
``sim.scenes.scene_for_seed``. Coordinates are privnav's z-up world frame:
positions are (x, y) on the floor in metres, rotations are yaws in radians about +z
(Habitat's y-up quaternions are not used).

Sampling follows Habitat's generator: a class present in the scene, a start on the
navigable floor whose geodesic distance to the class's nearest goal region is within
[1, 30] m, and not trivially straight (geodesic / euclidean >= 1.05, waived after
many tries: some rooms only have straight paths).
"""

from __future__ import annotations

import gzip
import json
import math
import zlib
from pathlib import Path

import numpy as np

MIN_GEODESIC, MAX_GEODESIC, MIN_RATIO = 1.0, 30.0, 1.05
FORMAT = "privnav-objectnav-1"
COORDINATE_FRAME = "privnav world: z up, metres; positions (x, y) on the floor, rotations yaw (rad) about +z"


#: draws of a start before giving up: the physics' collision shapes reject a few free-grid
#: cells beside furniture, so a start is drawn again (by the generator, the env and missions)
START_TRIES = 50


def check_max_geodesic(value) -> float:
    """``value`` as a start's largest geodesic distance to its goal (m), in (MIN, MAX]."""
    if isinstance(value, bool) or not isinstance(value, int | float | np.number):
        raise ValueError(f"max_geodesic must be a distance in metres, got {value!r}")
    if not MIN_GEODESIC < value <= MAX_GEODESIC:
        raise ValueError(f"max_geodesic must be in ({MIN_GEODESIC}, {MAX_GEODESIC}] m, got {value!r}")
    return float(value)


def sample_episode(
    goals, targets, rng: np.random.Generator, tries: int = 200, max_geodesic: float = MAX_GEODESIC
) -> dict:
    """One episode dict in the scene of ``goals`` (an ``envs.scoring.SceneGoals``; the caller
    names its ``episode_id`` and ``scene_id``), its start within [``MIN_GEODESIC``,
    ``max_geodesic``] m of the goal class (a curriculum gives a few metres)."""
    scene = goals.scene
    present = [t for t in targets if scene.objects_of(t)]
    if not present:
        raise ValueError(f"scene has none of the target classes {', '.join(targets)}")
    cells, centres = goals.start_cells, goals.centres
    in_range = {t: goals.start_distances(t) for t in present}
    present = [t for t in present if np.any((in_range[t] >= MIN_GEODESIC) & (in_range[t] <= max_geodesic))]
    if not present:
        raise ValueError(f"scene has no start within [{MIN_GEODESIC}, {max_geodesic}] m of a target class")
    for attempt in range(tries):
        cls = present[int(rng.integers(len(present)))]
        k = int(rng.integers(len(cells)))
        r, c = cells[k]
        d = float(in_range[cls][k])
        if not (MIN_GEODESIC <= d <= max_geodesic):
            continue
        x, y = centres[r, c]
        goal_xy = goals.region_centres(cls)
        euclid = float(np.min(np.hypot(goal_xy[:, 0] - x, goal_xy[:, 1] - y)))
        if euclid > 0 and d / euclid < MIN_RATIO and attempt < tries // 2:
            continue
        return {
            "episode_id": "0",
            "scene_id": None,
            "start_position": [float(x), float(y)],
            "start_rotation": float(rng.uniform(-math.pi, math.pi)),
            "object_category": cls,
            "info": {"geodesic_distance": d, "euclidean_distance": euclid},
        }
    raise ValueError(f"no start within [{MIN_GEODESIC}, {max_geodesic}] m of a goal in {tries} tries")


def _goals(scene, cls: str, goals) -> list[dict]:
    """Habitat's goal entries of a class: each instance with up to 20 of its view points
    (``SceneGoals.region``, the cells that score success)."""
    centres = goals.spec.cell_centres()
    out = []
    for o in scene.objects_of(cls):
        near = goals.region(o.instance_id)
        views = centres[near][:: max(1, int(near.sum()) // 20)]
        out.append(
            {
                "object_id": o.instance_id,
                "object_category": cls,
                "position": [float(v) for v in o.position],
                "view_points": [
                    {
                        "agent_state": {
                            "position": [float(vx), float(vy)],
                            "rotation": float(math.atan2(o.position[1] - vy, o.position[0] - vx)),
                        }
                    }
                    for vx, vy in views
                ],
            }
        )
    return out


def generate_episodes(
    scene_seeds: list[int],
    per_scene: int,
    targets,
    seed: int = 0,
    progress: bool = True,
    max_geodesic: float = MAX_GEODESIC,
) -> dict:
    """The dataset dict for scenes ``scene_seeds``, ``per_scene`` episodes each, starts within
    ``max_geodesic`` m of their goal class. A scene with no such start is skipped and listed
    under ``skipped_scenes``; none at all is an error."""
    from tqdm import tqdm

    from envs.scoring import SceneGoals
    from sim.scenes import scene_for_seed
    from sim.world import World

    if per_scene < 1:
        raise ValueError(f"--per-scene must be >= 1, got {per_scene}")
    check_max_geodesic(max_geodesic)
    episodes, goals_by_category, skipped = [], {}, []
    for s in tqdm(scene_seeds, desc="episodes", unit="scene", disable=not progress):
        scene = scene_for_seed(s)
        goals = SceneGoals(scene)
        world = World(scene)
        rng = np.random.default_rng([seed, s])
        scene_id = f"privnav_{s}"
        for k in range(per_scene):
            try:
                ep = _physical_episode(world, goals, targets, rng, max_geodesic)
            except ValueError:  # no start near enough a target (a curriculum's few metres)
                skipped.append(s)
                break
            ep["episode_id"] = f"{s}_{k}"
            ep["scene_id"] = scene_id
            ep["scene_seed"] = s
            episodes.append(ep)
            key = f"{scene_id}_{ep['object_category']}"
            if key not in goals_by_category:
                goals_by_category[key] = _goals(scene, ep["object_category"], goals)
    if not episodes:
        raise ValueError(f"no scene has a start within [{MIN_GEODESIC}, {max_geodesic}] m of a target")
    return {
        "format": FORMAT,
        "coordinate_frame": COORDINATE_FRAME,
        "episodes": episodes,
        "goals_by_category": goals_by_category,
        "skipped_scenes": skipped,
    }


def _physical_episode(world, goals, targets, rng: np.random.Generator, max_geodesic: float) -> dict:
    """``sample_episode``, drawn again while the physics rejects its start (as the env does for
    the starts it draws), so that every start of a dataset resets without raising."""
    from sim.world import BasePose

    for _ in range(START_TRIES):
        ep = sample_episode(goals, targets, rng, max_geodesic=max_geodesic)
        x, y = ep["start_position"]
        try:
            world.reset(BasePose(x, y, ep["start_rotation"]))
        except ValueError:
            continue
        return ep
    raise RuntimeError(f"no collision-free start in {START_TRIES} draws")


def write_episodes(data: dict, path: Path) -> None:
    """Write a dataset (gzip JSON, atomically)."""
    from sim.scenes.export import atomic_write_bytes

    atomic_write_bytes(Path(path), gzip.compress(json.dumps(data).encode(), mtime=0))


def _bad_fields(ep: dict) -> str:
    """What is wrong with an episode's fields' types ("" when nothing)."""
    from sim.classes import CLASS_NAMES

    def number(v) -> bool:
        return isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)

    seed, start = ep["scene_seed"], ep["start_position"]
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        return f"scene_seed must be a non-negative integer, got {seed!r}"
    if not isinstance(start, list) or len(start) != 2 or not all(number(v) for v in start):
        return f"start_position must be [x, y] in metres, got {start!r}"
    if not number(ep["start_rotation"]):
        return f"start_rotation must be a finite yaw in radians, got {ep['start_rotation']!r}"
    if ep["object_category"] not in CLASS_NAMES:
        return f"object_category: unknown class {ep['object_category']!r}"
    return ""


def load_episodes(path) -> list[dict]:
    """The episodes of a dataset file, checked for the fields the environments need."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"no episode file at {path}")
    try:
        data = json.loads(gzip.decompress(path.read_bytes()))
    except EOFError:  # a file cut short: gzip raises EOFError, not OSError
        raise ValueError(f"{path}: a truncated gzip file; expected a whole episode file") from None
    except (OSError, zlib.error, json.JSONDecodeError, UnicodeDecodeError) as e:
        raise ValueError(f"{path}: not a gzip JSON episode file ({e})") from None
    if not isinstance(data, dict):
        raise ValueError(f"{path}: holds a JSON {type(data).__name__}; expected an episode file (a mapping)")
    if data.get("format") != FORMAT:
        raise ValueError(f"{path}: format {data.get('format')!r} is not {FORMAT!r}")
    if not isinstance(data.get("episodes"), list):
        raise ValueError(f"{path}: no 'episodes' list")
    need = ("episode_id", "scene_seed", "start_position", "start_rotation", "object_category")
    for ep in data["episodes"]:
        if not isinstance(ep, dict):
            raise ValueError(f"{path}: an episode is a {type(ep).__name__}; expected a mapping")
        missing = [k for k in need if k not in ep]
        if missing:
            raise ValueError(f"{path}: episode {ep.get('episode_id')!r} lacks {', '.join(missing)}")
        bad = _bad_fields(ep)
        if bad:
            raise ValueError(f"{path}: episode {ep['episode_id']!r}: {bad}")
    if not data["episodes"]:
        raise ValueError(f"{path}: no episodes")
    return data["episodes"]
