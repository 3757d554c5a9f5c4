"""``privnav bench planner``: OMPL planning time and path quality on generated scenes.

The nav map of each scene is filled from its ground-truth layout (this measures
the planner, not mapping); pairs of start and goal are drawn from the map's
largest free region, and each planned length is compared with the 8-connected
grid geodesic on the same map (an upper bound on the true shortest path, by at
most about 8%, so ratios slightly below 1 are possible).
"""

from __future__ import annotations

import numpy as np

from nav.navmap import FREE, OCCUPIED, NavMap, NavMapConfig
from nav.planner import Planner, PlannerConfig
from sim.scenes.navigability import largest_component


def ground_truth_navmap(scene, config: NavMapConfig | None = None) -> NavMap:
    """A NavMap whose occupied cells are the scene's obstacles and walls (benchmarks, tests)."""
    x0, y0, x1, y1 = scene.bounds
    config = config or NavMapConfig(
        extent=max(x1 - x0, y1 - y0) + 1.0, robot_radius=scene.config.robot_radius
    )
    m = NavMap(((x0 + x1) / 2, (y0 + y1) / 2), config)
    centres = m.spec.cell_centres()
    spec, free = scene.traversable(config.resolution, radius=1e-6)  # free = not covered by anything
    cells = spec.to_cell(centres.reshape(-1, 2))
    inside = spec.contains(cells)
    open_ = np.zeros(len(cells), bool)
    open_[inside] = free[cells[inside, 0], cells[inside, 1]]
    open_ = open_.reshape(m.spec.shape)
    m.set_cells(open_, FREE)
    m.set_cells(~open_, OCCUPIED)
    return m


def bench_planner(
    pairs: int = 100, seeds=(0, 1, 2, 3, 4), planner: str = "rrtconnect", seed: int = 0
) -> dict:
    from nav.planner import seed_ompl
    from sim.scenes import scene_for_seed

    seed_ompl(seed)
    rng = np.random.default_rng(seed)
    times, ratios, failures = [], [], 0
    per_scene = int(np.ceil(pairs / len(seeds)))
    for s in seeds:
        navmap = ground_truth_navmap(scene_for_seed(s))
        free = largest_component(navmap.traversable())
        xy = navmap.spec.cell_centres()[free]
        p = Planner(navmap, PlannerConfig(planner=planner))
        for _ in range(per_scene):
            if len(times) + failures >= pairs:
                break
            a, b = xy[rng.choice(len(xy), 2, replace=False)]
            result = p.plan((a[0], a[1], 0.0), (b[0], b[1], 0.0))
            if not result.ok:
                failures += 1
                continue
            times.append(result.plan_ms)
            optimum = navmap.geodesic_from(a[0], a[1])[navmap.cell(b[0], b[1])]
            ratios.append(result.length / optimum)
    return {
        "benchmark": "planner",
        "planner": planner,
        "pairs": len(times) + failures,
        "failures": failures,
        "scene_seeds": list(seeds),
        "plan_ms_median": round(float(np.median(times)), 2),
        "plan_ms_p90": round(float(np.percentile(times, 90)), 2),
        "length_ratio_median": round(float(np.median(ratios)), 4),
        "length_ratio_p90": round(float(np.percentile(ratios, 90)), 4),
        "targets": {"plan_ms_median": 5, "length_ratio_median": 1.10},
    }
