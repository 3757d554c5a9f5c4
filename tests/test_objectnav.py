"""The Gymnasium environments: API conformance, determinism, success and SPL, bad actions."""

from __future__ import annotations

import math
import warnings

import gymnasium as gym
import numpy as np
import pytest

import envs  # noqa: F401  (registers the ids)
from envs.objectnav import MOVE_FORWARD, STOP, TURN_LEFT

IDS = ["privnav/ObjectNav-v0", "privnav/ObjectNavContinuous-v0"]


@pytest.mark.parametrize("env_id", IDS)
def test_check_env_passes_without_warnings(env_id):
    from gymnasium.utils.env_checker import check_env

    env = gym.make(env_id, scene_seed=3)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped, skip_render_check=False)
    assert [str(w.message) for w in caught] == []
    env.close()


def test_module_form_of_the_id_registers_too():
    env = gym.make("envs:privnav/ObjectNav-v0", scene_seed=3)
    assert env.spec.id == "privnav/ObjectNav-v0"
    env.close()


def _rollout(seed: int, steps: int = 50):
    env = gym.make("privnav/ObjectNav-v0", scene_seed=3, depth_noise=True)
    obs, _ = env.reset(seed=seed)
    env.action_space.seed(seed)
    out = [obs["depth"].sum(), obs["gps"].copy()]
    for _ in range(steps):
        a = env.action_space.sample()
        a = MOVE_FORWARD if a == STOP else a  # keep the episode going
        obs, reward, term, trunc, info = env.step(a)
        out += [obs["depth"].sum(), obs["gps"].copy(), reward]
    env.close()
    return out


def test_noisy_depth_goes_through_the_drivers_filter_unless_turned_off():
    from sim.sensors import DepthFilterConfig, filter_depth

    frames = {}
    for smooth in (True, False):
        env = gym.make("privnav/ObjectNav-v0", scene_seed=3, depth_noise=True, depth_filter=smooth)
        frames[smooth] = np.squeeze(env.reset(seed=4)[0]["depth"])
        assert (env.unwrapped._sensor.config.depth_filter is not None) == smooth
        env.close()
    # the same noise draws, then the filter: what the robot's missions read
    expected = filter_depth(frames[False], DepthFilterConfig())
    both = (frames[True] > 0) & (expected > 0)
    assert both.mean() > 0.5
    np.testing.assert_allclose(frames[True][both], expected[both], atol=1e-5)
    assert not np.array_equal(frames[True], frames[False])


def test_the_style_redresses_the_scene_and_keeps_the_episode():
    """``style`` dresses the scene (home by default, as the shipped models' training scenes):
    the same episode, the same depth, another 16x12 colour; an unknown style is refused."""
    obs, infos = {}, {}
    for style in ("home", "classic"):
        env = gym.make("privnav/ObjectNav-v0", scene_seed=3, depth_size=(160, 120), style=style)
        obs[style], infos[style] = env.reset(seed=4)
        assert env.unwrapped._scene.config.style == style
        env.close()
    default = gym.make("privnav/ObjectNav-v0", scene_seed=3, depth_size=(160, 120))
    assert np.array_equal(default.reset(seed=4)[0]["rgb"], obs["home"]["rgb"])
    default.close()
    assert infos["home"]["object_category"] == infos["classic"]["object_category"]
    assert np.array_equal(obs["home"]["depth"], obs["classic"]["depth"])
    assert not np.array_equal(obs["home"]["rgb"], obs["classic"]["rgb"])
    with pytest.raises(ValueError, match="style must be one of classic, home, shifted"):
        gym.make("privnav/ObjectNav-v0", style="sepia")


def test_same_seed_same_rollout_and_a_new_seed_a_new_episode():
    a, b = _rollout(7), _rollout(7)
    assert all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))
    env = gym.make("privnav/ObjectNav-v0")
    _, i1 = env.reset(seed=1)
    _, i2 = env.reset(seed=2)
    assert (i1["scene_seed"], i1["object_category"], i1["distance_to_goal"]) != (
        i2["scene_seed"],
        i2["object_category"],
        i2["distance_to_goal"],
    )
    env.close()


