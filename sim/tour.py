"""A scripted tour: drive the base through every room and record what it senses.

The route is planned on the ground-truth navigability grid (this is a
demonstration of the simulator, not navigation: ``nav`` plans from the robot's
own map), and followed by steering the base with velocity commands.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from shapely.geometry import box as shapely_box

from sim.scenes.navigability import geodesic, path_to
from sim.scenes.scene import Scene
from sim.sensors import Observation, Sensor
from sim.world import BasePose, World


@dataclass
class Tour:
    """Frames recorded along the route and what the drive did."""

    frames: list[Observation]
    route: np.ndarray  # (N, 2) planned waypoints, world xy
    trajectory: np.ndarray  # (M, 3) base poses x, y, yaw per control step
    collisions: int


def tour_route(scene: Scene, rng: np.random.Generator) -> np.ndarray:
    """Waypoints (world xy, 30 cm apart) from a random start through the centre of every room."""
    # plan with a margin beyond the robot radius where the scene allows it: the
    # controller cuts corners a little, doorways are the tight spots
    for clearance in (0.12, 0.06, 0.0):
        spec, free = scene.navigable(clearance=clearance)
        if all(
            (free & spec.rasterize([shapely_box(*r.interior(scene.config.wall_thickness))])).any()
            for r in scene.rooms
        ):
            break
    centres = spec.cell_centres()
    free_xy = centres[free]
    # the navigable cell nearest to each room's centre
    goals = [
        free_xy[np.argmin(np.linalg.norm(free_xy - ((r.x0 + r.x1) / 2, (r.y0 + r.y1) / 2), axis=1))]
        for r in scene.rooms
    ]
    current = free_xy[int(rng.integers(len(free_xy)))]
    route = [current]
    remaining = list(range(len(goals)))
    while remaining:
        dist, pred = geodesic(free, spec, tuple(spec.to_cell(current)))
        cells = [tuple(spec.to_cell(goals[k])) for k in remaining]
        j = int(np.argmin([dist[c] for c in cells]))  # nearest room next, along the floor
        if not np.isfinite(dist[cells[j]]):
            break
        path = np.array(path_to(pred, cells[j]))
        route.extend(centres[path[:, 0], path[:, 1]][6::6])
        current = goals[remaining.pop(j)]
        route.append(current)
    return np.array(route)


def drive_route(
    world: World, sensor: Sensor, route: np.ndarray, frame_every: int = 5, max_steps: int = 2000
) -> Tour:
    """Follow ``route`` with a turn-then-go controller; record an Observation every few steps."""
    x, y = route[0]
    nxt = route[min(1, len(route) - 1)]
    world.reset(BasePose(float(x), float(y), math.atan2(nxt[1] - y, nxt[0] - x)))
    frames, traj = [sensor.observe()], []
    target = 1
    for step in range(max_steps):
        if target >= len(route):
            break
        p = world.pose
        dx, dy = route[target][0] - p.x, route[target][1] - p.y
        if math.hypot(dx, dy) < 0.2:
            target += 1
            continue
        err = math.atan2(math.sin(math.atan2(dy, dx) - p.yaw), math.cos(math.atan2(dy, dx) - p.yaw))
        linear = 0.5 * max(0.0, math.cos(err)) ** 4
        world.step(linear, 2.0 * err)
        traj.append((world.pose.x, world.pose.y, world.pose.yaw))
        if (step + 1) % frame_every == 0:
            frames.append(sensor.observe())
    return Tour(frames, route, np.array(traj), world.collisions)


def route_picture(
    scene: Scene, trajectory: np.ndarray, frames: dict[int, tuple[float, float]], resolution: float = 0.02
) -> np.ndarray:
    """The driven route on the ground-truth top-down map, in metres: its start and end marked,
    each frame of the contact sheet numbered where it was taken (``frames``: number -> x, y),
    and a legend of the classes present."""
    from PIL import Image, ImageDraw

    from sim.classes import colorize
    from sim.scenes.export import topdown_labels
    from sim.viz import class_legend, draw_labels, metric_axes, stack

    labels, origin = topdown_labels(scene, resolution)
    img = Image.fromarray(colorize(labels))
    draw = ImageDraw.Draw(img)
    height = labels.shape[0]

    def px(x: float, y: float) -> tuple[float, float]:
        return (x - origin[0]) / resolution, height - (y - origin[1]) / resolution

    draw.line([px(x, y) for x, y, _ in trajectory], fill=(0, 0, 0), width=3)
    markers, texts = [], []
    for n, (x, y) in frames.items():
        fx, fy = px(x, y)
        draw.ellipse([fx - 4, fy - 4, fx + 4, fy + 4], fill=(255, 255, 255), outline=(0, 0, 0), width=2)
        markers.append((fx - 5, fy - 5, fx + 5, fy + 5))
        texts.append((fx, fy, str(n)))
    (sx, sy), (ex, ey) = px(*trajectory[0][:2]), px(*trajectory[-1][:2])
    draw.rectangle([sx - 7, sy - 7, sx + 7, sy + 7], fill=(255, 255, 255), outline=(0, 0, 0), width=2)
    draw.rectangle([ex - 7, ey - 7, ex + 7, ey + 7], fill=(0, 0, 0))
    markers += [(sx - 8, sy - 8, sx + 8, sy + 8), (ex - 8, ey - 8, ex + 8, ey + 8)]
    draw_labels(img, [(sx, sy, "start"), (ex, ey, "end"), *texts], markers)
    framed = metric_axes(np.asarray(img), origin, resolution)
    present = [int(c) for c in np.unique(labels) if c < 255]
    return stack([framed, class_legend(present, framed.shape[1])])
