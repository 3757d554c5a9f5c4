"""The RL recipe: curriculum options of the env, the episode generator's rooms and distances,
``train-agent`` (run folder, resume) and ``eval-agent --agent sb3:DIR``."""

from __future__ import annotations

import csv
import json

import gymnasium as gym
import numpy as np
import pytest

import envs  # noqa: F401  (registers the env ids)
from envs.objectnav import AGENT_MODE

TINY = """\
env:
  depth_size: [64, 48]
  depth_format: uint8
  rgb_format: vector
  max_steps: 20
  max_geodesic: 3.0
  scene_repeat: 4
scenes:
  seeds: 4-12
  rooms: 1
n_envs: 1
ppo: {n_steps: 64, batch_size: 32, n_epochs: 1}
save_every: 64
"""


def test_env_draws_scenes_from_a_list_with_repeats_and_near_goals():
    from sim.scenes import rooms_for_seed

    env = gym.make(
        "privnav/ObjectNav-v0", scene_seeds=[4, 8, 12], scene_repeat=3, max_geodesic=2.5, **AGENT_MODE
    )
    seen = [env.reset(seed=0)[1]["scene_seed"]]
    for _ in range(14):
        _, info = env.reset()
        seen.append(info["scene_seed"])
        ep = env.unwrapped.episode
        assert 1.0 <= ep["info"]["geodesic_distance"] <= 2.5
        assert info["distance_to_goal"] == pytest.approx(ep["info"]["geodesic_distance"], abs=0.15)
    assert set(seen) <= {4, 8, 12} and len(set(seen)) > 1  # it moves on to other scenes
    assert all(rooms_for_seed(s) == 1 for s in seen)
    blocks = [seen[i : i + 3] for i in range(0, 15, 3)]  # a scene serves 3 episodes, then a draw
    assert all(len(set(b)) == 1 for b in blocks), seen
    # a seeded reset draws its scene afresh: the same episode as a new env's
    again = gym.make(
        "privnav/ObjectNav-v0", scene_seeds=[4, 8, 12], scene_repeat=3, max_geodesic=2.5, **AGENT_MODE
    )
    a, ia = env.reset(seed=7)
    b, ib = again.reset(seed=7)
    assert ia["scene_seed"] == ib["scene_seed"] and ia["episode_id"] == ib["episode_id"]
    assert env.unwrapped.episode["start_position"] == again.unwrapped.episode["start_position"]
    env.close()
    again.close()


def test_episode_generator_keeps_starts_near_and_skips_scenes_without_one():
    from envs.episodes import generate_episodes

    data = generate_episodes([4, 8], 3, ("chair", "bed", "table"), max_geodesic=2.0, progress=False)
    geo = [e["info"]["geodesic_distance"] for e in data["episodes"]]
    assert geo and all(1.0 <= g <= 2.0 for g in geo)
    assert len(data["episodes"]) + 3 * len(data["skipped_scenes"]) >= 6
    with pytest.raises(ValueError, match="no scene has a start within"):
        generate_episodes([4], 1, ("door",), max_geodesic=1.01, progress=False)


def test_discrete_goal_passes_sb3s_checker_and_marks_success():
    """(gymnasium's checker takes unwrapped envs only: test_objectnav checks the agents' mode.)"""
    from stable_baselines3.common.env_checker import check_env as sb3_check

    from envs.wrappers import DiscreteGoal

    env = DiscreteGoal(gym.make("privnav/ObjectNav-v0", scene_seed=4, **AGENT_MODE).unwrapped)
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sb3_check(env, warn=True)
    obs, _ = env.reset(seed=1)
    assert isinstance(obs["objectgoal"], int) and env.observation_space.contains(obs)
    _, _, term, _, info = env.step(0)  # STOP ends the episode: SB3 reads is_success then
    assert term and info["is_success"] == bool(info["success"])
    env.close()


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    from envs.rl import train_agent

    root = tmp_path_factory.mktemp("rl")
    config = root / "tiny.yaml"
    config.write_text(TINY)
    summary = train_agent(config, 128, root / "run", seed=0, progress=False)
    return config, root / "run", summary


