"""Gymnasium ObjectNav environments (Habitat's ObjectNav conventions) on the MuJoCo base.

``privnav/ObjectNav-v0``: discrete actions STOP=0, MOVE_FORWARD=1 (0.25 m), TURN_LEFT=2,
TURN_RIGHT=3 (30 degrees), each executed by driving the base with velocity commands
(closed loop on its pose, never teleported). ``privnav/ObjectNavContinuous-v0``: Box
actions in [-1, 1]^3 (linear and angular velocity as fractions of the base's limits, stop)
for one 0.1 s control step; the episode stops when the third component is positive.

Observations: ``depth`` (480, 640, 1) (or ``depth_size``) float32 metres (or divided by the
sensor's maximum range with ``normalize_depth``), or with ``depth_format="uint8"`` uint8 0..255
over [min_depth, max_depth] (0 also where the reading is invalid), which RL libraries treat as
an image; ``rgb`` (12, 16, 3) uint8 (never more: DESIGN.md), or with ``rgb_format="vector"``
the same 192 pixels as a (576,) float32 vector in [0, 1], row by row (an RL library's CNN
cannot take a 16x12 image),
``objectgoal`` the ScanNet class index, ``compass`` the heading and ``gps`` the position
relative to the episode start, in the start's frame (x forward, y left), as Habitat.

Reward: reduction of the geodesic distance to the nearest goal region, +2.5 on success,
-0.01 per step. Terminated on STOP, truncated after ``max_steps``. A goal region is the
set of view points of an instance of the goal class: free cells within 1.0 m that see it at
camera height (``envs.scoring.SceneGoals``). ``info``:
success, spl, soft_spl, distance_to_goal, collisions, episode_id, scene_seed.

Coordinates are privnav's: world frame z up, metres; yaw counter-clockwise from +x.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from sim.classes import CLASS_NAMES, NUM_CLASSES
from sim.scenes.config import DEFAULT_STYLE, STYLES

STOP, MOVE_FORWARD, TURN_LEFT, TURN_RIGHT = 0, 1, 2, 3
FORWARD_STEP = 0.25
TURN_ANGLE = math.radians(30)
SUCCESS_REWARD, SLACK_REWARD = 2.5, -0.01
DEFAULT_TARGETS = ("chair", "sofa", "table", "bed", "toilet", "door", "cabinet", "bookshelf")
DEPTH_FORMATS = ("float", "uint8")
#: the observation mode for learned agents: passes gymnasium's and SB3's checkers
AGENT_MODE = {"depth_size": (160, 120), "depth_format": "uint8", "rgb_format": "vector"}
RGB_FORMATS = ("image", "vector")


def _wrap(a: float) -> float:
    return math.atan2(math.sin(a), math.cos(a))


def _is_seed(value) -> bool:
    """A non-negative integer (a bool is not one, though Python counts it as an int)."""
    return not isinstance(value, bool) and isinstance(value, int | np.integer) and value >= 0


class ObjectNavEnv(gym.Env):
    """Find an instance of a class and STOP at one of its view points (within 1.0 m, in sight).

    Scene: ``scene_seed`` (a generated scene, ``sim.scenes.scene_for_seed``), ``scene_seeds``
    (a list to draw from), ``preset`` (with ``preset_seed``), or ``episodes`` (a file of
    ``privnav episodes gen``, played in order); with none of them, resets draw scene seeds
    0..9999. A drawn scene serves ``scene_repeat`` episodes before the next is drawn (Habitat's
    ``max_scene_repeat_episodes``: a new scene costs a world build).
    targets: classes an episode may ask for (those present in the scene). max_geodesic: a
    sampled start is at most this far from its goal class (m; a curriculum gives a few).
    depth_size: (width, height) of the depth observation, rendered at that size (e.g. (160,
    120) for agents: about 5x faster than 640x480); the RGB is 16x12 in every mode (integrated
    from a colour render at the depth size, so it differs by a few grey levels between sizes).
    depth_format: ``float`` (metres, or [0, 1] with ``normalize_depth``) or ``uint8`` (0..255
    over [min_depth, max_depth], 0 where invalid: an image for an RL library's CNN).
    rgb_format: ``image`` (the sensor's 16x12 uint8 image) or ``vector`` (the same pixels / 255
    as a (576,) float32 vector: Stable-Baselines3's CNN needs at least 36x36). The agents' mode
    is ``depth_size=(160, 120), depth_format="uint8", rgb_format="vector"``.
    style: the scenes' appearance (``sim.scenes.styles``; a preset's too): ``home`` by default,
    what the shipped 2D models are trained on; ``shifted`` is the style no training sees.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 5}

    def __init__(
        self,
        scene_seed: int | None = None,
        scene_seeds=None,
        scene_repeat: int = 1,
        max_geodesic: float | None = None,
        preset: str | None = None,
        preset_seed: int = 0,
        episodes: str | None = None,
        targets: tuple[str, ...] = DEFAULT_TARGETS,
        continuous: bool = False,
        depth_noise: bool = False,
        depth_filter: bool = True,
        normalize_depth: bool = False,
        max_steps: int = 500,
        render_mode: str | None = None,
        depth_size: tuple[int, int] = (640, 480),
        depth_format: str = "float",
        rgb_format: str = "image",
        style: str = DEFAULT_STYLE,
    ):
        if depth_format not in DEPTH_FORMATS:
            raise ValueError(f"depth_format must be one of {', '.join(DEPTH_FORMATS)}, got {depth_format!r}")
        if rgb_format not in RGB_FORMATS:
            raise ValueError(f"rgb_format must be one of {', '.join(RGB_FORMATS)}, got {rgb_format!r}")
        if depth_format == "uint8" and normalize_depth:
            raise ValueError("normalize_depth applies to float depth; uint8 depth is normalised already")
        if style not in STYLES:
            raise ValueError(f"style must be one of {', '.join(STYLES)}, got {style!r}")
        if sum(x is not None for x in (scene_seed, scene_seeds, preset, episodes)) > 1:
            raise ValueError("give at most one of scene_seed, scene_seeds, preset, episodes")
        if scene_seed is not None and not _is_seed(scene_seed):
            raise ValueError(f"scene_seed must be a non-negative integer, got {scene_seed!r}")
        if scene_seeds is not None:
            if isinstance(scene_seeds, str | bytes) or not all(_is_seed(s) for s in scene_seeds):
                raise ValueError(f"scene_seeds must be a list of non-negative integers, got {scene_seeds!r}")
            scene_seeds = [int(s) for s in scene_seeds]
            if not scene_seeds:
                raise ValueError("scene_seeds: give at least one seed")
        if not _is_seed(scene_repeat) or scene_repeat < 1:
            raise ValueError(f"scene_repeat must be a positive integer, got {scene_repeat!r}")
        from envs.episodes import MAX_GEODESIC, check_max_geodesic

        max_geodesic = check_max_geodesic(MAX_GEODESIC if max_geodesic is None else max_geodesic)
        if isinstance(max_steps, bool) or not isinstance(max_steps, int | np.integer) or max_steps < 1:
            raise ValueError(f"max_steps must be a positive integer, got {max_steps!r}")
        if not _is_seed(preset_seed):
            raise ValueError(f"preset_seed must be a non-negative integer, got {preset_seed!r}")
        if preset is not None:
            from sim.scenes import dressed_preset

            # names the known presets (and a preset's own dress) now, not at the first reset
            dressed_preset(preset, style)
        if isinstance(targets, str):  # a bare "chair" would be read letter by letter
            raise TypeError(f"targets must be a sequence of class names, got the string {targets!r}")
        if not targets:
            raise ValueError("targets: give at least one class")
        for t in targets:
            if t not in CLASS_NAMES:
                raise ValueError(f"unknown target class {t!r}")
        for name, flag in (
            ("continuous", continuous),
            ("depth_noise", depth_noise),
            ("depth_filter", depth_filter),
            ("normalize_depth", normalize_depth),
        ):
            if not isinstance(flag, bool | np.bool_):
                raise TypeError(f"{name} must be True or False, got {flag!r}")
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        self.scene_seed, self.preset, self.preset_seed = scene_seed, preset, preset_seed
        self.scene_seeds, self.scene_repeat, self.max_geodesic = scene_seeds, scene_repeat, max_geodesic
        self._scene_uses = 0
        self.targets, self.continuous = tuple(targets), continuous
        self.depth_noise, self.normalize_depth = depth_noise, normalize_depth
        self.depth_filter, self.style = depth_filter, style
        self.max_steps, self.render_mode = max_steps, render_mode
        self._episodes = None
        if episodes is not None:
            from envs.episodes import load_episodes

            self._episodes = load_episodes(episodes)
            self._next_episode = 0
        from sim.sensors import SensorConfig

        try:
            width, height = (int(v) for v in depth_size)
        except (TypeError, ValueError):
            raise ValueError(f"depth_size must be (width, height), got {depth_size!r}") from None
        if (
            (width, height) != tuple(depth_size)
            or width % 16
            or height % 12
            or not (16 <= width <= 640 and 12 <= height <= 480)
        ):
            raise ValueError(
                "depth_size must be (width, height), multiples of (16, 12) up to (640, 480), "
                f"got {depth_size!r}"
            )
        self.depth_size = (width, height)
        self._camera = SensorConfig().camera.scaled(width, height)
        self.depth_format, self.rgb_format = depth_format, rgb_format
        self._min_depth, self._max_depth = SensorConfig().min_depth, SensorConfig().max_depth
        high = 1.0 if normalize_depth else self._max_depth
        self._depth_high = np.float32(high)
        depth_space = (
            spaces.Box(0, 255, (height, width, 1), np.uint8)
            if depth_format == "uint8"
            else spaces.Box(0.0, high, (height, width, 1), np.float32)
        )
        self.observation_space = spaces.Dict(
            {
                "depth": depth_space,
                "rgb": spaces.Box(0, 255, (12, 16, 3), np.uint8)
                if rgb_format == "image"
                else spaces.Box(0.0, 1.0, (12 * 16 * 3,), np.float32),
                "objectgoal": spaces.Box(0, NUM_CLASSES - 1, (1,), np.int64),
                "compass": spaces.Box(-np.pi, np.pi, (1,), np.float32),
                "gps": spaces.Box(-100.0, 100.0, (2,), np.float32),  # metres; scenes are smaller
            }
        )
        if continuous:
            self.action_space = spaces.Box(-1.0, 1.0, (3,), np.float32)
        else:
            self.action_space = spaces.Discrete(4)
        self._loaded_seed = None
        self._world = self._sensor = None
        self.episode = None

    # ------------------------------------------------------------------ scene and episode
    def _load_scene(self, key, scene) -> None:
        """Build the world, sensor and ground-truth grids of a scene (kept while it stays)."""
        from envs.scoring import SceneGoals
        from sim.sensors import DepthFilterConfig, DepthNoiseConfig, Sensor, SensorConfig
        from sim.world import World

        if self._loaded_seed == key:
            return
        self.close()
        self._scene = scene  # the answer key: private, as the world and the sensor are
        self._world = World(scene)
        noise = DepthNoiseConfig() if self.depth_noise else None
        smooth = DepthFilterConfig() if noise and self.depth_filter else None  # as missions read depth
        config = SensorConfig(camera=self._camera, noise=noise, depth_filter=smooth)
        self._noise_rng = np.random.default_rng(0)
        self._sensor = Sensor(self._world, config, rng=self._noise_rng)
        self._goals = SceneGoals(scene)
        self._spec, self._free = self._goals.spec, self._goals.free
        self._loaded_seed = key

    def _region(self, cls: str) -> tuple[np.ndarray, np.ndarray]:
        """(goal region (view points) of the class, geodesic distance to it) on the
        ground-truth grid."""
        return self._goals.field(cls)

    def _distance_to_goal(self, x: float, y: float) -> float:
        """Geodesic distance to the goal class, from the nearest cell a stop may use when the
        base stands on none (beside furniture), as Habitat snaps to its navmesh; inf only
        where no goal can be reached."""
        return self._goals.distance_to(self.episode["object_category"], (x, y))

    def _in_goal_region(self, x: float, y: float) -> bool:
        cell = self._goals.cell((x, y))
        return cell is not None and bool(self._region(self.episode["object_category"])[0][cell])

    def _episode_scene(self):
        from sim.scenes import dressed_preset, generate_from_seed, scene_for_seed

        if self._episodes is not None:
            ep = self._episodes[self._next_episode % len(self._episodes)]
            self._next_episode += 1
            key = ("episode", ep["scene_seed"])
            return key, self._scene_for(key, lambda: scene_for_seed(ep["scene_seed"], self.style)), ep
        if self.preset is not None:
            key = ("preset", self.preset)
            return (
                key,
                self._scene_for(
                    key,
                    lambda: generate_from_seed(dressed_preset(self.preset, self.style), self.preset_seed),
                ),
                None,
            )
        seed = self.scene_seed if self.scene_seed is not None else self._drawn_seed()
        return ("seed", seed), self._scene_for(("seed", seed), lambda: scene_for_seed(seed, self.style)), None

    def _drawn_seed(self) -> int:
        """The loaded scene's seed while it has served fewer than ``scene_repeat`` episodes,
        else a new draw from ``scene_seeds`` (or 0..9999)."""
        self._scene_uses += 1
        if self._loaded_seed is not None and self._scene_uses <= self.scene_repeat:
            return self._loaded_seed[1]
        self._scene_uses = 1
        if self.scene_seeds is None:
            return int(self.np_random.integers(0, 10_000))
        return self.scene_seeds[int(self.np_random.integers(len(self.scene_seeds)))]

    def _scene_for(self, key, make):
        """The loaded scene when ``key`` names it (a reset in the same scene generates nothing),
        else ``make()``."""
        return self._scene if key == self._loaded_seed else make()

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """A new episode; ``options`` may fix its ``start_position`` [x, y], ``start_rotation``
        (yaw) and ``object_category`` in the episode's scene."""
        if seed is not None and not _is_seed(seed):
            raise ValueError(f"reset seed must be None or a non-negative integer, got {seed!r}")
        overrides = self._checked_options(options)
        # a reset that fails leaves no episode: step refuses until a reset succeeds, rather
        # than step one scene's world with another's episode
        self.episode = None
        super().reset(seed=seed)
        from envs.episodes import START_TRIES

        if seed is not None:  # a seeded reset is reproducible: it draws its scene afresh
            self._scene_uses = self.scene_repeat
        drawn = self.scene_seed is None and self.preset is None and self._episodes is None
        for _ in range(START_TRIES):
            key, scene, ep = self._episode_scene()
            self._load_scene(key, scene)
            sampled = ep is None
            if not sampled:
                break
            try:
                ep = self._sample(self.np_random)
                ep["scene_seed"] = key[1] if key[0] != "preset" else None
                break
            except ValueError:  # a drawn scene with no start near enough a target: draw another
                if not drawn:
                    raise
                self._scene_uses = self.scene_repeat
        else:
            raise RuntimeError(f"no scene with an episode in {START_TRIES} draws")
        if self.depth_noise:
            # the noise's own stream, drawn from the episode's: a seeded reset repeats it, and
            # neither the episode draws nor another worker's scene share it
            self._noise_rng.bit_generator.state = np.random.default_rng(
                int(self.np_random.integers(2**63))
            ).bit_generator.state
        category = overrides.get("object_category", ep["object_category"])
        if not scene.objects_of(category):
            raise ValueError(f"the scene has no {category!r}")
        if "start_position" in overrides:
            self._check_start(scene, overrides["start_position"])
        episode = {**ep, **overrides}
        from sim.world import BasePose

        for _ in range(START_TRIES):
            ep = episode
            x, y = ep["start_position"]
            try:
                self._world.reset(BasePose(float(x), float(y), float(ep["start_rotation"])))
                break
            except ValueError:  # the physics rejects a few free-grid cells next to furniture
                if not sampled or "start_position" in overrides:
                    raise  # a start the user or the episode file chose: say so
                again = self._sample(self.np_random)
                episode = {**ep, **again, **overrides, "episode_id": ep["episode_id"]}
        else:
            raise RuntimeError(f"no collision-free start in {START_TRIES} draws")
        start_distance = self._goals.distance_to(ep["object_category"], (x, y))
        if not math.isfinite(start_distance):  # an episode file's or the user's start
            raise ValueError(
                f"episode {ep['episode_id']!r}: no {ep['object_category']} can be reached from its start"
            )
        self.episode = ep
        self._steps, self._path_length, self._collisions = 0, 0.0, 0
        self._start = (float(x), float(y), float(ep["start_rotation"]))
        self._start_distance = start_distance
        self._last_distance = self._start_distance
        self._trajectory = [(float(x), float(y))]
        self._stopped = False
        return self._observation(), self._info()

    @staticmethod
    def _checked_options(options) -> dict:
        """The reset options, checked as far as they can be without the episode's scene."""
        if options is not None and not isinstance(options, Mapping):
            raise TypeError(f"reset options must be a mapping, got {type(options).__name__}")
        overrides = dict(options or {})
        known = {"start_position", "start_rotation", "object_category"}
        extra = sorted(set(overrides) - known)
        if extra:
            raise ValueError(f"unknown reset options {extra}; known: {sorted(known)}")
        if "object_category" in overrides and overrides["object_category"] not in CLASS_NAMES:
            raise ValueError(f"object_category: unknown class {overrides['object_category']!r}")
        if "start_rotation" in overrides:
            rotation = overrides["start_rotation"]
            if isinstance(rotation, bool) or not isinstance(rotation, int | float | np.number):
                raise ValueError(f"start_rotation must be a yaw in radians, got {rotation!r}")
            if not math.isfinite(rotation):
                raise ValueError(f"start_rotation must be finite, got {rotation!r}")
        return overrides

    def _sample(self, rng: np.random.Generator) -> dict:
        from envs.episodes import sample_episode

        return sample_episode(self._goals, self.targets, rng, max_geodesic=self.max_geodesic)

    @staticmethod
    def _check_start(scene, start) -> None:
        """A user's ``start_position``: two finite numbers on the apartment's floor."""
        from shapely.geometry import Point

        try:
            x, y = (float(v) for v in start)
        except (TypeError, ValueError):
            raise ValueError(f"start_position must be [x, y] in metres, got {start!r}") from None
        if not (math.isfinite(x) and math.isfinite(y)) or not scene.interior_polygon().contains(Point(x, y)):
            raise ValueError(f"start_position {[x, y]} is not on the apartment's floor")

    # ------------------------------------------------------------------ stepping
    def _check_action(self, action):
        if self.continuous:
            try:
                a = np.asarray(action, dtype=np.float64)
            except (TypeError, ValueError):
                a = np.full(1, np.nan)  # not numbers: refused below with the same message
            if a.shape != (3,) or not np.all(np.isfinite(a)):
                raise ValueError(f"action must be 3 finite numbers (linear, angular, stop), got {action!r}")
            lo, hi = self.action_space.low, self.action_space.high
            if np.any(a < lo - 1e-6) or np.any(a > hi + 1e-6):
                raise ValueError(f"action {a.tolist()} outside [{lo.tolist()}, {hi.tolist()}]")
            return a
        try:
            a = int(action)
        except (TypeError, ValueError):
            raise ValueError(f"action must be an integer 0..3, got {action!r}") from None
        if a != action or not 0 <= a <= 3:
            raise ValueError(
                f"action must be STOP=0, MOVE_FORWARD=1, TURN_LEFT=2 or TURN_RIGHT=3, got {action!r}"
            )
        return a

    def _drive(self, linear: float, angular: float) -> None:
        w = self._world
        before = w.pose
        self._collisions += int(w.step(linear, angular))
        after = w.pose
        self._path_length += math.hypot(after.x - before.x, after.y - before.y)

    def _move_forward(self) -> None:
        w = self._world
        p0 = w.pose
        for _ in range(12):  # 0.25 m at up to 0.5 m/s, closed loop on the distance travelled
            p = w.pose
            left = FORWARD_STEP - math.hypot(p.x - p0.x, p.y - p0.y)
            if left <= 0.01:
                break
            self._drive(min(0.5, left / w.robot.control_dt), 0.0)
        self._drive(0.0, 0.0)  # come to rest

    def _turn(self, angle: float) -> None:
        w = self._world
        target = _wrap(w.pose.yaw + angle)
        for _ in range(12):
            err = _wrap(target - w.pose.yaw)
            if abs(err) <= math.radians(1.0):
                break
            self._drive(0.0, float(np.clip(err / w.robot.control_dt, -1.5, 1.5)))
        self._drive(0.0, 0.0)

    def step(self, action):
        if self._world is None or self.episode is None:
            raise RuntimeError("call reset() before step() (and again after a reset that failed)")
        a = self._check_action(action)
        if self.continuous:
            stop = a[2] > 0.0
            if not stop:
                r = self._world.robot
                self._drive(float(a[0]) * r.max_linear, float(a[1]) * r.max_angular)
        else:
            stop = a == STOP
            if a == MOVE_FORWARD:
                self._move_forward()
            elif a == TURN_LEFT:
                self._turn(TURN_ANGLE)
            elif a == TURN_RIGHT:
                self._turn(-TURN_ANGLE)
        self._steps += 1
        p = self._world.pose
        self._trajectory.append((p.x, p.y))
        distance = self._distance_to_goal(p.x, p.y)
        reward = SLACK_REWARD
        if np.isfinite(distance) and np.isfinite(self._last_distance):
            reward += self._last_distance - distance
        self._last_distance = distance
        self._stopped = bool(stop)
        info = self._info()
        if stop and info["success"]:
            reward += SUCCESS_REWARD
        truncated = not stop and self._steps >= self.max_steps
        return self._observation(), float(reward), bool(stop), bool(truncated), info

    # ------------------------------------------------------------------ observation and info
    def _observation(self) -> dict:
        obs = self._sensor.observe()
        p = self._world.pose
        x0, y0, yaw0 = self._start
        dx, dy = p.x - x0, p.y - y0
        c, s = math.cos(yaw0), math.sin(yaw0)
        if self.depth_format == "uint8":
            d = obs.depth
            scaled = np.rint((d - self._min_depth) * (255.0 / (self._max_depth - self._min_depth)))
            depth = np.where(d > 0, np.clip(scaled, 0, 255), 0).astype(np.uint8)
        else:
            depth = obs.depth / np.float32(self._max_depth) if self.normalize_depth else obs.depth
            # obs.depth is the sensor's own float32 array: clipped in place, no copies
            np.clip(depth, 0.0, self._depth_high, out=depth)
        return {
            "depth": depth[..., None],
            "rgb": obs.rgb.copy()
            if self.rgb_format == "image"
            else obs.rgb.reshape(-1).astype(np.float32) / 255,
            "objectgoal": np.array([CLASS_NAMES.index(self.episode["object_category"])], np.int64),
            "compass": np.array([_wrap(p.yaw - yaw0)], np.float32),
            "gps": np.array([c * dx + s * dy, -s * dx + c * dy], np.float32),
        }

    def _info(self) -> dict:
        from envs.scoring import spl

        p = self._world.pose
        d = self._distance_to_goal(p.x, p.y)
        success = bool(self._stopped and self._in_goal_region(p.x, p.y))
        shortest = self._start_distance
        soft = max(0.0, 1.0 - d / shortest) if shortest > 0 and np.isfinite(d) else float(d == 0.0)
        ratio = shortest / max(shortest, self._path_length) if shortest > 0 else 1.0
        return {
            "success": float(success),
            "spl": spl(success, shortest, self._path_length),
            "soft_spl": float(soft * ratio),
            "distance_to_goal": d,
            "collisions": self._collisions,
            "episode_id": self.episode["episode_id"],
            "scene_seed": self.episode.get("scene_seed"),
            "object_category": self.episode["object_category"],
            "path_length": self._path_length,
        }

    # ------------------------------------------------------------------ rendering
    def render(self):
        """Top-down ground-truth map with the goal regions, the agent's path and pose (never the
        camera's image)."""
        if self.render_mode != "rgb_array":
            return None
        if self.episode is None:
            raise RuntimeError("call reset() before render()")
        from PIL import Image, ImageDraw

        from sim.classes import colorize
        from sim.scenes.export import topdown_labels

        if not hasattr(self, "_topdown"):
            self._topdown = topdown_labels(self._scene, resolution=self._spec.resolution)
        labels, origin = self._topdown
        img = colorize(labels).copy()
        region = self._region(self.episode["object_category"])[0][::-1]
        img[region] = (0.6 * img[region] + 0.4 * np.array([255, 215, 0])).astype(np.uint8)
        scale = 4
        pic = Image.fromarray(img).resize((img.shape[1] * scale, img.shape[0] * scale), Image.NEAREST)
        draw = ImageDraw.Draw(pic)
        h = img.shape[0] * scale

        def px(x, y):
            return (
                (x - origin[0]) / self._spec.resolution * scale,
                h - (y - origin[1]) / self._spec.resolution * scale,
            )

        if len(self._trajectory) > 1:
            draw.line([px(x, y) for x, y in self._trajectory], fill=(30, 60, 255), width=2)
        p = self._world.pose
        ax, ay = px(p.x, p.y)
        draw.ellipse([ax - 6, ay - 6, ax + 6, ay + 6], fill=(255, 255, 255), outline=(0, 0, 0), width=2)
        draw.line(
            [(ax, ay), px(p.x + 0.3 * math.cos(p.yaw), p.y + 0.3 * math.sin(p.yaw))], fill=(0, 0, 0), width=2
        )
        return np.asarray(pic)

    def close(self) -> None:
        if self._sensor is not None:
            self._sensor.close()
        self._world = self._sensor = None
        self._loaded_seed = None
        if hasattr(self, "_topdown"):
            del self._topdown