def test_stop_near_the_goal_succeeds_with_spl_by_hand():
    """A straight drive into a goal region, then STOP: success 1, SPL = shortest / driven."""
    env = gym.make("privnav/ObjectNav-v0", preset="lab").unwrapped
    env.reset(seed=0)
    region, dist = env._region(env.episode["object_category"])
    spec = env._spec
    centres = spec.cell_centres()
    # a start 0.5 m (two forward steps) straight from a goal cell at its edge, clear of everything
    free = env._free
    edge = np.argwhere(region & (np.abs(dist) == 0))
    found = None
    for r, c in edge[:: max(1, len(edge) // 200)]:
        gx, gy = centres[r, c]
        for k in range(8):
            yaw = k * math.pi / 4
            sx, sy = gx - 0.5 * math.cos(yaw), gy - 0.5 * math.sin(yaw)
            rr, cc = spec.to_cell(np.array([sx, sy]))
            line = [
                spec.to_cell(np.array([sx + t * math.cos(yaw), sy + t * math.sin(yaw)]))
                for t in np.linspace(0, 0.6, 13)
            ]
            if free[rr, cc] and not region[rr, cc] and all(free[a, b] for a, b in line):
                found = (sx, sy, yaw)
                break
        if found:
            break
    assert found is not None
    cls = env.episode["object_category"]
    env.reset(
        options={"start_position": [found[0], found[1]], "start_rotation": found[2], "object_category": cls}
    )
    shortest = env._start_distance
    assert 0 < shortest <= 0.55
    env.step(MOVE_FORWARD)
    env.step(MOVE_FORWARD)
    _, reward, terminated, _, info = env.step(STOP)
    assert terminated and info["success"] == 1.0
    assert info["spl"] == pytest.approx(shortest / max(shortest, info["path_length"]))
    assert reward > 2.0  # the success bonus
    env.close()


def test_bad_actions_raise():
    env = gym.make("privnav/ObjectNav-v0", scene_seed=3).unwrapped
    env.reset(seed=0)
    for bad in (7, -1, 1.5, float("nan"), "left"):
        with pytest.raises(ValueError):
            env.step(bad)
    env.step(TURN_LEFT)
    cont = gym.make("privnav/ObjectNavContinuous-v0", scene_seed=3).unwrapped
    cont.reset(seed=0)
    for bad in ([np.nan, 0, 0], [1.5, 0, 0], [0, 0]):
        with pytest.raises(ValueError):
            cont.step(np.array(bad, np.float32))
    env.close()
    cont.close()


def test_render_is_the_top_down_map_never_the_camera():
    env = gym.make("privnav/ObjectNav-v0", scene_seed=3, render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    assert frame.ndim == 3 and frame.shape[2] == 3 and frame.shape[:2] != (480, 640)
    env.close()


def _make():

    return gym.make("privnav/ObjectNav-v0", scene_seed=3)


def test_async_vector_env_with_two_workers_steps():
    # spawn, not fork: a forked worker inherits the parent's GL and OpenMP state and can hang
    vec = gym.vector.AsyncVectorEnv([_make] * 2, context="spawn")
    obs, _ = vec.reset(seed=[0, 1])
    assert obs["rgb"].shape == (2, 12, 16, 3)
    obs, reward, term, trunc, info = vec.step(np.array([MOVE_FORWARD, TURN_LEFT]))
    assert obs["depth"].shape == (2, 480, 640, 1) and reward.shape == (2,)
    vec.close()


def test_episode_file_round_trips(tmp_path):
    from envs.episodes import generate_episodes, load_episodes, write_episodes

    data = generate_episodes([3], per_scene=3, targets=("chair", "sofa", "table", "door"), progress=False)
    path = tmp_path / "eps.json.gz"
    write_episodes(data, path)
    eps = load_episodes(path)
    assert eps == data["episodes"] and len(eps) == 3
    for ep in eps:
        assert 1.0 <= ep["info"]["geodesic_distance"] <= 30.0
        assert f"{ep['scene_id']}_{ep['object_category']}" in data["goals_by_category"]
    env = gym.make("privnav/ObjectNav-v0", episodes=str(path))
    _, info = env.reset()
    assert info["episode_id"] == eps[0]["episode_id"]
    assert info["distance_to_goal"] == pytest.approx(eps[0]["info"]["geodesic_distance"], abs=0.01)
    env.close()
    (tmp_path / "bad.json.gz").write_bytes(b"not gzip")
    with pytest.raises(ValueError, match="not a gzip JSON"):
        load_episodes(tmp_path / "bad.json.gz")


def test_eval_agent_reports_habitat_metrics(tmp_path):
    from envs.agents import evaluate_agent
    from envs.episodes import generate_episodes, write_episodes

    path = tmp_path / "eps.json.gz"
    write_episodes(generate_episodes([3], 2, ("chair", "door"), progress=False), path)
    r = evaluate_agent(str(path), "random", max_steps=15, progress=False)
    eps = r["per_episode"]
    assert r["episodes"] == 2 and len(eps) == 2
    for k in ("success", "spl", "soft_spl", "distance_to_goal"):  # the means of the episodes
        assert r[k] == pytest.approx(np.mean([e[k] for e in eps])), k
    for e in eps:  # Habitat's rules: success only at a goal (distance 0), SPL only with success
        assert e["success"] in (0.0, 1.0) and (e["success"] == 0.0 or e["distance_to_goal"] == 0.0)
        assert e["spl"] <= e["success"] and e["soft_spl"] <= 1.0
    with pytest.raises(ValueError, match="--agent"):
        evaluate_agent(str(path), "greedy", progress=False)


@pytest.mark.slow
def test_modular_agent_acts_through_the_env(tmp_path):
    from envs.agents import evaluate_agent
    from envs.episodes import generate_episodes, load_episodes, write_episodes

    path = tmp_path / "eps.json.gz"
    write_episodes(generate_episodes([2000], 1, ("sofa",), progress=False), path)
    r = evaluate_agent(str(path), "modular", max_steps=150, progress=False)
    start = load_episodes(path)[0]["info"]["geodesic_distance"]
    assert r["episodes"] == 1 and r["distance_to_goal"] < start  # it made progress towards a sofa


def test_semantic_map_wrapper_adds_the_robots_maps():
    from envs.wrappers import SemanticMapObservation

    env = SemanticMapObservation(gym.make("privnav/ObjectNav-v0", scene_seed=3), size=64)
    obs, _ = env.reset(seed=0)
    for _ in range(3):
        obs, *_ = env.step(TURN_LEFT)
    assert env.observation_space.contains(obs)
    assert (obs["nav_map"] == 0).any() and (obs["nav_map"] == 1).any()  # free floor and obstacles seen
    assert (obs["semantic_map"] != 255).any()
    env.close()


def test_semantic_map_wrapper_refuses_an_observation_mode_it_cannot_map():
    from envs.wrappers import SemanticMapObservation

    for mode in ({"depth_format": "uint8"}, {"depth_size": (160, 120)}, {"normalize_depth": True}):
        env = gym.make("privnav/ObjectNav-v0", scene_seed=3, **mode)
        with pytest.raises(ValueError, match="needs the env's default observations"):
            SemanticMapObservation(env)
        env.close()


def test_depth_noise_repeats_for_a_seed_and_is_its_own_stream():
    """The same seeded reset gives the same noise; the noise is not drawn from the episode's
    own stream (it was the same generator state), nor restarted by every new scene."""
    fixed = {"start_position": None, "start_rotation": 0.0}

    def depth(env, seed):
        obs, _ = env.reset(seed=seed, options=fixed)
        return obs["depth"].copy()

    env = gym.make("privnav/ObjectNav-v0", scene_seed=3, depth_noise=True).unwrapped
    env.reset(seed=0)
    fixed["start_position"] = list(env.episode["start_position"])
    a, b, c = depth(env, 5), depth(env, 5), depth(env, 6)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
    env.reset(seed=5, options=fixed)
    drawn = env._noise_rng.random(8)  # the noise stream after a seeded reset ...
    assert not np.allclose(drawn, np.random.default_rng(5).random(8))  # ... is not the episode's
    env.close()


def test_record_video_wrapper_writes_the_top_down_map(tmp_path):
    env = gym.make("privnav/ObjectNav-v0", scene_seed=3, render_mode="rgb_array")
    env = gym.wrappers.RecordVideo(env, str(tmp_path), episode_trigger=lambda k: True, disable_logger=True)
    env.reset(seed=0)
    for _ in range(3):
        env.step(TURN_LEFT)
    env.close()
    assert list(tmp_path.glob("*.mp4"))


def test_depth_size_renders_the_agent_resolution_with_the_same_optics():
    """(160, 120) depth is rendered at that size: the same scene as 640x480 at the matching
    pixel centres; the RGB stays 16x12; a size off the 16x12 grid is refused."""
    full = gym.make("privnav/ObjectNav-v0", scene_seed=3)
    small = gym.make("privnav/ObjectNav-v0", scene_seed=3, depth_size=(160, 120))
    a, _ = full.reset(seed=4)
    b, _ = small.reset(seed=4)
    assert small.observation_space["depth"].shape == (120, 160, 1) and b["depth"].shape == (120, 160, 1)
    assert b["rgb"].shape == (12, 16, 3) and small.observation_space["rgb"].shape == (12, 16, 3)
    # 160x120 pixel i is centred between 640x480 pixels 4i+1 and 4i+2
    ref = a["depth"][1::4, 1::4, 0] / 2 + a["depth"][2::4, 2::4, 0] / 2
    both = (ref > 0) & (b["depth"][..., 0] > 0)
    assert both.mean() > 0.9
    assert np.median(np.abs(ref[both] - b["depth"][..., 0][both])) < 0.02
    full.close()
    small.close()
    for bad in ((100, 120), (160,), "160x120", (1280, 960)):
        with pytest.raises(ValueError, match="depth_size"):
            gym.make("privnav/ObjectNav-v0", scene_seed=3, depth_size=bad)


def test_resets_the_env_chooses_never_raise():
    """Some free-grid cells beside furniture are rejected by the physics: the env draws such a
    start again (without that, scene 0 raised on its first reset after seed 0)."""
    for scene_seed in (0, 1, 2, 3):
        env = gym.make("privnav/ObjectNav-v0", scene_seed=scene_seed, depth_size=(160, 120))
        env.reset(seed=0)
        for _ in range(40):
            _, info = env.reset()
            assert np.isfinite(info["distance_to_goal"])
        env.close()


@pytest.mark.parametrize("env_id", IDS)
def test_a_thousand_resets_the_env_chooses_never_raise(env_id):
    """500 resets per id (1,000 in all) across ten scene seeds: none raises, every start is
    collision-free and has a finite distance to its goal."""
    for scene_seed in range(10):
        env = gym.make(env_id, scene_seed=scene_seed, depth_size=(160, 120))
        env.reset(seed=scene_seed)
        for _ in range(50):
            _, info = env.reset()
            assert np.isfinite(info["distance_to_goal"]) and not env.unwrapped._world.in_collision()
        env.close()


@pytest.mark.parametrize("env_id", IDS)
def test_uint8_depth_is_an_image_and_the_checker_passes(env_id):
    """The agents' mode: 160x120 depth as uint8 over [min_depth, max_depth] (an image to an RL
    library), 0 where invalid; the same render as float depth; gymnasium's checker is silent."""
    from gymnasium.utils.env_checker import check_env

    env = gym.make(env_id, scene_seed=3, depth_size=(160, 120), depth_format="uint8")
    space = env.observation_space["depth"]
    assert space.dtype == np.uint8 and space.shape == (120, 160, 1) and space.low.min() == 0
    assert space.high.max() == 255
    obs, _ = env.reset(seed=0)
    metres = gym.make(env_id, scene_seed=3, depth_size=(160, 120))
    ref, _ = metres.reset(seed=0)
    d = ref["depth"][..., 0]
    expected = np.where(d > 0, np.clip(np.rint((d - 0.1) * 255 / 9.9), 0, 255), 0).astype(np.uint8)
    np.testing.assert_array_equal(obs["depth"][..., 0], expected)
    assert obs["depth"].dtype == np.uint8 and obs["rgb"].shape == (12, 16, 3)  # the 16x12 RGB as is
    assert env.observation_space.contains(obs)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped, skip_render_check=True)
    assert [str(w.message) for w in caught] == []
    with pytest.raises(ValueError, match="depth_format must be one of float, uint8"):
        gym.make(env_id, depth_format="png")
    with pytest.raises(ValueError, match="normalize_depth applies to float depth"):
        gym.make(env_id, depth_format="uint8", normalize_depth=True)
    env.close()
    metres.close()


def test_make_vec_runs_spawned_workers():
    vec = envs.make_vec(2, scene_seed=3, depth_size=(160, 120), depth_format="uint8")
    try:
        obs, _ = vec.reset(seed=[0, 1])
        assert obs["depth"].shape == (2, 120, 160, 1) and obs["depth"].dtype == np.uint8
        obs, reward, _, _, _ = vec.step(np.array([MOVE_FORWARD, TURN_LEFT]))
        assert reward.shape == (2,) and obs["rgb"].shape == (2, 12, 16, 3)
    finally:
        vec.close()
    for bad in (0, -1, 1.5, True):
        with pytest.raises(ValueError, match="n must be a positive integer"):
            envs.make_vec(bad)
    with pytest.raises(ValueError, match="unknown env id"):
        envs.make_vec(1, env_id="privnav/ObjectNav-v9")


def test_generated_episode_starts_all_reset_in_the_physics():
    """The generator redraws a start the physics rejects, as the env does: every start of a
    dataset puts the base down without a collision."""
    from envs.episodes import generate_episodes
    from sim.scenes import scene_for_seed
    from sim.world import BasePose, World

    data = generate_episodes(
        [0, 1, 2], per_scene=40, targets=("chair", "sofa", "table", "door"), progress=False
    )
    worlds = {s: World(scene_for_seed(s)) for s in (0, 1, 2)}
    for ep in data["episodes"]:
        x, y = ep["start_position"]
        worlds[ep["scene_seed"]].reset(BasePose(x, y, ep["start_rotation"]))  # raises if rejected
    assert len(data["episodes"]) == 120


@pytest.mark.parametrize("env_id", IDS)
def test_the_agents_mode_passes_both_checkers_silently(env_id):
    """160x120 uint8 depth and the 16x12 RGB as a (576,) vector: gymnasium's and
    Stable-Baselines3's checkers pass without a warning, and the RGB is the sensor's pixels."""
    from gymnasium.utils.env_checker import check_env
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    kwargs = {"scene_seed": 3, "depth_size": (160, 120), "depth_format": "uint8"}
    env = gym.make(env_id, rgb_format="vector", **kwargs)
    image = gym.make(env_id, **kwargs)
    obs, _ = env.reset(seed=0)
    ref, _ = image.reset(seed=0)
    assert obs["rgb"].shape == (576,) and obs["rgb"].dtype == np.float32
    np.testing.assert_allclose(obs["rgb"], ref["rgb"].reshape(-1) / 255, atol=1e-7)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped, skip_render_check=True)
        sb3_check_env(env.unwrapped)
    assert [str(w.message) for w in caught] == []
    with pytest.raises(ValueError, match="rgb_format must be one of image, vector"):
        gym.make(env_id, rgb_format="jpeg")
    env.close()
    image.close()


def test_modular_agent_maps_as_missions_do_looks_around_and_gives_up_a_stalled_goal():
    from envs.agents import ModularAgent
    from envs.mission import confidence_bars
    from envs.objectnav import ObjectNavEnv

    agent = ModularAgent("ours")
    assert agent.mapping == "refine3d" and agent.min_confidence == confidence_bars()["refine3d"]
    env = agent.make_env(scene_seed=3, max_steps=50)
    assert isinstance(env, ObjectNavEnv) and env.depth_size == (640, 480)
    obs, _ = env.reset(seed=0)
    agent.reset()
    actions = []
    for _ in range(12):
        actions.append(agent.act(obs))
        obs, *_ = env.step(actions[-1])
    assert actions[:11] == [TURN_LEFT] * 11  # 12 frames at 30 degrees apart, then a goal
    assert len(agent.smap) > 0 and agent.goal is not None
    before = list(agent.unreachable), agent.goal, agent.is_object
    agent.best = (0.0, agent.steps - agent.stall_steps - 1)  # as if no headway for too long
    action = agent.act(obs)
    if before[2] and math.dist(before[1][:2], obs["gps"]) <= agent.near:
        assert action == STOP  # as near as it gets
    else:
        assert agent.goal != before[1]  # given up for another goal
        assert not before[2] or len(agent.unreachable) == len(before[0]) + 1
    env.close()