def test_train_agent_writes_its_run_folder(tiny_run):
    _, run, summary = tiny_run
    for name in ("model.zip", "config.yaml", "progress.csv", "monitor.csv", "curve.png", "run.yaml"):
        assert (run / name).is_file(), name
    assert summary["steps"] == 128 and summary["episodes"] >= 128 // 20
    with (run / "progress.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert [int(r["time/total_timesteps"]) for r in rows] == [64, 128]
    assert "rollout/success_rate" in rows[0]
    assert sorted(p.name for p in (run / "checkpoints").iterdir()) == [
        "ppo_128_steps.zip",
        "ppo_64_steps.zip",
    ]
    # the run's copy names the dress its scenes had (the default here), and a run folder from
    # before styles existed acts in classic scenes, as it was trained
    import yaml

    from envs.rl import SB3Agent

    assert yaml.safe_load((run / "config.yaml").read_text())["env"]["style"] == "home"
    assert SB3Agent(run).env_kwargs["style"] == "home"
    raw = yaml.safe_load((run / "config.yaml").read_text())
    del raw["env"]["style"]
    (run / "config.yaml").write_text(yaml.safe_dump(raw))
    try:
        assert SB3Agent(run).env_kwargs["style"] == "classic"
    finally:
        raw["env"]["style"] = "home"
        (run / "config.yaml").write_text(yaml.safe_dump(raw))


def test_train_agent_refuses_a_trained_folder_and_resumes_from_its_last_checkpoint(tiny_run, tmp_path):
    import shutil

    from envs.rl import train_agent

    config, run, _ = tiny_run
    with pytest.raises(ValueError, match="holds a trained run"):
        train_agent(config, 128, run, progress=False)
    copy = tmp_path / "run"
    shutil.copytree(run, copy)
    (copy / "checkpoints" / "ppo_128_steps.zip").unlink()  # as if it stopped at 64 steps
    summary = train_agent(config, 192, copy, resume=True, progress=False)
    assert summary["steps"] == 192
    with (copy / "progress.0.csv").open() as f:  # what it logged past its checkpoint is dropped
        assert [int(r["time/total_timesteps"]) for r in csv.DictReader(f)] == [64]
    monitor = [line for line in (copy / "monitor.0.csv").read_text().splitlines() if not line.startswith("#")]
    assert sum(int(r["l"]) for r in csv.DictReader(monitor)) <= 64
    with (copy / "progress.csv").open() as f:
        assert [int(r["time/total_timesteps"]) for r in csv.DictReader(f)] == [128, 192]
    # each segment's first episode is the one its own worker seed draws: a resumed run does
    # not replay the first segment's episodes (SB3's own seeding queued seed + i every time)
    from envs.rl import agent_env, load_agent_config, worker_seeds

    cfg = load_agent_config(config)
    env = agent_env({**cfg["env"], "scene_seeds": cfg["seeds"]})
    first = {done: env.reset(seed=worker_seeds(0, done, 1)[0])[1]["scene_seed"] for done in (0, 64)}
    env.close()
    assert first[0] != first[64]  # else this check could not tell the segments apart
    for name, done in (("monitor.0.csv", 0), ("monitor.csv", 64)):
        rows = [line for line in (copy / name).read_text().splitlines() if not line.startswith("#")]
        assert int(next(csv.DictReader(rows))["scene_seed"]) == first[done], name


def test_a_resume_that_ppo_refuses_leaves_the_run_folder_as_it_was(tiny_run, tmp_path):
    import shutil

    from envs.rl import train_agent

    config, run, _ = tiny_run
    copy = tmp_path / "run"
    shutil.copytree(run, copy)
    before = {p: p.read_bytes() for p in copy.rglob("*") if p.is_file()}
    other = tmp_path / "other.yaml"  # another observation mode: the checkpoint's spaces differ
    other.write_text(config.read_text().replace("depth_format: uint8", "depth_format: float"))
    with pytest.raises(ValueError, match="PPO refuses this run"):
        train_agent(other, 192, copy, resume=True, progress=False)
    assert {p: p.read_bytes() for p in copy.rglob("*") if p.is_file()} == before


def test_eval_agent_plays_an_sb3_run_in_its_own_observation_mode(tiny_run, tmp_path, capsys):
    from envs.cli import main
    from envs.episodes import generate_episodes, write_episodes

    _, run, _ = tiny_run
    eps = tmp_path / "eps.json.gz"
    write_episodes(generate_episodes([4], 3, ("chair", "table"), max_geodesic=3.0, progress=False), eps)
    argv = ["eval-agent", "--agent", f"sb3:{run}", "--episodes", str(eps), "--max-steps", "20", "--json"]
    assert main(argv) == 0
    r = json.loads(capsys.readouterr().out)
    assert r["episodes"] == 3 and r["steps"] <= 60 and r["steps_per_s"] > 0
    for k in ("success", "spl", "soft_spl", "distance_to_goal"):
        assert r[k] == pytest.approx(np.mean([e[k] for e in r["per_episode"]]))
    assert main(argv) == 0  # the same seed, the same episodes, the same actions
    assert json.loads(capsys.readouterr().out)["per_episode"] == r["per_episode"]
